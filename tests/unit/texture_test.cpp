#include "texture/texture.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <thread>

#include "image/image_io.h"
#include "texture/noise.h"

namespace sfft {
namespace {

// Expected values below restate sff.md §13 with the noise functions, which noise_test checks
// against the reference; they do not call the texture code.

const NoiseTables& N() {
    static const NoiseTables tables;
    return tables;
}

Surface Base() {
    Surface s;
    s.color = Rgb(0.4, 0.5, 0.3);
    s.diffuse = Rgb(0.6, 0.5, 0.4);
    s.specular = Rgb(0.1, 0.2, 0.3);
    s.phong = 10.0;
    return s;
}

Surface Other() {
    Surface s;
    s.type = 2;
    s.color = Rgb(0.9, 0.1, 0.2);
    s.diffuse = Rgb(0.7);
    s.specular = Rgb(0.25);
    s.transparent = Rgb(0.5);
    s.phong = 50.0;
    s.emitter = true;
    return s;
}

Texture Tex(TextureType type, std::vector<double> params = {}) {
    Texture t;
    t.type = type;
    t.params = std::move(params);
    t.surface = 1;
    t.loc = {"scene.sff", 42};
    return t;
}

Mat4 Translate(const Vec3& d) {
    Mat4 m = Mat4::Identity();
    for (int i = 0; i < 3; ++i) m.m[i][3] = d[i];
    return m;
}

Mat4 Scale(double k) {
    Mat4 m = Mat4::Identity();
    for (int i = 0; i < 3; ++i) m.m[i][i] = k;
    return m;
}

Scene SceneOf(std::vector<Texture> textures) {
    Scene scene;
    scene.surfaces = {Base(), Other()};
    scene.textures = std::move(textures);
    return scene;
}

struct Shaded {
    Vec3 p, n;
    Surface s;
};

// Applies the chain (all textures of the scene by default) at p with normal n.
Shaded ApplyChain(const TextureSet& set, const std::vector<int>& chain, const Vec3& p,
                  const Vec3& n = Vec3(0, 0, 1)) {
    Shaded out{p, n, Base()};
    set.Apply(chain, &out.p, &out.n, &out.s);
    return out;
}

Shaded ApplyOne(const Texture& t, const Vec3& p, const Vec3& n = Vec3(0, 0, 1)) {
    return ApplyChain(TextureSet(SceneOf({t})), {0}, p, n);
}

// The colour "×2f", clamped.
Rgb Scaled(const Rgb& c, const Rgb& f) {
    return glm::clamp(c * 2.0 * f, 0.0, 1.0);
}

void ExpectNear(const Vec3& got, const Vec3& want, double tol = 1e-12) {
    EXPECT_NEAR(got.x, want.x, tol);
    EXPECT_NEAR(got.y, want.y, tol);
    EXPECT_NEAR(got.z, want.z, tol);
}

void ExpectSameSurface(const Surface& got, const Surface& want) {
    EXPECT_EQ(got.type, want.type);
    EXPECT_EQ(got.color, want.color);
    EXPECT_EQ(got.diffuse, want.diffuse);
    EXPECT_EQ(got.specular, want.specular);
    EXPECT_EQ(got.transparent, want.transparent);
    EXPECT_EQ(got.phong, want.phong);
    EXPECT_EQ(got.emitter, want.emitter);
}

const Vec3 kPoints[] = {{0.3, 0.7, 0.1}, {-2.25, 1.5, 3.75}, {12.1, -7.3, 0.45}};

TEST(Texture, NoTexturesNoWork) {
    const TextureSet set(Scene{});
    const Shaded r = ApplyChain(set, {}, Vec3(1, 2, 3));
    EXPECT_EQ(r.p, Vec3(1, 2, 3));
    EXPECT_EQ(r.n, Vec3(0, 0, 1));
    ExpectSameSurface(r.s, Base());
    EXPECT_FALSE(set.ModifiesNormal({}));
}

TEST(Texture, NullChangesNothing) {
    Texture t = Tex(TextureType::Null);
    t.matrix = Scale(3.0);
    const Shaded r = ApplyOne(t, kPoints[1]);
    EXPECT_EQ(r.p, kPoints[1]);
    EXPECT_EQ(r.n, Vec3(0, 0, 1));
    ExpectSameSurface(r.s, Base());
}

TEST(Texture, CheckerReplacesWholeSurfaceOnOddCells) {
    const TextureSet set(SceneOf({Tex(TextureType::Checker)}));
    // Cell index int(x) for x > 0, int(1 - x) otherwise.
    struct Case {
        Vec3 p;
        bool odd;
    };
    for (const Case& c :
         {Case{{0.5, 0.5, 0.5}, false}, Case{{1.5, 0.5, 0.5}, true}, Case{{-0.5, 0.5, 0.5}, true},
          Case{{-1.5, 0.5, 0.5}, false}, Case{{0.0, 0.0, 0.0}, true},
          Case{{2.5, -0.25, 7.9}, false}, Case{{-3.2, -4.1, 0.2}, true}}) {
        const Shaded r = ApplyChain(set, {0}, c.p);
        ExpectSameSurface(r.s, c.odd ? Other() : Base());
    }
}

TEST(Texture, TransformsCompoundAlongTheChain) {
    // world = A(texture) for the first, B for the second: the checker sees B^-1 A^-1 p.
    const Mat4 a = Translate(Vec3(0.5, 0.0, 0.0)), b = Scale(2.0);
    Texture null = Tex(TextureType::Null), checker = Tex(TextureType::Checker);
    null.matrix = a;
    checker.matrix = b;
    Texture composed = Tex(TextureType::Checker);
    composed.matrix = a * b;
    const TextureSet set(SceneOf({null, checker, composed}));
    // p.x = 2.2: (2.2 - 0.5) / 2 = 0.85 is an even cell; 2.2 / 2 alone would be odd.
    ExpectSameSurface(ApplyChain(set, {0, 1}, Vec3(2.2, 0.25, 0.25)).s, Base());
    ExpectSameSurface(ApplyChain(set, {1}, Vec3(2.2, 0.25, 0.25)).s, Other());
    for (double x = -3.0; x < 3.0; x += 0.173)
        for (double y = -2.0; y < 2.0; y += 0.31) {
            const Vec3 p(x, y, 0.37);
            EXPECT_EQ(ApplyChain(set, {0, 1}, p).s.color, ApplyChain(set, {2}, p).s.color)
                << x << " " << y;
        }
}

TEST(Texture, MovedSceneGivesTheSameTexturePoint) {
    // Cells of 0.7, not dyadic, moved with the scene by whole offsets: the point and the
    // matrix's translation move alike, so the texture point must not change. x = 0 lies on a
    // cell boundary, which the rounding of 1/0.7 * 9000 would put on either side of it.
    const Vec3 points[] = {{0.0, 0.375, -0.25}, {-1.75, 2.5, 0.3125}, {3.0, -0.5, 1.125}};
    for (const double offset : {9000.0, -9000.0, 90000.0, -90000.0, 0x1p17 - 2.0}) {
        const Vec3 d(offset);
        Texture checker = Tex(TextureType::Checker), moved = checker;
        checker.matrix = Scale(0.7);
        moved.matrix = Translate(d) * Scale(0.7);
        Texture gradient = Tex(TextureType::Gradient, {0.0, 1.0, 1.0, 1.0}),
                movedGradient = gradient;
        gradient.matrix = checker.matrix;
        movedGradient.matrix = moved.matrix;
        for (const Vec3& p : points) {
            ExpectSameSurface(ApplyOne(moved, p + d).s, ApplyOne(checker, p).s);
            EXPECT_EQ(ApplyOne(movedGradient, p + d).s.color, ApplyOne(gradient, p).s.color)
                << offset << " " << p.x;
        }
    }
}

// Gradient along X with no map shows the texture-space x: colour ×2 frac(x).
TEST(Texture, ProjectiveMatrixAsTheReferenceNormalisesIt) {
    Texture t = Tex(TextureType::Gradient, {0.0, 1.0, 0.0, 0.0});
    t.matrix = Mat4::Identity();
    t.matrix->m[3][0] = 1.0;
    t.matrix->m[3][3] = 2.0;
    // The inverse has last row (-1/2, 0, 0, 1/2). The reference divides the other rows by 1/2
    // but keeps the divisor's constant 1/2, so x' = 2x / (-x + 1/2), not x / (-x/2 + 1/2).
    const double x = 0.2, mapped = 2.0 * x / (-x + 0.5);
    const Shaded r = ApplyOne(t, Vec3(x, 0.0, 0.0));
    EXPECT_NEAR(r.s.color.r, 0.4 * 2.0 * (mapped - std::floor(mapped)), 1e-12);

    // A uniform w (diag(1, 1, 1, 2)) is an affine scale: texture = 2 world.
    t.matrix = Mat4::Identity();
    t.matrix->m[3][3] = 2.0;
    EXPECT_NEAR(ApplyOne(t, Vec3(0.15, 0.0, 0.0)).s.color.r, 0.4 * 2.0 * 0.3, 1e-12);
}

TEST(Texture, Blotch) {
    for (const Vec3& p : kPoints) {
        const double t = N().Noise(p);
        const double k = (t - 0.2) / 0.8;
        const Shaded r = ApplyOne(Tex(TextureType::Blotch, {0.2}), p);
        if (t > 0.2)
            ExpectNear(r.s.color, Base().color * (1.0 - k) + Other().color * k);
        else
            EXPECT_EQ(r.s.color, Base().color);
        EXPECT_EQ(ApplyOne(Tex(TextureType::Blotch, {1.0}), p).s.color, Base().color);
    }
}

TEST(Texture, BumpAndDents) {
    const Vec3 n(0, 0, 1);
    for (const Vec3& p : kPoints) {
        ExpectNear(ApplyOne(Tex(TextureType::Bump, {0.7}), p).n,
                   glm::normalize(n + 0.7 * N().Noise3(p)));
        ExpectNear(ApplyOne(Tex(TextureType::Dents, {1.5}), p).n,
                   glm::normalize(n + 1.5 * N().Noise(p) * N().Noise3(p)));
    }
}

TEST(Texture, MarbleSpottedGranite) {
    for (const Vec3& p : kPoints) {
        ExpectNear(ApplyOne(Tex(TextureType::Marble), p).s.color,
                   Scaled(Base().color, Rgb(N().Marble(p))));
        ExpectNear(ApplyOne(Tex(TextureType::Spotted), p).s.color,
                   Scaled(Base().color, Rgb(N().Noise(p))));
        double granite = 0.0;
        for (int i = 1; i <= 6; ++i)
            granite += N().Noise(4.0 * std::pow(2.0, i) * p) / std::pow(2.0, i);
        ExpectNear(ApplyOne(Tex(TextureType::Granite), p).s.color,
                   Scaled(Base().color, Rgb(granite)));
    }
}

ColorMap Ramp() {
    ColorMap map;
    for (int i = 0; i < 256; ++i) map.entries.emplace_back(i / 255.0, (255 - i) / 255.0, 0.5);
    return map;
}

TEST(Texture, ColourMapWeightsAreSwapped) {
    Texture t = Tex(TextureType::Gradient, {0.0, 1.0, 0.0, 0.0});
    t.colorMap = Ramp();
    const auto& m = t.colorMap->entries;
    // t = 10.25/256: entry 10 gets weight 0.25 and entry 11 weight 0.75.
    EXPECT_EQ(ApplyOne(t, Vec3(10.25 / 256.0, 0, 0)).s.color,
              Scaled(Base().color, 0.25 * m[10] + 0.75 * m[11]));
    // In the last cell entry 255 pairs with entry 0.
    ExpectNear(ApplyOne(t, Vec3(255.5 / 256.0, 0, 0)).s.color,
               Scaled(Base().color, 0.5 * m[255] + 0.5 * m[0]));
    // t >= 1 takes entry 255: fbm with offset 1 below its threshold.
    Texture fbm = Tex(TextureType::Fbm, {1.0, 1.0, 0.5, 2.0, 1.0, 1.0});
    fbm.colorMap = Ramp();
    const Vec3 p = kPoints[0];
    ASSERT_LT(N().Noise(p), 1.0);
    EXPECT_EQ(ApplyOne(fbm, p).s.color, Scaled(Base().color, m[255]));
}

TEST(Texture, Fbm) {
    const double w = std::pow(2.5, -0.5 - 0.2);
    for (const Vec3& p : kPoints) {
        const double v = N().Fbm(p, w, 2.5, 5);
        // Threshold 0: offset + scale v.
        ExpectNear(ApplyOne(Tex(TextureType::Fbm, {0.1, 0.3, 0.2, 2.5, 0.0, 5.0}), p).s.color,
                   Scaled(Base().color, Rgb(0.1 + 0.3 * v)));
        // Below the threshold: the offset alone.
        ExpectNear(ApplyOne(Tex(TextureType::Fbm, {0.35, 0.3, 0.2, 2.5, v + 1e-9, 5.0}), p).s.color,
                   Scaled(Base().color, Rgb(0.35)));
        // 4.6 octaves round to 5.
        ExpectNear(ApplyOne(Tex(TextureType::FbmBump, {0.1, 0.4, 0.2, 2.5, 4.6}), p).n,
                   glm::normalize(Vec3(0, 0, 1) + 0.4 * (N().Fbm3(p, w, 2.5, 5) + 0.1)));
    }
}

Rgb Wood(const Rgb& c, const Vec3& p) {
    const double chaos = N().Chaos(p, 7);
    const double ring = std::abs(std::sin(std::sin(8 * chaos + 7 * p.x + 3 * p.y)));
    const double grain = std::abs(std::sin(40 * chaos + 50 * p.z));
    const double brown = std::pow((ring + 1) / 2, 0.6) * (0.7 * grain + 0.3);
    const double green = std::pow((ring + 1) / 2, 0.6) * (0.2 * grain + 0.8);
    const double g = std::pow(ring, 0.3);
    return Rgb(g * ((c.r + c.b) / 2 * brown + c.g * green),
               g * std::max(brown, green) * (0.15 * grain + 0.85),
               g * ((c.r + c.b) / 4 * brown + c.g * green));
}

TEST(Texture, Wood) {
    for (const Vec3& p : kPoints) {
        ExpectNear(ApplyOne(Tex(TextureType::Wood, {-1.0}), p).s.color,
                   Scaled(Base().color, Wood(Rgb(0.5, 0.5, 0.35), p)));
        ExpectNear(ApplyOne(Tex(TextureType::Wood, {0.9, 0.2, 0.1}), p).s.color,
                   Scaled(Base().color, Wood(Rgb(0.9, 0.2, 0.1), p)));
    }
}

TEST(Texture, RoundTiltsTheNormalAndMovesThePoint) {
    const Vec3 p = kPoints[1];
    // n = Z: the tangent frame is u = Z × Y = -X, v = u × Z = Y. Scale s acts as 1 - s.
    const double k1 = 2.0 * N().Noise(p) - 1.0;
    const Vec3 moved = p + k1;
    const double k2 = (2.0 * N().Noise(moved) - 1.0) * std::sqrt(1.0 - k1 * k1) * 0.75;
    const Vec3 want =
        glm::normalize(Vec3(0, 0, 1) + 0.75 * k1 * Vec3(-1, 0, 0) + k2 * Vec3(0, 1, 0));
    ExpectNear(ApplyOne(Tex(TextureType::Round, {0.25}), p).n, want);
    EXPECT_EQ(ApplyOne(Tex(TextureType::Round, {1.0}), p).n, Vec3(0, 0, 1));
    // The next texture of the chain sees the moved point; the shading point stays.
    const TextureSet set(SceneOf({Tex(TextureType::Round, {0.25}), Tex(TextureType::Spotted)}));
    const Shaded r = ApplyChain(set, {0, 1}, p);
    EXPECT_EQ(r.p, p);
    ExpectNear(r.s.color, Scaled(Base().color, Rgb(N().Noise(moved))));
}

TEST(Texture, BozoBandsAndTurbulence) {
    int bands[4] = {0, 0, 0, 0};
    for (double x = 0.0; x < 6.0; x += 0.37) {
        const Vec3 p(x, 0.3 * x, 1.1);
        const double t = N().Noise(p);
        const int band = t < 0.4 ? 0 : t < 0.6 ? 1 : t < 0.8 ? 2 : 3;
        ++bands[band];
        const Rgb factors[4] = {Rgb(1.0), Rgb(0.5, 1.0, 0.5), Rgb(0.5, 0.5, 1.0),
                                Rgb(1.0, 0.5, 0.5)};
        EXPECT_EQ(ApplyOne(Tex(TextureType::Bozo, {0.0}), p).s.color,
                  Scaled(Base().color, factors[band]));
    }
    EXPECT_GT(bands[0] * bands[1] * bands[2], 0) << "the sample points miss a band";
    // With turbulence the noise is read at p + turbulence · turbulence3(p).
    Texture spot = Tex(TextureType::Bozo, {0.8});
    spot.colorMap = Ramp();
    for (const Vec3& p : kPoints) {
        Texture plain = spot;
        plain.params = {0.0};
        EXPECT_EQ(ApplyOne(spot, p).s.color, ApplyOne(plain, p + 0.8 * N().Turbulence3(p)).s.color);
    }
}

// Σ over the sources of (p - s) sin(2π frac(|p - s| f m + phase)) (scale/10) m / |p - s|.
Vec3 WaveNormal(const Vec3& p, double f, double phase, double scale, bool own) {
    Vec3 n(0, 0, 1);
    for (int i = 0; i < NoiseTables::kWaves; ++i) {
        const double m = own ? N().WaveFrequencies()[i] : 1.0;
        const Vec3 d = p - N().WaveSources()[i];
        const double l = glm::length(d);
        const double x = l * f * m + phase;
        const double s = std::sin(2 * M_PI * std::floor((x - std::floor(x)) * 1000) / 1000);
        n += d * s * scale / 10.0 * m / l;
    }
    return glm::normalize(n);
}

TEST(Texture, RipplesAndWaves) {
    for (const Vec3& p : kPoints) {
        ExpectNear(ApplyOne(Tex(TextureType::Ripples, {3.0, 0.1, 0.5}), p).n,
                   WaveNormal(p, 3.0, 0.1, 0.5, false), 1e-9);
        ExpectNear(ApplyOne(Tex(TextureType::Waves, {3.0, 0.1, 0.5}), p).n,
                   WaveNormal(p, 3.0, 0.1, 0.5, true), 1e-9);
    }
}

TEST(Texture, Agate) {
    for (const Vec3& p : kPoints) {
        const double x = 1.3 * N().Turbulence(p) + 1.1 * p.z;
        const double a = std::abs(x);
        const double wave = std::sin(2 * M_PI * std::floor((a - std::floor(a)) * 1000) / 1000);
        const double t = std::pow((wave + 1) / 2, 0.77), hue = 1 - t;
        const Rgb f = t < 0.5   ? Rgb(1 - t / 10, 1 - t / 5, hue)
                      : t < 0.6 ? Rgb(0.9, 0.7, hue)
                                : Rgb(0.6 + hue, 0.3 + hue, hue);
        ExpectNear(ApplyOne(Tex(TextureType::Agate), p).s.color, Scaled(Base().color, f), 1e-9);
    }
}

TEST(Texture, Wrinkles) {
    for (const Vec3& p : kPoints) {
        Vec3 sum = N().Noise3(p);
        for (int i = 1; i <= 9; ++i)
            sum += glm::abs(N().Noise3(std::pow(2.0, i) * p)) / std::pow(2.0, i);
        ExpectNear(ApplyOne(Tex(TextureType::Wrinkles, {0.6}), p).n,
                   glm::normalize(Vec3(0, 0, 1) + 0.6 * sum));
    }
}

TEST(Texture, Gradient) {
    // t = frac(Σ_k frac(d_k p_k)), read exactly.
    const Texture t = Tex(TextureType::Gradient, {0.0, 0.5, 2.0, -1.0});
    const Vec3 p(0.75, 1.125, 0.25);  // fractions 0.375, 0.25, 0.75: sum 1.375
    EXPECT_EQ(ApplyOne(t, p).s.color, Scaled(Base().color, Rgb(0.375)));
    // Turbulence displaces the point first.
    const Texture turbulent = Tex(TextureType::Gradient, {0.3, 0.5, 2.0, -1.0});
    for (const Vec3& q : kPoints)
        EXPECT_EQ(ApplyOne(turbulent, q).s.color,
                  ApplyOne(t, q + 0.3 * N().Turbulence3(q)).s.color);
}

TEST(Texture, Gloss) {
    for (const Vec3& p : kPoints) {
        const double t = 0.5 * N().Noise(p);
        const Shaded r = ApplyOne(Tex(TextureType::Gloss, {0.5}), p);
        ExpectNear(r.s.specular, Base().specular + t * Base().diffuse);
        ExpectNear(r.s.diffuse, (1 - t) * Base().diffuse);
        EXPECT_NEAR(r.s.phong, 1 + 1000 * t, 1e-9);
        EXPECT_EQ(r.s.color, Base().color);
    }
}

TEST(Texture, Bump3MovesThePointAndRebuildsTheNormal) {
    const double scale = 0.05, size = 0.01;
    for (const Vec3& p : kPoints) {
        const Shaded r = ApplyOne(Tex(TextureType::Bump3, {scale, size}), p);
        const Vec3 lifted = p + scale * N().Noise3(p);
        ExpectNear(r.p, lifted);
        // Neighbours at ±size along the tangent axes u = -X, v = Y, each displaced.
        auto at = [&](const Vec3& d) {
            const Vec3 q = p + size * d;
            return q + scale * N().Noise3(q) - lifted;
        };
        const Vec3 a = at({0, 1, 0}), b = at({-1, 0, 0}), c = at({0, -1, 0}), d = at({1, 0, 0});
        const Vec3 want = glm::normalize(glm::cross(a, b) + glm::cross(b, c) + glm::cross(c, d) +
                                         glm::cross(d, a));
        ExpectNear(r.n, want, 1e-9);
        EXPECT_GT(r.n.z, 0.5);  // still faces the same side
    }
    const Shaded none = ApplyOne(Tex(TextureType::Bump3, {0.0, size}), kPoints[0]);
    EXPECT_EQ(none.p, kPoints[0]);
    EXPECT_EQ(none.n, Vec3(0, 0, 1));
}

TEST(Texture, ModifiesNormal) {
    // Every type but the image map (see TextureImageMap), with enough numbers for any of them.
    std::vector<Texture> all;
    for (int type = 0; type <= 20; ++type)
        if (type != 18)
            all.push_back(Tex(static_cast<TextureType>(type), {0.5, 0.5, 0.5, 2.0, 0.5, 3.0}));
    const TextureSet set(SceneOf(all));
    for (int i = 0; i < static_cast<int>(all.size()); ++i) {
        const int type = static_cast<int>(all[i].type);
        const bool want = type == 3 || type == 6 || type == 8 || type == 10 || type == 11 ||
                          type == 13 || type == 15 || type == 20;
        EXPECT_EQ(set.ModifiesNormal({i}), want) << "type " << type;
    }
    EXPECT_TRUE(set.ModifiesNormal({1, 2, 19}));  // checker, blotch, bump3
    EXPECT_FALSE(set.ModifiesNormal({1, 2, 4}));
}

TEST(Texture, MissingParametersAreAnInputError) {
    EXPECT_THROW(TextureSet(SceneOf({Tex(TextureType::Fbm, {0.1, 0.2})})), InputError);
}

// Per process, so concurrent test runs do not share files.
std::string TempPath(const std::string& name) {
    return (std::filesystem::temp_directory_path() / (std::to_string(getpid()) + "_" + name))
        .string();
}

// A 3×2 image with known bytes, written by WriteImage.
class TextureImageMap : public ::testing::Test {
  protected:
    static constexpr int kBytes[2][3][3] = {{{10, 20, 30}, {40, 50, 60}, {70, 80, 90}},
                                            {{100, 110, 120}, {130, 140, 150}, {255, 0, 5}}};

    std::string Write(const std::string& name) {
        Image image;
        image.width = 3;
        image.height = 2;
        for (const auto& row : kBytes)
            for (const auto& px : row)
                for (int b : px) image.pixels.push_back(b / 256.0f);  // quantises back to b
        const std::string path = TempPath(name);
        WriteImage(path, image, FormatForPath(path, ImageFormat::Pic));
        written_.push_back(path);
        return path;
    }
    void TearDown() override {
        for (const auto& path : written_) std::filesystem::remove(path);
    }
    static Texture Map(const std::string& path, double once, int u = 1, int v = 2) {
        Texture t = Tex(TextureType::ImageMap, {0.0, once, double(u), double(v)});
        t.imageFile = path;
        return t;
    }
    static Rgb Texel(int col, int row) {
        const auto& b = kBytes[row][col];
        return Rgb(b[0], b[1], b[2]) / 256.0;
    }

    std::vector<std::string> written_;
};

TEST_F(TextureImageMap, BilinearTexelsOver256) {
    for (const char* name : {"sfftrace_texmap.pic", "sfftrace_texmap.png", "sfftrace_texmap.ppm"}) {
        const Texture t = Map(Write(name), 0.0);
        // u = (1 - frac(x)) (W - 1), v = (1 - frac(y)) (H - 1).
        EXPECT_EQ(ApplyOne(t, Vec3(0.0, 0.0, 0.0)).s.color, Texel(2, 1)) << name;
        EXPECT_EQ(ApplyOne(t, Vec3(0.5, 0.0, 0.0)).s.color, Texel(1, 1)) << name;
        ExpectNear(ApplyOne(t, Vec3(0.25, 0.5, 0.0)).s.color,
                   (Texel(1, 0) + Texel(2, 0) + Texel(1, 1) + Texel(2, 1)) / 4.0);
        ExpectNear(ApplyOne(t, Vec3(0.75, 0.75, 9.0)).s.color,
                   0.75 * (0.5 * Texel(0, 0) + 0.5 * Texel(1, 0)) +
                       0.25 * (0.5 * Texel(0, 1) + 0.5 * Texel(1, 1)));
        // Tiling repeats the image; the replaced colour ignores the old one.
        EXPECT_EQ(ApplyOne(t, Vec3(3.5, -2.0, 0.0)).s.color, Texel(1, 1));
    }
}

TEST_F(TextureImageMap, AxesAndNoTiling) {
    const std::string path = Write("sfftrace_texmap_axes.pic");
    // u along Z, v along X.
    EXPECT_EQ(ApplyOne(Map(path, 0.0, 3, 1), Vec3(0.0, 7.0, 0.5)).s.color, Texel(1, 1));
    // Mode ≠ 0: only 0..1 on both axes.
    const Texture once = Map(path, 1.0);
    EXPECT_EQ(ApplyOne(once, Vec3(1.25, 0.0, 0.0)).s.color, Base().color);
    EXPECT_EQ(ApplyOne(once, Vec3(0.5, -0.1, 0.0)).s.color, Base().color);
    EXPECT_EQ(ApplyOne(once, Vec3(1.0, 1.0, 0.0)).s.color, Texel(2, 1));
    EXPECT_FALSE(TextureSet(SceneOf({once})).ModifiesNormal({0}));
    // Turbulence displaces the point first.
    Texture turbulent = Map(path, 0.0);
    turbulent.params[0] = 0.2;
    const Vec3 p = kPoints[0];
    EXPECT_EQ(ApplyOne(turbulent, p).s.color,
              ApplyOne(Map(path, 0.0), p + 0.2 * N().Turbulence3(p)).s.color);
}

TEST_F(TextureImageMap, UnreadableMapsNameTheTexture) {
    try {
        TextureSet set(SceneOf({Map("/nonexistent/map.pic", 0.0)}));
        FAIL() << "no error";
    } catch (const InputError& e) {
        EXPECT_EQ(e.Loc().line, 42);
    }
    Image narrow;
    narrow.width = 1;
    narrow.height = 4;
    narrow.pixels.assign(12, 0.5f);
    const std::string path = TempPath("sfftrace_narrow.pic");
    WriteImage(path, narrow, ImageFormat::Pic);
    written_.push_back(path);
    EXPECT_THROW(TextureSet(SceneOf({Map(path, 0.0)})), InputError);
}

TEST(Texture, ConcurrentApplyIsDeterministic) {
    std::vector<Texture> all = {Tex(TextureType::Marble), Tex(TextureType::Round, {0.5}),
                                Tex(TextureType::Waves, {2.0, 0.0, 0.3}),
                                Tex(TextureType::Bump3, {0.1, 0.01})};
    const TextureSet set(SceneOf(all));
    const std::vector<int> chain = {0, 1, 2, 3};
    auto sweep = [&](std::vector<Vec3>* out) {
        for (int i = 0; i < 2000; ++i) {
            const Shaded r = ApplyChain(set, chain, Vec3(i * 0.013, std::sin(i * 0.1), 0.5));
            out->push_back(r.n + r.s.color + r.p);
        }
    };
    std::vector<Vec3> serial;
    sweep(&serial);
    std::vector<std::vector<Vec3>> results(4);
    std::vector<std::thread> threads;
    for (auto& r : results) threads.emplace_back(sweep, &r);
    for (auto& t : threads) t.join();
    for (const auto& r : results) EXPECT_EQ(r, serial);
}

}  // namespace
}  // namespace sfft
