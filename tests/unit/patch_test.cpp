#include "geometry/patch.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "geometry/patch_tessellation.h"

namespace sfft {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double MaxAbs(const Vec3& a) {
    return std::max({std::abs(a.x), std::abs(a.y), std::abs(a.z)});
}

// ---- Patches built here --------------------------------------------------------------------

using Grid = std::function<Vec3(int row, int col)>;

// The 12 SFF points of the 4 x 4 window of a grid from row r0 and column c0 (sff.md §12
// picture: points 1-2 on the first row, 3-6 and 7-10 on the middle rows, 11-12 on the last).
std::array<Vec3, 12> WindowPoints(const Grid& g, int r0 = 0, int c0 = 0) {
    std::array<Vec3, 12> q;
    const int rows[12] = {0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3};
    const int cols[12] = {1, 2, 0, 1, 2, 3, 0, 1, 2, 3, 1, 2};
    for (int k = 0; k < 12; ++k) q[k] = g(r0 + rows[k], c0 + cols[k]);
    return q;
}

// Points on the sphere of radius 3, like the reference's `dome`: convex, normal outwards.
Vec3 DomePoint(int r, int c) {
    const double x = c - 1.5, y = r - 1.5;
    return {x, y, std::sqrt(9.0 - x * x - y * y)};
}

// A wavy, unevenly spaced surface that a ray can cross several times.
Vec3 WavyPoint(int r, int c) {
    const double x = c - 1.5 + 0.15 * r, y = r - 1.5 + 0.1 * c * c;
    return {x, y, 0.8 * std::sin(2.1 * x + 0.4 * y) + 0.3 * x * y};
}

// Direct evaluation of sff.md §12: Catmull-Rom boundary curves, Coons blend 3t^2 - 2t^3.
Vec3 CatmullRom(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d, double t) {
    return 0.5 * (2.0 * b + (c - a) * t + (2.0 * a - 5.0 * b + 4.0 * c - d) * t * t +
                  (-a + 3.0 * b - 3.0 * c + d) * t * t * t);
}

Vec3 CoonsPoint(const std::array<Vec3, 12>& q, double u, double v) {
    const double hu = u * u * (3.0 - 2.0 * u), hv = v * v * (3.0 - 2.0 * v);
    const Vec3 v0 = CatmullRom(q[2], q[3], q[4], q[5], u),
               v1 = CatmullRom(q[6], q[7], q[8], q[9], u);
    const Vec3 u0 = CatmullRom(q[0], q[3], q[7], q[10], v);
    const Vec3 u1 = CatmullRom(q[1], q[4], q[8], q[11], v);
    return (1 - hv) * v0 + hv * v1 + (1 - hu) * u0 + hu * u1 -
           ((1 - hu) * (1 - hv) * q[3] + hu * (1 - hv) * q[4] + (1 - hu) * hv * q[7] +
            hu * hv * q[8]);
}

// How far the surface point of a hit is from the ray point at its t.
double Residual(const Patch& p, const Ray& ray, const PatchHit& h) {
    return glm::length(PatchPoint(p, h.u, h.v) - (ray.org + h.t * ray.dir));
}

// ---- Reference tables ----------------------------------------------------------------------

std::filesystem::path SharedDir() {
    if (const char* env = std::getenv("SFFTRACE_SHARED")) return env;
    // tests/unit/patch_test.cpp -> repository root -> ../shared
    return std::filesystem::path(__FILE__).parent_path().parent_path().parent_path().parent_path() /
           "shared";
}

using Row = std::map<std::string, std::string>;

std::vector<Row> ReadTable(const std::string& name) {
    std::ifstream in(SharedDir() / "reference" / "tables" / name);
    std::vector<Row> rows;
    std::string line, field;
    if (!std::getline(in, line)) return rows;
    std::vector<std::string> header;
    for (std::istringstream s(line); std::getline(s, field, '\t');) header.push_back(field);
    while (std::getline(in, line)) {
        Row row;
        std::istringstream s(line);
        for (size_t k = 0; k < header.size() && std::getline(s, field, '\t'); ++k)
            row[header[k]] = field;
        rows.push_back(row);
    }
    return rows;
}

double Num(const Row& r, const std::string& key) {
    return std::stod(r.at(key));
}
Vec3 Num3(const Row& r, const std::string& x, const std::string& y, const std::string& z) {
    return {Num(r, x), Num(r, y), Num(r, z)};
}

// The three patches of patch_points.tsv with their grid and ray tables.
class PatchTables : public ::testing::Test {
  protected:
    void SetUp() override {
        grid_ = ReadTable("patch.tsv");
        rays_ = ReadTable("patch_rays.tsv");
        std::map<std::string, std::array<Vec3, 12>> points;
        for (const Row& r : ReadTable("patch_points.tsv")) {
            const std::string& pos = r.at("position");
            if (pos.find_first_not_of("0123456789") == std::string::npos)
                points[r.at("patch")][std::stoi(pos) - 1] = Num3(r, "x", "y", "z");
        }
        for (const auto& [name, q] : points) patches_[name] = MakePatch(q);
        if (grid_.empty() || rays_.empty() || patches_.size() != 3)
            GTEST_SKIP() << "reference tables not found under "
                         << (SharedDir() / "reference" / "tables").string()
                         << " (set SFFTRACE_SHARED to the shared directory)";
    }

    std::vector<Row> grid_, rays_;
    std::map<std::string, Patch> patches_;
};

TEST_F(PatchTables, EvaluationMatchesReferenceGrid) {
    double point = 0, partial = 0, normal = 0;
    for (const Row& r : grid_) {
        const Patch& p = patches_.at(r.at("patch"));
        const double u = Num(r, "u"), v = Num(r, "v");
        Vec3 du, dv;
        PatchDerivatives(p, u, v, &du, &dv);
        point = std::max(point, MaxAbs(PatchPoint(p, u, v) - Num3(r, "px", "py", "pz")));
        partial = std::max({partial, MaxAbs(du - Num3(r, "dpdu_x", "dpdu_y", "dpdu_z")),
                            MaxAbs(dv - Num3(r, "dpdv_x", "dpdv_y", "dpdv_z"))});
        normal = std::max(normal, MaxAbs(PatchNormal(p, u, v) - Num3(r, "nx", "ny", "nz")));
    }
    EXPECT_EQ(grid_.size(), 3u * 81u);
    EXPECT_LE(point, 1e-12);
    EXPECT_LE(partial, 1e-12);
    EXPECT_LE(normal, 1e-12);
    std::printf("[ measured ] grid max error: point %.2g, partials %.2g, normal %.2g\n", point,
                partial, normal);
}

TEST_F(PatchTables, BoundsContainTheGrid) {
    for (const Row& r : grid_) {
        const Bounds3 b = PatchBounds(patches_.at(r.at("patch")));
        const Vec3 q = Num3(r, "px", "py", "pz");
        EXPECT_TRUE(glm::all(glm::lessThanEqual(b.lower, q)) &&
                    glm::all(glm::lessThanEqual(q, b.upper)))
            << r.at("patch") << " u=" << r.at("u") << " v=" << r.at("v");
    }
}

TEST_F(PatchTables, IntersectionMatchesReferenceRays) {
    double dt = 0, duv = 0, dn = 0;
    int hits = 0;
    for (const Row& r : rays_) {
        const Ray ray{Num3(r, "ox", "oy", "oz"), Num3(r, "dx", "dy", "dz")};
        const Patch& p = patches_.at(r.at("patch"));
        PatchHit h;
        const bool hit = IntersectPatch(p, ray, Num(r, "threshold_distance"), kInf, &h);
        const std::string what = r.at("patch") + " ray " + r.at("ray");
        if (r.at("distance") == "miss") {
            EXPECT_FALSE(hit) << what << " hit at t=" << h.t;
            continue;
        }
        ASSERT_TRUE(hit) << what;
        ++hits;
        dt = std::max(dt, std::abs(h.t - Num(r, "distance")));
        duv = std::max({duv, std::abs(h.u - Num(r, "u")), std::abs(h.v - Num(r, "v"))});
        dn = std::max(dn, MaxAbs(h.normal - Num3(r, "nx", "ny", "nz")));
        EXPECT_LE(Residual(p, ray, h), 1e-12) << what;
    }
    EXPECT_EQ(hits, 3 * 17);
    EXPECT_LE(dt, 1e-9);
    EXPECT_LE(duv, 1e-9);
    EXPECT_LE(dn, 1e-9);
    std::printf("[ measured ] ray max error: t %.2g, u/v %.2g, normal %.2g\n", dt, duv, dn);
}

// ---- Evaluation ----------------------------------------------------------------------------

TEST(Patch, BezierFormEqualsCoonsPatch) {
    std::mt19937 gen(3);
    std::uniform_real_distribution<double> coord(-2, 2), param(0, 1);
    for (int trial = 0; trial < 50; ++trial) {
        std::array<Vec3, 12> q;
        for (Vec3& p : q) p = Vec3(coord(gen), coord(gen), coord(gen));
        const Patch patch = MakePatch(q);
        for (int k = 0; k < 20; ++k) {
            const double u = param(gen), v = param(gen), h = 1e-5;
            EXPECT_LE(MaxAbs(PatchPoint(patch, u, v) - CoonsPoint(q, u, v)), 1e-13);
            // The partials against central differences of the direct form (error ~h^2).
            Vec3 du, dv;
            PatchDerivatives(patch, u, v, &du, &dv);
            EXPECT_LE(MaxAbs(du - (CoonsPoint(q, u + h, v) - CoonsPoint(q, u - h, v)) / (2 * h)),
                      1e-7);
            EXPECT_LE(MaxAbs(dv - (CoonsPoint(q, u, v + h) - CoonsPoint(q, u, v - h)) / (2 * h)),
                      1e-7);
        }
        // The corners interpolate SFF points 4, 5, 8, 9.
        EXPECT_EQ(PatchPoint(patch, 0, 0), q[3]);
        EXPECT_EQ(PatchPoint(patch, 1, 0), q[4]);
        EXPECT_EQ(PatchPoint(patch, 0, 1), q[7]);
        EXPECT_EQ(PatchPoint(patch, 1, 1), q[8]);
    }
}

TEST(Patch, BoundsContainTheSurface) {
    const Patch p = MakePatch(WindowPoints(WavyPoint));
    const Bounds3 b = PatchBounds(p);
    for (int j = 0; j <= 64; ++j) {
        for (int i = 0; i <= 64; ++i) {
            const Vec3 q = PatchPoint(p, i / 64.0, j / 64.0);
            ASSERT_TRUE(glm::all(glm::lessThanEqual(b.lower, q)) &&
                        glm::all(glm::lessThanEqual(q, b.upper)));
        }
    }
}

TEST(Patch, NormalAtCollapsedEdgeIsItsLimit) {
    // All of the row v = 1 collapsed onto one point: dS/du vanishes there, and the normal is
    // the limit from inside, the same all along the edge (its ends, where the blend's zero
    // slope meets the collapse, have other limits).
    const Grid cone = [](int r, int c) {
        const double radius = (r >= 2) ? 0.0 : 2.0 - r, angle = 0.4 * c;
        return Vec3(radius * std::cos(angle), radius * std::sin(angle), 0.5 * r);
    };
    const Patch p = MakePatch(WindowPoints(cone));
    const Vec3 pole = PatchNormal(p, 0.5, 1.0);
    EXPECT_NEAR(glm::length(pole), 1.0, 1e-12);
    for (double u : {0.2, 0.5, 0.8}) {
        EXPECT_GT(glm::dot(pole, PatchNormal(p, u, 1.0)), 1.0 - 1e-9) << u;
        EXPECT_GT(glm::dot(pole, PatchNormal(p, u, 1.0 - 1e-6)), 1.0 - 1e-6) << u;
    }
}

// ---- Intersection --------------------------------------------------------------------------

TEST(PatchIntersect, RaysAtRandomSurfacePointsHitThem) {
    const Patch p = MakePatch(WindowPoints(WavyPoint));
    std::mt19937 gen(11);
    std::uniform_real_distribution<double> param(0, 1), dir(-1, 1);
    for (int k = 0; k < 2000; ++k) {
        const double u = param(gen), v = param(gen);
        const Vec3 target = PatchPoint(p, u, v);
        const Vec3 d = glm::normalize(Vec3(dir(gen), dir(gen), dir(gen)));
        const Ray ray{target - 6.0 * d, d};
        PatchHit h;
        ASSERT_TRUE(IntersectPatch(p, ray, 0.0, kInf, &h)) << u << " " << v;
        EXPECT_LE(Residual(p, ray, h), 1e-9);
        EXPECT_LE(h.t, 6.0 + 1e-9);  // nothing nearer is missed: the target is a root
        const std::vector<PatchHit> all = IntersectPatchAll(p, ray, 0.0, kInf);
        ASSERT_FALSE(all.empty());
        EXPECT_NEAR(all[0].t, h.t, 1e-9);
        bool found = false;
        for (size_t i = 0; i < all.size(); ++i) {
            if (i > 0) {
                EXPECT_LT(all[i - 1].t, all[i].t);
            }
            EXPECT_LE(Residual(p, ray, all[i]), 1e-9);
            found |= std::abs(all[i].u - u) < 1e-8 && std::abs(all[i].v - v) < 1e-8;
        }
        EXPECT_TRUE(found) << u << " " << v;
    }
}

TEST(PatchIntersect, EdgesCornersAndTheExtendedSurface) {
    const Patch p = MakePatch(WindowPoints(WavyPoint));
    const Vec3 d = glm::normalize(Vec3(0.2, -0.3, -1.0));
    auto cast = [&](double u, double v, PatchHit* h) {
        return IntersectPatch(p, {PatchPoint(p, u, v) - 5.0 * d, d}, 0.0, kInf, h);
    };
    PatchHit h;
    for (double e : {0.0, 1e-13, 1e-9}) {
        for (double s : {0.0, 0.37, 1.0}) {
            const std::array<std::array<double, 2>, 4> uv = {
                {{e, s}, {1 - e, s}, {s, e}, {s, 1 - e}}};
            for (const auto& [u, v] : uv) {
                ASSERT_TRUE(cast(u, v, &h)) << u << " " << v;
                EXPECT_NEAR(h.u, u, 1e-9);
                EXPECT_NEAR(h.v, v, 1e-9);
            }
        }
    }
    // Points of the polynomial's extension just outside the square are not the patch.
    for (double e : {1e-8, 1e-3, 0.2}) {
        EXPECT_FALSE(cast(-e, 0.5, &h) && std::abs(h.t - 5.0) < 1e-6) << e;
        EXPECT_FALSE(cast(0.5, 1 + e, &h) && std::abs(h.t - 5.0) < 1e-6) << e;
        EXPECT_FALSE(cast(1 + e, 1 + e, &h) && std::abs(h.t - 5.0) < 1e-6) << e;
    }
}

TEST(PatchIntersect, SilhouetteAndGrazingRays) {
    // Lines along the tangent plane of the convex dome, shifted along the normal: outside it
    // they miss (no spurious hits), inside they cross it twice, however close to tangent.
    const Patch p = MakePatch(WindowPoints(DomePoint));
    std::mt19937 gen(5);
    std::uniform_real_distribution<double> param(0.05, 0.95), angle(0, 2 * M_PI);
    for (int k = 0; k < 300; ++k) {
        const double u = param(gen), v = param(gen), a = angle(gen);
        Vec3 du, dv;
        PatchDerivatives(p, u, v, &du, &dv);
        const Vec3 n = PatchNormal(p, u, v), e1 = glm::normalize(du), e2 = glm::cross(n, e1);
        const Vec3 d = std::cos(a) * e1 + std::sin(a) * e2;
        const Vec3 q = PatchPoint(p, u, v) - 4.0 * d;
        PatchHit h;
        // Exactly tangent is either, by rounding; a touch found lies at the tangent point.
        if (IntersectPatch(p, {q, d}, 0.0, kInf, &h)) {
            EXPECT_NEAR(h.t, 4.0, 1e-5);
            EXPECT_LE(Residual(p, {q, d}, h), 1e-7);
        }
        for (double offset : {1e-13, 1e-10, 1e-7, 1e-4}) {
            EXPECT_FALSE(IntersectPatch(p, {q + offset * n, d}, 0.0, kInf, &h))
                << "outside " << offset << " " << k << " t=" << h.t;
            const Ray inside{q - offset * n, d};
            const std::vector<PatchHit> all = IntersectPatchAll(p, inside, 0.0, kInf);
            ASSERT_GE(all.size(), 1u) << "inside " << offset << " " << k;
            EXPECT_LE(all.size(), 2u) << "inside " << offset << " " << k;
            for (const PatchHit& hit : all) EXPECT_LE(Residual(p, inside, hit), 1e-9);
            // Both crossings, on either side of the tangent point, unless the second lies
            // beyond the patch's edge.
            if (all.size() == 2) {
                EXPECT_TRUE(all[0].t < 4.0 && all[1].t > 4.0) << k;
            }
        }
    }
}

TEST(PatchIntersect, RaysLeavingTheSurfaceDoNotHitItAgain) {
    std::mt19937 gen(9);
    std::uniform_real_distribution<double> param(0, 1), dir(-1, 1);
    // A plane has no second hit for any departure however grazing, the convex dome none for
    // departures outwards, tangential ones included.
    struct Case {
        Grid grid;
        std::vector<double> elevations;
    };
    const Grid plane = [](int r, int c) { return Vec3(c + 0.1 * r * r, r - 0.2 * c, 0.5); };
    const Case cases[] = {{plane, {1.0, 1e-3, 1e-6, 1e-9, -1e-9, -1e-6, -1e-3, -1.0}},
                          {DomePoint, {1.0, 1e-3, 1e-6, 1e-9, 0.0}}};
    for (const Case& c : cases) {
        const Patch p = MakePatch(WindowPoints(c.grid));
        for (int k = 0; k < 500; ++k) {
            PatchHit from{0.0, param(gen), param(gen), Vec3(0)};
            from.normal = PatchNormal(p, from.u, from.v);
            const Vec3 o = PatchPoint(p, from.u, from.v);
            const Vec3 t = glm::normalize(glm::cross(from.normal, Vec3(dir(gen), dir(gen), 1)));
            for (double elevation : c.elevations) {
                const Vec3 d = glm::normalize(t + elevation * from.normal);
                PatchHit h;
                EXPECT_FALSE(IntersectPatch(p, {o, d}, 0.0, kInf, &h, &from))
                    << k << " elevation " << elevation << " t=" << h.t;
                EXPECT_TRUE(IntersectPatchAll(p, {o, d}, 0.0, kInf, &from).empty());
            }
        }
    }
}

TEST(PatchIntersect, RaysLeavingTheSurfaceFindTheNextHit) {
    // On the wavy patch a ray from the surface may cross it again; the answer must be the hit
    // after the start point on the same line cast from further back.
    const Patch p = MakePatch(WindowPoints(WavyPoint));
    std::mt19937 gen(13);
    std::uniform_real_distribution<double> param(0, 1), dir(-1, 1);
    int again = 0;
    for (int k = 0; k < 2000; ++k) {
        PatchHit from{0.0, param(gen), param(gen), Vec3(0)};
        from.normal = PatchNormal(p, from.u, from.v);
        const Vec3 d = glm::normalize(Vec3(dir(gen), dir(gen), dir(gen)));
        if (std::abs(glm::dot(d, from.normal)) < 0.02) continue;
        const Vec3 o = PatchPoint(p, from.u, from.v);
        std::vector<PatchHit> line = IntersectPatchAll(p, {o - 10.0 * d, d}, 0.0, kInf);
        const PatchHit* next = nullptr;
        for (const PatchHit& h : line)
            if (!next && h.t > 10.0 + 1e-4) next = &h;
        PatchHit h;
        const bool hit = IntersectPatch(p, {o, d}, 0.0, kInf, &h, &from);
        ASSERT_EQ(hit, next != nullptr) << k << " t=" << h.t;
        if (!hit) continue;
        ++again;
        EXPECT_NEAR(h.t, next->t - 10.0, 1e-8);
        EXPECT_NEAR(h.u, next->u, 1e-8);
        EXPECT_NEAR(h.v, next->v, 1e-8);
    }
    EXPECT_GT(again, 50);
}

TEST(PatchIntersect, SharedEdgesAreWatertight) {
    // Patches from one grid of points: the one above shares its edge v = 1 with the base's
    // v = 0, the one to the right its edge u = 0 with the base's u = 1.
    const Patch base = MakePatch(WindowPoints(WavyPoint));
    const Patch above = MakePatch(WindowPoints(WavyPoint, 1, 0));
    const Patch right = MakePatch(WindowPoints(WavyPoint, 0, 1));
    std::mt19937 gen(17);
    std::uniform_real_distribution<double> param(0, 1), dir(-1, 1), across(-1e-12, 1e-12);
    for (const bool alongU : {true, false}) {
        const Patch& other = alongU ? above : right;
        for (int k = 0; k < 5000; ++k) {
            const double s = (k < 100) ? k / 99.0 : param(gen);
            const double u = alongU ? s : 1.0, v = alongU ? 1.0 : s;
            ASSERT_EQ(PatchPoint(base, u, v),
                      PatchPoint(other, alongU ? s : 0.0, alongU ? 0.0 : s));
            Vec3 du, dv;
            PatchDerivatives(base, u, v, &du, &dv);
            const Vec3 target = PatchPoint(base, u, v) + across(gen) * (alongU ? dv : du);
            const Vec3 d = glm::normalize(Vec3(dir(gen), dir(gen), dir(gen)));
            const Ray ray{target - 3.0 * d, d};
            PatchHit h0, h1;
            const bool hit0 = IntersectPatch(base, ray, 0.0, kInf, &h0);
            const bool hit1 = IntersectPatch(other, ray, 0.0, kInf, &h1);
            ASSERT_TRUE(hit0 || hit1) << k << " s=" << s << " along u " << alongU;
            EXPECT_LE(std::min(hit0 ? h0.t : kInf, hit1 ? h1.t : kInf), 3.0 + 1e-9);
        }
    }
}

TEST(PatchIntersect, TimePerRay) {
    const Patch p = MakePatch(WindowPoints(WavyPoint));
    const Bounds3 box = PatchBounds(p);
    std::mt19937 gen(19);
    std::uniform_real_distribution<double> s(0, 1);
    std::vector<Ray> rays;
    for (int k = 0; k < 20000; ++k) {
        // Aimed at the bounding box from a sphere around it: about half of them hit.
        const Vec3 target = box.lower + Vec3(s(gen), s(gen), s(gen)) * (box.upper - box.lower);
        const Vec3 d = glm::normalize(Vec3(s(gen) - 0.5, s(gen) - 0.5, s(gen) - 0.5));
        rays.push_back({target - 8.0 * d, d});
    }
    int hits = 0;
    const auto start = std::chrono::steady_clock::now();
    for (const Ray& ray : rays) {
        PatchHit h;
        hits += IntersectPatch(p, ray, 0.0, kInf, &h);
    }
    const double us =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
    std::printf("[ measured ] %.2f us per ray (%d of %zu hit)\n", us / rays.size(), hits,
                rays.size());
    EXPECT_GT(hits, 0);
}

// ---- Tessellation --------------------------------------------------------------------------

// The largest |triangle point - S(its interpolated parameters)| over a fine sampling of every
// triangle: an upper bound on the distance from the mesh to the surface.
double MeshDeviation(const PatchMesh& mesh, const std::vector<Patch>& patches) {
    constexpr int kSteps = 8;
    double worst = 0.0;
    for (size_t f = 0; f < mesh.triangles.size(); ++f) {
        const auto& tri = mesh.triangles[f];
        for (int i = 0; i <= kSteps; ++i) {
            for (int j = 0; i + j <= kSteps; ++j) {
                const double b1 = double(i) / kSteps, b2 = double(j) / kSteps, b0 = 1 - b1 - b2;
                const Vec3 q = b0 * mesh.positions[tri[0]] + b1 * mesh.positions[tri[1]] +
                               b2 * mesh.positions[tri[2]];
                const glm::dvec2 uv =
                    b0 * mesh.uv[tri[0]] + b1 * mesh.uv[tri[1]] + b2 * mesh.uv[tri[2]];
                const Vec3 s = PatchPoint(patches[mesh.trianglePatch[f]], uv.x, uv.y);
                worst = std::max(worst, glm::length(q - s));
            }
        }
    }
    return worst;
}

std::vector<Patch> TessellationPatches() {
    return {MakePatch(WindowPoints(DomePoint)), MakePatch(WindowPoints(WavyPoint, 0)),
            MakePatch(WindowPoints(WavyPoint, 1))};
}

TEST(PatchTessellation, VerticesAndNormalsLieOnTheExactSurface) {
    const std::vector<Patch> patches = TessellationPatches();
    const int rate = 7;
    const PatchMesh mesh = TessellatePatches(patches, rate);
    ASSERT_EQ(mesh.positions.size(), patches.size() * (rate + 1) * (rate + 1));
    ASSERT_EQ(mesh.triangles.size(), patches.size() * 2 * rate * rate);
    ASSERT_EQ(mesh.trianglePatch.size(), mesh.triangles.size());
    double position = 0.0, normal = 0.0;
    // Vertices of patch k are contiguous, as its triangles are.
    const size_t perPatch = mesh.positions.size() / patches.size();
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
        const Patch& p = patches[i / perPatch];
        const glm::dvec2 uv = mesh.uv[i];
        position = std::max(position, MaxAbs(mesh.positions[i] - PatchPoint(p, uv.x, uv.y)));
        normal = std::max(normal, MaxAbs(mesh.normals[i] - PatchNormal(p, uv.x, uv.y)));
    }
    EXPECT_LE(position, 1e-12);
    EXPECT_LE(normal, 1e-12);
    std::printf("[ measured ] Bfr vs exact: position %.2g, normal %.2g\n", position, normal);
    for (size_t f = 0; f < mesh.triangles.size(); ++f) {
        const auto& t = mesh.triangles[f];
        EXPECT_EQ(mesh.trianglePatch[f], t[0] / perPatch);
        const Vec3 ng = glm::cross(mesh.positions[t[1]] - mesh.positions[t[0]],
                                   mesh.positions[t[2]] - mesh.positions[t[0]]);
        for (uint32_t i : t) EXPECT_GT(glm::dot(ng, mesh.normals[i]), 0.0) << "winding " << f;
    }
}

TEST(PatchTessellation, ErrorWithinBoundAndFallsAsRateSquared) {
    const std::vector<Patch> patches = TessellationPatches();
    double previous = kInf;
    for (int rate : {1, 2, 4, 8, 16, 32}) {
        const double error = MeshDeviation(TessellatePatches(patches, rate), patches);
        double bound = 0.0;
        for (const Patch& p : patches)
            bound = std::max(bound, PatchTessellationErrorBound(p, rate));
        std::printf("[ measured ] rate %2d: max distance %.3g (bound %.3g)\n", rate, error, bound);
        EXPECT_LE(error, bound);
        if (rate > 2) {
            EXPECT_LT(error, 0.4 * previous);
        }
        previous = error;
    }
}

TEST(PatchTessellation, AutoRateMeetsTheChordError) {
    const std::vector<Patch> patches = TessellationPatches();
    for (double tolerance : {1e-1, 1e-2, 1e-3, 1e-4}) {
        const int rate = AutoRate(patches, tolerance);
        const double error = MeshDeviation(TessellatePatches(patches, rate), patches);
        std::printf("[ measured ] tolerance %.0e: rate %d, max distance %.3g\n", tolerance, rate,
                    error);
        EXPECT_LE(error, tolerance);
        // The smallest rate for the bound.
        double coarser = 0.0;
        for (const Patch& p : patches)
            coarser = std::max(coarser, PatchTessellationErrorBound(p, rate - 1));
        if (rate > 1) {
            EXPECT_GT(coarser, tolerance);
        }
    }
    EXPECT_EQ(AutoRate(patches, 1e-30), kMaxPatchRate);
}

TEST(PatchTessellation, SharedBoundaryHasIdenticalVertices) {
    const std::vector<Patch> patches = TessellationPatches();  // patches 1 and 2 are neighbours
    for (int rate : {3, 10}) {
        const PatchMesh mesh = TessellatePatches(patches, rate);
        const size_t perPatch = mesh.positions.size() / patches.size();
        std::map<double, Vec3> top, bottom;  // by u, along v = 1 of patch 1 and v = 0 of patch 2
        for (size_t i = perPatch; i < 3 * perPatch; ++i) {
            if (i < 2 * perPatch && mesh.uv[i].y == 1.0) top[mesh.uv[i].x] = mesh.positions[i];
            if (i >= 2 * perPatch && mesh.uv[i].y == 0.0) bottom[mesh.uv[i].x] = mesh.positions[i];
        }
        ASSERT_EQ(top.size(), size_t(rate + 1));
        EXPECT_EQ(top, bottom);
    }
}

}  // namespace
}  // namespace sfft
