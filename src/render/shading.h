// The reference's shading formulas (sff.md §11) as values the integrator asks for: Strauss's
// curves, the Phong and Strauss models' weights of reflected, refracted and direct light, and
// Snell's law with total internal reflection. Nothing here traces a ray; the Tracer gathers the
// light these weights multiply.
#pragma once

#include <algorithm>
#include <cmath>
#include <optional>

#include "render/options.h"
#include "scene/scene.h"
#include "util/roundoff.h"

namespace sfft {

// Strauss's boost of Ks at a highlight: Ks + (Ks + 0.1) k.
constexpr double kSpecularPeak = 0.1;

// Whether some channel of c is above v.
inline bool AnyAbove(const Rgb& c, double v) {
    return c.r > v || c.g > v || c.b > v;
}

// Strauss's geometric attenuation G and Fresnel curve F of x = 2 theta / pi, clamped at 0.
double StraussGeometric(double x);
double StraussFresnel(double x);

// Both curves at the angle whose cosine is given (the reference's "calculate_factor" takes
// them from one acos): F = 1, G = 0 at and past the horizon, F = 0, G = 1 along the normal.
struct StraussCurves {
    double fresnel;
    double geometric;
};
StraussCurves StraussCurvesAt(double cosine);

// Snell's law for the unit direction d meeting a surface whose unit normal n faces it, with
// relative index 1/eta entering and eta leaving (`inside`). False where there is no refracted
// ray: total internal reflection, and a ray along the surface, which the reference treats alike.
bool Refract(const Vec3& d, const Vec3& n, bool inside, double eta, Vec3* t);

// The directions at a shading point, textures applied.
struct ShadingFrame {
    Vec3 incoming;      // D: the ray's unit direction
    Vec3 normal;        // N: faced to the ray (unless n1 keeps it), then as textures perturb it
    Vec3 facingNormal;  // N faced to the ray, before textures
    Vec3 reflected;     // R: D's mirror direction about N
    // c = -D.N with N as the primitive defines it; under z1, where a texture perturbs N, with
    // that N faced to the ray, also where the guard then drops the perturbation.
    double viewCosine;
    bool turned;    // N was turned to face the ray
    bool textured;  // textures ran (they may have perturbed N)
    bool guarded;   // z1: the perturbed N may not turn a light to the other side
};

// What both models read of the surface at a shading point.
struct SurfaceTerms {
    // `ks` is the raw Ks, or Ks + Kt where the surface reflects totally what it would transmit.
    SurfaceTerms(const SurfaceShading& surface, const Rgb& specular)
        : s(surface),
          ks(specular),
          kd(s.diffuse * s.color),
          kdLit(kd * s.diffuseFactor),
          phongSpecular(ks * (s.color * (Rgb(1.0) - s.metalness) + s.metalness)) {}

    const SurfaceShading& s;
    Rgb ks;
    Rgb kd;             // Kd C: the weight of ambient light
    Rgb kdLit;          // Kd C df: the colour of direct diffuse light
    Rgb phongSpecular;  // Ks' = Ks (C (1 - M) + M)
};

// What one light adds at a point, where its brightness B after shadows is above kRoundoff in
// channel c: diffuse[c] B[c] diffuseColor[c] and specular B[c] specularColor[c], each where its
// first factor is above kRoundoff.
struct LightWeights {
    Rgb diffuse;
    Rgb diffuseColor;
    double specular;
    Rgb specularColor;

    void AddTo(const Rgb& brightness, Rgb* color) const {
        for (int c = 0; c < 3; ++c) {
            if (brightness[c] <= kRoundoff) continue;
            if (diffuse[c] > kRoundoff) (*color)[c] += diffuse[c] * brightness[c] * diffuseColor[c];
            if (specular > kRoundoff) (*color)[c] += specular * brightness[c] * specularColor[c];
        }
    }
};

// The Phong model (m0): reflection weighted by Ks', refraction by Kt C; a light adds
// (N.L I df) B (Kd C df) + (R.L)^n I B Ks', df counted twice as the reference does.
class PhongModel {
  public:
    explicit PhongModel(const SurfaceTerms& terms) : t_(terms) {}

    Rgb ReflectionWeight() const { return t_.phongSpecular; }
    Rgb TransmissionWeight() const { return t_.s.transparent * t_.s.color; }
    // diffuse = N.L I, specular = (R.L)^n I.
    LightWeights ForLight(double diffuse, double specular) const {
        return {diffuse * t_.s.diffuseFactor, t_.kdLit, specular, t_.phongSpecular};
    }

  private:
    const SurfaceTerms& t_;
};

// The Strauss model (m1, the default): Ks boosted towards 1 by Strauss's Fresnel and geometric
// curves, at the view angle and at the other direction's, and tinted by C as far as the surface
// is metallic and the Fresnel curve lets it.
class StraussModel {
  public:
    // viewCosine: the frame's c, whose curves give g_i (when the surface has Ks or Kt at all).
    StraussModel(const SurfaceTerms& terms, double viewCosine);

    // k = F g_i G from a direction's curves (0 where g_i is).
    double HighlightFactor(const StraussCurves& curves) const {
        return geometricIncidence_ < kRoundoff
                   ? 0.0
                   : curves.fresnel * geometricIncidence_ * curves.geometric;
    }
    // min(1, Ks + (Ks + 0.1) k) (1 + M (1 - F) (C - 1)) for a direction with these curves.
    Rgb SpecularWeight(const StraussCurves& curves) const;
    // SpecularWeight at the mirror direction.
    Rgb ReflectionWeight(const ShadingFrame& f) const;
    // min(1, Kt (1 - (D.T)^n S_T) / (1 - Ks)) (1 + M (1 - F_T) (C - 1)) for the refracted
    // direction t, with S_T = min(1, Ks + (Ks + 0.1) k_T) from the curves at -N.T.
    Rgb TransmissionWeight(const Vec3& d, const Vec3& n, const Vec3& t) const;
    // diffuse = N.L I, specular = (R.L)^n I; the highlight's curves are taken at N.L I.
    LightWeights ForLight(double diffuse, double specular) const {
        return {Rgb(diffuse), t_.kdLit, specular,
                specular > kRoundoff ? SpecularWeight(StraussCurvesAt(diffuse)) : Rgb(0.0)};
    }

  private:
    const SurfaceTerms& t_;
    StraussCurves viewCurves_{1.0, 0.0};  // at |c|
    double geometricIncidence_ = 0.0;     // g_i: G at the view angle, 0 where c is not positive
};

// The render's model at one shading point: a tag and the chosen model, so that shading
// branches (the same way for a whole render) where a virtual call would go through a table.
class SurfaceModel {
  public:
    SurfaceModel(ShadingModel kind, const SurfaceTerms& terms, double viewCosine) : phong_(terms) {
        if (kind == ShadingModel::Strauss) strauss_.emplace(terms, viewCosine);
    }

    Rgb ReflectionWeight(const ShadingFrame& f) const {
        return strauss_ ? strauss_->ReflectionWeight(f) : phong_.ReflectionWeight();
    }
    Rgb TransmissionWeight(const ShadingFrame& f, const Vec3& refracted) const {
        return strauss_ ? strauss_->TransmissionWeight(f.incoming, f.normal, refracted)
                        : phong_.TransmissionWeight();
    }
    LightWeights ForLight(double diffuse, double specular) const {
        return strauss_ ? strauss_->ForLight(diffuse, specular)
                        : phong_.ForLight(diffuse, specular);
    }

  private:
    PhongModel phong_;
    std::optional<StraussModel> strauss_;
};

// Definitions. All inline: the integrator asks for these per hit and per light, and they cost
// it less folded into its own code than as calls.

inline double StraussGeometric(double x) {
    constexpr double kg = 1.01;
    const double t0 = 1.0 / ((1.0 - kg) * (1.0 - kg));
    const double t = (t0 - 1.0 / ((x - kg) * (x - kg))) / (t0 - 1.0 / (kg * kg));
    return t < kRoundoff ? 0.0 : t;
}

inline double StraussFresnel(double x) {
    constexpr double kf = 1.12;
    const double t0 = 1.0 / (kf * kf);
    const double t = (1.0 / ((x - kf) * (x - kf)) - t0) / (1.0 / ((1.0 - kf) * (1.0 - kf)) - t0);
    return t < kRoundoff ? 0.0 : t;
}

inline StraussCurves StraussCurvesAt(double cosine) {
    if (cosine < kRoundoff) return {1.0, 0.0};
    if (cosine > 1.0 - kRoundoff) return {0.0, 1.0};
    const double x = std::acos(std::min(1.0, cosine)) / M_PI * 2.0;
    return {StraussFresnel(x), StraussGeometric(x)};
}

inline bool Refract(const Vec3& d, const Vec3& n, bool inside, double eta, Vec3* t) {
    const double k0 = -glm::dot(d, n);
    if (std::abs(k0) < kRoundoff) return false;
    const double ratio = inside ? eta : 1.0 / eta;
    const double k1 = 1.0 - ratio * ratio * (1.0 - k0 * k0);
    if (k1 < kRoundoff) return false;
    *t = ratio * d + (ratio * k0 - std::sqrt(k1)) * n;
    return true;
}

inline StraussModel::StraussModel(const SurfaceTerms& terms, double viewCosine) : t_(terms) {
    if (!AnyAbove(t_.ks, kRoundoff) && !AnyAbove(t_.s.transparent, kRoundoff)) return;  // unused
    viewCurves_ = StraussCurvesAt(std::abs(viewCosine));
    geometricIncidence_ = viewCosine < kRoundoff ? 0.0 : viewCurves_.geometric;
}

inline Rgb StraussModel::SpecularWeight(const StraussCurves& curves) const {
    const SurfaceShading& s = t_.s;
    const Rgb& ks = t_.ks;
    const double k = HighlightFactor(curves);
    Rgb w;
    for (int c = 0; c < 3; ++c)
        w[c] = std::min(1.0, ks[c] + (ks[c] + kSpecularPeak) * k) *
               (1.0 + s.metalness[c] * (1.0 - curves.fresnel) * (s.color[c] - 1.0));
    return w;
}

inline Rgb StraussModel::ReflectionWeight(const ShadingFrame& f) const {
    // Untextured, N.R is |c| with the normal turned to the ray, c without.
    const StraussCurves curves = f.textured ? StraussCurvesAt(glm::dot(f.normal, f.reflected))
                                 : f.turned || f.viewCosine >= 0.0 ? viewCurves_
                                                                   : StraussCurvesAt(f.viewCosine);
    return SpecularWeight(curves);
}

inline Rgb StraussModel::TransmissionWeight(const Vec3& d, const Vec3& n, const Vec3& t) const {
    const SurfaceShading& s = t_.s;
    const Rgb& ks = t_.ks;
    const StraussCurves curves = StraussCurvesAt(-glm::dot(n, t));
    const double kf = HighlightFactor(curves);
    double highlight = glm::dot(d, t);
    highlight = highlight > kRoundoff ? std::pow(highlight, s.phong) : 0.0;
    Rgb w;
    for (int c = 0; c < 3; ++c) {
        const double peak = std::min(1.0, ks[c] + (ks[c] + kSpecularPeak) * kf);
        w[c] =
            std::min(1.0, s.transparent[c] * (1.0 - highlight * peak) / (1.0 + kRoundoff - ks[c])) *
            (1.0 + s.metalness[c] * (1.0 - curves.fresnel) * (s.color[c] - 1.0));
    }
    return w;
}

}  // namespace sfft
