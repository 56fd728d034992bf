// Numerical robustness at the level of single rays (the picture-level cases are tests/stress):
// grazing rays on every primitive, rays leaving surfaces, hit distances, far ray origins. Rays
// go through EmbreeScene, the renderer's own query path, in the eye-centred render frame.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <memory>
#include <random>
#include <sstream>

#include "embree/embree_scene.h"
#include "geometry/cone.h"
#include "render/render_scene.h"
#include "sff/reader.h"

namespace sfft {
namespace {

// A scene of the given object records (surface 1 opaque, 2 transparent), seen from `eye`.
struct Built {
    Scene scene;
    RenderScene rs;
    std::unique_ptr<EmbreeScene> embree;

    // The render frame puts the eye at the origin.
    Vec3 ToRender(const Vec3& world) const { return world - rs.worldOrigin; }
};

std::unique_ptr<Built> Build(const std::string& objects, const Vec3& eye = Vec3(0, 0, 20),
                             const Vec3& look = Vec3(0, 0, 0)) {
    std::ostringstream text;
    text.precision(17);
    text << "robustness\n"
         << eye.x << " " << eye.y << " " << eye.z << "\n"
         << look.x << " " << look.y << " " << look.z << "\n"
         << "0 1 0\n30 30\nc\n0 0 0\n0.1 0.1 0.1\nl\n1 0 30 0 1 1 1\n\n"
         << "s\n1 0.9 0.3 0.2 0.8 0.8 0.8 0.3 0.3 0.3 40 0.2 0 0 0\n"
         << "1 0.9 0.9 0.9 0.1 0.1 0.1 0.2 0.2 0.2 100 0 0.8 0.8 0.8\n\no\n"
         << objects << "\n";
    auto b = std::make_unique<Built>();
    Warnings warnings;
    b->scene = ReadSffText("robustness.sff", text.str(), "", ReaderOptions{}, &warnings);
    b->rs = BuildRenderScene(b->scene, BuildOptions{}, &warnings);
    b->embree = std::make_unique<EmbreeScene>(b->rs);
    return b;
}

bool Finite(const Vec3& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

// A ray from `org` along `dir` (world coordinates) in the render frame.
TraceRay WorldRay(const Built& b, const Vec3& org, const Vec3& dir) {
    TraceRay q;
    q.ray = {b.ToRender(org), glm::normalize(dir)};
    return q;
}

// A ray from far along the axis of a cone: mapped through a near-singular transformation, a ray
// starts 1e10 away in the cone's own frame. The quadratic's coefficients are then 1e20 and
// cancelled to nothing before the roots were solved from the point nearest the cone.
TEST(Robustness, ConeRootsFromAFarOrigin) {
    const Cone cone = MakeCone(Vec3(0, 0, 0), 1.0, Vec3(0, 2, 0), 0.3);
    for (double far : {1e3, 1e6, 1e10}) {
        const Ray ray{Vec3(0.5, far, 0.01), Vec3(0, -1, 0)};
        const Roots r = ConeRoots(cone, ray);
        ASSERT_EQ(r.count, 1) << far;  // the other root is on the mirrored nappe, beyond the apex
        // Radius 0.5 (to 1e-4) at height (1 - 0.5) / 0.35.
        const double height = (1.0 - std::hypot(0.5, 0.01)) / 0.35;
        EXPECT_NEAR(far - r.t[0], height, 1e-6 * far * 1e-10 + 1e-9) << far;
    }
}

// User-geometry hits report their distance in double: the float the hit record carries is off
// by up to 6e-8 relative, which a near-singular transformation magnifies into a wrong normal.
TEST(Robustness, HitDistancesAreExact) {
    const auto b = Build(
        "1 1 1 0.3 -0.2 0 1.5\n2 1 1 4 0 0 0.5 0.7 0.9\n"
        "1 1 1 0 0 0 1\n65 0 1 0 0 0 0 1e-6 0 3 0 0 1 0 0 0 0 1\n");
    const Vec3 eye(0, 0, 20);
    Hit hit;
    // The sphere, aimed at its centre: |eye - c| - r away.
    const Vec3 c(0.3, -0.2, 0.0);
    ASSERT_TRUE(b->embree->Intersect(WorldRay(*b, eye, c - eye), &hit));
    EXPECT_NEAR(hit.t, glm::length(c - eye) - 1.5, 1e-12);
    // The box's face z = 0.9.
    const Vec3 face(4.1, 0.2, 0.9);
    ASSERT_TRUE(b->embree->Intersect(WorldRay(*b, eye, face - eye), &hit));
    EXPECT_NEAR(hit.t, glm::length(face - eye), 1e-12);
    // The unit sphere flattened by 1e-6 onto y = 3 (a disc 2e-6 thick), from above: the
    // distance to its top and the normal there, which the inverse transformation magnifies a
    // millionfold; from a float distance it came out as a side's.
    const Vec3 above(0, 10, 0.1), top(0.2, 3.0 + 1e-6 * std::sqrt(1 - 0.2 * 0.2), 0);
    const TraceRay q = WorldRay(*b, above, top - above);
    ASSERT_TRUE(b->embree->Intersect(q, &hit));
    EXPECT_NEAR(hit.t, glm::length(top - above), 1e-12);
    const Vec3 n = PrimNormal(b->rs, hit.prim, q.ray.org + hit.t * q.ray.dir, 0, 0);
    EXPECT_GT(n.y, 0.999) << n.x << " " << n.y << " " << n.z;
}

// A ray along +x, descending at a slope of 1e-6, that meets the plane y = 0 at `target`.
std::pair<Vec3, Vec3> Descending(const Vec3& target) {
    const double slope = 1e-6, run = 30.0;
    return {target + Vec3(-run, slope * run, 0), Vec3(1, -slope, 0)};
}

// Rays just inside and just outside the silhouette of every primitive, almost parallel to its
// surface: a hit exactly when the ray passes inside, at a point on the surface, never NaN.
TEST(Robustness, GrazingRaysOnEveryPrimitive) {
    struct Shape {
        const char* name;
        std::string record;
        // A ray passing `h` outside the surface (inside when h < 0), and the surface's implicit
        // distance at a point (0 on the surface).
        std::function<std::pair<Vec3, Vec3>(double h)> ray;
        std::function<double(const Vec3&)> distance;
        // The least |h| resolved: 1e-8 in double; for meshes, whose vertices Embree holds as
        // floats relative to the eye, a few float ulps at their distance.
        double resolution = 1e-8;
    };
    const double R = 2.0;
    const std::vector<Shape> shapes = {
        {"sphere", "1 1 1 0 0 0 2",
         [&](double h) { return std::make_pair(Vec3(-30, R + h, 0), Vec3(1, 0, 0)); },
         [&](const Vec3& p) { return glm::length(p) - R; }},
        {"cylinder", "4 1 1 0 0 -3 2 0 0 3 2",
         [&](double h) { return std::make_pair(Vec3(-30, R + h, 0.5), Vec3(1, 0, 0)); },
         [&](const Vec3& p) { return std::hypot(p.x, p.y) - R; }},
        {"box top", "2 1 1 0 0 0 2 2 2",
         [&](double h) { return std::make_pair(Vec3(-30, R + h, 0.5), Vec3(1, 0, 0)); },
         [&](const Vec3& p) {
             return std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z)}) - R;
         }},
        // Flat ones: a ray descending at a slope of 1e-6 meets their plane h beyond the edge.
        {"polygon", "5 1 1 0 0 0 1 1 1 -\n4 1 2 3 4\n\n-5 0 -5\n-5 0 5\n5 0 5\n5 0 -5\n",
         [&](double h) { return Descending(Vec3(5 + h, 0, 0.3)); },
         [&](const Vec3& p) { return p.y; }, 1e-5},
        {"triangle", "6 1 1 0 0 0 1 1 1 -\n-5 0 -5 0 1 0 -5 0 5 0 1 0 5 0 0 0 1 0\n",
         [&](double h) { return Descending(Vec3(4.4 + h, 0, 0.3)); },  // edge x = 5 - 2z
         [&](const Vec3& p) { return p.y; }, 1e-5},
        {"ellipsoid", "1 1 1 0 0 0 2\n65 0 1 0 0 0 0 1e-3 0 0 0 0 1 0 0 0 0 1\n",
         [&](double h) { return std::make_pair(Vec3(-30, 2e-3 + h * 1e-3, 0), Vec3(1, 0, 0)); },
         [&](const Vec3& p) {
             return (std::sqrt(p.x * p.x + p.y * p.y * 1e6 + p.z * p.z) - R) * 1e-3;
         }},
        {"csg", "66 0 0 0 0\n1 1 1 0 0 0 2\n66 1\n2 1 1 0 -3 0 1 1 1\n66 2\n",
         [&](double h) { return std::make_pair(Vec3(-30, R + h, 0), Vec3(1, 0, 0)); },
         [&](const Vec3& p) { return glm::length(p) - R; }},
    };
    for (const Shape& s : shapes) {
        const auto b = Build(s.record);
        for (double h : {1e-2, 1e-5, 1e-8, -1e-8, -1e-5, -1e-2}) {
            if (std::abs(h) < s.resolution) continue;
            const auto [org, dir] = s.ray(h);
            Hit hit;
            const TraceRay q = WorldRay(*b, org, dir);
            const bool found = b->embree->Intersect(q, &hit);
            EXPECT_EQ(found, h < 0) << s.name << " h " << h;
            if (!found) continue;
            EXPECT_TRUE(std::isfinite(hit.t)) << s.name;
            const Vec3 p = org + hit.t * glm::normalize(dir);
            EXPECT_NEAR(s.distance(p), 0.0, 1e-9) << s.name << " h " << h;
            const Vec3 n = PrimNormal(b->rs, hit.prim, q.ray.org + hit.t * q.ray.dir, hit.u, hit.v);
            EXPECT_TRUE(Finite(n) && std::abs(glm::length(n) - 1) < 1e-9) << s.name;
        }
    }
}

// Rays leaving the outside of a convex surface, in every direction of the outer hemisphere
// and half of them grazing (down to 1e-4), never meet the surface again: spheres, boxes, cones,
// transformed quadrics, polygons, a closed convex mesh of 80 triangles and a tilted flat floor of
// 512 (each its own primitive, so only the origin offset keeps a ray from its neighbours). 2000
// random points each (20000 on the floor), also 9000 from the origin.
TEST(Robustness, RaysLeavingConvexSurfacesNeverReturn) {
    // An icosphere of radius 2: 20 faces subdivided once.
    std::ostringstream ico;
    {
        const double t = (1.0 + std::sqrt(5.0)) / 2.0;
        std::vector<Vec3> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0},
                               {0, -1, t}, {0, 1, t}, {0, -1, -t}, {0, 1, -t},
                               {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
        const int f[20][3] = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                              {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                              {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                              {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
        ico << "6 1 1 0 0 0 1 1 1 -\n";
        auto on = [](const Vec3& p) { return glm::normalize(p) * 2.0; };
        auto put = [&](const Vec3& a, const Vec3& b, const Vec3& c) {
            for (const Vec3& p : {a, b, c}) {
                const Vec3 n = glm::normalize(p);
                ico << p.x << " " << p.y << " " << p.z << " " << n.x << " " << n.y << " " << n.z
                    << " ";
            }
            ico << "\n";
        };
        ico.precision(17);
        for (const auto& face : f) {
            const Vec3 a = on(v[face[0]]), b = on(v[face[1]]), c = on(v[face[2]]);
            const Vec3 ab = on(a + b), bc = on(b + c), ca = on(c + a);
            put(a, ab, ca);
            put(ab, b, bc);
            put(ca, bc, c);
            put(ab, bc, ca);
        }
    }
    // A flat floor of 2 x 16 x 16 triangles, each its own primitive, tilted 35 degrees about
    // (1, 1, 0) so that its float vertices leave the plane by rounding: a ray leaving one at a
    // grazing angle passes just over its neighbours.
    std::ostringstream grid;
    grid << "6 1 1 0 0 0 1 1 1 -\n";
    for (int i = 0; i < 16; ++i)
        for (int j = 0; j < 16; ++j) {
            const double x0 = -4 + 0.5 * i, z0 = -4 + 0.5 * j, x1 = x0 + 0.5, z1 = z0 + 0.5;
            grid << x0 << " 0 " << z0 << " 0 1 0 " << x0 << " 0 " << z1 << " 0 1 0 " << x1 << " 0 "
                 << z1 << " 0 1 0\n"
                 << x0 << " 0 " << z0 << " 0 1 0 " << x1 << " 0 " << z1 << " 0 1 0 " << x1 << " 0 "
                 << z0 << " 0 1 0\n";
        }
    const std::vector<std::pair<const char*, std::string>> shapes = {
        {"sphere", "1 1 1 0 0 0 2"},
        {"box", "2 1 1 0 0 0 2 1.5 1"},
        {"cone", "4 1 1 0 -2 0 2 0 2 0 0.5"},
        {"ellipsoid", "1 1 1 0 0 0 2\n65 0 1 0.3 0 0 0 0.5 0 0 0 0 1.5 0 0 0 0 1"},
        {"polygon", "5 1 1 0 0 0 1 1 1 -\n5 1 2 3 4 5\n\n-2 0 -2\n-2 0 2\n2 0 2\n3 0 0\n2 0 -2\n"},
        {"icosphere", ico.str()},
        {"tilted triangle floor",
         grid.str() + "\n65 0 0.9095760221444958 0.09042397785550409 0.4055797876726388 0.37 "
                      "0.09042397785550409 0.9095760221444958 -0.4055797876726388 0.21 "
                      "-0.4055797876726388 0.4055797876726388 0.8191520442889918 -0.13 0 0 0 1"},
    };
    std::mt19937 gen(11);
    std::uniform_real_distribution<double> u(-1, 1);
    auto unit = [&]() {
        for (;;) {
            const Vec3 d(u(gen), u(gen), u(gen));
            if (glm::length(d) > 0.1 && glm::length(d) < 1.0) return glm::normalize(d);
        }
    };
    for (double offset : {0.0, 9000.0}) {
        for (const auto& [name, record] : shapes) {
            std::string text = record;
            if (offset != 0.0)  // moved by a transformation, the eye with it
                text += "\n65 0 1 0 0 9000 0 1 0 9000 0 0 1 9000 0 0 0 1\n";
            const auto b = Build(text, Vec3(offset, offset, offset + 20), Vec3(offset));
            const Vec3 shift(offset);
            int tested = 0, returned = 0;
            const int count = std::string(name).find("floor") != std::string::npos ? 20000 : 2000;
            for (int i = 0; i < count; ++i) {
                // A point on the surface: where a ray from outside towards it hits first.
                const Vec3 from = shift + unit() * 8.0;
                const Vec3 to = shift + unit() * 0.5;
                Hit hit;
                const TraceRay in = WorldRay(*b, from, to - from);
                if (!b->embree->Intersect(in, &hit)) continue;
                const Vec3 p = in.ray.org + hit.t * in.ray.dir;
                Vec3 n = PrimNormal(b->rs, hit.prim, p, hit.u, hit.v);
                const PrimKind kind = b->rs.prims[hit.prim].kind;
                if (kind == PrimKind::Triangle) {
                    const auto& idx = b->rs.triangleMesh.indices[b->rs.prims[hit.prim].index];
                    const auto& vx = b->rs.triangleMesh.vertices;
                    n = glm::normalize(glm::cross(Vec3(vx[idx[1]]) - Vec3(vx[idx[0]]),
                                                  Vec3(vx[idx[2]]) - Vec3(vx[idx[0]])));
                }
                if (glm::dot(n, in.ray.dir) > 0) n = -n;  // the side the ray came from
                // A direction on that side: any, or (every other ray) grazing, 1e-4 to 1e-2 off
                // the tangent plane.
                Vec3 d = unit();
                if (glm::dot(d, n) < 0) d = -d;
                if (i % 2) {
                    const Vec3 tangent = glm::normalize(d - glm::dot(d, n) * n);
                    d = glm::normalize(tangent + std::pow(10.0, -4.0 + (u(gen) + 1.0)) * n);
                }
                if (glm::dot(d, n) < 1e-4) d = glm::normalize(d + 1e-4 * n);
                TraceRay out;
                out.ray = {p, d};
                out.source = hit.prim;
                out.sourceSkipped = true;  // opaque, left from outside (as the tracer decides)
                if (kind == PrimKind::Polygon || kind == PrimKind::Triangle) out.offsetNormal = n;
                Hit again;
                ++tested;
                if (b->embree->Intersect(out, &again)) ++returned;
            }
            EXPECT_GT(tested, 500) << name << " at " << offset;
            EXPECT_EQ(returned, 0) << name << " at " << offset << ": " << returned << " of "
                                   << tested << " rays met the surface again";
        }
    }
}

// A ray leaving a transparent sphere's surface inwards finds its far side at the chord's
// length (the start root dropped, the far one kept), for 1000 random chords, near and far.
// A polygon through the eye (the render frame's origin): the shading point of a hit there is
// the origin itself, whose origin offset for the rays leaving it once came out NaN (the fuzzer's
// find: Embree rejected the ray and aborted). Such a ray must be the ray it is: it passes the
// polygon it leaves and meets the sphere behind.
TEST(Robustness, RaysLeavingAPointAtTheEye) {
    const auto b = Build(
        "5 1 1 0 0 0 1 1 1 -\n3 1 2 3\n\n0 0 20\n0 0.1 0\n1 1 0\n\n"
        "1 1 1 0.25 -0.275 -5 1\n");
    for (const Vec3& normal : {Vec3(0, 0, -1), Vec3(0.6, -0.8, 0), Vec3(-1, 0, 0)}) {
        TraceRay q = WorldRay(*b, Vec3(0, 0, 20), Vec3(0.01, -0.011, -1));
        EXPECT_EQ(q.ray.org, Vec3(0.0));
        q.tMin = 1e-6;
        q.source = b->rs.prims[0].kind == PrimKind::Polygon ? 0 : 1;
        q.sourceSkipped = true;
        q.offsetNormal = normal;
        Hit hit;
        ASSERT_TRUE(b->embree->Intersect(q, &hit));
        EXPECT_NE(hit.prim, q.source);
        EXPECT_NEAR(hit.t, 24.0, 0.01);  // the sphere's near side, about z = -4
        EXPECT_TRUE(b->embree->Occluded(q));
        bool found = false;
        b->embree->IntersectCoherent(&q, 1, &hit, &found);
        EXPECT_TRUE(found);
    }
}

// A ray Embree cannot take (NaN or enormous) meets nothing and blocks nothing.
TEST(Robustness, InvalidRaysMeetNothing) {
    const auto b = Build("1 1 1 0 0 0 5\n");
    for (const Vec3& org : {Vec3(NAN, 0, 0), Vec3(0, 0, 1e30), Vec3(0, 0, 20)})
        for (const Vec3& dir : {Vec3(0, 0, -1), Vec3(0, NAN, -1)}) {
            if (org == Vec3(0, 0, 20) && dir == Vec3(0, 0, -1)) continue;  // the valid one
            TraceRay q;
            q.ray = {b->ToRender(org), dir};
            Hit hit;
            EXPECT_FALSE(b->embree->Intersect(q, &hit));
            EXPECT_FALSE(b->embree->Occluded(q));
            bool found = true;
            b->embree->IntersectCoherent(&q, 1, &hit, &found);
            EXPECT_FALSE(found);
        }
}

TEST(Robustness, RaysIntoATransparentSphereFindTheFarSide) {
    for (double c : {0.0, 9000.0}) {
        std::ostringstream record;
        record << "1 2 1.5 " << c << " " << c << " " << c << " 2\n";
        const auto b = Build(record.str(), Vec3(c, c, c + 20), Vec3(c));
        const Vec3 centre = b->ToRender(Vec3(c));
        std::mt19937 gen(5);
        std::uniform_real_distribution<double> u(-1, 1);
        for (int i = 0; i < 1000; ++i) {
            const Vec3 p = centre + glm::normalize(Vec3(u(gen), u(gen), u(gen))) * 2.0;
            Vec3 d = glm::normalize(Vec3(u(gen), u(gen), u(gen)));
            const Vec3 outward = (p - centre) / 2.0;
            if (glm::dot(d, outward) > 0) d = -d;
            if (glm::dot(d, outward) > -1e-3) continue;
            TraceRay q;
            q.ray = {p, d};
            q.source = b->rs.spherePrim.empty() ? 0 : b->rs.spherePrim[0];
            q.sourceSkipped = false;
            Hit hit;
            ASSERT_TRUE(b->embree->Intersect(q, &hit)) << i;
            EXPECT_NEAR(hit.t, -2.0 * glm::dot(p - centre, d), 1e-9) << i;
        }
    }
}

}  // namespace
}  // namespace sfft
