// Which line style a pixel's lines take: the material's own width and colour first, then the object's,
// then the settings'.
#pragma once

#include "celbound/scene.hpp"
#include "celbound/settings.hpp"
#include "lines/outline.hpp"

namespace celbound {

// The line style of a material on an object, drawn where both the material and the object draw lines;
// widths are capped at 512 pixels, as the settings' width is.
LineStyle line_style(const OutlineSettings& settings, int image_height, const Material& material,
                     const ObjectOptions& object);

// Whether an object sets line options of its own (off, a width or a colour).
bool has_line_options(const ObjectOptions& object);

}  // namespace celbound
