// The spare buffers that a scene's renders reuse (celbound/spare_buffers.hpp): which spare a buffer gets,
// how many are kept, and that a render's passes and scratch come back to them.
#include "celbound/errors.hpp"
#include "celbound/frame_caches.hpp"
#include "celbound/render.hpp"
#include "celbound/spare_buffers.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

namespace celbound {
namespace {

PixelVector<float> floats(std::size_t capacity) {
    PixelVector<float> v;
    v.reserve(capacity);
    return v;
}

TEST(SpareBuffers, TakeUsesTheSmallestSpareThatHoldsTheSize) {
    SpareBuffers spares;
    for (const std::size_t c : {100u, 400u, 200u}) spares.give(floats(c));
    PixelVector<float> v;
    spares.take(v, 150);
    EXPECT_EQ(v.size(), 150u);
    EXPECT_EQ(v.capacity(), 200u);
    PixelVector<float> w;
    spares.take(w, 1000);  // no spare is large enough: allocated
    EXPECT_EQ(w.size(), 1000u);
    EXPECT_EQ(spares.bytes(), (100u + 400u) * sizeof(float));
}

TEST(SpareBuffers, ABufferLargeEnoughKeepsItsOwnMemory) {
    SpareBuffers spares;
    spares.give(floats(500));
    PixelVector<float> v = floats(300);
    const float* data = v.data();
    spares.take(v, 300);
    EXPECT_EQ(v.data(), data);
    EXPECT_EQ(spares.bytes(), 500u * sizeof(float));
}

TEST(SpareBuffers, KeepsTheLargestFewOfEachTypeAndNothingEmpty) {
    SpareBuffers spares;
    spares.give(PixelVector<float>{});
    EXPECT_EQ(spares.bytes(), 0u);
    for (std::size_t c = 1; c <= SpareBuffers::kSparesPerType + 2; ++c) spares.give(floats(10 * c));
    PixelVector<std::int32_t> ints;
    ints.reserve(7);
    spares.give(std::move(ints));
    EXPECT_TRUE(ints.empty());
    std::size_t kept = 0;  // the largest kSparesPerType: 10·(3 + 4 + 5 + 6)
    for (std::size_t c = 3; c <= SpareBuffers::kSparesPerType + 2; ++c) kept += 10 * c;
    EXPECT_EQ(spares.bytes(), kept * sizeof(float) + 7 * sizeof(std::int32_t));
    spares.release();
    EXPECT_EQ(spares.bytes(), 0u);
}

void sphere_in_sunlight(Scene& scene) {
    scene.add_instance(scene.add_mesh(test::uv_sphere(1.0f, 24, 12)), test::translate(vec3(0, 0, -5)), 1, {});
    Light sun;
    sun.type = LightType::Sun;
    sun.energy = 3.0f;
    sun.direction = glm::normalize(vec3(0.3f, -0.4f, -1.0f));
    scene.add_light(sun);
    scene.set_camera(Camera{});
}

RenderSettings exact_settings() {
    RenderSettings s;
    s.width = 64;
    s.height = 48;
    s.prune.mode = PruningMode::Exact;
    return s;
}

TEST(SpareBuffers, ARenderLeavesItsScratchAndTakesThePassesGivenBack) {
    Scene scene;
    sphere_in_sunlight(scene);
    const RenderSettings s = exact_settings();
    FrameCaches caches;
    RenderResult first = render(scene, s, caches);
    const std::size_t scratch = caches.buffers().bytes();
    EXPECT_GT(scratch, 0u);  // the outline marks and styles, the smooth regions
    const vec4* image = first.image.data();
    caches.buffers().give(std::move(first.image));
    RenderResult second = render(scene, s, caches);
    EXPECT_EQ(second.image.data(), image);
}

// A cancelled frame keeps its passes and G-buffer as a finished one does (letting a 4K frame's pages go
// took some 200 ms between the cancel and the return), and the next frame, drawn in them, is unchanged.
TEST(SpareBuffers, ACancelledRenderKeepsItsBuffersForTheNext) {
    Scene scene;
    sphere_in_sunlight(scene);
    const RenderSettings s = exact_settings();
    FrameCaches caches;
    const std::size_t before = caches.buffers().bytes();
    // Cancelled at the lines stage: after shading has taken the image and the other passes.
    EXPECT_THROW(render(scene, s, caches, [](double f) { return f < 0.95; }), Cancelled);
    EXPECT_GE(caches.buffers().bytes(), before + s.width * s.height * sizeof(vec4));  // the image at least
    const RenderResult next = render(scene, s, caches);
    const RenderResult fresh = render(scene, s);
    ASSERT_EQ(next.image.size(), fresh.image.size());
    for (std::size_t p = 0; p < fresh.image.size(); ++p) ASSERT_EQ(next.image[p], fresh.image[p]) << "pixel " << p;
}

}  // namespace
}  // namespace celbound
