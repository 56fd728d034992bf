// The accelerator against the brute-force aggregate, which tests every primitive in double
// precision: the definition of the hits the integrator is to get, and the stand-in through
// which the tracer runs without Embree.
#include "geometry/aggregate.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "embree/embree_scene.h"
#include "render/camera.h"
#include "render/render_scene.h"
#include "render/tracer.h"
#include "sff/reader.h"
#include "texture/texture.h"

namespace sfft {
namespace {

// Every kind of top-level primitive: spheres, boxes, a cone, a floor polygon, a smooth
// triangle, a transformed sphere and a CSG group (box minus sphere); a box stands on the
// floor, so the two coincide along its bottom.
const char* const kScene =
    "aggregate\n0 4 12\n0 0 0\n0 1 0\n25 25\nColors\n0.2 0.3 0.4\n0.1 0.1 0.1\nLights\n"
    "1 5 10 5 1 1 1\n\nSurfaces\n"
    "1 0.9 0.3 0.2 0.8 0.8 0.8 0.3 0.3 0.3 40 0.2 0 0 0\n"
    "2 0.8 0.8 0.8 0.3 0.3 0.3 0 0 0 0 0 0\n"
    "1 0.9 0.9 0.9 0.1 0.1 0.1 0.2 0.2 0.2 100 0 0.7 0.7 0.7\n\nObjects\n"
    "1 1 1 0 1 0 1\n"
    "4 1 1 2.5 0 0 0.7 2.5 2 0 0.4\n"
    "2 3 1.5 -2.5 1 1 0.8 0.8 0.8\n"
    "2 2 1 3 0.5 3 0.5 0.5 0.5\n"
    "5 2 1 0 0 0 1 1 1 -\n4 1 2 3 4\n\n-6 0 -6\n6 0 -6\n6 0 6\n-6 0 6\n\n"
    "6 1 1 0 0 0 1 1 1 -\n-4 0.5 -4 0 1 0.2 -2 0.5 -4 0.2 1 0 -3 2 -5 0 1 -0.2\n\n"
    "1 2 1 0 0 0 1\n65 0 0.5 0 0 -3 0 1 0 2 0 0 0.5 3 0 0 0 1\n"
    "66 0 0 0 1\n2 1 1 0 1 -3 1 1 1\n66 1\n1 1 1 0.5 1.5 -3 0.8\n66 2\n";

RenderScene BuildScene(bool oneSided = false) {
    Warnings warnings;
    const Scene scene = ReadSffText("aggregate.sff", kScene, "", ReaderOptions{}, &warnings);
    BuildOptions options;
    if (oneSided) options.compat.backfaces = BackfaceCulling::WhileTracing;
    return BuildRenderScene(scene, options, &warnings);
}

int FirstOfKind(const ShapeSet& rs, PrimKind kind) {
    for (size_t i = 0; i < rs.prims.size(); ++i)
        if (rs.prims[i].kind == kind && rs.prims[i].group < 0) return static_cast<int>(i);
    return -1;
}

// Rays from around the scene through random points of it: nearest hits, ray by ray.
TEST(Aggregate, EmbreeFindsTheBruteForceHits) {
    const RenderScene rs = BuildScene();
    const EmbreeScene embree(rs);
    const BruteForceAggregate brute(rs);
    embree.PrepareThread();
    std::mt19937 gen(11);
    std::uniform_real_distribution<double> u(-1, 1);
    int hits = 0, misses = 0, differ = 0;
    std::vector<int> kindsHit(8, 0);
    constexpr int kRays = 20000;
    for (int i = 0; i < kRays; ++i) {
        const Vec3 from = Vec3(12.0 * u(gen), 6.0 + 6.0 * u(gen), 12.0 * u(gen)) - rs.worldOrigin;
        const Vec3 to = Vec3(6.0 * u(gen), 1.5 + 2.0 * u(gen), 6.0 * u(gen)) - rs.worldOrigin;
        TraceRay q;
        q.ray = {from, glm::normalize(to - from)};
        q.tMin = 1e-6;
        Hit a, b;
        const bool foundA = embree.Intersect(q, &a), foundB = brute.Intersect(q, &b);
        if (foundA != foundB || (foundA && (a.prim != b.prim || a.top != b.top ||
                                            std::abs(a.t - b.t) > 1e-9 * (1.0 + b.t)))) {
            ++differ;
            continue;
        }
        hits += foundA;
        misses += !foundA;
        if (foundA) ++kindsHit[static_cast<int>(rs.prims[a.top].kind)];
    }
    // Float traversal against double tests: only rays that graze an edge may differ.
    EXPECT_LE(differ, kRays / 1000);
    EXPECT_GT(hits, kRays / 2);
    EXPECT_GT(misses, 100);
    for (PrimKind kind : {PrimKind::Sphere, PrimKind::Box, PrimKind::Cone, PrimKind::Polygon,
                          PrimKind::Triangle, PrimKind::Group})
        EXPECT_GT(kindsHit[static_cast<int>(kind)], 20) << static_cast<int>(kind);
}

// Shadow rays from the floor's points towards random points above: the same answer, and the
// coherent queries the same as the single ones.
TEST(Aggregate, EmbreeAnswersOcclusionAsBruteForce) {
    const RenderScene rs = BuildScene();
    const EmbreeScene embree(rs);
    const BruteForceAggregate brute(rs);
    embree.PrepareThread();
    const int floor = FirstOfKind(rs, PrimKind::Polygon);
    ASSERT_GE(floor, 0);
    std::mt19937 gen(12);
    std::uniform_real_distribution<double> u(-1, 1);
    std::vector<TraceRay> rays;
    for (int i = 0; i < 4000; ++i) {
        const Vec3 from = Vec3(6.0 * u(gen), 0.0, 6.0 * u(gen)) - rs.worldOrigin;
        const Vec3 to = Vec3(10.0 * u(gen), 4.0 + 3.0 * u(gen), 10.0 * u(gen)) - rs.worldOrigin;
        TraceRay q;
        q.ray = {from, glm::normalize(to - from)};
        q.tMin = 1e-6;
        q.tMax = glm::length(to - from);
        q.source = floor;
        q.sourceSkipped = true;
        q.offsetNormal = Vec3(0, 1, 0);
        rays.push_back(q);
    }
    std::vector<OcclusionResult> coherent(rays.size()), bruteCoherent(rays.size());
    embree.OccludedCoherent(rays.data(), static_cast<int>(rays.size()), coherent.data());
    brute.OccludedCoherent(rays.data(), static_cast<int>(rays.size()), bruteCoherent.data());
    int blocked = 0, differ = 0;
    for (size_t i = 0; i < rays.size(); ++i) {
        const bool expected = brute.Occluded(rays[i]);
        differ += embree.Occluded(rays[i]) != expected;
        EXPECT_EQ(coherent[i].blocked, embree.Occluded(rays[i])) << i;
        EXPECT_EQ(bruteCoherent[i].blocked, expected) << i;
        blocked += expected;
    }
    EXPECT_LE(differ, 4);
    EXPECT_GT(blocked, 200);
    EXPECT_LT(blocked, 3800);
}

// Rays whose lines pass a sphere's centre or a cone's axis within a hair of the radius, inside
// and outside, from up to 10^5 away and, as shadow rays leaving the floor, with their float
// origins moved off it: packets (whose lanes Embree's float copy of the rays rules out first)
// find what single rays find, and that is what the brute-force tests find.
TEST(Aggregate, PacketsKeepGrazingRays) {
    const RenderScene rs = BuildScene();
    const EmbreeScene embree(rs);
    const BruteForceAggregate brute(rs);
    embree.PrepareThread();
    int sphere = -1, cone = -1;
    for (size_t i = 0; i < rs.prims.size(); ++i) {
        const Prim& p = rs.prims[i];
        if (p.group >= 0 || p.transform >= 0) continue;
        if (p.kind == PrimKind::Sphere && sphere < 0) sphere = static_cast<int>(i);
        if (p.kind == PrimKind::Cone && cone < 0) cone = static_cast<int>(i);
    }
    ASSERT_GE(sphere, 0);
    ASSERT_GE(cone, 0);
    const Sphere& s = rs.spheres[rs.prims[sphere].index];
    const Cone& c = rs.cones[rs.prims[cone].index];
    std::mt19937 gen(13);
    std::uniform_real_distribution<double> u(-1, 1);
    const double kPasses[] = {0.5, 1.0 - 1e-6, 1.0 - 1e-9, 1.0 + 1e-9, 1.0 + 1e-6, 1.5};
    std::vector<TraceRay> rays;
    for (int i = 0; i < 4096; ++i) {
        const double pass = kPasses[i % 6];
        const double distance = std::pow(10.0, 1.0 + 2.0 * (0.5 + 0.5 * u(gen)));
        Vec3 centre, dir, across;
        double radius;
        if (i % 2 == 0) {
            centre = s.center;
            radius = s.radius;
            dir = glm::normalize(Vec3(u(gen), u(gen), u(gen)));
            across = glm::normalize(glm::cross(dir, Vec3(u(gen), u(gen), u(gen))));
        } else {  // across the cone's axis, between its ends
            const double height = (0.1 + 0.8 * (0.5 + 0.5 * u(gen))) * c.height;
            centre = c.base + height * c.w;
            radius = c.baseRadius + c.slope * height;
            across = glm::normalize(glm::cross(c.w, Vec3(u(gen), u(gen), u(gen))));
            dir = glm::normalize(glm::cross(across, c.w) + 0.3 * u(gen) * c.w);
            across = glm::normalize(across - glm::dot(across, dir) * dir);
        }
        TraceRay q;
        q.ray = {centre + pass * radius * across - distance * dir, dir};
        q.tMin = 1e-6;
        if (i % 4 >= 2) {  // leaving the floor's plane, its float origin moved off it
            q.tMax = 2.0 * distance;
            q.source = FirstOfKind(rs, PrimKind::Polygon);
            q.sourceSkipped = true;
            q.offsetNormal = Vec3(0, 1, 0);
        }
        rays.push_back(q);
    }
    const int n = static_cast<int>(rays.size());
    std::vector<Hit> hits(rays.size());
    std::unique_ptr<bool[]> found(new bool[rays.size()]);
    embree.IntersectCoherent(rays.data(), n, hits.data(), found.get());
    std::vector<OcclusionResult> blocked(rays.size());
    embree.OccludedCoherent(rays.data(), n, blocked.data());
    // Embree's float traversal may pass a box a distant grazing ray meets in double, single
    // rays and packets at different rays (1 in 4096 here, from 7e4 away): only that many may
    // differ. A filter that ruled out lanes the double test meets would lose hundreds.
    int met = 0, packetsDiffer = 0, bruteDiffers = 0, occlusionDiffers = 0;
    for (int i = 0; i < n; ++i) {
        Hit single, exact;
        const bool foundSingle = embree.Intersect(rays[i], &single);
        packetsDiffer += found[i] != foundSingle ||
                         (foundSingle && (hits[i].prim != single.prim || hits[i].t != single.t));
        occlusionDiffers += blocked[i].blocked != embree.Occluded(rays[i]);
        const bool foundExact = brute.Intersect(rays[i], &exact);
        bruteDiffers += found[i] != foundExact || (foundExact && exact.prim != hits[i].prim);
        met += foundExact && (exact.prim == sphere || exact.prim == cone);
    }
    EXPECT_LE(packetsDiffer, n / 1000);
    EXPECT_LE(occlusionDiffers, n / 1000);
    EXPECT_LE(bruteDiffers, n / 1000);
    EXPECT_GT(met, n / 4);
}

// The box standing on the floor wins the tie along its bottom in both aggregates, from below.
TEST(Aggregate, QuadricsWinTiesWithMeshes) {
    const RenderScene rs = BuildScene();
    const EmbreeScene embree(rs);
    const BruteForceAggregate brute(rs);
    embree.PrepareThread();
    for (const Aggregate* aggregate :
         {static_cast<const Aggregate*>(&embree), static_cast<const Aggregate*>(&brute)}) {
        for (double dx : {-0.3, 0.0, 0.21}) {
            TraceRay q;
            q.ray = {Vec3(3.0 + dx, -4.0, 3.0 - dx) - rs.worldOrigin, Vec3(0, 1, 0)};
            Hit hit;
            ASSERT_TRUE(aggregate->Intersect(q, &hit));
            EXPECT_EQ(rs.prims[hit.top].kind, PrimKind::Box) << dx;
            EXPECT_NEAR(hit.t, 4.0, 1e-9);
        }
    }
}

// With one-sided meshes a ray that meets the floor from behind passes through it in both
// aggregates; one from in front still stops there.
TEST(Aggregate, OneSidedMeshesAreNotMetFromBehind) {
    for (bool oneSided : {false, true}) {
        const RenderScene rs = BuildScene(oneSided);
        EXPECT_EQ(rs.oneSidedMeshes, oneSided);
        const EmbreeScene embree(rs);
        const BruteForceAggregate brute(rs);
        embree.PrepareThread();
        const int floor = FirstOfKind(rs, PrimKind::Polygon);
        ASSERT_GE(floor, 0);
        const Vec3 normal = rs.polygonNormals[rs.prims[floor].index];
        const Vec3 onFloor = Vec3(-5.0, 0.0, 5.0) - rs.worldOrigin;
        for (const Aggregate* aggregate :
             {static_cast<const Aggregate*>(&embree), static_cast<const Aggregate*>(&brute)}) {
            TraceRay behind;
            behind.ray = {onFloor - normal, normal};
            Hit hit;
            EXPECT_EQ(aggregate->Intersect(behind, &hit), !oneSided);
            EXPECT_EQ(aggregate->Occluded(behind), !oneSided);
            TraceRay front;
            front.ray = {onFloor + normal, -normal};
            ASSERT_TRUE(aggregate->Intersect(front, &hit));
            EXPECT_EQ(hit.top, floor);
            EXPECT_TRUE(aggregate->Occluded(front));
        }
    }
}

// Which rays may meet the primitive they leave: never a flat one, an opaque quadric only from
// inside, a transparent one (the box of surface 3: Kt 0.7) always, a CSG group's leaves always; a
// ray leaving a polygon starts off the side it leaves towards.
TEST(Aggregate, SpawnedRaysSkipFlatAndOpaqueSources) {
    const RenderScene rs = BuildScene();
    const int floor = FirstOfKind(rs, PrimKind::Polygon);
    int opaque = -1, clear = -1, leaf = -1;
    for (size_t i = 0; i < rs.prims.size(); ++i) {
        const Prim& p = rs.prims[i];
        if (p.kind == PrimKind::Sphere && p.group < 0 && p.transform < 0)
            opaque = static_cast<int>(i);
        if (p.kind == PrimKind::Box && p.group < 0 && rs.surfaces[p.surface].transparent.r > 0.0)
            clear = static_cast<int>(i);
        if (p.kind == PrimKind::Sphere && p.group >= 0) leaf = static_cast<int>(i);
    }
    ASSERT_GE(floor, 0);
    ASSERT_GE(opaque, 0);
    ASSERT_GE(leaf, 0);
    ASSERT_GE(clear, 0);
    EXPECT_TRUE(SkipsSource(rs, floor, false));
    EXPECT_TRUE(SkipsSource(rs, opaque, false));
    EXPECT_FALSE(SkipsSource(rs, opaque, true));
    EXPECT_FALSE(SkipsSource(rs, leaf, false));
    EXPECT_FALSE(SkipsSource(rs, clear, false));
    const Vec3 n = rs.polygonNormals[rs.prims[floor].index];
    const TraceRay away = SpawnRay(rs, floor, Vec3(0.0), n, Vec3(0, 1, 0), false, 1e-6);
    EXPECT_TRUE(away.sourceSkipped);
    EXPECT_EQ(away.source, floor);
    EXPECT_GE(glm::dot(away.offsetNormal, Vec3(0, 1, 0)), 0.0);
    EXPECT_EQ(glm::length(away.offsetNormal), 1.0);
    const TraceRay fromSphere =
        SpawnRay(rs, opaque, Vec3(0.0), Vec3(0.0), Vec3(1, 0, 0), true, 1e-6);
    EXPECT_FALSE(fromSphere.sourceSkipped);
    EXPECT_EQ(fromSphere.offsetNormal, Vec3(0.0));
}

// The test scene with what a tracer needs over either aggregate.
struct TracedScene {
    explicit TracedScene(const BuildOptions& options = {})
        : rs(BuildRenderScene(scene, options, &warnings)) {}
    Warnings warnings;
    const Scene scene = ReadSffText("aggregate.sff", kScene, "", ReaderOptions{}, &warnings);
    const RenderScene rs;
    const EmbreeScene embree{rs};
    const BruteForceAggregate brute{rs};
    const TextureSet textures{scene};
};

// The tracer over either aggregate: the same pictures, but for rays that graze an edge.
TEST(Aggregate, TracerShadesTheSameOverBothAggregates) {
    const TracedScene traced;
    const RenderScene& rs = traced.rs;
    const EmbreeScene& embree = traced.embree;
    const BruteForceAggregate& brute = traced.brute;
    const TextureSet& textures = traced.textures;
    RenderOptions options;
    options.width = options.height = 48;
    const CameraModel camera(rs.camera, options.width, options.height);
    const Tracer overEmbree(rs, embree, &textures, options, camera);
    const Tracer overBrute(rs, brute, &textures, options, camera);
    ThreadContext a, b;
    overEmbree.StartRun(a);
    overBrute.StartRun(b);
    overEmbree.PrepareThread();
    int differ = 0, lit = 0;
    for (int y = 0; y < options.height; ++y)
        for (int x = 0; x < options.width; ++x) {
            Rng rngA(1), rngB(1), rngRay(1);
            const Ray ray = camera.RayThrough(x + 0.5, y + 0.5, rngRay);
            const Sample sa = overEmbree.TraceEye(ray, rngA, a);
            const Sample sb = overBrute.TraceEye(ray, rngB, b);
            const double d =
                std::max({std::abs(sa.color.r - sb.color.r), std::abs(sa.color.g - sb.color.g),
                          std::abs(sa.color.b - sb.color.b)});
            differ += sa.prim != sb.prim || d > 1e-6;
            lit += sa.prim >= 0;
        }
    EXPECT_LE(differ, options.width * options.height / 100);
    EXPECT_GT(lit, options.width * options.height / 3);
    EXPECT_EQ(a.stats.Total(), b.stats.Total());
}

// Counts the single and coherent occlusion queries that reach the aggregate below it.
class CountingAggregate final : public Aggregate {
  public:
    explicit CountingAggregate(const Aggregate& inner) : inner_(inner) {}
    bool Intersect(const TraceRay& ray, Hit* hit) const override {
        return inner_.Intersect(ray, hit);
    }
    void IntersectCoherent(const TraceRay* rays, int count, Hit* hits, bool* found) const override {
        inner_.IntersectCoherent(rays, count, hits, found);
    }
    bool Occluded(const TraceRay& ray, int* occluder) const override {
        ++single;
        return inner_.Occluded(ray, occluder);
    }
    void OccludedCoherent(const TraceRay* rays, int count,
                          OcclusionResult* results) const override {
        coherent += count;
        inner_.OccludedCoherent(rays, count, results);
    }
    mutable long single = 0, coherent = 0;

  private:
    const Aggregate& inner_;
};

// Eye rays shaded as batches (Tracer::ShadeEyes: children, ambient rays and each light's shadow
// rays gathered over the batch, depth by depth) get the very colours and ray counts of eye rays
// traced and shaded one by one, in the same order: with opaque and translucent shadows, with
// distributed ambient light and its cache (which carries results from hit to hit), and with the
// reference's translucent-occluder cache (--compat rtrace), which batches of one serve. Over
// exact tests (the brute-force aggregate) bit for bit, over Embree but for grazing rays. And
// with opaque shadows many shadow rays go to the aggregate in coherent streams.
TEST(Aggregate, BatchesShadeAsRaysOneByOne) {
    BuildOptions rtrace;
    rtrace.compat.rtraceDefects = true;
    const TracedScene fixed, reference(rtrace);
    RenderOptions plain;
    plain.width = plain.height = 256;
    RenderOptions translucent = plain;
    translucent.shadows = ShadowMode::Translucent;
    RenderOptions ambient = plain;
    ambient.ambientLevels = 2;
    ambient.ambientRays = 6;
    ambient.ambientCacheThreshold = 0.1;
    struct Case {
        const TracedScene& scene;
        const RenderOptions& options;
    };
    for (const Case& c : {Case{fixed, plain}, Case{fixed, translucent}, Case{fixed, ambient},
                          Case{reference, translucent}}) {
        const TracedScene& s = c.scene;
        s.embree.PrepareThread();
        const RenderOptions& options = c.options;
        const CameraModel camera(s.rs.camera, options.width, options.height);
        for (const Aggregate* inner :
             {static_cast<const Aggregate*>(&s.brute), static_cast<const Aggregate*>(&s.embree)}) {
            const CountingAggregate counted(*inner), countedSingle(*inner);
            const Tracer batched(s.rs, counted, &s.textures, options, camera);
            const Tracer single(s.rs, countedSingle, &s.textures, options, camera);
            ThreadContext a, b;
            batched.StartRun(a);
            single.StartRun(b);
            int differ = 0, lit = 0;
            // Batches as the sampler makes them: 4 squares of 4 x 4 rays side by side.
            for (int top = 0; top < options.height; top += 4)
                for (int left = 0; left < options.width; left += 16) {
                    Ray rays[Tracer::kEyeBatch];
                    Hit hits[Tracer::kEyeBatch];
                    bool found[Tracer::kEyeBatch];
                    std::vector<Rng> rngs;
                    Rng* rngOf[Tracer::kEyeBatch];
                    Sample samples[Tracer::kEyeBatch];
                    int n = 0;
                    for (int square = 0; square < 4; ++square)
                        for (int y = top; y < top + 4; ++y)
                            for (int x = left + 4 * square; x < left + 4 * square + 4; ++x) {
                                Rng rng(1);
                                rays[n++] = camera.RayThrough(x + 0.5, y + 0.5, rng);
                                rngs.emplace_back(static_cast<std::uint64_t>(y * 1000 + x));
                            }
                    for (int k = 0; k < n; ++k) rngOf[k] = &rngs[k];
                    batched.FindEyeHits(rays, n, hits, found);
                    batched.ShadeEyes(rays, hits, found, rngOf, n, samples, a);
                    int k = 0;
                    for (int square = 0; square < 4; ++square)
                        for (int y = top; y < top + 4; ++y)
                            for (int x = left + 4 * square; x < left + 4 * square + 4; ++x, ++k) {
                                Rng rng(static_cast<std::uint64_t>(y * 1000 + x));
                                const Sample one = single.TraceEye(rays[k], rng, b);
                                differ +=
                                    samples[k].prim != one.prim || samples[k].color != one.color;
                                lit += one.prim >= 0;
                            }
                }
            if (inner == &s.brute)
                EXPECT_EQ(differ, 0);
            else
                EXPECT_LE(differ, options.width * options.height / 200);
            EXPECT_GT(lit, options.width * options.height / 3);
            EXPECT_EQ(a.stats.shadow, b.stats.shadow);
            EXPECT_EQ(a.stats.reflected, b.stats.reflected);
            EXPECT_EQ(a.stats.refracted, b.stats.refracted);
            EXPECT_EQ(a.stats.ambient, b.stats.ambient);
            EXPECT_EQ(a.stats.Total(), b.stats.Total());
            EXPECT_EQ(countedSingle.coherent, 0);
            if (&options == &plain) {
                // Here 39319 shadow queries one by one; batched, 18926 in streams and 19632
                // single ones (where a batch's rays to the light, 10 units away, spread wider).
                EXPECT_GT(4 * counted.coherent, countedSingle.single);
                EXPECT_LT(4 * counted.single, 3 * countedSingle.single);
            }
        }
    }
}

// The sampler walks corners in squares (render/sampler.cpp) only where no sample's shading
// depends on those shaded before it: shaded in reverse, the same rays give the same samples with
// plain options and with translucent shadows, and other samples under the reference's ambient
// cache and its translucent-occluder cache (--compat rtrace), which SamplesDependOnOrder says.
TEST(Aggregate, ShadingOrderMattersExactlyWhereTheTracerSaysSo) {
    BuildOptions rtrace;
    rtrace.compat.rtraceDefects = true;
    const TracedScene fixed, reference(rtrace);
    RenderOptions plain;
    plain.width = plain.height = 32;
    RenderOptions ambientCache = plain;
    ambientCache.ambientLevels = 1;
    ambientCache.ambientRays = 8;
    ambientCache.ambientCacheThreshold = 0.1;
    RenderOptions translucent = plain;
    translucent.shadows = ShadowMode::Translucent;
    struct Case {
        const TracedScene& scene;
        const RenderOptions& options;
        bool dependsOnOrder;
    };
    for (const Case& c : {Case{fixed, plain, false}, Case{fixed, translucent, false},
                          Case{fixed, ambientCache, true}, Case{reference, translucent, true}}) {
        const TracedScene& s = c.scene;
        s.embree.PrepareThread();
        const CameraModel camera(s.rs.camera, plain.width, plain.height);
        const Tracer tracer(s.rs, s.embree, &s.textures, c.options, camera);
        std::vector<Sample> forward, backward;
        for (const bool reverse : {false, true}) {
            ThreadContext tc;
            tracer.StartRun(tc);
            std::vector<Sample>& samples = reverse ? backward : forward;
            samples.resize(static_cast<size_t>(plain.width) * plain.height);
            for (size_t k = 0; k < samples.size(); ++k) {
                const size_t i = reverse ? samples.size() - 1 - k : k;
                const int x = static_cast<int>(i) % plain.width;
                const int y = static_cast<int>(i) / plain.width;
                Rng rngRay(1), rng(static_cast<std::uint64_t>(i));
                samples[i] = tracer.TraceEye(camera.RayThrough(x + 0.5, y + 0.5, rngRay), rng, tc);
            }
        }
        int differ = 0, lit = 0;
        for (size_t i = 0; i < forward.size(); ++i) {
            differ += forward[i].prim != backward[i].prim || forward[i].color != backward[i].color;
            lit += forward[i].prim >= 0;
        }
        EXPECT_GT(lit, static_cast<int>(forward.size()) / 3);
        EXPECT_EQ(tracer.SamplesDependOnOrder(), c.dependsOnOrder);
        if (c.dependsOnOrder)
            EXPECT_GT(differ, 0);
        else
            EXPECT_EQ(differ, 0);
    }
}

}  // namespace
}  // namespace sfft
