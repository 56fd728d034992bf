// The shading formulas of render/shading.h against values worked out independently from
// sff.md §11 (a Python transcription of its formulas, in double precision; each constant's
// formula is beside it).
#include "render/shading.h"

#include <gtest/gtest.h>

#include <cmath>

namespace sfft {
namespace {

constexpr double kTight = 1e-12;

void ExpectRgbNear(const Rgb& expected, const Rgb& actual, double tolerance = kTight) {
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(expected[c], actual[c], tolerance) << "channel " << c;
}

// x = acos(c) 2 / pi, the curves' argument for a cosine c.
double CurveArgument(double cosine) {
    return std::acos(cosine) * 2.0 / M_PI;
}

// The surface of the model tests: C (0.9 0.5 0.2), Kd (0.5 0.4 0.1), Ks (0.3 0.5 0.8),
// Kt (0.4 0.2 0.1), M 0.6, df (0.7 0.8 0.9), n 12.
SurfaceShading TestSurface() {
    SurfaceShading s;
    s.color = Rgb(0.9, 0.5, 0.2);
    s.diffuse = Rgb(0.5, 0.4, 0.1);
    s.specular = Rgb(0.3, 0.5, 0.8);
    s.transparent = Rgb(0.4, 0.2, 0.1);
    s.metalness = Rgb(0.6);
    s.diffuseFactor = Rgb(0.7, 0.8, 0.9);
    s.phong = 12.0;
    return s;
}

// The view cosine of the model tests; g_i = G(x(0.8)) = 0.99982054367136419.
constexpr double kViewCosine = 0.8;

TEST(StraussCurves, GeometricFollowsItsFormulaAndClampsAtZero) {
    // G(x) = [1/(1-1.01)^2 - 1/(x-1.01)^2] / [1/(1-1.01)^2 - 1/1.01^2]
    EXPECT_NEAR(1.0, StraussGeometric(0.0), kTight);
    EXPECT_NEAR(0.99971353401029772, StraussGeometric(0.5), kTight);
    EXPECT_NEAR(0.99183276616431704, StraussGeometric(0.9), kTight);
    EXPECT_EQ(0.0, StraussGeometric(1.0));  // 0 up to rounding, clamped
}

TEST(StraussCurves, FresnelFollowsItsFormulaAndClampsAtZero) {
    // F(x) = [1/(x-1.12)^2 - 1/1.12^2] / [1/(1-1.12)^2 - 1/1.12^2]
    EXPECT_EQ(0.0, StraussFresnel(0.0));
    EXPECT_NEAR(0.026283105635930355, StraussFresnel(0.5), kTight);
    EXPECT_NEAR(0.28936283657691314, StraussFresnel(0.9), kTight);
    EXPECT_NEAR(1.0, StraussFresnel(1.0), kTight);
}

TEST(StraussCurvesAt, TakesBothCurvesAtTheAngleOfTheCosine) {
    // cos 0.5: x = 2/3, F(2/3) = 0.059270007813372133, G(2/3) = 0.99924961972723858.
    const StraussCurves curves = StraussCurvesAt(0.5);
    EXPECT_NEAR(0.059270007813372133, curves.fresnel, kTight);
    EXPECT_NEAR(0.99924961972723858, curves.geometric, kTight);
    EXPECT_NEAR(StraussFresnel(CurveArgument(0.5)), curves.fresnel, kTight);
}

TEST(StraussCurvesAt, HorizonAndNormalAreTheLimits) {
    for (double cosine : {0.0, -0.3}) {  // c <= 0: f = 1, no boost
        EXPECT_EQ(1.0, StraussCurvesAt(cosine).fresnel);
        EXPECT_EQ(0.0, StraussCurvesAt(cosine).geometric);
    }
    EXPECT_EQ(0.0, StraussCurvesAt(1.0).fresnel);  // c >= 1: f = 0, no boost
    EXPECT_EQ(1.0, StraussCurvesAt(1.0).geometric);
}

TEST(StraussModel, HighlightFactorIsFresnelTimesBothGeometricTerms) {
    // k = F(x(0.6)) g_i G(x(0.6)) = 0.040285559566014248, F(x(0.6)) = 0.040311729371234353.
    const SurfaceShading s = TestSurface();
    const SurfaceTerms terms(s, s.specular);
    const StraussModel model(terms, kViewCosine);
    EXPECT_NEAR(0.99982054367136419, model.HighlightFactor({1.0, 1.0}), kTight);  // g_i
    EXPECT_NEAR(0.040285559566014248, model.HighlightFactor(StraussCurvesAt(0.6)), kTight);
}

TEST(StraussModel, SpecularWeightBoostsKsTowardsOneAndTintsMetal) {
    // S' = min(1, Ks + (Ks + 0.1) k) (1 + M (1 - f) (C - 1)), k and f at the light's cosine.
    const SurfaceShading s = TestSurface();
    const SurfaceTerms terms(s, s.specular);
    const StraussModel model(terms, kViewCosine);
    ExpectRgbNear(Rgb(0.29791195705929863, 0.37325901092687408, 0.45103490556375975),
                  model.SpecularWeight(StraussCurvesAt(0.6)));
    // Near the horizon (cos 0.05: k = 0.58471988927566765, f = 0.62018772938323441) the blue
    // channel's boost passes 1 and is clamped there.
    ExpectRgbNear(Rgb(0.5217213239074715, 0.75388501098518235, 0.81769011010395254),
                  model.SpecularWeight(StraussCurvesAt(0.05)));
}

TEST(StraussModel, ViewedFromBehindThereIsNoBoost) {
    // c < 0: g_i = 0, so k = 0 and S' = Ks (1 + M (1 - f) (C - 1)).
    const SurfaceShading s = TestSurface();
    const SurfaceTerms terms(s, s.specular);
    const StraussModel model(terms, -0.5);
    EXPECT_EQ(0.0, model.HighlightFactor(StraussCurvesAt(0.6)));
    ExpectRgbNear(Rgb(0.28272561112868222, 0.3560467594056852, 0.43147970407855407),
                  model.SpecularWeight(StraussCurvesAt(0.6)));
}

TEST(StraussModel, ForLightWeightsDiffuseByKdCdfAndTheHighlightBySPrime) {
    // colour += diffuse B (Kd C df) + specular B S', S' from the curves at the diffuse term.
    const SurfaceShading s = TestSurface();
    const SurfaceTerms terms(s, s.specular);
    const LightWeights w = StraussModel(terms, kViewCosine).ForLight(0.6, 0.25);
    ExpectRgbNear(Rgb(0.6), w.diffuse);
    ExpectRgbNear(Rgb(0.315, 0.16000000000000003, 0.018000000000000006), w.diffuseColor);
    EXPECT_EQ(0.25, w.specular);
    ExpectRgbNear(Rgb(0.29791195705929863, 0.37325901092687408, 0.45103490556375975),
                  w.specularColor);
}

TEST(StraussModel, ForLightWithoutHighlightHasNoSpecularColour) {
    const SurfaceShading s = TestSurface();
    const SurfaceTerms terms(s, s.specular);
    EXPECT_EQ(Rgb(0.0), StraussModel(terms, kViewCosine).ForLight(0.6, 0.0).specularColor);
}

TEST(StraussModel, ReflectionWeightTakesTheCurvesAtTheMirrorDirection) {
    const SurfaceShading s = TestSurface();
    const SurfaceTerms terms(s, s.specular);
    const StraussModel model(terms, kViewCosine);
    // Untextured, the curves at |c| = 0.8: S' with k = F g_i G at x(0.8).
    ShadingFrame f{};
    f.viewCosine = kViewCosine;
    f.turned = false;
    f.textured = false;
    ExpectRgbNear(Rgb(0.28880422478570639, 0.35988769429096518, 0.43082900168768135),
                  model.ReflectionWeight(f));
    // Textured, at N.R itself: here 0.35.
    f.textured = true;
    f.normal = Vec3(0.0, 1.0, 0.0);
    f.reflected = Vec3(std::sqrt(1.0 - 0.35 * 0.35), 0.35, 0.0);
    ExpectRgbNear(Rgb(0.32512500207062706, 0.41413447961232719, 0.51382615553591882),
                  model.ReflectionWeight(f));
    // Seen from behind with the normal left as it is (n1 outside), at c itself: c < 0 gives
    // f = 1 and no boost, so S' = min(1, Ks) = Ks.
    const StraussModel behind(terms, -0.3);
    f.textured = false;
    f.viewCosine = -0.3;
    ExpectRgbNear(s.specular, behind.ReflectionWeight(f));
}

TEST(StraussModel, TransmissionWeightFollowsItsFormula) {
    // D at 40 degrees to N = +y entering eta 1.5, T by Snell's law (sin t = sin 40 / 1.5):
    // D.T = 0.96759465869286099, -N.T = 0.90352988976777204, sp = (D.T)^12 = 0.6734751066,
    // k_T = 0.0091251520215007449, f_T = 0.00912761711429479, and
    // W = min(1, Kt (1 - sp min(1, Ks + (Ks + 0.1) k_T)) / (1 - Ks)) (1 + M (1 - f_T) (C - 1)).
    // The code divides by 1 + 1e-12 - Ks (the reference's guard against Ks = 1), hence 1e-11.
    const SurfaceShading s = TestSurface();
    const SurfaceTerms terms(s, s.specular);
    const double a = 40.0 * M_PI / 180.0;
    const Vec3 d(std::sin(a), -std::cos(a), 0.0);
    const Vec3 t(0.4285250731243595, -0.90352988976777204, 0.0);
    ExpectRgbNear(Rgb(0.4275456852013777, 0.1854034724237254, 0.11947736107896594),
                  StraussModel(terms, kViewCosine).TransmissionWeight(d, Vec3(0, 1, 0), t), 1e-11);
}

TEST(SurfaceTerms, HoldKdCKdCdfAndThePhongSpecularColour) {
    const SurfaceShading s = TestSurface();
    const SurfaceTerms terms(s, s.specular);
    ExpectRgbNear(Rgb(0.45, 0.2, 0.02), terms.kd);  // Kd C
    ExpectRgbNear(Rgb(0.315, 0.16000000000000003, 0.018000000000000006), terms.kdLit);
    // Ks' = Ks (C (1 - M) + M)
    ExpectRgbNear(Rgb(0.28799999999999998, 0.40000000000000002, 0.54399999999999993),
                  terms.phongSpecular);
}

TEST(PhongModel, ReflectsByKsPrimeAndTransmitsByKtC) {
    const SurfaceShading s = TestSurface();
    const SurfaceTerms terms(s, s.specular);
    const PhongModel model(terms);
    ExpectRgbNear(Rgb(0.28799999999999998, 0.40000000000000002, 0.54399999999999993),
                  model.ReflectionWeight());
    ExpectRgbNear(Rgb(0.36000000000000004, 0.10000000000000001, 0.020000000000000004),
                  model.TransmissionWeight());
}

TEST(PhongModel, ForLightCountsDfTwiceInTheDiffuseTerm) {
    // colour += (N.L I df) B (Kd C df) + (R.L)^n I B Ks'
    const SurfaceShading s = TestSurface();
    const SurfaceTerms terms(s, s.specular);
    const LightWeights w = PhongModel(terms).ForLight(0.5, 0.25);
    ExpectRgbNear(Rgb(0.35, 0.4, 0.45), w.diffuse);  // 0.5 df
    ExpectRgbNear(Rgb(0.315, 0.16000000000000003, 0.018000000000000006), w.diffuseColor);
    EXPECT_EQ(0.25, w.specular);
    ExpectRgbNear(Rgb(0.28799999999999998, 0.40000000000000002, 0.54399999999999993),
                  w.specularColor);
}

TEST(LightWeights, AddToSkipsDarkChannelsAndTermsAtZero) {
    const LightWeights w{Rgb(0.5, 0.5, 1e-13), Rgb(0.2, 0.4, 0.8), 0.25, Rgb(0.1, 0.3, 0.5)};
    Rgb color(1.0);
    w.AddTo(Rgb(2.0, 1e-13, 4.0), &color);
    // red: 1 + 0.5 2 0.2 + 0.25 2 0.1; green: no light; blue: only the specular 0.25 4 0.5
    // (green and blue exact: a term let through at 1e-13 would show).
    EXPECT_NEAR(1.25, color.r, kTight);
    EXPECT_EQ(1.0, color.g);
    EXPECT_EQ(1.5, color.b);
    const LightWeights unlit{Rgb(0.5), Rgb(1.0), 1e-13, Rgb(1.0)};
    color = Rgb(0.0);
    unlit.AddTo(Rgb(1.0), &color);
    EXPECT_EQ(Rgb(0.5), color);  // the specular term at 1e-13 adds nothing
}

TEST(SurfaceModel, AsksTheModelItsTagNames) {
    const SurfaceShading s = TestSurface();
    const SurfaceTerms terms(s, s.specular);
    const SurfaceModel phong(ShadingModel::Phong, terms, kViewCosine);
    const SurfaceModel strauss(ShadingModel::Strauss, terms, kViewCosine);
    EXPECT_EQ(PhongModel(terms).ForLight(0.6, 0.25).specularColor,
              phong.ForLight(0.6, 0.25).specularColor);
    EXPECT_EQ(StraussModel(terms, kViewCosine).ForLight(0.6, 0.25).specularColor,
              strauss.ForLight(0.6, 0.25).specularColor);
    EXPECT_NE(phong.ForLight(0.6, 0.25).specularColor, strauss.ForLight(0.6, 0.25).specularColor);
}

TEST(Refract, EnteringBendsTowardsTheNormalBySnellsLaw) {
    // sin t = sin 40 / 1.5: T = (0.4285250731243595, -0.90352988976777204, 0).
    const double a = 40.0 * M_PI / 180.0;
    Vec3 t(0.0);
    ASSERT_TRUE(Refract(Vec3(std::sin(a), -std::cos(a), 0.0), Vec3(0, 1, 0), false, 1.5, &t));
    EXPECT_NEAR(0.4285250731243595, t.x, kTight);
    EXPECT_NEAR(-0.90352988976777204, t.y, kTight);
    EXPECT_NEAR(0.0, t.z, kTight);
}

TEST(Refract, LeavingBendsAwayFromTheNormal) {
    // Inside, eta 1.5 at 30 degrees: sin t = 1.5 sin 30 = 0.75.
    const double a = 30.0 * M_PI / 180.0;
    Vec3 t(0.0);
    ASSERT_TRUE(Refract(Vec3(std::sin(a), -std::cos(a), 0.0), Vec3(0, 1, 0), true, 1.5, &t));
    EXPECT_NEAR(0.74999999999999989, t.x, kTight);
    EXPECT_NEAR(-0.66143782776614768, t.y, kTight);
}

TEST(Refract, PastTheCriticalAngleReflectsTotally) {
    // Inside eta 1.5 the critical angle is asin(1/1.5) = 41.81 degrees.
    const Vec3 n(0, 1, 0);
    for (double degrees : {42.0, 60.0}) {
        const double a = degrees * M_PI / 180.0;
        Vec3 t(7.0);
        EXPECT_FALSE(Refract(Vec3(std::sin(a), -std::cos(a), 0.0), n, true, 1.5, &t)) << degrees;
        EXPECT_EQ(Vec3(7.0), t);  // left as it was
    }
    const double a = 41.0 * M_PI / 180.0;
    Vec3 t(0.0);
    EXPECT_TRUE(Refract(Vec3(std::sin(a), -std::cos(a), 0.0), n, true, 1.5, &t));
}

TEST(Refract, ARayAlongTheSurfaceHasNoRefractedRay) {
    Vec3 t(0.0);
    EXPECT_FALSE(Refract(Vec3(1, 0, 0), Vec3(0, 1, 0), false, 1.5, &t));
}

}  // namespace
}  // namespace sfft
