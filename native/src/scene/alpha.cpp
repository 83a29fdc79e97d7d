#include "scene/alpha.hpp"

#include "celbound/scene.hpp"
#include "celbound/texture.hpp"

#include <algorithm>
#include <cmath>

namespace celbound {

float surface_alpha(const Material& material, const vec2& uv) {
    float alpha = material.alpha;
    if (material.texture) alpha *= material_texel(material, uv).w;
    return std::clamp(alpha, 0.0f, 1.0f);  // NaN (never from validated input) would pass through std::clamp
}

namespace {

// A 32-bit integer hash (the finaliser of MurmurHash3).
std::uint32_t mix(std::uint32_t h) {
    h ^= h >> 16;
    h *= 0x85ebca6bu;
    h ^= h >> 13;
    h *= 0xc2b2ae35u;
    h ^= h >> 16;
    return h;
}

// The cell index of coordinate x on a grid of `cell` from `lo`, wrapped to 32 bits.
std::uint32_t cell_of(float x, float lo, float cell) {
    const double c = std::floor((static_cast<double>(x) - lo) / cell);
    if (!std::isfinite(c)) return 0u;
    return static_cast<std::uint32_t>(static_cast<std::int64_t>(std::clamp(c, -1e15, 1e15)));
}

}  // namespace

float hashed_alpha_threshold(const Mesh& mesh, const vec3& p) {
    const vec3 extent = mesh.bounds.hi - mesh.bounds.lo;
    const float side = std::max({extent.x, extent.y, extent.z});
    const float cell = side > 0.0f && std::isfinite(side) ? side / 1024.0f : 1.0f;
    std::uint32_t h = mix(cell_of(p.x, mesh.bounds.lo.x, cell) ^ 0x9e3779b9u);
    h = mix(h ^ cell_of(p.y, mesh.bounds.lo.y, cell));
    h = mix(h ^ cell_of(p.z, mesh.bounds.lo.z, cell));
    return static_cast<float>((h >> 8) + 1u) * (1.0f / 16777216.0f);  // (0, 1]: alpha 1 never lets through
}

bool alpha_lets_through(const Material& material, float alpha, const Mesh& mesh, const vec3& object_position,
                        AlphaQuery query) {
    switch (material.alpha_mode) {
    case AlphaMode::Opaque: return false;
    case AlphaMode::Clip: return alpha < material.alpha_threshold;
    case AlphaMode::Hashed: return alpha < hashed_alpha_threshold(mesh, object_position);
    case AlphaMode::Blend: return query == AlphaQuery::Shadow ? alpha < material.alpha_threshold : !(alpha > 0.0f);
    }
    return false;
}

bool hit_lets_through(const Scene& scene, std::uint32_t instance, std::uint32_t triangle, float b1, float b2,
                      const vec3& direction, AlphaQuery query) {
    const Instance& inst = scene.instances()[instance];
    const Material& material = scene.material(scene.material_index_of(inst, triangle));
    if (!material.lets_rays_through()) return false;
    const Mesh& mesh = *scene.meshes()[inst.mesh];
    const MeshData& d = mesh.data;
    const uvec3 tri = d.triangles[triangle];
    if (material.backface_culling && query != AlphaQuery::Closest) {
        // In object space, which the sign of n·d keeps (the normal transforms by the inverse transpose):
        // a camera ray passes a back face; a shadow ray, cast towards the light, a front face (the light
        // sees its back).
        const vec3& p0 = d.positions[tri.x];
        const float facing = glm::dot(glm::cross(d.positions[tri.y] - p0, d.positions[tri.z] - p0), direction);
        if (query == AlphaQuery::Camera ? facing > 0.0f : facing < 0.0f) return true;
    }
    if (material.alpha_mode == AlphaMode::Opaque) return false;
    // As Scene::surface_at interpolates them, operation for operation.
    const float b0 = 1.0f - b1 - b2;
    vec2 uv(0.0f);
    if (!d.uvs.empty()) uv = d.uvs[tri.x] * b0 + d.uvs[tri.y] * b1 + d.uvs[tri.z] * b2;
    const float alpha = surface_alpha(material, uv);
    vec3 position(0.0f);
    if (material.alpha_mode == AlphaMode::Hashed)
        position = d.positions[tri.x] * b0 + d.positions[tri.y] * b1 + d.positions[tri.z] * b2;
    return alpha_lets_through(material, alpha, mesh, position, query);
}

}  // namespace celbound
