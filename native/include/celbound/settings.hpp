// The settings of one render call and those of each part they configure: plain values with their
// defaults, free of any part's code, so that every part reads its own settings from here and the public
// API (render.hpp) needs no part's header.
#pragma once

#include "celbound/geometry.hpp"

#include <cstdint>

namespace celbound {

enum class Quantizer {
    Uniform,  // Q(x) = floor(x·B) / (B − 1), clamped so that x = 1 stays in the top band (eq. 2)
    Tau,      // Q_τ(x) = τ·floor(x / τ) (eq. 3)
};

// How the one-bounce indirect term is estimated: from the world-space irradiance cache (a smooth function
// of position and normal, indirect/irradiance_cache.hpp), or per pixel by Monte Carlo (bounce_samples
// cosine-weighted rays, the reference).
enum class IndirectEstimator { Cache, Path };

struct OutlineSettings {
    bool enabled = true;
    float width = 1.0f;            // diameter in pixels, or a fraction of the image height when relative
    bool width_relative = false;
    int reference_height = 0;      // > 0 (and not relative): widths are pixels at this image height
    vec3 color{0.0f};
    bool silhouette = true;        // edges between a surface and the background
    bool depth = true;
    float depth_threshold = 0.05f;  // relative depth difference
    bool normal = true;
    float normal_angle = 1.0471976f;  // radians (60°)
    bool object = true;
    bool material = true;
    // Width falloff with view depth: full width up to falloff_start, falloff_min times it from falloff_end
    // on, linear between (off while falloff_end <= falloff_start).
    float falloff_start = 0.0f;
    float falloff_end = 0.0f;
    float falloff_min = 0.25f;
};

enum class HierarchyKind { Bvh, Octree };

struct HierarchyOptions {
    HierarchyKind kind = HierarchyKind::Bvh;
    int octree_max_depth = 10;
    std::uint32_t octree_min_primitives = 8;  // a cell with this many triangles or fewer is a leaf
    // Split large triangles into cells (prune/hierarchy.hpp), so that a shadow or band edge across one
    // leaves the rest of it prunable.
    bool cells = true;
};

enum class PruningMode { Off, Exact, Paper };

enum class QueueOrder { DepthFirst, BestFirst };

struct PruneSettings {
    PruningMode mode = PruningMode::Exact;
    HierarchyOptions hierarchy;
    QueueOrder order = QueueOrder::DepthFirst;
    bool cone_split = false;    // BVH: split cost that also narrows normal cones
    bool paper_verify = false;  // paper mode: also shade pruned pixels exactly, to count the differences
};

// How primary visibility is found: a ray per pixel centre (the reference), or a visibility buffer by
// software rasterization (raster/visibility_raster.hpp) whose hits are the rays' own, bit for bit: the
// pixels it is not sure of trace their ray.
enum class Visibility { Rays, Raster };

struct RenderSettings {
    int width = 640;
    int height = 480;
    int bands = 2;
    Quantizer quantizer = Quantizer::Uniform;
    float tau = 0.05f;
    bool tau_auto = false;  // τ = 0.04 · mean scene lighting (Weber's law), measured per frame
    bool shadows = true;
    int bounces = 1;          // 0 or 1
    // The one-bounce estimator: the irradiance cache (smooth, view-independent, no rays per pixel) or
    // per-pixel Monte Carlo with bounce_samples rays (the reference).
    IndirectEstimator indirect = IndirectEstimator::Cache;
    int bounce_samples = 8;
    int indirect_resolution = 64;  // the cache's probes along the longest side of each automatic grid
    int indirect_rays = 64;        // the cache's rays per probe
    // Each light banded on its own and the bands summed (stacked bands where lights overlap). Evaluated in
    // full: pruning is suspended.
    bool per_light_bands = false;
    // Also return the unquantized lighting value of every pixel. It needs every pixel's exact lighting:
    // pruning is suspended.
    bool lighting_pass = false;
    OutlineSettings outline;
    bool hull = true;  // inverted-hull outlines of the materials that ask for one (independent of `outline`)
    // Extra samples for each pixel where a band, object, material, hull or highlight edge passes (0: none),
    // and soft line edges (the outline pass becomes a coverage in [0, 1]).
    int antialias = 0;
    int threads = 0;          // 0: all cores
    std::uint32_t seed = 0;
    int tile_size = 32;
    // Primary rays, and the first shadow ray shading casts at each pixel, by ray packets (packet.hpp: 8 x 8
    // pixel blocks traced together) or one ray at a time; both give the same hits and answers bit for bit,
    // so the same images, passes and ray counts. A switch for benchmarks and tests.
    bool packets = true;
    Visibility visibility = Visibility::Rays;
    // Exact pruning proves nodes lit or shadowed by shaft tests (shaft.hpp), so that shadowed lights can
    // count at a node's lower end. Off: no proofs (the bounds count no shadowed light), for comparisons.
    bool prove_visibility = true;
    // The part of the width × height frame to render, in pixels from the top-left corner, x1 and y1
    // exclusive (−1: to the edge). The result is region-sized (Blender's border render with crop).
    int region_x0 = 0;
    int region_y0 = 0;
    int region_x1 = -1;
    int region_y1 = -1;
    PruneSettings prune;
};

}  // namespace celbound
