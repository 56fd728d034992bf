// Spheres (SFF object 1): analytic, with the stable discriminant of Haines et al.
// (Ray Tracing Gems, ch. 7).
#pragma once

#include "geometry/ray.h"

namespace sfft {

struct Sphere {
    Vec3 center;
    double radius;
};

Bounds3 SphereBounds(const Sphere& s);
// Both crossings of the line, or none.
Roots SphereRoots(const Sphere& s, const Ray& ray);
// NearestRoot(SphereRoots(s, ray), ...), with the same result, for the intersection callbacks:
// it skips the division for the roots the bounds rule out, which most tests of a sphere behind
// the current hit are.
bool SphereNearestRoot(const Sphere& s, const Ray& ray, double tMin, double tMax, bool fromSurface,
                       double* t);
// SphereNearestRoot for `count` rays at once, hit[i] and t[i] for queries[i], four at a time in
// vector lanes with the same roundings (as ConeNearestRoots).
void SphereNearestRoots(const Sphere& s, int count, const RootQuery* queries, bool* hit, double* t);
Vec3 SphereNormal(const Sphere& s, const Vec3& p);

// Up to eight spheres side by side (structure of arrays), for the test that rules out all of a
// cluster's spheres lying wholly outside a ray's interval at once.
struct SphereBlock {
    static constexpr int kSize = 8;
    int count = 0;
    double x[kSize] = {}, y[kSize] = {}, z[kSize] = {}, r2[kSize] = {};
};
void AddToBlock(const Sphere& s, SphereBlock* block);
// Bit m set for each member m that SphereNearestRoot (with fromSurface false) does not rule
// out before its square root: those whose line misses the sphere and those wholly outside
// (tMin, tMax); they stay ruled out for any smaller tMax.
unsigned SphereBlockCandidates(const SphereBlock& block, const Ray& ray, double tMin, double tMax);

}  // namespace sfft
