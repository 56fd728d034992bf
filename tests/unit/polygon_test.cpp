// TriangulatePolygon against the quadratic algorithm it replaced, kept here as the oracle: its
// triangles and its answer must not change (nor, then, any picture).
#include "geometry/polygon.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace sfft {
namespace {

using Outline = std::vector<Vec3>;
using Triangles = std::vector<std::array<int, 3>>;

namespace ReferenceTriangulation {

// The former TriangulatePolygon, unchanged: rescans after every removal, tests all pairs of
// edges for crossings, and tests every remaining vertex against each candidate ear.

Vec3 NewellNormal(const std::vector<Vec3>& p) {
    Vec3 n(0.0);
    for (size_t i = 0; i < p.size(); ++i) {
        const Vec3& a = p[i];
        const Vec3& b = p[(i + 1) % p.size()];
        n.x += (a.y - b.y) * (a.z + b.z);
        n.y += (a.z - b.z) * (a.x + b.x);
        n.z += (a.x - b.x) * (a.y + b.y);
    }
    return n;
}

double Extent(const std::vector<Vec3>& p) {
    Bounds3 b;
    for (const Vec3& v : p) b.Extend(v);
    return glm::length(b.upper - b.lower);
}

struct Point2 {
    double x, y;
};

double Cross2(const Point2& o, const Point2& a, const Point2& b) {
    return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
}

bool SegmentsCross(const Point2& a, const Point2& b, const Point2& c, const Point2& d) {
    const double d1 = Cross2(a, b, c), d2 = Cross2(a, b, d);
    const double d3 = Cross2(c, d, a), d4 = Cross2(c, d, b);
    return ((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0));
}

bool TriangulatePolygon(const std::vector<Vec3>& outline, const Vec3& normal,
                        std::vector<std::array<int, 3>>* triangles) {
    triangles->clear();
    int axis = 0;
    for (int i = 1; i < 3; ++i)
        if (std::abs(normal[i]) > std::abs(normal[axis])) axis = i;
    const int ua = (axis + 1) % 3, va = (axis + 2) % 3;
    const Vec3 newell = NewellNormal(outline);
    const bool flip = newell[axis] < 0.0;
    const double size = Extent(outline);
    const double eps = 1e-12 * size * size;

    auto project = [&](const Vec3& v) { return Point2{v[ua], flip ? -v[va] : v[va]}; };
    if (outline.size() == 3) {
        const Point2 t[3] = {project(outline[0]), project(outline[1]), project(outline[2])};
        for (int i = 0; i < 3; ++i) {
            const Point2 &a = t[(i + 2) % 3], &b = t[i], &c = t[(i + 1) % 3];
            if ((a.x == b.x && a.y == b.y) || std::abs(Cross2(a, b, c)) <= eps) return false;
        }
        if (Cross2(t[0], t[1], t[2]) > eps) triangles->push_back({0, 1, 2});
        return !triangles->empty();
    }

    std::vector<int> ring;
    std::vector<Point2> pts(outline.size());
    for (size_t i = 0; i < outline.size(); ++i) {
        pts[i] = project(outline[i]);
        ring.push_back(static_cast<int>(i));
    }
    bool changed = true;
    while (changed && ring.size() >= 3) {
        changed = false;
        for (size_t i = 0; i < ring.size() && ring.size() >= 3; ++i) {
            const Point2& a = pts[ring[(i + ring.size() - 1) % ring.size()]];
            const Point2& b = pts[ring[i]];
            const Point2& c = pts[ring[(i + 1) % ring.size()]];
            const bool same = a.x == b.x && a.y == b.y;
            if (same || std::abs(Cross2(a, b, c)) <= eps) {
                ring.erase(ring.begin() + static_cast<long>(i));
                changed = true;
                break;
            }
        }
    }
    if (ring.size() < 3) return false;
    for (size_t i = 0; i < ring.size(); ++i)
        for (size_t j = i + 2; j < ring.size(); ++j) {
            if (i == 0 && j == ring.size() - 1) continue;
            if (SegmentsCross(pts[ring[i]], pts[ring[(i + 1) % ring.size()]], pts[ring[j]],
                              pts[ring[(j + 1) % ring.size()]]))
                return false;
        }
    size_t guard = 0;
    while (ring.size() > 3) {
        bool clipped = false;
        for (size_t i = 0; i < ring.size(); ++i) {
            const int ia = ring[(i + ring.size() - 1) % ring.size()];
            const int ib = ring[i];
            const int ic = ring[(i + 1) % ring.size()];
            const Point2 &a = pts[ia], &b = pts[ib], &c = pts[ic];
            if (Cross2(a, b, c) <= eps) continue;
            bool empty = true;
            for (int k : ring) {
                if (k == ia || k == ib || k == ic) continue;
                const Point2& p = pts[k];
                if ((p.x == a.x && p.y == a.y) || (p.x == b.x && p.y == b.y) ||
                    (p.x == c.x && p.y == c.y))
                    continue;
                if (Cross2(a, b, p) >= 0 && Cross2(b, c, p) >= 0 && Cross2(c, a, p) >= 0) {
                    empty = false;
                    break;
                }
            }
            if (!empty) continue;
            triangles->push_back({ia, ib, ic});
            ring.erase(ring.begin() + static_cast<long>(i));
            clipped = true;
            break;
        }
        if (!clipped || ++guard > outline.size() * outline.size()) return false;
    }
    if (Cross2(pts[ring[0]], pts[ring[1]], pts[ring[2]]) > eps)
        triangles->push_back({ring[0], ring[1], ring[2]});
    return !triangles->empty();
}

}  // namespace ReferenceTriangulation

struct Point {
    double x, y;
};

// Places a plane outline in 3D: in one of the three axis planes (each projects onto a
// different pair of axes), or turned by a random rotation, and shifted off the origin.
Outline Place(const std::vector<Point>& flat, int plane, std::mt19937_64* rng) {
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const Vec3 shift(5 * u(*rng), 5 * u(*rng), 5 * u(*rng));
    Vec3 e1(1, 0, 0), e2(0, 1, 0);
    if (plane == 1) e1 = Vec3(0, 1, 0), e2 = Vec3(0, 0, 1);
    if (plane == 2) e1 = Vec3(0, 0, 1), e2 = Vec3(1, 0, 0);
    if (plane == 3) {
        e1 = glm::normalize(Vec3(u(*rng), u(*rng), u(*rng)));
        e2 = glm::normalize(glm::cross(e1, Vec3(u(*rng), u(*rng), u(*rng))));
    }
    Outline out;
    for (const Point& p : flat) out.push_back(shift + p.x * e1 + p.y * e2);
    return out;
}

// Repeated vertices and points on an edge (collinear, up to rounding) spliced in, and the
// winding reversed, some of the time each.
std::vector<Point> Roughen(std::vector<Point> p, std::mt19937_64* rng) {
    std::uniform_int_distribution<int> pick(0, 9);
    std::vector<Point> out;
    for (size_t i = 0; i < p.size(); ++i) {
        out.push_back(p[i]);
        const Point& q = p[(i + 1) % p.size()];
        const int r = pick(*rng);
        if (r == 0) out.push_back(p[i]);
        if (r == 1) out.push_back({0.5 * (p[i].x + q.x), 0.5 * (p[i].y + q.y)});
        if (r == 2) out.push_back({0.25 * p[i].x + 0.75 * q.x, 0.25 * p[i].y + 0.75 * q.y});
    }
    if (pick(*rng) < 5) std::reverse(out.begin(), out.end());
    return out;
}

// Star-shaped about the origin: sorted random angles, random radii.
std::vector<Point> StarShaped(int n, std::mt19937_64* rng) {
    std::uniform_real_distribution<double> angle(0.0, 2.0 * M_PI), radius(0.1, 1.0);
    std::vector<double> a(static_cast<size_t>(n));
    for (double& t : a) t = angle(*rng);
    std::sort(a.begin(), a.end());
    std::vector<Point> p;
    for (double t : a) {
        const double r = radius(*rng);
        p.push_back({r * std::cos(t), r * std::sin(t)});
    }
    return p;
}

// A comb: a base and teeth of random widths and heights, the gaps between them of random
// depths; teeth widths and gaps on a coarse grid, so many vertices line up exactly.
std::vector<Point> Comb(int teeth, std::mt19937_64* rng) {
    std::uniform_int_distribution<int> step(1, 3), height(2, 9);
    std::vector<Point> p{{0, 0}};
    double x = 0;
    std::vector<Point> top;
    for (int t = 0; t < teeth; ++t) {
        const double h = static_cast<double>(height(*rng));
        top.push_back({x, h});
        x += step(*rng);
        top.push_back({x, h});
        top.push_back({x, 1.0 + 0.1 * step(*rng)});
        x += step(*rng);
        top.push_back({x, 1.0 + 0.1 * step(*rng)});
    }
    top.push_back({x, static_cast<double>(height(*rng))});
    p.push_back({x, 0});
    for (auto it = top.rbegin(); it != top.rend(); ++it) p.push_back(*it);
    return p;
}

// A zig-zag: a base and a saw-tooth top of random tooth heights.
std::vector<Point> ZigZag(int teeth, std::mt19937_64* rng) {
    std::uniform_real_distribution<double> h(0.2, 1.0);
    std::vector<Point> p{{0, 0}, {1, 0}};
    for (int i = 2 * teeth; i >= 0; --i)
        p.push_back({static_cast<double>(i) / (2 * teeth), i % 2 ? 1.0 + h(*rng) : 1.0});
    return p;
}

// A thick spiral arm: out along one Archimedean spiral and back along a narrower one.
std::vector<Point> Spiral(int n, double turns, std::mt19937_64* rng) {
    std::uniform_real_distribution<double> u(0.3, 0.9);
    const double width = u(*rng), pitch = 1.0;
    std::vector<Point> p;
    for (int i = 0; i < n; ++i) {
        const double t = 2 * M_PI * turns * i / (n - 1), r = 1.0 + pitch * t / (2 * M_PI);
        p.push_back({r * std::cos(t), r * std::sin(t)});
    }
    for (int i = n - 1; i >= 0; --i) {
        const double t = 2 * M_PI * turns * i / (n - 1);
        const double r = 1.0 + pitch * t / (2 * M_PI) - width;
        p.push_back({r * std::cos(t), r * std::sin(t)});
    }
    return p;
}

// The area of the triangles, and of the outline (Newell), for a triangulation that must cover it.
double TrianglesArea(const Outline& outline, const Triangles& tris) {
    double area = 0.0;
    for (const auto& t : tris)
        area += 0.5 * glm::length(
                          glm::cross(outline[t[1]] - outline[t[0]], outline[t[2]] - outline[t[0]]));
    return area;
}
double OutlineArea(const Outline& p) {
    Vec3 n(0.0);
    for (size_t i = 0; i < p.size(); ++i) n += glm::cross(p[i], p[(i + 1) % p.size()]);
    return 0.5 * glm::length(n);
}

// Both algorithms on one outline: the same triangles where the old one succeeds. Where it
// gave up for want of an ear, with clipping left with corners flat within the tolerance, the
// new one drops those corners and goes on: the old triangles must then begin its list, and
// the whole must cover the outline's area.
::testing::AssertionResult SameAsReference(const Outline& outline, const Vec3& normal) {
    Triangles expected, actual{{7, 7, 7}};
    const bool expectedOk = ReferenceTriangulation::TriangulatePolygon(outline, normal, &expected);
    const bool actualOk = TriangulatePolygon(outline, normal, &actual);
    if (expectedOk == actualOk && expected == actual) return ::testing::AssertionSuccess();
    if (!expectedOk && actualOk && !expected.empty() && actual.size() >= expected.size() &&
        std::equal(expected.begin(), expected.end(), actual.begin())) {
        const double want = OutlineArea(outline), got = TrianglesArea(outline, actual);
        if (std::abs(got - want) <= 1e-6 * want) return ::testing::AssertionSuccess();
        return ::testing::AssertionFailure()
               << "went on past the old one's stall, but covers " << got << " of " << want;
    }
    auto failure = ::testing::AssertionFailure();
    failure << "reference " << expectedOk << " with " << expected.size() << " triangles, new "
            << actualOk << " with " << actual.size() << " triangles";
    for (size_t i = 0; i < std::min(expected.size(), actual.size()); ++i)
        if (expected[i] != actual[i]) {
            failure << "; first difference at triangle " << i;
            break;
        }
    failure << "; outline of " << outline.size() << ":";
    for (const Vec3& v : outline) failure << " (" << v.x << " " << v.y << " " << v.z << ")";
    return failure;
}

// With the normal the scene builder passes.
::testing::AssertionResult SameAsReference(const Outline& outline) {
    return SameAsReference(outline, PolygonNormal(outline));
}

TEST(PolygonTriangulation, RandomStarShapedPolygonsMatchTheReference) {
    std::mt19937_64 rng(1);
    std::uniform_int_distribution<int> size(4, 60);
    int triangulated = 0;
    for (int i = 0; i < 2000; ++i) {
        const Outline outline = Place(Roughen(StarShaped(size(rng), &rng), &rng), i % 4, &rng);
        ASSERT_TRUE(SameAsReference(outline)) << "polygon " << i;
        Triangles tris;
        triangulated += TriangulatePolygon(outline, PolygonNormal(outline), &tris);
    }
    EXPECT_GT(triangulated, 1600);  // the comparison is mostly of triangulations
}

// Few vertices on a small integer grid: exact collinear runs, repeated points, spikes that
// double back, and vertices on other edges, all of which the removal and clipping must treat
// as before.
TEST(PolygonTriangulation, GridSnappedStarShapedPolygonsMatchTheReference) {
    std::mt19937_64 rng(2);
    std::uniform_int_distribution<int> size(4, 16);
    for (int i = 0; i < 3000; ++i) {
        std::vector<Point> p = StarShaped(size(rng), &rng);
        for (Point& q : p) q = {std::round(4 * q.x), std::round(4 * q.y)};
        const Outline outline = Place(p, i % 3, &rng);
        ASSERT_TRUE(SameAsReference(outline)) << "polygon " << i;
    }
}

TEST(PolygonTriangulation, CombsZigZagsAndSpiralsMatchTheReference) {
    std::mt19937_64 rng(3);
    std::uniform_int_distribution<int> teeth(1, 30);
    for (int i = 0; i < 400; ++i) {
        ASSERT_TRUE(SameAsReference(Place(Roughen(Comb(teeth(rng), &rng), &rng), i % 4, &rng)))
            << "comb " << i;
        ASSERT_TRUE(SameAsReference(Place(Roughen(ZigZag(teeth(rng), &rng), &rng), i % 4, &rng)))
            << "zig-zag " << i;
    }
    std::uniform_int_distribution<int> points(8, 120);
    std::uniform_real_distribution<double> turns(0.5, 3.0);
    for (int i = 0; i < 300; ++i)
        ASSERT_TRUE(SameAsReference(
            Place(Roughen(Spiral(points(rng), turns(rng), &rng), &rng), i % 4, &rng)))
            << "spiral " << i;
}

// Larger polygons: the k-d tree of the remaining vertices gets several levels.
TEST(PolygonTriangulation, LargerPolygonsMatchTheReference) {
    std::mt19937_64 rng(4);
    for (int n : {500, 1500}) {
        ASSERT_TRUE(SameAsReference(Place(StarShaped(n, &rng), 3, &rng))) << n;
        ASSERT_TRUE(SameAsReference(Place(Comb(n / 4, &rng), 0, &rng))) << n;
        ASSERT_TRUE(SameAsReference(Place(ZigZag(n / 2, &rng), 1, &rng))) << n;
        ASSERT_TRUE(SameAsReference(Place(Spiral(n / 2, 4.0, &rng), 2, &rng))) << n;
        std::vector<Point> star;
        for (int i = 0; i < n; ++i) {
            const double t = 2 * M_PI * i / n, r = i % 2 ? 0.5 : 1.0;
            star.push_back({r * std::cos(t), r * std::sin(t)});
        }
        ASSERT_TRUE(SameAsReference(Place(star, 0, &rng))) << n;
    }
}

// A star whose inner vertices, once its spikes are clipped, have flat corners within the
// tolerance: the old algorithm found no ear left and refused the outline (a triangle fan was
// drawn instead); now those corners go and the inner circle is triangulated too.
TEST(PolygonTriangulation, StarLeftWithFlatCornersIsTriangulated) {
    const int n = 4000;
    std::vector<Point> star;
    for (int i = 0; i < n; ++i) {
        const double t = 2 * M_PI * i / n, r = i % 2 ? 0.01 : 1.0;
        star.push_back({r * std::cos(t), r * std::sin(t)});
    }
    std::mt19937_64 rng(8);
    const Outline outline = Place(star, 0, &rng);
    ASSERT_TRUE(SameAsReference(outline));
    Triangles tris;
    EXPECT_TRUE(TriangulatePolygon(outline, PolygonNormal(outline), &tris));
    EXPECT_GT(tris.size(), static_cast<size_t>(n / 2));
    EXPECT_NEAR(TrianglesArea(outline, tris), OutlineArea(outline), 1e-6 * OutlineArea(outline));
}

// Random points in random order mostly cross themselves; star-shaped outlines with two
// vertices swapped often do. Both must be refused alike, and the rest triangulated alike.
TEST(PolygonTriangulation, SelfCrossingOutlinesMatchTheReference) {
    std::mt19937_64 rng(5);
    std::uniform_int_distribution<int> size(4, 40);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    int refused = 0;
    for (int i = 0; i < 2000; ++i) {
        std::vector<Point> p;
        if (i % 2) {
            const int n = size(rng);
            for (int k = 0; k < n; ++k) p.push_back({u(rng), u(rng)});
        } else {
            p = StarShaped(size(rng), &rng);
            std::uniform_int_distribution<size_t> at(0, p.size() - 1);
            const size_t from = at(rng), to = at(rng);
            std::swap(p[from], p[to]);
        }
        if (i % 5 == 0)
            for (Point& q : p) q = {std::round(4 * q.x), std::round(4 * q.y)};
        const Outline outline = Place(p, i % 4, &rng);
        ASSERT_TRUE(SameAsReference(outline)) << "outline " << i;
        Triangles tris;
        refused += !TriangulatePolygon(outline, PolygonNormal(outline), &tris);
    }
    EXPECT_GT(refused, 1000);
}

// Edges on nearly one line: SegmentsCross's signs for them are rounding noise, and the reference
// calls some such outlines crossing however far apart the edges are. Combs in a tilted plane
// have the tops of their teeth in line, regular stars turned in their plane have edges across
// the centre nearly in line.
TEST(PolygonTriangulation, OutlinesWithEdgesInLineMatchTheReference) {
    auto comb = [](int teeth) {
        std::vector<Point> out{{0, 0}};
        std::vector<Point> top;
        double x = 0;
        for (int t = 0; t < teeth; ++t) {
            top.push_back({0.1 * x, 0.3});
            top.push_back({0.1 * (x += 1), 0.3});
            top.push_back({0.1 * x, 0.1});
            top.push_back({0.1 * (x += 1), 0.1});
        }
        top.push_back({0.1 * x, 0.3});
        out.push_back({0.1 * x, 0});
        out.insert(out.end(), top.rbegin(), top.rend());
        return out;
    };
    // One the reference refuses, in a plane of fixed (not random) orientation.
    const int k = 18;
    const Vec3 e1 = glm::normalize(Vec3(1.0, 0.1 * k, 0.7 - 0.03 * k));
    const Vec3 e2 = glm::normalize(glm::cross(e1, Vec3(0.3, 1.0, 0.1 * k)));
    Outline refused;
    for (const Point& q : comb(45)) refused.push_back(Vec3(0.5, -0.25, 2.0) + q.x * e1 + q.y * e2);
    EXPECT_TRUE(SameAsReference(refused));
    Triangles tris;
    EXPECT_FALSE(TriangulatePolygon(refused, PolygonNormal(refused), &tris));
    EXPECT_TRUE(tris.empty());

    std::mt19937_64 rng(10);
    std::uniform_int_distribution<int> teeth(20, 80);
    for (int i = 0; i < 100; ++i)
        ASSERT_TRUE(SameAsReference(Place(comb(teeth(rng)), 3, &rng))) << "comb " << i;
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::uniform_int_distribution<int> points(3, 200);
    for (int i = 0; i < 200; ++i) {
        const int n = 2 * points(rng);
        const double inner = 0.3 + 0.3 * (u(rng) + 1.0), phase = M_PI * u(rng);
        std::vector<Point> star;
        for (int k = 0; k < n; ++k) {
            const double t = phase + 2 * M_PI * k / n, r = k % 2 ? inner : 1.0;
            star.push_back({r * std::cos(t), r * std::sin(t)});
        }
        ASSERT_TRUE(SameAsReference(Place(star, i % 4, &rng))) << "star " << i;
    }
}

// Vertices an ulp or two from another vertex or from an edge: the signs are noise there too.
TEST(PolygonTriangulation, VerticesAnUlpFromOthersMatchTheReference) {
    std::mt19937_64 rng(11);
    std::uniform_int_distribution<int> size(4, 30), coin(0, 1), steps(0, 2);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int i = 0; i < 3000; ++i) {
        std::vector<Point> p = StarShaped(size(rng), &rng);
        std::uniform_int_distribution<size_t> at(0, p.size() - 1);
        const size_t from = at(rng), to = at(rng);
        Point q = p[from];
        if (i % 2) {
            const Point& r = p[(from + 1) % p.size()];
            const double s = u(rng);
            q = {s * q.x + (1 - s) * r.x, s * q.y + (1 - s) * r.y};
        }
        double& c = coin(rng) ? q.x : q.y;
        for (int k = steps(rng); k > 0; --k) c = std::nextafter(c, coin(rng) ? 2.0 : -2.0);
        if (i % 2)
            p.insert(p.begin() + static_cast<long>(to), q);
        else
            p[to] = q;
        ASSERT_TRUE(SameAsReference(Place(p, 0, &rng))) << i;
    }
}

// Outlines found by comparing the two on millions of random ones, each of which a part of the
// crossing test exists for: two vertices an ulp apart (one with both edges to its left, one
// with both to its right), a vertex an ulp off an edge, and edges with a point at infinity.
TEST(PolygonTriangulation, NearDegenerateOutlinesMatchTheReference) {
    const double inf = std::numeric_limits<double>::infinity();
    auto flat = [](const std::vector<Point>& p) {
        Outline out;
        for (const Point& q : p) out.push_back({q.x, q.y, 0.0});
        return out;
    };
    const Outline twoAtOnePoint = flat({{0.4595868496148704, 0.19265176886252416},
                                        {0.0050001934750380367, -0.16643644079289835},
                                        {0.4801887655052966, 0.29141008698359533},
                                        {-0.12495174976859738, -0.18366983433178063},
                                        {0.46746853286971091, 0.59259375229779354},
                                        {0.27947626553088445, 0.49576594750039438},
                                        {-0.4033669044995542, -0.20875019292521008},
                                        {-0.091774898882214073, 0.22210662129069805},
                                        {-0.38844005696839773, 0.68495666019902413},
                                        {-0.66037181260648403, 0.2228821183963714},
                                        {-0.74031054378020622, -0.082399466354191583},
                                        {-0.40336690449955426, -0.2087501929252101},
                                        {-0.67058324862557683, -0.4772834554265859},
                                        {-0.47325810564273912, -0.39578806143673156},
                                        {0.082354016708492711, -0.21093779985346803},
                                        {0.096833274726680574, -0.22016927378259915},
                                        {0.285475000176449, -0.27951722410763075}});
    const Outline onAnEdge = flat({{0.57802435136381891, -0.69166978804814805},
                                   {0.19076375310856061, -0.33442581243106106},
                                   {-0.19181318116272592, -0.41670434908953968},
                                   {-0.16889439582272942, -0.28784323251522481},
                                   {-0.64534710029099218, -0.40769486847182868},
                                   {-0.58646395976309085, 0.80203039933617959},
                                   {-0.33307386122570098, 0.76066314639906318},
                                   {-0.12626978003253772, 0.47146603141719873},
                                   {-0.19095772632120434, -0.41652037152520516},
                                   {0.087889759101339976, 0.75289667199903865},
                                   {0.10387134479368651, 0.35682739185918527},
                                   {0.43022447570423472, 0.86951616362906137},
                                   {0.8393963598778027, 0.48379440706350435},
                                   {0.25092572497637905, 0.053889805765642645},
                                   {0.33865979688711328, 0.062667638080029064}});
    const Outline infinite =
        flat({{-1, 2}, {inf, 1}, {3, 2}, {3, 1}, {-2, inf}, {-3, inf}, {-3, 2}});
    for (const Outline* outline : {&twoAtOnePoint, &onAnEdge}) {
        EXPECT_TRUE(SameAsReference(*outline));
        Triangles tris;
        EXPECT_FALSE(TriangulatePolygon(*outline, PolygonNormal(*outline), &tris));
        EXPECT_TRUE(tris.empty());  // refused as crossing
    }
    EXPECT_TRUE(SameAsReference(infinite, Vec3(0, 0, 1)));
    Triangles tris;
    EXPECT_FALSE(TriangulatePolygon(infinite, Vec3(0, 0, 1), &tris));
    EXPECT_TRUE(tris.empty());
}

// Outlines that touch themselves: a square with a square hole joined by a slit walked both
// ways, and two squares sharing a corner. The crossing test must still say they do not cross.
TEST(PolygonTriangulation, TouchingOutlinesAreNotCalledCrossing) {
    std::mt19937_64 rng(6);
    const Outline keyhole = Place({{0, 0},
                                   {4, 0},
                                   {4, 4},
                                   {0, 4},
                                   {0, 2},
                                   {1, 2},
                                   {1, 3},
                                   {3, 3},
                                   {3, 1},
                                   {1, 1},
                                   {1, 2},
                                   {0, 2}},
                                  0, &rng);
    EXPECT_TRUE(SameAsReference(keyhole));
    Triangles tris;
    EXPECT_TRUE(TriangulatePolygon(keyhole, PolygonNormal(keyhole), &tris));
    const Outline corners =
        Place({{0, 0}, {1, 0}, {1, 1}, {2, 1}, {2, 2}, {1, 2}, {1, 1}, {0, 1}}, 0, &rng);
    EXPECT_TRUE(SameAsReference(corners));
    EXPECT_TRUE(TriangulatePolygon(corners, PolygonNormal(corners), &tris));
}

// Far from unit size (where products of coordinates underflow or come near overflowing), and
// with coordinates that are not numbers, the results must still be the reference's.
TEST(PolygonTriangulation, ExtremeScalesAndNonNumbersMatchTheReference) {
    std::mt19937_64 rng(9);
    std::uniform_int_distribution<int> size(4, 30);
    for (double scale : {1e-160, 1e-100, 1e100, 1e150, 1e155}) {
        for (int i = 0; i < 100; ++i) {
            std::vector<Point> p = i % 2 ? StarShaped(size(rng), &rng) : Comb(size(rng) / 4, &rng);
            for (Point& q : p) q = {q.x * scale, q.y * scale};
            ASSERT_TRUE(SameAsReference(Place(p, 0, &rng))) << scale << " " << i;
        }
    }
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double inf = std::numeric_limits<double>::infinity();
    for (int i = 0; i < 300; ++i) {
        Outline outline = Place(Roughen(StarShaped(size(rng), &rng), &rng), i % 4, &rng);
        std::uniform_int_distribution<size_t> at(0, outline.size() - 1);
        outline[at(rng)][i % 3] = i % 5 == 0 ? inf : nan;
        if (i % 3 == 0) outline[at(rng)][(i + 1) % 3] = nan;
        ASSERT_TRUE(SameAsReference(outline)) << i;
    }
}

double ShoelaceArea(const Outline& p, const std::vector<int>& ids) {
    double twice = 0.0;
    for (size_t i = 0; i < ids.size(); ++i) {
        const Vec3 &a = p[static_cast<size_t>(ids[i])],
                   &b = p[static_cast<size_t>(ids[(i + 1) % ids.size()])];
        twice += a.x * b.y - b.x * a.y;
    }
    return 0.5 * std::abs(twice);
}

// The triangles cover the polygon of the vertices they use, each counter-clockwise in the
// polygon's plane, without overlap (their areas add up to its area).
void ExpectTriangulationOf(const Outline& p, const Triangles& tris) {
    std::vector<int> used;
    for (const auto& t : tris) used.insert(used.end(), t.begin(), t.end());
    std::sort(used.begin(), used.end());
    used.erase(std::unique(used.begin(), used.end()), used.end());
    ASSERT_EQ(tris.size() + 2, used.size());
    double sum = 0.0;
    for (const auto& t : tris) {
        const Vec3 &a = p[static_cast<size_t>(t[0])], &b = p[static_cast<size_t>(t[1])],
                   &c = p[static_cast<size_t>(t[2])];
        const double twice = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
        ASSERT_GT(twice, 0.0);
        sum += 0.5 * twice;
    }
    EXPECT_NEAR(sum, ShoelaceArea(p, used), 1e-9 * sum);
}

// Polygons far beyond what the quadratic algorithm could do in a test: only properties here.
TEST(PolygonTriangulation, HundredsOfThousandsOfVertices) {
    const int n = 200000;
    Outline circle, star, zigzag;
    for (int i = 0; i < n; ++i) {
        const double t = 2 * M_PI * i / n, r = i % 2 ? 0.5 : 1.0;
        circle.push_back({std::cos(t), std::sin(t), 0.0});
        star.push_back({r * std::cos(t), r * std::sin(t), 0.0});
    }
    zigzag.push_back({0, 0, 0});
    zigzag.push_back({1, 0, 0});
    for (int i = n / 2 - 3; i >= 0; --i)
        zigzag.push_back({static_cast<double>(i) / (n / 2 - 3), i % 2 ? 1.5 : 1.0, 0.0});
    Triangles tris;

    // Neighbouring corners of so fine a circle are flat within the tolerance: vertices go
    // until the rest have corners, which are then triangulated.
    ASSERT_TRUE(TriangulatePolygon(circle, PolygonNormal(circle), &tris));
    ExpectTriangulationOf(circle, tris);
    std::vector<int> all(static_cast<size_t>(n));
    for (int i = 0; i < n; ++i) all[static_cast<size_t>(i)] = i;
    double area = 0.0;
    for (const auto& t : tris)
        area +=
            0.5 * glm::length(glm::cross(circle[t[1]] - circle[t[0]], circle[t[2]] - circle[t[0]]));
    EXPECT_NEAR(area, ShoelaceArea(circle, all), 1e-6 * area);

    ASSERT_TRUE(TriangulatePolygon(zigzag, PolygonNormal(zigzag), &tris));
    EXPECT_EQ(tris.size(), zigzag.size() - 2);
    ExpectTriangulationOf(zigzag, tris);

    // Each spike of the star is an ear, clipped in order; what is left is a circle of inner
    // vertices whose corners are all flat within the tolerance: they go, and the rest is
    // triangulated (StarLeftWithFlatCorners... on a smaller star).
    EXPECT_TRUE(TriangulatePolygon(star, PolygonNormal(star), &tris));
    ASSERT_GT(tris.size(), static_cast<size_t>(n / 2));
    EXPECT_EQ(tris[0], (std::array<int, 3>{n - 1, 0, 1}));
    for (int k = 1; k < n / 2; ++k)
        ASSERT_EQ(tris[static_cast<size_t>(k)], (std::array<int, 3>{2 * k - 1, 2 * k, 2 * k + 1}));
    EXPECT_NEAR(TrianglesArea(star, tris), OutlineArea(star), 1e-6 * OutlineArea(star));
}

}  // namespace
}  // namespace sfft
