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

// How lines look on a material: drawn or not, their width in pixels and their colour.
struct LineStyle {
    bool enabled = true;
    float width = 1.0f;
    vec3 color{0.0f};
};

// The per-pixel inputs edges are found from (row-major, top row first). Background pixels have
// object == -1. `styles` is indexed by material id, its last entry serving every id beyond (the default
// material); empty: every line is drawn in the settings' width and colour.
struct EdgeInputs {
    int width = 0;
    int height = 0;
    std::span<const float> depth;
    std::span<const vec3> normal;
    std::span<const std::int32_t> object;
    std::span<const std::uint32_t> material;
    std::span<const LineStyle> styles;
    // Optional: pixels with the same non-zero id are known to share object and material and to have
    // normals closer than the edge angle (they lie in one pruned node); between them only depth is tested.
    std::span<const std::uint64_t> smooth_region;
};

// The line width in pixels the settings give at an image height.
float outline_width_pixels(const OutlineSettings& settings, int image_height);

// Marks pixel rows [row_begin, row_end): 1 where an edge lies between the pixel and a neighbour, the
// pixel is the nearer of the two and its material draws lines, else 0. `marks` covers the whole image.
// Returns how many neighbour tests the smooth regions reduced to the depth test.
std::uint64_t mark_edges(const EdgeInputs& inputs, const OutlineSettings& settings, int row_begin, int row_end,
                         std::span<std::uint8_t> marks);

// Widens each mark to a disk of its material's line width (`line_width` without styles) for rows
// [row_begin, row_end): `outline` gets 1 or 0 and `line_material` the material whose line covers the pixel
// (the first mark in scan order of the neighbourhood; kInvalidIndex where none does).
void widen_edges(std::span<const std::uint8_t> marks, const EdgeInputs& inputs, float line_width, int row_begin,
                 int row_end, std::span<float> outline, std::span<std::uint32_t> line_material);

// The style of a material's lines under `inputs.styles` (nullptr: none given).
inline const LineStyle* style_of(const EdgeInputs& inputs, std::uint32_t material) {
    if (inputs.styles.empty()) return nullptr;
    return &inputs.styles[std::min<std::size_t>(material, inputs.styles.size() - 1)];
}

}  // namespace celbound
