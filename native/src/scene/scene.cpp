#include "celbound/scene.hpp"

#include "celbound/errors.hpp"
#include "celbound/hit_order.hpp"
#include "geometry/triangle.hpp"
#include "scene/alpha.hpp"

#include "accel/wide_traversal.hpp"
#include "base/simd_lanes.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

namespace celbound {

const Material& default_material() {
    static const Material material{};
    return material;
}

Scene::Scene() = default;
Scene::~Scene() = default;

std::uint32_t Scene::add_mesh(MeshData data) {
    auto mesh = std::make_shared<Mesh>(make_mesh(std::move(data)));  // a refused mesh changes nothing
    meshes_.push_back(std::move(mesh));
    ++content_version_;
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

// How much a traced ray's float rounding grows on its way through an instance with linear part `l` and back.
// The ray's object-space coordinate i is a float dot product of row i of the inverse with the world origin or
// direction, so it carries a rounding of |row i| times their world size, and a displacement along that
// coordinate moves the world point by column i of `l`. Summed over the axes: 3 for every rotation and scale,
// whatever the scales (Blender's location, rotation and scale: each row's 1/s meets its column's s), but
// about the condition number for a shear of a scale near zero (a rotated child of a parent squashed along
// one axis), whose rows all carry the 1/s.
double ray_rounding_amplification(const glm::dmat3& l, const glm::dmat3& inverse) {
    double sum = 0.0;
    for (int i = 0; i < 3; ++i)
        sum += glm::length(glm::dvec3(inverse[0][i], inverse[1][i], inverse[2][i])) * glm::length(l[i]);
    return sum;
}

// Above this, a traced ray's world rounding (some 6e-8 of the coordinates' size) grows to about 6e-5 of it
// in an instance and more: rays would meet or miss its surfaces by more than the rasterizer's world-space
// triangles do (a fuzzer's shear of condition number 5e7 made traced rays "hit" nothing but rounding noise).
constexpr double kMaxRayRoundingAmplification = 1000.0;

// Sets an instance's three matrices from its object-to-world transform, refusing what cannot be inverted
// in float (the transform's validation for add_instance and set_instance_transform alike).
void place(Instance& inst, const mat4& object_to_world) {
    for (int c = 0; c < 4; ++c)
        if (!all_finite(vec3(object_to_world[c])) || !std::isfinite(object_to_world[c].w))
            throw InvalidArgument("transform: contains NaN or infinite values");
    // Points go to the world by the upper 3 × 4 (as Blender's renderers take an object's matrix), rays to
    // the object by the inverse of the whole: they are one map only where the last row is (0, 0, 0, 1).
    if (object_to_world[0].w != 0.0f || object_to_world[1].w != 0.0f || object_to_world[2].w != 0.0f ||
        object_to_world[3].w != 1.0f)
        throw InvalidArgument("transform: the last row must be (0, 0, 0, 1) (an affine map; projective ones are not taken)");
    const mat3 linear(object_to_world);
    const glm::dmat3 exact(linear);  // the float matrix in double
    const float det = glm::determinant(linear);
    if (!(std::abs(det) > 0.0f) || !std::isfinite(det))
        throw InvalidArgument(glm::determinant(exact) == 0.0
                                  ? "transform: the matrix is singular (zero scale)"
                                  : "transform: the matrix's scale is beyond float's range (its determinant "
                                    "under- or overflows float)");
    // In double: the inverse of a nearly singular float matrix can overflow float.
    const glm::dmat3 inverse = glm::inverse(exact);
    const double amplification = ray_rounding_amplification(exact, inverse);
    if (!(amplification <= kMaxRayRoundingAmplification)) {
        char grown[64];  // printf's %g: NaN and infinity too (an inverse that overflows double gives them)
        std::snprintf(grown, sizeof grown, "%.3g, more than %.0f", amplification, kMaxRayRoundingAmplification);
        throw InvalidArgument(std::string("transform: the matrix is nearly singular for rays in object space (a "
                                          "shear of a scale near zero grows their float rounding by ") +
                              grown + "); put its triangles in in world space");
    }
    inst.object_to_world = object_to_world;
    inst.world_to_object = glm::inverse(object_to_world);
    inst.ray_amplification = amplification;
    const glm::dmat3 normal_matrix = glm::transpose(inverse);
    double largest = 0.0;
    for (int c = 0; c < 3; ++c) largest = std::max({largest, std::abs(normal_matrix[c].x), std::abs(normal_matrix[c].y),
                                                    std::abs(normal_matrix[c].z)});
    bool finite_inverse = std::isfinite(largest) && largest > 0.0;
    for (int c = 0; c < 4; ++c)
        finite_inverse = finite_inverse && all_finite(vec3(inst.world_to_object[c])) && std::isfinite(inst.world_to_object[c].w);
    if (!finite_inverse)
        throw InvalidArgument("transform: the matrix's scale is beyond float's range (its inverse under- or "
                              "overflows float)");
    // Normals are renormalised after the transform: scaling the matrix to entries <= 1 changes no
    // direction and keeps the products finite.
    inst.normal_to_world = mat3(normal_matrix * (1.0 / largest));
}

// Refuses a placement whose world box (of the mesh's vertices) overflows float, which no render could trace
// (prepare() would refuse it at every render, with the scene left unrenderable until the instance moves).
void check_world_box(const Instance& inst, const Mesh& mesh) {
    if (mesh.data.positions.empty()) return;
    const Bounds3 box = transform_bounds(inst.object_to_world, mesh.bounds);
    if (!all_finite(box.lo) || !all_finite(box.hi))
        throw InvalidArgument("transform: the mesh, placed so, reaches beyond the range of float coordinates");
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
    check_world_box(inst, *meshes_[mesh]);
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
    check_world_box(moved, *meshes_[moved.mesh]);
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
    check_world_box(instances_[instance], *meshes_[mesh]);
    instances_[instance].mesh = mesh;
    top_level_built_ = false;
    ++content_version_;
}

std::uint32_t Scene::add_material(Material material) {
    if (!finite_non_negative(material.base_color))
        throw InvalidArgument("base_color: must be finite and non-negative");
    if (!finite_non_negative(material.shade_color))
        throw InvalidArgument("shade_color: must be finite and non-negative");
    if (material.bands < 0 || material.bands > kMaxBands)
        throw InvalidArgument("bands: must be 0 (use the render setting) or lie in [1, " + std::to_string(kMaxBands) +
                              "]");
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
    if (!in_range(material.normal_strength, 0.0f, 1e30f))
        throw InvalidArgument("normal_strength: must be finite and non-negative");
    if (!in_range(material.hull_width, 0.0f, 1e30f)) throw InvalidArgument("hull_width: must be finite and non-negative");
    if (!finite_non_negative(material.hull_color)) throw InvalidArgument("hull_color: must be finite and non-negative");
    if (!in_range(material.alpha, 0.0f, 1.0f)) throw InvalidArgument("alpha: must lie in [0, 1]");
    if (!in_range(material.alpha_threshold, 0.0f, 1.0f)) throw InvalidArgument("alpha_threshold: must lie in [0, 1]");
    if (material.band_colors.size() == 1) throw InvalidArgument("band_colors: give none or at least two colours");
    for (const vec3& c : material.band_colors)
        if (!finite_non_negative(c)) throw InvalidArgument("band_colors: must be finite and non-negative");
    const TextureMapping& mapping = material.texture_mapping;
    if (!all_finite(mapping.u_axis) || !all_finite(mapping.v_axis) || !all_finite(mapping.offset))
        throw InvalidArgument("texture_transform: must be finite");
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

void Scene::clear_lights() {
    lights_.clear();
    ++content_version_;
}

void Scene::set_world(const World& world) {
    if (!finite_non_negative(world.color)) throw InvalidArgument("world color: must be finite and non-negative");
    if (!std::isfinite(world.strength) || world.strength < 0.0f)
        throw InvalidArgument("world strength: must be finite and non-negative");
    if (!std::isfinite(luminance(world.color) * world.strength))
        throw InvalidArgument("world: strength times the colour's luminance must be finite (within float's range)");
    world_ = world;
    ++content_version_;
}

void Scene::set_camera(const Camera& camera) { camera_ = validated(camera); }

std::uint32_t Scene::add_irradiance_volume(const IrradianceVolume& volume) {
    const Bounds3& b = volume.box;
    // Its size too: a box from -2e38 to 2e38 is finite, but hi - lo overflows and the grid's cells are
    // infinite (the render crashed).
    if (!all_finite(b.lo) || !all_finite(b.hi) || !all_finite(b.hi - b.lo) ||
        !(b.lo.x < b.hi.x && b.lo.y < b.hi.y && b.lo.z < b.hi.z))
        throw InvalidArgument("irradiance volume: the box must be finite (its size too) with lo < hi on every axis");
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
    // Each texture once: materials share them (shared_ptr), and a material may hold three.
    std::vector<const Texture*> counted;
    for (const Material& mat : materials_)
        for (const Texture* t : {mat.texture.get(), mat.emission_texture.get(), mat.normal_texture.get()})
            if (t && std::find(counted.begin(), counted.end(), t) == counted.end()) {
                counted.push_back(t);
                n += t->texels.capacity() * sizeof(vec4);
            }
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
    update_instance_alpha();
    stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return stats;
}

Scene::HierarchyHold::HierarchyHold(Scene& scene, float cone_weight) : scene_(scene) {
    {
        std::unique_lock lock(scene_.hold_mutex_);
        scene_.hold_released_.wait(lock, [&] { return scene_.holders_ == 0 || scene_.held_cone_weight_ == cone_weight; });
        scene_.held_cone_weight_ = cone_weight;
        ++scene_.holders_;
    }
    try {
        stats_ = scene_.prepare(cone_weight);
    } catch (...) {
        std::lock_guard lock(scene_.hold_mutex_);
        --scene_.holders_;
        scene_.hold_released_.notify_all();
        throw;
    }
}

Scene::HierarchyHold::~HierarchyHold() {
    std::lock_guard lock(scene_.hold_mutex_);
    --scene_.holders_;
    scene_.hold_released_.notify_all();
}

std::uint32_t Scene::material_index_of(const Instance& instance, std::uint32_t triangle) const {
    const MeshData& d = meshes_[instance.mesh]->data;
    const std::uint32_t slot = d.material_slots.empty() ? 0u : d.material_slots[triangle];
    if (instance.material_map.empty()) return slot;
    return slot < instance.material_map.size() ? instance.material_map[slot] : kInvalidIndex;
}

bool Scene::has_transparent_materials() const {
    return std::any_of(materials_.begin(), materials_.end(), [](const Material& m) { return m.lets_rays_through(); });
}

void Scene::update_instance_alpha() {
    // Conservative: an instance without a material map may use any scene material.
    const bool any = has_transparent_materials();
    std::vector<std::uint8_t> flags(instances_.size(), 0);
    for (std::size_t i = 0; i < instances_.size(); ++i) {
        const auto& map = instances_[i].material_map;
        flags[i] = map.empty() ? any : std::any_of(map.begin(), map.end(), [this](std::uint32_t m) {
            return material(m).lets_rays_through();
        });
    }
    if (flags != instance_alpha_) instance_alpha_ = std::move(flags);  // untouched while other renders read it
}

}  // namespace celbound
