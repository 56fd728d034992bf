// Open truncated cones and cylinders (SFF object 4): base, base radius, apex, apex radius,
// with no caps. Solved in the cone's own frame, relative to its base point.
#pragma once

#include "geometry/ray.h"

namespace sfft {

struct Cone {
    Vec3 base;
    Vec3 u, v, w;  // orthonormal frame; w runs from base to apex
    double height;
    double baseRadius;
    double slope;  // radius change per unit of height (<= 0)
    Vec3 middle;   // of the axis, where ConeRoots solves from
};

Cone MakeCone(const Vec3& base, double baseRadius, const Vec3& apex, double apexRadius);
Bounds3 ConeBounds(const Cone& c);
// Crossings of the infinite quadric that lie between the base and apex planes.
Roots ConeRoots(const Cone& c, const Ray& ray);
// NearestRoot(ConeRoots(c, ray), ...), with the same result, for the intersection callbacks:
// a line that passes the axis farther than the wider rim is ruled out without solving the
// cone, as most that Embree's box lets through past a thin slanted cylinder are.
bool ConeNearestRoot(const Cone& c, const Ray& ray, double tMin, double tMax, bool fromSurface,
                     double* t);
// ConeNearestRoot for `count` rays at once, hit[i] and t[i] for queries[i]: four at a time in
// vector lanes (AVX2 where the processor has it) with the same operations in the same order, so
// the same roundings, as the single ray's test.
void ConeNearestRoots(const Cone& c, int count, const RootQuery* queries, bool* hit, double* t);
Vec3 ConeNormal(const Cone& c, const Vec3& p);

}  // namespace sfft
