#include "shade/highlight.hpp"

#include <cmath>

namespace celbound {

Highlight highlight_at(const LightingContext& c, const Material& m, const SurfacePoint& s, const vec3& to_eye,
                       bool terms_known, ShadingScratch& scratch, ShadingCounters& counters) {
    if (!m.has_highlights()) return Highlight::None;
    const Scene& scene = *c.scene;
    if (!terms_known) point_terms(c, s, scratch);
    const std::vector<LightTerm>& terms = scratch.terms;
    std::vector<std::int8_t>& visible = scratch.visible;
    const vec3& n = s.shading_normal;
    if (m.specular_size > 0.0f) {
        const float cos_size = std::cos(m.specular_size);
        for (std::size_t i = 0; i < terms.size(); ++i) {
            if (visible[i] == 0 || !(terms[i].value / kPi >= m.specular_threshold)) continue;
            const vec3 half = unit_vector(terms[i].to_light + to_eye, n);
            if (!(glm::dot(n, half) >= cos_size)) continue;
            if (visible[i] == -1) {
                ++counters.shadow_rays;
                visible[i] = light_visible(scene, s, terms[i]) ? 1 : 0;
            }
            if (visible[i] == 1) return Highlight::Specular;
        }
    }
    if (m.rim_width > 0.0f && glm::dot(n, to_eye) <= m.rim_width) {
        if (!m.rim_facing_light) return Highlight::Rim;
        for (const LightTerm& t : terms)
            if (t.value > 0.0f) return Highlight::Rim;
    }
    return Highlight::None;
}

}  // namespace celbound
