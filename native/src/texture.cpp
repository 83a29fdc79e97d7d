#include "celbound/texture.hpp"

#include "celbound/errors.hpp"

#include <cmath>
#include <string>

namespace celbound {

Texture make_texture(int width, int height, std::vector<vec4> texels) {
    if (width <= 0 || height <= 0)
        throw InvalidArgument("texture: width and height must be positive, got " + std::to_string(width) + "x" +
                              std::to_string(height));
    if (texels.size() != static_cast<std::size_t>(width) * static_cast<std::size_t>(height))
        throw InvalidArgument("texture: expected width*height texels");
    for (const vec4& t : texels)
        if (!std::isfinite(t.x) || !std::isfinite(t.y) || !std::isfinite(t.z) || !std::isfinite(t.w))
            throw InvalidArgument("texture: contains NaN or infinite values");
    return Texture{width, height, std::move(texels)};
}

namespace {

int wrap(int i, int n) {
    const int r = i % n;
    return r < 0 ? r + n : r;
}

}  // namespace

vec4 sample_bilinear(const Texture& texture, vec2 uv) {
    if (texture.texels.empty() || !std::isfinite(uv.x) || !std::isfinite(uv.y)) return vec4(1.0f);
    // Texel centres sit at half-integer positions; v grows upward while rows grow downward.
    const float x = uv.x * static_cast<float>(texture.width) - 0.5f;
    const float y = (1.0f - uv.y) * static_cast<float>(texture.height) - 0.5f;
    const float fx = std::floor(x);
    const float fy = std::floor(y);
    const float ax = x - fx;
    const float ay = y - fy;
    // Reduce before converting so that huge coordinates cannot overflow the integer conversion.
    const int x0 = wrap(static_cast<int>(std::fmod(fx, static_cast<float>(texture.width))), texture.width);
    const int y0 = wrap(static_cast<int>(std::fmod(fy, static_cast<float>(texture.height))), texture.height);
    const int x1 = wrap(x0 + 1, texture.width);
    const int y1 = wrap(y0 + 1, texture.height);
    auto at = [&](int xi, int yi) { return texture.texels[static_cast<std::size_t>(yi) * texture.width + xi]; };
    const vec4 top = at(x0, y0) * (1.0f - ax) + at(x1, y0) * ax;
    const vec4 bottom = at(x0, y1) * (1.0f - ax) + at(x1, y1) * ax;
    return top * (1.0f - ay) + bottom * ay;
}

}  // namespace celbound
