#include "prune/hierarchy.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

namespace celbound {

namespace {

struct TriangleInfo {
    Bounds3 box;
    NormalCone cone;
    float deviation = 0.0f;
    std::uint32_t slot = 0;
};

std::vector<TriangleInfo> triangle_infos(const Mesh& mesh) {
    const MeshData& d = mesh.data;
    std::vector<TriangleInfo> info(d.triangles.size());
    for (std::uint32_t i = 0; i < d.triangles.size(); ++i) {
        const uvec3 t = d.triangles[i];
        grow(info[i].box, d.positions[t.x]);
        grow(info[i].box, d.positions[t.y]);
        grow(info[i].box, d.positions[t.z]);
        info[i].cone = triangle_normal_cone(d, i, info[i].deviation);
        info[i].slot = d.material_slots.empty() ? 0u : d.material_slots[i];
    }
    return info;
}

void add_triangle(PruneNode& node, const TriangleInfo& t) {
    grow(node.box, t.box);
    node.cone = merge(node.cone, t.cone);
    node.normal_deviation = std::max(node.normal_deviation, t.deviation);
    if (t.slot < 64) node.slot_mask |= std::uint64_t{1} << t.slot;
    else node.high_slots = true;
}

void add_child(PruneNode& node, const PruneNode& child) {
    grow(node.box, child.box);
    node.cone = merge(node.cone, child.cone);
    node.normal_deviation = std::max(node.normal_deviation, child.normal_deviation);
    node.slot_mask |= child.slot_mask;
    node.high_slots = node.high_slots || child.high_slots;
}

PruneHierarchy from_bvh(const Mesh& mesh, const std::vector<TriangleInfo>& info) {
    PruneHierarchy h;
    h.kind = HierarchyKind::Bvh;
    const Bvh& bvh = mesh.bvh;
    h.nodes.resize(bvh.nodes.size());
    h.leaf_of_triangle.assign(mesh.data.triangles.size(), kInvalidIndex);
    // BVH children always come after their parent: fill leaves, then merge upwards in reverse order.
    for (std::size_t i = 0; i < bvh.nodes.size(); ++i) {
        const BvhNode& b = bvh.nodes[i];
        PruneNode& n = h.nodes[i];
        if (b.is_leaf()) {
            for (std::uint32_t k = b.first; k < b.first + b.count; ++k) {
                const std::uint32_t tri = bvh.primitives[k];
                add_triangle(n, info[tri]);
                h.leaf_of_triangle[tri] = static_cast<std::uint32_t>(i);
            }
        } else {
            n.first_child = b.first;
            n.child_count = 2;
            h.nodes[b.first].parent = h.nodes[b.first + 1].parent = static_cast<std::uint32_t>(i);
        }
    }
    for (std::size_t i = bvh.nodes.size(); i-- > 0;) {
        PruneNode& n = h.nodes[i];
        for (std::uint32_t c = 0; c < n.child_count; ++c) add_child(n, h.nodes[n.first_child + c]);
    }
    return h;
}

class OctreeBuilder {
public:
    OctreeBuilder(const Mesh& mesh, const std::vector<TriangleInfo>& info, const HierarchyOptions& options)
        : info_(info), options_(options) {
        hierarchy_.kind = HierarchyKind::Octree;
        hierarchy_.leaf_of_triangle.assign(mesh.data.triangles.size(), kInvalidIndex);
        for (std::uint32_t k = 0; k < mesh.bvh.primitives.size(); ++k) triangles_.push_back(mesh.bvh.primitives[k]);
    }

    PruneHierarchy build() {
        if (triangles_.empty()) return std::move(hierarchy_);
        Bounds3 cell;
        for (std::uint32_t t : triangles_) grow(cell, centre(info_[t].box));
        // A cube around the centroids, so that cells stay cubes.
        const vec3 c = centre(cell);
        const float half = 0.5f * std::max({extent(cell).x, extent(cell).y, extent(cell).z}) * 1.0001f + 1e-30f;
        cell = Bounds3{c - vec3(half), c + vec3(half)};
        hierarchy_.nodes.emplace_back();
        build_cell(0, cell, 0, static_cast<std::uint32_t>(triangles_.size()), 0);
        return std::move(hierarchy_);
    }

private:
    void build_cell(std::uint32_t index, const Bounds3& cell, std::uint32_t begin, std::uint32_t end, int depth) {
        const std::uint32_t count = end - begin;
        if (count <= options_.octree_min_primitives || depth >= options_.octree_max_depth) {
            build_cell_leaf(index, begin, end);
            return;
        }
        // Sort the triangles of this cell into octants by centroid (counting sort on the octant code).
        const vec3 mid = centre(cell);
        auto octant = [&](std::uint32_t t) {
            const vec3 p = centre(info_[t].box);
            return (p.x >= mid.x ? 1 : 0) | (p.y >= mid.y ? 2 : 0) | (p.z >= mid.z ? 4 : 0);
        };
        std::array<std::uint32_t, 9> offsets{};
        for (std::uint32_t k = begin; k < end; ++k) ++offsets[static_cast<std::size_t>(octant(triangles_[k])) + 1];
        std::partial_sum(offsets.begin(), offsets.end(), offsets.begin());
        std::vector<std::uint32_t> sorted(count);
        std::array<std::uint32_t, 8> cursor{};
        std::copy(offsets.begin(), offsets.begin() + 8, cursor.begin());
        for (std::uint32_t k = begin; k < end; ++k) sorted[cursor[static_cast<std::size_t>(octant(triangles_[k]))]++] = triangles_[k];
        std::copy(sorted.begin(), sorted.end(), triangles_.begin() + begin);

        const auto first_child = static_cast<std::uint32_t>(hierarchy_.nodes.size());
        std::uint32_t children = 0;
        for (int o = 0; o < 8; ++o)
            if (offsets[o + 1] > offsets[o]) ++children;
        if (children == 1 && depth + 1 >= options_.octree_max_depth) {
            // All centroids in one octant at the last level: this cell is the leaf.
            build_cell_leaf(index, begin, end);
            return;
        }
        hierarchy_.nodes.resize(hierarchy_.nodes.size() + children);
        hierarchy_.nodes[index].first_child = first_child;
        hierarchy_.nodes[index].child_count = children;
        std::uint32_t child = first_child;
        for (int o = 0; o < 8; ++o) {
            if (offsets[o + 1] == offsets[o]) continue;
            Bounds3 sub;
            sub.lo = vec3((o & 1) ? mid.x : cell.lo.x, (o & 2) ? mid.y : cell.lo.y, (o & 4) ? mid.z : cell.lo.z);
            sub.hi = vec3((o & 1) ? cell.hi.x : mid.x, (o & 2) ? cell.hi.y : mid.y, (o & 4) ? cell.hi.z : mid.z);
            hierarchy_.nodes[child].parent = index;
            build_cell(child, sub, begin + offsets[o], begin + offsets[o + 1], depth + 1);
            ++child;
        }
        PruneNode& n = hierarchy_.nodes[index];
        for (std::uint32_t c = 0; c < n.child_count; ++c) add_child(n, hierarchy_.nodes[n.first_child + c]);
    }

    void build_cell_leaf(std::uint32_t index, std::uint32_t begin, std::uint32_t end) {
        PruneNode& n = hierarchy_.nodes[index];
        for (std::uint32_t k = begin; k < end; ++k) {
            add_triangle(n, info_[triangles_[k]]);
            hierarchy_.leaf_of_triangle[triangles_[k]] = index;
        }
    }

    const std::vector<TriangleInfo>& info_;
    HierarchyOptions options_;
    PruneHierarchy hierarchy_;
    std::vector<std::uint32_t> triangles_;
};

}  // namespace

PruneHierarchy build_prune_hierarchy(const Mesh& mesh, const HierarchyOptions& options) {
    const std::vector<TriangleInfo> info = triangle_infos(mesh);
    if (options.kind == HierarchyKind::Bvh) return from_bvh(mesh, info);
    return OctreeBuilder(mesh, info, options).build();
}

}  // namespace celbound
