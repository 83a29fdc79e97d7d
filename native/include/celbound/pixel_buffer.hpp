// Per-pixel buffers of a frame: std::vector with an allocator that default-initialises new elements, so
// that sizing a buffer of floats, integers or glm vectors writes nothing. A render's stages write every
// pixel of the buffers they own, in parallel, so each page is first touched (and faulted in) once, by the
// thread that fills it, instead of being zero-filled on one thread first.
//
// A stage that leaves a pixel unwritten then reads whatever the memory held: zeros from a fresh page,
// another frame's values from a spare buffer (spare_buffers.hpp). The sanitizer and fuzzing builds define
// CELBOUND_POISON_PIXELS, which fills each new element with NaN (floating point) or 0xA5 bytes (anything
// else), so such a read shows the same way in every run, whatever the buffer held before.
#pragma once

#include <cstring>
#include <limits>
#include <memory>
#include <new>
#include <type_traits>
#include <utility>
#include <vector>

namespace celbound {

#ifdef CELBOUND_POISON_PIXELS
template <class U>
void poison_pixel(U& value) {
    if constexpr (std::is_floating_point_v<U>) {
        value = std::numeric_limits<U>::quiet_NaN();
    } else if constexpr (requires { value.length(); value[0]; }) {  // a glm vector
        for (int i = 0; i < value.length(); ++i) poison_pixel(value[i]);
    } else {
        static_assert(std::is_trivially_copyable_v<U>);
        std::memset(static_cast<void*>(&value), 0xA5, sizeof(U));
    }
}
#endif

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
#ifdef CELBOUND_POISON_PIXELS
        poison_pixel(*p);
#endif
    }
    template <class U, class... Args>
    void construct(U* p, Args&&... args) {
        ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
    }
};

template <class T>
using PixelVector = std::vector<T, DefaultInitAllocator<T>>;

}  // namespace celbound
