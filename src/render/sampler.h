// Image formation as the reference does it (sff.md §15): every pixel corner is traced once,
// then each pixel is the mean of its corners, or is refined by adaptive (a0), semi-adaptive
// (a1) or fixed-grid (a2) supersampling.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <utility>
#include <vector>

#include "render/tracer.h"

namespace sfft {

// An allocator that leaves the elements a vector grows by uninitialised (`resize` without
// zeroing): the renderer writes every pixel of its image, from several threads, and zeroing it
// first cost one thread the first touch of every page (4 ms for 1024 x 1024 RGB floats).
template <class T>
struct UninitializedAllocator : std::allocator<T> {
    template <class U>
    struct rebind {
        using other = UninitializedAllocator<U>;
    };
    UninitializedAllocator() = default;
    template <class U>
    UninitializedAllocator(const UninitializedAllocator<U>&) noexcept {}
    template <class U>
    void construct(U* p) noexcept {
        ::new (static_cast<void*>(p)) U;
    }
    template <class U, class... Args>
    void construct(U* p, Args&&... args) {
        ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
    }
};

struct Image {
    using Pixels = std::vector<float, UninitializedAllocator<float>>;
    int width = 0, height = 0;
    Pixels pixels;  // RGB, row 0 at the top
};

// Pixels with a NaN or infinite channel: how many, and where the first one (row-major) is.
struct NonFinitePixels {
    std::uint64_t count = 0;
    int x = -1, y = -1;
};

// Of pixel rows [y0, y1) (y1 < 0: to the bottom).
NonFinitePixels FindNonFinitePixels(const Image& image, int y0 = 0, int y1 = -1);

struct RenderResult {
    Image image;
    Image raw;                // with options.wantRaw: the corner samples, unfiltered
    std::vector<float> mask;  // with options.wantMask: per pixel, the share of samples that missed
    RayStats stats;
    NonFinitePixels nonFinite;  // of `image`; a NaN or infinity in any sample reaches its pixel
};

// Renders the whole image. `progress`, when set, is called with the fraction done.
RenderResult RenderImage(const Tracer& tracer, const CameraModel& camera,
                         const RenderOptions& options,
                         const std::function<void(double)>& progress = {});

}  // namespace sfft
