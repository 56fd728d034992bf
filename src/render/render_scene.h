// What the integrator renders: the shapes in camera-relative coordinates (the eye at the
// origin, geometry/shapes.h) and the shading data they name. Built from a Scene by
// BuildRenderScene.
#pragma once

#include <vector>

#include "geometry/shapes.h"
#include "render/compatibility.h"
#include "scene/scene.h"

namespace sfft {

struct RenderScene : ShapeSet {
    Vec3 worldOrigin{0.0};  // world position of the render frame's origin (the eye)
    Camera camera;          // in the render frame
    Rgb background{0.0}, ambient{0.0};
    std::vector<Light> lights;  // positions in the render frame
    std::vector<Surface> surfaces;
    std::vector<std::vector<int>> textureChains;  // indices into the Scene's textures
    CompatibilityPolicy compat;                   // the policy it was built under
};

struct BuildOptions {
    CompatibilityPolicy compat;
    // Bicubic patches: 0 = exact intersection; otherwise triangles, this many per patch edge
    // (or, when `patchChordError` > 0, as many as keep the chord error under it).
    int patchRate = 0;
    double patchChordError = 0.0;
};

// Turns a scene description into render primitives. Throws InputError for what cannot be
// rendered yet; warns about skipped degenerate primitives.
RenderScene BuildRenderScene(const Scene& scene, const BuildOptions& options, Warnings* warnings);

}  // namespace sfft
