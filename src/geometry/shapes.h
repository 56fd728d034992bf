// The shape layer: every render primitive in the render frame (plain and transformed quadrics,
// mesh-backed polygons and triangles, glyphs, patches, and groups: CSG trees and lists), and
// their intersection, crossings, bounds and normals in double precision. Embree finds plain
// primitives itself; the rest goes through IntersectPrim.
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
#include "geometry/csg.h"
#include "geometry/csg_rtrace.h"
#include "geometry/patch.h"
#include "geometry/sphere.h"
#include "geometry/text3d.h"

namespace sfft {

enum class PrimKind : std::uint8_t { Sphere, Box, Cone, Polygon, Triangle, Glyph, Patch, Group };

struct Prim {
    PrimKind kind;
    int index;    // into the array of its kind (groups: into ShapeSet::groups)
    int surface;  // -1: per-vertex surfaces (triangles); inherited ones already resolved
    double refraction;
    int transform = -1;  // quadrics: into ShapeSet::transforms (object to render frame)
    int group = -1;      // the CSG tree or list this primitive belongs to, or -1
    int textures = -1;   // into RenderScene::textureChains, or -1 for none
    // Its surface lets no light through (no Kt), so no ray leaving it from outside can enter it
    // (SkipsSource).
    bool opaque = false;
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

// Every shape of a scene in the render frame (the eye at the origin): what the accelerator
// finds and the integrator's queries intersect. A primitive names what shades it (its surface,
// refraction and textures) by indices into the render scene built with it.
struct ShapeSet {
    std::vector<Prim> prims;
    std::vector<Transform> transforms;
    std::vector<Group> groups;
    // The complex primitives, one user primitive each for the accelerator beside the plain
    // quadrics and the meshes: transformed quadrics, glyphs, exact patches and groups.
    std::vector<int> complexPrims;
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
    // Rays never meet polygons and triangles outside groups from behind (MeshFacesAway).
    bool oneSidedMeshes = false;
};

struct Hit {
    double t = 0.0;
    int prim = -1;             // the surface hit (a group's leaf, not the group)
    float u = 0.0f, v = 0.0f;  // barycentrics on triangles
    bool flip = false;         // the prim's normal faces into the solid here (CSG difference)
    int top = -1;              // the primitive Embree found: the group, or prim itself
    Vec3 normal{0.0};          // the outward normal, where the primitive computed it (text)
};

Bounds3 PrimBounds(const ShapeSet& shapes, int prim);

bool IsMesh(PrimKind kind);

// Whether a mesh primitive faces away from a ray going along `dir`: a polygon whose normal, a
// triangle whose three vertex normals, point along it.
bool MeshFacesAway(const ShapeSet& shapes, int prim, const Vec3& dir);

// The unit face normal of a mesh primitive, zero for other primitives: what a ray leaving it is
// offset along (SpawnRay). A smooth triangle's, from its vertices as the mesh holds them.
inline Vec3 MeshFaceNormal(const ShapeSet& shapes, int prim) {
    const Prim& p = shapes.prims[prim];
    if (p.kind == PrimKind::Polygon) return shapes.polygonNormals[p.index];
    if (p.kind != PrimKind::Triangle) return Vec3(0.0);
    const auto& idx = shapes.triangleMesh.indices[p.index];
    const auto& vx = shapes.triangleMesh.vertices;
    return glm::normalize(
        glm::cross(Vec3(vx[idx[1]]) - Vec3(vx[idx[0]]), Vec3(vx[idx[2]]) - Vec3(vx[idx[0]])));
}

// The crossings of a non-group primitive with the line of the ray beyond tMin, in order, each
// classified entering or leaving by the sign of its normal against the ray (as the reference
// classifies CSG hits, open surfaces included). When the ray starts on this primitive
// (`fromSurface`), its own start point is not a crossing.
std::vector<Crossing> PrimCrossings(const ShapeSet& shapes, int prim, const Ray& ray, double tMin,
                                    bool fromSurface);

// Whether the primitive crosses the ray within (tMin, tMax), as the occlusion test of its user
// geometry decides (`source`: the primitive the ray leaves from); plain quadrics allocate
// nothing.
bool PrimBlocks(const ShapeSet& shapes, int prim, const Ray& ray, double tMin, double tMax,
                int source);

// The crossings of node `node` of a group (a leaf, a list or a CSG node) beyond tMin, in order.
// `source` is the primitive the ray leaves from (-1 for none).
std::vector<Crossing> GroupCrossings(const ShapeSet& shapes, const Group& group, int node,
                                     const Ray& ray, double tMin, int source);

// The primitive's own unit normal at p (before any CSG flip or facing the ray).
Vec3 PrimNormal(const ShapeSet& shapes, int prim, const Vec3& p, float u, float v);

// The nearest hit in (tMin, tMax) on any primitive outside groups, as an aggregate finds it: the
// user geometry of the complex ones (transformed quadrics, glyphs, patches, groups) and the
// brute-force aggregate. `source` is the primitive the ray leaves from (-1 for none); a mesh is
// never met again by a ray leaving it. On a group the hit's prim is the leaf (with an
// RtraceCsgShading, the alias shaded as the reference shades it) and `top` the group.
bool IntersectPrim(const ShapeSet& shapes, int prim, const Ray& ray, double tMin, double tMax,
                   int source, Hit* hit);

}  // namespace sfft
