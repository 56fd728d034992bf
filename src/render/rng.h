// A small counter-based generator: every sample's random numbers derive from its own
// coordinates, so images are identical for any thread count and tile order.
#pragma once

#include <cstdint>

namespace sfft {

class Rng {
  public:
    explicit Rng(std::uint64_t seed) : state_(Mix(seed + 0x9E3779B97F4A7C15ull)) {}
    Rng(std::uint64_t seed, std::uint64_t a, std::uint64_t b, std::uint64_t c)
        : Rng(Mix(Mix(Mix(seed) ^ a) ^ (b * 0x632BE59BD9B4E019ull)) ^ (c * 0x85157AF5ull)) {}

    // Uniform in [0, 1).
    double Uniform() {
        state_ += 0x9E3779B97F4A7C15ull;
        return static_cast<double>(Mix(state_) >> 11) * 0x1.0p-53;
    }

  private:
    static std::uint64_t Mix(std::uint64_t z) {
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
    std::uint64_t state_;
};

}  // namespace sfft
