// The visibility rasterizer (raster/visibility_raster.hpp) against traced primary rays: per pixel the same
// instance and triangle on >= 99.9% of pixels (and on every pixel it calls sure), renders with
// visibility = raster bit-identical to visibility = rays, and the same bits for every thread count and tile
// size. Random soups, instanced meshes under random transforms (mirrors and shears included), perspective,
// shifted, orthographic and matrix cameras, near/far clipping, regions.
#include "celbound/render.hpp"
#include "raster/visibility_raster.hpp"

#include "render_checks.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>

#include <cstring>
#include <random>
#include <string>
#include <vector>

namespace celbound {
namespace {

using test::random_in_box;
using test::random_unit;
using test::rotate;
using test::scale;
using test::translate;
using test::look_at;

// Random soups and meshes instanced under random rotations, non-uniform and mirroring scales and shears,
// overlapping, with a floor that reaches behind the camera (it crosses the near plane) and two coincident
// instances (exact depth ties).
void random_scene(Scene& scene, std::uint32_t seed, bool with_hull = false) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    Material m;
    m.hull = with_hull;
    m.hull_color = vec3(1, 0, 0);
    scene.add_material(m);
    scene.add_material(Material{});
    const auto soup = scene.add_mesh(test::random_soup(rng, 400, -1.5f, 1.5f, 0.5f));
    const auto sphere = scene.add_mesh(test::uv_sphere(1.0f, 24, 12));
    const auto grid = scene.add_mesh(test::grid(12, 0.25f, -1.5f, 0.05f, seed));
    const auto floor = scene.add_mesh(test::quad(-40, -40, 40, 40, -2.5f));
    scene.add_instance(floor, mat4(1.0f), 0, {1});
    std::int32_t id = 1;
    for (int i = 0; i < 24; ++i) {
        mat4 shear(1.0f);
        shear[1][0] = 0.5f * u(rng);
        shear[2][1] = 0.5f * u(rng);
        const vec3 s(u(rng) < 0.0f ? -1.0f : 1.0f, 0.5f + 0.5f * (u(rng) + 1.0f), u(rng) < -0.5f ? -0.7f : 0.8f);
        const mat4 xf = translate(random_in_box(rng, vec3(-4, -4, -2), vec3(4, 4, 2))) *
                        rotate(3.0f * u(rng), random_unit(rng)) * shear * scale(s);
        const std::uint32_t mesh = i % 3 == 0 ? soup : i % 3 == 1 ? sphere : grid;
        scene.add_instance(mesh, xf, id++, {static_cast<std::uint32_t>(i % 2)});
    }
    scene.add_instance(grid, translate(vec3(0, 0, 1)), id++, {1});
    scene.add_instance(grid, translate(vec3(0, 0, 1)), id++, {1});  // the same place: every hit there ties
    scene.prepare();
}

std::vector<Camera> cameras() {
    std::vector<Camera> out;
    Camera persp;
    persp.camera_to_world = look_at(vec3(8, -6, 4), vec3(0.0f));
    out.push_back(persp);
    Camera shifted = persp;
    shifted.shift_x = 0.2f;
    shifted.shift_y = -0.15f;
    shifted.lens = 35.0f;
    shifted.clip_start = 0.5f;
    shifted.clip_end = 12.0f;  // cuts through the scene
    out.push_back(shifted);
    Camera inside;  // among the instances, near plane cutting triangles
    inside.camera_to_world = look_at(vec3(1.0f, -1.0f, 0.3f), vec3(-3, 2, -0.5f));
    inside.clip_start = 0.3f;
    inside.lens = 20.0f;
    out.push_back(inside);
    Camera ortho;
    ortho.type = ProjectionType::Orthographic;
    ortho.camera_to_world = look_at(vec3(9, -7, 6), vec3(0.0f));
    ortho.ortho_scale = 13.0f;
    ortho.clip_start = 0.0f;
    ortho.clip_end = 30.0f;
    out.push_back(ortho);
    Camera matrices;
    matrices.type = ProjectionType::Matrices;
    matrices.view = glm::lookAt(vec3(-7, -8, 5), vec3(0.0f), vec3(0, 0, 1));
    matrices.projection = glm::perspective(0.9f, 160.0f / 100.0f, 0.2f, 60.0f);
    out.push_back(matrices);
    Camera matrices_ortho = matrices;
    matrices_ortho.projection = glm::ortho(-7.0f, 7.0f, -4.5f, 4.5f, 1.0f, 40.0f);
    out.push_back(matrices_ortho);
    return out;
}

const std::string kCameraNames[] = {"perspective", "shifted+clipped", "inside", "orthographic", "matrices",
                                    "matrices-ortho"};

TEST(Raster, AgreesWithTracedRaysPerPixel) {
    ThreadPool pool(2);
    const int width = 160, height = 100;
    std::size_t total = 0, differing = 0, unsure = 0;
    for (std::uint32_t seed = 1; seed <= 3; ++seed) {
        Scene scene;
        random_scene(scene, seed);
        const std::vector<Camera> cams = cameras();
        for (std::size_t c = 0; c < cams.size(); ++c) {
            const CameraFrame frame = make_camera_frame(validated(cams[c]), width, height);
            for (const raster::PixelRect region : {raster::PixelRect{0, 0, width, height}, raster::PixelRect{23, 9, 131, 77}}) {
                const raster::VisibilityImage img = raster::rasterize_region(scene, frame, region, 32, pool);
                const int w = region.x1 - region.x0;
                for (int y = region.y0; y < region.y1; ++y)
                    for (int x = region.x0; x < region.x1; ++x) {
                        const std::size_t p = static_cast<std::size_t>(y - region.y0) * static_cast<std::size_t>(w) +
                                              static_cast<std::size_t>(x - region.x0);
                        Hit hit;
                        scene.closest_hit(primary_ray(frame, static_cast<float>(x) + 0.5f, static_cast<float>(y) + 0.5f), hit);
                        const bool same = img.instance[p] == hit.instance && (!hit.found() || img.triangle[p] == hit.triangle);
                        ++total;
                        if (!same) ++differing;
                        if (!img.sure[p]) ++unsure;
                        // What the rasterizer is sure of, it has right.
                        if (img.sure[p]) {
                            ASSERT_TRUE(same) << kCameraNames[c] << " seed " << seed << " pixel " << x << ", " << y
                                              << ": raster " << img.instance[p] << "/" << img.triangle[p] << ", ray "
                                              << hit.instance << "/" << hit.triangle;
                        }
                    }
            }
        }
    }
    const double agree = 1.0 - static_cast<double>(differing) / static_cast<double>(total);
    std::printf("raster vs rays: %zu pixels, %zu differ (agreement %.5f), %zu not sure (%.3f%%)\n", total, differing,
                agree, unsure, 100.0 * static_cast<double>(unsure) / static_cast<double>(total));
    EXPECT_GE(agree, 0.999);
    // Small images of dense soups, and two coincident instances whose every pixel ties: many edges per pixel.
    EXPECT_LT(static_cast<double>(unsure) / static_cast<double>(total), 0.15);
}

TEST(Raster, SameBitsForEveryThreadCountAndTileSize) {
    Scene scene;
    random_scene(scene, 7);
    for (const Camera& camera : cameras()) {
        const CameraFrame frame = make_camera_frame(validated(camera), 150, 90);
        const raster::PixelRect region{5, 3, 147, 88};
        ThreadPool one(1);
        const raster::VisibilityImage ref = raster::rasterize_region(scene, frame, region, 32, one);
        for (const int threads : {1, 2})
            for (const int tile : {8, 13, 32, 64}) {
                ThreadPool pool(threads);
                const raster::VisibilityImage img = raster::rasterize_region(scene, frame, region, tile, pool);
                EXPECT_EQ(img.instance, ref.instance) << threads << " threads, tile " << tile;
                EXPECT_EQ(img.triangle, ref.triangle) << threads << " threads, tile " << tile;
                EXPECT_EQ(img.sure, ref.sure) << threads << " threads, tile " << tile;
            }
    }
}

TEST(Raster, RendersAreBitIdenticalToRays) {
    for (std::uint32_t seed = 1; seed <= 2; ++seed) {
        Scene scene;
        random_scene(scene, seed, /*with_hull=*/seed == 2);
        Light sun;
        sun.type = LightType::Sun;
        sun.energy = 3.0f;
        sun.direction = glm::normalize(vec3(0.3f, 0.5f, -1.0f));
        scene.add_light(sun);
        const std::vector<Camera> cams = cameras();
        for (std::size_t c = 0; c < cams.size(); ++c) {
            scene.set_camera(cams[c]);
            RenderSettings s;
            s.width = 160;
            s.height = 100;
            s.bounces = 0;
            s.threads = 2;
            s.tile_size = c % 2 ? 16 : 32;
            s.prune.mode = c % 3 == 0 ? PruningMode::Exact : PruningMode::Off;
            s.antialias = c == 1 ? 2 : 0;
            if (c == 2) s.region_x0 = 31, s.region_y0 = 17, s.region_x1 = 140, s.region_y1 = 83;
            RenderSettings r = s;
            r.visibility = Visibility::Raster;
            const RenderResult rays = render(scene, s);
            const RenderResult raster = render(scene, r);
            SCOPED_TRACE(kCameraNames[c] + " seed " + std::to_string(seed));
            test::expect_same_pixels(rays, raster);
            EXPECT_EQ(rays.stats.rays_primary, raster.stats.rays_primary);
            EXPECT_GT(raster.stats.raster_triangles, 0u);
            EXPECT_LT(raster.stats.pixels_raster_fallback, raster.stats.rays_primary / 4);
            EXPECT_EQ(rays.stats.pixels_raster_fallback, 0u);
        }
    }
}

// Where a traced ray's own rounding exceeds the edge slack, the rasterizer leaves the triangle to rays: a
// camera 50 km out with a 350 m lens (a pixel spans 3e-7 rad, some five float roundings), and a sphere turned
// about a scale of 9.2e-4 (near the ray amplification's limit, 1000). Both found by QA: traced rays met the
// sphere at silhouette pixels that the rasterizer called sure background.
TEST(Raster, RaysRoundingBeyondTheSlackIsLeftToRays) {
    const mat4 turn = rotate(0.6f, glm::normalize(vec3(1, 2, 3)));
    const mat4 squashed = turn * scale(vec3(9.2e-4f, 1.0f, 1.0f)) * rotate(0.9f, glm::normalize(vec3(3, -1, 2)));
    std::mt19937 rng(7);
    int fallback_renders = 0;
    for (int view = 0; view < 24; ++view) {
        const bool far = view % 2 == 0;
        Scene scene;
        const auto sphere = scene.add_mesh(test::uv_sphere(1.0f, 12, 6));
        const auto id = scene.add_instance(sphere, far ? mat4(1.0f) : squashed, 0, {});
        Light sun;
        sun.type = LightType::Sun;
        sun.direction = glm::normalize(vec3(0.3f, 0.5f, -1.0f));
        scene.add_light(sun);
        Camera camera;
        camera.camera_to_world = look_at(random_unit(rng) * (far ? 5e4f : 6.0f), vec3(0.0f));
        camera.lens = far ? 3.5e5f : 50.0f;
        camera.clip_start = far ? 1.0f : 0.1f;
        camera.clip_end = 1e7f;
        scene.set_camera(camera);
        scene.prepare();
        SCOPED_TRACE((far ? "far narrow camera, view " : "amplifying instance, view ") + std::to_string(view));
        EXPECT_LE(scene.instances()[id].ray_amplification, 1000.0);
        RenderSettings s;
        s.width = far ? 64 : 160;
        s.height = far ? 48 : 120;
        s.bounces = 0;
        s.shadows = false;
        s.threads = 1;
        RenderSettings r = s;
        r.visibility = Visibility::Raster;
        const RenderResult rays = render(scene, s);
        const RenderResult raster = render(scene, r);
        test::expect_same_pixels(rays, raster);
        fallback_renders += raster.stats.pixels_raster_fallback > 0;
    }
    EXPECT_EQ(fallback_renders, 24);
}

// A quad of two triangles, one vertex 1e20 to 6.5e32 away, whose long edges still cross the frame (the
// fuzzer's): an edge's offset taken through that far vertex, or a near-plane crossing interpolated from it,
// kept its size as rounding error, and pixels the rasterizer called sure background were the quad's.
TEST(Raster, EdgesOfAFarVertexStayInPlace) {
    for (const float far : {1e20f, 6.49037107e32f}) {
        MeshData quad;
        quad.positions = {{-2, -2, 0}, {2, -2, 0}, {2, 2, 0}, {-2, far, 0}};
        quad.triangles = {{0, 1, 2}, {0, 2, 3}};
        Scene scene;
        const auto mesh = scene.add_mesh(quad);
        Light sun;
        sun.type = LightType::Sun;
        sun.direction = vec3(0.0f, 0.0f, -1.0f);
        scene.add_light(sun);
        mat4 skew(1.0f);  // row-major (-0.25 -0.98 0 0; -0.24 1.0 0 0; 0 0 -0.81 -4)
        skew[0] = vec4(-0.250065476f, -0.244882151f, 0.0f, 0.0f);
        skew[1] = vec4(-0.979528606f, 1.0002619f, 0.0f, 0.0f);
        skew[2] = vec4(0.0f, 0.0f, -0.809017003f, 0.0f);
        skew[3] = vec4(0.0f, 0.0f, -4.0f, 1.0f);
        scene.add_instance(mesh, skew, -1, {});
        scene.add_instance(mesh, translate(vec3(0.0f, 0.0f, -4.0f)), -1, {});
        scene.add_instance(mesh, mat4(1.0f), -1, {});
        Camera matrices;  // an orthographic projection, looking at the quads from above and aside
        matrices.type = ProjectionType::Matrices;
        matrices.view = glm::transpose(mat4(-0.773282528f, -0.634061456f, 1.49011576e-08f, 2.56840301f,  //
                                            0.387869686f, -0.473034382f, 0.791072309f, -1.28828073f,  //
                                            -0.501588523f, 0.611722529f, 0.611722589f, -8.27860546f,  //
                                            0.0f, 0.0f, 0.0f, 1.0f));
        matrices.projection = glm::transpose(mat4(0.128642291f, 0.0f, 0.0f, 0.0f, 0.0f, 0.128642291f, 0.0f, 0.0f,  //
                                                  0.0f, 0.0f, -0.00258140173f, -1.00200665f, 0.0f, 0.0f, 0.0f, 1.0f));
        for (const Camera& camera : {Camera{}, matrices}) {
            scene.set_camera(camera);
            RenderSettings s;
            s.width = 15;
            s.height = 4;
            s.bounces = 0;
            s.outline.enabled = false;
            RenderSettings r = s;
            r.visibility = Visibility::Raster;
            SCOPED_TRACE(std::string(camera.type == ProjectionType::Matrices ? "matrices" : "perspective") +
                         ", far vertex at " + std::to_string(far));
            test::expect_same_pixels(render(scene, s), render(scene, r));
        }
    }
}

TEST(Raster, EmptySceneAndBackground) {
    Scene scene;
    scene.set_camera(Camera{});
    RenderSettings s;
    s.width = 40;
    s.height = 30;
    s.visibility = Visibility::Raster;
    const RenderResult r = render(scene, s);
    RenderSettings rays = s;
    rays.visibility = Visibility::Rays;
    test::expect_same_pixels(r, render(scene, rays));
    EXPECT_EQ(r.stats.raster_triangles, 0u);
}

}  // namespace
}  // namespace celbound
