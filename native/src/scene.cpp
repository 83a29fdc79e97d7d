#include "celbound/scene.hpp"

#include "celbound/errors.hpp"
#include "celbound/hit_order.hpp"
#include "celbound/prune.hpp"
#include "celbound/triangle.hpp"
#include "indirect/irradiance_cache.hpp"

#include "simd_lanes.hpp"
#include "wide_traversal.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

namespace celbound {

const Material& default_material() {
    static const Material material{};
    return material;
}

Scene::Scene() : prune_cache_(std::make_unique<PruneCache>()), indirect_cache_(std::make_unique<IrradianceCache>()) {}
Scene::~Scene() = default;

std::uint32_t Scene::add_mesh(MeshData data) {
    ++content_version_;
    meshes_.push_back(std::make_shared<Mesh>(make_mesh(std::move(data))));
    return static_cast<std::uint32_t>(meshes_.size() - 1);
}

namespace {

// The line options materials and objects both have: a width (0: the settings') and an optional colour.
void check_line_options(float outline_width, bool has_outline_color, const vec3& outline_color) {
    if (!std::isfinite(outline_width) || outline_width < 0.0f)
        throw InvalidArgument("outline_width: must be finite and non-negative");
    if (has_outline_color && !finite_non_negative(outline_color))
        throw InvalidArgument("outline_color: must be finite and non-negative");
}

// Sets an instance's three matrices from its object-to-world transform, refusing what cannot be inverted
// in float (the transform's validation for add_instance and set_instance_transform alike).
void place(Instance& inst, const mat4& object_to_world) {
    for (int c = 0; c < 4; ++c)
        if (!all_finite(vec3(object_to_world[c])) || !std::isfinite(object_to_world[c].w))
            throw InvalidArgument("transform: contains NaN or infinite values");
    const mat3 linear(object_to_world);
    const float det = glm::determinant(linear);
    if (!(std::abs(det) > 0.0f) || !std::isfinite(det))
        throw InvalidArgument("transform: the matrix is singular (zero scale)");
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
}

}  // namespace

std::uint32_t Scene::add_instance(std::uint32_t mesh, const mat4& object_to_world, std::int32_t object_id,
                                  std::vector<std::uint32_t> material_map, const ObjectOptions& options) {
    check_line_options(options.outline_width, options.has_outline_color, options.outline_color);
    if (mesh >= meshes_.size())
        throw InvalidArgument("mesh: no mesh with id " + std::to_string(mesh) + " (the scene has " +
                              std::to_string(meshes_.size()) + ")");
    Instance inst;
    inst.mesh = mesh;
    place(inst, object_to_world);
    inst.object_id = object_id < 0 ? static_cast<std::int32_t>(instances_.size()) : object_id;
    inst.material_map = std::move(material_map);
    inst.options = options;
    instances_.push_back(std::move(inst));
    top_level_built_ = false;
    ++content_version_;
    return static_cast<std::uint32_t>(instances_.size() - 1);
}

void Scene::set_instance_transform(std::uint32_t instance, const mat4& object_to_world) {
    if (instance >= instances_.size())
        throw InvalidArgument("instance: no instance with id " + std::to_string(instance) + " (the scene has " +
                              std::to_string(instances_.size()) + ")");
    Instance moved = instances_[instance];  // the scene stays as it was when the transform is refused
    place(moved, object_to_world);
    instances_[instance] = std::move(moved);
    top_level_built_ = false;  // prepare() rebuilds the top level only: the mesh BVHs stay
    ++content_version_;
}

void Scene::set_instance_mesh(std::uint32_t instance, std::uint32_t mesh) {
    if (instance >= instances_.size())
        throw InvalidArgument("instance: no instance with id " + std::to_string(instance) + " (the scene has " +
                              std::to_string(instances_.size()) + ")");
    if (mesh >= meshes_.size())
        throw InvalidArgument("mesh: no mesh with id " + std::to_string(mesh) + " (the scene has " +
                              std::to_string(meshes_.size()) + ")");
    instances_[instance].mesh = mesh;
    top_level_built_ = false;
    ++content_version_;
}

std::uint32_t Scene::add_material(Material material) {
    if (!finite_non_negative(material.base_color))
        throw InvalidArgument("base_color: must be finite and non-negative");
    if (!finite_non_negative(material.shade_color))
        throw InvalidArgument("shade_color: must be finite and non-negative");
    if (material.bands < 0) throw InvalidArgument("bands: must be 0 (use the render setting) or positive");
    check_line_options(material.outline_width, material.has_outline_color, material.outline_color);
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
    if (!finite_non_negative(world.color)) throw InvalidArgument("world color: must be finite and non-negative");
    if (!std::isfinite(world.strength) || world.strength < 0.0f)
        throw InvalidArgument("world strength: must be finite and non-negative");
    world_ = world;
    ++content_version_;
}

void Scene::set_camera(const Camera& camera) { camera_ = validated(camera); }

std::uint32_t Scene::add_irradiance_volume(const IrradianceVolume& volume) {
    const Bounds3& b = volume.box;
    if (!all_finite(b.lo) || !all_finite(b.hi) || !(b.lo.x < b.hi.x && b.lo.y < b.hi.y && b.lo.z < b.hi.z))
        throw InvalidArgument("irradiance volume: the box must be finite with lo < hi on every axis");
    for (int a = 0; a < 3; ++a)
        if (volume.resolution[a] < 1 || volume.resolution[a] > 64)
            throw InvalidArgument("irradiance volume: resolution must lie in [1, 64] on every axis");
    volumes_.push_back(volume);
    ++content_version_;
    return static_cast<std::uint32_t>(volumes_.size() - 1);
}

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
    std::size_t n = top_level_.memory_bytes() + instances_.capacity() * sizeof(Instance);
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
    // Written out (as glm evaluates m * vec4(origin, 1) and mat3(m) * direction), because the packet kernels
    // repeat these very operations lane by lane.
    const mat4& m = instance.world_to_object;
    ObjectRay r;
    for (int i = 0; i < 3; ++i) {
        r.origin[i] = (m[0][i] * origin.x + m[1][i] * origin.y) + (m[2][i] * origin.z + m[3][i]);
        r.direction[i] = (m[0][i] * direction.x + m[1][i] * direction.y) + m[2][i] * direction.z;
    }
    return r;
}

namespace {

// Whether the ray meets a triangle of one instance's mesh within its (t_min, t_max); stops at the first.
bool any_hit_in_instance(const Scene& scene, std::uint32_t instance_index, const Ray& world_ray) {
    const Instance& inst = scene.instances()[instance_index];
    const Mesh& mesh = *scene.meshes()[inst.mesh];
    const ObjectRay ray = to_object_space(inst, world_ray.origin, world_ray.direction);
    const WatertightRay wray = make_watertight_ray(ray.origin, ray.direction);
    bool found = false;
    traverse_wide(mesh.bvh, ray.origin, safe_reciprocal(ray.direction), world_ray.t_min, world_ray.t_max, kInfinity,
                  [&](std::uint32_t, const BvhNode& node, float) {
                      for (std::uint32_t k = node.first; k < node.first + node.count; ++k) {
                          const auto& v = mesh.leaf_vertices[k];
                          TriangleHit th;
                          if (intersect_triangle(wray, v[0], v[1], v[2], world_ray.t_min, world_ray.t_max, th)) {
                              found = true;
                              return true;
                          }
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
    traverse_wide(mesh.bvh, ray.origin, safe_reciprocal(ray.direction), world_ray.t_min, world_ray.t_max, best.bound,
                  [&](std::uint32_t node_index, const BvhNode& node, float entry) {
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
                      return false;
                  });
}

}  // namespace

bool Scene::closest_hit(const Ray& ray, Hit& hit, Culling culling) const {
    hit = Hit{};
    HitRank best;
    traverse_wide(top_level_, ray.origin, safe_reciprocal(ray.direction), ray.t_min, ray.t_max, best.bound,
                  [&](std::uint32_t, const BvhNode& node, float entry) {
                      for (std::uint32_t k = node.first; k < node.first + node.count; ++k) {
                          if (culling == Culling::FrontFaces)
                              closest_in_instance<true>(*this, top_level_.primitives[k], ray, entry, best, hit);
                          else
                              closest_in_instance<false>(*this, top_level_.primitives[k], ray, entry, best, hit);
                      }
                      return false;
                  });
    return hit.found();
}

bool Scene::any_hit(const Ray& ray) const {
    bool occluded = false;
    traverse_wide(top_level_, ray.origin, safe_reciprocal(ray.direction), ray.t_min, ray.t_max, kInfinity,
                  [&](std::uint32_t, const BvhNode& node, float) {
                      for (std::uint32_t k = node.first; k < node.first + node.count; ++k) {
                          if (!instances_[top_level_.primitives[k]].options.casts_shadows) continue;
                          if (any_hit_in_instance(*this, top_level_.primitives[k], ray)) {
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
    SurfacePoint s{};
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
    if (!d.colors.empty()) {
        s.color = d.colors[tri.x] * b0 + d.colors[tri.y] * hit.b1 + d.colors[tri.z] * hit.b2;
        s.colored = true;
    }
    s.material = material_index_of(inst, hit.triangle);
    s.object_id = inst.object_id;
    return s;
}

namespace {

// Vectors of lanes for surfaces_at: each function repeats, lane by lane, the glm or geometry.hpp function
// named beside it, operation for operation.
template <class V>
struct Vec3s {
    typename V::F x, y, z;
};

template <class V>
Vec3s<V> load3(const float (*a)[V::width], int k) {  // rows 3k, 3k + 1, 3k + 2 of lanes
    return {V::load(a[0 + 3 * k]), V::load(a[1 + 3 * k]), V::load(a[2 + 3 * k])};
}

template <class V>
Vec3s<V> select3(typename V::M m, const Vec3s<V>& a, const Vec3s<V>& b) {
    return {V::select(m, a.x, b.x), V::select(m, a.y, b.y), V::select(m, a.z, b.z)};
}

template <class V>
Vec3s<V> neg3(const Vec3s<V>& a) {
    return {V::neg(a.x), V::neg(a.y), V::neg(a.z)};
}

template <class V>
typename V::F dot3(const Vec3s<V>& a, const Vec3s<V>& b) {  // glm::dot: (x*x' + y*y') + z*z'
    return V::add(V::add(V::mul(a.x, b.x), V::mul(a.y, b.y)), V::mul(a.z, b.z));
}

template <class V>
Vec3s<V> cross3(const Vec3s<V>& a, const Vec3s<V>& b) {  // glm::cross
    return {V::sub(V::mul(a.y, b.z), V::mul(b.y, a.z)), V::sub(V::mul(a.z, b.x), V::mul(b.z, a.x)),
            V::sub(V::mul(a.x, b.y), V::mul(b.x, a.y))};
}

// mat3 * v for a matrix per lane, m[c][r] the lanes of column c, row r: (m0r * x + m1r * y) + m2r * z.
template <class V>
Vec3s<V> transform3(const typename V::F (&m)[3][3], const Vec3s<V>& v) {
    typename V::F r[3];
    for (int i = 0; i < 3; ++i) r[i] = V::add(V::add(V::mul(m[0][i], v.x), V::mul(m[1][i], v.y)), V::mul(m[2][i], v.z));
    return {r[0], r[1], r[2]};
}

template <class V>
Vec3s<V> unit_vector3(const Vec3s<V>& v, const vec3& fallback) {  // unit_vector (geometry.hpp)
    // m = std::max({|x|, |y|, |z|}), which folds left with std::max.
    const typename V::F m = V::std_max(V::std_max(V::abs(v.x), V::abs(v.y)), V::abs(v.z));
    const typename V::M ok = V::both(V::gt(m, V::splat(0.0f)), V::lt(m, V::splat(kInfinity)));
    const Vec3s<V> s{V::div(v.x, m), V::div(v.y, m), V::div(v.z, m)};
    const typename V::F length = V::sqrt(dot3<V>(s, s));
    return select3<V>(ok, {V::div(s.x, length), V::div(s.y, length), V::div(s.z, length)},
                      {V::splat(fallback.x), V::splat(fallback.y), V::splat(fallback.z)});
}

}  // namespace

void Scene::surfaces_at(std::span<const Ray> rays, std::span<const Hit> hits, std::span<SurfacePoint> result) const {
#if defined(CELBOUND_LANES_SSE2)
    using V = lanes::Sse2;
#else
    using V = lanes::Portable;
#endif
    using F = typename V::F;
    constexpr int n = V::width;
    const std::size_t count = std::min({rays.size(), hits.size(), result.size()});
    std::size_t next = 0;
    for (;;) {
        // The next n hits (fewer at the end; the rest of the lanes repeat the first).
        std::size_t lane_of[n];
        int lanes = 0;
        for (; next < count && lanes < n; ++next)
            if (hits[next].found()) lane_of[lanes++] = next;
        if (lanes == 0) return;
        for (int k = lanes; k < n; ++k) lane_of[k] = lane_of[0];
        // Gathered by lane: vertex positions, vertex normals (0 without), the instance's normal matrix, ray.
        alignas(16) float p[9][n], nv[9][n], nm[9][n], o[3][n], d[3][n], t[n], b1[n], b2[n];
        unsigned smooth = 0;
        for (int k = 0; k < n; ++k) {
            const Hit& hit = hits[lane_of[k]];
            const Ray& ray = rays[lane_of[k]];
            const Instance& inst = instances_[hit.instance];
            const MeshData& md = meshes_[inst.mesh]->data;
            const uvec3 tri = md.triangles[hit.triangle];
            for (int v = 0; v < 3; ++v)
                for (int c = 0; c < 3; ++c) {
                    p[3 * v + c][k] = md.positions[tri[v]][c];
                    nv[3 * v + c][k] = md.normals.empty() ? 0.0f : md.normals[tri[v]][c];
                    nm[3 * v + c][k] = inst.normal_to_world[v][c];
                }
            if (!md.normals.empty()) smooth |= 1u << k;
            for (int c = 0; c < 3; ++c) {
                o[c][k] = ray.origin[c];
                d[c][k] = ray.direction[c];
            }
            t[k] = hit.t;
            b1[k] = hit.b1;
            b2[k] = hit.b2;
        }
        F normal_matrix[3][3];
        for (int c = 0; c < 3; ++c)
            for (int r = 0; r < 3; ++r) normal_matrix[c][r] = V::load(nm[3 * c + r]);
        const F w1 = V::load(b1), w2 = V::load(b2);
        const F w0 = V::sub(V::sub(V::splat(1.0f), w1), w2);  // 1 - b1 - b2
        const F tt = V::load(t);
        const Vec3s<V> dir{V::load(d[0]), V::load(d[1]), V::load(d[2])};
        const Vec3s<V> position{V::add(V::load(o[0]), V::mul(dir.x, tt)), V::add(V::load(o[1]), V::mul(dir.y, tt)),
                                V::add(V::load(o[2]), V::mul(dir.z, tt))};
        const Vec3s<V> p0 = load3<V>(p, 0), p1 = load3<V>(p, 1), p2 = load3<V>(p, 2);
        const Vec3s<V> e1{V::sub(p1.x, p0.x), V::sub(p1.y, p0.y), V::sub(p1.z, p0.z)};
        const Vec3s<V> e2{V::sub(p2.x, p0.x), V::sub(p2.y, p0.y), V::sub(p2.z, p0.z)};
        const vec3 up(0.0f, 0.0f, 1.0f), zero(0.0f);
        Vec3s<V> ng = unit_vector3<V>(transform3<V>(normal_matrix, unit_vector3<V>(cross3<V>(e1, e2), up)), up);
        // Interpolated normals: (n0 * b0 + n1 * b1) + n2 * b2.
        const Vec3s<V> n0 = load3<V>(nv, 0), n1 = load3<V>(nv, 1), n2 = load3<V>(nv, 2);
        const Vec3s<V> object_ns{V::add(V::add(V::mul(n0.x, w0), V::mul(n1.x, w1)), V::mul(n2.x, w2)),
                                 V::add(V::add(V::mul(n0.y, w0), V::mul(n1.y, w1)), V::mul(n2.y, w2)),
                                 V::add(V::add(V::mul(n0.z, w0), V::mul(n1.z, w1)), V::mul(n2.z, w2))};
        const Vec3s<V> world_ns = unit_vector3<V>(transform3<V>(normal_matrix, unit_vector3<V>(object_ns, zero)), zero);
        // world_ns != 0 (a zero vector comes only from the fallback), then turned to ng's side.
        const F z = V::splat(0.0f);
        const unsigned nonzero =
            ~V::bits(V::both(V::both(V::eq(world_ns.x, z), V::eq(world_ns.y, z)), V::eq(world_ns.z, z)));
        const unsigned inward = V::bits(V::lt(dot3<V>(world_ns, ng), z));
        const unsigned back_facing = V::bits(V::gt(dot3<V>(ng, dir), z));
        // Lane values for the scalar assembly below: position, ng, world_ns (each also negated: -x is exact).
        alignas(16) float out[5][3][n];
        const Vec3s<V> rows[5] = {position, ng, neg3<V>(ng), world_ns, neg3<V>(world_ns)};
        for (int r = 0; r < 5; ++r) {
            V::store(out[r][0], rows[r].x);
            V::store(out[r][1], rows[r].y);
            V::store(out[r][2], rows[r].z);
        }
        auto lane = [&out](int r, int k) { return vec3(out[r][0][k], out[r][1][k], out[r][2][k]); };
        for (int k = 0; k < lanes; ++k) {
            const std::size_t i = lane_of[k];
            const Hit& hit = hits[i];
            const Instance& inst = instances_[hit.instance];
            const MeshData& md = meshes_[inst.mesh]->data;
            SurfacePoint& s = result[i];
            s = SurfacePoint{};
            s.position = lane(0, k);
            // As surface_at: ns = ng, or the interpolated normal turned to ng's side; both turned to the ray.
            const bool interpolated = (smooth >> k) & (nonzero >> k) & 1u;
            const bool turned = (inward >> k) & 1u;
            s.back_facing = (back_facing >> k) & 1u;
            s.geometric_normal = lane(s.back_facing ? 2 : 1, k);
            s.shading_normal =
                interpolated ? lane(s.back_facing != turned ? 4 : 3, k) : lane(s.back_facing ? 2 : 1, k);
            const uvec3 tri = md.triangles[hit.triangle];
            const float b0 = 1.0f - hit.b1 - hit.b2;
            if (!md.uvs.empty()) s.uv = md.uvs[tri.x] * b0 + md.uvs[tri.y] * hit.b1 + md.uvs[tri.z] * hit.b2;
            if (!md.colors.empty()) {
                s.color = md.colors[tri.x] * b0 + md.colors[tri.y] * hit.b1 + md.colors[tri.z] * hit.b2;
                s.colored = true;
            }
            s.material = material_index_of(inst, hit.triangle);
            s.object_id = inst.object_id;
        }
    }
}

}  // namespace celbound
