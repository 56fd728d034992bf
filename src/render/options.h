// Rendering options: what rtrace's option words and sfftrace's long options both set.
#pragma once

#include "render/camera.h"

namespace sfft {

enum class ShadingModel { Phong = 0, Strauss = 1 };
enum class ShadowMode { Opaque = 0, Translucent = 1, Refractive = 2 };
enum class AntialiasMode { Adaptive = 0, SemiAdaptive = 1, Fixed = 2 };
// What the supersampling rays of adaptive and semi-adaptive antialiasing are tested against.
// The reference tests only the objects seen at the pixel's corners (i0) and, with i1, retries
// a ray that meets none of them against the whole scene; both miss an object that lies
// between the corners in front of one they saw. sfftrace's own default tests the whole scene.
enum class SupersampleScope { Corners = 0, CornersThenScene = 1, Scene = 2 };

// The deepest ray tree a render traces (--depth, s). Each level is a recursive call of the
// tracer on a render thread's stack; 256 levels stay far inside it, also under the sanitizers
// (docs/robustness.md).
constexpr int kMaxShadingLevels = 256;

struct RenderOptions {
    int width = 256, height = 256;
    int samplingLevels = 0;  // p: 0 = mean of the 4 corner rays
    AntialiasMode antialias = AntialiasMode::Adaptive;
    SupersampleScope supersampleScope = SupersampleScope::Corners;  // i0, i1
    double aliasThreshold = 0.05;                                   // A; negative = contrast mode
    int shadingLevels = 8;                                          // s: ray-tree depth
    double shadingThreshold = 0.01;                                 // S
    ShadingModel model = ShadingModel::Strauss;
    ShadowMode shadows = ShadowMode::Opaque;
    bool flipNormalsOnlyInside = false;      // n1
    bool jitter = false;                     // j1
    bool guardPerturbedNormals = false;      // z1
    Lens lens;                               // P F v E
    bool wantMask = false, wantRaw = false;  // B R outputs
    // Only 8-bit pixels are wanted (a PIC, PPM or PNG file): they are quantised as each row is
    // resolved, into RenderResult::bytes, and no floating-point image is kept (12 MB of memory
    // first touched at 1024x1024, which costs most on a machine whose memory was just freed).
    bool bytePixels = false;
    int ambientLevels = 0;               // d: depths below this gather distributed ambient rays
    int ambientRays = 16;                // D
    double ambientCacheThreshold = 0.0;  // T: 0 = no cache
    unsigned seed = 1;
    int threads = 0;  // 0 = all cores
    // Only pixel rows [firstRow, firstRow + rowCount) are rendered and kept (rowCount 0: every
    // row). The bands of rows that hold them are traced whole, as a render of the whole image
    // traces them, so those rows come out the same (a tile, --tile and --crop).
    int firstRow = 0, rowCount = 0;
};

}  // namespace sfft
