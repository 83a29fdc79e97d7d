// Longer than 400 lines: the prune pass's cache, its per-instance state and the node evaluator share
// private types (node states, mesh entries) that no other file needs to see.
#include "prune/prune.hpp"

#include "accel/tree_walk.hpp"
#include "base/thread_pool.hpp"
#include "bounds/float_rounding.hpp"
#include "bounds/light_bounds.hpp"
#include "celbound/errors.hpp"
#include "celbound/scene.hpp"
#include "indirect/irradiance_cache.hpp"
#include "prune/shaft.hpp"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <mutex>

namespace celbound {

namespace {

enum NodeVerdict : std::uint8_t { kUnknown = 0, kPruned = 1, kRefine = 2 };

// Whether a node's visibility proofs were tried: not yet, not needed (they could not decide it, or it is
// decided without them), or tried (the proven result is known).
enum ProofState : std::uint8_t { kProofUntried = 0, kProofNotNeeded = 1, kProofTried = 2 };

// A node's interval and verdict on one side.
struct SideResult {
    std::uint8_t verdict = kUnknown;
    float lo = 0.0f;
    float width = 0.0f;
};

// Per side (front, back): the node's result without visibility proofs and, once tried, with them. Both are
// functions of the node alone; which of them a frame uses depends on its pixels there (proofs_pay).
struct NodeState {
    SideResult plain[2];
    SideResult proved[2];
    std::uint8_t proof[2] = {kProofUntried, kProofUntried};
    float cone_angle = kPi;     // the node's world normal cone (either side)
    bool one_material = false;  // a single material covers the node
    // Per side: the irradiance cache's interval over the node (LeafDecision::indirect_lo, indirect_hi).
    float indirect_lo[2] = {0.0f, 0.0f};
    float indirect_hi[2] = {kInfinity, kInfinity};
};

struct MeshEntry {
    std::uint64_t bvh_version = 0;
    HierarchyOptions options;
    std::size_t cell_budget = 0;
    bool valid = false;
    PruneHierarchy hierarchy;
    // Per leaf node that is not a cell, the mesh triangles whose leaf it is (CSR: leaf_triangles[offsets[n]
    // .. offsets[n + 1])).
    std::vector<std::uint32_t> leaf_offsets;
    std::vector<std::uint32_t> leaf_triangles;
    // Per node, the receivers its proofs test (prove_visibility): the triangles under it, a split
    // triangle counted once (its top cell); 1 for a cell.
    std::vector<std::uint32_t> receivers;
};

void index_leaf_triangles(MeshEntry& e) {
    const PruneHierarchy& h = e.hierarchy;
    e.leaf_offsets.assign(h.nodes.size() + 1, 0);
    auto is_triangle_leaf = [&](std::uint32_t n) { return n != kInvalidIndex && h.nodes[n].cell == kInvalidIndex; };
    for (const std::uint32_t leaf : h.leaf_of_triangle)
        if (is_triangle_leaf(leaf)) ++e.leaf_offsets[leaf + 1];
    for (std::size_t n = 0; n < h.nodes.size(); ++n) e.leaf_offsets[n + 1] += e.leaf_offsets[n];
    e.leaf_triangles.assign(e.leaf_offsets.back(), 0);
    std::vector<std::uint32_t> cursor(e.leaf_offsets.begin(), e.leaf_offsets.end() - 1);
    for (std::uint32_t t = 0; t < h.leaf_of_triangle.size(); ++t)
        if (is_triangle_leaf(h.leaf_of_triangle[t])) e.leaf_triangles[cursor[h.leaf_of_triangle[t]]++] = t;

    // Receivers per node: children come after their parents (hierarchy.hpp), so a reverse sweep has
    // every child's count before its parent's.
    e.receivers.assign(h.nodes.size(), 0);
    for (std::size_t n = h.nodes.size(); n-- > 0;) {
        const PruneNode& node = h.nodes[n];
        if (node.cell != kInvalidIndex) {  // one receiver, whatever cells lie below it
            e.receivers[n] = 1;
            continue;
        }
        std::uint32_t count = e.leaf_offsets[n + 1] - e.leaf_offsets[n];
        for (std::uint32_t c = node.first_child; c < node.first_child + node.child_count; ++c) count += e.receivers[c];
        e.receivers[n] = count;
    }
}

// The most receivers a node may hold for its visibility to be proven (verdicts are cached per receiver,
// so a failed proof is not repeated, but a node this large is rarely lit or shadowed as a whole).
constexpr std::size_t kMaxProofTriangles = 4096;

// The fewest pixels per receiver that a node must cover this frame for its visibility proofs to be tried
// (proofs_pay). A shaft test costs some 5–7 µs of one core on the bench scenes (it was 7–10 µs before its
// separating-axis tests took two axes at a time, when this bar was 8), about what shading 5–10 pixels in
// full costs (their shadow rays and lighting): a dense mesh seen small (a pixel or less per triangle, half
// of them hidden) made a still's first frame cost 2–2.5× its unpruned time in proofs that its pixels could
// never repay. Verdicts are kept across frames, so a lower bar than the one frame's break-even still pays
// where the camera lingers. At 4 a first frame spends about what it spent at 8 with the slower tests, and
// the crowd's figures (about 2 pixels a triangle) prune 4 points more of the frame (docs/pruning.md).
constexpr std::uint32_t kProofPixelsPerReceiver = 4;

// The fewest pixels a cell node must cover this frame for the pass to split it: each child costs a node
// evaluation and a shaft test per light, about what shading a few dozen pixels in full costs.
constexpr std::uint32_t kMinCellPixels = 64;
// The same for any other node: a node evaluation (light and indirect bounds over its box and cone) costs
// about what shading two or three pixels in full does, and the children of a node this small seldom prune.
constexpr std::uint32_t kMinSplitPixels = 16;

// Whether the pass may split a node that covers `pixels` of this frame (both sides): its pixels shade in
// full otherwise.
bool pass_splits(const PruneNode& node, std::uint32_t pixels) {
    return pixels >= (node.cell == kInvalidIndex ? kMinSplitPixels : kMinCellPixels);
}

// Whether a node of `receivers` receivers that covers `pixels` of this frame tries its visibility proofs.
bool proofs_pay(std::uint32_t receivers, std::uint32_t pixels) {
    return receivers <= kMaxProofTriangles &&
           std::uint64_t{pixels} >= std::uint64_t{kProofPixelsPerReceiver} * receivers;
}

// The cell nodes a mesh's hierarchy may hold: every instance keeps node states for all of its nodes, so
// a mesh instanced many times gets fewer (about 512k cell nodes over the scene, at most 64k a mesh: some
// 15 MB of hierarchy and node states for a mesh's 64k).
std::size_t cell_budget(std::size_t instances) {
    return std::min<std::size_t>(std::size_t{1} << 16, (std::size_t{1} << 19) / std::max<std::size_t>(1, instances));
}

struct InstanceState {
    std::uint32_t mesh = 0;
    std::vector<NodeState> nodes;
    std::vector<std::uint8_t> visible;  // per node: bit 0 front seen, bit 1 back seen (this frame)
    std::vector<LeafDecision> resolved;  // per node and side, meaningful for visible leaves
    std::vector<std::uint32_t> visible_leaves;
    std::vector<std::uint32_t> pixels;  // per node: its pixels this frame (both sides, summed up the tree)
    // Per node: this frame uses its proven result (proofs_pay held when it was visited); at a leaf or a
    // cell, its receivers' verdicts for every light it left unknown were then asked (proven_visibility).
    std::vector<std::uint8_t> proofs_used;
    std::vector<std::uint32_t> touched;  // the nodes whose visible, pixels and proofs_used entries this frame set
    bool seen = false;
};

bool same_options(const HierarchyOptions& a, const HierarchyOptions& b) {
    return a.kind == b.kind && a.cells == b.cells &&
           (a.kind == HierarchyKind::Bvh ||
            (a.octree_max_depth == b.octree_max_depth && a.octree_min_primitives == b.octree_min_primitives));
}

// A box grown by a relative margin: hit points are computed in float and may stray from their triangle's
// box by a few ulps of their coordinates.
Bounds3 padded(const Bounds3& b) {
    const vec3 m = (glm::abs(b.lo) + glm::abs(b.hi)) * 1e-5f + vec3(1e-20f);
    return Bounds3{b.lo - m, b.hi + m};
}

// How far a primary hit computed in float at p, on a ray whose origin has max-norm at most origin_max, may
// lie from the exact hit: |p − o| ≤ √3 (|p|∞ + |o|∞); 16 ulps of t for the watertight test, 2 of |o| for
// o + t·d. Also gives |p|∞.
double primary_hit_error(const vec3& p, float origin_max, double& magnitude, double triangle_magnitude = 0.0) {
    const double o = origin_max;
    magnitude = std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z)});
    return (2.0 * o + 16.0 * 1.7320508 * (std::max(magnitude, triangle_magnitude) + o)) / 16777216.0;
}

}  // namespace

bool surface_slack_holds(const vec3& p, float origin_max, double triangle_magnitude) {
    double pm;
    const double error = primary_hit_error(p, origin_max, pm, triangle_magnitude);
    return error <= kProofSurfaceSlack * 1e-4 * std::max(1.0, pm);
}

// Each node's pixels this frame: the sum over the visible leaves under it (marking counted the leaves'). A
// reverse sweep over the nodes (children come after their parents) where the instance shows many of its
// leaves, else a walk up from each visible leaf.
void sum_pixels(InstanceState& st, const PruneHierarchy& h) {
    if (st.visible_leaves.size() * 8 >= h.nodes.size()) {
        for (std::size_t n = h.nodes.size(); n-- > 1;)
            if (st.pixels[n] != 0) st.pixels[h.nodes[n].parent] += st.pixels[n];
        return;
    }
    for (const std::uint32_t leaf : st.visible_leaves)
        for (std::uint32_t n = h.nodes[leaf].parent; n != kInvalidIndex; n = h.nodes[n].parent) st.pixels[n] += st.pixels[leaf];
}

struct PruneCache::Impl {
    std::vector<MeshEntry> meshes;
    ShaftVerdictCache verdicts;  // per (light, instance, triangle), kept while the scene's content stays
    bool proofs = false;         // this render used them
    std::vector<InstanceState> instances;
    std::string signature;
    bool states_valid = false;
};

PruneCache::PruneCache() : impl_(std::make_unique<Impl>()) {}
PruneCache::~PruneCache() = default;

double PruneCache::prepare_hierarchies(const Scene& scene, const PruneSettings& settings, ThreadPool* pool) {
    const auto start = std::chrono::steady_clock::now();
    Impl& s = *impl_;
    s.meshes.resize(scene.meshes().size());
    std::vector<std::size_t> instances(scene.meshes().size(), 0);
    for (const Instance& inst : scene.instances()) ++instances[inst.mesh];
    struct Stale {
        std::uint32_t mesh;
        std::size_t budget;
    };
    std::vector<Stale> stale;  // the meshes whose hierarchy must be built, with their cell budgets
    for (std::uint32_t i = 0; i < scene.meshes().size(); ++i) {
        const Mesh& mesh = *scene.meshes()[i];
        const MeshEntry& e = s.meshes[i];
        if (!mesh.built) continue;
        const std::size_t budget = settings.hierarchy.cells ? cell_budget(instances[i]) : 0;
        if (!(e.valid && e.bvh_version == mesh.version && same_options(e.options, settings.hierarchy) &&
              e.cell_budget == budget))
            stale.push_back({i, budget});
    }
    // Meshes build apart (each hierarchy a function of its mesh alone), the largest first.
    std::stable_sort(stale.begin(), stale.end(), [&](const Stale& a, const Stale& b) {
        return scene.meshes()[a.mesh]->data.triangles.size() > scene.meshes()[b.mesh]->data.triangles.size();
    });
    auto build = [&](std::size_t k) {
        const Mesh& mesh = *scene.meshes()[stale[k].mesh];
        MeshEntry& e = s.meshes[stale[k].mesh];
        e.cell_budget = stale[k].budget;
        e.hierarchy = build_prune_hierarchy(mesh, settings.hierarchy, e.cell_budget);
        index_leaf_triangles(e);
        e.options = settings.hierarchy;
        e.bvh_version = mesh.version;
        e.valid = true;
    };
    if (pool && pool->size() > 1 && stale.size() > 1) pool->parallel_for(stale.size(), build, {});
    else
        for (std::size_t k = 0; k < stale.size(); ++k) build(k);
    if (!stale.empty()) {
        s.states_valid = false;  // node indices changed
        s.verdicts.forget();     // and the cells of its receivers
    }
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

const PruneHierarchy& PruneCache::hierarchy(std::uint32_t mesh) const { return impl_->meshes[mesh].hierarchy; }

const LeafDecision& PruneCache::decision(std::uint32_t instance, std::uint32_t leaf, bool back_facing) const {
    const InstanceState& st = impl_->instances[instance];
    return st.resolved[2 * static_cast<std::size_t>(leaf) + (back_facing ? 1 : 0)];
}

std::uint32_t PruneCache::locate(const Scene& scene, std::uint32_t instance, std::uint32_t triangle, const vec3& position,
                                 float origin_max, LocateMemo& memo) const {
    const Instance& inst = scene.instances()[instance];
    const PruneHierarchy& h = impl_->meshes[inst.mesh].hierarchy;
    const std::uint32_t leaf = h.leaf_of_triangle[triangle];
    if (leaf == kInvalidIndex || h.nodes[leaf].cell == kInvalidIndex) return leaf;
    // The hit's barycentric coordinates from its position, against the exact world triangle (float object
    // vertices through the instance's float matrix, in double: barycentrics survive the affine map).
    if (memo.instance != instance || memo.triangle != triangle) {
        const MeshData& d = scene.meshes()[inst.mesh]->data;
        const uvec3 t = d.triangles[triangle];
        const glm::dmat4 m(inst.object_to_world);
        memo.w0 = glm::dvec3(m * glm::dvec4(glm::dvec3(d.positions[t.x]), 1.0));
        const glm::dvec3 w1(m * glm::dvec4(glm::dvec3(d.positions[t.y]), 1.0));
        const glm::dvec3 w2(m * glm::dvec4(glm::dvec3(d.positions[t.z]), 1.0));
        // The projection onto the plane in the edges' basis (the Gram matrix inverted once).
        const glm::dvec3 e1 = w1 - memo.w0, e2 = w2 - memo.w0;
        const double d00 = glm::dot(e1, e1), d01 = glm::dot(e1, e2), d11 = glm::dot(e2, e2);
        const double det = d00 * d11 - d01 * d01;
        memo.to_b1 = (e1 * d11 - e2 * d01) / det;
        memo.to_b2 = (e2 * d00 - e1 * d01) / det;
        const double longest = std::sqrt(std::max({d00, d11, glm::dot(w2 - w1, w2 - w1)}));
        memo.height = glm::length(glm::cross(e1, e2)) / longest;
        memo.valid = det > 0.0 && memo.height > 0.0 && std::isfinite(det + memo.height) &&
                     all_finite(vec3(memo.to_b1 + memo.to_b2));
        memo.instance = instance;
        memo.triangle = triangle;
    }
    if (!memo.valid) return kInvalidIndex;
    const glm::dvec3 q = glm::dvec3(position) - memo.w0;
    const double b1 = glm::dot(memo.to_b1, q), b2 = glm::dot(memo.to_b2, q);
    // How far the position may lie from the exact hit (surface_slack_holds' bound, four times over, for the
    // float hit and the instance's float inverse) and the hit's own barycentrics from the exact ones (a
    // few dozen roundings of the coordinates), per coordinate: over the triangle's least height.
    double pm;
    const double error = 4.0 * primary_hit_error(position, origin_max, pm) + 64.0 * (pm + origin_max) / 16777216.0;
    return locate_leaf(h, triangle, glm::dvec3(1.0 - b1 - b2, b1, b2), error / memo.height);
}

namespace {

// A node in the pass's queue.
struct QueueItem {
    std::uint32_t node;
    std::uint8_t sides;  // sides still undecided at this node
    float width;
};

// One node's lighting interval, on one side, for one instance; and whether it prunes.
class NodeEvaluator {
public:
    NodeEvaluator(const Scene& scene, const PruneSettings& settings, const PruneInputs& in, ShaftVerdictCache* verdicts,
                  ShaftTester* tester)
        : scene_(scene), settings_(settings), in_(in), verdicts_(verdicts), tester_(tester) {}

    // The instance that the next evaluations are of, and the counters they add to.
    void set_instance(std::uint32_t index, const MeshEntry& mesh, PruneStats& stats) {
        stats_ = &stats;
        instance_index_ = index;
        instance_ = &scene_.instances()[index];
        mesh_ = &mesh;
        kappa_ = condition_number(instance_->normal_to_world);
    }

    // Fills state.plain[side] and state.proof[side]; with `prove`, also state.proved[side] where proofs
    // could decide the node (state.proof[side] then kProofTried).
    void evaluate(std::uint32_t index, int side, NodeState& state, bool prove) {
        const PruneNode& node = mesh_->hierarchy.nodes[index];
        const Bounds3 box = padded(transform_bounds(instance_->object_to_world, node.box));
        NormalCone cone = transform_cone(instance_->normal_to_world, kappa_, node.cone);
        if (side == 1) cone.axis = -cone.axis;
        state.cone_angle = cone.half_angle;
        state.one_material = !node.high_slots && std::popcount(node.slot_mask) == 1;

        const LightingContext& lighting = *in_.lighting;
        const bool shadows = lighting.options.shadows;
        const bool paper = settings_.mode == PruningMode::Paper;
        const auto& lights = scene_.lights();
        terms_.resize(lights.size());
        // Which materials under the node receive shadows (Material::receives_shadows): a pixel of one that
        // does not is lit by every light that reaches it (initial_visibility), whatever a proof says.
        bool any_receives = false;
        some_ignore_shadows_ = false;
        for_each_material(node, [&](const Material& m) { (m.receives_shadows ? any_receives : some_ignore_shadows_) = true; });
        // Per light: 1 counts at both ends (no shadow can take it), -1 unknown (only at the upper end).
        visibility_.resize(lights.size());
        for (std::size_t i = 0; i < lights.size(); ++i) {
            terms_[i] = light_term_bounds(lights[i], box, cone);
            // Shadow visibility is unknown: a light may add nothing, unless it casts no shadows or no
            // material under the node receives them. The paper's rule ignores shadows.
            visibility_[i] =
                (!shadows || paper || !lights[i].cast_shadows || !any_receives || !(terms_[i].hi > 0.0)) ? 1 : -1;
        }
        // The indirect term: the cache's interval over the node (its records that can reach the box over
        // the cone), or the path estimator's global [0, indirect_hi], which the paper's rule ignores.
        indirect_lo_ = 0.0f;
        indirect_hi_ = paper ? 0.0f : in_.indirect_hi;
        if (lighting.cache) {
            const Interval iv = lighting.cache->bounds(box, cone);
            indirect_lo_ = float_below(iv.lo);
            indirect_hi_ = float_above(iv.hi);
            state.indirect_lo[side] = indirect_lo_;
            state.indirect_hi[side] = indirect_hi_;
        }
        float lo, hi;
        interval(lo, hi);
        const bool one_band = decides(node, paper, lo, hi);
        state.plain[side] = {one_band ? kPruned : kRefine, lo, hi - lo};
        // Not decided with the shadowed lights unknown: prove them lit (or shadowed) over the whole node,
        // where either outcome would decide it — and always at a leaf, whose triangles' verdicts its
        // shaded pixels then use (proven_visibility: only where this frame's pass asked for them, so that
        // which pixels use proofs depends on the frame alone, not on which verdicts earlier renders
        // happened to compute).
        // A cell is one receiver, proven as cheaply as a leaf (and the pass may stop splitting at it).
        const bool as_leaf = node.is_leaf() || node.cell != kInvalidIndex;
        if (one_band || paper || !(as_leaf ? has_unknown() : prove_pays(node))) {
            state.proof[side] = kProofNotNeeded;
            return;
        }
        if (!prove) return;  // kProofUntried: a frame that covers the node with more pixels tries them
        state.proof[side] = kProofTried;
        state.proved[side] = state.plain[side];
        if (prove_visibility(index, as_leaf)) {
            interval(lo, hi);
            state.proved[side] = {decides(node, paper, lo, hi) ? kPruned : kRefine, lo, hi - lo};
        }
    }

private:
    // The node's float interval of fl(fl(ambient + direct) + indirect), with each light at both ends where
    // its visibility is 1, at neither where 0 (proven shadowed), at the upper end only where unknown.
    void interval(float& lo, float& hi) const {
        double sum_lo = 0.0, sum_hi = 0.0;
        for (std::size_t i = 0; i < terms_.size(); ++i) {
            if (visibility_[i] == 1) sum_lo += terms_[i].lo;
            if (visibility_[i] != 0) sum_hi += terms_[i].hi;
        }
        // The per-pixel sum runs in float over the lights in order: relative error under n·2^-24.
        const double margin = 1e-6 + 1.2e-7 * static_cast<double>(terms_.size() + 2);
        const float direct_lo = float_below(sum_lo * (1.0 - margin) / kPi);
        const float direct_hi = float_above(sum_hi * (1.0 + margin) / kPi);
        const float ambient = in_.lighting->ambient;
        // The pixel computes fl(fl(ambient + direct) + indirect): monotone in both, so these bound it.
        lo = (ambient + direct_lo) + indirect_lo_;
        hi = (ambient + direct_hi) + indirect_hi_;
    }

    bool decides(const PruneNode& node, bool paper, float lo, float hi) const {
        if (paper) return (hi - lo) < in_.tau;
        bool one_band = true;
        for_each_rule(node, [&](const BandRule& rule) {
            if (one_band && !flat_range(rule, lo, hi)) one_band = false;
        });
        return one_band;
    }

    // Whether proofs could decide the node: with every unknown light lit, or every one shadowed, the
    // interval lies in one band.
    bool has_unknown() const {
        return verdicts_ && in_.prove_visibility &&
               std::any_of(visibility_.begin(), visibility_.end(), [](std::int8_t v) { return v == -1; });
    }

    bool prove_pays(const PruneNode& node) {
        if (!has_unknown()) return false;
        collect_unknown();
        return decidable(node, untried_);
    }

    // untried_ = the lights whose visibility is unknown, in light order.
    void collect_unknown() {
        untried_.clear();
        for (std::uint32_t i = 0; i < visibility_.size(); ++i)
            if (visibility_[i] == -1) untried_.push_back(i);
    }

    // Whether the node would decide with every light of `lights` (unknown now) lit, or with every one
    // shadowed; the other lights as they are.
    bool decidable(const PruneNode& node, std::span<const std::uint32_t> lights) {
        unknown_ = visibility_;  // a member: no allocation per node
        bool pays = false;
        for (const std::int8_t hypothesis : {std::int8_t{1}, std::int8_t{0}}) {
            for (const std::uint32_t i : lights) visibility_[i] = hypothesis;
            float lo, hi;
            interval(lo, hi);
            if (decides(node, false, lo, hi)) pays = true;
        }
        visibility_.swap(unknown_);
        return pays;
    }

    // Proves each unknown light lit or shadowed over every receiver under the node (its triangles; a cell
    // stands for its whole part of a triangle), where it can; returns whether any light was resolved.
    // `complete`: compute every receiver's verdict (no early exit).
    bool prove_visibility(std::uint32_t index, bool complete) {
        triangles_.clear();
        const PruneHierarchy& h = mesh_->hierarchy;
        walk_top_down(h.nodes, index, stack_, [&](std::uint32_t, const PruneNode& n) {
            if (n.cell == kInvalidIndex) return true;
            triangles_.push_back(h.cell_receiver(n.cell));
            return false;
        }, [&](std::uint32_t n, const PruneNode&) {
            triangles_.insert(triangles_.end(), mesh_->leaf_triangles.begin() + mesh_->leaf_offsets[n],
                              mesh_->leaf_triangles.begin() + mesh_->leaf_offsets[n + 1]);
            return false;
        });
        if (triangles_.empty()) return false;
        // The unknown lights, the largest upper term first where the node must decide: once the lights
        // proven so far leave no outcome of the rest that decides it, the rest are not tried.
        collect_unknown();
        if (!complete)
            std::sort(untried_.begin(), untried_.end(), [&](std::uint32_t a, std::uint32_t b) {
                return terms_[a].hi != terms_[b].hi ? terms_[a].hi > terms_[b].hi : a < b;
            });
        bool resolved = false;
        for (std::size_t k = 0; k < untried_.size(); ++k) {
            if (!complete && k > 0 && !decidable(h.nodes[index], std::span(untried_).subspan(k))) break;
            const std::uint32_t light = untried_[k];
            ShaftVerdict v;
            if (complete) {
                v = verdicts_->verdict(*tester_, light, instance_index_, triangles_[0], h);
                for (std::size_t t = 1; t < triangles_.size(); ++t)
                    if (verdicts_->verdict(*tester_, light, instance_index_, triangles_[t], h) != v) v = ShaftVerdict::Undecided;
            } else {
                v = verdicts_->node_verdict(*tester_, light, instance_index_, triangles_, mesh_->hierarchy);
            }
            if (v == ShaftVerdict::Lit) {
                visibility_[light] = 1;
                ++stats_->nodes_proven_lit;
                resolved = true;
            } else if (v == ShaftVerdict::Shadowed && !some_ignore_shadows_) {  // else its pixels stay lit
                visibility_[light] = 0;
                ++stats_->nodes_proven_shadowed;
                resolved = true;
            }
        }
        return resolved;
    }

    // The scene material ids that the node's slots can reach on this instance (kInvalidIndex: the default
    // material); slots past 64 (high_slots) can reach any of them.
    template <class Fn>
    void for_each_material_id(const PruneNode& node, Fn&& fn) const {
        const auto& map = instance_->material_map;
        auto material_of_slot = [&](std::uint32_t slot) {
            return map.empty() ? slot : (slot < map.size() ? map[slot] : kInvalidIndex);
        };
        for (std::uint64_t mask = node.slot_mask; mask != 0; mask &= mask - 1)
            fn(material_of_slot(static_cast<std::uint32_t>(std::countr_zero(mask))));
        if (node.high_slots) {
            for (std::uint32_t m = 0; m < scene_.materials().size(); ++m) fn(m);
            fn(kInvalidIndex);
        }
    }

    template <class Fn>
    void for_each_material(const PruneNode& node, Fn&& fn) const {
        for_each_material_id(node, [&](std::uint32_t m) { fn(scene_.material(m)); });
    }

    template <class Fn>
    void for_each_rule(const PruneNode& node, Fn&& fn) const {
        const auto& rules = *in_.rules;
        for_each_material_id(node, [&](std::uint32_t m) { fn(m < rules.size() ? rules[m] : *in_.default_rule); });
    }

    const Scene& scene_;
    const PruneSettings& settings_;
    const PruneInputs& in_;
    ShaftVerdictCache* verdicts_;
    ShaftTester* tester_;
    PruneStats* stats_ = nullptr;
    std::uint32_t instance_index_ = 0;
    const Instance* instance_ = nullptr;
    const MeshEntry* mesh_ = nullptr;
    float kappa_ = 1.0f;
    std::vector<Interval> terms_;
    std::vector<std::int8_t> visibility_;
    std::vector<std::int8_t> unknown_;  // decidable's copy of visibility_
    std::vector<std::uint32_t> untried_;  // prove_visibility's lights still to prove
    float indirect_lo_ = 0.0f, indirect_hi_ = 0.0f;
    bool some_ignore_shadows_ = false;  // a material under the node receives no shadows
    std::vector<std::uint32_t> triangles_, stack_;
};

}  // namespace

PruneStats PruneCache::run(const Scene& scene, const PruneSettings& settings, const PruneInputs& inputs,
                           std::span<const std::uint32_t> pixel_instance,
                           std::span<const std::uint32_t> pixel_leaf,
                           std::span<const std::uint8_t> pixel_back_facing, ThreadPool* pool,
                           const PollFn& poll) {
    const auto start = std::chrono::steady_clock::now();
    Impl& s = *impl_;
    PruneStats stats;
    if (!s.states_valid || s.signature != inputs.signature) {
        for (InstanceState& st : s.instances) st.nodes.clear();
        // The pixels use the proofs the node evaluations of this signature asked for, none of earlier ones:
        // what they do is then that of a fresh render.
        s.verdicts.new_epoch();
        s.signature = inputs.signature;
        s.states_valid = true;
    }
    s.instances.resize(scene.instances().size());

    // Mark the leaves the camera sees, and their ancestors, per side (after clearing last frame's marks:
    // only the nodes it touched, so that a frame costs what it sees, not what the hierarchies hold).
    for (InstanceState& st : s.instances) {
        for (const std::uint32_t n : st.touched) {
            st.visible[n] = 0;
            st.pixels[n] = 0;
            st.proofs_used[n] = 0;
        }
        st.touched.clear();
        st.seen = false;
        st.visible_leaves.clear();
    }
    // Instances are marked apart, so each thread takes every k-th instance and scans the pixels for those:
    // each instance's marks are then made in pixel order, as by one thread. Neighbouring pixels mostly
    // share their leaf: a pixel like the one before it only adds to its count.
    const std::size_t parts_count = pool && pool->size() > 1 ? pool->size() : 1;
    auto mark = [&](std::size_t part) {
        std::uint32_t last_instance = kInvalidIndex, last_leaf = kInvalidIndex;
        std::uint32_t last_other = kInvalidIndex;  // the last instance met that another part marks
        std::uint8_t last_side = 0;
        InstanceState* st = nullptr;
        const PruneHierarchy* h = nullptr;
        for (std::size_t p = 0; p < pixel_instance.size(); ++p) {
            const std::uint32_t i = pixel_instance[p];
            const std::uint32_t leaf = pixel_leaf[p];
            if (i == kInvalidIndex || leaf == kInvalidIndex || i == last_other) continue;
            // Whose instance it is, asked (a division) only where the instance changes.
            if (i != last_instance && i % parts_count != part) {
                last_other = i;
                continue;
            }
            if (i == last_instance && leaf == last_leaf && pixel_back_facing[p] == last_side) {
                ++st->pixels[leaf];
                continue;
            }
            if (i != last_instance) {
                st = &s.instances[i];
                const std::uint32_t mesh = scene.instances()[i].mesh;
                h = &s.meshes[mesh].hierarchy;
                if (!st->seen) {
                    st->seen = true;
                    st->mesh = mesh;
                    if (st->visible.size() != h->nodes.size()) {
                        st->visible.assign(h->nodes.size(), 0);
                        st->pixels.assign(h->nodes.size(), 0);
                        st->proofs_used.assign(h->nodes.size(), 0);
                    }
                    st->resolved.resize(2 * h->nodes.size());
                    if (st->nodes.size() != h->nodes.size()) st->nodes.assign(h->nodes.size(), NodeState{});
                }
            }
            last_instance = i;
            last_leaf = leaf;
            last_side = pixel_back_facing[p];
            const auto bit = static_cast<std::uint8_t>(last_side ? 2 : 1);
            ++st->pixels[leaf];
            if (st->visible[leaf] & bit) continue;
            if (st->visible[leaf] == 0) st->visible_leaves.push_back(leaf);
            for (std::uint32_t n = leaf; n != kInvalidIndex && !(st->visible[n] & bit); n = h->nodes[n].parent) {
                if (st->visible[n] == 0) st->touched.push_back(n);
                st->visible[n] |= bit;
            }
        }
    };
    if (parts_count > 1) pool->parallel_for(parts_count, mark, {});
    else mark(0);

    // Visibility proofs: exact mode with shadows and some light that casts them.
    const bool proofs = inputs.prove_visibility && settings.mode == PruningMode::Exact && inputs.lighting->options.shadows &&
                        std::any_of(scene.lights().begin(), scene.lights().end(), [](const Light& l) { return l.cast_shadows; });
    s.proofs = proofs;
    if (proofs) {
        std::vector<std::size_t> receivers(s.meshes.size(), 0);
        for (std::size_t m = 0; m < s.meshes.size(); ++m) receivers[m] = s.meshes[m].hierarchy.receiver_count();
        s.verdicts.sync(scene, receivers);
    }
    auto narrower = [](const QueueItem& a, const QueueItem& b) { return a.width > b.width; };
    const bool with_cache = inputs.lighting->cache != nullptr;  // open leaves get its bounds (LeafDecision)
    // One worker per thread at a time, from a pool: its tester (with proofs), evaluator and scratch.
    struct Worker {
        std::unique_ptr<ShaftTester> tester;
        NodeEvaluator evaluator;
        std::vector<QueueItem> stack, heap;
        std::vector<std::uint32_t> fill_stack;  // the pruned-leaf fill's walk
        struct Pruned {
            std::uint32_t node;
            int side;
            float lo;
            bool proven;  // decided with visibility proofs (a proven result is pruned only by them)
        };
        std::vector<Pruned> pruned_nodes;
        struct Open {  // a node side left undecided that the pass does not split: its pixels shade
            std::uint32_t node;
            int side;
        };
        std::vector<Open> open_nodes;
        Worker(std::unique_ptr<ShaftTester> t, const Scene& sc, const PruneSettings& st, const PruneInputs& in,
               ShaftVerdictCache* verdicts)
            : tester(std::move(t)), evaluator(sc, st, in, verdicts, tester.get()) {}
    };

    // Instances are independent (each its own node states and leaves; the verdict cache is thread-safe
    // and a verdict is a function of its triangle and light alone), so they run in parallel, each with a
    // worker and its own counters; the counters are summed in instance order: the results and the stats do
    // not depend on the thread count.
    auto run_instance = [&](std::uint32_t i, PruneStats& counts, Worker& worker) {
        InstanceState& st = s.instances[i];
        NodeEvaluator& evaluator = worker.evaluator;
        std::vector<QueueItem>& stack = worker.stack;
        auto& pruned_nodes = worker.pruned_nodes;
        auto& open_nodes = worker.open_nodes;
        const MeshEntry& mesh = s.meshes[st.mesh];
        const PruneHierarchy& h = mesh.hierarchy;
        counts.nodes_total += h.nodes.size();
        sum_pixels(st, h);
        evaluator.set_instance(i, mesh, counts);
        pruned_nodes.clear();
        open_nodes.clear();
        for (std::uint32_t leaf : st.visible_leaves) st.resolved[2 * leaf] = st.resolved[2 * leaf + 1] = LeafDecision{};

        // Visits a node: decides each of its visible sides (reusing earlier results) and returns the sides
        // that still need splitting.
        auto visit = [&](std::uint32_t n, std::uint8_t sides, float& width) -> std::uint8_t {
            ++counts.nodes_visited;
            NodeState& ns = st.nodes[n];
            const bool pays = proofs_pay(mesh.receivers[n], st.pixels[n]);
            std::uint8_t open = 0;
            width = 0.0f;
            for (int side = 0; side < 2; ++side) {
                if (!(sides & (1 << side))) continue;
                if (ns.plain[side].verdict == kUnknown || (pays && ns.proof[side] == kProofUntried)) {
                    evaluator.evaluate(n, side, ns, pays);
                    ++counts.nodes_evaluated;
                } else {
                    ++counts.nodes_reused;
                }
                const bool proven = pays && ns.proof[side] == kProofTried;
                if (proven) st.proofs_used[n] = 1;
                const SideResult& r = proven ? ns.proved[side] : ns.plain[side];
                width = std::max(width, r.width);
                if (r.verdict == kPruned) pruned_nodes.push_back({n, side, r.lo, proven});
                else open |= static_cast<std::uint8_t>(1 << side);
            }
            return open;
        };
        auto push_children = [&](std::uint32_t n, std::uint8_t open, auto&& push) {
            const PruneNode& node = h.nodes[n];
            if (node.is_leaf() || !pass_splits(node, st.pixels[n])) {  // its pixels shade in full
                for (int side = 0; side < 2 && with_cache; ++side)  // with the node's indirect bounds
                    if (open & (1 << side)) open_nodes.push_back({n, side});
                return;
            }
            for (std::uint32_t c = node.first_child; c < node.first_child + node.child_count; ++c) {
                const auto sides = static_cast<std::uint8_t>(st.visible[c] & open);
                if (sides) push(c, sides);
            }
        };
        const auto root_sides = st.visible[0];
        if (settings.order == QueueOrder::DepthFirst) {
            stack.clear();
            stack.push_back({0, root_sides, 0.0f});
            while (!stack.empty()) {
                const QueueItem item = stack.back();
                stack.pop_back();
                float width;
                const std::uint8_t open = visit(item.node, item.sides, width);
                if (open) push_children(item.node, open, [&](std::uint32_t c, std::uint8_t sd) { stack.push_back({c, sd, 0.0f}); });
            }
        } else {
            // Best first: the narrowest interval first (the nodes closest to pruning).
            std::vector<QueueItem>& heap = worker.heap;
            heap.clear();
            float width;
            const std::uint8_t open = visit(0, root_sides, width);
            if (open) heap.push_back({0, open, width});
            while (!heap.empty()) {
                std::pop_heap(heap.begin(), heap.end(), narrower);
                const QueueItem item = heap.back();
                heap.pop_back();
                push_children(item.node, item.sides, [&](std::uint32_t c, std::uint8_t sd) {
                    float w;
                    const std::uint8_t o = visit(c, sd, w);
                    if (o) {
                        heap.push_back({c, o, w});
                        std::push_heap(heap.begin(), heap.end(), narrower);
                    }
                });
            }
        }
        counts.nodes_pruned += pruned_nodes.size();

        // Every visible leaf under a pruned node takes that node's result; under an open one, its
        // indirect interval alone.
        auto fill = [&](std::uint32_t n, int side, const LeafDecision& d) {
            const auto bit = static_cast<std::uint8_t>(1 << side);
            auto visible = [&](std::uint32_t m, const PruneNode&) { return m == n || (st.visible[m] & bit) != 0; };
            walk_top_down(h.nodes, n, worker.fill_stack, visible, [&](std::uint32_t m, const PruneNode&) {
                st.resolved[2 * m + static_cast<std::uint32_t>(side)] = d;
                return false;
            });
        };
        for (const auto& [n, side, lo, proven] : pruned_nodes) {
            const NodeState& ns = st.nodes[n];
            fill(n, side, LeafDecision{lo, true, n, ns.cone_angle, ns.one_material, proven, ns.indirect_lo[side],
                                       ns.indirect_hi[side]});
        }
        for (const auto& [n, side] : open_nodes) {
            LeafDecision d;
            d.indirect_lo = st.nodes[n].indirect_lo[side];
            d.indirect_hi = st.nodes[n].indirect_hi[side];
            fill(n, side, d);
        }
    };

    std::vector<std::uint32_t> order;
    for (std::uint32_t i = 0; i < s.instances.size(); ++i)
        if (s.instances[i].seen) order.push_back(i);
    // The largest first, for the balance of the threads.
    std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
        return s.instances[a].visible_leaves.size() > s.instances[b].visible_leaves.size();
    });
    std::vector<PruneStats> parts(order.size());
    std::mutex workers_mutex;
    std::vector<std::unique_ptr<Worker>> idle;  // workers between instances (all of them at the end)
    auto work = [&](std::size_t k) {
        std::unique_ptr<Worker> worker;
        {
            std::lock_guard lock(workers_mutex);
            if (!idle.empty()) {
                worker = std::move(idle.back());
                idle.pop_back();
            }
        }
        if (!worker) {
            std::unique_ptr<ShaftTester> tester;
            if (proofs) {
                ShaftOptions options;
                options.surface_slack = kProofSurfaceSlack;
                tester = std::make_unique<ShaftTester>(scene, options);
            }
            worker = std::make_unique<Worker>(std::move(tester), scene, settings, inputs, proofs ? &s.verdicts : nullptr);
        }
        run_instance(order[k], parts[k], *worker);
        std::lock_guard lock(workers_mutex);
        idle.push_back(std::move(worker));
    };
    // A cancel (poll) is seen between instances: node results already written stay valid.
    if (pool && pool->size() > 1 && order.size() > 1) {
        pool->parallel_for(order.size(), work, poll);
    } else {
        for (std::size_t k = 0; k < order.size(); ++k) {
            if (poll && !poll(static_cast<double>(k) / static_cast<double>(order.size()))) throw Cancelled();
            work(k);
        }
    }
    ShaftStats shaft;
    for (const auto& w : idle)
        if (w->tester) shaft += w->tester->stats();
    for (const PruneStats& part : parts) {
        stats.nodes_total += part.nodes_total;
        stats.nodes_visited += part.nodes_visited;
        stats.nodes_pruned += part.nodes_pruned;
        stats.nodes_evaluated += part.nodes_evaluated;
        stats.nodes_reused += part.nodes_reused;
        stats.nodes_proven_lit += part.nodes_proven_lit;
        stats.nodes_proven_shadowed += part.nodes_proven_shadowed;
    }
    stats.shaft_tests = shaft.shaft_tests;
    stats.shaft_seconds = shaft.seconds;
    stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return stats;
}

std::int8_t PruneCache::proven_visibility(std::uint32_t light, std::uint32_t instance, std::uint32_t triangle,
                                          std::uint32_t leaf) const {
    if (!impl_->proofs) return -1;
    const InstanceState& st = impl_->instances[instance];
    const PruneHierarchy& h = impl_->meshes[st.mesh].hierarchy;
    ShaftVerdict v = ShaftVerdict::Unknown;
    if (h.nodes[leaf].cell == kInvalidIndex) {
        if (st.proofs_used[leaf]) v = impl_->verdicts.known(light, instance, triangle);
    } else {
        // The verdict of the deepest cell this frame's pass can reach (it splits a cell only while it
        // covers kMinCellPixels; a verdict an earlier frame left below it must not count), or of the nearest
        // cell above that one that has one (it holds the cell grown); of cells whose proofs this frame used.
        auto is_cell = [&](std::uint32_t n) { return n != kInvalidIndex && h.nodes[n].cell != kInvalidIndex; };
        std::uint32_t n = leaf;
        for (std::uint32_t up = h.nodes[n].parent; is_cell(up) && !pass_splits(h.nodes[up], st.pixels[up]); up = h.nodes[n].parent)
            n = up;
        for (; v == ShaftVerdict::Unknown && is_cell(n); n = h.nodes[n].parent)
            if (st.proofs_used[n]) v = impl_->verdicts.known(light, instance, h.cell_receiver(h.nodes[n].cell));
    }
    switch (v) {
        case ShaftVerdict::Lit: return 1;
        case ShaftVerdict::Shadowed: return 0;
        default: return -1;
    }
}

std::size_t PruneCache::memory_bytes() const {
    std::size_t n = 0;
    for (const MeshEntry& e : impl_->meshes) n += e.hierarchy.memory_bytes();
    for (const InstanceState& st : impl_->instances)
        n += st.nodes.capacity() * sizeof(NodeState) + st.visible.capacity() + st.resolved.capacity() * sizeof(LeafDecision) +
             st.proofs_used.capacity() +
             (st.visible_leaves.capacity() + st.pixels.capacity() + st.touched.capacity()) * sizeof(std::uint32_t);
    return n;
}

}  // namespace celbound
