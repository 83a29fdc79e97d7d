#include "shade/shade.hpp"

#include "accel/tree_walk.hpp"
#include "bounds/float_rounding.hpp"
#include "bounds/light_bounds.hpp"
#include "geometry/sampling.hpp"
#include "indirect/irradiance_cache.hpp"
#include "shade/direct_screen.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

namespace celbound {

namespace {

// The largest float that min distance … from a light to any geometry could give: a lower bound of the
// distance from p to the scene's geometry, by branch and bound over the two BVH levels (node boxes taken
// into world space).
double distance_to_geometry(const Scene& scene, const vec3& p) {
    double best = kInfinity;
    std::vector<std::uint32_t> stack;
    const glm::dvec3 q(p);
    for (const Instance& inst : scene.instances()) {
        const Mesh& mesh = *scene.meshes()[inst.mesh];
        if (mesh.bvh.nodes.empty()) continue;
        double d = 0.0;  // the entered node's distance, for its leaf
        auto closer = [&](std::uint32_t, const BvhNode& node) {
            const Bounds3 box = transform_bounds(inst.object_to_world, node.box);
            d = glm::length(q - glm::clamp(q, glm::dvec3(box.lo), glm::dvec3(box.hi)));
            return d < best;
        };
        walk_top_down(mesh.bvh.nodes, 0, stack, closer, [&](std::uint32_t, const BvhNode&) {
            best = d;
            return false;
        });
    }
    return best;
}

}  // namespace

double bounce_sample_bound(const Scene& scene) {
    double a_max = scene.instances().empty() ? 0.0 : static_cast<double>(max_albedo(default_material()));
    for (const Material& m : scene.materials()) a_max = std::max(a_max, static_cast<double>(max_albedo(m)));
    if (a_max <= 0.0) return 0.0;
    double e_sum = 0.0;
    for (const Light& light : scene.lights()) {
        if (!(light.energy > 0.0f)) continue;
        const double d = light.type == LightType::Sun ? kInfinity : distance_to_geometry(scene, light.position);
        e_sum += max_irradiance(light, d * (1.0 - 1e-5));
    }
    // Cosines of float unit vectors can exceed 1 by a few ulps; the margin covers those and the rounding of
    // the sum over lights and of the albedo product.
    const double margin = 1.0 + 1e-4 + 2.4e-7 * static_cast<double>(scene.lights().size());
    return a_max * (1.0 + 1e-5) * e_sum / kPi * margin;
}

bool traces_bounces(const ShadingOptions& o) {
    return o.bounces > 0 && o.indirect == IndirectEstimator::Path && o.bounce_samples > 0;
}

float cached_indirect(const LightingContext& c, const SurfacePoint& surface) {
    return c.cache ? c.cache->evaluate(surface.position, surface.shading_normal) : 0.0f;
}

float indirect_upper_bound(const LightingContext& c) {
    if (!traces_bounces(c.options)) return 0.0f;
    const double k = static_cast<double>(c.options.bounce_samples);
    return float_above(completed_sum_bound(0.0, c.options.bounce_samples, c.sample_bound) / k * (1.0 + 1.0 / 8388608.0));
}

namespace {

// Traces bounce direction `u` from the surface; true when it hits a surface of positive albedo, which it
// returns. Directions under the geometric surface (possible with interpolated normals) gather nothing.
bool trace_bounce(const Scene& scene, const SurfacePoint& surface, const vec2& u, ShadingCounters& counters,
                  SurfacePoint& q, float& a) {
    const vec3 dir = cosine_direction(surface.shading_normal, u.x, u.y);
    if (!(glm::dot(dir, surface.geometric_normal) > 0.0f)) return false;
    Ray ray;
    ray.origin = offset_origin(surface, dir);
    ray.direction = dir;
    ++counters.bounce_rays;
    Hit hit;
    if (!scene.closest_hit(ray, hit)) return false;
    q = scene.surface_at(ray, hit);
    a = albedo(scene.material(q.material), q);
    return a > 0.0f;
}

// The direct term's bounds from per-light terms and visibilities (1 lit, 0 shadowed or facing away, -1
// untested): the lower sum counts the lights proven lit, the upper one every light not proven shadowed,
// both in light order as the plain evaluation sums them. Returns how many lights are untested.
std::uint32_t direct_bounds(const LightTerm* terms, const std::int8_t* visible, std::size_t n, float& lo, float& hi) {
    float s_lo = 0.0f, s_hi = 0.0f;
    std::uint32_t untested = 0;
    for (std::size_t i = 0; i < n; ++i) {
        if (visible[i] == 1) s_lo += terms[i].value;
        if (visible[i] != 0) s_hi += terms[i].value;
        if (visible[i] == -1) ++untested;
    }
    lo = s_lo / kPi;
    hi = s_hi / kPi;
    return untested;
}

// Whether fl(fl(ambient + direct) + indirect) is decided for the float bounds given: both ends in one band,
// off its soft ramps. Then `out` gets that band and its flat value.
bool decided(const BandRule& rule, float ambient, float direct_lo, float direct_hi, float indirect_lo,
             float indirect_hi, PointShading& out) {
    const float lo = (ambient + direct_lo) + indirect_lo;
    const float hi = (ambient + direct_hi) + indirect_hi;
    if (!flat_range(rule, lo, hi)) return false;
    out.band = band_of(rule, lo);
    out.value = band_value(rule, out.band);
    return true;
}

// The shading of a point whose lighting is known exactly.
void finish(const BandRule& rule, float lighting, PointShading& out) {
    out.lighting = lighting;
    out.band = band_of(rule, lighting);
    out.value = tone_value(rule, lighting);
}

// Light i's visibility at the shaded point: the answer traced beforehand where there is one, else a ray.
bool visible_at(const Scene& scene, const SurfacePoint& surface, const LightTerm& term, std::size_t i,
                const KnownVisibility& known) {
    return i == known.light ? known.visible : light_visible(scene, surface, term);
}

// The indirect term's interval at a point before any ray: with the cache, the prune pass's bounds on its
// value where known has them (`bound`: not looked up yet), else the cached value itself; the path
// estimator's [0, indirect_upper_bound] (0 without a bounce).
struct IndirectRange {
    float lo = 0.0f;
    float hi = 0.0f;
    bool bound = false;
};

IndirectRange looked_up(const LightingContext& c, const SurfacePoint& surface, const KnownVisibility& known) {
    const float v = std::isnan(known.indirect) ? cached_indirect(c, surface) : known.indirect;
    return {v, v, false};
}

IndirectRange indirect_range(const LightingContext& c, const SurfacePoint& surface, const KnownVisibility& known) {
    if (!c.cache) return {0.0f, indirect_upper_bound(c), false};
    if (std::isnan(known.indirect) && known.indirect_hi < kInfinity) return {known.indirect_lo, known.indirect_hi, true};
    return looked_up(c, surface, known);
}

// Whether the branch and bound decides the band from the point's terms alone: the lights not yet tested
// anywhere in [shadowed, lit], the indirect term anywhere in its range. The range is the prune pass's
// bounds on the cached value first, where known has them (`by_bound` when they decide), else the cached
// value, looked up only then; `indirect` is left with the range last tried.
bool decided_without_rays(const LightingContext& c, const BandRule& rule, const ShadingScratch& scratch,
                          const SurfacePoint& surface, const KnownVisibility& known, IndirectRange& indirect,
                          bool& by_bound, PointShading& out) {
    float d_lo, d_hi;
    direct_bounds(scratch.terms.data(), scratch.visible.data(), scratch.terms.size(), d_lo, d_hi);
    indirect = indirect_range(c, surface, known);
    by_bound = indirect.bound && decided(rule, c.ambient, d_lo, d_hi, indirect.lo, indirect.hi, out);
    if (by_bound) return true;
    if (indirect.bound) indirect = looked_up(c, surface, known);
    return decided(rule, c.ambient, d_lo, d_hi, indirect.lo, indirect.hi, out);
}

// The plain full evaluation: every shadow ray, then every bounce sample with its shadow rays. With
// per-light bands each light is banded on its own, over the same ambient and indirect terms.
PointShading full_shading(const LightingContext& c, const SurfacePoint& surface, const BandRule& rule,
                          std::uint32_t pixel_x, std::uint32_t pixel_y, ShadingScratch& scratch,
                          ShadingCounters& counters, const KnownVisibility& known) {
    const Scene& scene = *c.scene;
    const ShadingOptions& o = c.options;
    std::vector<LightTerm>& terms = scratch.terms;
    std::vector<std::int8_t>& visible = scratch.visible;
    PointShading out;
    bool cast_shadow = false;
    for (std::size_t i = 0; i < terms.size(); ++i) {
        if (visible[i] != -1) continue;
        ++counters.shadow_rays;
        cast_shadow = true;
        visible[i] = visible_at(scene, surface, terms[i], i, known) ? 1 : 0;
    }
    float direct, unused;
    direct_bounds(terms.data(), visible.data(), terms.size(), direct, unused);
    out.path = cast_shadow ? ShadingPath::ShadowRays : ShadingPath::NoRays;
    float indirect = cached_indirect(c, surface);
    if (traces_bounces(o)) {
        out.path = ShadingPath::BounceRays;
        const vec2 rotation = pixel_rotation(o.seed, pixel_x, pixel_y);
        float sum = 0.0f;
        for (int k = 0; k < o.bounce_samples; ++k) {
            float a;
            SurfacePoint q;
            if (trace_bounce(scene, surface, bounce_sample(rotation, k, o.bounce_samples), counters, q, a))
                sum += a * direct_lighting(scene, q, o.shadows, counters);
        }
        indirect = sum / static_cast<float>(o.bounce_samples);
    }
    finish(rule, (c.ambient + direct) + indirect, out);
    if (o.per_light_bands && !terms.empty()) {
        std::int64_t bands = 0;  // τ bands can be huge: the sum saturates at the int32 range
        out.value = 0.0f;
        for (std::size_t i = 0; i < terms.size(); ++i) {
            const float own = (c.ambient + (visible[i] == 1 ? terms[i].value / kPi : 0.0f)) + indirect;
            bands = std::min<std::int64_t>(bands + band_of(rule, own), std::numeric_limits<std::int32_t>::max());
            out.value += tone_value(rule, own);
        }
        out.band = static_cast<std::int32_t>(bands);
    }
    return out;
}

}  // namespace

void point_terms(const LightingContext& c, const SurfacePoint& surface, ShadingScratch& scratch) {
    const auto& lights = c.scene->lights();
    const Material& material = c.scene->material(surface.material);
    scratch.terms.resize(lights.size());
    scratch.visible.resize(lights.size());
    const bool proofs = scratch.proven.size() == lights.size();
    scratch.proofs_applied = 0;
    for (std::size_t i = 0; i < lights.size(); ++i) {
        scratch.terms[i] = light_term(lights[i], surface);
        scratch.visible[i] = initial_visibility(c.options.shadows, lights[i], material, scratch.terms[i]);
        if (proofs && scratch.visible[i] == -1 && scratch.proven[i] != -1) {
            scratch.visible[i] = scratch.proven[i];
            ++scratch.proofs_applied;
        }
    }
}

namespace {

// The branch and bound's ray order: light a's shadow ray before b's when its term is larger, equal terms
// in light order. A NaN term counts as −∞: the order is strict and total, as std::sort needs.
bool ray_before(const std::vector<LightTerm>& terms, std::uint32_t a, std::uint32_t b) {
    auto key = [](float v) { return std::isnan(v) ? -std::numeric_limits<float>::infinity() : v; };
    const float ka = key(terms[a].value), kb = key(terms[b].value);
    return ka > kb || (ka == kb && a < b);
}

// The untested light the branch and bound casts its first ray to; kInvalidIndex where every light is known.
std::uint32_t largest_untested(const ShadingScratch& scratch) {
    std::uint32_t best = kInvalidIndex;
    for (std::uint32_t i = 0; i < scratch.visible.size(); ++i)
        if (scratch.visible[i] == -1 && (best == kInvalidIndex || ray_before(scratch.terms, i, best))) best = i;
    return best;
}

}  // namespace

std::uint32_t first_shadow_light(const LightingContext& c, const SurfacePoint& surface, const BandRule& rule,
                                 bool branch_and_bound, ShadingScratch& scratch, KnownVisibility& known) {
    known.indirect = kNaN;
    point_terms(c, surface, scratch);
    const auto untested = std::find(scratch.visible.begin(), scratch.visible.end(), std::int8_t{-1});
    if (untested == scratch.visible.end()) return kInvalidIndex;
    if (!branch_and_bound || c.options.per_light_bands)  // the full evaluation: in light order
        return static_cast<std::uint32_t>(untested - scratch.visible.begin());
    PointShading unused;
    IndirectRange range;
    bool by_bound;
    const bool decided_here = decided_without_rays(c, rule, scratch, surface, known, range, by_bound, unused);
    if (c.cache && !by_bound) known.indirect = range.lo;  // looked up: shade_point takes it
    return decided_here ? kInvalidIndex : largest_untested(scratch);
}

PointShading shade_point(const LightingContext& c, const SurfacePoint& surface, const BandRule& rule,
                         std::uint32_t pixel_x, std::uint32_t pixel_y, bool branch_and_bound,
                         ShadingScratch& scratch, ShadingCounters& counters, const KnownVisibility& known) {
    const Scene& scene = *c.scene;
    const auto& lights = scene.lights();
    const ShadingOptions& o = c.options;
    const bool with_bounce = traces_bounces(o);

    // Exact n·l of every light. visible: 1 lit, 0 shadowed or facing away, -1 not yet tested.
    if (!known.terms) point_terms(c, surface, scratch);
    std::vector<LightTerm>& terms = scratch.terms;
    std::vector<std::int8_t>& visible = scratch.visible;
    if (!branch_and_bound || o.per_light_bands)
        return full_shading(c, surface, rule, pixel_x, pixel_y, scratch, counters, known);

    // The lower sum counts only the lights proven lit, the upper one every light not proven shadowed; both
    // keep the order of the full sum.
    PointShading out;
    auto point_bounds = [&](float& lo, float& hi) { direct_bounds(terms.data(), visible.data(), terms.size(), lo, hi); };
    // The cache is looked up only where the prune pass's bounds on its value do not decide the band.
    IndirectRange indirect;
    bool by_bound;
    float d_lo, d_hi;
    if (decided_without_rays(c, rule, scratch, surface, known, indirect, by_bound, out)) {
        for (const std::int8_t v : visible) counters.shadow_rays_skipped += v == -1 ? 1 : 0;
        if (with_bounce) counters.bounce_samples_skipped += static_cast<std::uint64_t>(o.bounce_samples);
        counters.indirect_lookups_saved += by_bound ? 1 : 0;
        out.path = ShadingPath::NoRays;
        return out;
    }

    // Shadow rays, one light at a time, the largest term first (it narrows the interval most), until the
    // band is decided: which rays are cast changes no result, only how soon the bounds decide.
    std::vector<std::uint32_t>& order = scratch.ray_order;
    order.clear();
    for (std::uint32_t i = 0; i < lights.size(); ++i)
        if (visible[i] == -1) order.push_back(i);
    std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return ray_before(terms, a, b); });
    // With many lights, the bounds' test runs only where a running sum says it may pass (direct_screen.hpp).
    std::optional<DirectScreen> screen;
    if (order.size() >= DirectScreen::kMinLights) screen.emplace(rule, c.ambient, terms, visible, indirect.lo, indirect.hi);
    bool cast_shadow = false;
    for (std::size_t k = 0; k < order.size(); ++k) {
        const std::uint32_t i = order[k];
        ++counters.shadow_rays;
        cast_shadow = true;
        visible[i] = visible_at(scene, surface, terms[i], i, known) ? 1 : 0;
        if (screen) {
            screen->tested(terms[i].value, visible[i] == 1);
            if (!screen->may_decide()) continue;
        }
        point_bounds(d_lo, d_hi);
        if (decided(rule, c.ambient, d_lo, d_hi, indirect.lo, indirect.hi, out)) {
            counters.shadow_rays_skipped += order.size() - k - 1;
            if (with_bounce) counters.bounce_samples_skipped += static_cast<std::uint64_t>(o.bounce_samples);
            out.path = ShadingPath::ShadowRays;
            return out;
        }
    }
    point_bounds(d_lo, d_hi);
    const float direct = d_lo;  // every visibility is known now: d_lo == d_hi == the full direct term
    out.path = cast_shadow ? ShadingPath::ShadowRays : ShadingPath::NoRays;
    if (!with_bounce) {  // the indirect term is known: the cached value (lo == hi), or 0
        finish(rule, (c.ambient + direct) + indirect.lo, out);
        return out;
    }

    // Bounce samples. The plain evaluation sums a·L_direct(q) over the samples in order; the branch and
    // bound keeps each sample's value as an interval (visibility at q unknown until its shadow ray is
    // cast, untraced samples anywhere in [0, L̂]) and stops as soon as the band is decided.
    out.path = ShadingPath::BounceRays;
    const int samples = o.bounce_samples;
    const float count = static_cast<float>(samples);
    const vec2 rotation = pixel_rotation(o.seed, pixel_x, pixel_y);
    const std::size_t n = lights.size();
    auto& sample = scratch.samples;
    sample.assign(static_cast<std::size_t>(samples), BounceSample{});
    scratch.sample_terms.resize(static_cast<std::size_t>(samples) * n);
    scratch.sample_visible.resize(static_cast<std::size_t>(samples) * n);
    // A sample's value bounds from its lights: lo counts lights proven lit, hi also the untested ones.
    auto update = [&](int k) {
        BounceSample& b = sample[static_cast<std::size_t>(k)];
        const LightTerm* t = scratch.sample_terms.data() + static_cast<std::size_t>(k) * n;
        const std::int8_t* v = scratch.sample_visible.data() + static_cast<std::size_t>(k) * n;
        float q_lo, q_hi;  // the direct term at the sample's point
        b.unknown = direct_bounds(t, v, n, q_lo, q_hi);
        b.lo = b.albedo * q_lo;
        b.hi = b.albedo * q_hi;
    };
    // Is the band decided with `traced` samples known as intervals and the rest in [0, L̂]? (With every
    // sample traced and every visibility known, the sums are the plain evaluation's sums, term for term,
    // and `exact` is its lighting value.)
    float exact = 0.0f;
    auto check = [&](int traced) {
        float sum_lo = 0.0f, sum_hi = 0.0f;
        for (int k = 0; k < traced; ++k) {
            sum_lo += sample[static_cast<std::size_t>(k)].lo;
            sum_hi += sample[static_cast<std::size_t>(k)].hi;
        }
        const float lo = sum_lo / count;
        const float hi = traced == samples
                             ? sum_hi / count
                             : float_above(completed_sum_bound(sum_hi, samples - traced, c.sample_bound) / samples *
                                           (1.0 + 1.0 / 8388608.0));
        exact = (c.ambient + direct) + lo;
        return decided(rule, c.ambient, direct, direct, lo, hi, out);
    };
    auto skipped_shadows = [&](int traced) {
        std::uint64_t left = 0;
        for (int k = 0; k < traced; ++k) left += sample[static_cast<std::size_t>(k)].unknown;
        counters.shadow_rays_skipped += left;
    };
    for (int k = 0; k < samples; ++k) {
        BounceSample& b = sample[static_cast<std::size_t>(k)];
        LightTerm* t = scratch.sample_terms.data() + static_cast<std::size_t>(k) * n;
        std::int8_t* v = scratch.sample_visible.data() + static_cast<std::size_t>(k) * n;
        if (trace_bounce(scene, surface, bounce_sample(rotation, k, samples), counters, b.point, b.albedo)) {
            const Material& at = scene.material(b.point.material);
            for (std::size_t i = 0; i < n; ++i) {
                t[i] = light_term(lights[i], b.point);
                v[i] = initial_visibility(o.shadows, lights[i], at, t[i]);
            }
        } else {
            std::fill(v, v + n, std::int8_t{0});
            b.albedo = 0.0f;
        }
        update(k);
        // Decided with this sample still unshadowed? Otherwise test its lights one at a time.
        bool done = check(k + 1);
        for (std::size_t i = 0; i < n && !done; ++i) {
            if (v[i] != -1) continue;
            ++counters.shadow_rays;
            v[i] = light_visible(scene, b.point, t[i]) ? 1 : 0;
            update(k);
            done = check(k + 1);
        }
        if (done) {
            counters.bounce_samples_skipped += static_cast<std::uint64_t>(samples - k - 1);
            skipped_shadows(k + 1);
            return out;
        }
    }
    finish(rule, exact, out);  // every sample and visibility known: on a soft ramp, the exact value decides
    return out;
}

}  // namespace celbound
