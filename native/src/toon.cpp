#include "celbound/toon.hpp"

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

vec3 band_color(const Material& material, float value, const vec4& texel) {
    const vec3 c = material.shade_color + (material.base_color - material.shade_color) * value;
    return c * vec3(texel);
}

}  // namespace celbound
