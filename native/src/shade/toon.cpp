#include "shade/toon.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace celbound {

BandRule band_rule(const Material& material, Quantizer quantizer, int bands, float tau) {
    BandRule rule;
    rule.quantizer = quantizer;
    rule.bands = material.bands > 0 ? material.bands : bands;
    rule.tau = tau;
    if (!material.thresholds.empty()) rule.thresholds = &material.thresholds;
    rule.softness = material.softness;
    return rule;
}

std::int32_t band_of(const BandRule& rule, float lighting) {
    if (!(lighting >= 0.0f)) return 0;  // negative or NaN: the lowest band (never above band_of(0))
    if (rule.thresholds) {
        const auto& t = *rule.thresholds;
        return static_cast<std::int32_t>(std::upper_bound(t.begin(), t.end(), lighting) - t.begin());
    }
    if (rule.quantizer == Quantizer::Tau) {
        const float q = std::floor(lighting / rule.tau);
        constexpr float top = static_cast<float>(std::numeric_limits<std::int32_t>::max() / 2);
        return static_cast<std::int32_t>(std::min(q, top));
    }
    const float q = std::floor(lighting * static_cast<float>(rule.bands));
    return static_cast<std::int32_t>(std::min(q, static_cast<float>(rule.bands - 1)));
}

float band_value(const BandRule& rule, std::int32_t band) {
    if (rule.thresholds) {
        const auto n = rule.thresholds->size();
        return n == 0 ? 1.0f : static_cast<float>(band) / static_cast<float>(n);
    }
    if (rule.quantizer == Quantizer::Tau) return std::min(1.0f, static_cast<float>(band) * rule.tau);
    if (rule.bands <= 1) return 1.0f;
    return static_cast<float>(band) / static_cast<float>(rule.bands - 1);
}

float band_edge(const BandRule& rule, std::int32_t band) {
    const float next = static_cast<float>(band) + 1.0f;
    if (rule.thresholds) {
        const auto& t = *rule.thresholds;
        return static_cast<std::size_t>(band) < t.size() ? t[static_cast<std::size_t>(band)] : kInfinity;
    }
    if (rule.quantizer == Quantizer::Tau) return next * rule.tau;
    return band + 1 < rule.bands ? next / static_cast<float>(rule.bands) : kInfinity;
}

bool flat_range(const BandRule& rule, float lo, float hi) {
    const float h = 0.5f * rule.softness;
    // fl(L − h) and fl(L + h) are monotone in L and band_of is monotone: equal ends pin everything between.
    return band_of(rule, lo - h) == band_of(rule, hi + h);
}

float tone_value(const BandRule& rule, float lighting) {
    const float h = 0.5f * rule.softness;
    const std::int32_t below = band_of(rule, lighting - h);
    const std::int32_t above = band_of(rule, lighting + h);
    if (below == above) return band_value(rule, below);
    // Between the ramp's ends (the first edge above `below` minus h, the last edge below `above` plus h).
    const float start = band_edge(rule, below) - h;
    const float end = band_edge(rule, above - 1) + h;
    const float x = std::clamp((lighting - start) / (end - start), 0.0f, 1.0f);
    const float s = x * x * (3.0f - 2.0f * x);
    const float v0 = band_value(rule, below);
    return v0 + (band_value(rule, above) - v0) * s;
}

vec3 band_color(const Material& material, float value, const vec4& texel) {
    return band_color(material, value, texel, vec3(1.0f), vec3(1.0f));
}

vec3 band_color(const Material& material, float value, const vec4& texel, const vec3& shade_tint, const vec3& lit_tint) {
    const auto& palette = material.band_colors;
    if (palette.size() >= 2) {
        const float x = std::clamp(value, 0.0f, 1.0f) * static_cast<float>(palette.size() - 1);
        const std::size_t i = std::min(static_cast<std::size_t>(x), palette.size() - 2);
        const float t = x - static_cast<float>(i);
        const vec3 c = palette[i] * (1.0f - t) + palette[i + 1] * t;  // each band's own colour exactly at t = 0 and 1
        return c * (shade_tint + (lit_tint - shade_tint) * value) * vec3(texel);
    }
    const vec3 shade = material.shade_color * shade_tint;
    const vec3 c = shade + (material.base_color * lit_tint - shade) * value;
    return c * vec3(texel);
}

}  // namespace celbound
