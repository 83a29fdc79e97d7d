// Triangle meshes in object space, with the BVH over their triangles.
#pragma once

#include "celbound/bvh.hpp"
#include "celbound/geometry.hpp"

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace celbound {

struct MeshData {
    std::vector<vec3> positions;
    std::vector<uvec3> triangles;
    std::vector<vec3> normals;                  // per vertex; empty: flat shading
    std::vector<vec2> uvs;                      // per vertex; empty: no texture coordinates
    // Per vertex (the add-on's vertices are face corners, so this is Blender's per-corner colour): linear
    // RGB, clamped to [0, 1] by make_mesh; multiplies the base colour and the albedo. Empty: white.
    std::vector<vec3> colors;
    // Per vertex: the tangent (xyz, object space) and the bitangent's sign (w, ±1) of a tangent-space normal
    // map (Blender's MikkTSpace tangents), which bends the shading normal where a material has a
    // normal_texture. Empty: normal maps do nothing. Its triangles' normal cones are then any direction.
    std::vector<vec4> tangents;
    std::vector<std::uint32_t> material_slots;  // per triangle; empty: slot 0 everywhere
};

// Checks shapes, index ranges and finiteness; throws InvalidArgument naming the offending array.
void validate(const MeshData& data);

// A mesh ready for ray queries. Triangles of zero area are left out of the BVH and counted.
struct Mesh {
    MeshData data;
    Bvh bvh;
    // The vertices of the triangles the BVH holds, in the order of `bvh.primitives`, so that a leaf's
    // triangles are contiguous in memory: leaf_vertices[k] belongs to triangle bvh.primitives[k].
    std::vector<std::array<vec3, 3>> leaf_vertices;
    Bounds3 bounds;
    std::size_t degenerate_count = 0;
    bool built = false;
    float bvh_cone_weight = 0.0f;  // the BvhBuildOptions::cone_weight the BVH was built with
    std::uint64_t version = 0;     // counts builds, so that data derived from the BVH knows it is stale

    std::size_t memory_bytes() const;
};

Mesh make_mesh(MeshData data);

// The cone of one triangle's shading normals (face normal and its non-zero vertex normals), in object
// space, and their largest deviation from the face normal. A cone of 90° or more becomes "any direction":
// interpolation stays inside a cone only below 90°.
NormalCone triangle_normal_cone(const MeshData& data, std::uint32_t triangle, float& deviation);

// Builds the BVH if it is not built yet or was built with another cone weight; returns true when it did.
bool ensure_built(Mesh& mesh, float cone_weight = 0.0f);

// The geometric normal of a triangle (unit length, counter-clockwise front).
vec3 face_normal(const MeshData& data, std::uint32_t triangle);

}  // namespace celbound
