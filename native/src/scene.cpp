#include "celbound/scene.hpp"

#include "celbound/errors.hpp"
#include "celbound/hit_order.hpp"
#include "celbound/prune.hpp"
#include "celbound/triangle.hpp"

#include <chrono>
#include <cmath>
#include <string>

namespace celbound {

const Material& default_material() {
    static const Material material{};
    return material;
}

Scene::Scene() : prune_cache_(std::make_unique<PruneCache>()) {}
Scene::~Scene() = default;

std::uint32_t Scene::add_mesh(MeshData data) {
    ++content_version_;
    meshes_.push_back(std::make_shared<Mesh>(make_mesh(std::move(data))));
    return static_cast<std::uint32_t>(meshes_.size() - 1);
}

std::uint32_t Scene::add_instance(std::uint32_t mesh, const mat4& object_to_world, std::int32_t object_id,
                                  std::vector<std::uint32_t> material_map, const ObjectOptions& options) {
    if (!std::isfinite(options.outline_width) || options.outline_width < 0.0f)
        throw InvalidArgument("outline_width: must be finite and non-negative");
    if (options.has_outline_color &&
        !(all_finite(options.outline_color) && glm::all(glm::greaterThanEqual(options.outline_color, vec3(0.0f)))))
        throw InvalidArgument("outline_color: must be finite and non-negative");
    if (mesh >= meshes_.size())
        throw InvalidArgument("mesh: no mesh with id " + std::to_string(mesh) + " (the scene has " +
                              std::to_string(meshes_.size()) + ")");
    for (int c = 0; c < 4; ++c)
        if (!all_finite(vec3(object_to_world[c])) || !std::isfinite(object_to_world[c].w))
            throw InvalidArgument("transform: contains NaN or infinite values");
    const mat3 linear(object_to_world);
    const float det = glm::determinant(linear);
    if (!(std::abs(det) > 0.0f) || !std::isfinite(det))
        throw InvalidArgument("transform: the matrix is singular (zero scale)");
    Instance inst;
    inst.mesh = mesh;
    inst.object_to_world = object_to_world;
    inst.world_to_object = glm::inverse(object_to_world);
    // The normal matrix in double (the inverse of a nearly singular float matrix can overflow float).
    const glm::dmat3 normal_matrix = glm::transpose(glm::inverse(glm::dmat3(linear)));
    double largest = 0.0;
    for (int c = 0; c < 3; ++c) largest = std::max({largest, std::abs(normal_matrix[c].x), std::abs(normal_matrix[c].y),
                                                    std::abs(normal_matrix[c].z)});
    bool finite_inverse = std::isfinite(largest) && largest > 0.0;
    for (int c = 0; c < 4; ++c)
        finite_inverse = finite_inverse && all_finite(vec3(inst.world_to_object[c])) && std::isfinite(inst.world_to_object[c].w);
    if (!finite_inverse)
        throw InvalidArgument("transform: the matrix is nearly singular (its inverse overflows float)");
    // Normals are renormalised after the transform: scaling the matrix to entries <= 1 changes no
    // direction and keeps the products finite.
    inst.normal_to_world = mat3(normal_matrix * (1.0 / largest));
    inst.object_id = object_id < 0 ? static_cast<std::int32_t>(instances_.size()) : object_id;
    inst.material_map = std::move(material_map);
    inst.options = options;
    instances_.push_back(std::move(inst));
    top_level_built_ = false;
    ++content_version_;
    return static_cast<std::uint32_t>(instances_.size() - 1);
}

std::uint32_t Scene::add_material(Material material) {
    auto finite_non_negative = [](const vec3& c) { return all_finite(c) && c.x >= 0 && c.y >= 0 && c.z >= 0; };
    if (!finite_non_negative(material.base_color))
        throw InvalidArgument("base_color: must be finite and non-negative");
    if (!finite_non_negative(material.shade_color))
        throw InvalidArgument("shade_color: must be finite and non-negative");
    if (material.bands < 0) throw InvalidArgument("bands: must be 0 (use the render setting) or positive");
    if (!std::isfinite(material.outline_width) || material.outline_width < 0.0f)
        throw InvalidArgument("outline_width: must be finite and non-negative");
    if (material.has_outline_color && !finite_non_negative(material.outline_color))
        throw InvalidArgument("outline_color: must be finite and non-negative");
    auto in_range = [](float v, float lo, float hi) { return std::isfinite(v) && v >= lo && v <= hi; };
    if (!in_range(material.softness, 0.0f, 1e30f)) throw InvalidArgument("softness: must be finite and non-negative");
    if (!in_range(material.specular_size, 0.0f, 0.5f * kPi))
        throw InvalidArgument("specular_size: must lie in [0, pi/2] radians");
    if (!in_range(material.specular_threshold, 0.0f, 1e30f))
        throw InvalidArgument("specular_threshold: must be finite and non-negative");
    if (!finite_non_negative(material.specular_color))
        throw InvalidArgument("specular_color: must be finite and non-negative");
    if (!in_range(material.rim_width, 0.0f, 1.0f)) throw InvalidArgument("rim_width: must lie in [0, 1]");
    if (!finite_non_negative(material.rim_color)) throw InvalidArgument("rim_color: must be finite and non-negative");
    if (!finite_non_negative(material.emission_color))
        throw InvalidArgument("emission_color: must be finite and non-negative");
    if (!in_range(material.emission_strength, 0.0f, 1e30f))
        throw InvalidArgument("emission_strength: must be finite and non-negative");
    if (!in_range(material.hull_width, 0.0f, 1e30f)) throw InvalidArgument("hull_width: must be finite and non-negative");
    if (!finite_non_negative(material.hull_color)) throw InvalidArgument("hull_color: must be finite and non-negative");
    for (std::size_t i = 0; i < material.thresholds.size(); ++i) {
        if (!std::isfinite(material.thresholds[i])) throw InvalidArgument("thresholds: must be finite");
        if (i > 0 && material.thresholds[i] < material.thresholds[i - 1])
            throw InvalidArgument("thresholds: must be ascending");
    }
    materials_.push_back(std::move(material));
    ++content_version_;
    return static_cast<std::uint32_t>(materials_.size() - 1);
}

std::uint32_t Scene::add_light(Light light) {
    lights_.push_back(validated(light));
    ++content_version_;
    return static_cast<std::uint32_t>(lights_.size() - 1);
}

void Scene::set_world(const World& world) {
    if (!all_finite(world.color) || world.color.x < 0 || world.color.y < 0 || world.color.z < 0)
        throw InvalidArgument("world color: must be finite and non-negative");
    if (!std::isfinite(world.strength) || world.strength < 0.0f)
        throw InvalidArgument("world strength: must be finite and non-negative");
    world_ = world;
    ++content_version_;
}

void Scene::set_camera(const Camera& camera) { camera_ = validated(camera); }

std::size_t Scene::triangle_count() const {
    std::size_t n = 0;
    for (const auto& m : meshes_) n += m->data.triangles.size();
    return n;
}

std::size_t Scene::instanced_triangle_count() const {
    std::size_t n = 0;
    for (const Instance& inst : instances_) n += meshes_[inst.mesh]->data.triangles.size();
    return n;
}

std::size_t Scene::degenerate_triangle_count() const {
    std::size_t n = 0;
    for (const auto& m : meshes_) n += m->degenerate_count;
    return n;
}

std::size_t Scene::bvh_node_count() const {
    std::size_t n = top_level_.nodes.size();
    for (const auto& m : meshes_) n += m->bvh.nodes.size();
    return n;
}

std::size_t Scene::memory_bytes() const {
    std::size_t n = top_level_.nodes.capacity() * sizeof(BvhNode) + top_level_.primitives.capacity() * 4 +
                    instances_.capacity() * sizeof(Instance);
    for (const auto& m : meshes_) n += m->memory_bytes();
    for (const Material& mat : materials_)
        if (mat.texture) n += mat.texture->texels.capacity() * sizeof(vec4);
    return n;
}

BuildStats Scene::prepare(float cone_weight) {
    std::lock_guard lock(build_mutex_);
    const auto start = std::chrono::steady_clock::now();
    BuildStats stats;
    for (const Instance& inst : instances_)
        if (ensure_built(*meshes_[inst.mesh], cone_weight)) ++stats.meshes_built;
    if (!top_level_built_ || stats.meshes_built > 0) {
        // Instances of meshes with no hittable triangle stay out of the top level.
        std::vector<Bounds3> boxes;
        std::vector<std::uint32_t> ids;
        for (std::uint32_t i = 0; i < instances_.size(); ++i) {
            const Mesh& mesh = *meshes_[instances_[i].mesh];
            if (mesh.bvh.nodes.empty()) continue;
            const Bounds3 box = transform_bounds(instances_[i].object_to_world, mesh.bvh.nodes[0].box);
            if (!all_finite(box.lo) || !all_finite(box.hi))
                throw InvalidArgument("transform: instance " + std::to_string(i) +
                                      " lies beyond the range of float coordinates");
            boxes.push_back(box);
            ids.push_back(i);
        }
        top_level_ = build_bvh(boxes, BvhBuildOptions{.max_leaf_size = 2});
        for (std::uint32_t& p : top_level_.primitives) p = ids[p];
        top_level_built_ = true;
    }
    stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return stats;
}

ObjectRay to_object_space(const Instance& instance, const vec3& origin, const vec3& direction) {
    return ObjectRay{vec3(instance.world_to_object * vec4(origin, 1.0f)), mat3(instance.world_to_object) * direction};
}

namespace {

// Tests the ray against one instance's mesh, lowering t_max on a hit; returns at the first hit (any_hit).
bool any_hit_in_instance(const Scene& scene, std::uint32_t instance_index, const Ray& world_ray, float& t_max) {
    const Instance& inst = scene.instances()[instance_index];
    const Mesh& mesh = *scene.meshes()[inst.mesh];
    const ObjectRay ray = to_object_space(inst, world_ray.origin, world_ray.direction);
    const WatertightRay wray = make_watertight_ray(ray.origin, ray.direction);
    bool found = false;
    traverse_bvh(mesh.bvh, ray.origin, ray.direction, world_ray.t_min, t_max, [&](std::uint32_t, const BvhNode& node) {
        for (std::uint32_t k = node.first; k < node.first + node.count; ++k) {
            const auto& v = mesh.leaf_vertices[k];
            TriangleHit th;
            if (!intersect_triangle(wray, v[0], v[1], v[2], world_ray.t_min, t_max, th)) continue;
            found = true;
            return true;
        }
        return false;
    });
    return found;
}

// Ranks the hits of the ray in one instance's mesh against `best` (hit_order.hpp), updating `best` and
// `hit` when one outranks it. `top_entry` is the ray's entry distance into the top-level leaf holding the
// instance. With `CullFront`, triangles whose front (counter-clockwise side, in object space) faces the
// ray are skipped.
template <bool CullFront>
void closest_in_instance(const Scene& scene, std::uint32_t instance_index, const Ray& world_ray, float top_entry,
                         HitRank& best, Hit& hit) {
    const Instance& inst = scene.instances()[instance_index];
    const Mesh& mesh = *scene.meshes()[inst.mesh];
    const ObjectRay ray = to_object_space(inst, world_ray.origin, world_ray.direction);
    const WatertightRay wray = make_watertight_ray(ray.origin, ray.direction);
    traverse_bvh_closest(mesh.bvh, ray.origin, safe_reciprocal(ray.direction), world_ray.t_min, world_ray.t_max,
                         best.bound, [&](std::uint32_t node_index, const BvhNode& node, float entry) {
                             const float leaf_entry = std::max(top_entry, entry);
                             for (std::uint32_t k = node.first; k < node.first + node.count; ++k) {
                                 const auto& v = mesh.leaf_vertices[k];
                                 TriangleHit th;
                                 if (!intersect_triangle(wray, v[0], v[1], v[2], world_ray.t_min, world_ray.t_max, th))
                                     continue;
                                 if constexpr (CullFront) {
                                     if (glm::dot(glm::cross(v[1] - v[0], v[2] - v[0]), ray.direction) < 0.0f) continue;
                                 }
                                 const HitRank rank{rank_bound(th.t, leaf_entry), th.t, instance_index,
                                                    mesh.bvh.primitives[k]};
                                 if (!outranks(rank, best)) continue;
                                 best = rank;
                                 hit.t = th.t;
                                 hit.instance = instance_index;
                                 hit.triangle = rank.triangle;
                                 hit.leaf = node_index;
                                 hit.b1 = th.b1;
                                 hit.b2 = th.b2;
                             }
                         });
}

}  // namespace

bool Scene::closest_hit(const Ray& ray, Hit& hit, Culling culling) const {
    hit = Hit{};
    HitRank best;
    traverse_bvh_closest(top_level_, ray.origin, safe_reciprocal(ray.direction), ray.t_min, ray.t_max, best.bound,
                         [&](std::uint32_t, const BvhNode& node, float entry) {
                             for (std::uint32_t k = node.first; k < node.first + node.count; ++k) {
                                 if (culling == Culling::FrontFaces)
                                     closest_in_instance<true>(*this, top_level_.primitives[k], ray, entry, best, hit);
                                 else
                                     closest_in_instance<false>(*this, top_level_.primitives[k], ray, entry, best, hit);
                             }
                         });
    return hit.found();
}

bool Scene::any_hit(const Ray& ray) const {
    float t_max = ray.t_max;
    bool occluded = false;
    traverse_bvh(top_level_, ray.origin, ray.direction, ray.t_min, t_max,
                 [&](std::uint32_t, const BvhNode& node) {
                     for (std::uint32_t k = node.first; k < node.first + node.count; ++k) {
                         if (!instances_[top_level_.primitives[k]].options.casts_shadows) continue;
                         float t = t_max;
                         if (any_hit_in_instance(*this, top_level_.primitives[k], ray, t)) {
                             occluded = true;
                             return true;
                         }
                     }
                     return false;
                 });
    return occluded;
}

std::uint32_t Scene::material_index_of(const Instance& instance, std::uint32_t triangle) const {
    const MeshData& d = meshes_[instance.mesh]->data;
    const std::uint32_t slot = d.material_slots.empty() ? 0u : d.material_slots[triangle];
    if (instance.material_map.empty()) return slot;
    return slot < instance.material_map.size() ? instance.material_map[slot] : kInvalidIndex;
}

SurfacePoint Scene::surface_at(const Ray& ray, const Hit& hit) const {
    const Instance& inst = instances_[hit.instance];
    const MeshData& d = meshes_[inst.mesh]->data;
    const uvec3 tri = d.triangles[hit.triangle];
    const float b0 = 1.0f - hit.b1 - hit.b2;
    SurfacePoint s;
    s.position = ray.origin + ray.direction * hit.t;
    const vec3 object_ng = glm::cross(d.positions[tri.y] - d.positions[tri.x], d.positions[tri.z] - d.positions[tri.x]);
    // Only directions matter: each vector is made unit length before and after the normal matrix, so that
    // huge triangles, normals or scales cannot overflow (the normal matrix itself is scaled to entries <= 1).
    vec3 ng = unit_vector(inst.normal_to_world * unit_vector(object_ng, vec3(0.0f, 0.0f, 1.0f)), vec3(0.0f, 0.0f, 1.0f));
    vec3 ns = ng;
    if (!d.normals.empty()) {
        const vec3 object_ns = d.normals[tri.x] * b0 + d.normals[tri.y] * hit.b1 + d.normals[tri.z] * hit.b2;
        // Zero-length or cancelling vertex normals fall back to the face normal.
        const vec3 zero(0.0f);
        const vec3 world_ns = unit_vector(inst.normal_to_world * unit_vector(object_ns, zero), zero);
        if (world_ns != zero) {
            ns = world_ns;
            if (glm::dot(ns, ng) < 0.0f) ns = -ns;  // normals given inward: keep them on the face's side
        }
    }
    // Two-sided: face the ray.
    const bool back_facing = glm::dot(ng, ray.direction) > 0.0f;
    if (back_facing) {
        ng = -ng;
        ns = -ns;
    }
    s.geometric_normal = ng;
    s.shading_normal = ns;
    s.back_facing = back_facing;
    if (!d.uvs.empty()) s.uv = d.uvs[tri.x] * b0 + d.uvs[tri.y] * hit.b1 + d.uvs[tri.z] * hit.b2;
    s.material = material_index_of(inst, hit.triangle);
    s.object_id = inst.object_id;
    return s;
}

}  // namespace celbound
