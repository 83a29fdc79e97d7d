#include "celbound/shade.hpp"

#include "celbound/sampling.hpp"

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

float direct_lighting(const Scene& scene, const SurfacePoint& surface, bool shadows, ShadingCounters& counters) {
    float sum = 0.0f;
    for (const Light& light : scene.lights()) {
        const LightSample s = sample_light(light, surface.position);
        const float cos_theta = glm::dot(surface.shading_normal, s.to_light);
        if (!(cos_theta > 0.0f) || !(s.irradiance > 0.0f)) continue;
        if (shadows) {
            Ray shadow;
            shadow.origin = offset_origin(surface, s.to_light);
            shadow.direction = s.to_light;
            shadow.t_min = 0.0f;
            // Stop short of the light so that geometry at (or behind) it does not count.
            shadow.t_max = std::isinf(s.distance) ? kInfinity : s.distance * (1.0f - 1e-4f);
            ++counters.shadow_rays;
            if (scene.any_hit(shadow)) continue;
        }
        sum += cos_theta * s.irradiance;
    }
    return sum / kPi;
}

float albedo(const Material& material, const vec2& uv) {
    vec3 c = material.base_color;
    if (material.texture) c *= vec3(sample_bilinear(*material.texture, uv));
    return std::min(1.0f, luminance(c));
}

float indirect_lighting(const Scene& scene, const SurfacePoint& surface, const ShadingOptions& options,
                        std::uint32_t pixel_x, std::uint32_t pixel_y, ShadingCounters& counters) {
    if (options.bounces <= 0 || options.bounce_samples <= 0) return 0.0f;
    const vec2 rotation = pixel_rotation(options.seed, pixel_x, pixel_y);
    float sum = 0.0f;
    for (int k = 0; k < options.bounce_samples; ++k) {
        const vec2 u = bounce_sample(rotation, k, options.bounce_samples);
        const vec3 dir = cosine_direction(surface.shading_normal, u.x, u.y);
        // Directions under the geometric surface (possible with interpolated normals) gather nothing.
        if (!(glm::dot(dir, surface.geometric_normal) > 0.0f)) continue;
        Ray ray;
        ray.origin = offset_origin(surface, dir);
        ray.direction = dir;
        ++counters.bounce_rays;
        Hit hit;
        if (!scene.closest_hit(ray, hit)) continue;
        const SurfacePoint q = scene.surface_at(ray, hit);
        const Material* m = scene.materials().size() > q.material ? &scene.materials()[q.material] : nullptr;
        const float a = albedo(m ? *m : default_material(), q.uv);
        if (a <= 0.0f) continue;
        sum += a * direct_lighting(scene, q, options.shadows, counters);
    }
    return sum / static_cast<float>(options.bounce_samples);
}

}  // namespace celbound
