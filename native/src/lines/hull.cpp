#include "lines/hull.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <unordered_map>

namespace celbound {

namespace {

struct PositionKey {
    std::uint32_t x, y, z;
    bool operator==(const PositionKey&) const = default;
};

struct PositionHash {
    std::size_t operator()(const PositionKey& k) const {
        std::uint64_t h = k.x * 0x9E3779B97F4A7C15ull;
        h ^= (h >> 29) ^ (k.y * 0xBF58476D1CE4E5B9ull);
        h ^= (h >> 31) ^ (k.z * 0x94D049BB133111EBull);
        return static_cast<std::size_t>(h ^ (h >> 32));
    }
};

PositionKey key_of(const vec3& p) {
    // +0 and -0 are one position.
    auto bits = [](float v) { return std::bit_cast<std::uint32_t>(v == 0.0f ? 0.0f : v); };
    return {bits(p.x), bits(p.y), bits(p.z)};
}

float corner_angle(const vec3& a, const vec3& b, const vec3& c) {
    const vec3 u = b - a, v = c - a;
    return std::atan2(glm::length(glm::cross(u, v)), glm::dot(u, v));
}

}  // namespace

MeshData hull_shell(const std::vector<vec3>& positions, const std::vector<uvec3>& triangles,
                    const std::vector<std::uint32_t>& materials,
                    const std::function<float(const vec3&, std::uint32_t)>& width) {
    // Weld vertices by position.
    std::unordered_map<PositionKey, std::uint32_t, PositionHash> group_of;
    std::vector<std::uint32_t> group(positions.size());
    std::vector<vec3> group_position;
    for (std::size_t v = 0; v < positions.size(); ++v) {
        const auto [it, added] = group_of.try_emplace(key_of(positions[v]), static_cast<std::uint32_t>(group_position.size()));
        if (added) group_position.push_back(positions[v]);
        group[v] = it->second;
    }
    const std::size_t groups = group_position.size();
    std::vector<vec3> normal(groups, vec3(0.0f));
    std::vector<float> min_cos(groups, 1.0f);
    std::vector<float> offset(groups, 0.0f);
    std::vector<vec3> face(triangles.size(), vec3(0.0f));
    for (std::size_t t = 0; t < triangles.size(); ++t) {
        const uvec3 tri = triangles[t];
        const vec3 p[3] = {positions[tri.x], positions[tri.y], positions[tri.z]};
        const vec3 n = glm::cross(p[1] - p[0], p[2] - p[0]);
        const float len = glm::length(n);
        if (!(len > 0.0f) || !std::isfinite(len)) continue;  // degenerate: moves nothing
        face[t] = n / len;
        for (int k = 0; k < 3; ++k)
            normal[group[tri[k]]] += corner_angle(p[k], p[(k + 1) % 3], p[(k + 2) % 3]) * face[t];
    }
    for (vec3& n : normal) n = unit_vector(n, vec3(0.0f));
    for (std::size_t t = 0; t < triangles.size(); ++t) {
        if (face[t] == vec3(0.0f)) continue;
        for (int k = 0; k < 3; ++k) {
            const std::uint32_t g = group[triangles[t][k]];
            min_cos[g] = std::min(min_cos[g], glm::dot(normal[g], face[t]));
            offset[g] = std::max(offset[g], width(group_position[g], materials[t]));
        }
    }
    MeshData shell;
    shell.positions.resize(groups);
    for (std::size_t g = 0; g < groups; ++g)
        shell.positions[g] = group_position[g] + normal[g] * (offset[g] / std::clamp(min_cos[g], 0.25f, 1.0f));
    shell.triangles.reserve(triangles.size());
    shell.material_slots.reserve(triangles.size());
    for (std::size_t t = 0; t < triangles.size(); ++t) {
        const uvec3 tri = triangles[t];
        shell.triangles.push_back(uvec3(group[tri.x], group[tri.y], group[tri.z]));
        shell.material_slots.push_back(materials[t]);
    }
    return shell;
}

HullLayer::HullLayer(const Scene& scene, const CameraFrame& frame, const OutlineSettings& outline, int image_height)
    : shells_(std::make_unique<Scene>()) {
    // A pixel's footprint at distance t along the view axis: spacing + t·spread (orthographic: spacing;
    // perspective: t·spread), from two neighbouring rays at the image centre.
    const float cx = 0.5f * static_cast<float>(frame.width), cy = 0.5f * static_cast<float>(frame.height);
    const Ray r0 = primary_ray(frame, cx, cy);
    const Ray r1 = primary_ray(frame, cx + 1.0f, cy);
    const float spacing = glm::length(r1.origin - r0.origin);
    const float spread = glm::length(r1.direction - r0.direction);
    auto width = [&](const vec3& p, std::uint32_t m) {
        const Material& mat = scene.material(m);
        if (!mat.hull_width_pixels) return mat.hull_width;
        const float t = std::max(0.0f, glm::dot(p - r0.origin, r0.direction));
        return line_width_pixels(outline, mat.hull_width, image_height) * (spacing + t * spread);
    };
    for (const Instance& inst : scene.instances()) {
        if (!inst.options.seen_by(RayKind::Camera)) continue;  // a hull is seen by the camera only
        if (inst.options.holdout) continue;                    // a hole draws no lines, its hull neither
        const MeshData& d = scene.meshes()[inst.mesh]->data;
        std::vector<uvec3> triangles;
        std::vector<std::uint32_t> materials;
        for (std::uint32_t t = 0; t < d.triangles.size(); ++t) {
            const std::uint32_t m = scene.material_index_of(inst, t);
            const Material& mat = scene.material(m);
            if (!mat.hull || !(mat.hull_width > 0.0f)) continue;
            triangles.push_back(d.triangles[t]);
            materials.push_back(m);
        }
        if (triangles.empty()) continue;
        std::vector<vec3> world(d.positions.size());
        for (std::size_t v = 0; v < world.size(); ++v) world[v] = vec3(inst.object_to_world * vec4(d.positions[v], 1.0f));
        // A mirroring transform turns the winding: keep the shell's front faces outside.
        if (glm::determinant(mat3(inst.object_to_world)) < 0.0f)
            for (uvec3& t : triangles) std::swap(t.y, t.z);
        MeshData shell = hull_shell(world, triangles, materials, width);
        bool finite = true;
        for (const vec3& p : shell.positions) finite = finite && all_finite(p);
        if (!finite) continue;  // a width beyond float range: no hull rather than a broken one
        const std::uint32_t mesh = shells_->add_mesh(std::move(shell));
        shells_->add_instance(mesh, mat4(1.0f), inst.object_id, {});
    }
    shells_->prepare();
}

std::uint32_t HullLayer::hull_before(const Ray& ray, const Hit& surface) const {
    Ray to_surface = ray;
    if (surface.found()) to_surface.t_max = surface.t;
    Hit hit;
    if (!shells_->closest_hit(to_surface, hit, Culling::FrontFaces)) return kInvalidIndex;
    const MeshData& d = shells_->meshes()[shells_->instances()[hit.instance].mesh]->data;
    return d.material_slots[hit.triangle];
}

}  // namespace celbound
