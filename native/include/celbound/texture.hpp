// An RGBA float texture sampled bilinearly with repeat wrapping.
#pragma once

#include "celbound/geometry.hpp"

#include <cstddef>
#include <vector>

namespace celbound {

// Texels are stored top row first, as images are usually given; uv (0, 0) is the bottom-left corner,
// as in Blender.
struct Texture {
    int width = 0;
    int height = 0;
    std::vector<vec4> texels;
};

Texture make_texture(int width, int height, std::vector<vec4> texels);

vec4 sample_bilinear(const Texture& texture, vec2 uv);

}  // namespace celbound
