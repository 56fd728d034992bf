#include "geometry/sphere.h"

#include <cmath>

namespace sfft {

Bounds3 SphereBounds(const Sphere& s) {
    return {s.center - Vec3(s.radius), s.center + Vec3(s.radius)};
}

namespace {

// The parts of the quadratic both entry points share: b = f.d (half the linear coefficient,
// |dir| = 1), c = |f|^2 - r^2, and the discriminant, computed as r^2 - |f - b d|^2 so that it
// does not cancel for small spheres far away. False when the line misses.
struct SphereQuadratic {
    double b, c, disc;
};

bool SolveSphere(const Sphere& s, const Ray& ray, SphereQuadratic* out) {
    const Vec3 f = ray.org - s.center;
    const double b = glm::dot(f, ray.dir);
    const Vec3 g = f - b * ray.dir;
    const double r2 = s.radius * s.radius;
    const double disc = r2 - glm::dot(g, g);
    if (!(disc >= 0.0)) return false;
    *out = {b, glm::dot(f, f) - r2, disc};
    return true;
}

}  // namespace

Roots SphereRoots(const Sphere& s, const Ray& ray) {
    Roots roots;
    SphereQuadratic quad;
    if (!SolveSphere(s, ray, &quad)) return roots;
    // Stable roots q and c / q.
    const double q = -quad.b - std::copysign(std::sqrt(quad.disc), quad.b);
    double t0 = q, t1 = (q != 0.0) ? quad.c / q : 0.0;
    if (t0 > t1) std::swap(t0, t1);
    roots.count = 2;
    roots.t[0] = t0;
    roots.t[1] = t1;
    return roots;
}

bool SphereNearestRoot(const Sphere& s, const Ray& ray, double tMin, double tMax, bool fromSurface,
                       double* t) {
    SphereQuadratic quad;
    if (!SolveSphere(s, ray, &quad)) return false;
    const double q = -quad.b - std::copysign(std::sqrt(quad.disc), quad.b);
    // With the centre ahead (b < 0) q > 0 is the far root and c / q the near one. Both lie at or
    // beyond tMax when c >= tMax q, with a margin far above the rounding of the division.
    if (!fromSurface && quad.b < 0.0 && (q <= tMin || quad.c >= tMax * q * (1.0 + 1e-12)))
        return false;
    Roots roots;
    roots.count = 2;
    roots.t[0] = q;
    roots.t[1] = (q != 0.0) ? quad.c / q : 0.0;
    if (roots.t[0] > roots.t[1]) std::swap(roots.t[0], roots.t[1]);
    return NearestRoot(roots, tMin, tMax, fromSurface, t);
}

Vec3 SphereNormal(const Sphere& s, const Vec3& p) {
    return (p - s.center) / s.radius;
}

}  // namespace sfft
