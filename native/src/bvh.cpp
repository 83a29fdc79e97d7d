#include "celbound/bvh.hpp"

#include "celbound/errors.hpp"

#include <algorithm>
#include <array>
#include <numeric>

namespace celbound {

namespace {

struct Bin {
    Bounds3 box;
    NormalCone cone;
    std::uint32_t count = 0;
};

struct Split {
    int axis = -1;
    int bin = 0;  // primitives in bins [0, bin] go left
    float cost = kInfinity;
};

class BinnedSahBuilder {
public:
    BinnedSahBuilder(std::span<const Bounds3> boxes, const BvhBuildOptions& options,
                     std::span<const NormalCone> cones)
        : boxes_(boxes), cones_(cones), options_(options), centroids_(boxes.size()) {
        use_cones_ = options.cone_weight > 0.0f && cones.size() == boxes.size();
        for (std::size_t i = 0; i < boxes.size(); ++i) centroids_[i] = centre(boxes[i]);
    }

    Bvh build() {
        Bvh bvh;
        if (boxes_.empty()) return bvh;
        bvh.primitives.resize(boxes_.size());
        std::iota(bvh.primitives.begin(), bvh.primitives.end(), 0u);
        bvh.nodes.reserve(2 * boxes_.size() - 1);
        bvh.nodes.emplace_back();
        bvh.nodes[0].first = 0;
        bvh.nodes[0].count = static_cast<std::uint32_t>(boxes_.size());
        build_node(bvh, 0, 0);
        bvh.nodes.shrink_to_fit();
        return bvh;
    }

private:
    void build_node(Bvh& bvh, std::uint32_t index, int depth) {
        BvhNode& node = bvh.nodes[index];
        const std::uint32_t first = node.first;
        const std::uint32_t count = node.count;
        Bounds3 box, centroid_box;
        for (std::uint32_t k = first; k < first + count; ++k) {
            grow(box, boxes_[bvh.primitives[k]]);
            grow(centroid_box, centroids_[bvh.primitives[k]]);
        }
        node.box = box;
        if (count <= 1 || depth >= kMaxBvhDepth) return;

        const Split split = find_split(bvh, first, count, box, centroid_box);
        const float leaf_cost = options_.intersection_cost * static_cast<float>(count);
        std::uint32_t middle;
        if (split.axis >= 0 && (split.cost < leaf_cost || count > options_.max_leaf_size)) {
            const int axis = split.axis;
            const float lo = centroid_box.lo[axis];
            const float scale = bin_scale(centroid_box, axis);
            auto* begin = bvh.primitives.data() + first;
            auto* mid = std::partition(begin, begin + count, [&](std::uint32_t p) {
                return bin_index(centroids_[p][axis], lo, scale) <= split.bin;
            });
            middle = first + static_cast<std::uint32_t>(mid - begin);
        } else if (count > options_.max_leaf_size) {
            // All centroids coincide (or no split separates them): split by order to bound leaf size.
            middle = first + count / 2;
        } else {
            return;
        }
        if (middle == first || middle == first + count) middle = first + count / 2;

        const auto left = static_cast<std::uint32_t>(bvh.nodes.size());
        bvh.nodes.emplace_back();
        bvh.nodes.emplace_back();
        bvh.nodes[left] = BvhNode{{}, first, middle - first};
        bvh.nodes[left + 1] = BvhNode{{}, middle, first + count - middle};
        bvh.nodes[index].first = left;  // `node` may dangle after emplace_back: index again
        bvh.nodes[index].count = 0;
        build_node(bvh, left, depth + 1);
        build_node(bvh, left + 1, depth + 1);
    }

    float bin_scale(const Bounds3& centroid_box, int axis) const {
        const float e = centroid_box.hi[axis] - centroid_box.lo[axis];
        return e > 0.0f ? static_cast<float>(options_.bin_count) / e : 0.0f;
    }

    int bin_index(float c, float lo, float scale) const {
        const int b = static_cast<int>((c - lo) * scale);
        return std::clamp(b, 0, options_.bin_count - 1);
    }

    Split find_split(const Bvh& bvh, std::uint32_t first, std::uint32_t count, const Bounds3& box,
                     const Bounds3& centroid_box) const {
        Split best;
        const int n = options_.bin_count;
        std::array<Bin, 64> bins{};
        std::array<float, 64> right_area{};
        std::array<float, 64> right_angle{};
        std::array<std::uint32_t, 64> right_count{};
        for (int axis = 0; axis < 3; ++axis) {
            const float scale = bin_scale(centroid_box, axis);
            if (scale == 0.0f) continue;
            const float lo = centroid_box.lo[axis];
            std::fill(bins.begin(), bins.begin() + n, Bin{});
            for (std::uint32_t k = first; k < first + count; ++k) {
                const std::uint32_t p = bvh.primitives[k];
                Bin& bin = bins[static_cast<std::size_t>(bin_index(centroids_[p][axis], lo, scale))];
                grow(bin.box, boxes_[p]);
                if (use_cones_) bin.cone = merge(bin.cone, cones_[p]);
                ++bin.count;
            }
            Bounds3 acc;
            NormalCone acc_cone;
            std::uint32_t acc_count = 0;
            for (int b = n - 1; b > 0; --b) {
                grow(acc, bins[b].box);
                if (use_cones_) acc_cone = merge(acc_cone, bins[b].cone);
                acc_count += bins[b].count;
                right_area[b] = half_area(acc);
                right_angle[b] = cone_factor(acc_cone);
                right_count[b] = acc_count;
            }
            acc = Bounds3{};
            acc_cone = NormalCone{};
            acc_count = 0;
            for (int b = 0; b < n - 1; ++b) {
                grow(acc, bins[b].box);
                if (use_cones_) acc_cone = merge(acc_cone, bins[b].cone);
                acc_count += bins[b].count;
                if (acc_count == 0 || right_count[b + 1] == 0) continue;
                const float cost =
                    half_area(acc) * static_cast<float>(acc_count) * cone_factor(acc_cone) +
                    right_area[b + 1] * static_cast<float>(right_count[b + 1]) * right_angle[b + 1];
                if (cost < best.cost) best = Split{axis, b, cost};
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

    std::span<const Bounds3> boxes_;
    std::span<const NormalCone> cones_;
    bool use_cones_ = false;
    BvhBuildOptions options_;
    std::vector<vec3> centroids_;
};

}  // namespace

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
    return BinnedSahBuilder(primitive_boxes, options, primitive_cones).build();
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
