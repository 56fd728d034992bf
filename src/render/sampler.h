// Image formation as the reference does it (sff.md §15): every pixel corner is traced once,
// then each pixel is the mean of its corners, or is refined by adaptive (a0), semi-adaptive
// (a1) or fixed-grid (a2) supersampling.
#pragma once

#include <functional>

#include "image/film.h"
#include "render/tracer.h"

namespace sfft {

// The pictures of the options' film (bytePixels, wantRaw, wantMask: see Film) and the rays
// traced. A NaN or infinity in any sample reaches its pixel (nonFinite).
struct RenderResult : FilmPictures {
    RayStats stats;
};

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
