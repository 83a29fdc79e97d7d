// The state of one render call that its stages share (render/stages.hpp): the settings, the traced
// region, the G-buffer, the lighting context and band rules, the prune pass's decisions, the hulls, the
// result and its stats, the thread pool and the poll. The stages are free functions over it and never call
// one another; the per-pixel questions two stages ask (a pixel's band rule, its pruned decision, the colour
// of a shaded point) are its member functions.
#pragma once

#include "base/thread_pool.hpp"
#include "celbound/frame_caches.hpp"
#include "celbound/render.hpp"
#include "lines/hull.hpp"
#include "prune/prune.hpp"
#include "render/gbuffer.hpp"
#include "shade/highlight.hpp"
#include "shade/shade.hpp"
#include "shade/tint.hpp"
#include "shade/toon.hpp"

#include <chrono>
#include <cstdint>
#include <memory>
#include <vector>

namespace celbound {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start);

// The prune pass's code for a pixel shaded without rays because visibility proofs answered its shadow
// tests (after ShadingPath's 0..3).
constexpr std::int32_t kPruneProvenNoRays = 4;

// Primary visibility and the first shadow rays work in blocks of kPacketBlock x kPacketBlock pixels (one
// packet each).
constexpr int kPacketBlock = 8;

// A rectangle of pixels, x1 and y1 exclusive.
struct Tile {
    int x0, y0, x1, y1;
};

// Calls block(bx, by, w, h) for each kPacketBlock x kPacketBlock block of the tile (smaller at its edges).
template <class BlockFn>
void for_each_block(const Tile& tile, BlockFn&& block) {
    for (int by = tile.y0; by < tile.y1; by += kPacketBlock)
        for (int bx = tile.x0; bx < tile.x1; bx += kPacketBlock)
            block(bx, by, std::min(kPacketBlock, tile.x1 - bx), std::min(kPacketBlock, tile.y1 - by));
}

std::vector<Tile> make_tiles(int width, int height, int size);

// A poll for one stage: maps the stage's own fraction into the whole render's progress.
// Also asks once up front, so that a cancel is seen before a stage starts, however short it is.
PollFn stage_poll(const PollFn& poll, double begin, double end);

struct FrameContext {
    FrameContext(Scene& scene, const RenderSettings& settings, FrameCaches& caches, const PollFn& poll,
                 const TileProgress& tile_progress);

    // Per-pixel questions of the shading and anti-aliasing stages.
    const BandRule& rule_of(const SurfacePoint& s) const;
    bool holdout_at(std::size_t p) const;
    const LeafDecision* decision_at(std::size_t p) const;
    const LeafDecision* pruned_decision(std::size_t p, bool& slack_failed) const;
    void bound_indirect(std::size_t p, KnownVisibility& known) const;
    bool set_proven(std::size_t p, ShadingScratch& scratch) const;
    Highlight highlight_of(const SurfacePoint& s, const Material& material, const Ray& ray, bool terms_known,
                           ShadingScratch& scratch, ShadingCounters& counters) const;
    // `terms`: the point's light terms where the shading computed them (lit_tint), else empty.
    vec3 surface_color(const SurfacePoint& s, const Material& material, float value, Highlight highlight,
                       std::span<const LightTerm> terms = {}) const;
    // A primary ray's colour where its front surface `front` (coloured `front_color`) may be blended: with a
    // Blend material of alpha a < 1, a·front + (1 − a)·(the layers behind, composited the same way, front to
    // back; render/blend_layers.cpp).
    vec4 blend_behind(const Ray& ray, const SurfacePoint& front, const vec4& front_color, std::uint32_t px,
                      std::uint32_t py, ShadingScratch& scratch, ShadingCounters& counters) const;

    Scene& scene;
    const RenderSettings& settings;
    FrameCaches& caches;
    const PollFn& poll;
    const TileProgress& tile_progress;  // finished tiles to the caller (shading stage)
    const Tile requested;  // the region the settings ask for: the result's (region.cpp: requested_region)
    const Tile region;     // the traced region of the full frame (region.cpp: traced_region)
    const int x0, y0, width, height;
    const std::size_t pixels;
    const bool pruning;
    ThreadPool pool;
    CameraFrame frame;
    std::vector<Tile> tiles;
    GBuffer g;
    LightingContext lighting;
    LightTint tint;
    float tau = 0.05f;
    std::vector<BandRule> rules;
    BandRule default_rule;
    PruneCache* cache = nullptr;                // the prune pass's cache, with pruning
    float origin_max = 0.0f;                    // primary_origin_magnitude (with pruning)
    PixelVector<std::uint64_t> smooth_region;   // per pixel: its pruned node's id where edges need only depth, else 0
                                                // (sized, not filled: shading writes every pixel)
    std::vector<LineStyle> styles;              // line styles (lines stage)
    std::unique_ptr<HullLayer> hulls;           // this frame's hull shells (null: none)
    std::vector<std::uint32_t> hull;            // per pixel: the material whose hull covers it, or kInvalidIndex
    std::vector<std::uint8_t> highlights;       // with antialias: per pixel, its Highlight
    vec4 background{0.0f};
    RenderResult result;
};

}  // namespace celbound
