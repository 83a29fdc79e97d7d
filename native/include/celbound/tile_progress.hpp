// Finished tiles handed out while a render runs, so that a caller (Blender's render window) can show the
// image filling in (render/tile_collector.hpp collects them). The workers record a tile when its shading is
// done; the render's calling thread hands the recorded tiles over from its poll, at most once per interval,
// and once more at the end of shading or when a cancel (or an error) stops it.
#pragma once

#include "celbound/geometry.hpp"

#include <cstddef>
#include <functional>
#include <span>
#include <vector>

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

}  // namespace celbound
