#include "render/coverage.h"

#include <algorithm>
#include <cmath>

#include "geometry/shapes.h"

namespace sfft {

namespace {

// Beyond this many top-level primitives the projection costs more than it can save (their
// rectangles cover the image anyway).
constexpr size_t kMaxProjected = 1 << 16;
// Corners added around each rectangle: for the jitter of a corner ray (half a pixel) and far
// more than any rounding of the projection.
constexpr double kPadCorners = 2.0;

}  // namespace

EyeCoverage::EyeCoverage(const RenderScene& scene, const CameraModel& camera, int width,
                         int height) {
    if (camera.HasAperture() || scene.prims.size() > kMaxProjected) return;
    tilesX_ = (width >> kTileShift) + 1;
    const int tilesY = (height >> kTileShift) + 1;
    tiles_.assign(static_cast<size_t>(tilesX_) * tilesY, 0);
    rowTiles_.assign(static_cast<size_t>(tilesY), 0);
    for (size_t i = 0; i < scene.prims.size(); ++i) {
        if (scene.prims[i].group >= 0) continue;  // within its group's bounds
        const Bounds3 b = PrimBounds(scene, static_cast<int>(i));
        double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
        int inFront = 0;
        for (int corner = 0; corner < 8; ++corner) {
            const Vec3 p(corner & 1 ? b.upper.x : b.lower.x, corner & 2 ? b.upper.y : b.lower.y,
                         corner & 4 ? b.upper.z : b.lower.z);
            double x, y;
            if (!camera.Project(p, &x, &y)) continue;
            ++inFront;
            x0 = std::min(x0, x);
            x1 = std::max(x1, x);
            y0 = std::min(y0, y);
            y1 = std::max(y1, y);
        }
        if (inFront == 0) continue;  // wholly behind the eye
        if (inFront < 8 || !std::isfinite(x0 + x1 + y0 + y1)) {
            tiles_.clear();  // around the eye plane: its rectangle has no bounds
            return;
        }
        x0 = std::max(x0 - kPadCorners, 0.0);
        y0 = std::max(y0 - kPadCorners, 0.0);
        x1 = std::min(x1 + kPadCorners, static_cast<double>(width));
        y1 = std::min(y1 + kPadCorners, static_cast<double>(height));
        if (x0 > x1 || y0 > y1) continue;  // off the image
        const int tx0 = static_cast<int>(x0) >> kTileShift,
                  tx1 = static_cast<int>(x1) >> kTileShift;
        const int ty0 = static_cast<int>(y0) >> kTileShift,
                  ty1 = static_cast<int>(y1) >> kTileShift;
        for (int ty = ty0; ty <= ty1; ++ty) {
            std::fill(tiles_.begin() + static_cast<long>(ty) * tilesX_ + tx0,
                      tiles_.begin() + static_cast<long>(ty) * tilesX_ + tx1 + 1, 1);
            rowTiles_[static_cast<size_t>(ty)] = 1;
        }
    }
    everything_ = false;
}

}  // namespace sfft
