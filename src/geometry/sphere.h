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
Vec3 SphereNormal(const Sphere& s, const Vec3& p);

}  // namespace sfft
