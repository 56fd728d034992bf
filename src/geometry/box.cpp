#include "geometry/box.h"

#include <cmath>

#include "geometry/lanes.h"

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

// BoxRoots's slabs side by side: an axis the direction does not move along is skipped, or rules
// the line out, lane by lane; std::max and std::min as their comparisons pick.
__attribute__((target_clones("avx2", "default"))) void BoxNearestRoots(const Box& b, int count,
                                                                       const RootQuery* queries,
                                                                       bool* hit, double* t) {
    for (int first = 0; first < count; first += 4) {
        const QueryLanes l = LoadQueryLanes(queries, first, count);
        const Lanes o[3] = {l.ox - b.center.x, l.oy - b.center.y, l.oz - b.center.z};
        const Lanes d[3] = {l.dx, l.dy, l.dz};
        Lanes tEnter = Lanes{} - std::numeric_limits<double>::infinity();
        Lanes tExit = Lanes{} + std::numeric_limits<double>::infinity();
        LaneMask missed = LaneMask{};
        for (int axis = 0; axis < 3; ++axis) {
            const double half = b.halfSize[axis];
            const LaneMask still = d[axis] == 0.0;
            missed |= still & ((o[axis] < 0.0 ? -o[axis] : o[axis]) > half);
            const Lanes inv = 1.0 / d[axis];
            const Lanes t0 = (-half - o[axis]) * inv, t1 = (half - o[axis]) * inv;
            const LaneMask swapped = t0 > t1;
            const Lanes near = swapped ? t1 : t0, far = swapped ? t0 : t1;
            tEnter = still ? tEnter : (tEnter < near ? near : tEnter);
            tExit = still ? tExit : (far < tExit ? far : tExit);
        }
        const LaneMask crossed = ~missed & ~(tEnter > tExit);
        for (int j = 0; j < std::min(4, count - first); ++j) {
            const RootQuery& query = queries[first + j];
            hit[first + j] =
                crossed[j] && NearestRoot(Roots{2, {tEnter[j], tExit[j]}}, query.tMin, query.tMax,
                                          query.fromSurface, &t[first + j]);
        }
    }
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
