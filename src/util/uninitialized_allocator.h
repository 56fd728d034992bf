// The allocator of the renderer's large per-pixel buffers (the image, the corner samples).
#pragma once

#include <memory>
#include <new>
#include <type_traits>
#include <utility>

namespace sfft {

// Leaves the elements a vector grows by uninitialised (`resize` without zeroing): the renderer
// writes every pixel of its image and every corner sample, from several threads, and zeroing
// them first would cost one thread the first touch of every page.
// Types whose objects the storage itself provides (trivially copyable and destructible, so
// implicit-lifetime) are not constructed at all, so member defaults (a Sample's) are not written
// either; others are default-initialised.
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
        if constexpr (!(std::is_trivially_copyable_v<U> && std::is_trivially_destructible_v<U>))
            ::new (static_cast<void*>(p)) U;
    }
    template <class U, class... Args>
    void construct(U* p, Args&&... args) {
        ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
    }
};

}  // namespace sfft
