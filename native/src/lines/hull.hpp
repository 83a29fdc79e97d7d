// Inverted-hull outlines (the paper's second method): a shell around the triangles of each material that
// asks for one, pushed out along smoothed normals, seen only by primary rays and only from inside (its
// front faces culled), so that it shows as a band around silhouettes in the material's hull colour. Shadow
// and bounce rays never see it: it lives in a layer of its own, beside the scene.
#pragma once

#include "celbound/camera.hpp"
#include "celbound/scene.hpp"
#include "lines/outline.hpp"

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

namespace celbound {

// The shell of a world-space triangle mesh: every vertex pushed out along the angle-weighted normal of all
// triangles that share its position (vertices split for hard edges or seams move together, so the shell
// stays closed where the mesh is), by the width there over the cosine between that normal and its
// farthest adjacent face (so flat faces move out by the full width; at most 4× for sharp corners). `width`
// gives the width at a position for a triangle's material; a vertex takes the largest of its triangles'.
// The shell's material slots are `materials` (one per triangle).
MeshData hull_shell(const std::vector<vec3>& positions, const std::vector<uvec3>& triangles,
                    const std::vector<std::uint32_t>& materials,
                    const std::function<float(const vec3&, std::uint32_t)>& width);

class HullLayer {
public:
    // The shells of every instance's triangles whose material has a hull, for one frame (widths on screen
    // depend on the camera).
    HullLayer(const Scene& scene, const CameraFrame& frame, const OutlineSettings& outline, int image_height);

    bool empty() const { return shells_->instances().empty(); }
    std::size_t triangle_count() const { return shells_->instanced_triangle_count(); }

    // The material of the hull that a primary ray meets from inside before its surface hit `surface` (or
    // within its range where it hit nothing), or kInvalidIndex.
    std::uint32_t hull_before(const Ray& ray, const Hit& surface) const;

    // The top level over the shells' boxes (for tile culling).
    const Bvh& top_level() const { return shells_->top_level(); }

private:
    std::unique_ptr<Scene> shells_;  // world-space shells, identity instances
};

}  // namespace celbound
