#include "celbound/spare_buffers.hpp"

#include <algorithm>

namespace celbound {

template <class T>
void SpareBuffers::take(PixelVector<T>& v, std::size_t n) {
    if (v.capacity() < n) {
        std::lock_guard lock(mutex_);
        auto& spares = std::get<Spares<T>>(spares_);
        auto best = spares.end();
        for (auto it = spares.begin(); it != spares.end(); ++it)
            if (it->capacity() >= n && (best == spares.end() || it->capacity() < best->capacity())) best = it;
        if (best != spares.end()) {
            std::swap(v, *best);
            if (best->capacity() == 0) spares.erase(best);  // v had nothing worth keeping
        }
    }
    v.resize(n);
}

template <class T>
void SpareBuffers::give(PixelVector<T>&& v) {
    PixelVector<T> kept = std::move(v);
    v = PixelVector<T>{};
    if (kept.capacity() == 0) return;
    kept.clear();
    std::lock_guard lock(mutex_);
    auto& spares = std::get<Spares<T>>(spares_);
    spares.push_back(std::move(kept));
    if (spares.size() > kSparesPerType)
        spares.erase(std::min_element(spares.begin(), spares.end(),
                                      [](const auto& a, const auto& b) { return a.capacity() < b.capacity(); }));
}

std::size_t SpareBuffers::bytes() const {
    std::lock_guard lock(mutex_);
    std::size_t total = 0;
    std::apply(
        [&](const auto&... spares) {
            auto add = [&](const auto& list) {
                for (const auto& s : list) total += s.capacity() * sizeof(s[0]);
            };
            (add(spares), ...);
        },
        spares_);
    return total;
}

void SpareBuffers::release() {
    std::lock_guard lock(mutex_);
    std::apply([](auto&... spares) { (spares.clear(), ...); }, spares_);
}

// The element types the spares keep (spare_buffers.hpp's tuple).
template void SpareBuffers::take<vec4>(PixelVector<vec4>&, std::size_t);
template void SpareBuffers::give<vec4>(PixelVector<vec4>&&);
template void SpareBuffers::take<vec3>(PixelVector<vec3>&, std::size_t);
template void SpareBuffers::give<vec3>(PixelVector<vec3>&&);
template void SpareBuffers::take<float>(PixelVector<float>&, std::size_t);
template void SpareBuffers::give<float>(PixelVector<float>&&);
template void SpareBuffers::take<std::int32_t>(PixelVector<std::int32_t>&, std::size_t);
template void SpareBuffers::give<std::int32_t>(PixelVector<std::int32_t>&&);
template void SpareBuffers::take<std::uint32_t>(PixelVector<std::uint32_t>&, std::size_t);
template void SpareBuffers::give<std::uint32_t>(PixelVector<std::uint32_t>&&);
template void SpareBuffers::take<std::uint64_t>(PixelVector<std::uint64_t>&, std::size_t);
template void SpareBuffers::give<std::uint64_t>(PixelVector<std::uint64_t>&&);
template void SpareBuffers::take<std::uint8_t>(PixelVector<std::uint8_t>&, std::size_t);
template void SpareBuffers::give<std::uint8_t>(PixelVector<std::uint8_t>&&);

}  // namespace celbound
