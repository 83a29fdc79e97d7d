// Texture sampling (scene/texture.cpp): every interpolation and extension at ordinary and extreme uv; the
// scene's count of texture memory.
#include "celbound/scene.hpp"
#include "celbound/texture.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <vector>

namespace celbound {
namespace {

Texture checker(TextureInterpolation interpolation, TextureExtension extension) {
    std::vector<vec4> texels;
    for (int i = 0; i < 16; ++i) texels.push_back((i + i / 4) % 2 ? vec4(1.0f) : vec4(0.0f, 0.0f, 0.0f, 1.0f));
    Texture t = make_texture(4, 4, std::move(texels));
    t.interpolation = interpolation;
    t.extension = extension;
    return t;
}

bool finite(const vec4& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z) && std::isfinite(v.w);
}

TEST(Texture, ExtremeCoordinatesSampleWithoutOverflow) {
    const float huge = std::numeric_limits<float>::max();
    const float nan = std::numeric_limits<float>::quiet_NaN();
    for (const auto interpolation : {TextureInterpolation::Linear, TextureInterpolation::Closest})
        for (const auto extension : {TextureExtension::Repeat, TextureExtension::Extend, TextureExtension::Clip}) {
            const Texture t = checker(interpolation, extension);
            // A finite uv whose texel coordinate overflows float (the fuzzer's input), huge negatives, NaN.
            for (const vec2 uv : {vec2(1e38f, 0.5f), vec2(0.5f, -1e38f), vec2(huge, huge), vec2(-huge, 3e37f),
                                  vec2(nan, 0.5f), vec2(1e20f, -1e20f)}) {
                const vec4 s = sample_texture(t, uv);
                EXPECT_TRUE(finite(s)) << uv.x << ", " << uv.y;
                EXPECT_GE(s.w, 0.0f);
                EXPECT_LE(s.w, 1.0f);
            }
            EXPECT_TRUE(finite(sample_texture(t, vec2(0.3f, 0.7f))));
        }
    EXPECT_EQ(sample_bilinear(checker(TextureInterpolation::Linear, TextureExtension::Repeat), vec2(1e38f, 0.5f)),
              vec4(1.0f));  // as a NaN uv samples
}

}  // namespace
}  // namespace celbound

namespace celbound {
namespace {

// The scene's memory counts each texture once, however many materials (and material slots: base colour,
// emission) share it.
TEST(Texture, SceneMemoryCountsEachTextureOnce) {
    auto texture = std::make_shared<const Texture>(checker(TextureInterpolation::Linear, TextureExtension::Repeat));
    Scene plain;
    const std::size_t base = plain.memory_bytes();
    Scene one;
    Material m;
    m.texture = texture;
    one.add_material(m);
    const std::size_t texels = 16 * sizeof(vec4);
    EXPECT_GE(one.memory_bytes(), base + texels);
    Scene shared;
    m.emission_texture = texture;
    for (int i = 0; i < 3; ++i) shared.add_material(m);
    EXPECT_EQ(shared.memory_bytes(), one.memory_bytes());
    Scene two;
    m.emission_texture = std::make_shared<const Texture>(checker(TextureInterpolation::Closest, TextureExtension::Clip));
    two.add_material(m);
    EXPECT_EQ(two.memory_bytes(), one.memory_bytes() + texels);
}

}  // namespace
}  // namespace celbound
