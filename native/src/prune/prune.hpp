// The prune pass (docs/pruning.md, "The pipeline"): a work queue over each visible instance's pruning hierarchy that
// marks a node "pruned" when every value its pixels' lighting could take lies in one band, and splits the
// others. Node results do not depend on the camera, so they are kept across renders while the lighting,
// the settings that shape it and the geometry stay the same.
#pragma once

#include "base/thread_pool.hpp"
#include "celbound/settings.hpp"
#include "prune/hierarchy.hpp"
#include "shade/shade.hpp"
#include "shade/toon.hpp"

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace celbound {

class Scene;

struct PruneStats {
    std::uint64_t nodes_total = 0;    // nodes of the hierarchies of the visible instances
    std::uint64_t nodes_visited = 0;  // nodes the queue reached this render
    std::uint64_t nodes_pruned = 0;   // of those, marked pruned
    std::uint64_t nodes_evaluated = 0;  // intervals computed this render (the rest reused)
    std::uint64_t nodes_reused = 0;
    // Visibility proofs (shaft.hpp) this render: nodes whose every triangle is proven lit / shadowed by a
    // light (counted per light), triangle verdicts computed, and their time.
    std::uint64_t nodes_proven_lit = 0;
    std::uint64_t nodes_proven_shadowed = 0;
    std::uint64_t shaft_tests = 0;
    double shaft_seconds = 0.0;
    double seconds = 0.0;
};

// A pixel's lookup: whether its leaf (on the side the camera sees) lies in a pruned node, and the lower
// end of that node's lighting interval, whose band is the pixel's band; pruned or not, the bounds on the
// cached indirect term there (below).
struct LeafDecision {
    float lighting_lo = 0.0f;
    bool pruned = false;
    // Of the pruned node: its index, its world normal cone's half-angle, and whether one material covers
    // it. Pixels of one such node with a narrow cone can have no object, material or normal edge between
    // them: the outline pass skips those tests there.
    std::uint32_t node = kInvalidIndex;
    float cone_angle = kPi;
    bool one_material = false;
    // The decision relies on visibility proofs, which hold for points within the shaft tests' surface slack
    // of their triangle: a pixel whose primary hit may stray further (surface_slack_holds) shades in full.
    bool proven = false;
    // Pruned or not: bounds on the irradiance cache's value at any hit in the leaf on this side, the
    // interval of the deepest node the pass evaluated over it (IrradianceCache::bounds over the node's box
    // and normal cone), which lets a pixel that shades decide its band before it looks the cache up;
    // [0, +inf] where the pass has none (no cache, or a leaf it did not reach).
    float indirect_lo = 0.0f;
    float indirect_hi = kInfinity;
};

// The surface slack of the shaft proofs the prune pass uses (ShaftOptions::surface_slack).
inline constexpr double kProofSurfaceSlack = 0.25;

// Whether a primary hit at world point p, on a ray whose origin has magnitude at most origin_max (max
// norm), lies within the proofs' surface slack of its exact triangle: p = o + t·d rounds by a few ulps of
// |o| and t·|d| (the watertight test's t by some more), against the slack's kProofSurfaceSlack·1e-4·max(1, |p|∞).
// The watertight test's t rounds by ulps of the hit triangle's coordinates (relative to the origin), not
// of |p|: triangle_magnitude is the largest of them (max norm, world space, and object space scaled by the
// instance's ‖matrix‖∞), so that a huge ground triangle seen near the origin does not count as within the slack.
bool surface_slack_holds(const vec3& p, float origin_max, double triangle_magnitude = 0.0);

// Everything the pass needs from the render.
struct PruneInputs {
    const LightingContext* lighting = nullptr;
    const std::vector<BandRule>* rules = nullptr;  // per scene material
    const BandRule* default_rule = nullptr;
    float indirect_hi = 0.0f;  // upper bound of the float indirect estimate
    float tau = 0.05f;         // paper mode's width limit
    bool prove_visibility = true;  // exact mode: shaft proofs let lights count at a node's lower end
    std::string signature;     // every input that node results depend on
};

// Per-scene state of pruning: the hierarchies per mesh and the node results per instance.
class PruneCache {
public:
    PruneCache();
    ~PruneCache();
    PruneCache(const PruneCache&) = delete;
    PruneCache& operator=(const PruneCache&) = delete;

    // The pruning hierarchy of a mesh (built on first use, rebuilt when the mesh's BVH or the options
    // changed; with a pool, meshes build in parallel). Returns the seconds spent building.
    double prepare_hierarchies(const Scene& scene, const PruneSettings& settings, ThreadPool* pool = nullptr);
    const PruneHierarchy& hierarchy(std::uint32_t mesh) const;

    // The leaf of the hierarchy that a pixel's hit stands in: its triangle's leaf, or for a triangle split
    // into cells the cell holding the hit at world point `position` (on a primary ray whose origin has
    // max-norm at most origin_max); kInvalidIndex where no leaf covers the hit for certain (the pixel then
    // shades in full). After prepare_hierarchies().
    // `memo` keeps the last split triangle's set-up (neighbouring pixels mostly share one): one per thread.
    struct LocateMemo {
        std::uint32_t instance = kInvalidIndex, triangle = kInvalidIndex;
        glm::dvec3 w0{0.0}, to_b1{0.0}, to_b2{0.0};  // b1 = to_b1·(p − w0), b2 = to_b2·(p − w0)
        double height = 0.0;
        bool valid = false;
    };
    std::uint32_t locate(const Scene& scene, std::uint32_t instance, std::uint32_t triangle, const vec3& position,
                         float origin_max, LocateMemo& memo) const;

    // Runs the pass for the visible (instance, leaf, side) triples of a frame, given as per-pixel arrays
    // (instance == kInvalidIndex for background, leaf from locate(); kInvalidIndex: none), and resolves each
    // visible leaf. With a pool, the visible instances are processed in parallel; the results and stats
    // are the same for every thread count.
    PruneStats run(const Scene& scene, const PruneSettings& settings, const PruneInputs& inputs,
                   std::span<const std::uint32_t> pixel_instance, std::span<const std::uint32_t> pixel_leaf,
                   std::span<const std::uint8_t> pixel_back_facing, ThreadPool* pool = nullptr,
                   const PollFn& poll = {});

    // After run(): the decision for a visible leaf.
    const LeafDecision& decision(std::uint32_t instance, std::uint32_t leaf, bool back_facing) const;

    // After run(): what the visibility proofs of this render know of light `light` at a hit on `triangle`
    // in `leaf` (its triangle's verdict, or its cell's): 1 lit (no shadow ray from it can be blocked), 0
    // shadowed, -1 unknown (not proven, or no proofs this render). Valid for points within the proofs'
    // surface slack of the triangle (surface_slack_holds).
    std::int8_t proven_visibility(std::uint32_t light, std::uint32_t instance, std::uint32_t triangle,
                                  std::uint32_t leaf) const;

    std::size_t memory_bytes() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace celbound
