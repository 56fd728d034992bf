// The reference's lattice noise (SFF §14) and the random numbers that build its tables,
// reproduced bit for bit: shared/reference/tables/README.md lists the details sff.md leaves out.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "util/transform.h"

namespace sfft {

// The reference's generator: a 31-bit LCG (a = 1103515245, c = 12345) behind Numerical Recipes'
// 97-slot shuffle. The reference fills the slots on its first draw in the program, after
// throwing away 197 LCG outputs; a fresh generator here is in that state.
class ReferenceRandom {
  public:
    explicit ReferenceRandom(std::int64_t seed);

    // Uniform in [0, 1).
    double Next();

  private:
    double Lcg();

    std::uint32_t state_;
    std::array<double, 97> slots_;
    double selector_;
};

// CRC-16 with the reflected polynomial 0xA001 and zero start (CRC-16/ARC).
std::uint16_t Crc16(const unsigned char* bytes, std::size_t count);

// The noise state the reference builds at start-up after psrand(1), and the functions over it.
// Immutable once built, so any number of threads may share one.
class NoiseTables {
  public:
    static constexpr int kHashSize = 4096;
    static constexpr int kRandomSize = 267;
    static constexpr int kSinSize = 1000;
    static constexpr int kWaves = 10;

    NoiseTables();

    // noise(p): the scalar lattice noise, clamped to [0, 1].
    double Noise(const Vec3& p) const;
    // noise3(p): the vector noise, neither offset nor clamped.
    Vec3 Noise3(const Vec3& p) const;
    // Σ_{i<octaves} weight^i · noise(lambda^i · p); octaves ≤ 1 gives noise(p).
    double Fbm(const Vec3& p, double weight, double lambda, int octaves) const;
    Vec3 Fbm3(const Vec3& p, double weight, double lambda, int octaves) const;
    double Turbulence(const Vec3& p) const { return Fbm(p, 0.5, 2.0, 4); }
    Vec3 Turbulence3(const Vec3& p) const { return Fbm3(p, 0.5, 2.0, 4); }
    double Chaos(const Vec3& p, int octaves) const { return Fbm(p, 0.5, 2.0, octaves); }
    // ((sin(8 chaos(p, 6) + 7 p.z) + 1) / 2)^0.77
    double Marble(const Vec3& p) const;
    // sin(2π frac(|v|)), looked up in the 1000-entry table without interpolation.
    double Cycloidal(double v) const;

    const std::array<std::int16_t, kHashSize>& HashTable() const { return hash_; }
    const std::array<double, kRandomSize>& RandomTable() const { return random_; }
    const std::array<double, kSinSize>& SinTable() const { return sin_; }
    // Ripples and waves: unit source positions and the waves' frequency multipliers.
    const std::array<Vec3, kWaves>& WaveSources() const { return waveSource_; }
    const std::array<double, kWaves>& WaveFrequencies() const { return waveFrequency_; }

  private:
    struct Cell;
    // The random-table entry of a cell corner.
    int Hash(const Cell& cell, int corner) const;
    // One corner's term w · (R[m]/2 + R[m+1] dx + R[m+2] dy + R[m+3] dz).
    double Corner(const Cell& cell, int corner, int entry) const;

    std::array<std::int16_t, kHashSize> hash_;
    std::array<double, kRandomSize> random_;
    std::array<double, kSinSize> sin_;
    std::array<Vec3, kWaves> waveSource_;
    std::array<double, kWaves> waveFrequency_;
};

}  // namespace sfft
