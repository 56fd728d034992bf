// Pictures in memory, as the renderer makes them and the image files hold them.
#pragma once

#include <cstdint>
#include <vector>

#include "util/uninitialized_allocator.h"

namespace sfft {

// Float RGB: the reference's display values (what its 8-bit files hold, over 256).
struct Image {
    using Pixels = std::vector<float, UninitializedAllocator<float>>;
    int width = 0, height = 0;
    Pixels pixels;  // RGB, row 0 at the top
};

// The same pixels quantised to 8 bits (QuantizeByte).
struct ByteImage {
    using Pixels = std::vector<unsigned char, UninitializedAllocator<unsigned char>>;
    int width = 0, height = 0;
    Pixels pixels;  // RGB, row 0 at the top
};

// Pixels with a NaN or infinite channel: how many, and where the first one (row-major) is.
struct NonFinitePixels {
    std::uint64_t count = 0;
    int x = -1, y = -1;

    // Adds those of pixels that come after these ones.
    void Add(const NonFinitePixels& later);
};

// Of pixel rows [y0, y1) (y1 < 0: to the bottom).
NonFinitePixels FindNonFinitePixels(const Image& image, int y0 = 0, int y1 = -1);
// Of `rows` rows of `width` RGB pixels from `rgb` on, the first of them row `firstRow`.
NonFinitePixels FindNonFinitePixels(const float* rgb, int width, int firstRow, int rows);

}  // namespace sfft
