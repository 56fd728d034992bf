#include "geometry/sphere.h"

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

}  // namespace sfft
