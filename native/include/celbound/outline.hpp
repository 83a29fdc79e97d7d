// Outlines found in the G-buffer: silhouettes, depth and normal discontinuities, object and material edges.
#pragma once

#include "celbound/geometry.hpp"

#include <cstdint>
#include <span>
#include <vector>

namespace celbound {

struct OutlineSettings {
    bool enabled = true;
    float width = 1.0f;            // diameter in pixels, or a fraction of the image height when relative
    bool width_relative = false;
    vec3 color{0.0f};
    bool depth = true;
    float depth_threshold = 0.05f;  // relative depth difference
    bool normal = true;
    float normal_angle = 1.0471976f;  // radians (60°)
    bool object = true;
    bool material = true;
};

// The per-pixel inputs edges are found from (row-major, top row first). Background pixels have
// object == -1.
struct EdgeInputs {
    int width = 0;
    int height = 0;
    std::span<const float> depth;
    std::span<const vec3> normal;
    std::span<const std::int32_t> object;
    std::span<const std::uint32_t> material;
};

// The line width in pixels the settings give at an image height.
float outline_width_pixels(const OutlineSettings& settings, int image_height);

// Marks pixel rows [row_begin, row_end): 1 where an edge lies between the pixel and a neighbour and the
// pixel is the nearer of the two, else 0. `marks` covers the whole image.
void mark_edges(const EdgeInputs& inputs, const OutlineSettings& settings, int row_begin, int row_end,
                std::span<std::uint8_t> marks);

// Widens marks to disks of the outline width for rows [row_begin, row_end) of `outline` (1 or 0).
void widen_edges(std::span<const std::uint8_t> marks, int width, int height, float line_width, int row_begin,
                 int row_end, std::span<float> outline);

}  // namespace celbound
