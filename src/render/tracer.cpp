#include "render/tracer.h"

#include <algorithm>
#include <cmath>

namespace sfft {

namespace {

constexpr double kRoundoff = 1e-12;
constexpr double kSpecularPeak = 0.1;
constexpr int kShadowCacheLevels = 12;  // the reference caches occluders for depths 0..11

bool Big(const Rgb& c, double v) {
    return c.r > v || c.g > v || c.b > v;
}

// Strauss's geometric attenuation and Fresnel curves of x = 2 theta / pi.
double Geometric(double x) {
    constexpr double kg = 1.01;
    const double t0 = 1.0 / ((1.0 - kg) * (1.0 - kg));
    const double t = (t0 - 1.0 / ((x - kg) * (x - kg))) / (t0 - 1.0 / (kg * kg));
    return t < kRoundoff ? 0.0 : t;
}

double Fresnel(double x) {
    constexpr double kf = 1.12;
    const double t0 = 1.0 / (kf * kf);
    const double t = (1.0 / ((x - kf) * (x - kf)) - t0) / (1.0 / ((1.0 - kf) * (1.0 - kf)) - t0);
    return t < kRoundoff ? 0.0 : t;
}

// Strauss's two curves at a direction's cosine to the normal: the Fresnel value and the
// geometric attenuation (the reference's "calculate_factor" takes both from one acos).
struct StraussCurves {
    double fresnel;
    double geometric;
};

StraussCurves CurvesAt(double cosine) {
    if (cosine < kRoundoff) return {1.0, 0.0};
    if (cosine > 1.0 - kRoundoff) return {0.0, 1.0};
    const double x = std::acos(std::min(1.0, cosine)) / M_PI * 2.0;
    return {Fresnel(x), Geometric(x)};
}

// The Strauss specular boost for a direction with these curves, seen at geometricIncidence.
double StraussFactor(const StraussCurves& curves, double geometricIncidence) {
    return geometricIncidence < kRoundoff ? 0.0
                                          : curves.fresnel * geometricIncidence * curves.geometric;
}

// Strauss specular weight for a direction with these curves.
Rgb StraussSpecular(const Rgb& ks, const SurfaceShading& s, const StraussCurves& curves,
                    double geometricIncidence) {
    const double k = StraussFactor(curves, geometricIncidence);
    Rgb w;
    for (int c = 0; c < 3; ++c)
        w[c] = std::min(1.0, ks[c] + (ks[c] + kSpecularPeak) * k) *
               (1.0 + s.metalness[c] * (1.0 - curves.fresnel) * (s.color[c] - 1.0));
    return w;
}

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

bool Refract(const Vec3& d, const Vec3& n, bool inside, double eta, Vec3* t) {
    const double k0 = -glm::dot(d, n);
    if (std::abs(k0) < kRoundoff) return false;
    const double ratio = inside ? eta : 1.0 / eta;
    const double k1 = 1.0 - ratio * ratio * (1.0 - k0 * k0);
    if (k1 < kRoundoff) return false;
    *t = ratio * d + (ratio * k0 - std::sqrt(k1)) * n;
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

Tracer::Tracer(const RenderScene& scene, const EmbreeScene& embree, const TextureSet* textures,
               const RenderOptions& options, const CameraModel& camera)
    : scene_(scene), embree_(embree), textures_(textures), options_(options) {
    gazeDistance_ = camera.GazeDistance();
    pixelDistance_ = camera.PixelDistance();
    threshold_ = pixelDistance_ * 1e-4;
    lastShadeLevel_ = options.shadingLevels - 1;
}

bool Tracer::IsOpaque(int prim) const {
    const int s = scene_.prims[prim].surface;
    return s >= 0 && !Big(scene_.surfaces[s].transparent, kRoundoff);
}

// The reference never lets a ray that leaves a flat primitive hit it again, nor one that
// leaves an opaque quadric from outside.
bool Tracer::SkipsSource(int prim, bool childInside) const {
    switch (scene_.prims[prim].kind) {
        case PrimKind::Polygon:
        case PrimKind::Triangle:
            return scene_.prims[prim].group < 0;
        case PrimKind::Sphere:
        case PrimKind::Box:
        case PrimKind::Cone:
            return scene_.prims[prim].group < 0 && !childInside && IsOpaque(prim);
        default:
            return false;  // text, CSG trees and lists are not convex: they may meet themselves
    }
}

Tracer::SurfacePoint Tracer::Evaluate(const Query& q, const Hit& hit) const {
    SurfacePoint sp;
    sp.prim = hit.prim;
    sp.depth = q.depth;
    sp.p = q.trace.ray.org + hit.t * q.trace.ray.dir;
    const Prim& prim = scene_.prims[hit.prim];
    sp.normal =
        hit.normal != Vec3(0.0) ? hit.normal : PrimNormal(scene_, hit.prim, sp.p, hit.u, hit.v);
    if (hit.flip) sp.normal = -sp.normal;
    sp.geometricNormal = Vec3(0.0);
    if (prim.kind == PrimKind::Polygon) {
        sp.geometricNormal = scene_.polygonNormals[prim.index];
    } else if (prim.kind == PrimKind::Triangle) {
        const auto& idx = scene_.triangleMesh.indices[prim.index];
        const auto& vx = scene_.triangleMesh.vertices;
        sp.geometricNormal = glm::normalize(
            glm::cross(Vec3(vx[idx[1]]) - Vec3(vx[idx[0]]), Vec3(vx[idx[2]]) - Vec3(vx[idx[0]])));
        if (prim.surface < 0) {
            // Every surface parameter interpolated from the three vertices' surfaces.
            const SmoothTriangle& tri = scene_.smoothTriangles[prim.index];
            const double u = hit.u, v = hit.v, w = 1.0 - u - v;
            const Surface& a = scene_.surfaces[tri.surface[0]];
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
    }
    sp.surface = scene_.surfaces[prim.surface];
    return sp;
}

bool Tracer::Trace(const Query& q, Rng& rng, ThreadContext& tc, Rgb* color, int* prim) const {
    Hit hit;
    if (!embree_.Intersect(q.trace, &hit)) return false;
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
        embree_.IntersectCoherent(queries, n, hits + start, found + start);
    }
}

void Tracer::CountMissedEyes(std::uint64_t count, ThreadContext& tc) const {
    tc.stats.eye += count;
}

Sample Tracer::ShadeEye(const Ray& ray, const Hit* hit, Rng& rng, ThreadContext& tc) const {
    ++tc.stats.eye;
    if (!hit) return Background();
    Query q;
    q.trace.ray = ray;
    q.trace.tMin = threshold_;
    return {ShadeHit(q, *hit, rng, tc) * Attenuation(hit->t), hit->top};
}

bool Tracer::IntersectPrim(int index, const Ray& ray, double tMax, Hit* hit) const {
    const Prim& prim = scene_.prims[index];
    if (prim.kind == PrimKind::Group || prim.kind == PrimKind::Glyph ||
        prim.kind == PrimKind::Patch || prim.transform >= 0) {
        if (!IntersectComplex(scene_, index, ray, threshold_, tMax, -1, hit)) return false;
        hit->top = index;
        return true;
    }
    for (const Crossing& c : PrimCrossings(scene_, index, ray, threshold_, false))
        if (c.t < tMax) {
            *hit = {c.t, index, c.u, c.v, false, index};
            return true;
        }
    return false;
}

Sample Tracer::TraceEyeAmong(const Ray& ray, const int* prims, int count, Rng& rng,
                             ThreadContext& tc) const {
    ++tc.stats.eye;
    Hit best;
    bool found = false;
    double tMax = 1e300;
    for (int i = 0; i < count; ++i) {
        Hit hit;
        if (prims[i] >= 0 && IntersectPrim(prims[i], ray, tMax, &hit)) {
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

Rgb Tracer::ShadeHit(const Query& q, const Hit& hit, Rng& rng, ThreadContext& tc) const {
    SurfacePoint sp = Evaluate(q, hit);
    const SurfaceShading& s = sp.surface;
    const Vec3& d = q.trace.ray.dir;
    double k = -2.0 * glm::dot(d, sp.normal);
    Vec3 reflected = glm::normalize(k * sp.normal + d);
    Vec3 n = sp.normal;
    const bool turned = k < 0.0 && (!options_.flipNormalsOnlyInside || q.inside);
    if (turned) n = -n;
    const Vec3 facingNormal = n;  // before textures perturb it
    const int chain = scene_.prims[sp.prim].textures;
    const bool guardNormal = chain >= 0 && options_.guardPerturbedNormals &&
                             textures_->ModifiesNormal(scene_.textureChains[chain]);
    if (chain >= 0) {
        const Vec3 lookup = OnWorldGrid(sp.p + scene_.worldOrigin);
        Vec3 world = lookup;
        textures_->Apply(scene_.textureChains[chain], &world, &n, &sp.surface);
        sp.p += world - lookup;  // bump3 moves the shading point
        if (guardNormal) {
            // z1: keep the perturbation only if the mirror direction stays above the surface.
            k = -2.0 * glm::dot(d, n);
            const Vec3 perturbed = glm::normalize(k * n + d);
            if (glm::dot(perturbed, facingNormal) < kRoundoff)
                n = facingNormal;
            else
                reflected = perturbed;
        }
    }
    sp.normal = n;

    if (s.emitter) return s.color * -glm::dot(d, n);

    const bool strauss = options_.model == ShadingModel::Strauss;
    Rgb ks = s.specular;  // raw specular; total internal reflection adds Kt
    const Rgb kd = s.diffuse * s.color;
    Rgb phongSpecular = ks * (s.color * (Rgb(1.0) - s.metalness) + s.metalness);
    // Strauss's geometric term at the view angle, from the normal before it faced the ray.
    // The curves at |c| are also the mirror direction's unless a texture moved the normal.
    double geometricIncidence = 0.0;
    StraussCurves viewCurves{1.0, 0.0};
    const double viewCosine = 0.5 * k;
    if (strauss && (Big(ks, kRoundoff) || Big(s.transparent, kRoundoff))) {  // else unused
        viewCurves = CurvesAt(std::abs(viewCosine));
        geometricIncidence = viewCosine < kRoundoff ? 0.0 : viewCurves.geometric;
    }
    Rgb color(0.0);
    const bool canRecurse = q.depth < lastShadeLevel_;

    auto child = [&](const Vec3& dir, const Rgb& level, bool inside,
                     std::uint64_t RayStats::*kind) {
        (tc.stats.*kind)++;
        Query c;
        c.trace.ray = {sp.p, dir};
        c.trace.tMin = threshold_;
        c.trace.source = sp.prim;
        c.trace.sourceSkipped = SkipsSource(sp.prim, inside);
        if (sp.geometricNormal != Vec3(0.0))
            c.trace.offsetNormal =
                glm::dot(dir, sp.geometricNormal) >= 0.0 ? sp.geometricNormal : -sp.geometricNormal;
        c.depth = q.depth + 1;
        c.level = level;
        c.inside = inside;
        Rgb result;
        int prim;
        if (!Trace(c, rng, tc, &result, &prim)) result = scene_.background;
        return result;
    };

    // Refraction first, as the reference does.
    bool refractive = false;
    Vec3 refracted(0.0);
    if (Big(s.transparent, kRoundoff) && canRecurse) {
        const Rgb level = q.level * s.transparent;
        if (Big(level, options_.shadingThreshold)) {
            const double eta = scene_.prims[sp.prim].refraction;
            if (Refract(d, n, q.inside, eta, &refracted)) {
                refractive = true;
                Rgb weight;
                if (strauss) {
                    const StraussCurves curves = CurvesAt(-glm::dot(n, refracted));
                    const double kf = StraussFactor(curves, geometricIncidence);
                    const double fresnel = curves.fresnel;
                    double sp2 = glm::dot(d, refracted);
                    sp2 = sp2 > kRoundoff ? std::pow(sp2, s.phong) : 0.0;
                    for (int c = 0; c < 3; ++c) {
                        const double peak = std::min(1.0, ks[c] + (ks[c] + kSpecularPeak) * kf);
                        weight[c] = std::min(1.0, s.transparent[c] * (1.0 - sp2 * peak) /
                                                      (1.0 + kRoundoff - ks[c])) *
                                    (1.0 + s.metalness[c] * (1.0 - fresnel) * (s.color[c] - 1.0));
                    }
                } else {
                    weight = s.transparent * s.color;
                }
                color += child(refracted, level, !q.inside, &RayStats::refracted) * weight;
            } else {
                ks += s.transparent;  // total internal reflection
                phongSpecular = ks * (s.color * (Rgb(1.0) - s.metalness) + s.metalness);
            }
        }
    }
    if (Big(ks, kRoundoff) && canRecurse) {
        const Rgb level = q.level * ks;
        if (Big(level, options_.shadingThreshold)) {
            Rgb weight = phongSpecular;
            if (strauss) {
                // Untextured, dot(n, reflected) is |c| with the normal turned to the ray, c
                // without.
                const StraussCurves curves = chain >= 0 ? CurvesAt(glm::dot(n, reflected))
                                             : turned || viewCosine >= 0.0 ? viewCurves
                                                                           : CurvesAt(viewCosine);
                weight = StraussSpecular(ks, s, curves, geometricIncidence);
            }
            color += child(reflected, level, q.inside, &RayStats::reflected) * weight;
        }
    }
    const bool distributed = q.depth < options_.ambientLevels && options_.ambientRays > 0;
    // Both models weight distributed specular light by the Phong specular colour.
    color += distributed
                 ? DistributedAmbient(q, sp, reflected, facingNormal, ks, phongSpecular, rng, tc)
                 : scene_.ambient * kd;

    const Rgb kdLit = kd * s.diffuseFactor;
    const bool hasDiffuse = Big(s.diffuse, kRoundoff);
    const bool hasSpecular = Big(ks, kRoundoff);
    const bool throughRefraction = refractive && options_.shadows == ShadowMode::Refractive;
    for (size_t l = 0; l < scene_.lights.size(); ++l) {
        const Light& light = scene_.lights[l];
        Vec3 toLight = light.position - sp.p;
        const double distance = glm::length(toLight);
        toLight /= distance;
        double diffuse = glm::dot(n, toLight);
        // z1: a perturbed normal may not turn the light to the other side.
        if (guardNormal && (glm::dot(facingNormal, toLight) < 0.0) == (diffuse > 0.0))
            diffuse = -diffuse;
        const bool opposite = diffuse < 0.0;
        if (opposite && throughRefraction) diffuse = -diffuse;
        double intensity = -1.0;
        auto spot = [&]() {
            if (light.type != LightType::Spot) return 1.0;
            const double cosAngle = std::min(1.0 - kRoundoff, std::cos(light.angle * M_PI / 180.0));
            const double kk = glm::dot(-light.direction, toLight);
            return kk > cosAngle ? std::pow((kk - cosAngle) / (1.0 - cosAngle), 1.0 / light.factor)
                                 : 0.0;
        };
        if (diffuse > kRoundoff && hasDiffuse) {
            intensity = spot();
            diffuse *= intensity;
        } else {
            diffuse = 0.0;
        }
        double specular = 0.0;
        if (hasSpecular) {
            specular = opposite ? (throughRefraction ? glm::dot(refracted, toLight) : 0.0)
                                : glm::dot(reflected, toLight);
            if (specular > kRoundoff) {
                if (intensity < 0.0) intensity = spot();
                specular = intensity > kRoundoff ? std::pow(specular, s.phong) * intensity : 0.0;
            }
        }
        if (diffuse < kRoundoff && specular < kRoundoff) {
            if (!tc.shadowCache.empty() && q.depth < kShadowCacheLevels)
                tc.shadowCache[l * kShadowCacheLevels + q.depth] = -1;  // as the reference
            continue;
        }
        const Rgb b = LightBrightness(static_cast<int>(l), sp, toLight, distance, rng, tc);
        if (!Big(b, kRoundoff)) continue;
        const Rgb straussSpecular =
            strauss && specular > kRoundoff
                ? StraussSpecular(ks, s, CurvesAt(diffuse), geometricIncidence)
                : Rgb(0.0);
        for (int c = 0; c < 3; ++c) {
            if (b[c] <= kRoundoff) continue;
            if (strauss) {
                if (diffuse > kRoundoff) color[c] += diffuse * b[c] * kdLit[c];
                if (specular > kRoundoff) color[c] += specular * b[c] * straussSpecular[c];
            } else {
                const double lit = diffuse * s.diffuseFactor[c];
                if (lit > kRoundoff) color[c] += lit * b[c] * kdLit[c];
                if (specular > kRoundoff) color[c] += specular * b[c] * phongSpecular[c];
            }
        }
    }
    return color;
}

Rgb Tracer::Unshadowed(int l, double distance) const {
    const Light& light = scene_.lights[l];
    Rgb attenuated;
    const double a = Attenuation(distance);
    for (int c = 0; c < 3; ++c)
        attenuated[c] = light.attenuated[c] ? a * light.brightness[c] : light.brightness[c];
    return attenuated;
}

TraceRay Tracer::ShadowRay(const SurfacePoint& sp, const Vec3& dir, double distance) const {
    TraceRay shadow;
    shadow.ray = {sp.p, dir};
    shadow.tMin = threshold_;
    shadow.tMax = distance;
    shadow.source = sp.prim;
    shadow.sourceSkipped = SkipsSource(sp.prim, false);
    if (sp.geometricNormal != Vec3(0.0))
        shadow.offsetNormal =
            glm::dot(dir, sp.geometricNormal) >= 0.0 ? sp.geometricNormal : -sp.geometricNormal;
    return shadow;
}

Rgb Tracer::PointBrightness(int l, const SurfacePoint& sp, const Vec3& dir, double distance,
                            ThreadContext& tc) const {
    const Rgb attenuated = Unshadowed(l, distance);
    if (sp.surface.noshadow) return attenuated;
    const TraceRay shadow = ShadowRay(sp, dir, distance);
    ++tc.stats.shadow;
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
    embree_.OccludedCoherent(tc.shadowBatch.data(), static_cast<int>(tc.shadowBatch.size()),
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
    return embree_.Occluded(shadow, &last);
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
            IntersectPrim(occluder, shadow.ray, shadow.tMax, &hit)) {
            b *= transparency(hit);
            if (!Big(b, options_.shadingThreshold)) return Rgb(0.0);
        } else {
            *cache = -1;
        }
    }
    const int cachedOccluder = cache ? *cache : -1;
    int seen[16];
    int seenCount = 0;
    for (int guard = 0; guard < 256; ++guard) {
        Hit hit;
        if (!embree_.Intersect(shadow, &hit)) break;
        bool already = false;
        for (int i = 0; i < seenCount; ++i) already = already || seen[i] == hit.top;
        const PrimKind kind = scene_.prims[hit.top].kind;
        const bool flat = kind == PrimKind::Polygon || kind == PrimKind::Triangle;
        if (!already && !(hit.top == cachedOccluder && flat)) {
            if (seenCount < 16) seen[seenCount++] = hit.top;
            b *= transparency(hit);
            if (cache) *cache = hit.top;
            if (!Big(b, options_.shadingThreshold)) return Rgb(0.0);
        }
        shadow.tMin = hit.t + threshold_;
        if (shadow.tMin >= shadow.tMax) break;
    }
    return b;
}

namespace {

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

}  // namespace

// Distributed ambient light (d, D, T; sff.md §11): instead of the ambient term, rays into the
// hemisphere (cosine-distributed) and into the Phong lobe about the mirror direction, split in
// proportion to the mean diffuse and specular coefficients.
Rgb Tracer::DistributedAmbient(const Query& q, const SurfacePoint& sp, const Vec3& reflected,
                               const Vec3& facingNormal, const Rgb& ks, const Rgb& specularWeight,
                               Rng& rng, ThreadContext& tc) const {
    const SurfaceShading& s = sp.surface;
    const Rgb kd = s.diffuse * s.color;
    double diffuse = (s.diffuse.r + s.diffuse.g + s.diffuse.b) / 3.0;
    double specular = (ks.r + ks.g + ks.b) / 3.0;
    if (diffuse + specular <= kRoundoff) return Rgb(0.0);
    if (std::abs(diffuse + specular - 1.0) > kRoundoff) {
        const double sum = diffuse + specular;
        diffuse /= sum;
        specular /= sum;
    }
    AmbientCache& cache = tc.ambientCache;
    const bool cached = q.depth == 0 && options_.ambientCacheThreshold > kRoundoff;
    const double similar = 1.0 - options_.ambientCacheThreshold;
    const int repetitions =
        std::max(8, static_cast<int>(options_.ambientCacheThreshold * options_.width));
    if (cached && cache.repetitions <= repetitions &&
        glm::dot(facingNormal, cache.normal) > similar &&
        glm::dot(reflected, cache.reflected) > similar) {
        ++cache.repetitions;
        return cache.diffuse * diffuse * kd + cache.specular * specular * specularWeight;
    }
    auto gather = [&](int count, const Rgb& level, auto direction) {
        Rgb sum(0.0);
        for (int i = 0; i < count; ++i) {
            ++tc.stats.ambient;
            Query c;
            c.trace.ray = {sp.p, direction()};
            c.trace.tMin = threshold_;
            c.trace.source = sp.prim;
            c.trace.sourceSkipped = SkipsSource(sp.prim, q.inside);
            if (sp.geometricNormal != Vec3(0.0))
                c.trace.offsetNormal = glm::dot(c.trace.ray.dir, sp.geometricNormal) >= 0.0
                                           ? sp.geometricNormal
                                           : -sp.geometricNormal;
            c.depth = q.depth + 1;
            c.level = level;
            c.inside = q.inside;
            Rgb result;
            int prim;
            if (!Trace(c, rng, tc, &result, &prim)) result = scene_.background;
            sum += result;
        }
        return sum / static_cast<double>(count);
    };
    Rgb color(0.0);
    const int diffuseRays = static_cast<int>(std::lround(options_.ambientRays * diffuse));
    const int specularRays = SpecularRays(options_.ambientRays, specular, s.phong);
    Rgb diffuseLight(0.0), specularLight(0.0);
    if (Big(s.diffuse, kRoundoff) && Big(q.level * s.diffuse, kRoundoff) && diffuseRays > 0) {
        diffuseLight = gather(diffuseRays, q.level * s.diffuse, [&]() {
            const double cosine = std::sqrt(rng.Uniform());
            return AboutAxis(facingNormal, cosine, 2.0 * M_PI * rng.Uniform());
        });
        color += diffuseLight * diffuse * kd;
    }
    if (Big(ks, kRoundoff) && Big(q.level * ks, kRoundoff) && specularRays > 0 &&
        s.phong > kRoundoff) {
        specularLight = gather(specularRays, q.level * ks, [&]() {
            Vec3 dir;
            do {
                const double cosine = std::pow(std::sqrt(rng.Uniform()), s.phong + 1.0);
                dir = AboutAxis(reflected, cosine, 2.0 * M_PI * rng.Uniform());
            } while (glm::dot(dir, facingNormal) < kRoundoff);
            return dir;
        });
        color += specularLight * specular * specularWeight;
    }
    if (cached) {
        cache.repetitions = 0;
        cache.normal = facingNormal;
        cache.reflected = reflected;
        cache.diffuse = diffuseLight;
        cache.specular = specularLight;
    }
    return color;
}

void Tracer::StartRun(ThreadContext& tc) const {
    tc.ambientCache = AmbientCache{};
    const bool emulate = options_.rtraceCompatible && options_.shadows != ShadowMode::Opaque;
    tc.shadowCache.assign(emulate ? scene_.lights.size() * kShadowCacheLevels : 0, -1);
    tc.occluderCache.assign(scene_.lights.size() * kShadowCacheLevels, -1);
}

Rgb Tracer::LightBrightness(int l, const SurfacePoint& sp, const Vec3& toLight, double distance,
                            Rng& rng, ThreadContext& tc) const {
    const Light& light = scene_.lights[l];
    if (light.type != LightType::Extended && light.type != LightType::Planar)
        return PointBrightness(l, sp, toLight, distance, tc);
    const Vec3 lightVector = light.position - sp.p;
    std::vector<Vec3>& dirs = tc.lightDirections;
    Rgb sum(0.0);
    if (light.type == LightType::Extended) {
        const double diameter = 2.0 * light.radius;
        int samples = static_cast<int>(Attenuation(diameter) * diameter / pixelDistance_);
        if (samples <= 1) return PointBrightness(l, sp, toLight, distance, tc);
        samples = std::min(samples, light.samples - 1);
        if (samples < 1) return PointBrightness(l, sp, toLight, distance, tc);
        const Vec3 helper = std::abs(toLight.y) > 1.0 - kRoundoff ? Vec3(0, 0, 1) : Vec3(0, 1, 0);
        const Vec3 lu = glm::normalize(glm::cross(toLight, helper));
        const Vec3 lv = glm::cross(toLight, lu);
        const double step = 1.0 / samples;
        dirs.clear();
        for (int i = 0; i <= samples; ++i) {
            const double u = ((i + rng.Uniform() - 0.5) * step - 0.5) * diameter;
            for (int j = 0; j <= samples; ++j) {
                if ((i == 0 || i == samples) && (j == 0 || j == samples)) continue;
                const double v = ((j + rng.Uniform() - 0.5) * step - 0.5) * diameter;
                dirs.push_back(glm::normalize(lightVector + u * lu + v * lv));
            }
        }
        sum = SampledBrightness(l, sp, distance, tc) / ((samples + 1.0) * (samples + 1.0) - 4.0);
    } else {
        const double size = std::max(glm::length(light.vector1), glm::length(light.vector2));
        const int samples = static_cast<int>(Attenuation(size) * size / pixelDistance_);
        if (samples <= 1) return PointBrightness(l, sp, toLight, distance, tc);
        // The reference divides by zero for a single sample along the first edge.
        const int s1 = std::max(1, std::min(samples, light.samples1 - 1));
        const int s2 = std::min(samples, light.samples2 - 1);
        const double k1 = 1.0 / s1;
        dirs.clear();
        for (int i = 0; i <= s1; ++i) {
            const double u = i * k1 + (rng.Uniform() - 0.5) * k1 - 0.5;
            const Vec3 along = lightVector + u * light.vector1;
            if (s2 <= 0) {
                dirs.push_back(glm::normalize(along));
                continue;
            }
            const double k2 = 1.0 / s2;
            for (int j = 0; j <= s2; ++j) {
                const double v = j * k2 + (rng.Uniform() - 0.5) * k2 - 0.5;
                dirs.push_back(glm::normalize(along + v * light.vector2));
            }
        }
        sum = SampledBrightness(l, sp, distance, tc) /
              (s2 <= 0 ? (s1 + 1.0) : (s1 + 1.0) * (s2 + 1.0));
    }
    return Big(sum, kRoundoff) ? sum : Rgb(0.0);
}

}  // namespace sfft
