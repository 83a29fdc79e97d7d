#include "celbound/mesh.hpp"

#include "celbound/errors.hpp"

#include <cmath>
#include <string>

namespace celbound {

void validate(const MeshData& data) {
    const std::size_t n = data.positions.size();
    for (const vec3& p : data.positions)
        if (!all_finite(p)) throw InvalidArgument("positions: contain NaN or infinite values");
    for (const uvec3& t : data.triangles)
        if (t.x >= n || t.y >= n || t.z >= n)
            throw InvalidArgument("triangles: vertex index out of range (the mesh has " + std::to_string(n) +
                                  " positions)");
    if (!data.normals.empty()) {
        if (data.normals.size() != n) throw InvalidArgument("normals: expected one normal per position");
        for (const vec3& v : data.normals)
            if (!all_finite(v)) throw InvalidArgument("normals: contain NaN or infinite values");
    }
    if (!data.uvs.empty()) {
        if (data.uvs.size() != n) throw InvalidArgument("uvs: expected one uv per position");
        for (const vec2& uv : data.uvs)
            if (!std::isfinite(uv.x) || !std::isfinite(uv.y))
                throw InvalidArgument("uvs: contain NaN or infinite values");
    }
    if (!data.colors.empty()) {
        if (data.colors.size() != n) throw InvalidArgument("colors: expected one colour per position");
        for (const vec3& c : data.colors)
            if (!all_finite(c)) throw InvalidArgument("colors: contain NaN or infinite values");
    }
    if (!data.tangents.empty()) {
        if (data.tangents.size() != n) throw InvalidArgument("tangents: expected one tangent per position");
        for (const vec4& t : data.tangents)
            if (!all_finite(vec3(t)) || !std::isfinite(t.w))
                throw InvalidArgument("tangents: contain NaN or infinite values");
    }
    if (!data.material_slots.empty() && data.material_slots.size() != data.triangles.size())
        throw InvalidArgument("material_indices: expected one material index per triangle");
}

Mesh make_mesh(MeshData data) {
    validate(data);
    Mesh mesh;
    mesh.data = std::move(data);
    // Clamped so that a colour never raises the albedo above the material's own bound (max_albedo).
    for (vec3& c : mesh.data.colors) c = glm::clamp(c, vec3(0.0f), vec3(1.0f));
    for (const vec3& p : mesh.data.positions) grow(mesh.bounds, p);
    return mesh;
}

vec3 face_normal(const MeshData& data, std::uint32_t triangle) {
    const uvec3 t = data.triangles[triangle];
    const vec3 n = glm::cross(data.positions[t.y] - data.positions[t.x], data.positions[t.z] - data.positions[t.x]);
    return unit_vector(n, vec3(0.0f, 0.0f, 1.0f));
}

NormalCone triangle_normal_cone(const MeshData& data, std::uint32_t triangle, float& deviation) {
    const vec3 ng = face_normal(data, triangle);
    NormalCone cone = cone_of(ng);
    deviation = 0.0f;
    if (!data.tangents.empty()) {  // a normal map may bend the shading normal anywhere
        deviation = kPi;
        return NormalCone{ng, kPi};
    }
    if (data.normals.empty()) return cone;
    const uvec3 t = data.triangles[triangle];
    for (const std::uint32_t v : {t.x, t.y, t.z}) {
        const vec3 u = unit_vector(data.normals[v], vec3(0.0f));
        if (u == vec3(0.0f)) continue;  // a zero normal adds nothing to the interpolation
        deviation = std::max(deviation, angle_between(u, ng));
        cone = merge(cone, cone_of(u));
    }
    if (cone.half_angle >= 0.5f * kPi || deviation >= 0.5f * kPi) {
        cone.half_angle = kPi;
        deviation = kPi;
    }
    return cone;
}

bool ensure_built(Mesh& mesh, float cone_weight) {
    if (mesh.built && mesh.bvh_cone_weight == cone_weight) return false;
    const MeshData& d = mesh.data;
    std::vector<Bounds3> boxes;
    std::vector<NormalCone> cones;
    std::vector<std::uint32_t> kept;
    boxes.reserve(d.triangles.size());
    kept.reserve(d.triangles.size());
    mesh.degenerate_count = 0;
    for (std::uint32_t i = 0; i < d.triangles.size(); ++i) {
        const uvec3 t = d.triangles[i];
        const vec3 a = d.positions[t.x], b = d.positions[t.y], c = d.positions[t.z];
        const vec3 n = glm::cross(b - a, c - a);
        // Zero area in float (or an overflowing cross product): no ray can hit it meaningfully.
        if (!(glm::dot(n, n) > 0.0f) || !all_finite(n)) {
            ++mesh.degenerate_count;
            continue;
        }
        Bounds3 box;
        grow(box, a);
        grow(box, b);
        grow(box, c);
        boxes.push_back(box);
        kept.push_back(i);
        if (cone_weight > 0.0f) {
            float deviation;
            cones.push_back(triangle_normal_cone(d, i, deviation));
        }
    }
    mesh.bvh = build_bvh(boxes, BvhBuildOptions{.cone_weight = cone_weight}, cones);
    // Map BVH primitive slots back to triangle ids and lay the vertices out in leaf order.
    mesh.leaf_vertices.resize(mesh.bvh.primitives.size());
    for (std::size_t k = 0; k < mesh.bvh.primitives.size(); ++k) {
        const std::uint32_t tri = kept[mesh.bvh.primitives[k]];
        mesh.bvh.primitives[k] = tri;
        const uvec3 t = d.triangles[tri];
        mesh.leaf_vertices[k] = {d.positions[t.x], d.positions[t.y], d.positions[t.z]};
    }
    mesh.built = true;
    mesh.bvh_cone_weight = cone_weight;
    ++mesh.version;
    return true;
}

std::size_t Mesh::memory_bytes() const {
    return data.positions.capacity() * sizeof(vec3) + data.triangles.capacity() * sizeof(uvec3) +
           data.normals.capacity() * sizeof(vec3) + data.uvs.capacity() * sizeof(vec2) + data.colors.capacity() * sizeof(vec3) +
           data.tangents.capacity() * sizeof(vec4) + data.material_slots.capacity() * sizeof(std::uint32_t) + bvh.memory_bytes() +
           leaf_vertices.capacity() * sizeof(leaf_vertices[0]);
}

}  // namespace celbound
