// Visibility proofs by shaft culling (Haines & Wallace), made exact per triangle: a triangle is proven lit
// by a light when no shadow ray that the renderer could cast from any of its points towards that light can
// hit anything (shade.hpp: shadow_ray, light_visible), and proven shadowed when every such ray hits one
// occluding triangle. Verdicts depend on geometry and lights only, never on the camera, so they can be kept
// across renders (ShaftVerdictCache) while Scene::content_version() stays the same.
//
// What "could cast" covers: a surface point anywhere within `surface_slack` of the origin offset of the
// triangle (as instance `instance` places it in the world; lighting/direct_light.cpp offset_origin), with its geometric
// normal as Scene::surface_at computes it in float, the ray towards the light's position (or a sun's
// direction) as sample_light gives it, tested against every instance that casts shadows by the float
// ray/triangle test of the any-hit walks. Every float rounding of that path is bounded from above and kept
// clear of by a margin (shaft.cpp says how), so a verdict never depends on how a rounding falls.
#pragma once

#include "celbound/light.hpp"
#include "celbound/scene.hpp"
#include "prune/hierarchy.hpp"

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <span>
#include <vector>

namespace celbound {

enum class ShaftVerdict : std::uint8_t {
    Unknown = 0,    // not tested yet (only a cache holds this)
    Lit = 1,        // no shadow ray from the triangle towards the light can hit anything
    Shadowed = 2,   // every shadow ray from the triangle towards the light hits one occluding triangle
    Undecided = 3,  // neither could be proven: the shadow rays must tell
};

struct ShaftOptions {
    // How far the surface points that the renderer shades may lie from their (exact, world-space)
    // triangle, as a fraction of the smallest origin offset over the triangle, 1e-4·max(1, |p|∞). Primary
    // hits o + t·d lie within a few float roundings of max(|o|, t·|d|) of it: callers whose cameras stand
    // so far off that this exceeds surface_slack·1e-4·max(1, |p|∞) must not use the verdicts (the
    // renderer's own offset would then not keep shadow rays off their surface either). In (0, 0.5].
    double surface_slack = 0.1;
    bool prove_shadowed = true;
    // Of the occluder triangles that a lit proof meets, how many are tried as the one that blocks all.
    int shadow_candidates = 4;
};

struct ShaftStats {
    std::uint64_t shaft_tests = 0;        // triangle × light verdicts computed
    std::uint64_t proven_lit = 0;
    std::uint64_t proven_shadowed = 0;
    std::uint64_t boxes_tested = 0;       // BVH node boxes (both levels) tested against shafts
    std::uint64_t candidates_tested = 0;  // occluder triangles tested against shafts
    std::uint64_t coplanar_skipped = 0;   // of them, on the receiver's own plane: never hit (exactly)
    double seconds = 0.0;

    ShaftStats& operator+=(const ShaftStats& other);
};

// Computes verdicts against one prepared scene (Scene::prepare() done; the scene must outlive the tester
// and stay unchanged while it is used). Holds per-thread scratch: use one tester per thread.
class ShaftTester {
public:
    explicit ShaftTester(const Scene& scene, const ShaftOptions& options = {});
    ~ShaftTester();
    ShaftTester(const ShaftTester&) = delete;
    ShaftTester& operator=(const ShaftTester&) = delete;

    // The verdict for mesh triangle `triangle` (an index into the instance's MeshData::triangles) of
    // `instance`, towards `light`; with `region`, for the part of the triangle within the triangle of
    // those barycentric (b1, b2) corners (a grown cell) instead: its shaded points are those within the
    // slack of that part, their normal the triangle's. Lit for a light that casts no shadows (no ray is
    // ever cast towards it); Undecided for degenerate, non-finite or grazing triangles and for anything
    // not proven.
    ShaftVerdict classify(std::uint32_t instance, std::uint32_t triangle, const Light& light,
                          const std::array<glm::dvec2, 3>* region = nullptr);

    bool triangle_proven_lit(std::uint32_t instance, std::uint32_t triangle, const Light& light) {
        return classify(instance, triangle, light) == ShaftVerdict::Lit;
    }

    // Lit (Shadowed) when every triangle of the set is; Undecided otherwise (Lit for an empty set).
    ShaftVerdict classify_all(std::uint32_t instance, std::span<const std::uint32_t> triangles, const Light& light);

    bool node_proven_lit(std::uint32_t instance, std::span<const std::uint32_t> triangles, const Light& light) {
        return classify_all(instance, triangles, light) == ShaftVerdict::Lit;
    }

    const ShaftStats& stats() const { return stats_; }
    void reset_stats() { stats_ = {}; }

private:
    struct Context;  // per-scene data and scratch (shaft.cpp)
    const Scene& scene_;
    ShaftOptions options_;
    std::unique_ptr<Context> context_;
    ShaftStats stats_;
};

// A one-off verdict (builds a tester: for many triangles, keep a ShaftTester).
bool triangle_proven_lit(const Scene& scene, std::uint32_t instance, std::uint32_t triangle, const Light& light);

// Verdicts per (light index, instance, receiver), computed on first use and kept while the scene's
// content_version() and the hierarchies' receivers stay the same. A receiver is a triangle or a cell of
// the instance's mesh's pruning hierarchy (PruneHierarchy::receiver_count). verdict()/node_verdict() may run on several threads at once, each with
// its own tester over the same scene and options; sync() may not run beside them.
class ShaftVerdictCache {
public:
    ShaftVerdictCache() = default;
    ShaftVerdictCache(const ShaftVerdictCache&) = delete;
    ShaftVerdictCache& operator=(const ShaftVerdictCache&) = delete;

    // Forgets every verdict if the scene's content or the receivers per mesh changed since the last sync
    // (or it is another scene's).
    void sync(const Scene& scene, const std::vector<std::size_t>& receivers_per_mesh);
    // Forgets every verdict (a hierarchy was rebuilt: its cells, and so the receivers, are others now).
    void forget() { table_.reset(); }

    // The verdict of scene.lights()[light] at (instance, receiver), `hierarchy` the instance's mesh's;
    // `tester` computes it when unknown.
    ShaftVerdict verdict(ShaftTester& tester, std::uint32_t light, std::uint32_t instance, std::uint32_t receiver,
                         const PruneHierarchy& hierarchy);

    // The verdict if verdict() was asked for it since the last new_epoch() (computed then or earlier), else
    // Unknown (never computes; safe beside verdict()). Epochs let a user see only what its current work
    // asked for, so that what it does with them does not depend on what earlier work happened to ask.
    ShaftVerdict known(std::uint32_t light, std::uint32_t instance, std::uint32_t receiver) const;
    void new_epoch() { ++epoch_; }

    // The verdict for a set of receivers of one instance (a hierarchy node's): Lit (Shadowed) when every
    // one is, else Undecided.
    ShaftVerdict node_verdict(ShaftTester& tester, std::uint32_t light, std::uint32_t instance,
                              std::span<const std::uint32_t> receivers, const PruneHierarchy& hierarchy);

    std::uint64_t version() const { return version_; }

private:
    using Slot = std::atomic<std::uint32_t>;  // the verdict in the low 2 bits, the epoch it was asked in above
    Slot* slots(std::uint32_t light, std::uint32_t instance);

    const Scene* scene_ = nullptr;
    std::uint64_t version_ = 0;
    std::uint32_t epoch_ = 1;
    std::size_t instance_count_ = 0;
    std::vector<std::size_t> receivers_;  // per mesh
    // Per (light, instance): a verdict per mesh triangle, allocated on first use (under allocate_mutex_).
    std::unique_ptr<std::atomic<Slot*>[]> table_;
    std::vector<std::unique_ptr<Slot[]>> storage_;
    std::mutex allocate_mutex_;
};

}  // namespace celbound
