// The reference's 8-bit quantisation of colour values, for the image writers and for renders
// that keep only 8-bit pixels.
#pragma once

#include <algorithm>
#include <cstddef>

namespace sfft {

// round(clamp(256 v, 0, 255)), halves away from zero. 256 v and 256 v + 0.5 are exact in
// double for any float v, so truncating the sum rounds exactly as lround does, without its
// call (three per pixel).
inline unsigned char QuantizeByte(float v) {
    const double scaled = 256.0 * static_cast<double>(v);
    if (!(scaled > 0.0)) return 0;  // also NaN
    return static_cast<unsigned char>(std::min(255.0, scaled) + 0.5);
}

// QuantizeByte of `count` values, four at a time in the vector unit.
void QuantizeBytes(const float* values, size_t count, unsigned char* bytes);

}  // namespace sfft
