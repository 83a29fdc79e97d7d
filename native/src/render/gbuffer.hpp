// The G-buffer: what the primary ray of each pixel found, for shading and outlines to read.
#pragma once

#include "celbound/pixel_buffer.hpp"
#include "celbound/scene.hpp"

#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <vector>

namespace celbound {

static_assert(std::is_trivially_default_constructible_v<SurfacePoint>,
              "the G-buffer sizes its surface buffer without filling it (pixel_buffer.hpp)");

// Sized, not filled: the visibility stage writes every pixel's entries (set_background where nothing is hit).
struct GBuffer {
    int width = 0;
    int height = 0;
    PixelVector<SurfacePoint> surface;    // valid where instance != kInvalidIndex
    PixelVector<std::uint32_t> instance;  // kInvalidIndex where the ray hit nothing
    PixelVector<float> depth;             // view depth, +inf on background
    PixelVector<std::uint32_t> material;  // scene material id (kInvalidIndex on background)
    PixelVector<std::uint32_t> triangle;  // triangle of the instance's mesh (its leaf: the hierarchy's leaf_of_triangle)
    PixelVector<std::uint8_t> back_facing;
    // With pruning (read only then): the pixel's hierarchy leaf (PruneCache::locate; kInvalidIndex on
    // background) and, where it has one, whether the proofs' slack holds at its hit (surface_slack_holds).
    PixelVector<std::uint32_t> leaf;
    PixelVector<std::uint8_t> slack_holds;

    explicit GBuffer(int w = 0, int h = 0) { resize(w, h); }

    // Sized for w x h, keeping the buffers' memory where it suffices (a kept G-buffer: FrameCaches).
    void resize(int w, int h) {
        width = w;
        height = h;
        const std::size_t n = pixels();
        surface.resize(n);
        instance.resize(n);
        depth.resize(n);
        material.resize(n);
        triangle.resize(n);
        back_facing.resize(n);
        leaf.resize(n);
        slack_holds.resize(n);
    }

    std::size_t capacity_bytes() const {
        return surface.capacity() * sizeof(SurfacePoint) +
               (instance.capacity() + material.capacity() + triangle.capacity() + leaf.capacity()) * sizeof(std::uint32_t) +
               depth.capacity() * sizeof(float) + back_facing.capacity() + slack_holds.capacity();
    }

    // Pixel p sees no surface.
    void set_background(std::size_t p) {
        instance[p] = kInvalidIndex;
        depth[p] = kInfinity;
        material[p] = kInvalidIndex;
        triangle[p] = 0;
        back_facing[p] = 0;
    }

    std::size_t pixels() const { return static_cast<std::size_t>(width) * static_cast<std::size_t>(height); }
    static constexpr std::size_t bytes_per_pixel = sizeof(SurfacePoint) + 5 * sizeof(std::uint32_t) + 2;
};

}  // namespace celbound
