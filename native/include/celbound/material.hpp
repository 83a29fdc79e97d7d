// A toon material: the colours of its bands and how lighting is cut into them.
#pragma once

#include "celbound/geometry.hpp"
#include "celbound/texture.hpp"

#include <memory>
#include <vector>

namespace celbound {

// How a material's alpha (its `alpha` times the texture's alpha) lets rays through (scene/alpha.hpp):
// Opaque ignores it; Clip is a hole where alpha < alpha_threshold; Hashed a hole where alpha is below a
// deterministic per-point threshold; Blend composites the layers that primary rays see and, for shadow
// rays, clips at alpha_threshold.
enum class AlphaMode { Opaque, Clip, Hashed, Blend };

// The most bands a material or the render settings may ask for (floor(L · bands) stays an int).
inline constexpr int kMaxBands = 65536;

struct Material {
    vec3 base_color{0.8f};          // the lit colour (top band)
    vec3 shade_color{0.8f * 0.4f};  // the colour of band 0
    int bands = 0;                  // 0: use the render settings' band count
    std::vector<float> thresholds;  // ascending lighting values; non-empty overrides `bands` and the quantizer
    // A colour for each band from band 0 up (none, or at least two): overrides shade_color and base_color in
    // the image. A band of value v (toon.hpp's band_value, 0 to 1) takes the blend of the colours at
    // v·(n − 1), so with n colours for n bands each band has its own (Blender's Color Ramp of a toon set-up).
    std::vector<vec3> band_colors;
    std::shared_ptr<const Texture> texture;  // multiplies the band colour; shared, never copied per use
    TextureMapping texture_mapping;          // a surface point's uv into the texture
    bool outline = true;          // draw lines on this material's edges
    float outline_width = 0.0f;   // > 0: this material's line width (in the settings' unit); 0: the settings'
    bool has_outline_color = false;
    vec3 outline_color{0.0f};     // with has_outline_color: this material's line colour

    // Band edges: each is a smooth ramp of this width in lighting units, centred on the edge (0: hard).
    float softness = 0.0f;
    // A specular band: where a light lights the point unshadowed with at least `specular_threshold` and
    // the half-vector between light and eye lies within `specular_size` radians of the normal, the colour
    // is `specular_color`. Size 0: none.
    float specular_size = 0.0f;
    float specular_threshold = 0.0f;
    vec3 specular_color{1.0f};
    // A rim band: where n·v (v towards the eye) is at most `rim_width`, the colour is `rim_color`; with
    // rim_facing_light only where some light faces the point. Width 0: none.
    float rim_width = 0.0f;
    vec3 rim_color{1.0f};
    bool rim_facing_light = false;
    // Added to the colour; it does not light other surfaces.
    vec3 emission_color{0.0f};
    float emission_strength = 0.0f;
    // Multiplies the emission (its RGB), read through texture_mapping as `texture` is: an emissive map.
    std::shared_ptr<const Texture> emission_texture;
    // A tangent-space normal map (Cycles' Normal Map node in Tangent space), read through texture_mapping as
    // `texture` is: its RGB (non-colour data) 2·rgb − 1 in the mesh's tangent, bitangent and normal bends the
    // shading normal of meshes that have tangents, by `normal_strength` (0: not at all, 1: fully). The
    // strength scales the map's tangent components (Cycles from Blender 4: x·s, y·s, mix(1, z, min(s, 1)));
    // with normal_strength_world, as Blender 3.x's Cycles, it mixes the bent and unbent world normals.
    std::shared_ptr<const Texture> normal_texture;
    float normal_strength = 1.0f;
    bool normal_strength_world = false;
    bool receives_shadows = true;  // false: shadow rays are never cast from this material's points
    // An inverted hull around this material's triangles (hull.hpp): its width in world units, or in pixels
    // (the settings' line unit) with hull_width_pixels, and its colour.
    bool hull = false;
    float hull_width = 0.02f;
    bool hull_width_pixels = false;
    vec3 hull_color{0.0f};
    // Transparency: alpha in [0, 1] (times the texture's alpha), the mode, and the threshold in [0, 1] of Clip
    // (and of Blend's shadows).
    float alpha = 1.0f;
    AlphaMode alpha_mode = AlphaMode::Opaque;
    float alpha_threshold = 0.5f;
    // Blender's Backface Culling: camera rays pass through the triangles' back faces (the ray travels along
    // the counter-clockwise normal), and shadow rays through the faces whose back the light sees, as a
    // shadow map culled from the light would; bounce and probe rays see both sides. An inverted hull made
    // by hand (a slightly larger shell, normals facing inwards) then shows only where it sticks out.
    bool backface_culling = false;

    bool has_highlights() const { return specular_size > 0.0f || rim_width > 0.0f; }
    // Whether some ray may pass through a triangle of this material (its alpha mode or culled faces): the
    // traversals then ask scene/alpha.hpp at each of its hits.
    bool lets_rays_through() const { return alpha_mode != AlphaMode::Opaque || backface_culling; }
};

// The material's texel at a surface point's uv (white without a texture): the one look-up that colour,
// albedo and the alpha test share.
inline vec4 material_texel(const Material& material, vec2 uv) {
    return material.texture ? sample_texture(*material.texture, material.texture_mapping.apply(uv)) : vec4(1.0f);
}

// The default shade colour for a base colour: the same hue, darker.
inline vec3 default_shade_color(const vec3& base) { return base * 0.4f; }

}  // namespace celbound
