// Finished tiles handed out while a render runs, so that a caller (Blender's render window) can show the
// image filling in. The workers record a tile when its shading is done; the render's calling thread hands
// the recorded tiles over from its poll, at most once per interval, and once more at the end of shading or
// when a cancel (or an error) stops it.
#pragma once

#include "celbound/geometry.hpp"

#include <chrono>
#include <cstddef>
#include <functional>
#include <mutex>
#include <span>
#include <vector>

#include "celbound/thread_pool.hpp"

namespace celbound {

// A tile whose shading is done: its rectangle in the result's pixels (the requested region, top row first,
// x1 and y1 exclusive) and its colour there. The colour is the shaded image's, hull shells included, before
// the full-frame passes that follow shading: anti-aliasing of edge pixels and outlines (with either on, the
// final image differs from the tile at those pixels only). The pointer is valid during the call only.
struct FinishedTile {
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
    const vec4* pixels = nullptr;  // the colour of (x0, y0)
    std::size_t row_stride = 0;    // pixels from one row of the tile to the next
};

// Called on the render's calling thread (never on a worker, like PollFn) with the tiles finished since
// the last call, each exactly once over a render, and the number of tiles the result has in all.
using TileFn = std::function<void(std::span<const FinishedTile> tiles, std::size_t tiles_total)>;

struct TileProgress {
    TileFn deliver;         // empty: no tiles are handed out (and nothing is recorded)
    double interval = 0.1;  // seconds at least between two calls while shading runs (the last call comes anyway)
};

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
