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

    explicit GBuffer(int w = 0, int h = 0)
        : width(w), height(h), surface(pixels()), instance(pixels()), depth(pixels()), material(pixels()),
          triangle(pixels()), back_facing(pixels()) {}

    // Pixel p sees no surface.
    void set_background(std::size_t p) {
        instance[p] = kInvalidIndex;
        depth[p] = kInfinity;
        material[p] = kInvalidIndex;
        triangle[p] = 0;
        back_facing[p] = 0;
    }

    std::size_t pixels() const { return static_cast<std::size_t>(width) * static_cast<std::size_t>(height); }
    static constexpr std::size_t bytes_per_pixel = sizeof(SurfacePoint) + 4 * sizeof(std::uint32_t) + 1;
};

}  // namespace celbound
