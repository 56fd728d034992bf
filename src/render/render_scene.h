// What the integrator renders: primitives in camera-relative coordinates (the eye at the
// origin), with the shading data each needs. Built from a Scene by BuildRenderScene.
#pragma once

#include <array>
#include <cstdint>
#include <glm/vec3.hpp>
#include <map>
#include <memory>
#include <utility>
#include <vector>

#include "geometry/box.h"
#include "geometry/cone.h"
#include "geometry/csg_rtrace.h"
#include "geometry/patch.h"
#include "geometry/sphere.h"
#include "geometry/text3d.h"
#include "scene/scene.h"

namespace sfft {

enum class PrimKind : std::uint8_t { Sphere, Box, Cone, Polygon, Triangle, Glyph, Patch, Group };

struct Prim {
    PrimKind kind;
    int index;    // into the array of its kind (groups: into RenderScene::groups)
    int surface;  // -1: per-vertex surfaces (triangles); inherited ones already resolved
    double refraction;
    int transform = -1;  // quadrics: into RenderScene::transforms (object to render frame)
    int group = -1;      // the CSG tree or list this primitive belongs to, or -1
    int textures = -1;   // into RenderScene::textureChains, or -1 for none
    // --compat=rtrace: this primitive is `base` shaded with the surface, refraction and
    // textures the reference gives some of its CSG hits (RtraceCsgShading); -1 otherwise.
    int base = -1;
};

// An object-to-render-frame transformation and its inverse.
struct Transform {
    Mat4 toRender, fromRender;
    double orientation;  // sign of the linear part's determinant: normals flip when negative
};

// CSG trees and lists, evaluated as one primitive each.
struct GroupNode {
    enum class Kind { Leaf, Csg, List } kind = Kind::Leaf;
    CsgOp op = CsgOp::Union;
    std::vector<int> left, right;  // child nodes; a list's members are in `left`
    int prim = -1;                 // leaves
};

// --compat=rtrace: the reference's binary tree of a CSG group, to shade each hit with what the
// tree path the reference records for it inherits (geometry/csg_rtrace.h).
struct RtraceCsgShading {
    std::vector<RtraceCsgNode> nodes;  // leaves' lists are the crossings of `leafNode`
    int root = -1;
    std::vector<int> leafNode;   // per leaf list: the group node (a leaf or a list)
    std::vector<int> inherits;   // per CSG node: what a walk stopping there inherits (an id)
    std::vector<Bounds3> boxes;  // per node: its box as the reference makes it
    // (leaf primitive, id) -> the primitive shaded as such a hit of that leaf, where it
    // differs from the leaf itself.
    std::map<std::pair<int, int>, int> alias;
};

struct Group {
    int prim = -1;  // the group's own primitive
    int root = -1;  // node index
    std::vector<GroupNode> nodes;
    Bounds3 bounds;
    std::shared_ptr<const RtraceCsgShading> rtrace;  // --compat=rtrace, where it matters
};

// Triangles for Embree's native meshes, in float, with the primitive each belongs to.
struct TriangleMesh {
    // Built with room for one more (capacity > size): Embree shares this buffer and reads its
    // last vertex with a 16-byte load.
    std::vector<glm::vec3> vertices;
    std::vector<std::array<std::uint32_t, 3>> indices;
    std::vector<int> prim;
};

struct SmoothTriangle {
    std::array<Vec3, 3> normal;  // unit vertex normals
    std::array<int, 3> surface;  // per-vertex surfaces when the prim's surface is -1
};

struct RenderScene {
    Vec3 worldOrigin{0.0};  // world position of the render frame's origin (the eye)
    Camera camera;          // in the render frame
    Rgb background{0.0}, ambient{0.0};
    std::vector<Light> lights;  // positions in the render frame
    std::vector<Surface> surfaces;

    std::vector<Prim> prims;
    std::vector<Transform> transforms;
    std::vector<Group> groups;
    // Primitives Embree sees as one user primitive each beyond the plain quadrics: quadrics
    // with a transformation, and groups.
    std::vector<int> complexPrims;
    std::vector<std::vector<int>> textureChains;  // indices into the Scene's textures
    std::vector<Sphere> spheres;
    std::vector<Box> boxes;
    std::vector<Cone> cones;
    std::vector<GlyphPrism> glyphs;  // text3d, one prism per character, in the render frame
    std::vector<Patch> patches;      // bicubic patches, in the render frame
    std::vector<int> spherePrim, boxPrim, conePrim;
    std::vector<Vec3> polygonNormals;  // per polygon prim
    // Per polygon prim: its first triangle in polygonMesh and how many it has. Smooth
    // triangle i is triangle i of triangleMesh.
    std::vector<std::array<int, 2>> polygonTriangles;
    std::vector<SmoothTriangle> smoothTriangles;
    TriangleMesh polygonMesh;   // flat-shaded polygons
    TriangleMesh triangleMesh;  // triangles with interpolated normals
};

struct BuildOptions {
    // Reproduce the reference's defects that change pictures (docs/format-notes.md): a
    // polygon parallel to the z axis at exactly 45 degrees to x and y projects onto a line in
    // its inside test, so the reference never hits it; CSG hits are shaded with what the tree
    // path the reference records for them inherits.
    bool rtraceCompatible = false;
    // rtrace b2: leave out polygons and triangles that face away from the view direction.
    bool cullBackfacesAtRead = false;
    // Bicubic patches: 0 = exact intersection; otherwise triangles, this many per patch edge
    // (or, when `patchChordError` > 0, as many as keep the chord error under it).
    int patchRate = 0;
    double patchChordError = 0.0;
};

// Turns a scene description into render primitives. Throws InputError for what cannot be
// rendered yet; warns about skipped degenerate primitives.
RenderScene BuildRenderScene(const Scene& scene, const BuildOptions& options, Warnings* warnings);

}  // namespace sfft
