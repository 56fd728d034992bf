// The kernel limit of a render: the rate at which Embree answers the scene's primary rays
// through the pixel corners, and those plus one shadow ray per hit towards the first light,
// with no shading, textures or secondary rays. A full render's Mrays/s (sfftrace --stats)
// over this rate is the share of its time spent inside ray queries.
//
//   SFFTRACE_BENCH_SCENE=scene.sff SFFTRACE_BENCH_SIZE=1024 build/bench/raw_rays
//
// The image is SIZE x SIZE pixels, (SIZE + 1)^2 corner rays, traced in rows of 4 by TBB as
// the renderer does; the argument of each benchmark is the thread count.
#include <benchmark/benchmark.h>
#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <thread>

#include "embree/embree_scene.h"
#include "render/camera.h"
#include "render/render_scene.h"
#include "sff/reader.h"

namespace {

using namespace sfft;

std::string EnvOr(const char* name, const char* fallback) {
    const char* value = std::getenv(name);
    return value && *value ? value : fallback;
}

// The scene, built once for every benchmark as sfftrace builds it.
struct Fixture {
    Scene scene;
    RenderScene render;
    std::unique_ptr<EmbreeScene> embree;
    std::unique_ptr<CameraModel> camera;
    int size = 0;
    double tMin = 0.0;  // the renderer's ray threshold: 1e-4 of a pixel's diagonal

    static const Fixture& Get() {
        static const Fixture fixture;
        return fixture;
    }

  private:
    Fixture() {
        const std::string path = EnvOr("SFFTRACE_BENCH_SCENE", SFFTRACE_BENCH_DEFAULT_SCENE);
        size = std::stoi(EnvOr("SFFTRACE_BENCH_SIZE", "1024"));
        Warnings warnings;
        scene = ReadSffFile(path, ReaderOptions{}, &warnings);
        render = BuildRenderScene(scene, BuildOptions{}, &warnings);
        embree = std::make_unique<EmbreeScene>(render);
        camera = std::make_unique<CameraModel>(render.camera, size, size);
        tMin = camera->PixelDistance() * 1e-4;
        std::fprintf(stderr, "scene %s: %zu primitives, %zu lights, %dx%d\n", path.c_str(),
                     render.prims.size(), render.lights.size(), size, size);
    }
};

// As the tracer decides it: a ray leaving a flat primitive, or an opaque quadric from
// outside, never hits it again.
bool SkipsSource(const RenderScene& render, int prim) {
    const Prim& p = render.prims[prim];
    if (p.group >= 0) return false;
    if (p.kind == PrimKind::Polygon || p.kind == PrimKind::Triangle) return true;
    if (p.kind != PrimKind::Sphere && p.kind != PrimKind::Box && p.kind != PrimKind::Cone)
        return false;  // text, CSG trees and lists may meet themselves
    if (p.surface < 0) return false;
    const Rgb& kt = render.surfaces[p.surface].transparent;
    return std::max({kt.r, kt.g, kt.b}) <= 1e-12;
}

// Mesh primitives' geometric normal, which moves a shadow ray's float origin off the plane.
Vec3 GeometricNormal(const RenderScene& render, int prim) {
    const Prim& p = render.prims[prim];
    if (p.kind == PrimKind::Polygon) return render.polygonNormals[p.index];
    if (p.kind != PrimKind::Triangle) return Vec3(0.0);
    const auto& idx = render.triangleMesh.indices[p.index];
    const auto& vx = render.triangleMesh.vertices;
    return glm::normalize(
        glm::cross(Vec3(vx[idx[1]]) - Vec3(vx[idx[0]]), Vec3(vx[idx[2]]) - Vec3(vx[idx[0]])));
}

// Traces row y of corner rays, and with `shadows` one shadow ray per hit; returns the rays.
std::uint64_t TraceRow(const Fixture& f, int y, bool shadows, Rng& rng) {
    std::uint64_t rays = 0;
    for (int x = 0; x <= f.size; ++x) {
        TraceRay eye;
        eye.ray = f.camera->RayThrough(x, y, rng);
        eye.tMin = f.tMin;
        Hit hit;
        ++rays;
        if (!f.embree->Intersect(eye, &hit) || !shadows) continue;
        const Vec3 p = eye.ray.org + hit.t * eye.ray.dir;
        Vec3 toLight = f.render.lights[0].position - p;
        const double distance = glm::length(toLight);
        toLight /= distance;
        TraceRay shadow;
        shadow.ray = {p, toLight};
        shadow.tMin = f.tMin;
        shadow.tMax = distance;
        shadow.source = hit.prim;
        shadow.sourceSkipped = SkipsSource(f.render, hit.prim);
        const Vec3 n = GeometricNormal(f.render, hit.prim);
        shadow.offsetNormal = glm::dot(toLight, n) >= 0.0 ? n : -n;
        benchmark::DoNotOptimize(f.embree->Occluded(shadow));
        ++rays;
    }
    return rays;
}

// The whole image in blocks of 4 rows, as the renderer traces its corner rays.
std::uint64_t TraceImage(const Fixture& f, bool shadows) {
    std::atomic<std::uint64_t> total{0};
    const bool withShadows = shadows && !f.render.lights.empty();
    const tbb::blocked_range<int> rows(0, f.size + 1, 4);
    tbb::parallel_for(rows, [&](const tbb::blocked_range<int>& r) {
        f.embree->PrepareThread();
        Rng rng(0);  // a pinhole camera draws nothing from it
        std::uint64_t rays = 0;
        for (int y = r.begin(); y < r.end(); ++y) rays += TraceRow(f, y, withShadows, rng);
        total += rays;
    });
    return total;
}

void Run(benchmark::State& state, bool shadows) {
    const Fixture& f = Fixture::Get();
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                              static_cast<size_t>(state.range(0)));
    std::uint64_t rays = 0;
    for (auto _ : state) rays += TraceImage(f, shadows);
    state.counters["rays"] =
        benchmark::Counter(static_cast<double>(rays), benchmark::Counter::kIsRate);
    state.counters["rays_per_image"] =
        static_cast<double>(rays) / static_cast<double>(state.iterations());
}

void BM_EyeRays(benchmark::State& state) {
    Run(state, false);
}
void BM_EyeAndShadowRays(benchmark::State& state) {
    Run(state, true);
}

void ThreadCounts(benchmark::internal::Benchmark* b) {
    const int all = static_cast<int>(std::thread::hardware_concurrency());
    b->Arg(1);
    if (all > 1) b->Arg(all);
    b->ArgName("threads")->UseRealTime()->Unit(benchmark::kMillisecond);
}

BENCHMARK(BM_EyeRays)->Apply(ThreadCounts);
BENCHMARK(BM_EyeAndShadowRays)->Apply(ThreadCounts);

}  // namespace

BENCHMARK_MAIN();
