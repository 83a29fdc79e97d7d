// The collector of one render's finished tiles (celbound/tile_progress.hpp): the shading stage records
// tiles from its workers, and the calling thread hands them over from the stage's poll.
#pragma once

#include "base/thread_pool.hpp"
#include "celbound/tile_progress.hpp"

#include <chrono>
#include <cstddef>
#include <mutex>
#include <vector>

namespace celbound {

// One render's collector. `image` holds the traced region (`traced_width` × `traced_height` pixels, tiles
// of `tile_size` from its top-left corner); the result is its sub-rectangle of `width` × `height` pixels at
// (`offset_x`, `offset_y`) (the traced region can be wider: outlines and anti-aliasing need a margin).
class TileCollector {
public:
    TileCollector(const TileProgress& progress, const vec4* image, int traced_width, int traced_height, int tile_size,
                  int offset_x, int offset_y, int width, int height);
    // On the way out of a cancelled (or failed) shading stage: hands over what was finished, swallowing
    // any error the call raises (the cancel is what propagates).
    ~TileCollector();
    TileCollector(const TileCollector&) = delete;
    TileCollector& operator=(const TileCollector&) = delete;

    bool enabled() const { return static_cast<bool>(progress_.deliver); }
    std::size_t tiles_total() const { return total_; }

    // Any thread: the tile [x0, x1) × [y0, y1) of the traced region is shaded (its pixels are final
    // for this stage and no longer written).
    void finished(int x0, int y0, int x1, int y1);
    // The stage's poll with the hand-over in front of it (`inner` itself when nothing is handed out).
    PollFn poll(PollFn inner);
    // Calling thread: hands over every tile recorded and not yet handed over.
    void deliver_all();

private:
    void deliver_if_due();

    const TileProgress& progress_;
    const vec4* image_;
    const int traced_width_, offset_x_, offset_y_, width_, height_;
    std::size_t total_ = 0;
    std::mutex mutex_;
    std::vector<FinishedTile> pending_;  // recorded by the workers, clipped to the result
    std::vector<FinishedTile> handing_;  // the calling thread's copy of a batch being handed over
    std::chrono::steady_clock::time_point last_;
};

}  // namespace celbound
