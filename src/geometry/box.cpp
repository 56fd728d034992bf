#include "geometry/box.h"

#include <cmath>

namespace sfft {

Bounds3 BoxBounds(const Box& b) {
    return {b.center - b.halfSize, b.center + b.halfSize};
}

Roots BoxRoots(const Box& b, const Ray& ray) {
    Roots roots;
    const Vec3 o = ray.org - b.center;
    double tEnter = -std::numeric_limits<double>::infinity();
    double tExit = std::numeric_limits<double>::infinity();
    for (int axis = 0; axis < 3; ++axis) {
        const double d = ray.dir[axis];
        if (d == 0.0) {
            if (std::abs(o[axis]) > b.halfSize[axis]) return roots;
            continue;
        }
        const double inv = 1.0 / d;
        double t0 = (-b.halfSize[axis] - o[axis]) * inv;
        double t1 = (b.halfSize[axis] - o[axis]) * inv;
        if (t0 > t1) std::swap(t0, t1);
        tEnter = std::max(tEnter, t0);
        tExit = std::min(tExit, t1);
    }
    if (tEnter > tExit) return roots;
    roots.count = 2;
    roots.t[0] = tEnter;
    roots.t[1] = tExit;
    return roots;
}

Vec3 BoxNormal(const Box& b, const Vec3& p) {
    const Vec3 q = p - b.center;
    int axis = 0;
    double best = -1.0;
    for (int i = 0; i < 3; ++i) {
        const double d = std::abs(std::abs(q[i]) - b.halfSize[i]) / b.halfSize[i];
        if (best < 0.0 || d < best) {
            best = d;
            axis = i;
        }
    }
    Vec3 n(0.0);
    n[axis] = q[axis] >= 0.0 ? 1.0 : -1.0;
    return n;
}

}  // namespace sfft
