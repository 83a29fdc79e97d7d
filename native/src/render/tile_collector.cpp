#include "render/tile_collector.hpp"

#include <algorithm>
#include <utility>

namespace celbound {

TileCollector::TileCollector(const TileProgress& progress, const vec4* image, int traced_width, int traced_height,
                             int tile_size, int offset_x, int offset_y, int width, int height)
    : progress_(progress), image_(image), traced_width_(traced_width), offset_x_(offset_x), offset_y_(offset_y),
      width_(width), height_(height) {
    if (!enabled()) return;
    // The tiles of the traced region that meet the result (the others lie in its margin only).
    auto meeting = [tile_size](int begin, int end, int extent) {
        int n = 0;
        for (int t = 0; t < extent; t += tile_size) n += t < end && std::min(extent, t + tile_size) > begin;
        return n;
    };
    total_ = static_cast<std::size_t>(meeting(offset_x, offset_x + width, traced_width)) *
             static_cast<std::size_t>(meeting(offset_y, offset_y + height, traced_height));
    pending_.reserve(total_);
    handing_.reserve(total_);
}

TileCollector::~TileCollector() {
    if (!enabled()) return;
    try {
        deliver_all();
    } catch (...) {
    }
}

void TileCollector::finished(int x0, int y0, int x1, int y1) {
    if (!enabled()) return;
    const int cx0 = std::max(x0, offset_x_), cy0 = std::max(y0, offset_y_);
    const int cx1 = std::min(x1, offset_x_ + width_), cy1 = std::min(y1, offset_y_ + height_);
    if (cx0 >= cx1 || cy0 >= cy1) return;
    FinishedTile tile{cx0 - offset_x_, cy0 - offset_y_, cx1 - offset_x_, cy1 - offset_y_,
                      image_ + static_cast<std::size_t>(cy0) * static_cast<std::size_t>(traced_width_) +
                          static_cast<std::size_t>(cx0),
                      static_cast<std::size_t>(traced_width_)};
    std::lock_guard lock(mutex_);  // also orders the tile's pixel writes before the hand-over's reads
    pending_.push_back(tile);
}

PollFn TileCollector::poll(PollFn inner) {
    if (!enabled()) return inner;
    return [this, inner = std::move(inner)](double fraction) {
        deliver_if_due();
        return !inner || inner(fraction);
    };
}

void TileCollector::deliver_if_due() {
    const auto now = std::chrono::steady_clock::now();
    if (now - last_ < std::chrono::duration<double>(progress_.interval)) return;
    {
        std::lock_guard lock(mutex_);
        if (pending_.empty()) return;
    }
    last_ = now;
    deliver_all();
}

void TileCollector::deliver_all() {
    handing_.clear();
    {
        std::lock_guard lock(mutex_);
        std::swap(handing_, pending_);
    }
    if (handing_.empty()) return;
    progress_.deliver(std::span<const FinishedTile>(handing_), total_);
}

}  // namespace celbound
