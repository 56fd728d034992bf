// Triangles in double precision (Moeller-Trumbore), for the few places that test a given
// triangle directly rather than through Embree's meshes.
#pragma once

#include "geometry/ray.h"

namespace sfft {

struct TriangleHit {
    double t, u, v;  // u weights the second vertex, v the third (Embree's convention)
};

bool IntersectTriangle(const Vec3& a, const Vec3& b, const Vec3& c, const Ray& ray,
                       TriangleHit* hit);

}  // namespace sfft
