#include "render/stages.hpp"

#include "render/tile_collector.hpp"
#include "scene/packet.hpp"

#include <algorithm>
#include <atomic>
#include <vector>

namespace celbound {

namespace {

// What the packet pass found at each pixel of a block, for its shading: the pixel's pruned decision and,
// where it is not pruned, the scratch that point_terms left (terms, visibility, proofs), kept per pixel.
struct BlockPixels {
    const LeafDecision* decision[kMaxPacketRays];
    bool slack_failed[kMaxPacketRays];
    bool asked[kMaxPacketRays] = {};  // decision and slack_failed are set (never without packets)
    std::uint32_t proofs_applied[kMaxPacketRays];
    std::vector<LightTerm> terms;       // kMaxPacketRays × lights
    std::vector<std::int8_t> visible;   // kMaxPacketRays × lights
    std::vector<std::int8_t> proven;    // kMaxPacketRays × lights, where has_proven[k]
    bool has_proven[kMaxPacketRays];

    void keep(int k, const ShadingScratch& scratch, std::size_t lights) {
        const std::size_t at = static_cast<std::size_t>(k) * lights;
        std::copy(scratch.terms.begin(), scratch.terms.end(), terms.begin() + static_cast<std::ptrdiff_t>(at));
        std::copy(scratch.visible.begin(), scratch.visible.end(), visible.begin() + static_cast<std::ptrdiff_t>(at));
        has_proven[k] = !scratch.proven.empty();
        if (has_proven[k])
            std::copy(scratch.proven.begin(), scratch.proven.end(), proven.begin() + static_cast<std::ptrdiff_t>(at));
        proofs_applied[k] = scratch.proofs_applied;
    }
    void restore(int k, ShadingScratch& scratch, std::size_t lights) const {
        const auto at = static_cast<std::ptrdiff_t>(static_cast<std::size_t>(k) * lights);
        const auto n = static_cast<std::ptrdiff_t>(lights);
        scratch.terms.assign(terms.begin() + at, terms.begin() + at + n);
        scratch.visible.assign(visible.begin() + at, visible.begin() + at + n);
        if (has_proven[k]) scratch.proven.assign(proven.begin() + at, proven.begin() + at + n);
        else scratch.proven.clear();
        scratch.proofs_applied = proofs_applied[k];
    }
};

// The shadow rays that shade_point casts first in the pixels of the w x h block at (bx, by) of the
// region, traced together as one packet (any_hits gives each exactly any_hit's answer); known[k] gets
// block pixel k's answer, or none where its shading casts no shadow ray or the pixel is not shaded, and
// `block` what the pass asked at each pixel (so that its shading does not ask it again).
void first_shadow_rays(const FrameContext& f, int bx, int by, int w, int h, ShadingScratch& scratch, KnownVisibility* known,
                       BlockPixels& block) {
    Ray rays[kMaxPacketRays];
    int slot[kMaxPacketRays];
    std::size_t n = 0;
    const std::size_t lights = f.scene.lights().size();
    for (int k = 0; k < w * h; ++k) {
        known[k] = KnownVisibility{};
        block.asked[k] = false;
        const std::size_t p = static_cast<std::size_t>(by + k / w) * f.width + static_cast<std::size_t>(bx + k % w);
        if (f.g.instance[p] == kInvalidIndex) continue;
        block.asked[k] = true;
        block.decision[k] = f.pruned_decision(p, block.slack_failed[k]);
        if (block.decision[k]) continue;
        f.set_proven(p, scratch);
        f.bound_indirect(p, known[k]);
        const SurfacePoint& s = f.g.surface[p];
        const std::uint32_t light = first_shadow_light(f.lighting, s, f.rule_of(s), f.pruning, scratch, known[k]);
        block.keep(k, scratch, lights);
        known[k].terms = true;
        if (light == kInvalidIndex) continue;
        known[k].light = light;
        rays[n] = shadow_ray(s, scratch.terms[light]);
        slot[n++] = k;
    }
    if (n == 0) return;
    std::uint8_t occluded[kMaxPacketRays];
    any_hits(f.scene, std::span<const Ray>(rays, n), std::span<std::uint8_t>(occluded, n));
    for (std::size_t i = 0; i < n; ++i) known[slot[i]].visible = occluded[i] == 0;
}

// Hulls cover what lies behind them (per tile, so that a finished tile shows them).
void cover_with_hulls(FrameContext& f, const Tile& tile) {
    if (f.hull.empty()) return;
    for (int y = tile.y0; y < tile.y1; ++y)
        for (int x = tile.x0; x < tile.x1; ++x) {
            const std::size_t p = static_cast<std::size_t>(y) * f.width + x;
            if (f.hull[p] != kInvalidIndex) f.result.image[p] = vec4(f.scene.material(f.hull[p]).hull_color, 1.0f);
        }
}

}  // namespace

// Lighting, band and colour of every pixel: a table look-up in pruned nodes, the branch and bound (or,
// with pruning off, the full evaluation) elsewhere.
void shade_pixels(FrameContext& f) {
    const auto start = Clock::now();
    f.result.width = f.width;
    f.result.height = f.height;
    // Sized, not filled: every pixel is written below, by the thread that shades its tile.
    SpareBuffers& buffers = f.caches.buffers();
    buffers.take(f.result.image, f.pixels);
    buffers.take(f.result.band, f.pixels);
    buffers.take(f.result.object, f.pixels);
    buffers.take(f.result.normal, f.pixels);
    if (f.settings.lighting_pass) buffers.take(f.result.lighting, f.pixels);
    if (f.settings.antialias > 0) f.highlights.assign(f.pixels, 0);
    const World& world = f.scene.world();
    f.background = world.transparent ? vec4(0.0f) : vec4(world.color * world.strength, 1.0f);
    const bool paper_verify = f.settings.prune.mode == PruningMode::Paper && f.settings.prune.paper_verify;
    const OutlineSettings& outline = f.settings.outline;
    if (f.pruning && outline.enabled) buffers.take(f.smooth_region, f.pixels);  // shading writes every pixel
    struct Counts {
        std::atomic<std::uint64_t> shadow{0}, bounce{0}, shadow_skipped{0}, bounce_skipped{0}, lookups_saved{0}, shaded{0},
            invocations{0}, differing{0}, slack{0}, proven{0};
        std::atomic<std::uint64_t> per_path[4] = {0, 0, 0, 0};
    } counts;
    // With packets, the first shadow ray of each pixel of an 8 x 8 block is traced with its neighbours'.
    const bool shadow_packets = f.settings.packets && f.settings.shadows && !f.scene.lights().empty();
    // Finished tiles go out as shading runs (on cancel too: the collector's destructor hands them over).
    TileCollector finished_tiles(f.tile_progress, f.result.image.data(), f.width, f.height, f.settings.tile_size,
                                 f.requested.x0 - f.x0, f.requested.y0 - f.y0, f.requested.x1 - f.requested.x0,
                                 f.requested.y1 - f.requested.y0);
    f.pool.parallel_for(
        f.tiles.size(),
        [&](std::size_t i) {
            const Tile& tile = f.tiles[i];
            ShadingCounters counters;
            ShadingScratch scratch;
            std::uint64_t shaded = 0, invocations = 0, differing = 0, slack_pixels = 0, proven_pixels = 0;
            std::uint64_t per_path[4] = {0, 0, 0, 0};
            // With packets: what the packet pass asked at each pixel of the block.
            BlockPixels block;
            if (shadow_packets) {
                const std::size_t lights = f.scene.lights().size();
                block.terms.resize(kMaxPacketRays * lights);
                block.visible.resize(kMaxPacketRays * lights);
                block.proven.resize(kMaxPacketRays * lights);
            }
            auto shade_pixel = [&](int x, int y, int k, const KnownVisibility& known) {
                const std::size_t p = static_cast<std::size_t>(y) * f.width + x;
                if (!f.smooth_region.empty()) f.smooth_region[p] = 0;  // set below in a pruned node's smooth region
                if (f.g.instance[p] == kInvalidIndex) {
                    f.result.image[p] = f.background;
                    f.result.band[p] = -1;
                    f.result.object[p] = -1;
                    f.result.normal[p] = vec3(0.0f);
                    if (!f.result.lighting.empty()) f.result.lighting[p] = 0.0f;
                    if (f.pruning) f.result.prune[p] = -1;
                    return;
                }
                const SurfacePoint& s = f.g.surface[p];
                if (f.holdout_at(p)) {  // a hole in the image; the object and normal passes keep it
                    f.result.image[p] = vec4(0.0f);
                    f.result.band[p] = -1;
                    f.result.object[p] = s.object_id;
                    f.result.normal[p] = s.shading_normal;
                    if (!f.result.lighting.empty()) f.result.lighting[p] = 0.0f;
                    if (f.pruning) f.result.prune[p] = -1;
                    return;
                }
                ++shaded;
                const Material& material = f.scene.material(s.material);
                const BandRule& rule = f.rule_of(s);
                // Full-frame coordinates: a region gets the same samples as a full render.
                const auto px = static_cast<std::uint32_t>(x + f.x0);
                const auto py = static_cast<std::uint32_t>(y + f.y0);
                PointShading shading;
                bool proof_code = false;  // shaded without rays because proofs answered its shadow tests
                bool slack_failed;
                const bool asked = block.asked[k];
                const LeafDecision* decision = asked ? block.decision[k] : f.pruned_decision(p, slack_failed);
                if (asked) slack_failed = block.slack_failed[k];
                const bool pruned = decision != nullptr;
                slack_pixels += slack_failed ? 1 : 0;
                // A pruned pixel's proofs matter only to its highlights' shadow tests; an unpruned one's the
                // packet pass asked already, with its terms (known.terms).
                if (known.terms) block.restore(k, scratch, f.scene.lights().size());
                else if (!pruned || material.has_highlights()) f.set_proven(p, scratch);
                else scratch.proven.clear();
                if (pruned) {
                    shading.band = band_of(rule, decision->lighting_lo);
                    shading.value = band_value(rule, shading.band);  // the node lies off soft ramps
                    shading.path = ShadingPath::Pruned;
                    // Two normals in a cone of half-angle θ are at most 2θ apart.
                    if (!f.smooth_region.empty() && decision->one_material &&
                        (!outline.normal || 2.0f * decision->cone_angle + 1e-3f < outline.normal_angle))
                        f.smooth_region[p] = ((std::uint64_t{f.g.instance[p]} << 33) ^
                                             (std::uint64_t{decision->node} << 1) ^ f.g.back_facing[p]) + 1;
                    if (paper_verify) {
                        ShadingCounters unused;
                        if (shade_point(f.lighting, s, rule, px, py, true, scratch, unused).band != shading.band)
                            ++differing;
                    }
                } else {
                    KnownVisibility here = known;  // with the pass's bounds on the indirect term
                    if (!known.terms) f.bound_indirect(p, here);  // (the packet pass set them where it ran)
                    shading = shade_point(f.lighting, s, rule, px, py, f.pruning, scratch, counters, here);
                    ++invocations;
                    if (scratch.proofs_applied > 0) {
                        ++proven_pixels;
                        if (shading.path == ShadingPath::NoRays) proof_code = true;
                    }
                }
                ++per_path[static_cast<int>(shading.path)];
                // The pixel's primary ray, where highlights or blend layers need it.
                const bool blended = material.alpha_mode == AlphaMode::Blend;
                const Ray ray = material.has_highlights() || blended
                                    ? primary_ray(f.frame, static_cast<float>(px) + 0.5f, static_cast<float>(py) + 0.5f)
                                    : Ray{};
                const Highlight highlight =
                    material.has_highlights() ? f.highlight_of(s, material, ray, !pruned, scratch, counters) : Highlight::None;
                if (!f.highlights.empty()) f.highlights[p] = static_cast<std::uint8_t>(highlight);
                // The point's light terms are in scratch where shade_point or the highlights computed them.
                const bool terms_known = !pruned || material.has_highlights();
                const vec4 color(f.surface_color(s, material, shading.value, highlight,
                                                 terms_known ? std::span<const LightTerm>(scratch.terms) : std::span<const LightTerm>{}),
                                 1.0f);
                f.result.image[p] = blended ? f.blend_behind(ray, s, color, px, py, scratch, counters) : color;
                f.result.band[p] = shading.band;
                f.result.object[p] = s.object_id;
                f.result.normal[p] = s.shading_normal;
                if (!f.result.lighting.empty()) f.result.lighting[p] = shading.lighting;
                if (f.pruning) f.result.prune[p] = proof_code ? kPruneProvenNoRays : static_cast<std::int32_t>(shading.path);
            };
            KnownVisibility known[kMaxPacketRays];  // without packets: nothing known (the defaults)
            for_each_block(tile, [&](int bx, int by, int w, int h) {
                if (shadow_packets) first_shadow_rays(f, bx, by, w, h, scratch, known, block);
                for (int dy = 0; dy < h; ++dy)
                    for (int dx = 0; dx < w; ++dx) shade_pixel(bx + dx, by + dy, dy * w + dx, known[dy * w + dx]);
            });
            counts.shadow += counters.shadow_rays;
            counts.bounce += counters.bounce_rays;
            counts.shadow_skipped += counters.shadow_rays_skipped;
            counts.bounce_skipped += counters.bounce_samples_skipped;
            counts.lookups_saved += counters.indirect_lookups_saved;
            counts.shaded += shaded;
            counts.invocations += invocations;
            counts.differing += differing;
            counts.slack += slack_pixels;
            counts.proven += proven_pixels;
            for (int k = 0; k < 4; ++k) counts.per_path[k] += per_path[k];
            cover_with_hulls(f, tile);
            finished_tiles.finished(tile.x0, tile.y0, tile.x1, tile.y1);
        },
        finished_tiles.poll(stage_poll(f.poll, 0.2, 0.9)));
    finished_tiles.deliver_all();
    RenderStats& stats = f.result.stats;
    stats.time_shading = seconds_since(start);
    stats.rays_shadow = counts.shadow;
    stats.rays_bounce = counts.bounce;
    stats.shadow_rays_skipped = counts.shadow_skipped;
    stats.bounce_samples_skipped = counts.bounce_skipped;
    stats.indirect_lookups_saved = counts.lookups_saved;
    stats.shading_invocations = counts.invocations;
    stats.pixels_shaded = counts.shaded;
    stats.pixels_pruned = counts.per_path[0];
    stats.pixels_no_rays = counts.per_path[1];
    stats.pixels_shadow_rays = counts.per_path[2];
    stats.pixels_bounce_rays = counts.per_path[3];
    stats.pixels_proof_slack = counts.slack;
    stats.pixels_proven_visibility = counts.proven;
    if (paper_verify) stats.paper_pixels_differing = static_cast<std::int64_t>(counts.differing.load());
}

}  // namespace celbound
