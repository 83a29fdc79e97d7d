// Longer than 400 lines: one test suite of the frame renderer, sharing its small scenes.
// Whole render calls: a tiny scene, determinism across runs, threads and tiles, the empty scene,
// cancellation, settings validation and statistics.
#include "celbound/errors.hpp"
#include "celbound/render.hpp"

#include "render_checks.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <thread>
#include <vector>

namespace celbound {
namespace {

// A 2 x 2 quad at z = -5 facing the default camera, lit head-on by a sun of strength π (L = 1 + ambient).
void quad_scene(Scene& scene) {
    const auto q = scene.add_mesh(test::quad(-1, -1, 1, 1, -5));
    scene.add_instance(q, mat4(1.0f), 7, {});
    Light sun;
    sun.type = LightType::Sun;
    sun.energy = kPi;
    sun.direction = vec3(0, 0, -1);
    scene.add_light(sun);
    scene.set_camera(Camera{});
}

RenderSettings small_settings(int w = 48, int h = 32) {
    RenderSettings s;
    s.width = w;
    s.height = h;
    s.threads = 2;
    s.bounces = 0;
    return s;
}

std::size_t pixel(const RenderResult& r, int x, int y) { return static_cast<std::size_t>(y) * r.width + x; }

std::size_t hit_pixels(const RenderResult& r) {
    std::size_t n = 0;
    for (std::int32_t b : r.band) n += b >= 0;
    return n;
}

using test::same_bits;

void expect_identical(const RenderResult& a, const RenderResult& b) {
    EXPECT_EQ(a.width, b.width);
    EXPECT_EQ(a.height, b.height);
    test::expect_same_pixels(a, b);
    // Culled tiles depend on the tile size; the pixels they and the primary rays cover do not.
    EXPECT_EQ(a.stats.rays_primary + a.stats.pixels_culled, b.stats.rays_primary + b.stats.pixels_culled);
    EXPECT_EQ(a.stats.rays_shadow, b.stats.rays_shadow);
    EXPECT_EQ(a.stats.rays_bounce, b.stats.rays_bounce);
    EXPECT_EQ(a.stats.shading_invocations, b.stats.shading_invocations);
}

TEST(Render, TinySceneRenders) {
    Scene scene;
    quad_scene(scene);
    RenderSettings s = small_settings();
    s.prune.mode = PruningMode::Off;  // every hit pixel is shaded (none decided by a pruned node)
    const RenderResult r = render(scene, s);
    ASSERT_EQ(r.width, 48);
    ASSERT_EQ(r.height, 32);
    const std::size_t n = 48 * 32;
    ASSERT_EQ(r.image.size(), n);
    ASSERT_EQ(r.depth.size(), n);
    ASSERT_EQ(r.normal.size(), n);
    ASSERT_EQ(r.band.size(), n);
    ASSERT_EQ(r.outline.size(), n);
    ASSERT_EQ(r.object.size(), n);

    // The centre sees the lit quad: top band, base colour of the default material, depth 5, normal +Z.
    const std::size_t c = pixel(r, 24, 16);
    EXPECT_EQ(r.band[c], 1);
    EXPECT_EQ(r.object[c], 7);
    EXPECT_NEAR(r.depth[c], 5.0f, 1e-4f);
    EXPECT_NEAR(r.normal[c].z, 1.0f, 1e-6f);
    EXPECT_NEAR(r.image[c].x, 0.8f, 1e-6f);
    EXPECT_NEAR(r.image[c].y, 0.8f, 1e-6f);
    EXPECT_NEAR(r.image[c].z, 0.8f, 1e-6f);
    EXPECT_EQ(r.image[c].w, 1.0f);
    EXPECT_EQ(r.outline[c], 0.0f);
    // A corner sees the world colour.
    const std::size_t corner = pixel(r, 0, 0);
    EXPECT_EQ(r.band[corner], -1);
    EXPECT_EQ(r.object[corner], -1);
    EXPECT_TRUE(std::isinf(r.depth[corner]));
    EXPECT_EQ(r.normal[corner], vec3(0.0f));
    EXPECT_NEAR(r.image[corner].x, 0.05f, 1e-6f);
    EXPECT_EQ(r.image[corner].w, 1.0f);

    // The quad covers |x| < 1 / (5 · 0.36) of the half-width: count the pixels whose centre ray meets it.
    const CameraFrame f = make_camera_frame(scene.camera(), 48, 32);
    std::size_t expected_hits = 0;
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 48; ++x) {
            const Ray ray = primary_ray(f, static_cast<float>(x) + 0.5f, static_cast<float>(y) + 0.5f);
            const vec3 p = ray.origin + ray.direction * (5.0f / -ray.direction.z);
            const bool inside = std::abs(p.x) < 1.0f && std::abs(p.y) < 1.0f;
            expected_hits += inside;
            EXPECT_EQ(r.band[pixel(r, x, y)] >= 0, inside) << x << ", " << y;
            EXPECT_EQ(std::isfinite(r.depth[pixel(r, x, y)]), inside);
            EXPECT_EQ(r.object[pixel(r, x, y)] == 7, inside);
        }
    EXPECT_GT(expected_hits, 100u);

    // Statistics.
    EXPECT_EQ(r.stats.rays_primary + r.stats.pixels_culled, n);
    EXPECT_EQ(r.stats.shading_invocations, hit_pixels(r));
    EXPECT_EQ(r.stats.shading_invocations, expected_hits);
    EXPECT_EQ(r.stats.rays_bounce, 0u);
    EXPECT_EQ(r.stats.rays_shadow, expected_hits);  // one light, facing every hit pixel
    EXPECT_EQ(r.stats.triangles, 2u);
    EXPECT_EQ(r.stats.triangles_instanced, 2u);
    EXPECT_EQ(r.stats.triangles_degenerate, 0u);
    EXPECT_EQ(r.stats.bvh_nodes, scene.bvh_node_count());
    EXPECT_GE(r.stats.bvh_nodes, 2u);
    EXPECT_EQ(r.stats.threads, 2);
    EXPECT_GE(r.stats.time_total, 0.0);
    EXPECT_GT(r.stats.memory_bytes, 0u);

    // Outlines (1 px) lie on the quad's side of its silhouette and are drawn in the line colour.
    std::size_t lines = 0;
    for (std::size_t p = 0; p < n; ++p) {
        if (r.outline[p] == 0.0f) continue;
        ++lines;
        EXPECT_GE(r.band[p], 0) << "outline on background at " << p;
        EXPECT_EQ(r.image[p], vec4(0.0f, 0.0f, 0.0f, 1.0f));
    }
    EXPECT_GT(lines, 20u);

    // With pruning (the default) the picture is the same, and every hit pixel is either shaded or pruned.
    s.prune.mode = PruningMode::Exact;
    const RenderResult pruned = render(scene, s);
    EXPECT_TRUE(same_bits(pruned.image, r.image));
    EXPECT_EQ(pruned.stats.pixels_shaded, expected_hits);
    EXPECT_EQ(pruned.stats.shading_invocations + pruned.stats.pixels_pruned, expected_hits);
    EXPECT_EQ(pruned.stats.rays_primary + pruned.stats.pixels_culled, n);
}

TEST(Render, OutlinesCanBeTurnedOff) {
    Scene scene;
    quad_scene(scene);
    RenderSettings s = small_settings();
    s.outline.enabled = false;
    const RenderResult r = render(scene, s);
    for (std::size_t p = 0; p < r.outline.size(); ++p) {
        EXPECT_EQ(r.outline[p], 0.0f);
        if (r.band[p] == 1) {
            EXPECT_NEAR(r.image[p].x, 0.8f, 1e-6f);
        }
    }
}

TEST(Render, MaterialsPickTheBandColour) {
    Scene scene;
    quad_scene(scene);
    Material red;
    red.base_color = vec3(1, 0, 0);
    red.shade_color = vec3(0, 0, 1);
    scene.add_material(red);
    RenderSettings s = small_settings();
    s.outline.enabled = false;
    RenderResult r = render(scene, s);
    const std::size_t c = pixel(r, 24, 16);
    EXPECT_EQ(r.image[c], vec4(1, 0, 0, 1));
    // A sun from behind the quad leaves only the ambient light: band 0, the shade colour.
    Scene dark;
    const auto q = dark.add_mesh(test::quad(-1, -1, 1, 1, -5));
    dark.add_instance(q, mat4(1.0f), 0, {});
    dark.add_material(red);
    Light sun;
    sun.energy = kPi;
    sun.direction = vec3(0, 0, 1);
    dark.add_light(sun);
    r = render(dark, s);
    EXPECT_EQ(r.band[c], 0);
    EXPECT_EQ(r.image[c], vec4(0, 0, 1, 1));
}

// A slanted sun, a quad, and a small occluder that casts its shadow onto the quad's left part.
void shadow_scene(Scene& scene) {
    scene.add_instance(scene.add_mesh(test::quad(-1, -1, 1, 1, -5)), mat4(1.0f), 0, {});
    scene.add_instance(scene.add_mesh(test::quad(0.0f, -0.3f, 0.4f, 0.3f, -4)), mat4(1.0f), 1, {});
    Light sun;
    sun.energy = kPi;
    sun.direction = vec3(-1, 0, -1);  // towards the light: (1, 0, 1) / √2
    scene.add_light(sun);
}

TEST(Render, ShadowsDarkenWhatTheOccluderHides) {
    Scene scene;
    shadow_scene(scene);
    RenderSettings s = small_settings(96, 64);
    s.outline.enabled = false;
    const RenderResult lit = [&] {
        RenderSettings no = s;
        no.shadows = false;
        return render(scene, no);
    }();
    const RenderResult shadowed = render(scene, s);
    EXPECT_EQ(lit.stats.rays_shadow, 0u);
    {
        // Without visibility proofs every shaded pixel casts its shadow ray; with them (the default) the
        // occluder, which nothing shadows, is proven lit and its pixels cast none, with the same image.
        RenderSettings unproven = s;
        unproven.prove_visibility = false;
        const RenderResult r = render(scene, unproven);
        EXPECT_EQ(r.stats.rays_shadow, hit_pixels(r));
        EXPECT_TRUE(same_bits(r.image, shadowed.image));
        EXPECT_LT(shadowed.stats.rays_shadow, hit_pixels(shadowed));
        EXPECT_GT(shadowed.stats.nodes_proven_lit, 0u);
    }
    const CameraFrame f = make_camera_frame(scene.camera(), 96, 64);
    std::size_t dark = 0;
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 96; ++x) {
            const std::size_t p = pixel(shadowed, x, y);
            EXPECT_EQ(lit.band[p] >= 0, shadowed.band[p] >= 0);
            if (lit.band[p] < 0) continue;
            EXPECT_EQ(lit.band[p], 1) << "without shadows every surface facing the sun is lit";
            // Where the pixel's ray meets the big quad, and whether the sun's ray from there meets the occluder.
            const Ray ray = primary_ray(f, static_cast<float>(x) + 0.5f, static_cast<float>(y) + 0.5f);
            if (shadowed.object[p] != 0) continue;  // the occluder itself: lit from above
            const vec3 q = ray.origin + ray.direction * (5.0f / -ray.direction.z);
            const vec3 o = q + vec3(1, 0, 1);  // up to z = -4
            const bool in_shadow = o.x > 0.0f && o.x < 0.4f && std::abs(o.y) < 0.3f;
            const bool near_edge =
                std::abs(o.x) < 0.02f || std::abs(o.x - 0.4f) < 0.02f || std::abs(std::abs(o.y) - 0.3f) < 0.02f;
            if (!near_edge) {
                EXPECT_EQ(shadowed.band[p], in_shadow ? 0 : 1) << x << ", " << y;
            }
            dark += shadowed.band[p] == 0;
        }
    EXPECT_GT(dark, 30u);
}

// A richer scene for determinism: shared-vertex spheres, a floor, two lights, bounces and outlines.
void rich_scene(Scene& scene) {
    const auto sphere = scene.add_mesh(test::uv_sphere(1.0f, 24, 12));
    const auto floor = scene.add_mesh(test::grid(8, 1.0f, -4.0f));
    scene.add_instance(sphere, test::translate(vec3(-0.8f, 0, -6)), 1, {});
    scene.add_instance(sphere, test::translate(vec3(1.2f, 0.3f, -7)) * test::scale(vec3(0.6f, 1.2f, 0.6f)), 2, {1});
    scene.add_instance(floor, test::translate(vec3(0, -1.1f, -6)) * test::rotate(-kPi / 2, vec3(1, 0, 0)), 3, {});
    Material a;
    a.base_color = vec3(0.9f, 0.6f, 0.2f);
    Material b;
    b.base_color = vec3(0.2f, 0.5f, 0.9f);
    b.bands = 4;
    scene.add_material(a);
    scene.add_material(b);
    Light sun;
    sun.energy = 2.0f;
    sun.direction = vec3(0.4f, -1, -0.5f);
    scene.add_light(sun);
    Light point;
    point.type = LightType::Point;
    point.energy = 300.0f;
    point.position = vec3(2, 3, -3);
    scene.add_light(point);
    World w;
    w.color = vec3(0.1f, 0.12f, 0.15f);
    scene.set_world(w);
}

RenderSettings rich_settings() {
    RenderSettings s;
    s.width = 80;
    s.height = 60;
    s.bands = 3;
    s.bounces = 1;
    s.indirect = IndirectEstimator::Path;  // per-pixel bounce rays: the estimator with seeds and samples
    s.bounce_samples = 4;
    s.seed = 42;
    s.threads = 2;
    s.outline.width = 2.5f;
    return s;
}

TEST(Render, DeterministicAcrossRunsThreadsAndTiles) {
    Scene scene;
    rich_scene(scene);
    RenderSettings s = rich_settings();
    const RenderResult first = render(scene, s);
    EXPECT_GT(first.stats.rays_bounce, 0u);
    EXPECT_LE(first.stats.rays_bounce, 4u * hit_pixels(first));  // at most bounce_samples per shaded pixel
    EXPECT_EQ(first.stats.pixels_shaded, hit_pixels(first));
    EXPECT_EQ(first.stats.shading_invocations + first.stats.pixels_pruned, hit_pixels(first));
    EXPECT_GT(first.stats.rays_shadow, 0u);
    EXPECT_GT(hit_pixels(first), 500u);
    {
        SCOPED_TRACE("same settings again");
        expect_identical(first, render(scene, s));
    }
    {
        SCOPED_TRACE("threads = 1");
        s.threads = 1;
        expect_identical(first, render(scene, s));
    }
    {
        SCOPED_TRACE("threads = 3, tile_size = 7");
        s.threads = 3;
        s.tile_size = 7;
        expect_identical(first, render(scene, s));
    }
    {
        SCOPED_TRACE("a fresh scene");
        Scene again;
        rich_scene(again);
        expect_identical(first, render(again, rich_settings()));
    }
    // A different seed changes the bounce samples (but not what is visible).
    RenderSettings other = rich_settings();
    other.seed = 43;
    const RenderResult reseeded = render(scene, other);
    EXPECT_TRUE(same_bits(first.depth, reseeded.depth));
    EXPECT_TRUE(same_bits(first.object, reseeded.object));
}

// Renders of one scene on several threads at once, half with cone-split BVHs: the BVHs are rebuilt in
// place for a new cone weight, so a render of the other weight waits for those in flight (HierarchyHold).
// Each result equals the same render done alone (with the race, some differed or the process crashed).
TEST(Render, ConcurrentRendersOfBothConeSplitsEqualTheirRendersAlone) {
    Scene scene;
    rich_scene(scene);
    RenderSettings plain = rich_settings();
    plain.threads = 1;
    plain.width = 48;
    plain.height = 32;
    RenderSettings split = plain;
    split.prune.cone_split = true;
    const RenderResult alone[2] = {render(scene, plain), render(scene, split)};
    std::vector<RenderResult> results(8);
    std::vector<std::thread> threads;
    for (std::size_t i = 0; i < results.size(); ++i)
        threads.emplace_back([&, i] {
            for (int k = 0; k < 6; ++k) results[i] = render(scene, i % 2 == 0 ? plain : split);
        });
    for (std::thread& t : threads) t.join();
    for (std::size_t i = 0; i < results.size(); ++i) {
        SCOPED_TRACE(i % 2 == 0 ? "plain" : "cone split");
        expect_identical(alone[i % 2], results[i]);
    }
}

TEST(Render, ExactPruningIsBitIdenticalToNoPruning) {
    // The default contract (docs/architecture.md): with the same settings, pruning on gives the render with
    // pruning off.
    Scene scene;
    rich_scene(scene);
    Material stepped;
    stepped.base_color = vec3(0.7f);
    stepped.thresholds = {0.05f, 0.3f, 0.31f, 0.9f};
    scene.add_material(stepped);
    scene.add_instance(0u, test::translate(vec3(0.5f, 1.3f, -8)), 4, {2});
    std::uint64_t pruned_pixels = 0;
    struct Variant {
        Quantizer quantizer;
        bool shadows;
        int bounces;
    };
    for (const Variant v : {Variant{Quantizer::Uniform, true, 1}, Variant{Quantizer::Tau, true, 1},
                            Variant{Quantizer::Uniform, false, 0}, Variant{Quantizer::Tau, true, 0}}) {
        const Quantizer q = v.quantizer;
        RenderSettings base = rich_settings();
        base.quantizer = q;
        base.tau = 0.1f;
        base.shadows = v.shadows;
        base.bounces = v.bounces;
        RenderSettings off = base;
        off.prune.mode = PruningMode::Off;
        const RenderResult reference = render(scene, off);
        for (HierarchyKind kind : {HierarchyKind::Bvh, HierarchyKind::Octree})
            for (QueueOrder order : {QueueOrder::DepthFirst, QueueOrder::BestFirst})
                for (bool cone_split : {false, true}) {
                    SCOPED_TRACE(::testing::Message() << "quantizer " << static_cast<int>(q) << " shadows " << v.shadows
                                                      << " bounces " << v.bounces << " hierarchy "
                                                      << static_cast<int>(kind) << " order " << static_cast<int>(order)
                                                      << " cone_split " << cone_split);
                    RenderSettings s = base;
                    s.prune.mode = PruningMode::Exact;
                    s.prune.hierarchy.kind = kind;
                    s.prune.order = order;
                    s.prune.cone_split = cone_split;
                    const RenderResult r = render(scene, s);
                    EXPECT_TRUE(same_bits(r.image, reference.image)) << "image differs from the unpruned render";
                    EXPECT_TRUE(same_bits(r.band, reference.band)) << "bands differ from the unpruned render";
                    EXPECT_TRUE(same_bits(r.depth, reference.depth));
                    EXPECT_TRUE(same_bits(r.outline, reference.outline));
                    EXPECT_EQ(r.stats.pixels_shaded, reference.stats.pixels_shaded);
                    EXPECT_EQ(r.stats.shading_invocations + r.stats.pixels_pruned, r.stats.pixels_shaded);
                    pruned_pixels += r.stats.pixels_pruned;
                    EXPECT_LE(r.stats.rays_shadow + r.stats.rays_bounce,
                              reference.stats.rays_shadow + reference.stats.rays_bounce)
                        << "pruning must never cast more rays";
                }
    }
    EXPECT_GT(pruned_pixels, 0u) << "no variant pruned anything: the comparison above proves little";
}

TEST(Render, EmptySceneShowsTheBackground) {
    Scene scene;
    World w;
    w.color = vec3(0.2f, 0.3f, 0.4f);
    w.strength = 2.0f;
    scene.set_world(w);
    RenderSettings s = small_settings(17, 9);
    RenderResult r = render(scene, s);
    for (std::size_t p = 0; p < r.image.size(); ++p) {
        EXPECT_NEAR(r.image[p].x, 0.4f, 1e-6f);
        EXPECT_NEAR(r.image[p].y, 0.6f, 1e-6f);
        EXPECT_NEAR(r.image[p].z, 0.8f, 1e-6f);
        EXPECT_EQ(r.image[p].w, 1.0f);
        EXPECT_EQ(r.band[p], -1);
        EXPECT_EQ(r.object[p], -1);
        EXPECT_TRUE(std::isinf(r.depth[p]));
        EXPECT_EQ(r.outline[p], 0.0f);
    }
    EXPECT_EQ(r.stats.rays_primary + r.stats.pixels_culled, 17u * 9u);
    EXPECT_EQ(r.stats.shading_invocations, 0u);
    EXPECT_EQ(r.stats.rays_shadow, 0u);
    // A transparent film: alpha 0 (and no colour) everywhere the background shows.
    w.transparent = true;
    scene.set_world(w);
    r = render(scene, s);
    for (const vec4& px : r.image) EXPECT_EQ(px, vec4(0.0f));
    // A scene whose geometry is all out of view renders the same background.
    Scene away;
    away.set_world(w);
    away.add_instance(away.add_mesh(test::quad(-1, -1, 1, 1, 5)), mat4(1.0f), 0, {});  // behind the camera
    r = render(away, s);
    for (const vec4& px : r.image) EXPECT_EQ(px, vec4(0.0f));
    EXPECT_EQ(r.stats.shading_invocations, 0u);
}

// Enough work (many bounce samples) that every stage of it runs for well over the pool's 10 ms poll period.
void heavy_scene(Scene& scene, RenderSettings& s) {
    rich_scene(scene);
    s = rich_settings();
    s.width = 160;
    s.height = 120;
    s.bounce_samples = 512;
    s.tile_size = 8;  // small tiles: a cancel waits only for the tiles in flight
}

TEST(Render, PollReturningFalseThrowsCancelled) {
    Scene scene;
    RenderSettings s;
    heavy_scene(scene, s);
    int calls = 0;
    const auto start = std::chrono::steady_clock::now();
    EXPECT_THROW(render(scene, s, [&](double) {
        ++calls;
        return false;
    }),
                 Cancelled);
    EXPECT_GE(calls, 1);
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 5.0);
    // Cancelling during shading (past the visibility stage's share of the progress).
    EXPECT_THROW(render(scene, s, [&](double f) { return f < 0.25; }), Cancelled);
    // However short the render, a poll that always says no is asked before the work and cancels it.
    Scene tiny;
    quad_scene(tiny);
    EXPECT_THROW(render(tiny, small_settings(4, 3), [](double) { return false; }), Cancelled);
}

TEST(Render, PollSeesMonotoneProgressOnTheCallingThread) {
    Scene scene;
    rich_scene(scene);
    RenderSettings s = rich_settings();
    s.bounce_samples = 32;
    std::vector<double> fractions;
    bool other_thread = false;
    const auto caller = std::this_thread::get_id();
    const RenderResult r = render(scene, s, [&](double f) {
        fractions.push_back(f);
        other_thread = other_thread || std::this_thread::get_id() != caller;
        return true;
    });
    ASSERT_FALSE(fractions.empty());
    EXPECT_FALSE(other_thread);
    for (std::size_t i = 0; i < fractions.size(); ++i) {
        EXPECT_GE(fractions[i], 0.0);
        EXPECT_LE(fractions[i], 1.0);
        if (i > 0) {
            EXPECT_GE(fractions[i], fractions[i - 1]);
        }
    }
    EXPECT_EQ(fractions.back(), 1.0);
    EXPECT_GT(hit_pixels(r), 0u);
}

TEST(RenderSettingsValidation, RejectsWhatNoRenderCanHonour) {
    EXPECT_NO_THROW(validate(RenderSettings{}));
    auto rejects = [](auto change) {
        RenderSettings s;
        change(s);
        EXPECT_THROW(validate(s), InvalidArgument);
    };
    rejects([](RenderSettings& s) { s.width = 0; });
    rejects([](RenderSettings& s) { s.height = 0; });
    rejects([](RenderSettings& s) { s.width = -4; });
    rejects([](RenderSettings& s) { s.width = 70000; });
    rejects([](RenderSettings& s) { s.bands = 0; });
    rejects([](RenderSettings& s) { s.bands = -1; });
    rejects([](RenderSettings& s) { s.tau = 0.0f; });
    rejects([](RenderSettings& s) { s.tau = -0.1f; });
    rejects([](RenderSettings& s) { s.tau = std::numeric_limits<float>::quiet_NaN(); });
    rejects([](RenderSettings& s) { s.bounces = 2; });
    rejects([](RenderSettings& s) { s.bounces = -1; });
    rejects([](RenderSettings& s) { s.bounce_samples = -1; });
    rejects([](RenderSettings& s) { s.threads = -1; });
    rejects([](RenderSettings& s) { s.tile_size = 0; });
    rejects([](RenderSettings& s) { s.outline.width = -1.0f; });
    rejects([](RenderSettings& s) { s.outline.color = vec3(std::numeric_limits<float>::quiet_NaN()); });
    // render() validates before it does anything.
    Scene scene;
    RenderSettings bad;
    bad.bands = 0;
    EXPECT_THROW(render(scene, bad), InvalidArgument);
}

TEST(Render, StatisticsCountInstancesAndDegenerates) {
    Scene scene;
    quad_scene(scene);
    MeshData d = test::quad(-1, -1, 1, 1, -6);
    d.triangles.push_back(uvec3(0, 1, 1));  // degenerate
    const auto m = scene.add_mesh(d);
    scene.add_instance(m, test::translate(vec3(3, 0, 0)), 8, {});
    scene.add_instance(m, test::translate(vec3(-3, 0, 0)), 9, {});
    const RenderResult r = render(scene, small_settings());
    EXPECT_EQ(r.stats.triangles, 2u + 3u);
    EXPECT_EQ(r.stats.triangles_instanced, 2u + 3u + 3u);
    EXPECT_EQ(r.stats.triangles_degenerate, 1u);
    EXPECT_EQ(r.stats.shading_invocations + r.stats.pixels_pruned, hit_pixels(r));
    EXPECT_EQ(r.stats.rays_primary + r.stats.pixels_culled, 48u * 32u);
}

TEST(Render, BouncesWithoutLights) {
    // Bounce samples in a scene without lights (no per-light terms at all) on a soft band edge, which the
    // bounds never decide: the branch and bound reaches its bounce samples; the sanitizer build checks the
    // accesses to the empty per-light arrays.
    Scene scene;
    Material soft;
    soft.softness = 1.0f;  // a ramp over [0, 1] around the band edge at 0.5: ambient 0.05 lies on it
    const auto m = scene.add_material(soft);
    scene.add_instance(scene.add_mesh(test::uv_sphere(1.0f, 16, 8)), test::translate(vec3(0, 0, -4)), 0, {m});
    scene.set_camera(Camera{});
    RenderSettings s = small_settings();
    s.bounces = 1;
    s.indirect = IndirectEstimator::Path;
    s.bounce_samples = 4;
    RenderSettings off = s;
    off.prune.mode = PruningMode::Off;
    const RenderResult exact = render(scene, s);
    EXPECT_GT(exact.stats.pixels_bounce_rays, 0u);
    EXPECT_TRUE(same_bits(exact.image, render(scene, off).image));
}

}  // namespace
TEST(Render, PerLightBandsOfTinyTauSaturate) {
    // Three lights at τ = 1e-38: each band index is near INT32_MAX / 2, and their sum must not overflow.
    Scene scene;
    MeshData d;
    d.positions = {{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}};
    d.triangles = {uvec3(0, 1, 2), uvec3(0, 2, 3)};
    scene.add_instance(scene.add_mesh(std::move(d)), mat4(1.0f), -1, {});
    for (int k = 0; k < 3; ++k) {
        Light l;
        l.energy = 3.0f;
        scene.add_light(l);
    }
    Camera c;
    c.camera_to_world = glm::translate(mat4(1.0f), vec3(0, 0, 4));
    scene.set_camera(c);
    RenderSettings s;
    s.width = s.height = 8;
    s.quantizer = Quantizer::Tau;
    s.tau = 1e-38f;
    s.per_light_bands = true;
    s.bounces = 0;
    const RenderResult r = render(scene, s);
    const std::int32_t centre = r.band[4 * 8 + 4];
    EXPECT_EQ(centre, std::numeric_limits<std::int32_t>::max());
}

TEST(Render, AMovedInstanceRendersAsOneBuiltThere) {
    // set_instance_transform rebuilds the top level only, and the caches keyed on the content (node
    // results, the irradiance cache, proofs) start again: the same bits as a scene built with it there.
    const mat4 there = test::translate(vec3(0.3f, 0.8f, -6.5f)) * test::scale(vec3(0.8f));
    for (const PruningMode mode : {PruningMode::Off, PruningMode::Exact}) {
        SCOPED_TRACE(static_cast<int>(mode));
        RenderSettings s = rich_settings();
        s.prune.mode = mode;
        Scene moved;
        rich_scene(moved);
        const RenderResult before = render(moved, s);  // builds every BVH and fills the caches
        const std::size_t nodes = moved.bvh_node_count();
        moved.set_instance_transform(1, there);
        EXPECT_EQ(moved.prepare(s.prune.cone_split ? 1.0f : 0.0f).meshes_built, 0u);  // the mesh BVHs stay
        EXPECT_EQ(moved.bvh_node_count(), nodes);
        const RenderResult after = render(moved, s);
        Scene fresh;
        rich_scene(fresh);
        fresh.set_instance_transform(1, there);
        expect_identical(after, render(fresh, s));
        EXPECT_NE(before.image, after.image);
    }
    {
        SCOPED_TRACE("another mesh");
        RenderSettings s = rich_settings();
        Scene edited;
        rich_scene(edited);
        render(edited, s);
        edited.set_instance_mesh(0, edited.add_mesh(test::uv_sphere(0.7f, 12, 6)));
        Scene fresh;
        fresh.add_mesh(test::uv_sphere(0.7f, 12, 6));  // mesh ids as in `edited` do not matter to the image
        rich_scene(fresh);
        fresh.set_instance_mesh(0, 0);
        expect_identical(render(edited, s), render(fresh, s));
        EXPECT_THROW(edited.set_instance_mesh(0, 9), InvalidArgument);
        EXPECT_THROW(edited.set_instance_mesh(9, 0), InvalidArgument);
    }
    Scene scene;
    rich_scene(scene);
    mat4 nan(1.0f);
    nan[3][0] = std::numeric_limits<float>::quiet_NaN();
    EXPECT_THROW(scene.set_instance_transform(1, nan), InvalidArgument);
    EXPECT_THROW(scene.set_instance_transform(1, mat4(0.0f)), InvalidArgument);
    EXPECT_THROW(scene.set_instance_transform(3, mat4(1.0f)), InvalidArgument);
    EXPECT_EQ(scene.instances()[1].object_to_world, test::translate(vec3(1.2f, 0.3f, -7)) * test::scale(vec3(0.6f, 1.2f, 0.6f)));
}

}  // namespace celbound
