// Outlines found in the G-buffer: silhouettes, depth and normal discontinuities, object and material edges.
#pragma once

#include "celbound/geometry.hpp"
#include "celbound/settings.hpp"

#include <cstdint>
#include <span>
#include <vector>

namespace celbound {

// How lines look on a material: drawn or not, their width in pixels and their colour.
struct LineStyle {
    bool enabled = true;
    float width = 1.0f;
    vec3 color{0.0f};
};

// The per-pixel inputs edges are found from (row-major, top row first). Background pixels have
// object == -1. `styles` is indexed by each pixel's `style` entry (by its material id where `style` is
// empty), its last entry serving every index beyond (the default material); empty: every line is drawn in
// the settings' width and colour.
struct EdgeInputs {
    int width = 0;
    int height = 0;
    std::span<const float> depth;
    std::span<const vec3> normal;
    std::span<const std::int32_t> object;
    std::span<const std::uint32_t> material;
    std::span<const LineStyle> styles;
    std::span<const std::uint32_t> style;
    // Optional: pixels with the same non-zero id are known to share object and material and to have
    // normals closer than the edge angle (they lie in one pruned node); between them only depth is tested.
    std::span<const std::uint64_t> smooth_region;
    // Over a plane, the depth is affine in the pixel position (an orthographic projection); else its inverse
    // is (a perspective one). A depth step that continues its surface's slope is no edge.
    bool affine_depth = false;
};

// A line width (in the settings' unit) in pixels at an image height.
float line_width_pixels(const OutlineSettings& settings, float width, int image_height);

// The settings' own line width in pixels at an image height.
inline float outline_width_pixels(const OutlineSettings& settings, int image_height) {
    return line_width_pixels(settings, settings.width, image_height);
}

// What the depth falloff multiplies the width of a line at view depth `depth` by.
float falloff_scale(const OutlineSettings& settings, float depth);

// Marks pixel rows [row_begin, row_end): 1 where an edge lies between the pixel and a neighbour, the
// pixel is the nearer of the two and its material draws lines, else 0. `marks` covers the whole image.
// Returns how many neighbour tests (one per pair of neighbours, and one more per pair across
// row_begin) the smooth regions reduced to the depth test.
std::uint64_t mark_edges(const EdgeInputs& inputs, const OutlineSettings& settings, int row_begin, int row_end,
                         std::span<std::uint8_t> marks);

// Widens each mark to a disk of its style's line width (`line_width` without styles), scaled by the depth
// falloff at the mark, for rows [row_begin, row_end): `outline` gets 1 or 0 (with `coverage`, the fraction
// of the pixel the nearest disk's soft edge covers) and `line_style` the style index of the line that covers
// the pixel most (the first such mark in scan order of the neighbourhood; kInvalidIndex where none does).
void widen_edges(std::span<const std::uint8_t> marks, const EdgeInputs& inputs, const OutlineSettings& settings,
                 float line_width, int row_begin, int row_end, std::span<float> outline,
                 std::span<std::uint32_t> line_style, bool coverage = false);

// A pixel's style index.
inline std::uint32_t style_index(const EdgeInputs& inputs, std::size_t pixel) {
    return inputs.style.empty() ? inputs.material[pixel] : inputs.style[pixel];
}

// The line style of a style index under `inputs.styles` (nullptr: none given).
inline const LineStyle* style_of(const EdgeInputs& inputs, std::uint32_t index) {
    if (inputs.styles.empty()) return nullptr;
    return &inputs.styles[std::min<std::size_t>(index, inputs.styles.size() - 1)];
}

}  // namespace celbound
