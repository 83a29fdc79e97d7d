#include "lines/line_style.hpp"

#include <algorithm>

namespace celbound {

// The line style of a material on an object: the material's own width and colour first, then the
// object's, then the settings'; drawn where both material and object draw lines. Widths are capped at
// 512 pixels, as the settings' width is.
LineStyle line_style(const OutlineSettings& o, int height, const Material& m, const ObjectOptions& obj) {
    const float width = m.outline_width > 0.0f ? m.outline_width : obj.outline_width > 0.0f ? obj.outline_width : o.width;
    const vec3 color = m.has_outline_color ? m.outline_color : obj.has_outline_color ? obj.outline_color : o.color;
    return LineStyle{m.outline && obj.outline, std::min(line_width_pixels(o, width, height), 512.0f), color};
}

bool has_line_options(const ObjectOptions& o) {
    return !o.outline || o.outline_width > 0.0f || o.has_outline_color;
}

}  // namespace celbound
