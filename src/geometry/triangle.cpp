#include "geometry/triangle.h"

#include <cmath>

namespace sfft {

bool IntersectTriangle(const Vec3& a, const Vec3& b, const Vec3& c, const Ray& ray,
                       TriangleHit* hit) {
    const Vec3 e1 = b - a, e2 = c - a;
    const Vec3 p = glm::cross(ray.dir, e2);
    const double det = glm::dot(e1, p);
    if (std::abs(det) < 1e-300) return false;
    const double inv = 1.0 / det;
    const Vec3 s = ray.org - a;
    const double u = glm::dot(s, p) * inv;
    if (u < 0.0 || u > 1.0) return false;
    const Vec3 q = glm::cross(s, e1);
    const double v = glm::dot(ray.dir, q) * inv;
    if (v < 0.0 || u + v > 1.0) return false;
    hit->t = glm::dot(e2, q) * inv;
    hit->u = u;
    hit->v = v;
    return true;
}

}  // namespace sfft
