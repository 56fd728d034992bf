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

Tracer::SurfacePoint Tracer::Evaluate(const Query& q, const Hit& hit) const {
    SurfacePoint sp;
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
        return sp;
    }
    sp.surface = BaseSurface(hit.prim);
    return sp;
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

bool Tracer::Trace(const Query& q, Rng& rng, ThreadContext& tc, Rgb* color, int* prim) const {
    Hit hit;
    if (!aggregate_.Intersect(q.trace, &hit)) return false;
    *prim = hit.top;
    *color = ShadeHit(q, hit, rng, tc) * Attenuation(hit.t);
    return true;
}

Sample Tracer::TraceEye(const Ray& ray, Rng& rng, ThreadContext& tc) const {
    ++tc.stats.eye;
    Query q;
    q.trace.ray = ray;
    q.trace.tMin = threshold_;
    Sample s;
    if (!Trace(q, rng, tc, &s.color, &s.prim)) s.color = scene_.background;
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

void Tracer::CountMissedEyes(std::uint64_t count, ThreadContext& tc) const {
    tc.stats.eye += count;
}

// Neighbouring eye hits send nearly parallel shadow rays towards a light from nearby points,
// which Embree traverses together much faster than one by one. So before the hits are shaded,
// each point light's shadow rays from them go to the aggregate as one coherent stream, the
// light's last occluder tried first as in Blocked. Shading then takes the way to each light and
// the answer of its shadow ray from here (LightsAhead): for the same point only, so a point a
// texture moves (bump3) finds its own. Traced are the rays from points whose normal, facing the
// eye ray, has the light on its side: a superset of those shading asks for, but where smoothed
// or textured normals differ from this one; shading traces such a ray itself.
void Tracer::FindEyeShadows(const Ray* rays, const Hit* hits, const bool* found, int count,
                            ThreadContext& tc) const {
    const size_t lights = scene_.lights.size();
    tc.eyePoints.resize(static_cast<size_t>(count));
    tc.eyeLights.resize(static_cast<size_t>(count) * lights);
    for (EyeLight& way : tc.eyeLights) way.shadow = EyeLight::kUnknown;
    if (options_.shadows != ShadowMode::Opaque) return;
    if (tc.eyeShadowRays.size() < static_cast<size_t>(count)) {
        tc.eyeShadowRays.resize(static_cast<size_t>(count));
        tc.eyeShadowHits.resize(static_cast<size_t>(count));
    }
    Vec3 normals[kEyeBatch];
    for (int k = 0; k < count; ++k) {
        if (!found[k]) continue;
        const Hit& hit = hits[k];
        const Vec3 p = rays[k].org + hit.t * rays[k].dir;  // as Evaluate finds it
        tc.eyePoints[k] = p;
        const Vec3 n = HitNormal(hit, p);
        normals[k] = glm::dot(n, rays[k].dir) > 0.0 ? -n : n;
        const Surface& s = BaseSurface(hit.prim);
        if (s.noshadow || s.emitter) normals[k] = Vec3(0.0);
    }
    for (size_t l = 0; l < lights; ++l) {
        const Light& light = scene_.lights[l];
        if (light.type == LightType::Extended || light.type == LightType::Planar) continue;
        int uncached = -1;
        int& last = LastOccluder(static_cast<int>(l), 0, tc, &uncached);
        int cached = last;
        int traced = 0;
        for (int k = 0; k < count; ++k) {
            if (!found[k] || normals[k] == Vec3(0.0)) continue;
            const Vec3& p = tc.eyePoints[k];
            EyeLight& way = tc.eyeLights[k * lights + l];
            way.toLight = light.position - p;  // as AddDirectLight finds it
            way.distance = glm::length(way.toLight);
            way.toLight /= way.distance;
            way.shadow = EyeLight::kUntraced;
            if (!(glm::dot(normals[k], way.toLight) > 0.0)) continue;
            TraceRay& shadow = tc.eyeShadowRays[traced];
            ShadowRayAt(hits[k].prim, p, MeshFaceNormal(scene_, hits[k].prim), way.toLight,
                        way.distance, &shadow);
            if (OccluderBlocks(cached, shadow)) {
                way.shadow = EyeLight::kBlocked;
                continue;
            }
            cached = -1;  // as in Blocked, a ray the cached occluder misses ends its turn
            way.shadow = EyeLight::kOpen;
            tc.eyeShadowHits[traced++] = k;
        }
        tc.batchResults.resize(static_cast<size_t>(traced));
        aggregate_.OccludedCoherent(tc.eyeShadowRays.data(), traced, tc.batchResults.data());
        for (int i = 0; i < traced; ++i) {
            const OcclusionResult& r = tc.batchResults[i];
            if (!r.blocked) continue;
            tc.eyeLights[tc.eyeShadowHits[i] * lights + l].shadow = EyeLight::kBlocked;
            last = r.occluder;
        }
    }
}

Sample Tracer::ShadeEye(const Ray& ray, const Hit* hit, int index, Rng& rng,
                        ThreadContext& tc) const {
    ++tc.stats.eye;
    if (!hit) return Background();
    Query q;
    q.trace.ray = ray;
    q.trace.tMin = threshold_;
    tc.eyeIndex = index;
    const Rgb color = ShadeHit(q, *hit, rng, tc);
    tc.eyeIndex = -1;
    return {color * Attenuation(hit->t), hit->top};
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
    return {ShadeHit(q, best, rng, tc) * Attenuation(best.t), best.top};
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

// The light a ray brings back from a hit (sff.md §11): an emitter's own, or what the surface
// refracts, reflects, takes from the ambient light and from each light, added in that order.
// The pieces it calls once per hit are inline, so that the compiler folds them back into it:
// this is the hot path, and as calls they would pay for their arguments.
Rgb Tracer::ShadeHit(const Query& q, const Hit& hit, Rng& rng, ThreadContext& tc) const {
    SurfacePoint sp = Evaluate(q, hit);
    const ShadingFrame f = PrepareShading(q, &sp);
    const SurfaceShading& s = sp.surface;
    if (s.emitter) return s.color * -glm::dot(f.incoming, f.normal);

    const Refraction refraction = RefractionAt(q, sp, f);
    // Total internal reflection reflects what the surface would have transmitted.
    const SurfaceTerms terms(s, refraction.totalInternal ? s.specular + s.transparent : s.specular);
    const SurfaceModel model(options_.model, terms, f.viewCosine);
    Rgb color(0.0);
    if (refraction.refracts)
        color += TraceChild(q, sp, refraction.direction, refraction.level, !q.inside,
                            &RayStats::refracted, rng, tc) *
                 model.TransmissionWeight(f, refraction.direction);
    AddReflection(q, sp, f, terms, model, rng, tc, &color);
    const bool distributed = DistributesAmbient(q.depth);
    color += distributed ? DistributedAmbient(q, sp, f, terms, rng, tc) : scene_.ambient * terms.kd;
    AddDirectLight(q, sp, f, terms, model, refraction, rng, tc, &color);
    return color;
}

// Faces the normal to the ray, runs the primitive's textures (which may change the surface,
// move the point and perturb the normal) and, under z1, keeps a perturbation only where the
// mirror direction stays above the surface. Leaves the shading normal in sp->normal.
inline ShadingFrame Tracer::PrepareShading(const Query& q, SurfacePoint* sp) const {
    ShadingFrame f;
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
    return f;
}

inline Tracer::Refraction Tracer::RefractionAt(const Query& q, const SurfacePoint& sp,
                                               const ShadingFrame& f) const {
    Refraction r;
    const Rgb& kt = sp.surface.transparent;
    if (!AnyAbove(kt, kRoundoff) || q.depth >= lastShadeLevel_) return r;
    r.level = q.level * kt;
    if (!AnyAbove(r.level, options_.shadingThreshold)) return r;
    const double eta = scene_.prims[sp.prim].refraction;
    r.refracts = Refract(f.incoming, f.normal, q.inside, eta, &r.direction);
    r.totalInternal = !r.refracts;
    return r;
}

// A ray leaving a surface point (geometry/aggregate.h).
inline TraceRay Tracer::SpawnRay(const SurfacePoint& sp, const Vec3& dir, bool inside) const {
    return sfft::SpawnRay(scene_, sp.prim, sp.p, sp.geometricNormal, dir, inside, threshold_);
}

// The colour a child ray of weight `level` brings back (the background where it meets
// nothing), counted as a ray of `kind`. Not inline: each level of the ray tree stacks a frame
// of ShadeHit, which a copy of this and Trace in it would make larger.
Rgb Tracer::TraceChild(const Query& q, const SurfacePoint& sp, const Vec3& dir, const Rgb& level,
                       bool inside, std::uint64_t RayStats::*kind, Rng& rng,
                       ThreadContext& tc) const {
    (tc.stats.*kind)++;
    const Query c{SpawnRay(sp, dir, inside), q.depth + 1, level, inside};
    Rgb result;
    int prim;
    if (!Trace(c, rng, tc, &result, &prim)) result = scene_.background;
    return result;
}

// The mirror child, of weight parent x Ks (raw, with Kt after total internal reflection).
inline void Tracer::AddReflection(const Query& q, const SurfacePoint& sp, const ShadingFrame& f,
                                  const SurfaceTerms& terms, const SurfaceModel& model, Rng& rng,
                                  ThreadContext& tc, Rgb* color) const {
    if (!AnyAbove(terms.ks, kRoundoff) || q.depth >= lastShadeLevel_) return;
    const Rgb level = q.level * terms.ks;
    if (!AnyAbove(level, options_.shadingThreshold)) return;
    *color += TraceChild(q, sp, f.reflected, level, q.inside, &RayStats::reflected, rng, tc) *
              model.ReflectionWeight(f);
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

// Direct light: per light its diffuse and specular terms, then, where either lights the
// point, its brightness after shadows, weighted by the model.
inline void Tracer::AddDirectLight(const Query& q, const SurfacePoint& sp, const ShadingFrame& f,
                                   const SurfaceTerms& terms, const SurfaceModel& model,
                                   const Refraction& refraction, Rng& rng, ThreadContext& tc,
                                   Rgb* color) const {
    const bool hasDiffuse = AnyAbove(sp.surface.diffuse, kRoundoff);
    const bool hasSpecular = AnyAbove(terms.ks, kRoundoff);
    // l2 lights a refractive surface from behind, with a highlight about the refracted ray.
    const Vec3* behind = refraction.refracts && options_.shadows == ShadowMode::Refractive
                             ? &refraction.direction
                             : nullptr;
    const EyeLight* ahead = LightsAhead(q, sp, tc);
    for (size_t l = 0; l < scene_.lights.size(); ++l) {
        const Light& light = scene_.lights[l];
        const EyeLight::Shadow known = ahead ? ahead[l].shadow : EyeLight::kUnknown;
        Vec3 toLight;
        double distance;
        if (known != EyeLight::kUnknown) {
            toLight = ahead[l].toLight;
            distance = ahead[l].distance;
        } else {
            toLight = light.position - sp.p;
            distance = glm::length(toLight);
            toLight /= distance;
        }
        const LightCosines cosines =
            LightCosinesAt(light, toLight, f, sp.surface.phong, hasDiffuse, hasSpecular, behind);
        if (cosines.diffuse < kRoundoff && cosines.specular < kRoundoff) {
            if (!tc.shadowCache.empty() && q.depth < kShadowCacheLevels)
                tc.shadowCache[l * kShadowCacheLevels + q.depth] = -1;  // as the reference
            continue;
        }
        const Rgb b = LightBrightness(static_cast<int>(l), sp, toLight, distance, known, rng, tc);
        if (!AnyAbove(b, kRoundoff)) continue;
        model.ForLight(cosines.diffuse, cosines.specular).AddTo(b, color);
    }
}

// What FindEyeShadows found out about the lights of this point, by light, or null: only for
// the eye hit being shaded, at its own point.
const EyeLight* Tracer::LightsAhead(const Query& q, const SurfacePoint& sp,
                                    const ThreadContext& tc) const {
    if (tc.eyeIndex < 0 || q.depth > 0 || sp.p != tc.eyePoints[tc.eyeIndex]) return nullptr;
    return tc.eyeLights.data() + static_cast<size_t>(tc.eyeIndex) * scene_.lights.size();
}

// A light's brightness at the point after shadows: a point light's one shadow ray, or the mean
// over an extended or planar light's jittered samples where it is big enough on screen.
Rgb Tracer::LightBrightness(int l, const SurfacePoint& sp, const Vec3& toLight, double distance,
                            EyeLight::Shadow known, Rng& rng, ThreadContext& tc) const {
    const Light& light = scene_.lights[l];
    if (light.type != LightType::Extended && light.type != LightType::Planar)
        return PointBrightness(l, sp, toLight, distance, known, tc);
    const std::optional<double> samples =
        light.type == LightType::Extended
            ? ExtendedLightDirections(light, sp.p, toLight, rng, &tc.lightDirections)
            : PlanarLightDirections(light, sp.p, rng, &tc.lightDirections);
    if (!samples) return PointBrightness(l, sp, toLight, distance, EyeLight::kUnknown, tc);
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

// `known`: the answer of this very shadow ray where FindEyeShadows traced it.
Rgb Tracer::PointBrightness(int l, const SurfacePoint& sp, const Vec3& dir, double distance,
                            EyeLight::Shadow known, ThreadContext& tc) const {
    const Rgb attenuated = Unshadowed(l, distance);
    if (sp.surface.noshadow) return attenuated;
    ++tc.stats.shadow;
    if (known == EyeLight::kBlocked) return Rgb(0.0);
    if (known == EyeLight::kOpen) return attenuated;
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
        for (const Vec3& dir : dirs)
            sum += PointBrightness(l, sp, dir, distance, EyeLight::kUnknown, tc);
        return sum;
    }
    const Rgb attenuated = Unshadowed(l, distance);
    tc.stats.shadow += dirs.size();
    int uncached = -1;
    int& last = LastOccluder(l, sp.depth, tc, &uncached);
    tc.shadowBatch.clear();
    tc.batchSlots.clear();
    tc.sampleBlocked.assign(dirs.size(), 0);
    int cached = last;
    for (size_t i = 0; i < dirs.size(); ++i) {
        const TraceRay shadow = ShadowRay(sp, dirs[i], distance);
        if (OccluderBlocks(cached, shadow)) {
            tc.sampleBlocked[i] = 1;
            continue;
        }
        cached = -1;  // as in Blocked, a sample the cached occluder misses ends its turn
        tc.shadowBatch.push_back(shadow);
        tc.batchSlots.push_back(static_cast<int>(i));
    }
    tc.batchResults.resize(tc.shadowBatch.size());
    aggregate_.OccludedCoherent(tc.shadowBatch.data(), static_cast<int>(tc.shadowBatch.size()),
                                tc.batchResults.data());
    for (size_t k = 0; k < tc.batchResults.size(); ++k) {
        const OcclusionResult& r = tc.batchResults[k];
        tc.sampleBlocked[tc.batchSlots[k]] = r.blocked;
        if (r.blocked) last = r.occluder;
    }
    Rgb sum(0.0);
    for (char blocked : tc.sampleBlocked) sum += blocked ? Rgb(0.0) : attenuated;
    return sum;
}

// An opaque shadow test. Neighbouring shadow rays towards a light tend to meet the same
// occluder, so the last quadric or complex one met (per light and depth) is tested first, on its
// own; it answers as Embree's test of it would, so the cache changes no result.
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
        return Evaluate(probe, hit).surface.transparent;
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
