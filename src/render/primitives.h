// Intersection and normals of every render primitive in the render frame, in double precision:
// plain and transformed quadrics, mesh-backed polygons and triangles, and groups (CSG trees and
// lists). Embree finds plain primitives itself; the rest goes through IntersectComplex.
#pragma once

#include "geometry/csg.h"
#include "render/render_scene.h"

namespace sfft {

struct Hit {
    double t = 0.0;
    int prim = -1;             // the surface hit (a group's leaf, not the group)
    float u = 0.0f, v = 0.0f;  // barycentrics on triangles
    bool flip = false;         // the prim's normal faces into the solid here (CSG difference)
    int top = -1;              // the primitive Embree found: the group, or prim itself
    Vec3 normal{0.0};          // the outward normal, where the primitive computed it (text)
};

Bounds3 PrimBounds(const RenderScene& scene, int prim);

// The crossings of a non-group primitive with the line of the ray beyond tMin, in order, each
// classified entering or leaving by the sign of its normal against the ray (as the reference
// classifies CSG hits, open surfaces included). When the ray starts on this primitive
// (`fromSurface`), its own start point is not a crossing.
std::vector<Crossing> PrimCrossings(const RenderScene& scene, int prim, const Ray& ray, double tMin,
                                    bool fromSurface);

// Whether the primitive crosses the ray within (tMin, tMax), as the occlusion test of its user
// geometry decides (`source`: the primitive the ray leaves from); plain quadrics allocate
// nothing.
bool PrimBlocks(const RenderScene& scene, int prim, const Ray& ray, double tMin, double tMax,
                int source);

// The crossings of node `node` of a group (a leaf, a list or a CSG node) beyond tMin, in order.
// `source` is the primitive the ray leaves from (-1 for none).
std::vector<Crossing> GroupCrossings(const RenderScene& scene, const Group& group, int node,
                                     const Ray& ray, double tMin, int source);

// The primitive's own unit normal at p (before any CSG flip or facing the ray).
Vec3 PrimNormal(const RenderScene& scene, int prim, const Vec3& p, float u, float v);

// The nearest hit in (tMin, tMax) on a complex primitive (a transformed quadric or a group).
// `source` is the primitive the ray leaves from (-1 for none). On a group with an
// RtraceCsgShading, the hit's prim is the alias shaded as the reference shades it.
bool IntersectComplex(const RenderScene& scene, int prim, const Ray& ray, double tMin, double tMax,
                      int source, Hit* hit);

}  // namespace sfft
