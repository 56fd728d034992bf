// Four doubles side by side (GCC's vector extensions), for tests of four rays or four shapes at
// once: each operation rounds as the scalar one does (no fused multiply-adds are formed, see
// CMakeLists.txt), so a lane holds what the scalar code computes. The functions that use them
// are built for AVX2 and for plain SSE2 (target_clones) and pick one as the program starts.
#pragma once

#include <algorithm>
#include <cmath>

#include "geometry/ray.h"

namespace sfft {

using Lanes = double __attribute__((vector_size(32)));
using LaneMask = long long __attribute__((vector_size(32)));  // what comparing Lanes gives

// The stable quadratic formula's q = -b - copysign(sqrt(disc), b), lane by lane (the sign of
// a -0.0 or NaN b included, as std::copysign takes it). Written to *q: a vector returned by
// value would cross the two targets' ABIs.
[[gnu::always_inline]] inline void StableQ(const Lanes& b, const Lanes& disc, Lanes* q) {
    Lanes root;
    for (int j = 0; j < 4; ++j) root[j] = std::sqrt(disc[j]);
    const LaneMask bit = LaneMask{} + static_cast<long long>(0x8000000000000000ull);
    const Lanes signedRoot = reinterpret_cast<Lanes>((reinterpret_cast<LaneMask>(root) & ~bit) |
                                                     (reinterpret_cast<LaneMask>(b) & bit));
    *q = -b - signedRoot;
}

// Queries [first, first + 4) of `count` in lanes; lanes past the last query repeat it.
struct QueryLanes {
    Lanes ox, oy, oz, dx, dy, dz, tMin, tMax;
    LaneMask fromSurface;
};
[[gnu::always_inline]] inline QueryLanes LoadQueryLanes(const RootQuery* queries, int first,
                                                        int count) {
    QueryLanes l;
    for (int j = 0; j < 4; ++j) {
        const RootQuery& q = queries[std::min(first + j, count - 1)];
        l.ox[j] = q.ray->org.x;
        l.oy[j] = q.ray->org.y;
        l.oz[j] = q.ray->org.z;
        l.dx[j] = q.ray->dir.x;
        l.dy[j] = q.ray->dir.y;
        l.dz[j] = q.ray->dir.z;
        l.tMin[j] = q.tMin;
        l.tMax[j] = q.tMax;
        l.fromSurface[j] = q.fromSurface ? -1 : 0;
    }
    return l;
}

}  // namespace sfft
