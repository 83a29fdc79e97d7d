// An RGBA float texture, sampled bilinearly or by the nearest texel, repeated, extended or clipped at its
// border (Blender's Image Texture node: Linear / Closest; Repeat / Extend / Clip).
#pragma once

#include "celbound/geometry.hpp"

#include <cstddef>
#include <vector>

namespace celbound {

// Texels are stored top row first, as images are usually given; uv (0, 0) is the bottom-left corner,
// as in Blender.
enum class TextureInterpolation { Linear, Closest };
enum class TextureExtension { Repeat, Extend, Clip };

struct Texture {
    int width = 0;
    int height = 0;
    std::vector<vec4> texels;
    TextureInterpolation interpolation = TextureInterpolation::Linear;
    TextureExtension extension = TextureExtension::Repeat;
};

Texture make_texture(int width, int height, std::vector<vec4> texels);

// Where a surface point's uv lands in its material's texture: an affine map, uv' = u·u_axis + v·v_axis +
// offset (Blender's Mapping node between the UV map and the Image Texture node, its z dropped). The default
// is the identity, which leaves uv untouched bit for bit.
struct TextureMapping {
    vec2 u_axis{1.0f, 0.0f};
    vec2 v_axis{0.0f, 1.0f};
    vec2 offset{0.0f};

    bool identity() const { return u_axis == vec2(1.0f, 0.0f) && v_axis == vec2(0.0f, 1.0f) && offset == vec2(0.0f); }
    vec2 apply(vec2 uv) const { return identity() ? uv : u_axis * uv.x + v_axis * uv.y + offset; }
};

// Bilinear with repeat wrapping, whatever the texture's own settings.
vec4 sample_bilinear(const Texture& texture, vec2 uv);

// By the texture's interpolation and extension. Clip: (0, 0, 0, 0) outside the image (texels past the
// border count as transparent black, as in Blender); Extend: the border texels continue outward.
vec4 sample_texture(const Texture& texture, vec2 uv);

}  // namespace celbound
