#include "image/quantize.h"

#include <emmintrin.h>

#include <cstring>

namespace sfft {

void QuantizeBytes(const float* values, size_t count, unsigned char* bytes) {
    // maxpd gives its second operand for a NaN first one: max(scaled, 0) is QuantizeByte's
    // zero for NaN and negatives; then min(., 255) + 0.5, truncated.
    const __m128d scale = _mm_set1_pd(256.0), zero = _mm_setzero_pd(), top = _mm_set1_pd(255.0),
                  half = _mm_set1_pd(0.5);
    auto quantize = [&](__m128 two) {
        const __m128d scaled = _mm_mul_pd(_mm_cvtps_pd(two), scale);
        return _mm_cvttpd_epi32(_mm_add_pd(_mm_min_pd(_mm_max_pd(scaled, zero), top), half));
    };
    size_t i = 0;
    for (; i + 4 <= count; i += 4) {
        const __m128 four = _mm_loadu_ps(values + i);
        const __m128i low = quantize(four), high = quantize(_mm_movehl_ps(four, four));
        const __m128i words = _mm_packs_epi32(_mm_unpacklo_epi64(low, high), _mm_setzero_si128());
        const int packed = _mm_cvtsi128_si32(_mm_packus_epi16(words, words));
        std::memcpy(bytes + i, &packed, 4);
    }
    for (; i < count; ++i) bytes[i] = QuantizeByte(values[i]);
}

}  // namespace sfft
