#include "geometry/sphere.h"

#include <emmintrin.h>

#include <cmath>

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
        const double margin = 1e-12 * (glm::dot(f, f) + edge * edge);
        if (glm::dot(atEdge, atEdge) - s.radius * s.radius > margin) return false;
    }
    SphereQuadratic quad;
    if (!SolveSphere(s, f, b, ray, &quad)) return false;
    // With the centre ahead (b < 0) q > 0 is the far root and c / q the near one. Both lie at or
    // beyond tMax when c >= tMax q, with a margin far above the rounding of the division.
    if (!fromSurface && quad.b < 0.0 && (quad.q <= tMin || quad.c >= tMax * quad.q * (1.0 + 1e-12)))
        return false;
    return NearestRoot(RootsOf(quad), tMin, tMax, fromSurface, t);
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

unsigned SphereBlockCandidates(const SphereBlock& block, const Ray& ray, double tMin, double tMax) {
    // Two members at a time (SSE2), in the arithmetic of SphereNearestRoot's first test.
    const __m128d ox = _mm_set1_pd(ray.org.x), oy = _mm_set1_pd(ray.org.y),
                  oz = _mm_set1_pd(ray.org.z), dx = _mm_set1_pd(ray.dir.x),
                  dy = _mm_set1_pd(ray.dir.y), dz = _mm_set1_pd(ray.dir.z), lo = _mm_set1_pd(tMin),
                  hi = _mm_set1_pd(tMax), tiny = _mm_set1_pd(1e-12), zero = _mm_setzero_pd();
    unsigned rejected = 0;
    for (int h = 0; h < SphereBlock::kSize; h += 2) {
        const __m128d fx = _mm_sub_pd(ox, _mm_loadu_pd(block.x + h));
        const __m128d fy = _mm_sub_pd(oy, _mm_loadu_pd(block.y + h));
        const __m128d fz = _mm_sub_pd(oz, _mm_loadu_pd(block.z + h));
        const __m128d b =
            _mm_add_pd(_mm_add_pd(_mm_mul_pd(fx, dx), _mm_mul_pd(fy, dy)), _mm_mul_pd(fz, dz));
        const __m128d mid = _mm_sub_pd(zero, b);
        const __m128d beyond = _mm_cmpgt_pd(mid, hi), before = _mm_cmplt_pd(mid, lo);
        const __m128d edge = _mm_or_pd(_mm_and_pd(beyond, hi), _mm_andnot_pd(beyond, lo));
        const __m128d ax = _mm_add_pd(fx, _mm_mul_pd(edge, dx));
        const __m128d ay = _mm_add_pd(fy, _mm_mul_pd(edge, dy));
        const __m128d az = _mm_add_pd(fz, _mm_mul_pd(edge, dz));
        const __m128d ff =
            _mm_add_pd(_mm_add_pd(_mm_mul_pd(fx, fx), _mm_mul_pd(fy, fy)), _mm_mul_pd(fz, fz));
        const __m128d margin = _mm_mul_pd(tiny, _mm_add_pd(ff, _mm_mul_pd(edge, edge)));
        const __m128d aa =
            _mm_add_pd(_mm_add_pd(_mm_mul_pd(ax, ax), _mm_mul_pd(ay, ay)), _mm_mul_pd(az, az));
        const __m128d outside = _mm_cmpgt_pd(_mm_sub_pd(aa, _mm_loadu_pd(block.r2 + h)), margin);
        rejected |=
            static_cast<unsigned>(_mm_movemask_pd(_mm_and_pd(_mm_or_pd(beyond, before), outside)))
            << h;
    }
    return ~rejected & ((1u << block.count) - 1u);
}

}  // namespace sfft
