#include "texture/texture.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "image/image_io.h"
#include "scene/sff_schema.h"
#include "texture/noise.h"
#include "texture/reference_math.h"

namespace sfft {

namespace {

// ---- The texture matrix, inverted and "normalised" as the reference keeps it -------------

// The reference's inverse_transform: LU factorisation with scaled partial pivoting, then one
// forward and one back substitution per unit column. Texture points inherit its rounding.
// Empty where the reference aborts (a near-zero row or pivot, absolute threshold ROUNDOFF).
std::optional<Mat4> ReferenceInverse(const Mat4& matrix) {
    auto a = matrix.m;
    std::array<int, 4> order{0, 1, 2, 3};
    std::array<double, 4> rowMax{};
    for (int i = 0; i < 4; ++i) {
        for (double v : a[i]) rowMax[i] = std::max(rowMax[i], std::fabs(v));
        if (rowMax[i] < kRoundoff) return std::nullopt;
    }
    for (int i = 0; i < 3; ++i) {
        int pivot = i;
        double best = std::fabs(a[i][i]) / rowMax[i];
        for (int j = i + 1; j < 4; ++j) {
            const double ratio = std::fabs(a[j][i]) / rowMax[j];
            if (ratio > best) best = ratio, pivot = j;
        }
        if (best < kRoundoff) return std::nullopt;
        if (pivot != i) {
            std::swap(order[pivot], order[i]);
            std::swap(rowMax[pivot], rowMax[i]);
            std::swap(a[pivot], a[i]);
        }
        for (int j = i + 1; j < 4; ++j) {
            a[j][i] /= a[i][i];
            for (int k = i + 1; k < 4; ++k) a[j][k] -= a[j][i] * a[i][k];
        }
    }
    if (std::fabs(a[3][3]) < kRoundoff) return std::nullopt;
    Mat4 inverse;
    for (int col = 0; col < 4; ++col) {
        double c[4];
        for (int i = 0; i < 4; ++i) {  // L has a unit diagonal
            double sum = 0.0;
            for (int j = 0; j < i; ++j) sum += a[i][j] * c[j];
            c[i] = (order[i] == col ? 1.0 : 0.0) - sum;
        }
        for (int i = 3; i >= 0; --i) {
            double sum = 0.0;
            for (int j = i + 1; j < 4; ++j) sum += a[i][j] * c[j];
            c[i] = (c[i] - sum) / a[i][i];
        }
        for (int i = 0; i < 4; ++i) inverse.m[i][col] = c[i];
    }
    return inverse;
}

// The reference's normalize_transform. m[3][3] == 0 then means "no perspective divide". Note
// that the divisor m[3][3] itself is left unscaled, as the reference leaves it.
void NormalizeProjective(Mat4* t) {
    auto& m = t->m;
    auto affine = [&] {
        return std::fabs(m[3][0]) < kRoundoff && std::fabs(m[3][1]) < kRoundoff &&
               std::fabs(m[3][2]) < kRoundoff;
    };
    if (m[3][3] == 0.0) return;
    if (std::fabs(1.0 - m[3][3]) >= kRoundoff) {
        const double k = 1.0 / m[3][3];
        for (int r = 0; r < 4; ++r)
            for (int c = 0; c < (r < 3 ? 4 : 3); ++c) m[r][c] *= k;
    }
    if (affine()) m[3][3] = 0.0;
}

// The reference's transform(): the divide applies only while m[3][3] != 0 and |w| ≥ ROUNDOFF.
Vec3 MapPoint(const Mat4& t, const Vec3& p) {
    const auto& m = t.m;
    auto row = [&](int r) { return p.x * m[r][0] + p.y * m[r][1] + p.z * m[r][2] + m[r][3]; };
    const Vec3 out(row(0), row(1), row(2));
    if (m[3][3] == 0.0) return out;
    const double w = row(3);
    if (std::fabs(w) < kRoundoff) return out;
    return out * (1.0 / w);
}

// ---- Per-texture data ----------------------------------------------------------------------

// An image map in the reference's texel units: bytes 0..255.
struct Texels {
    int width = 0, height = 0;
    std::vector<float> level;  // RGB, row 0 at the top

    double At(long col, long row, int channel) const {
        return level[(static_cast<size_t>(row) * width + col) * 3 + channel];
    }
};

// One texture, its numbers decoded once as the reference decodes them when reading.
struct Layer {
    TextureType type = TextureType::Null;
    // World to texture space: toTexture(p - origin). For an affine matrix (L, t), origin is t
    // and toTexture the reference's inverse less its translation, L^-1: a scene moved by whole
    // units on the world grid moves p and t alike, so p - t is exact, and the texture point is
    // the same at every offset, ties included, where the reference's L^-1 p - L^-1 t rounds
    // each offset differently. A projective matrix keeps the whole inverse (origin 0).
    std::optional<Mat4> toTexture;
    Vec3 origin{0.0};
    double scale = 0.0, offset = 0.0, turbulence = 0.0;
    double weight = 0.0, lambda = 0.0, threshold = 0.0;  // fbm: weight = lambda^(-1/2 - omega)
    int octaves = 0;
    double frequency = 0.0, phase = 0.0;  // ripples, waves
    double size = 0.0;                    // bump3
    Rgb woodColor{0.0};
    Vec3 direction{0.0};  // gradient
    bool once = false;    // image map: no tiling
    int uAxis = 0, vAxis = 0;
    int surface = -1;      // checker, blotch
    std::vector<Rgb> map;  // colour map, empty when "-"
    std::shared_ptr<const Texels> image;
};

int RoundHalfUp(double v) {
    return static_cast<int>(std::floor(v + 0.5));
}

bool UsesNoise(const Layer& layer) {
    switch (layer.type) {
        case TextureType::Null:
        case TextureType::Checker:
            return false;
        case TextureType::Gradient:
        case TextureType::ImageMap:
            return layer.turbulence > kRoundoff;
        default:
            return true;
    }
}

bool PerturbsNormal(TextureType type) {
    switch (type) {
        case TextureType::Bump:
        case TextureType::FbmBump:
        case TextureType::Round:
        case TextureType::Ripples:
        case TextureType::Waves:
        case TextureType::Dents:
        case TextureType::Wrinkles:
        case TextureType::Bump3:
            return true;
        default:
            return false;
    }
}

std::shared_ptr<const Texels> LoadTexels(const Texture& texture) {
    Image image;
    try {
        image = ReadImage(texture.imageFile);
    } catch (const InputError& e) {
        throw InputError(texture.loc, e.Message());
    }
    if (image.width < 2 || image.height < 2)
        throw InputError(texture.loc, "bad IMAGE HEADER (" + texture.imageFile +
                                          "): " + std::to_string(image.width) + "x" +
                                          std::to_string(image.height) +
                                          ", image maps need at least 2x2 pixels");
    auto texels = std::make_shared<Texels>();
    texels->width = image.width;
    texels->height = image.height;
    texels->level.resize(image.pixels.size());
    // PIC pixels come back as byte/256 and scale back exactly. Other readers give byte/255 in
    // float: snapping to the nearest level recovers an 8-bit file's bytes, while deeper
    // formats keep their precision on the same 0..255 scale.
    const bool pic = FormatForPath(texture.imageFile, ImageFormat::Oiio) == ImageFormat::Pic;
    std::transform(image.pixels.begin(), image.pixels.end(), texels->level.begin(), [&](float v) {
        if (pic) return v * 256.0f;
        const double level = 255.0 * v, byte = std::round(level);
        return static_cast<float>(std::fabs(level - byte) < 1e-3 ? byte : level);
    });
    return texels;
}

Layer MakeLayer(const Texture& t, size_t surfaceCount,
                std::map<std::string, std::shared_ptr<const Texels>>* images) {
    // The reader checks most of this; a scene built otherwise gets an error rather than a crash.
    auto require = [&](bool ok, const std::string& what) {
        if (!ok)
            throw InputError(t.loc,
                             std::string("texture ") + TextureTypeName(t.type) + ": " + what);
    };
    Layer layer;
    layer.type = t.type;
    if (t.matrix) {
        // The reference's pivot thresholds are absolute, so it can reject what the reader took.
        layer.toTexture = ReferenceInverse(*t.matrix);
        require(layer.toTexture.has_value(),
                "TEXTURE Matrix not invertible (a row or pivot below 1e-12)");
        NormalizeProjective(&*layer.toTexture);
        const auto& m = t.matrix->m;
        if (m[3][0] == 0.0 && m[3][1] == 0.0 && m[3][2] == 0.0) {
            // Then the inverse is affine too. Texture space's origin lies at t / m33 (t for the
            // usual m33 = 1), the point that the inverse's translation takes to 0.
            for (int r = 0; r < 3; ++r) {
                layer.origin[r] = m[r][3] / m[3][3];
                layer.toTexture->m[r][3] = 0.0;
            }
        }
    }
    layer.surface = t.surface;
    if (t.colorMap) layer.map = t.colorMap->entries;
    if (sff::TextureRecordOf(t.type).surface)
        require(t.surface >= 0 && static_cast<size_t>(t.surface) < surfaceCount, "no such surface");
    require(t.params.size() >= sff::TextureNumbers(t),
            "missing parameter " + std::to_string(t.params.size() + 1));
    const std::vector<double>& p = t.params;
    switch (t.type) {
        case TextureType::Blotch:
        case TextureType::Bump:
        case TextureType::Dents:
        case TextureType::Wrinkles:
        case TextureType::Gloss:
            layer.scale = p[0];
            break;
        case TextureType::Round:
            layer.scale = 1.0 - p[0];
            break;
        case TextureType::Fbm:
        case TextureType::FbmBump: {
            const bool bump = t.type == TextureType::FbmBump;
            layer.offset = p[0];
            layer.scale = p[1];
            layer.lambda = p[3];
            layer.weight = std::pow(p[3], -0.5 - p[2]);
            layer.threshold = bump ? 0.0 : p[4];
            layer.octaves = RoundHalfUp(p[bump ? 4 : 5]);
            break;
        }
        case TextureType::Wood:
            layer.woodColor = p[0] < 0.0 ? Rgb(0.5, 0.5, 0.35) : Rgb(p[0], p[1], p[2]);
            break;
        case TextureType::Bozo:
            layer.turbulence = p[0];
            break;
        case TextureType::Ripples:
        case TextureType::Waves:
            layer.frequency = p[0];
            layer.phase = p[1];
            layer.scale = p[2];
            break;
        case TextureType::Gradient:
            layer.turbulence = p[0];
            layer.direction = Vec3(p[1], p[2], p[3]);
            break;
        case TextureType::ImageMap: {
            layer.turbulence = p[0];
            layer.once = p[1] > kRoundoff;
            layer.uAxis = RoundHalfUp(p[2]);
            layer.vAxis = RoundHalfUp(p[3]);
            require(layer.uAxis >= 1 && layer.uAxis <= 3 && layer.vAxis >= 1 && layer.vAxis <= 3,
                    "bad IMAGE MAP axis");
            auto& cached = (*images)[t.imageFile];
            if (!cached) cached = LoadTexels(t);
            layer.image = cached;
            break;
        }
        case TextureType::Bump3:
            layer.scale = p[0];
            layer.size = p[1];
            break;
        default:
            break;
    }
    return layer;
}

// ---- Shared steps of the textures ----------------------------------------------------------

double Clamp01(double v) {
    v = 0.0 > v ? 0.0 : v;
    return 1.0 < v ? 1.0 : v;
}

// "×2f": the colour times 2f, clamped to [0, 1].
void ScaleColor(const Rgb& f, SurfaceShading* s) {
    for (int k = 0; k < 3; ++k) s->color[k] = Clamp01(s->color[k] * (2.0 * f[k]));
}

// The reference's colour-map lookup: entry i = int(256 t) is weighted by frac(256 t) and
// entry i + 1 by the rest, the reverse of linear interpolation; entry 255 pairs with entry 0.
Rgb MapColor(const std::vector<Rgb>& map, double t) {
    if (!(t >= 0.0)) return map[0];
    if (t >= 1.0) return map[255];
    const double scaled = t * 256.0;
    const int lower = static_cast<int>(scaled);
    const int upper = lower < 255 ? lower + 1 : 0;
    const double w = Frac(scaled);
    return w * map[lower] + (1.0 - w) * map[upper];
}

// ×2 map(t) with a colour map, else ×2 plain.
void Tint(const Layer& layer, double t, const Rgb& plain, SurfaceShading* s) {
    ScaleColor(layer.map.empty() ? plain : MapColor(layer.map, t), s);
}

// Bozo, gradient, image map: p += turbulence · turbulence3(p).
void Displace(const NoiseTables* noise, double turbulence, Vec3* q) {
    if (turbulence > kRoundoff) *q += noise->Turbulence3(*q) * turbulence;
}

// Unit u and v spanning the tangent plane of the unit normal n, from the world Y axis (or X
// where n is nearly parallel to Y).
void TangentFrame(const Vec3& n, Vec3* u, Vec3* v) {
    *v = Vec3(0.0, 1.0, 0.0);
    if (std::fabs(Dot(n, *v)) > 1.0 - kRoundoff) *v = Vec3(1.0, 0.0, 0.0);
    *u = glm::cross(n, *v);
    Normalize(*u, u);
    *v = glm::cross(*u, n);
}

// ---- The textures that take more than a few lines ------------------------------------------

Rgb WoodFactor(const NoiseTables& noise, const Rgb& base, const Vec3& q) {
    const double chaos = noise.Chaos(q, 7);
    const double ring = std::fabs(std::sin(std::sin(8.0 * chaos + 7.0 * q.x + 3.0 * q.y)));
    const double grain = std::fabs(std::sin(40.0 * chaos + 50.0 * q.z));
    const double layer = std::pow(0.5 * (ring + 1.0), 0.6);
    const double brown = layer * (0.7 * grain + 0.3), green = layer * (0.2 * grain + 0.8);
    const double g = std::pow(ring, 0.3);
    return Rgb(((base.r + base.b) * 0.5 * brown + base.g * green) * g,
               g * (std::max(brown, green) * (0.15 * grain + 0.85)),
               ((base.r + base.b) * 0.25 * brown + base.g * green) * g);
}

Rgb AgateFactor(double t) {
    const double hue = 1.0 - t;
    if (t < 0.5) return Rgb(1.0 - t / 10.0, 1.0 - t / 5.0, hue);
    if (t < 0.6) return Rgb(0.9, 0.7, hue);
    return Rgb(0.6 + hue, 0.3 + hue, hue);
}

Rgb BozoFactor(double t) {
    if (t < 0.4) return Rgb(1.0);
    if (t < 0.6) return Rgb(0.5, 1.0, 0.5);
    if (t < 0.8) return Rgb(0.5, 0.5, 1.0);
    return Rgb(1.0, 0.5, 0.5);
}

// Round: the normal tilts in its tangent plane by two noise values; the point moves too.
void RoundNormal(const NoiseTables& noise, double scale, Vec3* q, Vec3* n) {
    if (scale < kRoundoff) return;
    Vec3 u, v;
    TangentFrame(*n, &u, &v);
    double k1 = noise.Noise(*q) * 2.0 - 1.0;
    *q += k1;
    double k2 = noise.Noise(*q) * 2.0 - 1.0;
    k2 *= std::sqrt(1.0 - k1 * k1) * scale;
    k1 *= scale;
    Normalize(*n + (k1 * u + k2 * v), n);
}

// Ripples and waves: circular waves from the fixed sources, each with its own frequency
// multiplier (all 1 for ripples).
void WaveNormal(const NoiseTables& noise, const Layer& layer,
                const std::array<double, NoiseTables::kWaves>& multiplier, const Vec3& q, Vec3* n) {
    const double k = layer.scale / NoiseTables::kWaves;
    Vec3 sum = *n;
    for (int i = 0; i < NoiseTables::kWaves; ++i) {
        const Vec3 d = q - noise.WaveSources()[i];
        double l = Length(d);
        if (l < kRoundoff) l = 1.0;
        const double t = l * layer.frequency * multiplier[i] + layer.phase;
        sum += d * (noise.Cycloidal(t) * k * multiplier[i] / l);
    }
    Normalize(sum, n);
}

void WrinklesNormal(const NoiseTables& noise, double scale, const Vec3& q, Vec3* n) {
    Vec3 r = noise.Noise3(q);
    double f = 2.0;
    for (int i = 1; i < 10; ++i, f *= 2.0) r += glm::abs(noise.Noise3(q * f) / f);
    Normalize(*n + r * scale, n);
}

double Granite(const NoiseTables& noise, const Vec3& q) {
    double t = 0.0, f = 2.0;
    for (int i = 0; i < 6; ++i, f *= 2.0) t += noise.Noise(q * f * 4.0) / f;
    return t;
}

// Bilinear texel/256 over axes u, v with u = (1 - frac(p_u))(W - 1), likewise v. Without
// tiling, points outside 0..1 on either axis leave the surface alone.
void ImageColor(const Layer& layer, const Vec3& q, SurfaceShading* s) {
    const Texels& image = *layer.image;
    auto coord = [&](int axis, int extent, double* out) {
        const double c = q[axis - 1];
        if (layer.once && (c < 0.0 || c > 1.0)) return false;
        *out = (1.0 - Frac(c)) * (extent - 1);
        return true;
    };
    double u, v;
    if (!coord(layer.uAxis, image.width, &u) || !coord(layer.vAxis, image.height, &v)) return;
    if (!(u >= 0.0 && u < image.width && v >= 0.0 && v < image.height)) return;  // NaN
    const double u1 = Frac(u), v1 = Frac(v), u0 = 1.0 - u1, v0 = 1.0 - v1;
    const long col = static_cast<long>(u), row = static_cast<long>(v);
    // On the last column or row the next texel has weight 0, so clamping changes nothing.
    const long col1 = std::min(col + 1, static_cast<long>(image.width - 1));
    const long row1 = std::min(row + 1, static_cast<long>(image.height - 1));
    for (int c = 0; c < 3; ++c) {
        double sum = image.At(col, row, c) * (u0 * v0);
        sum += image.At(col1, row, c) * (u1 * v0);
        sum += image.At(col, row1, c) * (u0 * v1);
        sum += image.At(col1, row1, c) * (u1 * v1);
        s->color[c] = sum * (1.0 / 256.0);
    }
}

// Bump3: displaces the point (texture point and shading point) by scale · noise3 and rebuilds
// the normal from four displaced neighbours at ±size along the tangent axes.
void Bump3(const NoiseTables& noise, const Layer& layer, Vec3* q, Vec3* n, Vec3* shading) {
    if (layer.scale < kRoundoff) return;
    Vec3 u, v;
    TangentFrame(*n, &u, &v);
    u *= layer.size;
    v *= layer.size;
    const Vec3 p = *q;
    const Vec3 lift = noise.Noise3(p) * layer.scale;
    *q += lift;
    *shading += lift;
    auto neighbour = [&](const Vec3& at) { return at + (noise.Noise3(at) * layer.scale - *q); };
    const Vec3 p1 = neighbour(p + v), p2 = neighbour(p + u);
    const Vec3 p3 = neighbour(p - v), p4 = neighbour(p - u);
    const Vec3 sum =
        glm::cross(p1, p2) + glm::cross(p2, p3) + glm::cross(p3, p4) + glm::cross(p4, p1);
    Normalize(sum, n);
}

// Checker cells: int(x) for x > 0, int(1 - x) otherwise. Summed as doubles, so no coordinate
// overflows an integer.
bool CheckerOdd(const Vec3& q) {
    auto cell = [](double c) { return c > 0.0 ? std::trunc(c) : std::trunc(1.0 - c); };
    return std::fmod(cell(q.x) + cell(q.y) + cell(q.z), 2.0) == 1.0;
}

}  // namespace

struct TextureSet::Impl {
    std::vector<Layer> layers;      // as Scene::textures
    std::vector<Surface> surfaces;  // what checker and blotch refer to
    std::unique_ptr<const NoiseTables> noise;

    void Apply(const Layer& layer, Vec3* q, Vec3* n, SurfaceShading* s, Vec3* shading) const;
};

TextureSet::TextureSet(const Scene& scene) {
    if (scene.textures.empty()) return;
    impl_ = std::make_unique<Impl>();
    std::map<std::string, std::shared_ptr<const Texels>> images;
    for (const Texture& t : scene.textures)
        impl_->layers.push_back(MakeLayer(t, scene.surfaces.size(), &images));
    impl_->surfaces = scene.surfaces;
    if (std::any_of(impl_->layers.begin(), impl_->layers.end(), UsesNoise))
        impl_->noise = std::make_unique<const NoiseTables>();
}

TextureSet::~TextureSet() = default;

void TextureSet::Apply(const std::vector<int>& chain, Vec3* p, Vec3* n,
                       SurfaceShading* surface) const {
    if (chain.empty()) return;
    Vec3 q = *p;
    for (int index : chain) {
        const Layer& layer = impl_->layers[index];
        if (layer.toTexture) q = MapPoint(*layer.toTexture, q - layer.origin);
        impl_->Apply(layer, &q, n, surface, p);
    }
}

bool TextureSet::ModifiesNormal(const std::vector<int>& chain) const {
    return std::any_of(chain.begin(), chain.end(),
                       [&](int index) { return PerturbsNormal(impl_->layers[index].type); });
}

void TextureSet::Impl::Apply(const Layer& layer, Vec3* q, Vec3* n, SurfaceShading* s,
                             Vec3* shading) const {
    const NoiseTables* nz = noise.get();
    switch (layer.type) {
        case TextureType::Null:
            break;
        case TextureType::Checker:
            if (CheckerOdd(*q)) *s = surfaces[layer.surface];
            break;
        case TextureType::Blotch: {
            double t = nz->Noise(*q);
            if (t > layer.scale) {
                t = (t - layer.scale) / (1.0 - layer.scale);
                const Rgb mixed = s->color * (1.0 - t) + surfaces[layer.surface].color * t;
                for (int k = 0; k < 3; ++k) s->color[k] = Clamp01(mixed[k]);
            }
            break;
        }
        case TextureType::Bump:
            Normalize(*n + nz->Noise3(*q) * layer.scale, n);
            break;
        case TextureType::Marble: {
            const double t = nz->Marble(*q);
            Tint(layer, t, Rgb(t), s);
            break;
        }
        case TextureType::Fbm: {
            const double v = nz->Fbm(*q, layer.weight, layer.lambda, layer.octaves);
            const double t = v < layer.threshold
                                 ? layer.offset
                                 : layer.offset + layer.scale * (v - layer.threshold);
            Tint(layer, t, Rgb(t), s);
            break;
        }
        case TextureType::FbmBump: {
            const Vec3 v = nz->Fbm3(*q, layer.weight, layer.lambda, layer.octaves);
            Normalize(*n + (v + layer.offset) * layer.scale, n);
            break;
        }
        case TextureType::Wood:
            ScaleColor(WoodFactor(*nz, layer.woodColor, *q), s);
            break;
        case TextureType::Round:
            RoundNormal(*nz, layer.scale, q, n);
            break;
        case TextureType::Bozo: {
            Displace(nz, layer.turbulence, q);
            const double t = nz->Noise(*q);
            Tint(layer, t, BozoFactor(t), s);
            break;
        }
        case TextureType::Ripples: {
            static const std::array<double, NoiseTables::kWaves> kUnit = [] {
                std::array<double, NoiseTables::kWaves> ones;
                ones.fill(1.0);
                return ones;
            }();
            WaveNormal(*nz, layer, kUnit, *q, n);
            break;
        }
        case TextureType::Waves:
            WaveNormal(*nz, layer, nz->WaveFrequencies(), *q, n);
            break;
        case TextureType::Spotted: {
            const double t = nz->Noise(*q);
            Tint(layer, t, Rgb(t), s);
            break;
        }
        case TextureType::Dents:
            Normalize(*n + nz->Noise3(*q) * (nz->Noise(*q) * layer.scale), n);
            break;
        case TextureType::Agate: {
            const double wave = nz->Cycloidal(1.3 * nz->Turbulence(*q) + 1.1 * q->z);
            const double t = std::pow((wave + 1.0) * 0.5, 0.77);
            Tint(layer, t, AgateFactor(t), s);
            break;
        }
        case TextureType::Wrinkles:
            WrinklesNormal(*nz, layer.scale, *q, n);
            break;
        case TextureType::Granite: {
            const double t = Granite(*nz, *q);
            Tint(layer, t, Rgb(t), s);
            break;
        }
        case TextureType::Gradient: {
            Displace(nz, layer.turbulence, q);
            double t = 0.0;
            for (int k = 0; k < 3; ++k)
                if (std::fabs(layer.direction[k]) > kRoundoff)
                    t += Frac(layer.direction[k] * (*q)[k]);
            t = Frac(t);
            Tint(layer, t, Rgb(t), s);
            break;
        }
        case TextureType::ImageMap:
            Displace(nz, layer.turbulence, q);
            ImageColor(layer, *q, s);
            break;
        case TextureType::Gloss: {
            const double t = nz->Noise(*q) * layer.scale;
            s->specular += s->diffuse * t;
            s->diffuse *= 1.0 - t;
            s->phong = 1.0 + 1000.0 * t;
            break;
        }
        case TextureType::Bump3:
            Bump3(*nz, layer, q, n, shading);
            break;
    }
}

}  // namespace sfft
