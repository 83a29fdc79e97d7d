// Finished tiles handed out during a render (tile_progress.hpp): each tile of the result once, on the
// calling thread, with the final image's pixels wherever no full-frame pass (outlines, anti-aliasing)
// changes them; a cancel during shading hands over the tiles finished before it; the image is unchanged.
#include "celbound/errors.hpp"
#include "celbound/render.hpp"
#include "render/tile_collector.hpp"

#include "render_checks.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <thread>
#include <vector>

namespace celbound {
namespace {

void spheres_scene(Scene& scene) {
    const auto sphere = scene.add_mesh(test::uv_sphere(1.0f, 24, 12));
    const auto floor = scene.add_mesh(test::grid(8, 1.0f, -4.0f));
    scene.add_instance(sphere, test::translate(vec3(-0.8f, 0, -6)), 1, {});
    scene.add_instance(sphere, test::translate(vec3(1.2f, 0.3f, -7)) * test::scale(vec3(0.6f, 1.2f, 0.6f)), 2, {});
    scene.add_instance(floor, test::translate(vec3(0, -1.1f, -6)) * test::rotate(-kPi / 2, vec3(1, 0, 0)), 3, {});
    Material m;
    m.base_color = vec3(0.9f, 0.6f, 0.2f);
    m.bands = 3;
    scene.add_material(m);
    Light sun;
    sun.energy = 2.0f;
    sun.direction = vec3(0.4f, -1, -0.5f);
    scene.add_light(sun);
    World w;
    w.color = vec3(0.1f, 0.12f, 0.15f);
    scene.set_world(w);
}

RenderSettings tile_settings() {
    RenderSettings s;
    s.width = 90;
    s.height = 70;
    s.tile_size = 16;
    s.threads = 2;
    s.bounces = 0;
    return s;
}

// What a caller of render() received: per pixel how often a tile covered it and the colour it gave.
struct Received {
    int width = 0, height = 0;
    std::vector<int> covered;
    std::vector<vec4> color;
    std::size_t calls = 0, tiles = 0, total = 0;
    bool off_thread = false;
    std::thread::id caller = std::this_thread::get_id();

    Received(int w, int h) : width(w), height(h), covered(static_cast<std::size_t>(w) * h, 0), color(covered.size()) {}

    TileProgress progress(double interval = 0.0) {
        TileProgress p;
        p.interval = interval;
        p.deliver = [this](std::span<const FinishedTile> finished, std::size_t n) {
            ++calls;
            total = n;
            off_thread |= std::this_thread::get_id() != caller;
            for (const FinishedTile& t : finished) {
                ++tiles;
                EXPECT_TRUE(t.x0 >= 0 && t.y0 >= 0 && t.x0 < t.x1 && t.y0 < t.y1 && t.x1 <= width && t.y1 <= height);
                for (int y = t.y0; y < t.y1; ++y)
                    for (int x = t.x0; x < t.x1; ++x) {
                        const std::size_t p = static_cast<std::size_t>(y) * width + x;
                        ++covered[p];
                        color[p] = t.pixels[static_cast<std::size_t>(y - t.y0) * t.row_stride + (x - t.x0)];
                    }
            }
        };
        return p;
    }
};

bool same_color(const vec4& a, const vec4& b) { return std::memcmp(&a, &b, sizeof(vec4)) == 0; }

TEST(TileProgress, EveryTileOnceWithTheFinalPixelsAndTheSameImage) {
    Scene scene;
    spheres_scene(scene);
    RenderSettings s = tile_settings();
    s.outline.enabled = false;
    const RenderResult plain = render(scene, s);
    Received got(s.width, s.height);
    const RenderResult r = render(scene, s, {}, got.progress());
    test::expect_same_pixels(plain, r);
    EXPECT_FALSE(got.off_thread);
    EXPECT_EQ(got.total, 6u * 5u);  // 90 x 70 in tiles of 16
    EXPECT_EQ(got.tiles, got.total);
    EXPECT_GE(got.calls, 1u);
    for (std::size_t p = 0; p < r.image.size(); ++p) {
        ASSERT_EQ(got.covered[p], 1) << "pixel " << p;
        ASSERT_TRUE(same_color(got.color[p], r.image[p])) << "pixel " << p;
    }
}

TEST(TileProgress, OutlinesAndAntialiasingChangeOnlyTheirPixels) {
    Scene scene;
    spheres_scene(scene);
    RenderSettings s = tile_settings();
    s.outline.width = 2.5f;
    s.antialias = 4;
    // A border region: the traced region grows by the lines' reach; tiles are clipped to what was asked.
    s.region_x0 = 7;
    s.region_y0 = 5;
    s.region_x1 = 80;
    s.region_y1 = 61;
    const RenderResult plain = render(scene, s);
    Received got(73, 56);
    const RenderResult r = render(scene, s, {}, got.progress(10.0));
    test::expect_same_pixels(plain, r);
    // A long interval: the first hand-over as soon as a poll sees a finished tile, then only the last one.
    EXPECT_GE(got.calls, 1u);
    EXPECT_LE(got.calls, 2u);
    EXPECT_EQ(got.tiles, got.total);
    std::size_t differing = 0;
    for (std::size_t p = 0; p < r.image.size(); ++p) {
        ASSERT_EQ(got.covered[p], 1) << "pixel " << p;
        if (same_color(got.color[p], r.image[p])) continue;
        ++differing;
        // Only a line or an anti-aliased pixel (a band/object edge: a 4-neighbour's band differs) may differ.
        const int x = static_cast<int>(p % r.width), y = static_cast<int>(p / r.width);
        bool edge = r.outline[p] > 0.0f;
        for (auto [dx, dy] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
            const int qx = x + dx, qy = y + dy;
            if (qx < 0 || qy < 0 || qx >= r.width || qy >= r.height) {
                edge = true;  // its neighbour lies outside the region
                continue;
            }
            const std::size_t q = static_cast<std::size_t>(qy) * r.width + qx;
            edge |= r.band[q] != r.band[p] || r.object[q] != r.object[p];
        }
        EXPECT_TRUE(edge) << "pixel " << x << ", " << y;
    }
    EXPECT_GT(differing, 0u);  // the test sees lines at all
    EXPECT_LT(differing, r.image.size() / 2);
}

TEST(TileProgress, CancelDuringShadingHandsOverTheFinishedTiles) {
    Scene scene;
    spheres_scene(scene);
    RenderSettings s = tile_settings();
    s.outline.enabled = false;
    s.tile_size = 8;
    s.bounces = 1;
    s.indirect = IndirectEstimator::Path;
    s.bounce_samples = 256;  // slow enough that the cancel comes while tiles remain
    const RenderResult full = render(scene, s);
    Received got(s.width, s.height);
    std::size_t seen_before_cancel = 0;
    const TileProgress progress = got.progress();
    EXPECT_THROW(render(scene, s,
                        [&](double) {
                            if (got.tiles == 0) return true;  // shading has handed some tiles over: stop
                            seen_before_cancel = got.tiles;
                            return false;
                        },
                        progress),
                 Cancelled);
    EXPECT_GT(seen_before_cancel, 0u);
    EXPECT_GE(got.tiles, seen_before_cancel);  // the tiles in flight at the cancel came too
    EXPECT_LT(got.tiles, got.total);
    std::size_t covered = 0;
    for (std::size_t p = 0; p < full.image.size(); ++p) {
        ASSERT_LE(got.covered[p], 1);
        if (!got.covered[p]) continue;
        ++covered;
        ASSERT_TRUE(same_color(got.color[p], full.image[p])) << "pixel " << p;
    }
    EXPECT_GT(covered, 0u);
}

TEST(TileProgress, NoDeliveryWithoutACallback) {
    Scene scene;
    spheres_scene(scene);
    RenderSettings s = tile_settings();
    TileProgress none;
    TileCollector collector(none, nullptr, 10, 10, 4, 0, 0, 10, 10);
    EXPECT_FALSE(collector.enabled());
    EXPECT_FALSE(static_cast<bool>(collector.poll({})));  // no poll where there was none
    collector.finished(0, 0, 4, 4);
    collector.deliver_all();
    test::expect_same_pixels(render(scene, s), render(scene, s, {}, none));
}

}  // namespace
}  // namespace celbound
