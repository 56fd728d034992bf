// Image formation as the reference does it (sff.md §15): every pixel corner is traced once,
// then each pixel is the mean of its corners, or is refined by adaptive (a0), semi-adaptive
// (a1) or fixed-grid (a2) supersampling.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "render/tracer.h"
#include "util/uninitialized_allocator.h"

namespace sfft {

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

struct RenderResult {
    Image image;              // empty with options.bytePixels
    ByteImage bytes;          // with options.bytePixels, unless the rows went to a ByteRowSink
    Image raw;                // with options.wantRaw: the corner samples, unfiltered
    std::vector<float> mask;  // with options.wantMask: per pixel, the share of samples that missed
    RayStats stats;
    NonFinitePixels nonFinite;  // a NaN or infinity in any sample reaches its pixel
};

// Takes `count` rows of 8-bit RGB pixels, the first of them row `firstRow` (0 at the top).
using ByteRowSink = std::function<void(const unsigned char* rgb, int firstRow, int count)>;

// Pixel rows per band. A band is the unit of work and of what carries from sample to sample
// (the shadow and ambient caches): each starts afresh, so a band's pixels depend on the image
// alone, and a render of some bands (RenderOptions::firstRow, rowCount) gives the same pixels
// as the whole.
constexpr int kBandRows = 16;

// Renders the image (its rows RenderOptions::firstRow .. + rowCount, when given: the result
// holds those rows only). `progress`, when set, is called with the fraction done. With
// options.bytePixels and a `rows` sink, the 8-bit rows go to it in image order as the bands
// that hold them are done (from the render's threads, one call at a time), and no image is
// kept: a file can be written while the rest renders.
RenderResult RenderImage(const Tracer& tracer, const CameraModel& camera,
                         const RenderOptions& options,
                         const std::function<void(double)>& progress = {},
                         const ByteRowSink& rows = {});

}  // namespace sfft
