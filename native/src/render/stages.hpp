// The stages of one render call, in the order render.cpp runs them; each reads and writes the
// FrameContext and none calls another.
#pragma once

#include "render/frame_context.hpp"

#include <cstddef>

namespace celbound {

// validate.cpp: bytes of the per-pixel buffers of one render, and refusing up front what memory cannot hold.
std::size_t frame_bytes(std::size_t pixels);
void require_memory(std::size_t bytes);

// region.cpp: the region the settings ask for (x1, y1 of -1 resolved to the frame's edge); that region grown
// by the reach of lines and anti-aliasing; the crop back to it.
Tile requested_region(const RenderSettings& settings);
Tile traced_region(const Scene& scene, const RenderSettings& settings);
void crop_to_region(FrameContext& f);

// visibility_stage.cpp: this frame's hull shells; primary visibility into the G-buffer.
void build_hulls(FrameContext& f);
void trace_visibility(FrameContext& f);

// lighting_stage.cpp: the pruning hierarchies (before visibility), the irradiance cache, the lighting
// context with τ and band rules, the prune pass.
void prepare_pruning(FrameContext& f);
void prepare_indirect_cache(FrameContext& f);
void prepare_lighting(FrameContext& f);
void run_prune_pass(FrameContext& f);

// shading_stage.cpp: every pixel's lighting, band, colour and passes.
void shade_pixels(FrameContext& f);

// antialias_stage.cpp: more samples where an edge passes.
void antialias_edges(FrameContext& f);

// lines_stage.cpp: edges from the G-buffer drawn over the image, hull pixels.
void draw_outlines(FrameContext& f);

}  // namespace celbound
