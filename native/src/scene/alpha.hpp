// Transparency at a ray's hit: the alpha test every traversal that finds hits applies (the scalar walks of
// ray_queries.cpp, the packet kernels), so that alpha-clipped, hashed and blended surfaces let rays through.
//
// The test is a function of (instance, triangle, b1, b2) and the query alone, which every traversal computes
// bit for bit alike: so all of them still agree on every hit, whatever order they visit leaves in.
#pragma once

#include "celbound/geometry.hpp"
#include "celbound/material.hpp"
#include "celbound/scene.hpp"

#include <cstdint>

namespace celbound {

// Which rays ask: camera rays (primary rays, their anti-aliasing samples and blend layers), the other
// closest-hit rays (bounce and probe rays) or shadow rays (any hit).
enum class AlphaQuery { Camera, Closest, Shadow };

// The query of a closest-hit ray of kind `kind`.
inline AlphaQuery closest_query(RayKind kind) {
    return kind == RayKind::Camera ? AlphaQuery::Camera : AlphaQuery::Closest;
}

// A material's alpha at texture coordinate uv: material.alpha × the texture's alpha there, clamped to [0, 1]
// (the same value at a hit in traversal and at its surface point in shading).
float surface_alpha(const Material& material, const vec2& uv);

// Hashed mode's threshold at an object-space point of a mesh, in (0, 1]: a hash of the point's cell on a grid
// of 1/1024 of the mesh's largest box side. It stays on the object (a camera move or another thread count,
// tile size or packet setting gives the same one); a hit is a hole where alpha < threshold.
float hashed_alpha_threshold(const Mesh& mesh, const vec3& object_position);

// Whether material `material` lets a ray through at alpha `alpha` at `object_position` (Hashed's input):
//   Opaque never; Clip where alpha < threshold; Hashed where alpha < hashed_alpha_threshold; Blend, for
//   closest hits, only where alpha is 0 (a layer to composite elsewhere), for shadow rays where
//   alpha < threshold (Blend casts clipped shadows).
bool alpha_lets_through(const Material& material, float alpha, const Mesh& mesh, const vec3& object_position,
                        AlphaQuery query);

// The test at the hit (triangle, b1, b2) of an instance (b1, b2 as intersect_triangle reports them) of a ray
// whose object-space direction is `direction` (to_object_space's, bit for bit in every traversal): a culled
// face (Material::backface_culling) lets it through, then the alpha test. Callers skip it for instances
// without such materials (Scene::instance_has_alpha).
bool hit_lets_through(const Scene& scene, std::uint32_t instance, std::uint32_t triangle, float b1, float b2,
                      const vec3& direction, AlphaQuery query);

}  // namespace celbound
