// A scene: meshes, their instances in the world, materials, lights, world and camera; and ray queries
// against all of it through a two-level BVH (a top level over instances, one BVH per mesh).
#pragma once

#include "celbound/bvh.hpp"
#include "celbound/camera.hpp"
#include "celbound/hit_order.hpp"
#include "celbound/light.hpp"
#include "celbound/material.hpp"
#include "celbound/mesh.hpp"

#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <span>
#include <vector>

namespace celbound {

// Camera rays (primary, anti-aliasing and blend-layer rays) skip instances hidden from the camera
// (ObjectOptions::camera_visible); every other ray sees them.
enum class RayKind { Secondary, Camera };

// What an object adds to its instance: whether it blocks shadow rays and how its lines look (a material's
// own line width or colour wins over these; these win over the render settings').
struct ObjectOptions {
    bool casts_shadows = true;
    // false: hidden from the camera (Blender's Visible To › Camera off): camera rays (RayKind::Camera) pass
    // through it; it still casts shadows (as casts_shadows says) and bounces light.
    bool camera_visible = true;
    // Whether rays of `kind` meet the instance (the closest-hit queries' one rule).
    bool seen_by(RayKind kind) const { return camera_visible || kind != RayKind::Camera; }
    // A holdout (Blender's holdout collections and objects): where it is the visible surface the image is
    // (0, 0, 0, 0) and the band pass -1; the object and normal passes keep it. It still occludes what lies
    // behind it and casts shadows.
    bool holdout = false;
    bool outline = true;          // false: no lines on this object
    float outline_width = 0.0f;   // > 0: its line width (in the settings' unit)
    bool has_outline_color = false;
    vec3 outline_color{0.0f};
};

struct Instance {
    std::uint32_t mesh = 0;
    mat4 object_to_world{1.0f};
    mat4 world_to_object{1.0f};
    mat3 normal_to_world{1.0f};  // inverse transpose of the linear part
    // How much a traced ray's float rounding grows through the instance (3 for any rotation and scale;
    // at most 1000: scene.cpp, place).
    double ray_amplification = 3.0;
    std::int32_t object_id = 0;
    std::vector<std::uint32_t> material_map;  // mesh slot -> scene material; empty: slot is the material
    ObjectOptions options;
};

struct World {
    vec3 color{0.05f};
    float strength = 1.0f;
    bool transparent = false;
};

// A closest hit: which instance and triangle, where along the ray, and the BVH leaf that held it.
struct Hit {
    float t = kInfinity;
    std::uint32_t instance = kInvalidIndex;
    std::uint32_t triangle = 0;
    std::uint32_t leaf = 0;  // node index in the instance's mesh BVH
    float b1 = 0.0f, b2 = 0.0f;
    bool found() const { return instance != kInvalidIndex; }
};

// A world-space ray in an instance's object space. The direction is not renormalised, so t means the same
// distance in both spaces. Every traversal transforms rays with this one function (bit-identical hits).
struct ObjectRay {
    vec3 origin{0.0f};
    vec3 direction{0.0f};
};
ObjectRay to_object_space(const Instance& instance, const vec3& origin, const vec3& direction);

// The surface a hit lands on, in world space, with normals turned to face the incoming ray. Trivially
// default-constructible, as glm's vectors are (the G-buffer holds one per pixel and sizes its buffer
// without filling it): `SurfacePoint s{}` for zeros.
struct SurfacePoint {
    vec3 position;
    bool back_facing;  // the ray met the triangle's back: the normals were turned to face it
    vec3 geometric_normal;
    vec3 shading_normal;
    vec2 uv;
    std::uint32_t material;
    std::int32_t object_id;
    vec3 color;    // the interpolated vertex colour where `colored` (else unset: white)
    bool colored;  // the mesh has vertex colours
};

// Statistics of the hierarchy build that a render performs (lazily, only what changed).
struct BuildStats {
    double seconds = 0.0;
    std::size_t meshes_built = 0;
};

// A Blender Irradiance Volume: a box where the indirect-light cache places a grid of probes, and how many
// along each axis.
struct IrradianceVolume {
    Bounds3 box;
    glm::ivec3 resolution{4};
};

// Which triangles a closest-hit query skips: none, or those whose front faces the ray (in object space;
// an instance whose transform mirrors keeps its object-space winding).
enum class Culling { None, FrontFaces };

// The material of a slot that maps to nothing.
const Material& default_material();

class Scene {
public:
    Scene();
    ~Scene();
    Scene(const Scene&) = delete;
    Scene& operator=(const Scene&) = delete;

    std::uint32_t add_mesh(MeshData data);
    std::uint32_t add_instance(std::uint32_t mesh, const mat4& object_to_world, std::int32_t object_id,
                               std::vector<std::uint32_t> material_map, const ObjectOptions& options = {});
    // Moves an instance: the next prepare() rebuilds the top level (every mesh BVH stays) and
    // content_version() changes, so lighting caches keyed on the content start again; the scene then
    // renders exactly as one built with the instance there. Refuses a bad index or transform, unchanged.
    void set_instance_transform(std::uint32_t instance, const mat4& object_to_world);
    // Gives an instance another mesh (an edited object's new geometry, added with add_mesh), as
    // set_instance_transform does: the top level is rebuilt, every other mesh BVH stays. The old mesh
    // stays in the scene (its triangles still count in triangle_count) until the scene is built again.
    void set_instance_mesh(std::uint32_t instance, std::uint32_t mesh);
    std::uint32_t add_material(Material material);
    std::uint32_t add_light(Light light);
    // Removes every light (the next add_light is index 0 again); meshes, instances and their BVHs stay.
    void clear_lights();
    void set_world(const World& world);
    void set_camera(const Camera& camera);
    std::uint32_t add_irradiance_volume(const IrradianceVolume& volume);

    const std::vector<std::shared_ptr<Mesh>>& meshes() const { return meshes_; }
    const std::vector<Instance>& instances() const { return instances_; }
    const std::vector<Material>& materials() const { return materials_; }
    // A scene material by id; the default material for ids past the end (slots that map to nothing).
    const Material& material(std::uint32_t id) const {
        return id < materials_.size() ? materials_[id] : default_material();
    }
    const std::vector<Light>& lights() const { return lights_; }
    const World& world() const { return world_; }
    const Camera& camera() const { return camera_; }
    const std::vector<IrradianceVolume>& irradiance_volumes() const { return volumes_; }

    std::size_t triangle_count() const;            // over meshes, each counted once
    std::size_t instanced_triangle_count() const;  // over instances
    std::size_t degenerate_triangle_count() const;
    std::size_t bvh_node_count() const;
    std::size_t memory_bytes() const;

    // Builds what is missing (mesh BVHs, the top level). Safe to call from several threads at once, but
    // not while another thread traces the scene with BVHs of another cone weight (they are rebuilt in
    // place): renders take a HierarchyHold instead. `cone_weight` > 0 asks for mesh BVHs whose splits also
    // narrow normal cones.
    BuildStats prepare(float cone_weight = 0.0f);

    // A render's hold on the scene's hierarchies for its whole run: prepare(cone_weight) once no render of
    // another cone weight holds them, and until it is released no render of another weight rebuilds them.
    // Renders of one weight run together; one of another waits for them.
    class HierarchyHold {
    public:
        HierarchyHold(Scene& scene, float cone_weight);
        ~HierarchyHold();
        HierarchyHold(const HierarchyHold&) = delete;
        HierarchyHold& operator=(const HierarchyHold&) = delete;
        const BuildStats& stats() const { return stats_; }

    private:
        Scene& scene_;
        BuildStats stats_;
    };

    // Changes whenever anything but the camera changes, so that cached lighting results can tell.
    std::uint64_t content_version() const { return content_version_; }

    // Ray queries; valid only after prepare(). `closest_hit` fills `hit` and returns hit.found(); the hit
    // is the best-ranked one by the order-independent rule of hit_order.hpp (packet.hpp gives the same).
    bool closest_hit(const Ray& ray, Hit& hit, Culling culling = Culling::None, RayKind kind = RayKind::Secondary) const;
    // The top level over instances' world boxes (valid after prepare()).
    const Bvh& top_level() const { return top_level_; }
    bool any_hit(const Ray& ray) const;
    // The layers along a primary ray, front to back: the best-ranked hit that `after` outranks (hit_order.hpp),
    // with `after` set to its rank. Start from kBeforeEveryHit for closest_hit's hit. Transparent surfaces
    // are tested as closest_hit tests them (scene/alpha.hpp).
    bool closest_hit_after(const Ray& ray, HitRank& after, Hit& hit, RayKind kind = RayKind::Secondary) const;
    static constexpr HitRank kBeforeEveryHit{-kInfinity, -kInfinity, 0, 0};
    // Whether some material of the instance is transparent (valid after prepare()): the traversals run the
    // alpha test (scene/alpha.hpp) only in those, so opaque geometry never samples a texture there.
    bool instance_has_alpha(std::uint32_t instance) const {
        return instance < instance_alpha_.size() && instance_alpha_[instance] != 0;
    }
    // Whether some scene material is transparent.
    bool has_transparent_materials() const;
    SurfacePoint surface_at(const Ray& ray, const Hit& hit) const;
    // surface_at for many hits at once, several per SIMD instruction, bit for bit: out[i] =
    // surface_at(rays[i], hits[i]) where hits[i].found(); out[i] is left as it is elsewhere.
    void surfaces_at(std::span<const Ray> rays, std::span<const Hit> hits, std::span<SurfacePoint> out) const;

    std::uint32_t material_index_of(const Instance& instance, std::uint32_t triangle) const;

private:
    // The normal map's bend of a surface point's shading normal (surface_points.cpp), its uv and material set.
    void apply_normal_map(const Hit& hit, SurfacePoint& s) const;
    void update_instance_alpha();

    std::vector<std::shared_ptr<Mesh>> meshes_;  // shared: instances and later frames reuse them
    std::vector<Instance> instances_;
    std::vector<Material> materials_;
    std::vector<Light> lights_;
    World world_;
    Camera camera_;
    std::vector<IrradianceVolume> volumes_;

    Bvh top_level_;  // over instances' world boxes
    bool top_level_built_ = false;
    std::vector<std::uint8_t> instance_alpha_;  // per instance: instance_has_alpha
    std::mutex build_mutex_;
    // HierarchyHold's count of holders and their cone weight, under hold_mutex_.
    std::mutex hold_mutex_;
    std::condition_variable hold_released_;
    int holders_ = 0;
    float held_cone_weight_ = 0.0f;
    std::uint64_t content_version_ = 0;
};

}  // namespace celbound
