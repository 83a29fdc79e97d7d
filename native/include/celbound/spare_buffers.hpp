// Spare per-pixel buffers of a scene's renders, for its next renders. A 1080p frame fills 90–110 MB of
// passes and scratch buffers; allocated afresh each frame, the allocator maps them again and the kernel
// zero-fills every page on its first touch (22–27 thousand page faults a frame). A render takes its
// buffers from here and hands back its scratch buffers when it finishes; a result's passes come back when
// their owner is done with them (the Python module: when numpy frees the array). Contents are not kept:
// every stage writes each pixel of the buffers it sizes. Thread-safe: renders on several threads and owners
// freeing results anywhere may share one.
#pragma once

#include "celbound/geometry.hpp"
#include "celbound/pixel_buffer.hpp"

#include <cstdint>
#include <mutex>
#include <tuple>
#include <vector>

namespace celbound {

class SpareBuffers {
public:
    // At most this many spare buffers of one element type (a frame uses up to four: its float passes and
    // the G-buffer's depth); beyond it, the smallest are let go.
    static constexpr std::size_t kSparesPerType = 4;

    // Sizes v to n elements (contents unset), in a spare buffer where v's own memory is too small and a
    // spare is large enough (the smallest such), else in v (allocating). T: one of the types below.
    template <class T>
    void take(PixelVector<T>& v, std::size_t n);

    // Keeps v's memory for a later take (v is left empty).
    template <class T>
    void give(PixelVector<T>&& v);

    // The memory the spares hold.
    std::size_t bytes() const;

    // Lets every spare go.
    void release();

private:
    template <class T>
    using Spares = std::vector<PixelVector<T>>;

    mutable std::mutex mutex_;
    std::tuple<Spares<vec4>, Spares<vec3>, Spares<float>, Spares<std::int32_t>, Spares<std::uint32_t>,
               Spares<std::uint64_t>, Spares<std::uint8_t>>
        spares_;
};

}  // namespace celbound
