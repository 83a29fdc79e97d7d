// The G-buffer: what the primary ray of each pixel found, for shading and outlines to read.
#pragma once

#include "celbound/scene.hpp"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace celbound {

struct GBuffer {
    int width = 0;
    int height = 0;
    std::vector<SurfacePoint> surface;    // valid where instance != kInvalidIndex
    std::vector<std::uint32_t> instance;  // kInvalidIndex where the ray hit nothing
    std::vector<float> depth;             // view depth, +inf on background
    std::vector<std::uint32_t> material;  // scene material id (kInvalidIndex on background)
    std::vector<std::uint32_t> triangle;  // triangle of the instance's mesh (its leaf: the hierarchy's leaf_of_triangle)
    std::vector<std::uint8_t> back_facing;

    explicit GBuffer(int w = 0, int h = 0)
        : width(w), height(h), surface(pixels()), instance(pixels(), kInvalidIndex),
          depth(pixels(), kInfinity), material(pixels(), kInvalidIndex), triangle(pixels(), 0),
          back_facing(pixels(), 0) {}

    std::size_t pixels() const { return static_cast<std::size_t>(width) * static_cast<std::size_t>(height); }
    static constexpr std::size_t bytes_per_pixel = sizeof(SurfacePoint) + 4 * sizeof(std::uint32_t) + 1;
};

}  // namespace celbound
