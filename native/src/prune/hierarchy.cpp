#include "prune/hierarchy.hpp"

#include "bounds/float_rounding.hpp"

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
    if (t.slot < 64) node.slot_mask |= std::uint64_t{1} << t.slot;
    else node.high_slots = true;
}

void add_child(PruneNode& node, const PruneNode& child) {
    grow(node.box, child.box);
    node.cone = merge(node.cone, child.cone);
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

// A grown cell as add_triangle takes it: its box, normal cone and normal deviation, its triangle's slot.
// The renderer's shading normal at barycentric b is the normalised Σ b_i·N_i of the raw vertex normals,
// linear in b: over the grown cell, a positive combination of its values at the grown corners, so inside
// their cone.
TriangleInfo cell_info(const MeshData& d, const TriangleInfo& triangle, const PruneCell& cell) {
    const uvec3 t = d.triangles[cell.triangle];
    const glm::dvec3 p0(d.positions[t.x]), p1(d.positions[t.y]), p2(d.positions[t.z]);
    const vec3 ng = face_normal(d, cell.triangle);
    TriangleInfo info;
    info.cone = cone_of(ng);
    info.deviation = triangle.deviation;
    info.slot = triangle.slot;
    glm::dvec3 lo(kInfinity), hi(-kInfinity);
    for (const glm::dvec2& b : grown_corners(cell)) {
        const glm::dvec3 q = p0 + (p1 - p0) * b.x + (p2 - p0) * b.y;
        lo = glm::min(lo, q);
        hi = glm::max(hi, q);
        if (d.normals.empty() || !d.tangents.empty()) continue;  // with tangents the triangle's cone is any direction
        const glm::dvec3 n = glm::dvec3(d.normals[t.x]) * (1.0 - b.x - b.y) + glm::dvec3(d.normals[t.y]) * b.x +
                             glm::dvec3(d.normals[t.z]) * b.y;
        const double len = glm::length(n);
        if (!(len > 0.0) || !std::isfinite(len)) {
            info.deviation = kPi;  // a corner's normal vanishes: any direction
            continue;
        }
        const vec3 u(n / len);
        info.deviation = std::max(info.deviation, angle_between(u, ng));
        info.cone = merge(info.cone, cone_of(u));
    }
    if (info.cone.half_angle >= 0.5f * kPi || info.deviation >= 0.5f * kPi) {
        info.cone.half_angle = kPi;
        info.deviation = kPi;
    }
    info.box = Bounds3{vec3(float_below(lo.x), float_below(lo.y), float_below(lo.z)),
                       vec3(float_above(hi.x), float_above(hi.y), float_above(hi.z))};
    return info;
}

// Empties a node's box, cone and slots (its links stay), for add_triangle or add_child to fill.
void clear_bounds(PruneNode& node) {
    node.box = Bounds3{};
    node.cone = NormalCone{};
    node.slot_mask = 0;
    node.high_slots = false;
}

// Splits the hierarchy's large triangles into cells (build_prune_hierarchy says which and how far).
class CellSplitter {
public:
    CellSplitter(PruneHierarchy& h, const Mesh& mesh, const std::vector<TriangleInfo>& info)
        : h_(h), data_(mesh.data), info_(info) {
        const vec3 e = extent(mesh.bounds);
        target_ = is_empty(mesh.bounds) ? 0.0 : glm::length(glm::dvec3(e)) / 256.0;
    }

    void split(std::size_t budget) {
        if (!(target_ > 0.0) || budget == 0 || h_.nodes.empty()) return;
        // Levels per triangle by size, then fewer levels everywhere until the cell nodes fit the budget.
        levels_.assign(data_.triangles.size(), 0);
        for (std::uint32_t t = 0; t < data_.triangles.size(); ++t) {
            if (h_.leaf_of_triangle[t] == kInvalidIndex) continue;
            const uvec3 v = data_.triangles[t];
            const glm::dvec3 a(data_.positions[v.x]), b(data_.positions[v.y]), c(data_.positions[v.z]);
            const double edge = std::max({glm::length(b - a), glm::length(c - b), glm::length(a - c)});
            std::uint32_t level = 0;
            while (level < kMaxCellLevel && edge / static_cast<double>(2u << level) >= target_) ++level;
            levels_[t] = level;
        }
        std::uint32_t max_level = kMaxCellLevel;
        auto nodes_at = [&](std::uint32_t cap) {
            std::size_t n = 0;
            for (const std::uint32_t l : levels_) {
                const std::uint32_t k = std::min(l, cap);
                if (k > 0) n += ((std::size_t{1} << (2 * (k + 1))) - 1) / 3;  // 1 + 4 + … + 4^k
            }
            return n;
        };
        while (max_level > 0 && nodes_at(max_level) > budget) --max_level;
        if (max_level == 0) return;
        for (std::uint32_t& l : levels_) l = std::min(l, max_level);

        // Each leaf's triangles; a leaf with large ones gets their cell trees (and a leaf of the rest).
        const std::size_t original = h_.nodes.size();
        std::vector<std::vector<std::uint32_t>> leaf_triangles(original);
        for (std::uint32_t t = 0; t < h_.leaf_of_triangle.size(); ++t)
            if (h_.leaf_of_triangle[t] != kInvalidIndex) leaf_triangles[h_.leaf_of_triangle[t]].push_back(t);
        bool any = false;
        for (std::uint32_t leaf = 0; leaf < original; ++leaf) {
            std::vector<std::uint32_t> large, small;
            for (const std::uint32_t t : leaf_triangles[leaf]) (levels_[t] > 0 ? large : small).push_back(t);
            if (large.empty()) continue;
            any = true;
            if (small.empty() && large.size() == 1) {
                add_cell_tree(leaf, large[0]);
                continue;
            }
            const auto first = static_cast<std::uint32_t>(h_.nodes.size());
            const auto count = static_cast<std::uint32_t>(large.size() + (small.empty() ? 0 : 1));
            h_.nodes.resize(h_.nodes.size() + count);
            h_.nodes[leaf].first_child = first;
            h_.nodes[leaf].child_count = count;
            for (std::uint32_t c = first; c < first + count; ++c) h_.nodes[c].parent = leaf;
            for (std::size_t k = 0; k < large.size(); ++k) add_cell_tree(first + static_cast<std::uint32_t>(k), large[k]);
            if (!small.empty()) {
                const std::uint32_t rest = first + count - 1;
                for (const std::uint32_t t : small) {
                    add_triangle(h_.nodes[rest], info_[t]);
                    h_.leaf_of_triangle[t] = rest;
                }
            }
        }
        if (!any) return;
        // Inner nodes again from their children (children always come after their parent).
        for (std::size_t i = h_.nodes.size(); i-- > 0;) {
            PruneNode& n = h_.nodes[i];
            if (n.is_leaf()) continue;
            clear_bounds(n);
            for (std::uint32_t c = 0; c < n.child_count; ++c) add_child(n, h_.nodes[n.first_child + c]);
        }
    }

private:
    // Node `index` becomes the root cell of triangle t, with its cells down to the triangle's level.
    void add_cell_tree(std::uint32_t index, std::uint32_t t) {
        h_.leaf_of_triangle[t] = index;
        add_cell(index, PruneCell{t, 0, {glm::dvec2(0.0, 0.0), glm::dvec2(1.0, 0.0), glm::dvec2(0.0, 1.0)}});
    }

    void add_cell(std::uint32_t index, const PruneCell& cell) {
        const auto id = static_cast<std::uint32_t>(h_.cells.size());
        h_.cells.push_back(cell);
        PruneNode& node = h_.nodes[index];
        node.cell = id;
        clear_bounds(node);  // a leaf that becomes its triangle's root cell held the whole triangle
        add_triangle(node, cell_info(data_, info_[cell.triangle], cell));
        if (cell.level >= levels_[cell.triangle]) return;
        // The children in locate_leaf's order: the corner triangles at a, b and c, then the middle one.
        const auto& [a, b, c] = cell.corners;
        const glm::dvec2 ab = 0.5 * (a + b), bc = 0.5 * (b + c), ca = 0.5 * (c + a);
        const std::array<std::array<glm::dvec2, 3>, 4> children{{{a, ab, ca}, {ab, b, bc}, {ca, bc, c}, {bc, ca, ab}}};
        const auto first = static_cast<std::uint32_t>(h_.nodes.size());
        h_.nodes.resize(h_.nodes.size() + 4);
        h_.nodes[index].first_child = first;
        h_.nodes[index].child_count = 4;
        for (std::uint32_t k = 0; k < 4; ++k) {
            h_.nodes[first + k].parent = index;
            add_cell(first + k, PruneCell{cell.triangle, cell.level + 1, children[k]});
        }
    }

    PruneHierarchy& h_;
    const MeshData& data_;
    const std::vector<TriangleInfo>& info_;
    double target_ = 0.0;
    std::vector<std::uint32_t> levels_;
};

}  // namespace

std::array<glm::dvec2, 3> grown_corners(const PruneCell& cell) {
    const glm::dvec2 c = (cell.corners[0] + cell.corners[1] + cell.corners[2]) / 3.0;
    std::array<glm::dvec2, 3> grown;
    for (int i = 0; i < 3; ++i) grown[i] = c + (cell.corners[i] - c) * (1.0 + kCellGrowth);
    return grown;
}

PruneHierarchy build_prune_hierarchy(const Mesh& mesh, const HierarchyOptions& options, std::size_t cell_budget) {
    const std::vector<TriangleInfo> info = triangle_infos(mesh);
    PruneHierarchy h = options.kind == HierarchyKind::Bvh ? from_bvh(mesh, info) : OctreeBuilder(mesh, info, options).build();
    CellSplitter(h, mesh, info).split(cell_budget);
    return h;
}

std::uint32_t locate_leaf(const PruneHierarchy& h, std::uint32_t triangle, const glm::dvec3& lambda, double tolerance) {
    std::uint32_t n = h.leaf_of_triangle[triangle];
    if (n == kInvalidIndex || h.nodes[n].cell == kInvalidIndex) return n;
    glm::dvec3 l = lambda;
    double tol = tolerance;
    while (!h.nodes[n].is_leaf()) {
        // The point's coordinates in the child's own corners (hierarchy.hpp's order); each step doubles
        // their distance from the parent's, and so their uncertainty.
        std::uint32_t child = 3;
        if (l.x >= 0.5) {
            child = 0;
            l = {2.0 * l.x - 1.0, 2.0 * l.y, 2.0 * l.z};
        } else if (l.y >= 0.5) {
            child = 1;
            l = {2.0 * l.x, 2.0 * l.y - 1.0, 2.0 * l.z};
        } else if (l.z >= 0.5) {
            child = 2;
            l = {2.0 * l.x, 2.0 * l.y, 2.0 * l.z - 1.0};
        } else {
            l = {1.0 - 2.0 * l.x, 1.0 - 2.0 * l.y, 1.0 - 2.0 * l.z};
        }
        tol *= 2.0;
        n = h.nodes[n].first_child + child;
    }
    // Held by the grown cell with every coordinate at least −kCellGrowth/3 (a little less: roundings).
    const double least = std::min({l.x, l.y, l.z}) - tol;
    return least > -0.99 * kCellGrowth / 3.0 ? n : kInvalidIndex;
}

}  // namespace celbound
