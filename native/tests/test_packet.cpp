// Longer than 400 lines: one test suite of the packet kernels, sharing its random scenes and cameras.
// Ray packets (packet.hpp) against Scene::closest_hit, bit for bit, with every kernel this machine runs:
// random instanced scenes (mirrored, non-uniformly scaled, sheared transforms), perspective, orthographic and
// matrix cameras, rays on shared edges and vertices, exact ties, partial and incoherent packets, empty scenes;
// and renders with packets on and off.
#include "celbound/errors.hpp"
#include "celbound/render.hpp"
#include "scene/packet.hpp"

#include "render_checks.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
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
using test::look_at;
using test::translate;

std::vector<PacketKernel> kernels() {
    std::vector<PacketKernel> ks;
    for (PacketKernel k : {PacketKernel::Best, PacketKernel::Avx2, PacketKernel::Sse2, PacketKernel::Portable})
        if (packet_kernel_available(k)) ks.push_back(k);
    return ks;
}

const char* name(PacketKernel k) {
    switch (k) {
    case PacketKernel::Best: return "best";
    case PacketKernel::Avx2: return "avx2";
    case PacketKernel::Sse2: return "sse2";
    case PacketKernel::Portable: return "portable";
    }
    return "?";
}

bool same_hit(const Hit& a, const Hit& b) { return std::memcmp(&a, &b, sizeof(Hit)) == 0; }

std::string describe(const Ray& r, const Hit& got, const Hit& want) {
    auto hit = [](const Hit& h) {
        return "(instance " + std::to_string(h.instance) + ", triangle " + std::to_string(h.triangle) + ", leaf " +
               std::to_string(h.leaf) + ", t " + std::to_string(h.t) + ", b " + std::to_string(h.b1) + " " +
               std::to_string(h.b2) + ")";
    };
    return "ray from (" + std::to_string(r.origin.x) + ", " + std::to_string(r.origin.y) + ", " +
           std::to_string(r.origin.z) + ") dir (" + std::to_string(r.direction.x) + ", " +
           std::to_string(r.direction.y) + ", " + std::to_string(r.direction.z) + "): packet " + hit(got) +
           ", closest_hit " + hit(want);
}

// Traces `rays` in packets of `size` with every kernel and compares each hit with closest_hit's, and each
// occlusion with any_hit's. Returns the number of rays that hit.
int expect_packets_match(const Scene& scene, const std::vector<Ray>& rays, std::size_t size = kMaxPacketRays) {
    std::vector<Hit> want(rays.size());
    std::vector<std::uint8_t> want_occluded(rays.size());
    int hits = 0;
    for (std::size_t i = 0; i < rays.size(); ++i) {
        hits += scene.closest_hit(rays[i], want[i]);
        want_occluded[i] = scene.any_hit(rays[i]) ? 1 : 0;
    }
    for (PacketKernel k : kernels()) {
        int failures = 0;
        for (std::size_t first = 0; first < rays.size() && failures < 5; first += size) {
            const std::size_t n = std::min(size, rays.size() - first);
            const std::span<const Ray> packet(rays.data() + first, n);
            std::vector<Hit> got(n);
            closest_hits(scene, packet, got, k);
            std::vector<std::uint8_t> occluded(n, 7);
            any_hits(scene, packet, occluded, k);
            for (std::size_t i = 0; i < n; ++i) {
                if (!same_hit(got[i], want[first + i])) {
                    ADD_FAILURE() << name(k) << " kernel, ray " << first + i << ": "
                                  << describe(rays[first + i], got[i], want[first + i]);
                    ++failures;
                }
                if (occluded[i] != want_occluded[first + i]) {
                    ADD_FAILURE() << name(k) << " kernel, ray " << first + i << ": any_hits says "
                                  << int{occluded[i]} << ", any_hit " << int{want_occluded[first + i]};
                    ++failures;
                }
            }
        }
    }
    return hits;
}

// The primary rays of a width x height image in blocks of bw x bh pixels, block after block (the order
// the renderer traces them in).
std::vector<Ray> block_rays(const Camera& camera, int width, int height, int bw = 8, int bh = 8) {
    const CameraFrame f = make_camera_frame(validated(camera), width, height);
    std::vector<Ray> rays;
    for (int by = 0; by < height; by += bh)
        for (int bx = 0; bx < width; bx += bw)
            for (int y = by; y < std::min(height, by + bh); ++y)
                for (int x = bx; x < std::min(width, bx + bw); ++x)
                    rays.push_back(primary_ray(f, static_cast<float>(x) + 0.5f, static_cast<float>(y) + 0.5f));
    return rays;
}

// Meshes instanced with rotations, non-uniform and mirroring scales and a shear, some overlapping; with
// `shadowless_thirds`, every third instance casts no shadows.
void instanced_scene(Scene& scene, std::uint32_t seed, bool shadowless_thirds = false) {
    std::mt19937 rng(seed);
    auto add_instance = [&](std::uint32_t mesh, const mat4& m, std::int32_t id, std::vector<std::uint32_t> map) {
        ObjectOptions o;
        o.casts_shadows = !(shadowless_thirds && id % 3 == 0);
        scene.add_instance(mesh, m, id, std::move(map), o);
    };
    const auto soup = scene.add_mesh(test::random_soup(rng, 300, -1.5f, 1.5f, 0.5f));
    const auto sphere = scene.add_mesh(test::uv_sphere(1.0f, 24, 12));
    const auto grid = scene.add_mesh(test::grid(12, 0.25f, -1.5f, 0.05f, seed));
    mat4 shear(1.0f);
    shear[1][0] = 0.6f;
    shear[2][1] = -0.3f;
    add_instance(soup, rotate(0.7f, glm::normalize(vec3(1, 2, 3))), 0, {});
    add_instance(sphere, translate(vec3(2.5f, 1, -0.5f)) * scale(vec3(1.0f, 2.0f, 0.5f)), 1, {});
    const mat4 mirrored = translate(vec3(-2, 1, 0.5f)) * rotate(-0.4f, vec3(1, 0, 0)) * scale(vec3(-1, 1.5f, 2));
    add_instance(grid, mirrored, 2, {});
    add_instance(sphere, translate(vec3(-1, -2.5f, 1)) * shear * scale(vec3(0.7f, -1.2f, 1.0f)), 3, {});
    const mat4 squashed = translate(vec3(1.5f, -1.5f, 1.5f)) * rotate(2.5f, vec3(0, 1, 0)) * scale(vec3(2, 0.5f, -1));
    add_instance(soup, squashed, 4, {});
    add_instance(grid, mat4(1.0f), 5, {});
    add_instance(grid, mat4(1.0f), 6, {});  // the same place as 5: every hit there ties
    for (int i = 0; i < 40; ++i)
        add_instance(sphere, translate(random_in_box(rng, vec3(-4, -4, -2), vec3(4, 4, 2))) *
                                       rotate(static_cast<float>(i), random_unit(rng)) * scale(vec3(0.3f, 0.2f, 0.4f)),
                           7 + i, {});
    scene.prepare();
}

TEST(Packet, KernelsAreReported) {
    EXPECT_TRUE(packet_kernel_available(PacketKernel::Best));
    EXPECT_TRUE(packet_kernel_available(PacketKernel::Portable));
    EXPECT_TRUE(packet_kernel_available(best_packet_kernel()));
    EXPECT_NE(best_packet_kernel(), PacketKernel::Best);
#if (defined(__x86_64__) || defined(_M_X64)) && !defined(CELBOUND_PORTABLE_LANES)
    EXPECT_TRUE(packet_kernel_available(PacketKernel::Sse2));
#endif
}

TEST(Packet, RejectsOversizedPackets) {
    Scene scene;
    scene.prepare();
    std::vector<Ray> rays(kMaxPacketRays + 1);
    std::vector<Hit> hits(rays.size());
    EXPECT_THROW(closest_hits(scene, rays, hits), InvalidArgument);
    std::vector<Hit> fewer(3);
    EXPECT_THROW(closest_hits(scene, std::span<const Ray>(rays.data(), 4), fewer), InvalidArgument);
    std::vector<std::uint8_t> occluded(rays.size());
    EXPECT_THROW(any_hits(scene, rays, occluded), InvalidArgument);
    EXPECT_THROW(any_hits(scene, std::span<const Ray>(rays.data(), 4), std::span<std::uint8_t>(occluded.data(), 3)),
                 InvalidArgument);
}

TEST(Packet, ShadowRaysOfNeighbouringPoints) {
    // The renderer's shadow packets: from the surface points of an 8 x 8 block of pixels towards a sun
    // (parallel rays, t_max = inf) and towards a point light (converging rays, finite t_max), over instances
    // some of which cast no shadows (any_hit skips those, so must the packets).
    Scene scene;
    instanced_scene(scene, 11, true);
    Camera c;
    c.camera_to_world = look_at(vec3(8, -7, 6), vec3(0.0f));
    const std::vector<Ray> primary = block_rays(c, 96, 64);
    const vec3 sun = glm::normalize(vec3(0.4f, -0.3f, 1.0f));
    const vec3 lamp(1.0f, -2.0f, 3.5f);
    std::vector<Ray> to_sun, to_lamp;
    for (const Ray& r : primary) {
        Hit hit;
        if (!scene.closest_hit(r, hit)) continue;
        const vec3 p = r.origin + r.direction * hit.t;
        Ray s;
        s.origin = p + 1e-4f * sun;
        s.direction = sun;
        to_sun.push_back(s);
        const vec3 d = lamp - p;
        s.origin = p;
        s.direction = glm::normalize(d);
        s.t_min = 1e-4f;
        s.t_max = glm::length(d) * (1.0f - 1e-4f);
        to_lamp.push_back(s);
    }
    expect_packets_match(scene, to_sun);
    expect_packets_match(scene, to_lamp);
    auto occluded_count = [&](const std::vector<Ray>& rays) {
        return std::count_if(rays.begin(), rays.end(), [&](const Ray& r) { return scene.any_hit(r); });
    };
    // Both kinds of ray, lit and shadowed, in numbers.
    for (const auto* rays : {&to_sun, &to_lamp}) {
        EXPECT_GT(occluded_count(*rays), 100);
        EXPECT_GT(static_cast<long>(rays->size()) - occluded_count(*rays), 100);
    }
}

TEST(Packet, PerspectiveCameraOverInstances) {
    Scene scene;
    instanced_scene(scene, 1);
    for (const vec3& eye : {vec3(0, -9, 3), vec3(7, 6, -4), vec3(0.1f, 0.2f, 9.0f), vec3(0.3f, -0.2f, 0.1f)}) {
        Camera c;
        c.camera_to_world = look_at(eye, vec3(0.0f));
        c.lens = 30.0f;
        const std::vector<Ray> rays = block_rays(c, 96, 64);
        EXPECT_GT(expect_packets_match(scene, rays), 400) << "eye " << eye.x << ", " << eye.y << ", " << eye.z;
    }
}

TEST(Packet, OrthographicAndMatrixCameras) {
    Scene scene;
    instanced_scene(scene, 2);
    Camera ortho;
    ortho.type = ProjectionType::Orthographic;
    ortho.camera_to_world = look_at(vec3(3, -8, 4), vec3(0.0f));
    ortho.ortho_scale = 9.0f;
    EXPECT_GT(expect_packets_match(scene, block_rays(ortho, 80, 48)), 800);
    Camera m;
    m.type = ProjectionType::Matrices;
    m.view = glm::inverse(look_at(vec3(-6, 5, 3), vec3(0.0f)));
    m.projection = glm::perspective(0.9f, 1.5f, 0.5f, 40.0f);
    EXPECT_GT(expect_packets_match(scene, block_rays(m, 72, 48)), 800);
    m.projection = glm::ortho(-4.0f, 4.0f, -3.0f, 3.0f, 0.5f, 40.0f);
    EXPECT_GT(expect_packets_match(scene, block_rays(m, 72, 48)), 800);
}

TEST(Packet, PixelCentresOnGridVerticesAndEdges) {
    // An orthographic camera looking straight down on axis-aligned grids whose vertices and edges lie
    // exactly under pixel centres: hits on shared edges and vertices (equal t from several triangles), two
    // instances at one place (equal t from two instances), a mirrored instance, and box faces in the grid's
    // plane. The rank rule (hit_order.hpp) must settle every tie the same way in both paths.
    Scene scene;
    const auto g = scene.add_mesh(test::grid(16, 0.25f, -2.0f));
    scene.add_instance(g, mat4(1.0f), 0, {});
    scene.add_instance(g, mat4(1.0f), 1, {});
    scene.add_instance(g, translate(vec3(0.125f, 0.0f, -1.0f)) * scale(vec3(-1.0f, 1.0f, 1.0f)), 2, {});
    scene.add_instance(g, translate(vec3(0.0f, 0.0f, -2.0f)) * rotate(0.5f * kPi, vec3(0, 0, 1)), 3, {});
    scene.prepare();
    for (const int size : {32, 64, 40}) {
        // 0.125 per pixel, shifted by half a pixel: pixel centres at multiples of 0.125, every second one on
        // a grid line (exactly so for the power-of-two sizes).
        Camera c;
        c.type = ProjectionType::Orthographic;
        c.camera_to_world = translate(vec3(0.0f, 0.0f, 5.0f));
        c.ortho_scale = 0.125f * static_cast<float>(size);
        c.shift_x = c.shift_y = 0.5f / static_cast<float>(size);
        EXPECT_GT(expect_packets_match(scene, block_rays(c, size, size)), 900);
    }
    // Perspective rays through the grid's vertices from random eyes.
    std::mt19937 rng(3);
    const MeshData& d = scene.meshes()[g]->data;
    std::vector<Ray> rays;
    const vec3 eye = vec3(0.3f, -0.4f, 3.0f);
    for (int r = 0; r < 4096; ++r) {
        vec3 target = d.positions[rng() % d.positions.size()];
        if (r % 3 == 1) target = 0.5f * (target + d.positions[rng() % d.positions.size()]);
        Ray ray;
        ray.origin = r % 64 < 32 ? eye : eye + random_in_box(rng, vec3(-0.01f), vec3(0.01f));
        ray.direction = glm::normalize(target - ray.origin);
        rays.push_back(ray);
    }
    EXPECT_GT(expect_packets_match(scene, rays), 3500);
}

TEST(Packet, GrazingAndAxisAlignedRays) {
    // Rays in the plane of a grid, along the axes (zero direction components), with tiny components, and
    // with limited ranges.
    Scene scene;
    const auto g = scene.add_mesh(test::grid(8, 0.5f, -2.0f, 0.0f));
    const auto cube_side = scene.add_mesh(test::quad(-1, -1, 1, 1, 1));
    scene.add_instance(g, mat4(1.0f), 0, {});
    for (int i = 0; i < 4; ++i)
        scene.add_instance(cube_side, rotate(0.5f * kPi * static_cast<float>(i), vec3(1, 0, 0)), 1 + i, {});
    scene.prepare();
    std::mt19937 rng(4);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<Ray> rays;
    for (int r = 0; r < 4096; ++r) {
        Ray ray;
        const int kind = r % 4;
        if (kind == 0) {  // in the grid's plane z = 0
            ray.origin = vec3(-3.0f, -2.0f + 4.0f * u(rng), 0.0f);
            ray.direction = glm::normalize(vec3(1.0f, 0.2f * (u(rng) - 0.5f), 0.0f));
        } else if (kind == 1) {  // along an axis
            ray.origin = random_in_box(rng, vec3(-2.5f), vec3(2.5f));
            ray.direction = vec3(0.0f);
            ray.direction[static_cast<int>(rng() % 3)] = u(rng) < 0.5f ? -1.0f : 1.0f;
        } else if (kind == 2) {  // nearly along an axis (components that underflow their reciprocal)
            ray.origin = random_in_box(rng, vec3(-2.5f), vec3(2.5f));
            ray.direction = vec3(u(rng) < 0.5f ? 1e-39f : -1e-30f, 1e-20f, u(rng) < 0.5f ? -1.0f : 1.0f);
        } else {  // through the cube's corners and edges
            ray.origin = random_in_box(rng, vec3(-4.0f), vec3(4.0f));
            vec3 target(u(rng) < 0.5f ? -1.0f : 1.0f, u(rng) < 0.5f ? -1.0f : 1.0f, u(rng) < 0.5f ? -1.0f : 1.0f);
            target[static_cast<int>(rng() % 3)] = 2.0f * u(rng) - 1.0f;
            ray.direction = glm::normalize(target - ray.origin);
        }
        if (r % 7 == 0) ray.t_max = 2.0f * u(rng);
        if (r % 5 == 0) ray.t_min = 0.5f * u(rng);
        rays.push_back(ray);
    }
    EXPECT_GT(expect_packets_match(scene, rays), 1000);
    // The same rays in packets of other sizes.
    for (std::size_t size : {1u, 3u, 17u, 63u}) expect_packets_match(scene, rays, size);
}

TEST(Packet, PartialAndIncoherentPackets) {
    Scene scene;
    instanced_scene(scene, 5);
    Camera c;
    c.camera_to_world = look_at(vec3(2, -8, 3), vec3(0.0f));
    std::vector<Ray> rays = block_rays(c, 64, 64);
    std::mt19937 rng(6);
    // Packets of random sizes from random pixels (some active, some not), then wholly incoherent rays.
    for (int trial = 0; trial < 200; ++trial) {
        const std::size_t n = 1 + rng() % kMaxPacketRays;
        std::vector<Ray> some;
        for (std::size_t i = 0; i < n; ++i) some.push_back(rays[rng() % rays.size()]);
        expect_packets_match(scene, some);
    }
    std::shuffle(rays.begin(), rays.end(), rng);
    EXPECT_GT(expect_packets_match(scene, rays), 500);
    std::vector<Ray> random;
    for (int i = 0; i < 2048; ++i) {
        Ray r;
        r.origin = random_in_box(rng, vec3(-6.0f), vec3(6.0f));
        r.direction = random_unit(rng);
        random.push_back(r);
    }
    expect_packets_match(scene, random);
}

TEST(Packet, EmptyScenes) {
    Camera c;
    c.camera_to_world = look_at(vec3(0, -5, 0), vec3(0.0f));
    const std::vector<Ray> rays = block_rays(c, 16, 8);
    Scene empty;
    empty.prepare();
    EXPECT_EQ(expect_packets_match(empty, rays), 0);
    Scene no_triangles;
    no_triangles.add_instance(no_triangles.add_mesh(MeshData{}), mat4(1.0f), 0, {});
    no_triangles.prepare();
    EXPECT_EQ(expect_packets_match(no_triangles, rays), 0);
    std::vector<Hit> none;
    closest_hits(empty, std::span<const Ray>(), none);
}

// ---------------------------------------------------------------------------------------------------------
// Renders with packets on and off

// The same pixels and passes, and the same work: culled tiles and every ray count.
void expect_same_render(const RenderResult& a, const RenderResult& b) {
    test::expect_same_pixels(a, b);
    EXPECT_EQ(a.stats.rays_primary, b.stats.rays_primary);
    EXPECT_EQ(a.stats.tiles_culled, b.stats.tiles_culled);
    EXPECT_EQ(a.stats.pixels_culled, b.stats.pixels_culled);
    EXPECT_EQ(a.stats.rays_shadow, b.stats.rays_shadow);
    EXPECT_EQ(a.stats.rays_bounce, b.stats.rays_bounce);
    EXPECT_EQ(a.stats.shadow_rays_skipped, b.stats.shadow_rays_skipped);
    EXPECT_EQ(a.stats.bounce_samples_skipped, b.stats.bounce_samples_skipped);
    EXPECT_EQ(a.stats.indirect_lookups_saved, b.stats.indirect_lookups_saved);
    EXPECT_EQ(a.stats.pixels_shadow_rays, b.stats.pixels_shadow_rays);
}

TEST(Packet, ShadowPacketsInRenders) {
    // The first shadow ray of each shaded pixel is traced in 8 x 8 packets (render/shading_stage.cpp, first_shadow_rays):
    // with several lights, instances that cast no shadows, a material that receives none, soft band
    // edges, bounces, per-light bands and pruning on and off, packets and single rays give the same images,
    // passes and ray counts.
    Scene scene;
    instanced_scene(scene, 12, true);
    scene.add_material(Material{});  // material 0, which the other instances' slot 0 names
    Material unshadowed;
    unshadowed.receives_shadows = false;
    unshadowed.softness = 0.1f;
    const auto floor_mesh = scene.add_mesh(test::quad(-6, -6, 6, 6, -2.2f));
    scene.add_instance(floor_mesh, mat4(1.0f), 100, {scene.add_material(unshadowed)});
    Light sun;
    sun.type = LightType::Sun;
    sun.energy = 2.0f;
    sun.direction = glm::normalize(vec3(-0.3f, 0.4f, -1.0f));
    scene.add_light(sun);
    Light lamp;
    lamp.type = LightType::Point;
    lamp.energy = 400.0f;
    lamp.position = vec3(1.0f, -3.0f, 4.0f);
    scene.add_light(lamp);
    Camera c;
    c.camera_to_world = look_at(vec3(8, -7, 6), vec3(0.0f));
    scene.set_camera(c);
    for (const PruningMode mode : {PruningMode::Exact, PruningMode::Off}) {
        for (const bool per_light : {false, true}) {
            RenderSettings s;
            s.width = 120;
            s.height = 80;
            s.tile_size = 24;
            s.threads = 2;
            s.bounces = 1;
            s.bounce_samples = 4;
            s.shadows = true;
            s.prune.mode = mode;
            s.per_light_bands = per_light;
            RenderSettings single = s;
            single.packets = false;
            const RenderResult packed = render(scene, s);
            expect_same_render(packed, render(scene, single));
            EXPECT_GT(packed.stats.rays_shadow, 1000u);
        }
    }
}

TEST(Packet, RendersMatchSingleRays) {
    Scene scene;
    instanced_scene(scene, 9);
    Light sun;
    sun.type = LightType::Sun;
    sun.energy = 3.0f;
    sun.direction = glm::normalize(vec3(0.3f, 0.5f, -1.0f));
    scene.add_light(sun);
    for (const ProjectionType type : {ProjectionType::Perspective, ProjectionType::Orthographic}) {
        Camera c;
        c.type = type;
        c.camera_to_world = look_at(vec3(9, -6, 5), vec3(0.0f));
        c.ortho_scale = 14.0f;
        scene.set_camera(c);
        for (const int tile : {32, 7, 13}) {
            RenderSettings s;
            s.width = 150;
            s.height = 90;
            s.tile_size = tile;
            s.bounces = 0;
            s.threads = 2;
            s.antialias = tile == 7 ? 2 : 0;
            s.prune.mode = tile == 13 ? PruningMode::Off : PruningMode::Exact;
            RenderSettings single = s;
            single.packets = false;
            const RenderResult packed = render(scene, s);
            expect_same_render(packed, render(scene, single));
            EXPECT_GT(packed.stats.rays_primary, 0u);
            EXPECT_EQ(packed.stats.rays_primary + packed.stats.pixels_culled, 150u * 90u);
            // A region: the full frame's pixels there.
            s.region_x0 = 37;
            s.region_y0 = 11;
            s.region_x1 = 120;
            s.region_y1 = 70;
            single.region_x0 = s.region_x0;
            single.region_y0 = s.region_y0;
            single.region_x1 = s.region_x1;
            single.region_y1 = s.region_y1;
            const RenderResult region = render(scene, s);
            expect_same_render(region, render(scene, single));
            for (int y = 0; y < region.height; ++y)
                for (int x = 0; x < region.width; ++x) {
                    const std::size_t p = static_cast<std::size_t>(y) * region.width + x;
                    const std::size_t q = static_cast<std::size_t>(y + 11) * packed.width + (x + 37);
                    ASSERT_EQ(std::memcmp(&region.image[p], &packed.image[q], sizeof(vec4)), 0) << x << ", " << y;
                }
        }
    }
}

TEST(Packet, CulledTilesCastNoRays) {
    // A small object in one corner: most tiles' frusta meet nothing and skip their rays, with packets as
    // without.
    Scene scene;
    scene.add_instance(scene.add_mesh(test::uv_sphere(0.3f, 12, 6)), translate(vec3(-2.0f, 1.2f, -5.0f)), 0, {});
    scene.set_camera(Camera{});
    RenderSettings s;
    s.width = 256;
    s.height = 160;
    s.bounces = 0;
    s.outline.enabled = false;
    RenderSettings single = s;
    single.packets = false;
    const RenderResult a = render(scene, s);
    const RenderResult b = render(scene, single);
    expect_same_render(a, b);
    EXPECT_GT(a.stats.tiles_culled, a.stats.tiles_total / 2);
    EXPECT_EQ(a.stats.rays_primary + a.stats.pixels_culled, 256u * 160u);
    EXPECT_LT(a.stats.rays_primary, 256u * 160u / 4);
}

}  // namespace
}  // namespace celbound
