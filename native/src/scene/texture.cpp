#include "celbound/texture.hpp"

#include "celbound/errors.hpp"

#include <algorithm>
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
    if (!std::isfinite(x) || !std::isfinite(y)) return vec4(1.0f);  // a finite uv beyond float range in texels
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

vec4 sample_texture(const Texture& texture, vec2 uv) {
    if (texture.interpolation == TextureInterpolation::Linear && texture.extension == TextureExtension::Repeat)
        return sample_bilinear(texture, uv);
    if (texture.texels.empty() || !std::isfinite(uv.x) || !std::isfinite(uv.y)) return vec4(1.0f);
    const float w = static_cast<float>(texture.width);
    const float h = static_cast<float>(texture.height);
    if (!std::isfinite(uv.x * w) || !std::isfinite((1.0f - uv.y) * h)) return vec4(1.0f);  // as for NaN uv
    const bool clip = texture.extension == TextureExtension::Clip;
    if (clip && (uv.x < 0.0f || uv.x > 1.0f || uv.y < 0.0f || uv.y > 1.0f)) return vec4(0.0f);
    // A texel index along one axis: wrapped, clamped, or -1 (transparent black) past a clipped border.
    // Reduced as a float first, so that huge coordinates cannot overflow the integer conversion.
    auto index = [&](float f, int n) {
        if (texture.extension == TextureExtension::Repeat)
            return wrap(static_cast<int>(std::fmod(f, static_cast<float>(n))), n);
        const float c = std::clamp(f, -1.0f, static_cast<float>(n));
        const int i = static_cast<int>(c);
        if (i < 0 || i >= n) return clip ? -1 : std::clamp(i, 0, n - 1);
        return i;
    };
    auto at = [&](int xi, int yi) {
        if (xi < 0 || yi < 0) return vec4(0.0f);
        return texture.texels[static_cast<std::size_t>(yi) * texture.width + xi];
    };
    if (texture.interpolation == TextureInterpolation::Closest) {
        const float x = std::floor(uv.x * w);
        const float y = std::floor((1.0f - uv.y) * h);
        return at(index(x, texture.width), index(y, texture.height));
    }
    const float x = uv.x * w - 0.5f;
    const float y = (1.0f - uv.y) * h - 0.5f;
    const float fx = std::floor(x);
    const float fy = std::floor(y);
    const float ax = x - fx;
    const float ay = y - fy;
    const int x0 = index(fx, texture.width), x1 = index(fx + 1.0f, texture.width);
    const int y0 = index(fy, texture.height), y1 = index(fy + 1.0f, texture.height);
    const vec4 top = at(x0, y0) * (1.0f - ax) + at(x1, y0) * ax;
    const vec4 bottom = at(x0, y1) * (1.0f - ax) + at(x1, y1) * ax;
    return top * (1.0f - ay) + bottom * ay;
}

}  // namespace celbound
