#include "geometry/sphere.h"

#include <cmath>

namespace sfft {

Bounds3 SphereBounds(const Sphere& s) {
    return {s.center - Vec3(s.radius), s.center + Vec3(s.radius)};
}

Roots SphereRoots(const Sphere& s, const Ray& ray) {
    Roots roots;
    const Vec3 f = ray.org - s.center;
    const double b = glm::dot(f, ray.dir);  // half the linear coefficient; |dir| = 1
    // Discriminant as r^2 - |f - b d|^2, factored to avoid cancellation; most tests miss,
    // which the squared distance tells without a square root.
    const Vec3 g = f - b * ray.dir;
    const double gg = glm::dot(g, g);
    if (gg > s.radius * s.radius) return roots;
    const double v = std::sqrt(gg);
    const double disc = (s.radius - v) * (s.radius + v);
    if (disc < 0.0) return roots;
    const double fl = glm::length(f);
    const double c = (fl - s.radius) * (fl + s.radius);
    const double q = -b - std::copysign(std::sqrt(disc), b);
    double t0 = q, t1 = (q != 0.0) ? c / q : 0.0;
    if (t0 > t1) std::swap(t0, t1);
    roots.count = 2;
    roots.t[0] = t0;
    roots.t[1] = t1;
    return roots;
}

Vec3 SphereNormal(const Sphere& s, const Vec3& p) {
    return (p - s.center) / s.radius;
}

}  // namespace sfft
