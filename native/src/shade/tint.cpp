#include "shade/tint.hpp"

#include "shade/shade.hpp"

#include <algorithm>
#include <cmath>

namespace celbound {

vec3 chromaticity(const vec3& rgb) {
    const float y = luminance(rgb);
    return y > 0.0f ? rgb / y : vec3(1.0f);
}

namespace {

bool grey(const vec3& c) { return c.x == c.y && c.y == c.z; }

}  // namespace

LightTint light_tint(const Scene& scene) {
    LightTint t;
    const World& world = scene.world();
    const vec3 ambient = world.color * world.strength;
    t.world = grey(world.color) ? vec3(1.0f) : chromaticity(world.color);  // its strength aside
    bool all_grey = grey(world.color) || !(luminance(ambient) > 0.0f);
    bool shared = true;
    bool first = true;
    vec3 common{1.0f};
    auto take = [&](const vec3& c) {
        const vec3 chroma = grey(c) ? vec3(1.0f) : chromaticity(c);
        if (first) {
            common = chroma;
            first = false;
        } else if (glm::any(glm::greaterThan(glm::abs(chroma - common), vec3(1e-6f)))) {
            shared = false;
        }
    };
    if (luminance(ambient) > 0.0f) take(world.color);
    for (const Light& light : scene.lights()) {
        if (!(light.energy > 0.0f && luminance(light.color) > 0.0f)) continue;
        all_grey = all_grey && grey(light.color);
        take(light.color);
    }
    if (all_grey) {
        t.kind = LightTint::Kind::White;
        t.world = vec3(1.0f);
    } else if (shared) {
        t.kind = LightTint::Kind::Constant;
        t.constant = common;
    } else {
        t.kind = LightTint::Kind::PerPoint;
    }
    return t;
}

vec3 lit_tint(const LightTint& tint, const Scene& scene, const SurfacePoint& surface, std::span<const LightTerm> terms) {
    if (tint.kind == LightTint::Kind::White) return vec3(1.0f);
    if (tint.kind == LightTint::Kind::Constant) return tint.constant;
    const World& world = scene.world();
    const auto& lights = scene.lights();
    const bool known = terms.size() == lights.size();
    // In double: each light's term is a finite float, but their sum may pass float's range (the tint then
    // came out inf / inf: NaN pixels). A term that overflowed float itself outweighs every finite one.
    const double ambient = static_cast<double>(world.strength) * static_cast<double>(kPi);  // L·π, the terms' units
    glm::dvec3 sum = glm::dvec3(world.color) * ambient;
    glm::dvec3 beyond{0.0};
    for (std::size_t i = 0; i < lights.size(); ++i) {
        const Light& light = lights[i];
        const float y = luminance(light.color);
        if (!(light.energy > 0.0f && y > 0.0f)) continue;
        const float term = known ? terms[i].value : light_term(light, surface).value;
        if (!(term > 0.0f)) continue;
        if (std::isfinite(term)) sum += glm::dvec3(light.color) * (static_cast<double>(term) / y);
        else beyond += glm::dvec3(light.color) / static_cast<double>(y);
    }
    if (beyond != glm::dvec3(0.0)) sum = beyond;
    const double peak = std::max({sum.x, sum.y, sum.z});  // brought into float's range: the tint is a ratio
    return peak > 0.0 && std::isfinite(peak) ? chromaticity(vec3(sum / peak)) : vec3(1.0f);
}

}  // namespace celbound
