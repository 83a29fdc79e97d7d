// The scene's single-ray queries over its two BVH levels: closest hit (with optional culling) and any hit.
// The packet kernels (packet.hpp) answer the same queries for many rays at once, bit for bit.
#include "celbound/scene.hpp"

#include "accel/wide_traversal.hpp"
#include "celbound/hit_order.hpp"
#include "geometry/triangle.hpp"
#include "scene/alpha.hpp"

#include <algorithm>

namespace celbound {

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
    const bool alpha = scene.instance_has_alpha(instance_index);
    bool found = false;
    traverse_wide(mesh.bvh, ray.origin, safe_reciprocal(ray.direction), world_ray.t_min, world_ray.t_max, kInfinity,
                  [&](std::uint32_t, const BvhNode& node, float) {
                      for (std::uint32_t k = node.first; k < node.first + node.count; ++k) {
                          const auto& v = mesh.leaf_vertices[k];
                          TriangleHit th;
                          if (intersect_triangle(wray, v[0], v[1], v[2], world_ray.t_min, world_ray.t_max, th)) {
                              if (alpha && hit_lets_through(scene, instance_index, mesh.bvh.primitives[k], th.b1,
                                                            th.b2, ray.direction, AlphaQuery::Shadow))
                                  continue;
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
// ray are skipped. With `after`, only hits that it outranks count (the layers behind a hit). Transparent
// surfaces let the ray through where scene/alpha.hpp says so.
template <bool CullFront>
void closest_in_instance(const Scene& scene, std::uint32_t instance_index, const Ray& world_ray, float top_entry,
                         AlphaQuery query, HitRank& best, Hit& hit, const HitRank* after = nullptr) {
    const Instance& inst = scene.instances()[instance_index];
    const Mesh& mesh = *scene.meshes()[inst.mesh];
    const ObjectRay ray = to_object_space(inst, world_ray.origin, world_ray.direction);
    const WatertightRay wray = make_watertight_ray(ray.origin, ray.direction);
    const bool alpha = scene.instance_has_alpha(instance_index);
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
                          if (after && !outranks(*after, rank)) continue;
                          if (alpha && hit_lets_through(scene, instance_index, rank.triangle, th.b1, th.b2,
                                                        ray.direction, query))
                              continue;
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

bool Scene::closest_hit(const Ray& ray, Hit& hit, Culling culling, RayKind kind) const {
    hit = Hit{};
    HitRank best;
    traverse_wide(top_level_, ray.origin, safe_reciprocal(ray.direction), ray.t_min, ray.t_max, best.bound,
                  [&](std::uint32_t, const BvhNode& node, float entry) {
                      for (std::uint32_t k = node.first; k < node.first + node.count; ++k) {
                          const std::uint32_t instance = top_level_.primitives[k];
                          if (!instances_[instance].options.seen_by(kind)) continue;
                          if (culling == Culling::FrontFaces)
                              closest_in_instance<true>(*this, instance, ray, entry, closest_query(kind), best, hit);
                          else
                              closest_in_instance<false>(*this, instance, ray, entry, closest_query(kind), best, hit);
                      }
                      return false;
                  });
    return hit.found();
}

bool Scene::closest_hit_after(const Ray& ray, HitRank& after, Hit& hit, RayKind kind) const {
    hit = Hit{};
    HitRank best;
    traverse_wide(top_level_, ray.origin, safe_reciprocal(ray.direction), ray.t_min, ray.t_max, best.bound,
                  [&](std::uint32_t, const BvhNode& node, float entry) {
                      for (std::uint32_t k = node.first; k < node.first + node.count; ++k) {
                          const std::uint32_t instance = top_level_.primitives[k];
                          if (!instances_[instance].options.seen_by(kind)) continue;
                          closest_in_instance<false>(*this, instance, ray, entry, closest_query(kind), best, hit, &after);
                      }
                      return false;
                  });
    if (hit.found()) after = best;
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

}  // namespace celbound
