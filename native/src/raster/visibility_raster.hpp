// Primary visibility by software rasterization (RenderSettings::visibility = Raster): a tiled, binned
// rasterizer over the triangles of the instances that the frustum meets, writing per pixel centre the
// nearest triangle, and whether that answer is sure. The G-buffer is then made from the pixel's own primary
// ray and the watertight test of that one triangle (resolve), bit for bit the hit a traced ray gets; pixels
// that are not sure, or whose ray misses the rasterized triangle, trace the ray (Scene::closest_hit).
//
// Rules (the same bits for every thread count and tile size: each pixel's candidates are evaluated
// directly at its centre, in one global order):
//   fill:  a pixel centre is covered where all three edge functions are > 0, or == 0 on a top or left edge;
//   ties:  equal depth keys go to the lower instance, then the lower triangle;
//   sure:  covered by a triangle whose key interval (key +- slack) lies wholly before every other
//          candidate's, no edge passes within kEdgeSlack pixels of the centre, and the key is clear of the
//          near and far planes; an uncovered pixel is sure when no edge passes within kEdgeSlack of it.
// Internal to native/src.
#pragma once

#include "base/thread_pool.hpp"
#include "celbound/scene.hpp"
#include "raster/raster_setup.hpp"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace celbound::raster {

// A triangle the rasterizer set up: which one, and where the ray tracer keeps it.
struct RasterSource {
    std::uint32_t instance = 0;
    std::uint32_t triangle = 0;  // index into the mesh's triangles
    std::uint32_t leaf = 0;      // node index of its leaf in the mesh BVH
    std::uint32_t slot = 0;      // its index in mesh.leaf_vertices (and bvh.primitives)
};

// One tile's rasterized pixels (full-frame rectangle), row by row.
struct TileSamples {
    PixelRect rect;
    int stride = 0;                    // floats per row: the width rounded up to whole SIMD vectors
    std::vector<std::uint32_t> owner;  // RasterSource index, or kInvalidIndex (background)
    std::vector<std::uint8_t> sure;
    // Working state of the z-test.
    std::vector<float> key, lo, hi, other_lo;
};

class VisibilityRaster {
public:
    // Whether the camera's primary rays are those of one projective map that the rasterizer can invert:
    // perspective and orthographic cameras always; a matrix camera when clip w stays positive along the
    // rays of the region's corners and centre, near to far (a skew matrix or a near plane behind the eye
    // breaks that: its frames are traced instead).
    static bool supports(const CameraFrame& frame, const PixelRect& region);
    // The same for a scene: the rasterizer has no alpha test, so a scene with transparent materials
    // (material.hpp's AlphaMode) is traced instead.
    static bool supports(const Scene& scene, const CameraFrame& frame, const PixelRect& region);

    // Culls and sets up every triangle that may show in `region` (full-frame pixels) and bins the screen
    // triangles into the tiles of `tile_size` pixels that tile the region from its top-left corner.
    VisibilityRaster(const Scene& scene, const CameraFrame& frame, const PixelRect& region, int tile_size,
                     ThreadPool& pool);

    // Rasterizes one tile of the grid (full-frame rectangle).
    void rasterize_tile(const PixelRect& tile, TileSamples& out) const;

    // The hits of the w x h block at full-frame (bx, by), inside the tile of `samples`, whose primary rays are
    // rays[j * w + i]: each the hit Scene::closest_hit would give. Returns the pixels that traced their ray.
    std::uint64_t resolve(const TileSamples& samples, int bx, int by, int w, int h, const Ray* rays, Hit* hits) const;

    const RasterSource& source(std::uint32_t owner) const { return sources_[owner]; }
    std::size_t triangles() const { return sources_.size(); }  // triangles set up (after culling)
    std::size_t screen_triangles() const { return screen_count_; }
    double setup_seconds() const { return setup_seconds_; }

private:
    std::size_t bin_of(const PixelRect& tile) const;

    const Scene& scene_;
    PixelRect region_;
    int tile_size_ = 32;
    int tiles_x_ = 0, tiles_y_ = 0;
    float near_key_ = 0.0f, far_key_ = 0.0f;
    std::vector<RasterSource> sources_;
    std::size_t screen_count_ = 0;
    // Bin b holds bin_items_[bin_start_[b] .. bin_start_[b + 1]): copies of its screen triangles in setup
    // order, so that a tile reads its triangles from contiguous memory.
    std::vector<std::uint32_t> bin_start_;
    std::vector<ScreenTriangle> bin_items_;
    double setup_seconds_ = 0.0;
};

// The rasterized visibility of a whole region, for tests and tools: per pixel (row-major over the region),
// the instance and triangle (kInvalidIndex where none) and whether the answer is sure.
struct VisibilityImage {
    PixelRect rect;
    std::vector<std::uint32_t> instance, triangle;
    std::vector<std::uint8_t> sure;
};
VisibilityImage rasterize_region(const Scene& scene, const CameraFrame& frame, const PixelRect& region,
                                 int tile_size, ThreadPool& pool);

}  // namespace celbound::raster
