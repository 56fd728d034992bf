#include "image/image.h"

#include <emmintrin.h>

#include <cmath>
#include <cstddef>

namespace sfft {

void NonFinitePixels::Add(const NonFinitePixels& later) {
    if (count == 0) {
        x = later.x;
        y = later.y;
    }
    count += later.count;
}

NonFinitePixels FindNonFinitePixels(const Image& image, int y0, int y1) {
    if (y1 < 0) y1 = image.height;
    return FindNonFinitePixels(image.pixels.data() + static_cast<size_t>(image.width) * y0 * 3,
                               image.width, y0, y1 - y0);
}

// Whether none of the values is NaN or infinite (exponent bits all set), four at a time.
static bool AllFinite(const float* values, size_t count) {
    const __m128i exponent = _mm_set1_epi32(0x7f800000);
    __m128i special = _mm_setzero_si128();
    size_t i = 0;
    for (; i + 4 <= count; i += 4) {
        const __m128i bits = _mm_loadu_si128(reinterpret_cast<const __m128i*>(values + i));
        special = _mm_or_si128(special, _mm_cmpeq_epi32(_mm_and_si128(bits, exponent), exponent));
    }
    bool finite = _mm_movemask_epi8(special) == 0;
    for (; i < count; ++i) finite = finite && std::isfinite(values[i]);
    return finite;
}

NonFinitePixels FindNonFinitePixels(const float* rgb, int width, int firstRow, int rows) {
    NonFinitePixels found;
    const size_t end = static_cast<size_t>(width) * rows;
    if (AllFinite(rgb, end * 3)) return found;
    for (size_t p = 0; p < end; ++p) {
        const float* c = &rgb[p * 3];
        if (std::isfinite(c[0]) && std::isfinite(c[1]) && std::isfinite(c[2])) continue;
        if (found.count++ == 0) {
            found.x = static_cast<int>(p % width);
            found.y = firstRow + static_cast<int>(p / width);
        }
    }
    return found;
}

}  // namespace sfft
