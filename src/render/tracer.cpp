#include "render/tracer.h"

#include <algorithm>
#include <cmath>

#include "render/shading.h"
#include "util/roundoff.h"

namespace sfft {

namespace {

constexpr int kShadowCacheLevels = 12;  // the reference caches occluders for depths 0..11

// Textures are looked up in world coordinates, where the rounding error of a hit point (a few
// ulps of its distance from the eye) survives near the origin and vanishes far from it: a hit
// on a checker cell boundary at z = -12, seen from an eye at z = 12, is computed at
// -23.999999999999996 from the eye, so at -11.999999999999996 in the world, in the next cell,
// but in the scene moved by 9000 at 8988, on the boundary. On a fixed grid as fine as doubles
// are at the largest coordinates of a scene (2^-35, their spacing up to 2^18, past SFF's 1e5
// plus a radius of 5e4), a point moves with the scene exactly, and one that exact arithmetic
// puts on a boundary lies on it at every offset.
Vec3 OnWorldGrid(const Vec3& p) {
    constexpr double kSteps = 0x1p35;  // per unit; exact scalings, so only rint rounds
    return {std::rint(p.x * kSteps) / kSteps, std::rint(p.y * kSteps) / kSteps,
            std::rint(p.z * kSteps) / kSteps};
}

// A spot light's ("directional", type 2) intensity towards the point, 1 for other lights.
double SpotFactor(const Light& light, const Vec3& toLight) {
    if (light.type != LightType::Spot) return 1.0;
    const double cosAngle = std::min(1.0 - kRoundoff, std::cos(light.angle * M_PI / 180.0));
    const double kk = glm::dot(-light.direction, toLight);
    return kk > cosAngle ? std::pow((kk - cosAngle) / (1.0 - cosAngle), 1.0 / light.factor) : 0.0;
}

// One light's terms at a point, before its brightness: diffuse N.L I and specular (R.L)^n I, I
// the spot factor; where a term does not light the point it is not above kRoundoff.
struct LightCosines {
    double diffuse;
    double specular;
};

// `behind`: with l2 at a refractive surface, the refracted direction, about which a light
// behind the surface makes its highlight; null otherwise.
LightCosines LightCosinesAt(const Light& light, const Vec3& toLight, const ShadingFrame& f,
                            double phong, bool hasDiffuse, bool hasSpecular, const Vec3* behind) {
    double diffuse = glm::dot(f.normal, toLight);
    // z1: a perturbed normal may not turn the light to the other side.
    if (f.guarded && (glm::dot(f.facingNormal, toLight) < 0.0) == (diffuse > 0.0))
        diffuse = -diffuse;
    const bool opposite = diffuse < 0.0;
    if (opposite && behind) diffuse = -diffuse;
    double intensity = -1.0;  // the spot factor, computed for the first term that needs it
    if (diffuse > kRoundoff && hasDiffuse) {
        intensity = SpotFactor(light, toLight);
        diffuse *= intensity;
    } else {
        diffuse = 0.0;
    }
    double specular = 0.0;
    if (hasSpecular) {
        specular =
            opposite ? (behind ? glm::dot(*behind, toLight) : 0.0) : glm::dot(f.reflected, toLight);
        if (specular > kRoundoff) {
            if (intensity < 0.0) intensity = SpotFactor(light, toLight);
            specular = intensity > kRoundoff ? std::pow(specular, phong) * intensity : 0.0;
        }
    }
    return {diffuse, specular};
}

// A direction about `axis` in the reference's construction: a frame from the x axis (the y
// axis when `axis` is too close to x), azimuth uniform, polar cosine `cosine`.
Vec3 AboutAxis(const Vec3& axis, double cosine, double azimuth) {
    Vec3 helper(1.0, 0.0, 0.0);
    if (std::abs(glm::dot(axis, helper)) > 1.0 - kRoundoff) helper = Vec3(0.0, 1.0, 0.0);
    const Vec3 u = glm::normalize(glm::cross(axis, helper));
    const Vec3 v = glm::cross(u, axis);
    const double sine = std::sqrt(1.0 - cosine * cosine);
    return glm::normalize(u * (std::cos(azimuth) * sine) + v * (std::sin(azimuth) * sine) +
                          axis * cosine);
}

// How many of the n rays go into the Phong lobe, as the reference splits them.
int SpecularRays(int n, double s, double phong) {
    constexpr double half = 0.5;
    if (s < half) return static_cast<int>(std::lround(n * s));
    return static_cast<int>(
        std::lround(n / (1.0 + phong) * (s + phong / (1.0 - half) * (half - half * s))));
}

// The shares of the distributed ambient rays (sff.md §11): mean Kd and mean Ks, made to sum to
// 1; false where both are 0.
bool AmbientShares(const Rgb& kd, const Rgb& ks, double* diffuse, double* specular) {
    *diffuse = (kd.r + kd.g + kd.b) / 3.0;
    *specular = (ks.r + ks.g + ks.b) / 3.0;
    if (*diffuse + *specular <= kRoundoff) return false;
    if (std::abs(*diffuse + *specular - 1.0) > kRoundoff) {
        const double sum = *diffuse + *specular;
        *diffuse /= sum;
        *specular /= sum;
    }
    return true;
}

}  // namespace

struct Tracer::Query {
    TraceRay trace;
    int depth = 0;
    Rgb level{1.0};
    bool inside = false;
};

struct Tracer::SurfacePoint {
    Vec3 p;
    Vec3 normal;           // unit, as the primitive defines it (not yet faced to the ray)
    Vec3 geometricNormal;  // for mesh primitives: the face normal, for ray offsets
    int prim;
    int depth;  // of the ray that found it
    SurfaceShading surface;
};

Tracer::Tracer(const RenderScene& scene, const Aggregate& aggregate, const TextureSet* textures,
               const RenderOptions& options, const CameraModel& camera)
    : scene_(scene), aggregate_(aggregate), textures_(textures), options_(options) {
    gazeDistance_ = camera.GazeDistance();
    pixelDistance_ = camera.PixelDistance();
    threshold_ = pixelDistance_ * 1e-4;
    lastShadeLevel_ = options.shadingLevels - 1;
}

// Made in place (a batch member), as a copy from the stack would wait on store forwarding.
void Tracer::Evaluate(const Query& q, const Hit& hit, SurfacePoint* out) const {
    SurfacePoint& sp = *out;
    sp.prim = hit.prim;
    sp.depth = q.depth;
    sp.p = q.trace.ray.org + hit.t * q.trace.ray.dir;
    const Prim& prim = scene_.prims[hit.prim];
    sp.normal = HitNormal(hit, sp.p);
    if (hit.flip) sp.normal = -sp.normal;
    sp.geometricNormal = MeshFaceNormal(scene_, hit.prim);
    if (prim.kind == PrimKind::Triangle && prim.surface < 0) {
        // Every surface parameter interpolated from the three vertices' surfaces.
        const SmoothTriangle& tri = scene_.smoothTriangles[prim.index];
        const double u = hit.u, v = hit.v, w = 1.0 - u - v;
        const Surface& a = BaseSurface(hit.prim);
        const Surface& b = scene_.surfaces[tri.surface[1]];
        const Surface& c = scene_.surfaces[tri.surface[2]];
        SurfaceShading s = a;
        s.color = w * a.color + u * b.color + v * c.color;
        s.diffuse = w * a.diffuse + u * b.diffuse + v * c.diffuse;
        s.specular = w * a.specular + u * b.specular + v * c.specular;
        s.transparent = w * a.transparent + u * b.transparent + v * c.transparent;
        s.metalness = w * a.metalness + u * b.metalness + v * c.metalness;
        s.diffuseFactor = w * a.diffuseFactor + u * b.diffuseFactor + v * c.diffuseFactor;
        s.phong = w * a.phong + u * b.phong + v * c.phong;
        sp.surface = s;
        return;
    }
    sp.surface = BaseSurface(hit.prim);
}

// The normal at hit point p before textures: the one the hit brings (glyphs, patches) or the
// primitive's own there, not yet faced to the ray.
Vec3 Tracer::HitNormal(const Hit& hit, const Vec3& p) const {
    return hit.normal != Vec3(0.0) ? hit.normal : PrimNormal(scene_, hit.prim, p, hit.u, hit.v);
}

// The surface a primitive's shading starts from: its own, or for a triangle with a surface per
// vertex its first vertex's, whose other parameters it interpolates.
const Surface& Tracer::BaseSurface(int index) const {
    const Prim& prim = scene_.prims[index];
    return prim.kind == PrimKind::Triangle && prim.surface < 0
               ? scene_.surfaces[scene_.smoothTriangles[prim.index].surface[0]]
               : scene_.surfaces[prim.surface];
}

Sample Tracer::TraceEye(const Ray& ray, Rng& rng, ThreadContext& tc) const {
    ++tc.stats.eye;
    Query q;
    q.trace.ray = ray;
    q.trace.tMin = threshold_;
    Rng* rngs[1] = {&rng};
    Sample s;
    TraceBatch(&q, rngs, 1, &s.color, &s.prim, tc);
    return s;
}

void Tracer::FindEyeHits(const Ray* rays, int count, Hit* hits, bool* found) const {
    constexpr int kBatch = 64;
    TraceRay queries[kBatch];
    for (int start = 0; start < count; start += kBatch) {
        const int n = std::min(kBatch, count - start);
        for (int i = 0; i < n; ++i) {
            queries[i].ray = rays[start + i];
            queries[i].tMin = threshold_;
        }
        aggregate_.IntersectCoherent(queries, n, hits + start, found + start);
    }
}

// Under the reference's translucent-occluder cache (--compat rtrace) a result depends on the
// rays met before it in the order of shading one eye ray's whole tree after another's, which
// batches of one keep; every other result of a batch is the one-by-one result (ShadeBatch).
void Tracer::ShadeEyes(const Ray* rays, const Hit* hits, const bool* found, Rng* const* rngs,
                       int count, Sample* samples, ThreadContext& tc) const {
    tc.stats.eye += static_cast<std::uint64_t>(count);
    Query queries[kEyeBatch];
    Rgb colors[kEyeBatch];
    for (int k = 0; k < count; ++k) {
        queries[k].trace.ray = rays[k];
        queries[k].trace.tMin = threshold_;
    }
    const int step = tc.shadowCache.empty() ? count : 1;
    for (int start = 0; start < count; start += step)
        ShadeBatch(queries + start, hits + start, found + start, rngs + start,
                   std::min(step, count - start), colors + start, tc);
    for (int k = 0; k < count; ++k) samples[k] = {colors[k], found[k] ? hits[k].top : -1};
}

void Tracer::CountMissedEyes(std::uint64_t count, ThreadContext& tc) const {
    tc.stats.eye += count;
}

Sample Tracer::TraceEyeAmong(const Ray& ray, const int* prims, int count, Rng& rng,
                             ThreadContext& tc) const {
    ++tc.stats.eye;
    Hit best;
    bool found = false;
    double tMax = 1e300;
    for (int i = 0; i < count; ++i) {
        Hit hit;
        if (prims[i] >= 0 && IntersectPrim(scene_, prims[i], ray, threshold_, tMax, -1, &hit)) {
            best = hit;
            tMax = hit.t;
            found = true;
        }
    }
    if (!found) {
        if (options_.supersampleScope == SupersampleScope::CornersThenScene) {
            --tc.stats.eye;
            return TraceEye(ray, rng, tc);
        }
        return {scene_.background, -1};
    }
    Query q;
    q.trace.ray = ray;
    q.trace.tMin = threshold_;
    Rng* rngs[1] = {&rng};
    Sample s{Rgb(0.0), best.top};
    ShadeBatch(&q, &best, &found, rngs, 1, &s.color, tc);
    return s;
}

// Where a transparent surface sends the ray on, refraction coming first as in the reference:
// `refracts`, with the direction and the child's weight (parent x raw Kt), or `totalInternal`
// where Snell's law has none; neither where the surface is opaque, the tree has its depth or
// the child would be too faint.
struct Tracer::Refraction {
    bool refracts = false, totalInternal = false;
    Vec3 direction{0.0};
    Rgb level{0.0};
};

// The rays of one depth that ShadeBatch shades together, their hits made ready for shading,
// the children of one kind they send on and their shadow rays towards one light. One per
// depth and thread (ThreadContext::batches): shading a batch shades its children's batch, one
// depth down, before it goes on.
struct ShadingBatch {
    // A hit being shaded on: not a miss, not an emitter.
    struct Member {
        int ray;  // its place in the batch's rays
        Tracer::SurfacePoint sp;
        ShadingFrame f;
        Tracer::Refraction refraction;
        std::optional<SurfaceTerms> terms;  // of sp.surface
        std::optional<SurfaceModel> model;  // of terms
        bool hasDiffuse, hasSpecular;
        const Vec3* behind;  // LightCosinesAt's
        Rgb color;           // gathered so far
    };
    // What one light does at a member: its cosines, then its brightness, or the shadow ray
    // that decides whether it is the light's unshadowed one.
    struct Lit {
        enum State : char { kDark, kShadowRay, kKnown };
        State state;
        LightCosines cosines;
        double distance;
        Rgb brightness;
    };
    Member members[Tracer::kEyeBatch];
    int shaded = 0;  // members in use
    Lit lit[Tracer::kEyeBatch];
    // The hits of this depth's rays where TraceBatch found them, and the rays it traced.
    TraceRay rays[Tracer::kEyeBatch];
    Hit hits[Tracer::kEyeBatch];
    bool found[Tracer::kEyeBatch];
    // Children of the members, of one kind: their queries, random numbers, colours and parents.
    Tracer::Query childQueries[Tracer::kEyeBatch];
    Rng* childRngs[Tracer::kEyeBatch];
    Rgb childColors[Tracer::kEyeBatch];
    int childOf[Tracer::kEyeBatch];
    // One light's shadow rays and the members they leave.
    TraceRay shadowRays[Tracer::kEyeBatch];
    char shadowBlocked[Tracer::kEyeBatch];
    int shadowOf[Tracer::kEyeBatch];
};

ThreadContext::ThreadContext() = default;
ThreadContext::ThreadContext(ThreadContext&&) noexcept = default;
ThreadContext& ThreadContext::operator=(ThreadContext&&) noexcept = default;
ThreadContext::~ThreadContext() = default;

ShadingBatch& Tracer::BatchAt(int depth, ThreadContext& tc) const {
    const auto at = static_cast<size_t>(depth);
    if (tc.batches.size() <= at) tc.batches.resize(at + 1);
    if (!tc.batches[at]) tc.batches[at] = std::make_unique<ShadingBatch>();
    return *tc.batches[at];
}

namespace {

// Whether `count` rays (at least two) go to the aggregate as one coherent stream rather than
// one at a time: where their directions lie within a cone about the first's. A packet visits
// every box any of its lanes would, which pays only for rays that stay together: children
// within about 37 degrees (reflected and refracted off one flat or gently curved surface),
// shadow rays within about 2.6 degrees (from neighbouring points of one surface, not the
// scattered hits of reflected rays, which lose to single rays with the occluder cache; the
// measurements are in docs/performance.md).
bool WithinCone(const TraceRay* rays, int count, double cosine) {
    if (count < 2) return false;
    const Vec3& axis = rays[0].ray.dir;
    for (int k = 1; k < count; ++k)
        if (glm::dot(rays[k].ray.dir, axis) < cosine) return false;
    return true;
}
constexpr double kCoherentChildren = 0.8, kCoherentShadows = 0.999;

}  // namespace

void Tracer::FindHits(const TraceRay* rays, int count, Hit* hits, bool* found) const {
    if (WithinCone(rays, count, kCoherentChildren)) {
        aggregate_.IntersectCoherent(rays, count, hits, found);
        return;
    }
    for (int k = 0; k < count; ++k) found[k] = aggregate_.Intersect(rays[k], &hits[k]);
}

// `colors` takes the light each ray brings back, attenuated by its distance: the background's
// where it meets nothing.
void Tracer::TraceBatch(const Query* queries, Rng* const* rngs, int count, Rgb* colors, int* prims,
                        ThreadContext& tc) const {
    ShadingBatch& batch = BatchAt(queries[0].depth, tc);
    for (int k = 0; k < count; ++k) batch.rays[k] = queries[k].trace;
    FindHits(batch.rays, count, batch.hits, batch.found);
    if (prims)
        for (int k = 0; k < count; ++k) prims[k] = batch.found[k] ? batch.hits[k].top : -1;
    ShadeBatch(queries, batch.hits, batch.found, rngs, count, colors, tc);
}

// The light rays of one depth bring back from their hits (sff.md §11), attenuated by distance,
// the background's where they found none: an emitter's own, or what each surface refracts,
// reflects, takes from the ambient light and from each light, added in that order. Each of
// these steps is taken for the whole batch before the next: the refracted children of all its
// hits traced and shaded together (down their whole trees), then the reflected ones, then the
// ambient light, then each light's shadow rays traced together. Every hit's sums are added in
// the one-by-one order, and its random numbers drawn in it (a hit's refracted tree, its
// reflected tree, its ambient rays, its lights, each batch holding one ray of an eye ray's
// tree at most), so each result is the one-by-one result; only the reference's cache of
// translucent occluders, shared by all the rays of a run, sees them in another order
// (ShadeEyes). The reference's ambient cache (T) is used by eye hits in their order.
void Tracer::ShadeBatch(const Query* queries, const Hit* hits, const bool* found, Rng* const* rngs,
                        int count, Rgb* colors, ThreadContext& tc) const {
    ShadingBatch& batch = BatchAt(queries[0].depth, tc);
    batch.shaded = 0;
    for (int k = 0; k < count; ++k) {
        if (!found[k]) {
            colors[k] = scene_.background;
            continue;
        }
        const Query& q = queries[k];
        ShadingBatch::Member& m = batch.members[batch.shaded];
        m.ray = k;
        Evaluate(q, hits[k], &m.sp);
        PrepareShading(q, &m.sp, &m.f);
        const SurfaceShading& s = m.sp.surface;
        if (s.emitter) {
            colors[k] = s.color * -glm::dot(m.f.incoming, m.f.normal) * Attenuation(hits[k].t);
            continue;
        }
        RefractionAt(q, m.sp, m.f, &m.refraction);
        // Total internal reflection reflects what the surface would have transmitted.
        m.terms.emplace(s, m.refraction.totalInternal ? s.specular + s.transparent : s.specular);
        m.model.emplace(options_.model, *m.terms, m.f.viewCosine);
        m.hasDiffuse = AnyAbove(s.diffuse, kRoundoff);
        m.hasSpecular = AnyAbove(m.terms->ks, kRoundoff);
        // l2 lights a refractive surface from behind, with a highlight about the refracted ray.
        m.behind = m.refraction.refracts && options_.shadows == ShadowMode::Refractive
                       ? &m.refraction.direction
                       : nullptr;
        m.color = Rgb(0.0);
        ++batch.shaded;
    }
    if (batch.shaded == 0) return;
    AddChildren(ChildKind::kRefracted, queries, rngs, &batch, tc);
    AddChildren(ChildKind::kReflected, queries, rngs, &batch, tc);
    const bool distributed = DistributesAmbient(queries[0].depth);
    for (int i = 0; i < batch.shaded; ++i) {
        ShadingBatch::Member& m = batch.members[i];
        m.color += distributed
                       ? DistributedAmbient(queries[m.ray], m.sp, m.f, *m.terms, *rngs[m.ray], tc)
                       : scene_.ambient * m.terms->kd;
    }
    AddLights(queries, rngs, &batch, tc);
    for (int i = 0; i < batch.shaded; ++i) {
        const ShadingBatch::Member& m = batch.members[i];
        colors[m.ray] = m.color * Attenuation(hits[m.ray].t);
    }
}

// The members' children of one kind, traced and shaded as one batch of the next depth, each
// weighted by its parent's model: the refracted ray, of weight parent x raw Kt, or the mirror
// ray, of weight parent x Ks (raw, with Kt after total internal reflection).
void Tracer::AddChildren(ChildKind kind, const Query* queries, Rng* const* rngs,
                         ShadingBatch* batch, ThreadContext& tc) const {
    const bool refracted = kind == ChildKind::kRefracted;
    int n = 0;
    for (int i = 0; i < batch->shaded; ++i) {
        const ShadingBatch::Member& m = batch->members[i];
        const Query& q = queries[m.ray];
        Vec3 dir;
        Rgb level;
        bool inside;
        if (refracted) {
            if (!m.refraction.refracts) continue;
            dir = m.refraction.direction;
            level = m.refraction.level;
            inside = !q.inside;
            ++tc.stats.refracted;
        } else {
            if (!m.hasSpecular || q.depth >= lastShadeLevel_) continue;
            level = q.level * m.terms->ks;
            if (!AnyAbove(level, options_.shadingThreshold)) continue;
            dir = m.f.reflected;
            inside = q.inside;
            ++tc.stats.reflected;
        }
        Query& child = batch->childQueries[n];
        SpawnRayAt(scene_, m.sp.prim, m.sp.p, m.sp.geometricNormal, dir, inside, threshold_,
                   &child.trace);
        child.depth = q.depth + 1;
        child.level = level;
        child.inside = inside;
        batch->childRngs[n] = rngs[m.ray];
        batch->childOf[n++] = i;
    }
    if (n == 0) return;
    TraceBatch(batch->childQueries, batch->childRngs, n, batch->childColors, nullptr, tc);
    for (int j = 0; j < n; ++j) {
        ShadingBatch::Member& m = batch->members[batch->childOf[j]];
        m.color += batch->childColors[j] *
                   (refracted ? m.model->TransmissionWeight(m.f, m.refraction.direction)
                              : m.model->ReflectionWeight(m.f));
    }
}

// Direct light: per light its diffuse and specular terms at each member, then, where either
// lights the point, its brightness after shadows, weighted by the model. A point light's
// opaque shadow rays from the members go to the aggregate as one coherent stream (from
// neighbouring points, nearly parallel), the light's last occluder tried first as in Blocked.
void Tracer::AddLights(const Query* queries, Rng* const* rngs, ShadingBatch* batch,
                       ThreadContext& tc) const {
    const int depth = queries[batch->members[0].ray].depth;
    for (size_t l = 0; l < scene_.lights.size(); ++l) {
        const Light& light = scene_.lights[l];
        const bool oneRay = light.type != LightType::Extended && light.type != LightType::Planar &&
                            options_.shadows == ShadowMode::Opaque;
        const int li = static_cast<int>(l);
        int rays = 0;
        for (int i = 0; i < batch->shaded; ++i) {
            const ShadingBatch::Member& m = batch->members[i];
            ShadingBatch::Lit& lit = batch->lit[i];
            lit.state = ShadingBatch::Lit::kDark;
            Vec3 toLight = light.position - m.sp.p;
            const double distance = glm::length(toLight);
            toLight /= distance;
            lit.cosines = LightCosinesAt(light, toLight, m.f, m.sp.surface.phong, m.hasDiffuse,
                                         m.hasSpecular, m.behind);
            if (lit.cosines.diffuse < kRoundoff && lit.cosines.specular < kRoundoff) {
                if (!tc.shadowCache.empty() && depth < kShadowCacheLevels)
                    tc.shadowCache[l * kShadowCacheLevels + depth] = -1;  // as the reference
                continue;
            }
            lit.distance = distance;
            if (!oneRay || m.sp.surface.noshadow) {
                lit.brightness = LightBrightness(li, m.sp, toLight, distance, *rngs[m.ray], tc);
                lit.state = ShadingBatch::Lit::kKnown;
                continue;
            }
            ++tc.stats.shadow;
            ShadowRayAt(m.sp.prim, m.sp.p, m.sp.geometricNormal, toLight, distance,
                        &batch->shadowRays[rays]);
            lit.state = ShadingBatch::Lit::kShadowRay;
            batch->shadowOf[rays++] = i;
        }
        const bool together = WithinCone(batch->shadowRays, rays, kCoherentShadows);
        if (together) BlockedTogether(li, depth, batch->shadowRays, rays, batch->shadowBlocked, tc);
        for (int j = 0; j < rays; ++j)
            if (together ? batch->shadowBlocked[j] : Blocked(li, depth, batch->shadowRays[j], tc))
                batch->lit[batch->shadowOf[j]].state = ShadingBatch::Lit::kDark;
        for (int i = 0; i < batch->shaded; ++i) {
            const ShadingBatch::Lit& lit = batch->lit[i];
            if (lit.state == ShadingBatch::Lit::kDark) continue;
            const Rgb b = lit.state == ShadingBatch::Lit::kKnown ? lit.brightness
                                                                 : Unshadowed(li, lit.distance);
            if (!AnyAbove(b, kRoundoff)) continue;
            ShadingBatch::Member& m = batch->members[i];
            m.model->ForLight(lit.cosines.diffuse, lit.cosines.specular).AddTo(b, &m.color);
        }
    }
}

// Faces the normal to the ray, runs the primitive's textures (which may change the surface,
// move the point and perturb the normal) and, under z1, keeps a perturbation only where the
// mirror direction stays above the surface. Leaves the shading normal in sp->normal.
inline void Tracer::PrepareShading(const Query& q, SurfacePoint* sp, ShadingFrame* frame) const {
    ShadingFrame& f = *frame;
    f.incoming = q.trace.ray.dir;
    const Vec3& d = f.incoming;
    double k = -2.0 * glm::dot(d, sp->normal);
    f.reflected = glm::normalize(k * sp->normal + d);
    Vec3 n = sp->normal;
    f.turned = k < 0.0 && (!options_.flipNormalsOnlyInside || q.inside);
    if (f.turned) n = -n;
    f.facingNormal = n;
    const int chain = scene_.prims[sp->prim].textures;
    f.textured = chain >= 0;
    f.guarded = f.textured && options_.guardPerturbedNormals &&
                textures_->ModifiesNormal(scene_.textureChains[chain]);
    if (f.textured) {
        const Vec3 lookup = OnWorldGrid(sp->p + scene_.worldOrigin);
        Vec3 world = lookup;
        textures_->Apply(scene_.textureChains[chain], &world, &n, &sp->surface);
        sp->p += world - lookup;  // bump3 moves the shading point
        if (f.guarded) {
            k = -2.0 * glm::dot(d, n);
            const Vec3 perturbed = glm::normalize(k * n + d);
            if (glm::dot(perturbed, f.facingNormal) < kRoundoff)
                n = f.facingNormal;
            else
                f.reflected = perturbed;
        }
    }
    sp->normal = n;
    f.normal = n;
    f.viewCosine = 0.5 * k;
}

inline void Tracer::RefractionAt(const Query& q, const SurfacePoint& sp, const ShadingFrame& f,
                                 Refraction* out) const {
    Refraction& r = *out;
    r.refracts = r.totalInternal = false;
    const Rgb& kt = sp.surface.transparent;
    if (!AnyAbove(kt, kRoundoff) || q.depth >= lastShadeLevel_) return;
    r.level = q.level * kt;
    if (!AnyAbove(r.level, options_.shadingThreshold)) return;
    const double eta = scene_.prims[sp.prim].refraction;
    r.refracts = Refract(f.incoming, f.normal, q.inside, eta, &r.direction);
    r.totalInternal = !r.refracts;
}

// A ray leaving a surface point (geometry/aggregate.h).
inline TraceRay Tracer::SpawnRay(const SurfacePoint& sp, const Vec3& dir, bool inside) const {
    return sfft::SpawnRay(scene_, sp.prim, sp.p, sp.geometricNormal, dir, inside, threshold_);
}

// The colour a child ray of weight `level` brings back on its own (the background where it
// meets nothing), counted as a ray of `kind`.
Rgb Tracer::TraceChild(const Query& q, const SurfacePoint& sp, const Vec3& dir, const Rgb& level,
                       bool inside, std::uint64_t RayStats::*kind, Rng& rng,
                       ThreadContext& tc) const {
    (tc.stats.*kind)++;
    const Query c{SpawnRay(sp, dir, inside), q.depth + 1, level, inside};
    Rng* rngs[1] = {&rng};
    Rgb result;
    TraceBatch(&c, rngs, 1, &result, nullptr, tc);
    return result;
}

// Distributed ambient light (d, D, T; sff.md §11): instead of the ambient term, rays into the
// hemisphere (cosine-distributed) and into the Phong lobe about the mirror direction, split in
// proportion to the mean diffuse and specular coefficients. Both models weight the specular
// share by the Phong specular colour.
Rgb Tracer::DistributedAmbient(const Query& q, const SurfacePoint& sp, const ShadingFrame& f,
                               const SurfaceTerms& terms, Rng& rng, ThreadContext& tc) const {
    const SurfaceShading& s = sp.surface;
    const Rgb& ks = terms.ks;
    double diffuse, specular;
    if (!AmbientShares(s.diffuse, ks, &diffuse, &specular)) return Rgb(0.0);
    AmbientCache& cache = tc.ambientCache;
    const bool cached = CachesAmbient(q.depth);
    if (cached && ReusesAmbient(cache, f)) {
        ++cache.repetitions;
        return cache.diffuse * diffuse * terms.kd + cache.specular * specular * terms.phongSpecular;
    }
    auto gather = [&](int count, const Rgb& level, auto direction) {
        Rgb sum(0.0);
        for (int i = 0; i < count; ++i)
            sum += TraceChild(q, sp, direction(), level, q.inside, &RayStats::ambient, rng, tc);
        return sum / static_cast<double>(count);
    };
    Rgb color(0.0);
    const int diffuseRays = static_cast<int>(std::lround(options_.ambientRays * diffuse));
    const int specularRays = SpecularRays(options_.ambientRays, specular, s.phong);
    Rgb diffuseLight(0.0), specularLight(0.0);
    if (AnyAbove(s.diffuse, kRoundoff) && AnyAbove(q.level * s.diffuse, kRoundoff) &&
        diffuseRays > 0) {
        diffuseLight = gather(diffuseRays, q.level * s.diffuse, [&]() {
            const double cosine = std::sqrt(rng.Uniform());
            return AboutAxis(f.facingNormal, cosine, 2.0 * M_PI * rng.Uniform());
        });
        color += diffuseLight * diffuse * terms.kd;
    }
    if (AnyAbove(ks, kRoundoff) && AnyAbove(q.level * ks, kRoundoff) && specularRays > 0 &&
        s.phong > kRoundoff) {
        specularLight = gather(specularRays, q.level * ks, [&]() {
            Vec3 dir;
            do {
                const double cosine = std::pow(std::sqrt(rng.Uniform()), s.phong + 1.0);
                dir = AboutAxis(f.reflected, cosine, 2.0 * M_PI * rng.Uniform());
            } while (glm::dot(dir, f.facingNormal) < kRoundoff);
            return dir;
        });
        color += specularLight * specular * terms.phongSpecular;
    }
    if (cached) {
        cache.repetitions = 0;
        cache.normal = f.facingNormal;
        cache.reflected = f.reflected;
        cache.diffuse = diffuseLight;
        cache.specular = specularLight;
    }
    return color;
}

// T: an eye-ray hit reuses the last computed distributed ambient light where its normal and
// mirror direction are within 1 - T of that one's, for up to max(8, T W) hits in a row.
bool Tracer::ReusesAmbient(const AmbientCache& cache, const ShadingFrame& f) const {
    const double similar = 1.0 - options_.ambientCacheThreshold;
    const int repetitions =
        std::max(8, static_cast<int>(options_.ambientCacheThreshold * options_.width));
    return cache.repetitions <= repetitions && glm::dot(f.facingNormal, cache.normal) > similar &&
           glm::dot(f.reflected, cache.reflected) > similar;
}

// A light's brightness at the point after shadows: a point light's one shadow ray, or the mean
// over an extended or planar light's jittered samples where it is big enough on screen.
Rgb Tracer::LightBrightness(int l, const SurfacePoint& sp, const Vec3& toLight, double distance,
                            Rng& rng, ThreadContext& tc) const {
    const Light& light = scene_.lights[l];
    if (light.type != LightType::Extended && light.type != LightType::Planar)
        return PointBrightness(l, sp, toLight, distance, tc);
    const std::optional<double> samples =
        light.type == LightType::Extended
            ? ExtendedLightDirections(light, sp.p, toLight, rng, &tc.lightDirections)
            : PlanarLightDirections(light, sp.p, rng, &tc.lightDirections);
    if (!samples) return PointBrightness(l, sp, toLight, distance, tc);
    const Rgb sum = SampledBrightness(l, sp, distance, tc) / *samples;
    return AnyAbove(sum, kRoundoff) ? sum : Rgb(0.0);
}

// An extended light's sample directions from p (sff.md §9): an (n+1)^2 jittered grid without
// its corners on a square of side 2r across the direction to the light, and the count their
// sum is divided by; none where n <= 1 or the light allows no sample.
std::optional<double> Tracer::ExtendedLightDirections(const Light& light, const Vec3& p,
                                                      const Vec3& toLight, Rng& rng,
                                                      std::vector<Vec3>* dirs) const {
    const double diameter = 2.0 * light.radius;
    int samples = static_cast<int>(Attenuation(diameter) * diameter / pixelDistance_);
    if (samples <= 1) return std::nullopt;
    samples = std::min(samples, light.samples - 1);
    if (samples < 1) return std::nullopt;
    const Vec3 lightVector = light.position - p;
    const Vec3 helper = std::abs(toLight.y) > 1.0 - kRoundoff ? Vec3(0, 0, 1) : Vec3(0, 1, 0);
    const Vec3 lu = glm::normalize(glm::cross(toLight, helper));
    const Vec3 lv = glm::cross(toLight, lu);
    const double step = 1.0 / samples;
    dirs->clear();
    for (int i = 0; i <= samples; ++i) {
        const double u = ((i + rng.Uniform() - 0.5) * step - 0.5) * diameter;
        for (int j = 0; j <= samples; ++j) {
            if ((i == 0 || i == samples) && (j == 0 || j == samples)) continue;
            const double v = ((j + rng.Uniform() - 0.5) * step - 0.5) * diameter;
            dirs->push_back(glm::normalize(lightVector + u * lu + v * lv));
        }
    }
    return (samples + 1.0) * (samples + 1.0) - 4.0;
}

// A planar (or, without a second edge, linear) light's sample directions from p (sff.md §9):
// a jittered (s1+1)(s2+1) grid over position + u V1 + v V2, and their count; none where it
// would have at most one sample per edge.
std::optional<double> Tracer::PlanarLightDirections(const Light& light, const Vec3& p, Rng& rng,
                                                    std::vector<Vec3>* dirs) const {
    const double size = std::max(glm::length(light.vector1), glm::length(light.vector2));
    const int samples = static_cast<int>(Attenuation(size) * size / pixelDistance_);
    if (samples <= 1) return std::nullopt;
    const Vec3 lightVector = light.position - p;
    // The reference divides by zero for a single sample along the first edge.
    const int s1 = std::max(1, std::min(samples, light.samples1 - 1));
    const int s2 = std::min(samples, light.samples2 - 1);
    const double k1 = 1.0 / s1;
    dirs->clear();
    for (int i = 0; i <= s1; ++i) {
        const double u = i * k1 + (rng.Uniform() - 0.5) * k1 - 0.5;
        const Vec3 along = lightVector + u * light.vector1;
        if (s2 <= 0) {
            dirs->push_back(glm::normalize(along));
            continue;
        }
        const double k2 = 1.0 / s2;
        for (int j = 0; j <= s2; ++j) {
            const double v = j * k2 + (rng.Uniform() - 0.5) * k2 - 0.5;
            dirs->push_back(glm::normalize(along + v * light.vector2));
        }
    }
    return s2 <= 0 ? (s1 + 1.0) : (s1 + 1.0) * (s2 + 1.0);
}

Rgb Tracer::Unshadowed(int l, double distance) const {
    const Light& light = scene_.lights[l];
    Rgb attenuated;
    const double a = Attenuation(distance);
    for (int c = 0; c < 3; ++c)
        attenuated[c] = light.attenuated[c] ? a * light.brightness[c] : light.brightness[c];
    return attenuated;
}

// A shadow ray towards a light `distance` away; it leaves the point from outside.
TraceRay Tracer::ShadowRay(const SurfacePoint& sp, const Vec3& dir, double distance) const {
    TraceRay shadow;
    ShadowRayAt(sp.prim, sp.p, sp.geometricNormal, dir, distance, &shadow);
    return shadow;
}

// ShadowRay from point p of `prim` (geometricNormal as SurfacePoint's), made in place.
void Tracer::ShadowRayAt(int prim, const Vec3& p, const Vec3& geometricNormal, const Vec3& dir,
                         double distance, TraceRay* shadow) const {
    SpawnRayAt(scene_, prim, p, geometricNormal, dir, false, threshold_, shadow);
    shadow->tMax = distance;
}

Rgb Tracer::PointBrightness(int l, const SurfacePoint& sp, const Vec3& dir, double distance,
                            ThreadContext& tc) const {
    const Rgb attenuated = Unshadowed(l, distance);
    if (sp.surface.noshadow) return attenuated;
    ++tc.stats.shadow;
    const TraceRay shadow = ShadowRay(sp, dir, distance);
    if (options_.shadows == ShadowMode::Opaque)
        return Blocked(l, sp.depth, shadow, tc) ? Rgb(0.0) : attenuated;
    return TranslucentShadow(l, sp, shadow, attenuated, tc);
}

// The sum of PointBrightness over the directions in tc.lightDirections, in order. With opaque
// shadows the samples share their origin, so those the light's last occluder does not block
// are traced together as one coherent stream.
Rgb Tracer::SampledBrightness(int l, const SurfacePoint& sp, double distance,
                              ThreadContext& tc) const {
    const std::vector<Vec3>& dirs = tc.lightDirections;
    if (sp.surface.noshadow || options_.shadows != ShadowMode::Opaque) {
        Rgb sum(0.0);
        for (const Vec3& dir : dirs) sum += PointBrightness(l, sp, dir, distance, tc);
        return sum;
    }
    const Rgb attenuated = Unshadowed(l, distance);
    tc.stats.shadow += dirs.size();
    const int count = static_cast<int>(dirs.size());
    tc.sampleRays.resize(dirs.size());
    tc.sampleBlocked.resize(dirs.size());
    for (int i = 0; i < count; ++i)
        ShadowRayAt(sp.prim, sp.p, sp.geometricNormal, dirs[i], distance, &tc.sampleRays[i]);
    BlockedTogether(l, sp.depth, tc.sampleRays.data(), count, tc.sampleBlocked.data(), tc);
    Rgb sum(0.0);
    for (char blocked : tc.sampleBlocked) sum += blocked ? Rgb(0.0) : attenuated;
    return sum;
}

// Blocked on `count` shadow rays towards light l from neighbouring points, traced together as
// one coherent stream: the light's last occluder is tried on each, as in Blocked, until a ray it
// does not block; the rays it leaves go to the aggregate together. `rays` is reordered; blocked[i]
// takes ray i's answer.
void Tracer::BlockedTogether(int l, int depth, TraceRay* rays, int count, char* blocked,
                             ThreadContext& tc) const {
    int uncached = -1;
    int& last = LastOccluder(l, depth, tc, &uncached);
    tc.batchSlots.clear();
    int cached = last;
    for (int i = 0; i < count; ++i) {
        blocked[i] = OccluderBlocks(cached, rays[i]);
        if (blocked[i]) continue;
        cached = -1;  // as in Blocked, a ray the cached occluder misses ends its turn
        const int traced = static_cast<int>(tc.batchSlots.size());
        if (traced != i) rays[traced] = rays[i];
        tc.batchSlots.push_back(i);
    }
    const int traced = static_cast<int>(tc.batchSlots.size());
    tc.batchResults.resize(tc.batchSlots.size());
    aggregate_.OccludedCoherent(rays, traced, tc.batchResults.data());
    for (int k = 0; k < traced; ++k) {
        const OcclusionResult& r = tc.batchResults[k];
        blocked[tc.batchSlots[k]] = r.blocked;
        if (r.blocked) last = r.occluder;
    }
}

// An opaque shadow test. Neighbouring shadow rays towards a light tend to meet the same
// occluder, so the last quadric or complex one met (per light and depth) is tested first, on its
// own. Its answer is Embree's but for a ray that grazes an edge Embree's float traversal misses
// (a shadow ray along a box's top edge), so where it is tried can change such a pixel: the
// policy here and in BlockedTogether is the one the pictures were checked with, and a run
// of samples (StartRun) is the same for any thread count and tiling.
bool Tracer::Blocked(int l, int depth, const TraceRay& shadow, ThreadContext& tc) const {
    int uncached = -1;
    int& last = LastOccluder(l, depth, tc, &uncached);
    if (OccluderBlocks(last, shadow)) return true;
    last = -1;
    return aggregate_.Occluded(shadow, &last);
}

// The slot of the last opaque occluder met towards light l at this depth, or `uncached` for
// depths the cache does not keep.
int& Tracer::LastOccluder(int l, int depth, ThreadContext& tc, int* uncached) const {
    return depth < kShadowCacheLevels
               ? tc.occluderCache[static_cast<size_t>(l) * kShadowCacheLevels + depth]
               : *uncached;
}

// Whether primitive `prim` (none when negative) blocks the shadow ray, tested on its own.
bool Tracer::OccluderBlocks(int prim, const TraceRay& shadow) const {
    return prim >= 0 && !(prim == shadow.source && shadow.sourceSkipped) &&
           PrimBlocks(scene_, prim, shadow.ray, shadow.tMin, static_cast<float>(shadow.tMax),
                      shadow.source);
}

// Translucent shadows: every distinct occluder up to the light filters by its raw Kt.
//
// The reference also keeps, per light and depth, the last occluder a shadow ray met; the next
// shadow ray tests that one first and then traverses everything again, where it skips the
// cached occluder only if it is flat or opaque. So a transparent sphere, box or cone that
// shadowed the previous ray filters twice. With --compat=rtrace that cache is reproduced
// (per run of neighbouring samples, see StartRun); otherwise each occluder filters once.
Rgb Tracer::TranslucentShadow(int l, const SurfacePoint& sp, TraceRay shadow, Rgb b,
                              ThreadContext& tc) const {
    auto transparency = [&](const Hit& hit) {
        const int surface = scene_.prims[hit.prim].surface;
        if (surface >= 0) return scene_.surfaces[surface].transparent;
        Query probe;
        probe.trace = shadow;
        SurfacePoint sp;
        Evaluate(probe, hit, &sp);
        return sp.surface.transparent;
    };
    const bool cached = !tc.shadowCache.empty() && sp.depth < kShadowCacheLevels;
    int* cache =
        cached ? &tc.shadowCache[static_cast<size_t>(l) * kShadowCacheLevels + sp.depth] : nullptr;
    if (cache && *cache >= 0) {
        const int occluder = *cache;
        Hit hit;
        if (!(occluder == sp.prim && shadow.sourceSkipped) &&
            IntersectPrim(scene_, occluder, shadow.ray, threshold_, shadow.tMax, -1, &hit)) {
            b *= transparency(hit);
            if (!AnyAbove(b, options_.shadingThreshold)) return Rgb(0.0);
        } else {
            *cache = -1;
        }
    }
    const int cachedOccluder = cache ? *cache : -1;
    int seen[16];
    int seenCount = 0;
    for (int guard = 0; guard < 256; ++guard) {
        Hit hit;
        if (!aggregate_.Intersect(shadow, &hit)) break;
        bool already = false;
        for (int i = 0; i < seenCount; ++i) already = already || seen[i] == hit.top;
        const bool flat = IsMesh(scene_.prims[hit.top].kind);
        if (!already && !(hit.top == cachedOccluder && flat)) {
            if (seenCount < 16) seen[seenCount++] = hit.top;
            b *= transparency(hit);
            if (cache) *cache = hit.top;
            if (!AnyAbove(b, options_.shadingThreshold)) return Rgb(0.0);
        }
        shadow.tMin = hit.t + threshold_;
        if (shadow.tMin >= shadow.tMax) break;
    }
    return b;
}

bool Tracer::SamplesDependOnOrder() const {
    return (DistributesAmbient(0) && CachesAmbient(0)) ||
           scene_.compat.FiltersShadowsTwice(options_.shadows);
}

bool Tracer::DistributesAmbient(int depth) const {
    return depth < options_.ambientLevels && options_.ambientRays > 0;
}

bool Tracer::CachesAmbient(int depth) const {
    return depth == 0 && options_.ambientCacheThreshold > kRoundoff;
}

void Tracer::StartRun(ThreadContext& tc) const {
    tc.ambientCache = AmbientCache{};
    const bool emulate = scene_.compat.FiltersShadowsTwice(options_.shadows);
    tc.shadowCache.assign(emulate ? scene_.lights.size() * kShadowCacheLevels : 0, -1);
    tc.occluderCache.assign(scene_.lights.size() * kShadowCacheLevels, -1);
}

}  // namespace sfft
