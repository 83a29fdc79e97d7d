// A toon material: the colours of its bands and how lighting is cut into them.
#pragma once

#include "celbound/geometry.hpp"
#include "celbound/texture.hpp"

#include <memory>
#include <vector>

namespace celbound {

struct Material {
    vec3 base_color{0.8f};          // the lit colour (top band)
    vec3 shade_color{0.8f * 0.4f};  // the colour of band 0
    int bands = 0;                  // 0: use the render settings' band count
    std::vector<float> thresholds;  // ascending lighting values; non-empty overrides `bands` and the quantizer
    std::shared_ptr<const Texture> texture;  // multiplies the band colour; shared, never copied per use
    bool outline = true;          // draw lines on this material's edges
    float outline_width = 0.0f;   // > 0: this material's line width (in the settings' unit); 0: the settings'
    bool has_outline_color = false;
    vec3 outline_color{0.0f};     // with has_outline_color: this material's line colour
};

// The default shade colour for a base colour: the same hue, darker.
inline vec3 default_shade_color(const vec3& base) { return base * 0.4f; }

}  // namespace celbound
