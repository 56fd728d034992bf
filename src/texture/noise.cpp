#include "texture/noise.h"

#include <cmath>
#include <cstring>

#include "texture/reference_math.h"

namespace sfft {

namespace {

constexpr std::uint32_t kLcgMultiplier = 1103515245u;
constexpr std::uint32_t kLcgIncrement = 12345u;
constexpr std::uint32_t kLcgMask = 0x7fffffffu;

// Corner orders (bit 0: x + 1, bit 1: y + 1, bit 2: z + 1). The reference sums the scalar and
// the vector noise in different orders, which shows in the last bits.
constexpr int kScalarOrder[8] = {0, 1, 2, 3, 4, 5, 6, 7};
constexpr int kVectorOrder[8] = {0, 1, 3, 2, 6, 7, 5, 4};

double SCurve(double t) {
    return t * t * (3.0 - 2.0 * t);
}

}  // namespace

ReferenceRandom::ReferenceRandom(std::int64_t seed) {
    // psrand: the state is one LCG step from the seed.
    state_ = static_cast<std::uint32_t>(
        (static_cast<std::uint64_t>(kLcgMultiplier) * static_cast<std::uint64_t>(seed) +
         kLcgIncrement) &
        kLcgMask);
    for (int i = 0; i < 197; ++i) Lcg();
    for (double& slot : slots_) slot = Lcg();
    selector_ = Lcg();
}

double ReferenceRandom::Lcg() {
    const double out = state_ / 2147483648.0;
    state_ = (kLcgMultiplier * state_ + kLcgIncrement) & kLcgMask;
    return out;
}

double ReferenceRandom::Next() {
    const int j = static_cast<int>(97.0 * selector_);
    selector_ = slots_[j];
    slots_[j] = Lcg();
    return selector_;
}

std::uint16_t Crc16(const unsigned char* bytes, std::size_t count) {
    static const std::array<std::uint16_t, 256> table = [] {
        std::array<std::uint16_t, 256> t{};
        for (unsigned b = 0; b < 256; ++b) {
            unsigned crc = b;
            for (int bit = 0; bit < 8; ++bit) crc = (crc >> 1) ^ ((crc & 1u) ? 0xA001u : 0u);
            t[b] = static_cast<std::uint16_t>(crc);
        }
        return t;
    }();
    unsigned crc = 0;
    for (std::size_t i = 0; i < count; ++i) crc = (crc >> 8) ^ table[(crc ^ bytes[i]) & 0xFFu];
    return static_cast<std::uint16_t>(crc);
}

// The lattice cell of a point. The reference adds MAXINT/2 before taking the integer part (by
// truncation) and the fraction, which quantises the fraction and keeps both non-negative.
// Lattice indices are used modulo 4096, so a coordinate too large for an integer (octaves of
// a huge frequency) is first reduced by that period, which changes nothing; a non-finite one
// (an infinite frequency) is taken as 0 rather than giving NaN noise.
struct NoiseTables::Cell {
    std::int64_t base[3];
    double frac[3], smooth[3], rest[3];  // rest = 1 - smooth

    explicit Cell(const Vec3& p) {
        for (int k = 0; k < 3; ++k) {
            double shifted = p[k] + 1073741823.0;
            if (!(std::abs(shifted) < 0x1p62))
                shifted = std::isfinite(shifted) ? std::fmod(shifted, 4096.0) : 0.0;
            base[k] = static_cast<std::int64_t>(shifted);
            frac[k] = Frac(shifted);
            smooth[k] = SCurve(frac[k]);
            rest[k] = 1.0 - smooth[k];
        }
    }
    static bool Up(int corner, int axis) { return (corner >> axis) & 1; }
    std::int64_t Index(int corner, int axis) const { return base[axis] + Up(corner, axis); }
    double Offset(int corner, int axis) const {
        return Up(corner, axis) ? frac[axis] - 1.0 : frac[axis];
    }
    double Weight(int corner) const {
        auto w = [&](int axis) { return Up(corner, axis) ? smooth[axis] : rest[axis]; };
        return w(0) * w(1) * w(2);
    }
};

NoiseTables::NoiseTables() {
    ReferenceRandom random(1);
    // The start-up shuffle draws its partner from the whole table, not from 0..i.
    for (int i = 0; i < kHashSize; ++i) hash_[i] = static_cast<std::int16_t>(i);
    for (int i = kHashSize - 1; i > 0; --i)
        std::swap(hash_[i], hash_[static_cast<int>(random.Next() * 4096.0)]);

    // CRC-16 of the bytes of three doubles i·0.12345, as an x86 (little-endian) host lays them.
    for (int i = 0; i < kRandomSize; ++i) {
        const double v = static_cast<double>(i) * 0.12345;
        std::uint64_t bits;
        std::memcpy(&bits, &v, sizeof bits);
        unsigned char bytes[24];
        for (int b = 0; b < 24; ++b) bytes[b] = static_cast<unsigned char>(bits >> (8 * (b % 8)));
        random_[i] = Crc16(bytes, sizeof bytes) / 32768.0 - 1.0;
    }

    const double pi = 3.14159265358979323846;
    for (int i = 0; i < kSinSize; ++i)
        sin_[i] = std::sin(static_cast<double>(i) / kSinSize * 2.0 * pi);

    for (int i = 0; i < kWaves; ++i) {
        Normalize(Noise3(Vec3(i, 0.0, 0.0)), &waveSource_[i]);  // never null at these points
        waveFrequency_[i] = random.Next();
    }
}

// Each coordinate is masked to 12 bits; only the final entry is masked to 0..255.
int NoiseTables::Hash(const Cell& cell, int corner) const {
    auto index = [&](int axis) { return cell.Index(corner, axis) & 4095; };
    return hash_[hash_[hash_[index(0)] ^ index(1)] ^ index(2)] & 255;
}

double NoiseTables::Corner(const Cell& cell, int corner, int entry) const {
    const double* r = &random_[entry];
    return cell.Weight(corner) * (r[0] * 0.5 + r[1] * cell.Offset(corner, 0) +
                                  r[2] * cell.Offset(corner, 1) + r[3] * cell.Offset(corner, 2));
}

double NoiseTables::Noise(const Vec3& p) const {
    const Cell cell(p);
    double sum = 0.0;
    for (int corner : kScalarOrder) sum += Corner(cell, corner, Hash(cell, corner));
    sum += 0.5;
    sum = 1.0 < sum ? 1.0 : sum;
    return 0.0 > sum ? 0.0 : sum;
}

Vec3 NoiseTables::Noise3(const Vec3& p) const {
    const Cell cell(p);
    Vec3 sum(0.0);
    for (int corner : kVectorOrder) {
        const int m = Hash(cell, corner);
        sum +=
            Vec3(Corner(cell, corner, m), Corner(cell, corner, m + 4), Corner(cell, corner, m + 8));
    }
    return sum;
}

// The octave frequency and weight grow by repeated multiplication, as in the reference.
double NoiseTables::Fbm(const Vec3& p, double weight, double lambda, int octaves) const {
    double value = Noise(p), l = lambda, w = weight;
    for (int i = 2; i <= octaves; ++i, l *= lambda, w *= weight) value += w * Noise(l * p);
    return value;
}

Vec3 NoiseTables::Fbm3(const Vec3& p, double weight, double lambda, int octaves) const {
    Vec3 value = Noise3(p);
    double l = lambda, w = weight;
    for (int i = 2; i <= octaves; ++i, l *= lambda, w *= weight) value += w * Noise3(l * p);
    return value;
}

double NoiseTables::Marble(const Vec3& p) const {
    const double t = (std::sin(8.0 * Chaos(p, 6) + 7.0 * p.z) + 1.0) * 0.5;
    return std::pow(t, 0.77);
}

double NoiseTables::Cycloidal(double v) const {
    const double a = v > 0.0 ? v : -v;
    return sin_[static_cast<unsigned>(Frac(a) * kSinSize)];
}

}  // namespace sfft
