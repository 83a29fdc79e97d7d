#include "render/frame_context.hpp"

#include "celbound/errors.hpp"
#include "render/stages.hpp"

#include <algorithm>

namespace celbound {

double seconds_since(Clock::time_point start) {
    return std::chrono::duration<double>(Clock::now() - start).count();
}

std::vector<Tile> make_tiles(int width, int height, int size) {
    std::vector<Tile> tiles;
    for (int y = 0; y < height; y += size)
        for (int x = 0; x < width; x += size)
            tiles.push_back({x, y, std::min(width, x + size), std::min(height, y + size)});
    return tiles;
}

// A poll for one stage: maps the stage's own fraction into the whole render's progress.
// Also asks once up front, so that a cancel is seen before a stage starts, however short it is.
PollFn stage_poll(const PollFn& poll, double begin, double end) {
    if (!poll) return {};
    if (!poll(begin)) throw Cancelled();
    return poll_slice(poll, begin, end);
}

FrameContext::FrameContext(Scene& scene_in, const RenderSettings& settings_in, FrameCaches& caches_in, const PollFn& poll_in,
                           const TileProgress& tile_progress_in)
    : scene(scene_in), settings(settings_in), caches(caches_in), poll(poll_in), tile_progress(tile_progress_in),
      requested(requested_region(settings_in)), region(traced_region(scene_in, settings_in)),
      x0(region.x0), y0(region.y0), width(region.x1 - region.x0), height(region.y1 - region.y0),
      pixels(static_cast<std::size_t>(width) * static_cast<std::size_t>(height)),
      pruning(pruning_runs(settings_in)), pool(settings_in.threads) {}

const BandRule& FrameContext::rule_of(const SurfacePoint& s) const {
    return s.material < rules.size() ? rules[s.material] : default_rule;
}

// Whether pixel p's visible surface belongs to a holdout instance.
bool FrameContext::holdout_at(std::size_t p) const {
    return g.instance[p] != kInvalidIndex && scene.instances()[g.instance[p]].options.holdout;
}

// The prune pass's decision for the leaf that pixel p sees (none without pruning).
const LeafDecision* FrameContext::decision_at(std::size_t p) const {
    if (!cache || g.leaf[p] == kInvalidIndex) return nullptr;
    return &cache->decision(g.instance[p], g.leaf[p], g.back_facing[p] != 0);
}

// Pixel p's pruned decision, or null where it shades: no pruned node, or one decided by visibility
// proofs that do not cover a hit this far from the primary ray's precision (surface_slack_holds).
const LeafDecision* FrameContext::pruned_decision(std::size_t p, bool& slack_failed) const {
    slack_failed = false;
    const LeafDecision* d = decision_at(p);
    if (!d || !d->pruned) return nullptr;
    if (d->proven && !g.slack_holds[p]) {
        slack_failed = true;
        return nullptr;
    }
    return d;
}

// The prune pass's bounds on the cached indirect term at pixel p (known.indirect_lo, indirect_hi), where
// it has them: the pixel's leaf's, on the side it sees.
void FrameContext::bound_indirect(std::size_t p, KnownVisibility& known) const {
    if (const LeafDecision* d = decision_at(p)) {
        known.indirect_lo = d->indirect_lo;
        known.indirect_hi = d->indirect_hi;
    }
}

// Fills scratch.proven with what the prune pass's visibility proofs know of each light at pixel p's
// triangle (where they cover its hit), or empties it. Returns whether some light is known.
bool FrameContext::set_proven(std::size_t p, ShadingScratch& scratch) const {
    scratch.proven.clear();
    if (!cache || g.leaf[p] == kInvalidIndex || !g.slack_holds[p]) return false;
    const std::size_t n = scene.lights().size();
    scratch.proven.resize(n);
    bool any = false;
    for (std::size_t i = 0; i < n; ++i) {
        scratch.proven[i] = cache->proven_visibility(static_cast<std::uint32_t>(i), g.instance[p], g.triangle[p], g.leaf[p]);
        any = any || scratch.proven[i] != -1;
    }
    return any;
}

// The highlight band at a point that the primary ray `ray` found; terms_known as for highlight_at.
Highlight FrameContext::highlight_of(const SurfacePoint& s, const Material& material, const Ray& ray, bool terms_known,
                       ShadingScratch& scratch, ShadingCounters& counters) const {
    const vec3 to_eye = unit_vector(-ray.direction, s.shading_normal);
    return highlight_at(lighting, material, s, to_eye, terms_known, scratch, counters);
}

// The colour of a shaded point: the band colour (times the texture), a highlight band's colour over it,
// plus emission (times the emission texture).
// Light and world colour tint it (tint.hpp): a function of the point alone, the same pruned or not.
vec3 FrameContext::surface_color(const SurfacePoint& s, const Material& material, float value, Highlight highlight,
                                 std::span<const LightTerm> terms) const {
    vec4 texel = material_texel(material, s.uv);
    if (s.colored) texel *= vec4(s.color, 1.0f);
    const vec3 lit = value > 0.0f ? lit_tint(tint, scene, s, terms) : vec3(1.0f);
    vec3 color = band_color(material, value, texel, tint.world, lit);
    if (highlight == Highlight::Specular) color = material.specular_color;
    if (highlight == Highlight::Rim) color = material.rim_color;
    vec3 glow = material.emission_color * material.emission_strength;
    if (material.emission_texture)
        glow *= vec3(sample_texture(*material.emission_texture, material.texture_mapping.apply(s.uv)));
    return color + glow;
}

}  // namespace celbound
