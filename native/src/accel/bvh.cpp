#include "celbound/bvh.hpp"

#include "celbound/errors.hpp"

#include <algorithm>
#include <array>
#include <numeric>
#include <thread>
#include <type_traits>

namespace celbound {

namespace {

// Trivially constructible (glm vectors leave their values unset), so that an array of bins costs nothing
// until the bins in use are reset.
// The children's centroid bounds are measured after the partition, in one pass, rather than kept per bin
// for every axis.
struct Bin {
    vec3 lo, hi;  // box
    vec3 cone_axis;
    float cone_angle;
    std::uint32_t count;

    void reset() {
        lo = vec3(kInfinity);
        hi = vec3(-kInfinity);
        cone_angle = -1.0f;
        count = 0;
    }
    Bounds3 box() const { return {lo, hi}; }
    NormalCone cone() const { return {cone_axis, cone_angle}; }
    void add(const vec3& b_lo, const vec3& b_hi) {
        lo = glm::min(lo, b_lo);
        hi = glm::max(hi, b_hi);
    }
    void add_cone(const NormalCone& c) {
        const NormalCone m = merge(cone(), c);
        cone_axis = m.axis;
        cone_angle = m.half_angle;
    }
};
static_assert(std::is_trivially_default_constructible_v<Bin>);

// A primitive as the builder moves it around: its box and id together, so that binning and partitioning
// read memory in order.
struct PrimRef {
    vec3 lo;
    std::uint32_t id;
    vec3 hi;
    vec3 centroid() const { return 0.5f * (lo + hi); }
};

struct Split {
    int axis = -1;
    int bin = 0;  // primitives in bins [0, bin] go left
    float cost = kInfinity;
    Bounds3 left_box, right_box;
};

class BinnedSahBuilder {
public:
    BinnedSahBuilder(std::span<const Bounds3> boxes, const BvhBuildOptions& options,
                     std::span<const NormalCone> cones)
        : cones_(cones), options_(options), refs_(boxes.size()) {
        use_cones_ = options.cone_weight > 0.0f && cones.size() == boxes.size();
        for (std::size_t i = 0; i < boxes.size(); ++i)
            refs_[i] = PrimRef{boxes[i].lo, static_cast<std::uint32_t>(i), boxes[i].hi};
    }

    Bvh build() {
        Bvh bvh;
        if (refs_.empty()) return bvh;
        Bounds3 box, centroids;
        for (const PrimRef& r : refs_) {
            grow(box, Bounds3{r.lo, r.hi});
            grow(centroids, r.centroid());
        }
        bvh.nodes = build_subtree(0, static_cast<std::uint32_t>(refs_.size()), box, centroids, 0, true);
        bvh.primitives.resize(refs_.size());
        for (std::size_t k = 0; k < refs_.size(); ++k) bvh.primitives[k] = refs_[k].id;
        return bvh;
    }

private:
    // Large trees build their two halves on two threads, each into its own node array, then merge them
    // in a fixed order: the result is the same as the serial build's, node for node.
    static constexpr std::uint32_t kParallelThreshold = 65536;

    std::vector<BvhNode> build_subtree(std::uint32_t first, std::uint32_t count, const Bounds3& box,
                                       const Bounds3& centroids, int depth, bool may_fork) {
        Bvh local;
        local.nodes.reserve(2 * static_cast<std::size_t>(count) - 1);
        local.nodes.push_back(BvhNode{box, first, count});
        if (!may_fork || count < kParallelThreshold) {
            build_node(local, 0, centroids, depth);
            return std::move(local.nodes);
        }
        Bounds3 child_centroids[2];
        if (!split_node(local, 0, centroids, child_centroids)) return std::move(local.nodes);
        const BvhNode left = local.nodes[1];
        const BvhNode right = local.nodes[2];
        std::vector<BvhNode> left_nodes, right_nodes;
        {
            std::jthread worker([&] {
                left_nodes = build_subtree(left.first, left.count, left.box, child_centroids[0], depth + 1, false);
            });
            right_nodes = build_subtree(right.first, right.count, right.box, child_centroids[1], depth + 1, false);
        }
        // Layout: root, left root, right root, then the rest of the left and of the right subtree.
        const auto left_rest = static_cast<std::uint32_t>(left_nodes.size() - 1);
        // Local child indices k >= 1 (children are never a local root) move to rest_at + k - 1.
        auto place = [](std::vector<BvhNode>& nodes, std::uint32_t rest_at) {
            for (BvhNode& n : nodes)
                if (!n.is_leaf()) n.first = rest_at + n.first - 1;
        };
        place(left_nodes, 3);
        place(right_nodes, 3 + left_rest);
        std::vector<BvhNode> out;
        out.reserve(1 + left_nodes.size() + right_nodes.size());
        out.push_back(local.nodes[0]);
        out.push_back(left_nodes[0]);
        out.push_back(right_nodes[0]);
        out.insert(out.end(), left_nodes.begin() + 1, left_nodes.end());
        out.insert(out.end(), right_nodes.begin() + 1, right_nodes.end());
        return out;
    }

private:
    // Splits node `index` and recurses, or leaves it a leaf.
    void build_node(Bvh& bvh, std::uint32_t index, const Bounds3& centroids, int depth) {
        Bounds3 child_centroids[2];
        if (depth >= kMaxBvhDepth || !split_node(bvh, index, centroids, child_centroids)) return;
        const std::uint32_t left = bvh.nodes[index].first;
        build_node(bvh, left, child_centroids[0], depth + 1);
        build_node(bvh, left + 1, child_centroids[1], depth + 1);
    }

    // Splits node `index` (its box set, its primitives refs_[first, first + count)) into two children
    // appended to the node array; false when it stays a leaf.
    bool split_node(Bvh& bvh, std::uint32_t index, const Bounds3& centroids, Bounds3 (&child_centroids)[2]) {
        const std::uint32_t first = bvh.nodes[index].first;
        const std::uint32_t count = bvh.nodes[index].count;
        if (count <= 1) return false;

        Split split = find_split(first, count, bvh.nodes[index].box, centroids);
        const float leaf_cost = options_.intersection_cost * static_cast<float>(count);
        std::uint32_t middle;
        if (split.axis >= 0 && (split.cost < leaf_cost || count > options_.max_leaf_size)) {
            const int axis = split.axis;
            const float lo = centroids.lo[axis];
            const int bins = bins_for(count);
            const float scale = bin_scale(centroids, axis, bins);
            auto* begin = refs_.data() + first;
            auto* mid = std::partition(begin, begin + count, [&](const PrimRef& r) {
                return bin_index(r.centroid()[axis], lo, scale, bins) <= split.bin;
            });
            middle = first + static_cast<std::uint32_t>(mid - begin);
        } else if (count > options_.max_leaf_size) {
            // All centroids coincide (or no split separates them): split by order to bound leaf size.
            middle = first + count / 2;
            split.axis = -1;
        } else {
            return false;
        }
        if (middle == first || middle == first + count) {
            middle = first + count / 2;
            split.axis = -1;
        }
        // The children's centroid bounds (and, for a split that is not binned, their boxes).
        const bool measure_boxes = split.axis < 0;
        if (measure_boxes) split.left_box = split.right_box = Bounds3{};
        child_centroids[0] = child_centroids[1] = Bounds3{};
        for (std::uint32_t k = first; k < first + count; ++k) {
            const PrimRef& r = refs_[k];
            const int side = k < middle ? 0 : 1;
            grow(child_centroids[side], r.centroid());
            if (measure_boxes) grow(side == 0 ? split.left_box : split.right_box, Bounds3{r.lo, r.hi});
        }
        const auto left = static_cast<std::uint32_t>(bvh.nodes.size());
        bvh.nodes.push_back(BvhNode{split.left_box, first, middle - first});
        bvh.nodes.push_back(BvhNode{split.right_box, middle, first + count - middle});
        bvh.nodes[index].first = left;
        bvh.nodes[index].count = 0;
        return true;
    }

    // Small nodes get as many bins as primitives: more would only cost time.
    int bins_for(std::uint32_t count) const {
        return std::clamp(static_cast<int>(count), 2, options_.bin_count);
    }

    // 0 (no split on the axis) when the centroids have no extent, or one so small that bins / extent
    // overflows float.
    float bin_scale(const Bounds3& centroids, int axis, int bins) const {
        const float e = centroids.hi[axis] - centroids.lo[axis];
        const float scale = e > 0.0f ? static_cast<float>(bins) / e : 0.0f;
        return std::isfinite(scale) ? scale : 0.0f;
    }

    // Clamped in float before the conversion, which is undefined for values out of int's range.
    static int bin_index(float c, float lo, float scale, int bins) {
        const float b = std::clamp((c - lo) * scale, 0.0f, static_cast<float>(bins - 1));
        return static_cast<int>(b);
    }

    Split find_split(std::uint32_t first, std::uint32_t count, const Bounds3& box, const Bounds3& centroids) const {
        Split best;
        const int n = bins_for(count);
        // Only the n bins in use are initialised: small nodes are the many, and clearing 64 bins each would
        // cost more than binning them.
        std::array<std::array<Bin, 64>, 3> bins;
        for (auto& axis_bins : bins)
            for (int b = 0; b < n; ++b) axis_bins[static_cast<std::size_t>(b)].reset();
        float scale[3], lo[3];
        for (int axis = 0; axis < 3; ++axis) {
            scale[axis] = bin_scale(centroids, axis, n);
            lo[axis] = centroids.lo[axis];
        }
        // One pass over the primitives fills the bins of all three axes.
        for (std::uint32_t k = first; k < first + count; ++k) {
            const PrimRef& r = refs_[k];
            const vec3 c = r.centroid();
            for (int axis = 0; axis < 3; ++axis) {
                if (scale[axis] == 0.0f) continue;
                Bin& bin = bins[static_cast<std::size_t>(axis)][static_cast<std::size_t>(bin_index(c[axis], lo[axis], scale[axis], n))];
                bin.add(r.lo, r.hi);
                if (use_cones_) bin.add_cone(cones_[r.id]);
                ++bin.count;
            }
        }
        std::array<Bin, 64> right;  // right[b]: bins b .. n-1 merged (filled before use)
        for (int axis = 0; axis < 3; ++axis) {
            if (scale[axis] == 0.0f) continue;
            const auto& ab = bins[static_cast<std::size_t>(axis)];
            auto accumulate = [&](Bin& acc, const Bin& bin) {
                acc.add(bin.lo, bin.hi);
                if (use_cones_) acc.add_cone(bin.cone());
                acc.count += bin.count;
            };
            Bin acc;
            acc.reset();
            for (int b = n - 1; b > 0; --b) {
                accumulate(acc, ab[b]);
                right[b] = acc;
            }
            acc.reset();
            for (int b = 0; b < n - 1; ++b) {
                accumulate(acc, ab[b]);
                const Bin& r = right[b + 1];
                if (acc.count == 0 || r.count == 0) continue;
                const float cost = half_area(acc.box()) * static_cast<float>(acc.count) * cone_factor(acc.cone()) +
                                   half_area(r.box()) * static_cast<float>(r.count) * cone_factor(r.cone());
                if (cost < best.cost) best = Split{axis, b, cost, acc.box(), r.box()};
            }
        }
        if (best.axis >= 0) {
            // Normalise to the SAH expected cost relative to the parent box.
            const float parent = half_area(box);
            best.cost = parent > 0.0f ? options_.traversal_cost + options_.intersection_cost * best.cost / parent
                                      : kInfinity;
        }
        return best;
    }

    // 1 without cones; 1 + w·θ/π with them.
    float cone_factor(const NormalCone& cone) const {
        if (!use_cones_ || cone.is_empty()) return 1.0f;
        return 1.0f + options_.cone_weight * cone.half_angle / kPi;
    }

    std::span<const NormalCone> cones_;
    BvhBuildOptions options_;
    bool use_cones_ = false;
    std::vector<PrimRef> refs_;
};

}  // namespace

namespace {

// Fills wide[w] with the children of binary node `n` (opened to at most four), then their wide nodes.
void fill_wide(std::span<const BvhNode> nodes, std::uint32_t n, std::size_t w, std::vector<WideNode>& wide) {
    std::uint32_t children[4];
    int count = 0;
    if (nodes[n].is_leaf()) {
        children[count++] = n;
    } else {
        children[count++] = nodes[n].first;
        children[count++] = nodes[n].first + 1;
    }
    while (count < 4) {  // open the interior child of the largest area
        int best = -1;
        for (int i = 0; i < count; ++i)
            if (!nodes[children[i]].is_leaf() &&
                (best < 0 || half_area(nodes[children[i]].box) > half_area(nodes[children[best]].box)))
                best = i;
        if (best < 0) break;
        const BvhNode& open = nodes[children[best]];
        children[best] = open.first;
        children[count++] = open.first + 1;
    }
    WideNode node;
    node.count = static_cast<std::uint32_t>(count);
    for (int i = 0; i < 4; ++i) {
        const Bounds3& box = nodes[children[i < count ? i : 0]].box;  // unused slots repeat the first
        for (int a = 0; a < 3; ++a) {
            node.lo[a][i] = box.lo[a];
            node.hi[a][i] = box.hi[a];
        }
        node.child[i] = kWideLeaf | children[i < count ? i : 0];
    }
    std::uint32_t interior[4];
    int n_interior = 0;
    for (int i = 0; i < count; ++i) {
        if (nodes[children[i]].is_leaf()) continue;
        node.child[i] = static_cast<std::uint32_t>(wide.size());
        interior[n_interior++] = static_cast<std::uint32_t>(i);
        wide.emplace_back();
    }
    wide[w] = node;
    for (int k = 0; k < n_interior; ++k) fill_wide(nodes, children[interior[k]], node.child[interior[k]], wide);
}

}  // namespace

std::vector<WideNode> collapse_to_wide(std::span<const BvhNode> nodes) {
    std::vector<WideNode> wide;
    if (nodes.empty()) return wide;
    if (nodes.size() >= kWideLeaf) throw InvalidArgument("bvh: too many nodes for the wide view");
    wide.reserve(nodes.size() / 2 + 1);
    wide.emplace_back();
    fill_wide(nodes, 0, 0, wide);
    return wide;
}

Bvh build_bvh(std::span<const Bounds3> primitive_boxes, const BvhBuildOptions& options,
              std::span<const NormalCone> primitive_cones) {
    if (options.bin_count < 2 || options.bin_count > 64)
        throw InvalidArgument("bvh: bin_count must lie in [2, 64]");
    if (options.max_leaf_size < 1) throw InvalidArgument("bvh: max_leaf_size must be at least 1");
    for (const Bounds3& b : primitive_boxes)
        if (is_empty(b) || !all_finite(b.lo) || !all_finite(b.hi))
            throw InvalidArgument("bvh: primitive boxes must be finite and non-empty");
    if (options.cone_weight > 0.0f && primitive_cones.size() != primitive_boxes.size())
        throw InvalidArgument("bvh: cone_weight needs one normal cone per primitive");
    Bvh bvh = BinnedSahBuilder(primitive_boxes, options, primitive_cones).build();
    bvh.wide = collapse_to_wide(bvh.nodes);
    return bvh;
}

Bounds3 transform_bounds(const mat4& m, const Bounds3& b) {
    Bounds3 out;
    if (is_empty(b)) return out;
    for (int i = 0; i < 8; ++i) {
        const vec3 corner((i & 1) ? b.hi.x : b.lo.x, (i & 2) ? b.hi.y : b.lo.y, (i & 4) ? b.hi.z : b.lo.z);
        grow(out, vec3(m * vec4(corner, 1.0f)));
    }
    return out;
}

}  // namespace celbound
