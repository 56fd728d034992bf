// The Whitted integrator of the reference (sff.md §9-§11): recursive reflection and
// refraction, point, spot, extended and planar lights, opaque or translucent shadows, and
// ambient light, plain or distributed, with the reference's thresholds; the Strauss and Phong
// models weight what it gathers (render/shading.h).
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include "geometry/aggregate.h"
#include "render/camera.h"
#include "render/options.h"
#include "render/render_scene.h"
#include "render/rng.h"
#include "texture/texture.h"

namespace sfft {

struct ShadingFrame;
struct SurfaceTerms;
class SurfaceModel;
struct ShadingBatch;

struct RayStats {
    std::uint64_t eye = 0, shadow = 0, reflected = 0, refracted = 0, ambient = 0;

    void Add(const RayStats& o) {
        eye += o.eye;
        shadow += o.shadow;
        reflected += o.reflected;
        refracted += o.refracted;
        ambient += o.ambient;
    }
    std::uint64_t Total() const { return eye + shadow + reflected + refracted + ambient; }
};

// The reference's cache of distributed ambient light (T): eye-ray hits whose normal and mirror
// direction are close to those of the last computed one reuse its result.
struct AmbientCache {
    Vec3 normal{0.0}, reflected{0.0};
    Rgb diffuse{0.0}, specular{0.0};
    int repetitions = std::numeric_limits<int>::max();
};

// What one thread carries from ray to ray: its ray counts, the last opaque occluder per light
// and depth (a pure speed-up) and, when reproducing the reference's translucent shadows, its
// shadow-occluder cache (per light and depth).
struct ThreadContext {
    RayStats stats;
    std::vector<int> shadowCache;
    std::vector<int> occluderCache;  // per light and depth: the last opaque occluder met
    AmbientCache ambientCache;
    // Scratch for the samples of an area light (directions, shadow rays and their answers) and
    // for Tracer::BlockedTogether (the rays it traces and their answers).
    std::vector<Vec3> lightDirections;
    std::vector<TraceRay> sampleRays;
    std::vector<int> batchSlots;
    std::vector<OcclusionResult> batchResults;
    std::vector<char> sampleBlocked;
    // Per ray depth, the batch of rays being shaded there (Tracer::ShadeBatch), made when a
    // depth is first reached.
    std::vector<std::unique_ptr<ShadingBatch>> batches;

    ThreadContext();
    ThreadContext(ThreadContext&&) noexcept;
    ThreadContext& operator=(ThreadContext&&) noexcept;
    ~ThreadContext();
};

// The result of tracing one eye ray.
struct Sample {
    Rgb color{0.0};
    int prim = -1;  // the primitive hit first, or -1 for the background
};

class Tracer {
  public:
    // `textures` may be null for a scene without textures.
    Tracer(const RenderScene& scene, const Aggregate& aggregate, const TextureSet* textures,
           const RenderOptions& options, const CameraModel& camera);

    // Traces an eye ray against the whole scene.
    Sample TraceEye(const Ray& ray, Rng& rng, ThreadContext& tc) const;
    // The same in two steps, for neighbouring eye rays traced together: their hits, found as
    // one coherent batch; then those hits shaded together (ShadeBatch), each ray with its own
    // random numbers.
    static constexpr int kEyeBatch = 64;  // the most rays shaded together
    void FindEyeHits(const Ray* rays, int count, Hit* hits, bool* found) const;
    void ShadeEyes(const Ray* rays, const Hit* hits, const bool* found, Rng* const* rngs, int count,
                   Sample* samples, ThreadContext& tc) const;
    // The sample of eye rays known to meet nothing, and the count of such rays, which are
    // counted as traced.
    Sample Background() const { return {scene_.background, -1}; }
    void CountMissedEyes(std::uint64_t count, ThreadContext& tc) const;

    const RenderScene& Scene() const { return scene_; }
    // Call in every thread that traces, first (Aggregate::PrepareThread).
    void PrepareThread() const { aggregate_.PrepareThread(); }
    // Starts a run of neighbouring samples: the reference's shadow cache begins empty.
    void StartRun(ThreadContext& tc) const;
    // Whether a sample's shading depends on the samples of its run shaded before it: the
    // reference's caches of distributed ambient light (T) and of translucent occluders
    // (--compat rtrace) carry results from sample to sample. The last opaque occluder
    // (ThreadContext::occluderCache) is carried too; it answers as the aggregate does but for
    // rays grazing an edge (Tracer::Blocked).
    bool SamplesDependOnOrder() const;
    // Traces an eye ray against the listed primitives only (the reference's supersampling
    // rays, which test only the objects seen at the pixel corners); -1 entries are ignored.
    Sample TraceEyeAmong(const Ray& ray, const int* prims, int count, Rng& rng,
                         ThreadContext& tc) const;

  private:
    struct Query;
    struct SurfacePoint;
    struct Refraction;
    friend struct ShadingBatch;
    enum class ChildKind { kRefracted, kReflected };

    // Shading rays in batches: the rays of one depth (at most kEyeBatch, each with its own
    // random numbers), their hits found together, then shaded together (ShadeBatch); `prims`,
    // where not null, takes each ray's primitive hit first (-1 for none).
    void TraceBatch(const Query* queries, Rng* const* rngs, int count, Rgb* colors, int* prims,
                    ThreadContext& tc) const;
    void ShadeBatch(const Query* queries, const Hit* hits, const bool* found, Rng* const* rngs,
                    int count, Rgb* colors, ThreadContext& tc) const;
    void AddChildren(ChildKind kind, const Query* queries, Rng* const* rngs, ShadingBatch* batch,
                     ThreadContext& tc) const;
    void AddLights(const Query* queries, Rng* const* rngs, ShadingBatch* batch,
                   ThreadContext& tc) const;
    ShadingBatch& BatchAt(int depth, ThreadContext& tc) const;
    void FindHits(const TraceRay* rays, int count, Hit* hits, bool* found) const;
    void Evaluate(const Query& q, const Hit& hit, SurfacePoint* sp) const;
    Vec3 HitNormal(const Hit& hit, const Vec3& p) const;
    const Surface& BaseSurface(int prim) const;
    double Attenuation(double distance) const {
        return gazeDistance_ / (gazeDistance_ + 0.25 * distance);
    }

    // The pieces of shading a hit, which ShadeBatch asks in the reference's order.
    void PrepareShading(const Query& q, SurfacePoint* sp, ShadingFrame* f) const;
    void RefractionAt(const Query& q, const SurfacePoint& sp, const ShadingFrame& f,
                      Refraction* r) const;
    TraceRay SpawnRay(const SurfacePoint& sp, const Vec3& dir, bool inside) const;
    Rgb TraceChild(const Query& q, const SurfacePoint& sp, const Vec3& dir, const Rgb& level,
                   bool inside, std::uint64_t RayStats::*kind, Rng& rng, ThreadContext& tc) const;
    Rgb DistributedAmbient(const Query& q, const SurfacePoint& sp, const ShadingFrame& f,
                           const SurfaceTerms& terms, Rng& rng, ThreadContext& tc) const;
    bool ReusesAmbient(const AmbientCache& cache, const ShadingFrame& f) const;
    // Whether hits at this depth gather distributed ambient light (d, D), and whether they
    // share it through the reference's cache (T: eye hits only).
    bool DistributesAmbient(int depth) const;
    bool CachesAmbient(int depth) const;

    // Lights and shadows.
    Rgb LightBrightness(int light, const SurfacePoint& sp, const Vec3& toLight, double distance,
                        Rng& rng, ThreadContext& tc) const;
    std::optional<double> ExtendedLightDirections(const Light& light, const Vec3& p,
                                                  const Vec3& toLight, Rng& rng,
                                                  std::vector<Vec3>* dirs) const;
    std::optional<double> PlanarLightDirections(const Light& light, const Vec3& p, Rng& rng,
                                                std::vector<Vec3>* dirs) const;
    Rgb Unshadowed(int light, double distance) const;
    TraceRay ShadowRay(const SurfacePoint& sp, const Vec3& dir, double distance) const;
    void ShadowRayAt(int prim, const Vec3& p, const Vec3& geometricNormal, const Vec3& dir,
                     double distance, TraceRay* shadow) const;
    Rgb PointBrightness(int light, const SurfacePoint& sp, const Vec3& dir, double distance,
                        ThreadContext& tc) const;
    Rgb SampledBrightness(int light, const SurfacePoint& sp, double distance,
                          ThreadContext& tc) const;
    bool Blocked(int light, int depth, const TraceRay& shadow, ThreadContext& tc) const;
    void BlockedTogether(int light, int depth, TraceRay* rays, int count, char* blocked,
                         ThreadContext& tc) const;
    int& LastOccluder(int light, int depth, ThreadContext& tc, int* uncached) const;
    bool OccluderBlocks(int prim, const TraceRay& shadow) const;
    Rgb TranslucentShadow(int light, const SurfacePoint& sp, TraceRay shadow, Rgb b,
                          ThreadContext& tc) const;

    const RenderScene& scene_;
    const Aggregate& aggregate_;
    const TextureSet* textures_;
    RenderOptions options_;
    double gazeDistance_, pixelDistance_, threshold_;
    int lastShadeLevel_;
};

}  // namespace sfft
