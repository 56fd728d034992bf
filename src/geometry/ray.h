// Rays and bounds in double precision. The renderer works relative to the eye, and every
// analytic intersector works relative to its object's own reference point, so precision does
// not degrade with distance from the origin.
#pragma once

#include <algorithm>
#include <glm/geometric.hpp>
#include <glm/vec3.hpp>
#include <limits>

namespace sfft {

using Vec3 = glm::dvec3;

struct Ray {
    Vec3 org;
    Vec3 dir;  // unit length
};

struct Bounds3 {
    Vec3 lower{std::numeric_limits<double>::infinity()};
    Vec3 upper{-std::numeric_limits<double>::infinity()};

    void Extend(const Vec3& p) {
        lower = glm::min(lower, p);
        upper = glm::max(upper, p);
    }
};

// Up to two ray parameters where a line crosses a closed or open surface, in increasing order.
struct Roots {
    int count = 0;
    double t[2] = {0.0, 0.0};
};

// The nearest root in (tMin, tMax). When the ray starts on this very surface (`fromSurface`),
// the root nearest zero is the start point itself and is dropped.
inline bool NearestRoot(const Roots& roots, double tMin, double tMax, bool fromSurface, double* t) {
    int first = 0;
    if (fromSurface && roots.count == 2)
        first = std::abs(roots.t[0]) <= std::abs(roots.t[1]) ? 1 : 0;
    else if (fromSurface)
        return false;
    for (int i = first; i < roots.count; ++i) {
        if (fromSurface && i != first) break;
        if (roots.t[i] > tMin && roots.t[i] < tMax) {
            *t = roots.t[i];
            return true;
        }
    }
    return false;
}

// One ray's question to a shape, as NearestRoot's arguments: for the tests of many rays at once.
struct RootQuery {
    const Ray* ray;
    double tMin, tMax;
    bool fromSurface;
};

}  // namespace sfft
