// The one-bounce indirect term as a world-space irradiance cache (docs/indirect.md): grids of probes, each
// storing one-bounce lighting for the six axis directions (an ambient cube), interpolated trilinearly with
// a facing weight and blended across nested grids. Its value at a surface point is a convex combination of
// stored probe values and depends on the point's position and shading normal alone, so
//   * banding it gives band edges that are smooth curves and stay put when the camera moves, and
//   * a region's indirect interval is the min and max of the probe values that can reach it (bounds()).
// The cache depends on the scene's geometry, materials and lights only: it is kept across renders while
// those stay the same (camera-only changes reuse it).
#pragma once

#include "base/thread_pool.hpp"
#include "bounds/light_bounds.hpp"
#include "celbound/cone.hpp"

#include <cstdint>
#include <vector>

namespace celbound {

class Scene;

struct IrradianceCacheOptions {
    bool shadows = true;  // the probes' bounce hits are lit with hard shadows, as the path estimator's are
    int resolution = 64;  // probes along the longest side of each automatic grid (at most 16384 a grid)
    int rays = 64;        // rays per probe (spherical Fibonacci directions)
    // The most shadow rays at a probe ray's hit: where more lights need one, they are sampled by their
    // unshadowed terms (sampled_direct_lighting), so that a scene of many lights builds in about the time of
    // one of a few.
    int light_samples = 4;
    bool operator==(const IrradianceCacheOptions&) const = default;
};

struct IrradianceCacheStats {
    double seconds = 0.0;  // building the cache this render (0 when reused)
    std::uint64_t grids = 0;
    std::uint64_t probes = 0;
    std::uint64_t probes_invalid = 0;  // inside geometry: filled from valid neighbours
    std::uint64_t rays = 0;            // rays of the build: probe rays and the shadow rays at their hits
    std::uint64_t memory_bytes = 0;
    bool reused = false;
};

// One-bounce lighting L_indirect(d) for the six axis directions d = +x, −x, +y, −y, +z, −z. For a unit
// normal n the cube gives Σ_i n_i²·(face(+e_i) + face(−e_i))/2 + n_i·(face(+e_i) − face(−e_i))/2: its even
// part as the ambient cube weights it, its odd part linear in n (irradiance_cache.cpp, cube_lookup).
struct AmbientCube {
    float face[6] = {0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
};

// A regular grid of probes at the centres of its cells. A point's lookup position is pushed along its
// normal by normal_bias (against light leaking through the surface it lies on), then clamped to the probe
// centres; inside `falloff` of the box's faces the grid fades out towards the next grid (0: never fades,
// the last, global grid).
struct ProbeGrid {
    Bounds3 box;
    glm::ivec3 dims{2};  // at least 2 along each axis
    vec3 cell{1.0f};
    float normal_bias = 0.0f;
    float falloff = 0.0f;
    std::vector<AmbientCube> probes;  // x fastest, then y, then z
    std::vector<std::uint8_t> valid;  // 0: the probe sees back faces (inside geometry)

    std::size_t index(int x, int y, int z) const {
        return (static_cast<std::size_t>(z) * static_cast<std::size_t>(dims.y) + static_cast<std::size_t>(y)) *
                   static_cast<std::size_t>(dims.x) +
               static_cast<std::size_t>(x);
    }
    vec3 probe_position(int x, int y, int z) const {
        return box.lo + (vec3(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)) + 0.5f) * cell;
    }
};

// Where probes go: the scene's Blender irradiance volumes, an automatic detail grid over the small objects
// when the scene is much larger than them, and always a global grid over all geometry (the fallback).
// Finest first: each grid fades into the ones after it.
std::vector<ProbeGrid> plan_grids(const Scene& scene, int resolution);

class IrradianceCache {
public:
    // Builds the cache for the scene's current content and these options, or keeps the one built for the
    // same; probes are independent, so any thread count gives the same bits. A cancel (poll) leaves no cache.
    const IrradianceCacheStats& prepare(const Scene& scene, const IrradianceCacheOptions& options, ThreadPool& pool,
                                        const PollFn& poll);

    // L_indirect at point p with shading normal n (any length > 0), computed in float.
    float evaluate(const vec3& p, const vec3& n) const;

    // An interval holding evaluate(p, n), as computed in float, for every p in `box` and every n in `cone`.
    Interval bounds(const Bounds3& box, const NormalCone& cone) const;

    bool empty() const { return grids_.empty(); }
    const std::vector<ProbeGrid>& grids() const { return grids_; }
    const IrradianceCacheStats& stats() const { return stats_; }
    // Changes with every rebuild: node results computed from the cache can tell.
    std::uint64_t version() const { return version_; }

private:
    std::vector<ProbeGrid> grids_;
    IrradianceCacheStats stats_;
    IrradianceCacheOptions options_;
    std::uint64_t content_version_ = 0;
    std::uint64_t version_ = 0;
    bool built_ = false;
};

}  // namespace celbound
