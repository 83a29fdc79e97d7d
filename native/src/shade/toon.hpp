// Quantization of lighting into bands, and the colour of a band.
#pragma once

#include "celbound/geometry.hpp"
#include "celbound/material.hpp"
#include "celbound/settings.hpp"

#include <cstdint>

namespace celbound {

// How a material's lighting becomes a band: resolved once per material and render.
struct BandRule {
    Quantizer quantizer = Quantizer::Uniform;
    int bands = 2;
    float tau = 0.05f;
    const std::vector<float>* thresholds = nullptr;  // when set, overrides the quantizer
    float softness = 0.0f;  // width of the smooth ramp centred on each band edge, in lighting units
};

BandRule band_rule(const Material& material, Quantizer quantizer, int bands, float tau);

// The band index of lighting value L (>= 0, and 0 for anything below the first band or NaN).
std::int32_t band_of(const BandRule& rule, float lighting);

// The band's position between shade (0) and lit (1).
float band_value(const BandRule& rule, std::int32_t band);

// The lighting value at which band `band` ends and band + 1 begins.
float band_edge(const BandRule& rule, std::int32_t band);

// Whether every lighting value in [lo, hi] lies in one band and outside the soft ramps of its edges: then
// each has band_of(rule, lo) and that band's flat value. Monotone: a sub-interval of a flat one is flat.
bool flat_range(const BandRule& rule, float lo, float hi);

// The position between shade (0) and lit (1) that lighting L gets: its band's value, or within a ramp a
// smoothstep from the value below the edge to the value above it.
float tone_value(const BandRule& rule, float lighting);

// The colour of a band: mix(shade, base, value) times the texture (the texture's rgb; its alpha is the material's
// transparency, scene/alpha.hpp).
vec3 band_color(const Material& material, float value, const vec4& texel);

// The same with the shade colour times `shade_tint` and the lit colour times `lit_tint` (tint.hpp).
vec3 band_color(const Material& material, float value, const vec4& texel, const vec3& shade_tint, const vec3& lit_tint);

}  // namespace celbound
