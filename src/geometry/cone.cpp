#include "geometry/cone.h"

#include <algorithm>
#include <cmath>

#include "geometry/lanes.h"
#include "util/roundoff.h"

namespace sfft {

Cone MakeCone(const Vec3& base, double baseRadius, const Vec3& apex, double apexRadius) {
    Cone c;
    c.base = base;
    c.height = glm::length(apex - base);
    c.w = (apex - base) / c.height;
    c.baseRadius = baseRadius;
    c.slope = (apexRadius - baseRadius) / c.height;
    const Vec3 helper = std::abs(c.w.z) > 1.0 - kRoundoff ? Vec3(0, 1, 0) : Vec3(0, 0, 1);
    c.u = glm::normalize(glm::cross(c.w, helper));
    c.v = glm::cross(c.u, c.w);
    c.middle = c.base + 0.5 * c.height * c.w;
    return c;
}

Bounds3 ConeBounds(const Cone& c) {
    // Each end disc's extent along axis i is r * sqrt(1 - w_i^2).
    Bounds3 b;
    const double radii[2] = {c.baseRadius, c.baseRadius + c.slope * c.height};
    const Vec3 centres[2] = {c.base, c.base + c.height * c.w};
    for (int e = 0; e < 2; ++e) {
        Vec3 extent;
        for (int i = 0; i < 3; ++i)
            extent[i] = radii[e] * std::sqrt(std::max(0.0, 1.0 - c.w[i] * c.w[i]));
        b.Extend(centres[e] - extent);
        b.Extend(centres[e] + extent);
    }
    return b;
}

Roots ConeRoots(const Cone& c, const Ray& ray) {
    Roots roots;
    // Solved from the point of the ray nearest the middle of the axis: from a far origin (a ray
    // mapped through a near-singular transformation starts 1e10 away) the coefficients would
    // cancel to nothing.
    const double shift = glm::dot(c.middle - ray.org, ray.dir) / glm::dot(ray.dir, ray.dir);
    const Vec3 rel = ray.org + shift * ray.dir - c.base;
    const Vec3 p(glm::dot(rel, c.u), glm::dot(rel, c.v), glm::dot(rel, c.w));
    const Vec3 d(glm::dot(ray.dir, c.u), glm::dot(ray.dir, c.v), glm::dot(ray.dir, c.w));
    // x^2 + y^2 = (r0 + s z)^2 along p + t d: a t^2 + 2 h t + k = 0.
    const double r = c.baseRadius + c.slope * p.z;
    const double a = d.x * d.x + d.y * d.y - c.slope * c.slope * d.z * d.z;
    const double h = p.x * d.x + p.y * d.y - c.slope * d.z * r;
    const double k = p.x * p.x + p.y * p.y - r * r;
    double t[2];
    int n = 0;
    if (std::abs(a) < kRoundoff) {
        if (std::abs(h) < 1e-300) return roots;
        t[n++] = -k / (2.0 * h);
    } else {
        const double disc = h * h - a * k;
        if (disc < 0.0) return roots;
        const double q = -h - std::copysign(std::sqrt(disc), h);
        t[0] = q / a;
        t[1] = q != 0.0 ? k / q : t[0];
        if (t[0] > t[1]) std::swap(t[0], t[1]);
        n = 2;
    }
    for (int i = 0; i < n; ++i) {
        const double z = p.z + t[i] * d.z;
        if (z >= 0.0 && z <= c.height) roots.t[roots.count++] = t[i] + shift;
    }
    return roots;
}

bool ConeNearestRoot(const Cone& c, const Ray& ray, double tMin, double tMax, bool fromSurface,
                     double* t) {
    // The lines are |f . n| / |n| apart, n = dir x w: compared squared, without a division, with
    // a margin far above the rounding of f . n (a few ulps of |f| |n|).
    const double rim = std::max(c.baseRadius, c.baseRadius + c.slope * c.height);
    const Vec3 f = ray.org - c.base;
    const Vec3 n = glm::cross(ray.dir, c.w);
    const double across = glm::dot(f, n), nn = glm::dot(n, n);
    if (across * across - rim * rim * nn > kRoundoff * glm::dot(f, f) * nn) return false;
    return NearestRoot(ConeRoots(c, ray), tMin, tMax, fromSurface, t);
}

// ConeNearestRoot's steps for four rays side by side, each operation of the scalar code on every
// lane (a + b + c as (a + b) + c, as glm's dot sums), with the branches as masks; a line too
// close to a generator for the quadratic (|a| < kRoundoff) is left to ConeRoots itself.
__attribute__((target_clones("avx2", "default"))) void ConeNearestRoots(const Cone& c, int count,
                                                                        const RootQuery* queries,
                                                                        bool* hit, double* t) {
    const double rim = std::max(c.baseRadius, c.baseRadius + c.slope * c.height);
    for (int first = 0; first < count; first += 4) {
        const QueryLanes l = LoadQueryLanes(queries, first, count);
        const Lanes &ox = l.ox, &oy = l.oy, &oz = l.oz, &dx = l.dx, &dy = l.dy, &dz = l.dz;
        // The lines farther from the axis than the rim, with f = org - base and n = dir x w.
        const Lanes fx = ox - c.base.x, fy = oy - c.base.y, fz = oz - c.base.z;
        const Lanes nx = dy * c.w.z - c.w.y * dz, ny = dz * c.w.x - c.w.z * dx,
                    nz = dx * c.w.y - c.w.x * dy;
        const Lanes across = fx * nx + fy * ny + fz * nz, nn = nx * nx + ny * ny + nz * nz;
        const LaneMask far =
            across * across - rim * rim * nn > kRoundoff * (fx * fx + fy * fy + fz * fz) * nn;
        // ConeRoots.
        const Lanes shift =
            ((c.middle.x - ox) * dx + (c.middle.y - oy) * dy + (c.middle.z - oz) * dz) /
            (dx * dx + dy * dy + dz * dz);
        const Lanes rx = ox + shift * dx - c.base.x, ry = oy + shift * dy - c.base.y,
                    rz = oz + shift * dz - c.base.z;
        const Lanes px = rx * c.u.x + ry * c.u.y + rz * c.u.z,
                    py = rx * c.v.x + ry * c.v.y + rz * c.v.z,
                    pz = rx * c.w.x + ry * c.w.y + rz * c.w.z;
        const Lanes qx = dx * c.u.x + dy * c.u.y + dz * c.u.z,
                    qy = dx * c.v.x + dy * c.v.y + dz * c.v.z,
                    qz = dx * c.w.x + dy * c.w.y + dz * c.w.z;
        const Lanes r = c.baseRadius + c.slope * pz;
        const Lanes a = qx * qx + qy * qy - c.slope * c.slope * qz * qz;
        const Lanes h = px * qx + py * qy - c.slope * qz * r;
        const Lanes k = px * px + py * py - r * r;
        const LaneMask flat = (a < kRoundoff) & (a > -kRoundoff);
        const Lanes disc = h * h - a * k;
        const LaneMask missed = disc < 0.0;
        Lanes q;
        StableQ(h, missed ? Lanes{} : disc, &q);
        const Lanes t0 = q / a;
        const Lanes t1 = q != 0.0 ? k / q : t0;
        const LaneMask swapped = t0 > t1;
        const Lanes low = swapped ? t1 : t0, high = swapped ? t0 : t1;
        const Lanes zLow = pz + low * qz, zHigh = pz + high * qz;
        const LaneMask lowInside = (zLow >= 0.0) & (zLow <= c.height);
        const LaneMask highInside = (zHigh >= 0.0) & (zHigh <= c.height);
        const Lanes alongLow = low + shift, alongHigh = high + shift;
        for (int j = 0; j < std::min(4, count - first); ++j) {
            const RootQuery& query = queries[first + j];
            Roots roots;
            if (!far[j] && flat[j]) {
                roots = ConeRoots(c, *query.ray);
            } else if (!far[j] && !missed[j]) {
                if (lowInside[j]) roots.t[roots.count++] = alongLow[j];
                if (highInside[j]) roots.t[roots.count++] = alongHigh[j];
            }
            hit[first + j] =
                NearestRoot(roots, query.tMin, query.tMax, query.fromSurface, &t[first + j]);
        }
    }
}

Vec3 ConeNormal(const Cone& c, const Vec3& p) {
    const Vec3 rel = p - c.base;
    const double z = glm::dot(rel, c.w);
    const Vec3 radial = rel - z * c.w;
    const double r = c.baseRadius + c.slope * z;
    // Gradient of x^2 + y^2 - r(z)^2, halved.
    return glm::normalize(radial - r * c.slope * c.w);
}

}  // namespace sfft
