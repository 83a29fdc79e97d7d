// Quantization of lighting into bands, and the colour of a band.
#pragma once

#include "celbound/geometry.hpp"
#include "celbound/material.hpp"

#include <cstdint>

namespace celbound {

enum class Quantizer {
    Uniform,  // Q(x) = floor(x·B) / (B − 1), clamped so that x = 1 stays in the top band (eq. 2)
    Tau,      // Q_τ(x) = τ·floor(x / τ) (eq. 3)
};

// How a material's lighting becomes a band: resolved once per material and render.
struct BandRule {
    Quantizer quantizer = Quantizer::Uniform;
    int bands = 2;
    float tau = 0.05f;
    const std::vector<float>* thresholds = nullptr;  // when set, overrides the quantizer
};

BandRule band_rule(const Material& material, Quantizer quantizer, int bands, float tau);

// The band index of lighting value L (>= 0, and 0 for anything below the first band or NaN).
std::int32_t band_of(const BandRule& rule, float lighting);

// The band's position between shade (0) and lit (1).
float band_value(const BandRule& rule, std::int32_t band);

// The colour of a band: mix(shade, base, value) times the texture (the texture's rgb; alpha is ignored).
vec3 band_color(const Material& material, float value, const vec4& texel);

}  // namespace celbound
