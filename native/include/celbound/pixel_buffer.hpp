// Per-pixel buffers of a frame: std::vector with an allocator that default-initialises new elements, so
// that sizing a buffer of floats, integers or glm vectors writes nothing. A render's stages write every
// pixel of the buffers they own, in parallel, so each page is first touched (and faulted in) once, by the
// thread that fills it, instead of being zero-filled on one thread first.
#pragma once

#include <memory>
#include <new>
#include <utility>
#include <vector>

namespace celbound {

template <class T>
struct DefaultInitAllocator : std::allocator<T> {
    template <class U>
    struct rebind {
        using other = DefaultInitAllocator<U>;
    };
    DefaultInitAllocator() = default;
    template <class U>
    DefaultInitAllocator(const DefaultInitAllocator<U>&) noexcept {}

    template <class U>
    void construct(U* p) noexcept(noexcept(::new(static_cast<void*>(p)) U)) {
        ::new (static_cast<void*>(p)) U;  // default-initialised: left as is for trivial types
    }
    template <class U, class... Args>
    void construct(U* p, Args&&... args) {
        ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
    }
};

template <class T>
using PixelVector = std::vector<T, DefaultInitAllocator<T>>;

}  // namespace celbound
