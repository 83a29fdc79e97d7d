#include "lighting/direct_light.hpp"

#include <algorithm>
#include <cmath>

namespace celbound {

float ambient_lighting(const World& world) { return luminance(world.color) * world.strength; }

vec3 offset_origin(const SurfacePoint& surface, const vec3& direction) {
    const vec3 p = surface.position;
    const float scale = std::max({1.0f, std::abs(p.x), std::abs(p.y), std::abs(p.z)});
    const float margin = 1e-4f * scale;
    const vec3 n = glm::dot(direction, surface.geometric_normal) >= 0.0f ? surface.geometric_normal
                                                                         : -surface.geometric_normal;
    return p + n * margin;
}

LightTerm light_term(const Light& light, const SurfacePoint& surface) {
    const LightSample s = sample_light(light, surface.position);
    LightTerm t;
    t.to_light = s.to_light;
    t.distance = s.distance;
    t.value = light_term_value(light, s, surface.position, surface.shading_normal);
    return t;
}

Ray shadow_ray(const SurfacePoint& surface, const LightTerm& term) {
    Ray shadow;
    shadow.origin = offset_origin(surface, term.to_light);
    shadow.direction = term.to_light;
    shadow.t_min = 0.0f;
    // Stop short of the light so that geometry at (or behind) it does not count.
    shadow.t_max = std::isinf(term.distance) ? kInfinity : term.distance * (1.0f - 1e-4f);
    return shadow;
}

bool light_visible(const Scene& scene, const SurfacePoint& surface, const LightTerm& term) {
    return !scene.any_hit(shadow_ray(surface, term));
}

std::int8_t initial_visibility(bool shadows, const Light& light, const Material& material, const LightTerm& term) {
    if (!(term.value > 0.0f)) return 0;
    return shadows && light.cast_shadows && material.receives_shadows ? -1 : 1;
}

float direct_lighting(const Scene& scene, const SurfacePoint& surface, bool shadows, ShadingCounters& counters) {
    const Material& material = scene.material(surface.material);
    float sum = 0.0f;
    for (const Light& light : scene.lights()) {
        const LightTerm t = light_term(light, surface);
        const std::int8_t v = initial_visibility(shadows, light, material, t);
        if (v == 0) continue;
        if (v == -1) {
            ++counters.shadow_rays;
            if (!light_visible(scene, surface, t)) continue;
        }
        sum += t.value;
    }
    return sum / kPi;
}

float sampled_direct_lighting(const Scene& scene, const SurfacePoint& surface, bool shadows, int max_shadow_rays,
                              float u, std::vector<LightTerm>& terms, ShadingCounters& counters) {
    const Material& material = scene.material(surface.material);
    const auto& lights = scene.lights();
    terms.resize(lights.size());
    int need_rays = 0;
    double need_total = 0.0;  // the unshadowed terms of the lights that need a shadow ray
    for (std::size_t i = 0; i < lights.size(); ++i) {
        terms[i] = light_term(lights[i], surface);
        switch (initial_visibility(shadows, lights[i], material, terms[i])) {
            case 0: terms[i].value = 0.0f; break;
            case -1:
                ++need_rays;
                need_total += terms[i].value;
                terms[i].value = -terms[i].value;  // marks "needs a ray"
                break;
            default: break;
        }
    }
    // Every light that needs a ray gets one while the budget allows: direct_lighting's float sum, in its
    // order. Else systematic sampling: point j at (j + u)·weight along the cumulative sum of their terms,
    // each light casting one ray for the points in its span and counting `weight` for each.
    const bool every = need_rays <= max_shadow_rays;
    const double weight = need_total / max_shadow_rays;
    float sum = 0.0f;
    double sampled = 0.0, before = 0.0;
    int next = 0;  // the first point not yet taken
    for (const LightTerm& t : terms) {
        if (t.value > 0.0f) sum += t.value;
        if (!(t.value < 0.0f)) continue;
        int count = 1;
        if (!every) {
            before -= t.value;
            for (count = 0; next < max_shadow_rays && (next + static_cast<double>(u)) * weight < before; ++next) ++count;
            if (count == 0) continue;
        }
        ++counters.shadow_rays;
        if (!light_visible(scene, surface, LightTerm{-t.value, t.to_light, t.distance})) continue;
        if (every) sum -= t.value;
        else sampled += count * weight;
    }
    return every ? sum / kPi : static_cast<float>((static_cast<double>(sum) + sampled) / kPi);
}

float albedo(const Material& material, const vec2& uv) {
    vec3 c = material.base_color;
    if (material.texture) c *= vec3(material_texel(material, uv));
    return std::min(1.0f, luminance(c));
}

float albedo(const Material& material, const SurfacePoint& surface) {
    if (!surface.colored) return albedo(material, surface.uv);
    vec3 c = material.base_color * surface.color;
    if (material.texture) c *= vec3(material_texel(material, surface.uv));
    return std::min(1.0f, luminance(c));
}

float max_albedo(const Material& material) {
    float a = std::min(1.0f, luminance(material.base_color));
    if (material.texture) {
        a = 0.0f;
        for (const vec4& t : material.texture->texels)
            a = std::max(a, std::min(1.0f, luminance(material.base_color * vec3(t))));
    }
    return a;
}

}  // namespace celbound
