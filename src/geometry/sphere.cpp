#include "geometry/sphere.h"

#include <cmath>
#include <cstring>

#include "geometry/lanes.h"
#include "util/roundoff.h"

namespace sfft {

Bounds3 SphereBounds(const Sphere& s) {
    return {s.center - Vec3(s.radius), s.center + Vec3(s.radius)};
}

namespace {

// What both entry points share: b = f.d (half the linear coefficient, |dir| = 1),
// c = |f|^2 - r^2 and q = -b - sign(b) sqrt(disc), the discriminant computed as r^2 - |f - b d|^2
// so that it does not cancel for small spheres far away. False when the line misses.
struct SphereQuadratic {
    double b, c, q;
};

bool SolveSphere(const Sphere& s, const Vec3& f, double b, const Ray& ray, SphereQuadratic* out) {
    const Vec3 g = f - b * ray.dir;
    const double r2 = s.radius * s.radius;
    const double disc = r2 - glm::dot(g, g);
    if (!(disc >= 0.0)) return false;
    *out = {b, glm::dot(f, f) - r2, -b - std::copysign(std::sqrt(disc), b)};
    return true;
}

// The stable roots q and c / q, in order.
Roots RootsOf(const SphereQuadratic& quad) {
    Roots roots;
    roots.count = 2;
    roots.t[0] = quad.q;
    roots.t[1] = (quad.q != 0.0) ? quad.c / quad.q : 0.0;
    if (roots.t[0] > roots.t[1]) std::swap(roots.t[0], roots.t[1]);
    return roots;
}

}  // namespace

Roots SphereRoots(const Sphere& s, const Ray& ray) {
    const Vec3 f = ray.org - s.center;
    SphereQuadratic quad;
    return SolveSphere(s, f, glm::dot(f, ray.dir), ray, &quad) ? RootsOf(quad) : Roots{};
}

bool SphereNearestRoot(const Sphere& s, const Ray& ray, double tMin, double tMax, bool fromSurface,
                       double* t) {
    const Vec3 f = ray.org - s.center;
    const double b = glm::dot(f, ray.dir);
    // Both roots on one side of (tMin, tMax), decided without the square root: when the chord's
    // midpoint -b lies beyond tMax (before tMin) and the point at tMax (tMin) is outside the
    // sphere. Where spheres overlap (shells) most tests end here: spheres behind the current hit,
    // and behind the origin of a ray leaving the surface they crowd. The margin is far above the
    // rounding of |f + edge d|^2; an infinite tMax never passes -b > tMax.
    if (!fromSurface && (-b > tMax || -b < tMin)) {
        const double edge = -b > tMax ? tMax : tMin;
        const Vec3 atEdge = f + edge * ray.dir;
        const double margin = kRoundoff * (glm::dot(f, f) + edge * edge);
        if (glm::dot(atEdge, atEdge) - s.radius * s.radius > margin) return false;
    }
    SphereQuadratic quad;
    if (!SolveSphere(s, f, b, ray, &quad)) return false;
    // With the centre ahead (b < 0) q > 0 is the far root and c / q the near one. Both lie at or
    // beyond tMax when c >= tMax q, with a margin far above the rounding of the division.
    if (!fromSurface && quad.b < 0.0 &&
        (quad.q <= tMin || quad.c >= tMax * quad.q * (1.0 + kRoundoff)))
        return false;
    return NearestRoot(RootsOf(quad), tMin, tMax, fromSurface, t);
}

// SphereNearestRoot's steps side by side, its shortcuts and SolveSphere's test as masks.
__attribute__((target_clones("avx2", "default"))) void SphereNearestRoots(const Sphere& s,
                                                                          int count,
                                                                          const RootQuery* queries,
                                                                          bool* hit, double* t) {
    const double r2 = s.radius * s.radius;
    for (int first = 0; first < count; first += 4) {
        const QueryLanes l = LoadQueryLanes(queries, first, count);
        const Lanes fx = l.ox - s.center.x, fy = l.oy - s.center.y, fz = l.oz - s.center.z;
        const Lanes b = fx * l.dx + fy * l.dy + fz * l.dz, ff = fx * fx + fy * fy + fz * fz;
        // Both roots on one side of (tMin, tMax), without the square root.
        const LaneMask beyond = -b > l.tMax, before = -b < l.tMin;
        const Lanes edge = beyond ? l.tMax : l.tMin;
        const Lanes ax = fx + edge * l.dx, ay = fy + edge * l.dy, az = fz + edge * l.dz;
        const LaneMask outside =
            ~l.fromSurface & (beyond | before) &
            ((ax * ax + ay * ay + az * az) - r2 > kRoundoff * (ff + edge * edge));
        // SolveSphere.
        const Lanes gx = fx - b * l.dx, gy = fy - b * l.dy, gz = fz - b * l.dz;
        const Lanes disc = r2 - (gx * gx + gy * gy + gz * gz);
        const LaneMask solved = disc >= 0.0;
        const Lanes c = ff - r2;
        Lanes q;
        StableQ(b, solved ? disc : Lanes{}, &q);
        // Both roots at or beyond tMax, or the far one before tMin.
        const LaneMask past =
            ~l.fromSurface & (b < 0.0) & ((q <= l.tMin) | (c >= l.tMax * q * (1.0 + kRoundoff)));
        // RootsOf.
        const Lanes other = q != 0.0 ? c / q : Lanes{};
        const LaneMask swapped = q > other;
        const Lanes low = swapped ? other : q, high = swapped ? q : other;
        const LaneMask tested = ~outside & solved & ~past;
        for (int j = 0; j < std::min(4, count - first); ++j) {
            const RootQuery& query = queries[first + j];
            hit[first + j] = tested[j] && NearestRoot(Roots{2, {low[j], high[j]}}, query.tMin,
                                                      query.tMax, query.fromSurface, &t[first + j]);
        }
    }
}

Vec3 SphereNormal(const Sphere& s, const Vec3& p) {
    return (p - s.center) / s.radius;
}

void AddToBlock(const Sphere& s, SphereBlock* block) {
    const int m = block->count++;
    block->x[m] = s.center.x;
    block->y[m] = s.center.y;
    block->z[m] = s.center.z;
    block->r2[m] = s.radius * s.radius;
}

// Four members at a time, in the arithmetic of SphereNearestRoot's first test (no fused
// multiply-adds: the same roundings), with AVX2 where the processor has it.
__attribute__((target_clones("avx2", "default"))) unsigned SphereBlockCandidates(
    const SphereBlock& block, const Ray& ray, double tMin, double tMax) {
    const Lanes ox = Lanes{} + ray.org.x, oy = Lanes{} + ray.org.y, oz = Lanes{} + ray.org.z;
    const Lanes dx = Lanes{} + ray.dir.x, dy = Lanes{} + ray.dir.y, dz = Lanes{} + ray.dir.z;
    const Lanes lo = Lanes{} + tMin, hi = Lanes{} + tMax;
    unsigned rejected = 0;
    for (int h = 0; h < SphereBlock::kSize; h += 4) {
        Lanes cx, cy, cz, r2;
        std::memcpy(&cx, block.x + h, sizeof cx);
        std::memcpy(&cy, block.y + h, sizeof cy);
        std::memcpy(&cz, block.z + h, sizeof cz);
        std::memcpy(&r2, block.r2 + h, sizeof r2);
        const Lanes fx = ox - cx, fy = oy - cy, fz = oz - cz;
        const Lanes b = fx * dx + fy * dy + fz * dz, mid = -b;
        const LaneMask beyond = mid > hi, before = mid < lo;
        const Lanes edge = beyond ? hi : lo;
        const Lanes ax = fx + edge * dx, ay = fy + edge * dy, az = fz + edge * dz;
        const Lanes margin = kRoundoff * ((fx * fx + fy * fy + fz * fz) + edge * edge);
        // And SolveSphere's own test: the line misses (the same arithmetic, so the same answer).
        const Lanes gx = fx - b * dx, gy = fy - b * dy, gz = fz - b * dz;
        const LaneMask misses = !(r2 - (gx * gx + gy * gy + gz * gz) >= 0.0);
        const LaneMask out =
            ((beyond | before) & ((ax * ax + ay * ay + az * az) - r2 > margin)) | misses;
        for (int k = 0; k < 4; ++k) rejected |= static_cast<unsigned>(out[k] & 1) << (h + k);
    }
    return ~rejected & ((1u << block.count) - 1u);
}

}  // namespace sfft
