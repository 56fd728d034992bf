// The allocator of the renderer's large per-pixel buffers (the image, the corner samples).
#pragma once

#include <cstddef>
#include <cstdlib>
#include <memory>
#include <new>
#include <type_traits>
#include <utility>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace sfft {

// Leaves the elements a vector grows by uninitialised (`resize` without zeroing): the renderer
// writes every pixel of its image and every corner sample, from several threads, and zeroing
// them first would cost one thread the first touch of every page.
// Types whose objects the storage itself provides (trivially copyable and destructible, so
// implicit-lifetime) are not constructed at all, so member defaults (a Sample's) are not written
// either; others are default-initialised.
//
// Buffers of half a huge page or more are aligned to whole huge pages and advised as such:
// first touches then fault once per 2 MiB instead of once per 4 KiB (malloc's unaligned blocks
// leave their partial huge pages at the ends in 4 KiB pages, each fault costly in a virtual
// machine; docs/performance.md has the counts).
template <class T>
struct UninitializedAllocator : std::allocator<T> {
    static constexpr std::size_t kHugePage = std::size_t{2} << 20;

    template <class U>
    struct rebind {
        using other = UninitializedAllocator<U>;
    };
    UninitializedAllocator() = default;
    template <class U>
    UninitializedAllocator(const UninitializedAllocator<U>&) noexcept {}

    T* allocate(std::size_t n) {
        const std::size_t bytes = n * sizeof(T);
        if (bytes < kHugePage / 2) return std::allocator<T>::allocate(n);
        const std::size_t rounded = (bytes + kHugePage - 1) / kHugePage * kHugePage;
        void* p = std::aligned_alloc(kHugePage, rounded);
        if (!p) throw std::bad_alloc();
#if defined(MADV_HUGEPAGE)
        madvise(p, rounded, MADV_HUGEPAGE);  // advice only: without it the pages stay small
#endif
        return static_cast<T*>(p);
    }
    void deallocate(T* p, std::size_t n) noexcept {
        if (n * sizeof(T) < kHugePage / 2)
            std::allocator<T>::deallocate(p, n);
        else
            std::free(p);
    }

    template <class U>
    void construct(U* p) noexcept {
        if constexpr (!(std::is_trivially_copyable_v<U> && std::is_trivially_destructible_v<U>))
            ::new (static_cast<void*>(p)) U;
    }
    template <class U, class... Args>
    void construct(U* p, Args&&... args) {
        ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
    }
};

}  // namespace sfft
