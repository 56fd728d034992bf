#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "geometry/box.h"
#include "geometry/cone.h"
#include "geometry/polygon.h"
#include "geometry/sphere.h"
#include "geometry/triangle.h"
#include "util/roundoff.h"

namespace sfft {
namespace {

TEST(Sphere, HitsBothSidesInOrder) {
    const Sphere s{Vec3(0, 0, 5), 1.0};
    const Roots r = SphereRoots(s, {Vec3(0), Vec3(0, 0, 1)});
    ASSERT_EQ(r.count, 2);
    EXPECT_DOUBLE_EQ(r.t[0], 4.0);
    EXPECT_DOUBLE_EQ(r.t[1], 6.0);
    EXPECT_EQ(SphereRoots(s, {Vec3(0), Vec3(0, 1, 0)}).count, 0);
}

TEST(Sphere, TinySphereFarAwayIsPrecise) {
    // Radius 1e-3 at distance 1e4: the naive discriminant loses every digit.
    const Sphere s{Vec3(1e4, 0, 0), 1e-3};
    const Ray ray{Vec3(0, 0.5e-3, 0), Vec3(1, 0, 0)};
    const Roots r = SphereRoots(s, ray);
    ASSERT_EQ(r.count, 2);
    const Vec3 p = ray.org + r.t[0] * ray.dir;
    EXPECT_NEAR(glm::length(p - s.center), s.radius, 1e-12);
}

TEST(Sphere, RayFromSurfaceSkipsItsOwnRoot) {
    const Sphere s{Vec3(0), 2.0};
    std::mt19937 gen(7);
    std::uniform_real_distribution<double> u(-1, 1);
    for (int i = 0; i < 1000; ++i) {
        const Vec3 p = glm::normalize(Vec3(u(gen), u(gen), u(gen))) * 2.0;
        const Vec3 d = glm::normalize(Vec3(u(gen), u(gen), u(gen)));
        double t;
        const bool hit = NearestRoot(SphereRoots(s, {p, d}), 1e-9, 1e30, true, &t);
        // Leaving outward there is no second hit; going inward the chord is -2 p.d.
        if (glm::dot(d, p) > 1e-6) {
            EXPECT_FALSE(hit);
        }
        if (glm::dot(d, p) < -1e-6) {
            ASSERT_TRUE(hit);
            EXPECT_NEAR(t, -2.0 * glm::dot(p, d), 1e-9);
        }
    }
}

TEST(Sphere, NearestRootMatchesTheRoots) {
    // The callbacks' shortcut must choose exactly what NearestRoot chooses from both roots,
    // for spheres ahead, behind and around the origin and bounds cutting them anywhere (the
    // square-root-free rejections at either bound included).
    std::mt19937 gen(11);
    std::uniform_real_distribution<double> u(-1, 1);
    int hits = 0;
    for (int i = 0; i < 100000; ++i) {
        const Sphere s{Vec3(u(gen), u(gen), u(gen)) * 10.0, 0.1 + 5.0 * (u(gen) + 1.0)};
        const Ray ray{Vec3(u(gen), u(gen), u(gen)), glm::normalize(Vec3(u(gen), u(gen), u(gen)))};
        const double tMin = i % 3 == 0 ? 0.0 : i % 3 == 1 ? 1e-9 : 5.0 * (u(gen) + 1.0);
        const double tMax = i % 4 == 0 ? 1e300 : 20.0 * (u(gen) + 1.0);
        const bool fromSurface = i % 5 == 0;
        double expected = -1.0, got = -1.0;
        const bool want = NearestRoot(SphereRoots(s, ray), tMin, tMax, fromSurface, &expected);
        ASSERT_EQ(SphereNearestRoot(s, ray, tMin, tMax, fromSurface, &got), want) << i;
        if (want) {
            EXPECT_EQ(got, expected) << i;
        }
        hits += want;
    }
    EXPECT_GT(hits, 10000);
}

TEST(Sphere, BlockCandidatesKeepEverySphereTheRayMeets) {
    // The side-by-side test may only drop spheres with no root in the interval (any smaller
    // tMax included), and it drops most of those: lines that miss, spheres wholly outside.
    std::mt19937 gen(12);
    std::uniform_real_distribution<double> u(-1, 1);
    int dropped = 0, met = 0;
    for (int i = 0; i < 20000; ++i) {
        SphereBlock block;
        std::vector<Sphere> members;
        const int count = 1 + i % SphereBlock::kSize;
        for (int m = 0; m < count; ++m) {
            members.push_back({Vec3(u(gen), u(gen), u(gen)) * 10.0, 0.1 + 5.0 * (u(gen) + 1.0)});
            AddToBlock(members.back(), &block);
        }
        const Ray ray{Vec3(u(gen), u(gen), u(gen)), glm::normalize(Vec3(u(gen), u(gen), u(gen)))};
        const double tMin = i % 3 == 0 ? 0.0 : i % 3 == 1 ? 1e-9 : 5.0 * (u(gen) + 1.0);
        const double tMax = i % 4 == 0 ? 1e300 : 20.0 * (u(gen) + 1.0);
        const unsigned candidates = SphereBlockCandidates(block, ray, tMin, tMax);
        ASSERT_EQ(candidates >> count, 0u) << i;
        for (int m = 0; m < count; ++m) {
            double t;
            const bool hit = SphereNearestRoot(members[m], ray, tMin, tMax, false, &t);
            const bool smallerHit = SphereNearestRoot(
                members[m], ray, tMin, 0.5 * (tMin + std::min(tMax, 40.0)), false, &t);
            const bool kept = (candidates >> m) & 1u;
            if (!kept) {
                EXPECT_FALSE(hit) << i << " member " << m;
                EXPECT_FALSE(smallerHit) << i << " member " << m;
            }
            dropped += !kept;
            met += hit;
        }
    }
    EXPECT_GT(dropped, 10000);
    EXPECT_GT(met, 10000);
}

// A shape's reference point for test i: within 10 of the origin, or 1e4 away (i % 7 == 0).
Vec3 RandomPlace(std::mt19937& gen, int i) {
    std::uniform_real_distribution<double> u(-1, 1);
    const double scale = i % 7 == 0 ? 1e4 : 10.0;
    return Vec3(u(gen), u(gen), u(gen)) * scale;
}

// Thin slanted cylinders (i even) and cones, placed as RandomPlace places them.
Cone RandomCone(std::mt19937& gen, int i) {
    std::uniform_real_distribution<double> u(-1, 1);
    const Vec3 base = RandomPlace(gen, i);
    const Vec3 apex = base + Vec3(u(gen), u(gen), u(gen)) * 4.0;
    const double r0 = 0.01 + 0.5 * (u(gen) + 1.0), r1 = i % 2 == 0 ? r0 : 0.5 * r0;
    return MakeCone(base, r0, apex, r1);
}

TEST(Cone, NearestRootMatchesTheRoots) {
    // The callbacks' line-distance shortcut must choose exactly what NearestRoot chooses from
    // ConeRoots: thin slanted cylinders and cones, near and far (a radius of 1e-2 at 1e4 from the
    // ray's origin), lines passing close to the rim.
    std::mt19937 gen(13);
    std::uniform_real_distribution<double> u(-1, 1);
    int hits = 0, ruledOut = 0;
    for (int i = 0; i < 100000; ++i) {
        const Cone c = RandomCone(gen, i);
        const double r0 = c.baseRadius;
        const Vec3 aim = c.base + c.w * c.height * (0.5 + 0.6 * u(gen)) +
                         Vec3(u(gen), u(gen), u(gen)) * (i % 3 == 0 ? r0 : 2.0 * r0);
        const Vec3 org = Vec3(u(gen), u(gen), u(gen));
        const Ray ray{org, glm::normalize(aim - org)};
        const double tMin = i % 3 == 0 ? 0.0 : 1e-9;
        const double tMax = i % 4 == 0 ? 1e300 : glm::length(aim - org) * (1.0 + u(gen));
        const bool fromSurface = i % 5 == 0;
        double expected = -1.0, got = -1.0;
        const Roots roots = ConeRoots(c, ray);
        const bool want = NearestRoot(roots, tMin, tMax, fromSurface, &expected);
        ASSERT_EQ(ConeNearestRoot(c, ray, tMin, tMax, fromSurface, &got), want) << i;
        if (want) {
            EXPECT_EQ(got, expected) << i;
        }
        hits += want;
        ruledOut += roots.count == 0;
    }
    EXPECT_GT(hits, 20000);
    EXPECT_GT(ruledOut, 20000);
}

bool NearestOfBoxRoots(const Box& b, const Ray& ray, double tMin, double tMax, bool fromSurface,
                       double* t) {
    return NearestRoot(BoxRoots(b, ray), tMin, tMax, fromSurface, t);
}

// Runs `shapes` batches of 1 to 9 rays (spare vector lanes) through a shape's test of many rays
// at once and its single ray's test, and asserts the same answer, bit for bit, for every ray:
// makeShape(i) gives batch i's shape, makeQuery(shape, k, &ray) ray k of it (the query pointing
// at `ray`). The rays must hit more than 10000 times, more than 1000 of them leaving the
// surface.
template <class MakeShape, class MakeQuery, class Single, class Many>
void ExpectBatchesAnswerAsOneByOne(int shapes, MakeShape makeShape, MakeQuery makeQuery,
                                   Single single, Many many) {
    int hits = 0, fromSurfaceHits = 0;
    for (int i = 0; i < shapes; ++i) {
        const auto shape = makeShape(i);
        const size_t n = static_cast<size_t>(1 + i % 9);
        std::vector<Ray> rays(n);
        std::vector<RootQuery> queries(n);
        for (size_t k = 0; k < n; ++k) queries[k] = makeQuery(shape, static_cast<int>(k), &rays[k]);
        std::unique_ptr<bool[]> hit(new bool[n]);
        std::vector<double> t(n, -1.0);
        many(shape, static_cast<int>(n), queries.data(), hit.get(), t.data());
        for (size_t k = 0; k < n; ++k) {
            const RootQuery& q = queries[k];
            double expected = -1.0;
            const bool want = single(shape, *q.ray, q.tMin, q.tMax, q.fromSurface, &expected);
            ASSERT_EQ(hit[k], want) << i << " " << k;
            if (want) {
                EXPECT_EQ(t[k], expected) << i << " " << k;
            }
            hits += want;
            fromSurfaceHits += want && q.fromSurface;
        }
    }
    EXPECT_GT(hits, 10000);
    EXPECT_GT(fromSurfaceHits, 1000);
}

TEST(Cone, NearestRootsGiveEachRayItsOwnTestsAnswer) {
    // Lines ruled out by the rim, missing, hitting, leaving the surface, and along a generator
    // (left to ConeRoots).
    std::mt19937 gen(17);
    std::uniform_real_distribution<double> u(-1, 1);
    int ruledOut = 0, alongGenerator = 0;
    auto makeQuery = [&](const Cone& c, int k, Ray* ray) {
        const double r0 = c.baseRadius, along = 0.5 + 0.6 * u(gen);
        const Vec3 onAxis = c.base + c.w * c.height * along;
        bool fromSurface = false;
        if (k % 4 == 3) {  // from a point of the surface, outwards or inwards
            const Vec3 radial = glm::normalize(glm::cross(c.w, Vec3(u(gen), u(gen), u(gen))));
            ray->org = onAxis + radial * (c.baseRadius + c.slope * along * c.height);
            ray->dir = glm::normalize(radial * u(gen) + Vec3(u(gen), u(gen), u(gen)));
            fromSurface = true;
        } else if (k % 4 == 2 && c.slope == 0.0) {  // parallel to the axis, near the rim
            const Vec3 across = glm::normalize(glm::cross(c.w, Vec3(1, 2, 3)));
            *ray = {onAxis + across * r0 * (1.0 + 0.01 * u(gen)), c.w};
        } else {
            const Vec3 aim = onAxis + Vec3(u(gen), u(gen), u(gen)) * (k % 2 == 0 ? r0 : 2.0 * r0);
            ray->org = Vec3(u(gen), u(gen), u(gen));
            ray->dir = glm::normalize(aim - ray->org);
        }
        ruledOut += ConeRoots(c, *ray).count == 0;
        const Vec3 d(glm::dot(ray->dir, c.u), glm::dot(ray->dir, c.v), glm::dot(ray->dir, c.w));
        alongGenerator +=
            std::abs(d.x * d.x + d.y * d.y - c.slope * c.slope * d.z * d.z) < kRoundoff;
        const double tMax = k % 3 == 0 ? 1e300 : 40.0 * (1.0 + u(gen));
        return RootQuery{ray, k % 2 == 0 ? 0.0 : 1e-9, tMax, fromSurface};
    };
    ExpectBatchesAnswerAsOneByOne(
        20000, [&](int i) { return RandomCone(gen, i); }, makeQuery, ConeNearestRoot,
        ConeNearestRoots);
    EXPECT_GT(ruledOut, 10000);
    EXPECT_GT(alongGenerator, 1000);
}

TEST(Sphere, NearestRootsGiveEachRayItsOwnTestsAnswer) {
    // Missing, grazing, hitting, with the sphere wholly before or beyond the interval (both of
    // SphereNearestRoot's shortcuts), and leaving the surface.
    std::mt19937 gen(19);
    std::uniform_real_distribution<double> u(-1, 1);
    int outsideInterval = 0;
    auto makeSphere = [&](int i) {
        const Vec3 center = RandomPlace(gen, i);
        return Sphere{center, 0.01 + (u(gen) + 1.0)};
    };
    auto makeQuery = [&](const Sphere& s, int k, Ray* ray) {
        bool fromSurface = false;
        if (k % 4 == 3) {
            const Vec3 radial = glm::normalize(Vec3(u(gen), u(gen), u(gen)));
            ray->org = s.center + radial * s.radius;
            ray->dir = glm::normalize(radial * u(gen) + Vec3(u(gen), u(gen), u(gen)));
            fromSurface = true;
        } else {
            const Vec3 aim =
                s.center + glm::normalize(Vec3(u(gen), u(gen), u(gen))) * s.radius *
                               (k % 2 == 0 ? 1.0 + 1e-9 * u(gen) : 1.5 * (u(gen) + 1.0));
            ray->org = s.center + Vec3(u(gen), u(gen), u(gen)) * 20.0;
            ray->dir = glm::normalize(aim - ray->org);
        }
        const double distance = glm::length(s.center - ray->org);
        const double tMin = k % 5 == 1 ? distance + 2.0 * s.radius : 1e-9 * (k % 2);
        const double tMax = k % 3 == 0 ? 1e300 : distance * (1.0 + u(gen));
        outsideInterval += tMax < distance - s.radius || tMin > distance + s.radius;
        return RootQuery{ray, tMin, tMax, fromSurface};
    };
    ExpectBatchesAnswerAsOneByOne(20000, makeSphere, makeQuery, SphereNearestRoot,
                                  SphereNearestRoots);
    EXPECT_GT(outsideInterval, 10000);
}

TEST(Box, NearestRootsGiveEachRayItsOwnTestsAnswer) {
    // Through the box and past it, along an axis or a face's plane (a direction with zero
    // components, whose slab is skipped or rules the line out), and leaving a face.
    std::mt19937 gen(23);
    std::uniform_real_distribution<double> u(-1, 1);
    int alongFaces = 0;
    auto makeBox = [&](int i) {
        const Vec3 center = RandomPlace(gen, i);
        return Box{center, Vec3(u(gen) + 1.1, u(gen) + 1.1, u(gen) + 1.1)};
    };
    auto makeQuery = [&](const Box& b, int k, Ray* ray) {
        const Vec3 inside = b.center + b.halfSize * Vec3(u(gen), u(gen), u(gen)) * 1.3;
        const int axis = k % 3;
        bool fromSurface = false;
        if (k % 4 == 3) {  // from a face, outwards or inwards
            ray->org = inside;
            ray->org[axis] = b.center[axis] + (u(gen) < 0 ? -1.0 : 1.0) * b.halfSize[axis];
            ray->dir = glm::normalize(Vec3(u(gen), u(gen), u(gen)));
            fromSurface = true;
        } else if (k % 4 == 2) {  // in a face's plane or along an axis
            Vec3 dir(u(gen), u(gen), u(gen));
            dir[axis] = 0.0;
            if (k % 8 == 6) dir[(axis + 1) % 3] = 0.0;
            ray->org = inside;
            if (u(gen) < 0.0) ray->org[axis] = b.center[axis] + b.halfSize[axis];
            ray->org -= 20.0 * glm::normalize(dir);
            ray->dir = glm::normalize(dir);
            ++alongFaces;
        } else {
            ray->org = b.center + Vec3(u(gen), u(gen), u(gen)) * 20.0;
            ray->dir = glm::normalize(inside - ray->org);
        }
        const double tMax = k % 3 == 0 ? 1e300 : 20.0 * (1.0 + u(gen));
        return RootQuery{ray, k % 2 == 0 ? 0.0 : 1e-9, tMax, fromSurface};
    };
    ExpectBatchesAnswerAsOneByOne(20000, makeBox, makeQuery, NearestOfBoxRoots, BoxNearestRoots);
    EXPECT_GT(alongFaces, 10000);
}

TEST(Box, SlabsAndNormals) {
    const Box b{Vec3(0, 0, 0), Vec3(1, 2, 3)};
    const Roots r = BoxRoots(b, {Vec3(-5, 0, 0), Vec3(1, 0, 0)});
    ASSERT_EQ(r.count, 2);
    EXPECT_DOUBLE_EQ(r.t[0], 4.0);
    EXPECT_DOUBLE_EQ(r.t[1], 6.0);
    EXPECT_EQ(BoxNormal(b, Vec3(1, 0.5, 0.5)), Vec3(1, 0, 0));
    EXPECT_EQ(BoxNormal(b, Vec3(0.2, -2, 1)), Vec3(0, -1, 0));
    EXPECT_EQ(BoxRoots(b, {Vec3(-5, 2.5, 0), Vec3(1, 0, 0)}).count, 0);
}

TEST(Cone, CylinderAndTruncatedCone) {
    const Cone cyl = MakeCone(Vec3(0, 0, 0), 1.0, Vec3(0, 0, 4), 1.0);
    Roots r = ConeRoots(cyl, {Vec3(-5, 0, 2), Vec3(1, 0, 0)});
    ASSERT_EQ(r.count, 2);
    EXPECT_NEAR(r.t[0], 4.0, 1e-12);
    EXPECT_NEAR(r.t[1], 6.0, 1e-12);
    // Outside the height range: no hit (open, no caps).
    EXPECT_EQ(ConeRoots(cyl, {Vec3(-5, 0, 5), Vec3(1, 0, 0)}).count, 0);
    const Cone cone = MakeCone(Vec3(0, 0, 0), 2.0, Vec3(0, 0, 2), 1.0);
    r = ConeRoots(cone, {Vec3(-5, 0, 1), Vec3(1, 0, 0)});
    ASSERT_EQ(r.count, 2);
    EXPECT_NEAR(r.t[0], 3.5, 1e-12);  // radius 1.5 at height 1
    const Vec3 n = ConeNormal(cone, Vec3(-1.5, 0, 1));
    EXPECT_NEAR(n.x, -2.0 / std::sqrt(5.0), 1e-12);
    EXPECT_NEAR(n.z, 1.0 / std::sqrt(5.0), 1e-12);
}

TEST(Cone, GrazingRayAlongTheSideDoesNotProduceNaN) {
    const Cone cyl = MakeCone(Vec3(0, 0, 0), 1.0, Vec3(0, 0, 4), 1.0);
    const Roots r = ConeRoots(cyl, {Vec3(1, 0, -1), Vec3(0, 0, 1)});
    for (int i = 0; i < r.count; ++i) EXPECT_TRUE(std::isfinite(r.t[i]));
}

double TriangulatedArea(const std::vector<Vec3>& outline) {
    std::vector<std::array<int, 3>> tris;
    EXPECT_TRUE(TriangulatePolygon(outline, PolygonNormal(outline), &tris));
    double area = 0.0;
    for (const auto& t : tris)
        area += 0.5 * glm::length(
                          glm::cross(outline[t[1]] - outline[t[0]], outline[t[2]] - outline[t[0]]));
    return area;
}

TEST(Polygon, ConcaveOutlinesKeepTheirArea) {
    // An L shape (area 3) and a 5-point star.
    EXPECT_NEAR(
        TriangulatedArea({{0, 0, 0}, {2, 0, 0}, {2, 1, 0}, {1, 1, 0}, {1, 2, 0}, {0, 2, 0}}), 3.0,
        1e-12);
    std::vector<Vec3> star;
    for (int i = 0; i < 10; ++i) {
        const double a = i * M_PI / 5.0, r = (i % 2) ? 0.4 : 1.0;
        star.push_back({r * std::cos(a), r * std::sin(a), 0.0});
    }
    double shoelace = 0.0;
    for (size_t i = 0; i < star.size(); ++i) {
        const Vec3& a = star[i];
        const Vec3& b = star[(i + 1) % star.size()];
        shoelace += a.x * b.y - b.x * a.y;
    }
    EXPECT_NEAR(TriangulatedArea(star), 0.5 * std::abs(shoelace), 1e-12);
}

TEST(Polygon, NormalFollowsTheFirstThreeVertices) {
    EXPECT_EQ(PolygonNormal({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}), Vec3(0, 0, 1));
    EXPECT_EQ(PolygonNormal({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}), Vec3(0.0));  // collinear
    // First three collinear, polygon not: Newell's normal.
    EXPECT_EQ(PolygonNormal({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {2, 1, 0}}), Vec3(0, 0, 1));
}

TEST(Polygon, SelfCrossingOutlineIsReported) {
    std::vector<std::array<int, 3>> tris;
    const std::vector<Vec3> bowtie{{0, 0, 0}, {1, 1, 0}, {1, 0, 0}, {0, 1, 0}};
    EXPECT_FALSE(TriangulatePolygon(bowtie, Vec3(0, 0, 1), &tris));
}

// Three-vertex polygons take a short path: a triangle either way round gives itself, a
// flat one (collinear, repeated vertices, zero area) nothing.
TEST(Polygon, TrianglesGiveThemselvesOrNothing) {
    std::vector<std::array<int, 3>> tris;
    for (const std::vector<Vec3>& t :
         std::vector<std::vector<Vec3>>{{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}},
                                        {{0, 0, 0}, {0, 1, 0}, {1, 0, 0}},
                                        {{0, 0, 5}, {0, 3, 5}, {0, 0, 7}}}) {
        ASSERT_TRUE(TriangulatePolygon(t, PolygonNormal(t), &tris));
        EXPECT_EQ(tris, (std::vector<std::array<int, 3>>{{0, 1, 2}}));
    }
    for (const std::vector<Vec3>& flat :
         std::vector<std::vector<Vec3>>{{{0, 0, 0}, {1, 1, 1}, {2, 2, 2}},
                                        {{0, 0, 0}, {0, 0, 0}, {1, 0, 0}},
                                        {{1, 2, 3}, {1, 2, 3}, {1, 2, 3}}})
        EXPECT_FALSE(TriangulatePolygon(flat, Vec3(0, 0, 1), &tris));
}

TEST(Triangle, DegenerateAndHit) {
    EXPECT_TRUE(IsDegenerateTriangle({0, 0, 0}, {1, 1, 1}, {2, 2, 2}));
    EXPECT_TRUE(IsDegenerateTriangle({0, 0, 0}, {0, 0, 0}, {2, 2, 2}));
    TriangleHit h;
    ASSERT_TRUE(IntersectTriangle({0, 0, 0}, {1, 0, 0}, {0, 1, 0},
                                  {Vec3(0.25, 0.5, 1), Vec3(0, 0, -1)}, &h));
    EXPECT_DOUBLE_EQ(h.t, 1.0);
    EXPECT_DOUBLE_EQ(h.u, 0.25);
    EXPECT_DOUBLE_EQ(h.v, 0.5);
}

}  // namespace
}  // namespace sfft
