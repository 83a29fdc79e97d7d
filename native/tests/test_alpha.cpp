// The alpha test in every traversal that finds hits: Scene::closest_hit and any_hit (the four-wide walk),
// closest_hit_after, the packet kernels (closest and occlusion), and the shaft proofs' use of occluders.
#include "celbound/scene.hpp"
#include "prune/shaft.hpp"
#include "scene/alpha.hpp"
#include "scene/packet.hpp"

#include "test_support.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <memory>
#include <random>
#include <vector>

namespace celbound {
namespace {

// An n x n checkerboard of alpha 0 and 1 texels (nearest-texel sampling, so a hit is clearly in or out).
std::shared_ptr<const Texture> checker_alpha(int n) {
    std::vector<vec4> texels(static_cast<std::size_t>(n) * n);
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) texels[static_cast<std::size_t>(y) * n + x] = vec4(1.0f, 1.0f, 1.0f, (x + y) % 2);
    Texture t = make_texture(n, n, std::move(texels));
    t.interpolation = TextureInterpolation::Closest;
    return std::make_shared<const Texture>(std::move(t));
}

// A grid of quads at z = `z` over [-4, 4]^2, uv 0..1 across it.
MeshData uv_grid(float z, int n = 8) {
    MeshData d = test::grid(n, 8.0f / static_cast<float>(n), -4.0f, 0.0f);
    for (vec3& p : d.positions) {
        p.z = z;
        d.uvs.push_back(vec2((p.x + 4.0f) / 8.0f, (p.y + 4.0f) / 8.0f));
    }
    return d;
}

Material transparent(AlphaMode mode, float alpha = 1.0f, float threshold = 0.5f) {
    Material m;
    m.alpha_mode = mode;
    m.alpha = alpha;
    m.alpha_threshold = threshold;
    m.texture = checker_alpha(16);
    return m;
}

// An opaque ground at z = -1 (instance 0) under three layers at z = 0, 0.5, 1 of a clip, a hashed and a
// blend material (instances 1-3, blend's alpha 0.6), all with the checkerboard's alpha.
std::unique_ptr<Scene> layered_scene() {
    auto scene = std::make_unique<Scene>();
    const std::uint32_t ground = scene->add_material(Material{});
    const std::uint32_t clip = scene->add_material(transparent(AlphaMode::Clip));
    const std::uint32_t hashed = scene->add_material(transparent(AlphaMode::Hashed, 0.5f));
    const std::uint32_t blend = scene->add_material(transparent(AlphaMode::Blend, 0.6f));
    scene->add_instance(scene->add_mesh(test::quad(-20, -20, 20, 20, -1.0f)), mat4(1.0f), 0, {ground});
    scene->add_instance(scene->add_mesh(uv_grid(0.0f)), mat4(1.0f), 1, {clip});
    scene->add_instance(scene->add_mesh(uv_grid(0.5f, 5)), test::rotate(0.3f, vec3(0, 0, 1)), 2, {hashed});
    scene->add_instance(scene->add_mesh(uv_grid(1.0f, 3)), test::translate(vec3(0.7f, -0.4f, 0.0f)), 3, {blend});
    scene->prepare();
    return scene;
}

std::vector<Ray> downward_rays(std::mt19937& rng, std::size_t count, bool coherent) {
    std::vector<Ray> rays;
    const vec3 centre = test::random_in_box(rng, vec3(-3.0f), vec3(3.0f));
    for (std::size_t i = 0; i < count; ++i) {
        Ray r;
        r.origin = coherent ? vec3(centre.x, centre.y, 5.0f) + test::random_in_box(rng, vec3(-0.3f), vec3(0.3f)) * vec3(1, 1, 0)
                            : test::random_in_box(rng, vec3(-4.0f, -4.0f, 3.0f), vec3(4.0f, 4.0f, 6.0f));
        r.direction = glm::normalize(vec3(0.0f, 0.0f, -1.0f) + 0.3f * test::random_in_box(rng, vec3(-1.0f), vec3(1.0f)));
        rays.push_back(r);
    }
    return rays;
}

float alpha_at(const Scene& scene, const Ray& ray, const Hit& hit) {
    const SurfacePoint s = scene.surface_at(ray, hit);
    return surface_alpha(scene.material(s.material), s.uv);
}

TEST(Alpha, SurfaceAlphaIsMaterialTimesTexture) {
    Material m = transparent(AlphaMode::Clip, 0.5f);
    EXPECT_EQ(surface_alpha(m, vec2(0.5f / 16.0f, 1.0f - 0.5f / 16.0f)), 0.0f);  // top-left texel: alpha 0
    EXPECT_EQ(surface_alpha(m, vec2(1.5f / 16.0f, 1.0f - 0.5f / 16.0f)), 0.5f);
    m.texture.reset();
    EXPECT_EQ(surface_alpha(m, vec2(0.0f)), 0.5f);
}

TEST(Alpha, HashedThresholdIsDeterministicAndCovers01) {
    Mesh mesh = make_mesh(uv_grid(0.0f));
    std::mt19937 rng(3);
    int below_half = 0;
    for (int i = 0; i < 2000; ++i) {
        const vec3 p = test::random_in_box(rng, vec3(-4.0f, -4.0f, 0.0f), vec3(4.0f, 4.0f, 0.0f));
        const float h = hashed_alpha_threshold(mesh, p);
        EXPECT_GT(h, 0.0f);
        EXPECT_LE(h, 1.0f);
        EXPECT_EQ(h, hashed_alpha_threshold(mesh, p));
        below_half += h < 0.5f;
    }
    EXPECT_NEAR(below_half, 1000, 120);
}

TEST(Alpha, ClosestHitSkipsHolesAndFindsWhatIsBehind) {
    const auto scene = layered_scene();
    std::mt19937 rng(11);
    int through_to_ground = 0, on_layers = 0;
    for (const Ray& ray : downward_rays(rng, 4000, false)) {
        Hit hit;
        ASSERT_TRUE(scene->closest_hit(ray, hit));
        const Instance& inst = scene->instances()[hit.instance];
        const Material& m = scene->material(scene->material_index_of(inst, hit.triangle));
        const float a = alpha_at(*scene, ray, hit);
        if (m.alpha_mode == AlphaMode::Clip) {
            EXPECT_GE(a, m.alpha_threshold);
        } else if (m.lets_rays_through()) {
            EXPECT_GT(a, 0.0f);  // hashed and blend: never where alpha is 0
        }
        (inst.object_id == 0 ? through_to_ground : on_layers)++;
    }
    EXPECT_GT(through_to_ground, 100);
    EXPECT_GT(on_layers, 1000);
}

TEST(Alpha, AnyHitPassesHolesAndBlendBelowItsThreshold) {
    auto scene = std::make_unique<Scene>();
    const std::uint32_t m = scene->add_material(transparent(AlphaMode::Blend, 0.3f));
    scene->add_instance(scene->add_mesh(uv_grid(0.0f)), mat4(1.0f), 0, {m});
    scene->prepare();
    std::mt19937 rng(5);
    for (const Ray& ray : downward_rays(rng, 500, false)) {
        EXPECT_FALSE(scene->any_hit(ray));  // alpha 0.3 or 0 < threshold 0.5
    }
    // Alpha 0.8: shadow rays are blocked exactly where the checkerboard's texel is opaque.
    auto opaque = std::make_unique<Scene>();
    const std::uint32_t o = opaque->add_material(transparent(AlphaMode::Blend, 0.8f));
    opaque->add_instance(opaque->add_mesh(uv_grid(0.0f)), mat4(1.0f), 0, {o});
    opaque->prepare();
    for (const Ray& ray : downward_rays(rng, 500, false)) {
        Hit hit;
        const bool found = opaque->closest_hit(ray, hit);
        EXPECT_EQ(opaque->any_hit(ray), found) << "blend alpha 0.8 > threshold wherever a primary ray stops";
    }
}

TEST(Alpha, LayersComeInClosestHitOrder) {
    const auto scene = layered_scene();
    std::mt19937 rng(7);
    for (const Ray& ray : downward_rays(rng, 500, false)) {
        Hit first, hit;
        scene->closest_hit(ray, first);
        HitRank after = Scene::kBeforeEveryHit;
        ASSERT_TRUE(scene->closest_hit_after(ray, after, hit));
        EXPECT_EQ(std::memcmp(&first, &hit, sizeof(Hit)), 0);
        Hit last = hit;
        int layers = 1;
        while (scene->closest_hit_after(ray, after, hit)) {
            EXPECT_GE(hit.t, last.t);
            last = hit;
            ++layers;
            ASSERT_LE(layers, 4);
        }
        EXPECT_FALSE(hit.found());
        EXPECT_EQ(scene->instances()[last.instance].object_id, 0);  // the ground is always last
    }
}

bool same_hit(const Hit& a, const Hit& b) { return std::memcmp(&a, &b, sizeof(Hit)) == 0; }

TEST(Alpha, PacketKernelsAgreeWithSingleRays) {
    const auto scene = layered_scene();
    std::mt19937 rng(13);
    for (PacketKernel k : {PacketKernel::Best, PacketKernel::Avx2, PacketKernel::Sse2, PacketKernel::Portable}) {
        if (!packet_kernel_available(k)) continue;
        for (int round = 0; round < 40; ++round) {
            const std::vector<Ray> rays = downward_rays(rng, 1 + rng() % kMaxPacketRays, round % 2 == 0);
            std::vector<Hit> hits(rays.size());
            std::vector<std::uint8_t> occluded(rays.size());
            closest_hits(*scene, rays, hits, k);
            any_hits(*scene, rays, occluded, k);
            for (std::size_t i = 0; i < rays.size(); ++i) {
                Hit want;
                scene->closest_hit(rays[i], want);
                EXPECT_TRUE(same_hit(hits[i], want)) << "kernel " << static_cast<int>(k) << " ray " << i;
                EXPECT_EQ(occluded[i] != 0, scene->any_hit(rays[i])) << "kernel " << static_cast<int>(k) << " ray " << i;
            }
        }
    }
}

TEST(Alpha, OpaqueInstancesSkipTheTest) {
    const auto scene = layered_scene();
    EXPECT_FALSE(scene->instance_has_alpha(0));
    for (std::uint32_t i = 1; i < 4; ++i) EXPECT_TRUE(scene->instance_has_alpha(i));
}

TEST(Alpha, TransparentOccludersProveNoShadow) {
    // A sun straight above a ground; a quad above covers its triangles' shafts whole. Opaque, the quad
    // proves them shadowed; clipped (with holes), nothing is proven shadowed — nor lit.
    for (const AlphaMode mode : {AlphaMode::Opaque, AlphaMode::Clip}) {
        Scene scene;
        const std::uint32_t ground = scene.add_material(Material{});
        const std::uint32_t m = scene.add_material(transparent(mode));
        scene.add_instance(scene.add_mesh(test::grid(4, 0.5f, -1.0f)), mat4(1.0f), 0, {ground});
        scene.add_instance(scene.add_mesh(uv_grid(1.0f, 1)), mat4(1.0f), 1, {m});
        Light sun;
        sun.type = LightType::Sun;
        sun.direction = vec3(0.0f, 0.0f, -1.0f);
        scene.add_light(sun);
        scene.prepare();
        ShaftTester tester(scene);
        int shadowed = 0, lit = 0;
        for (std::uint32_t t = 0; t < scene.meshes()[0]->data.triangles.size(); ++t) {
            const ShaftVerdict v = tester.classify(0, t, scene.lights()[0]);
            shadowed += v == ShaftVerdict::Shadowed;
            lit += v == ShaftVerdict::Lit;
        }
        EXPECT_EQ(lit, 0);
        if (mode == AlphaMode::Opaque) {
            EXPECT_GT(shadowed, 0);
        } else {
            EXPECT_EQ(shadowed, 0);
        }
    }
}

}  // namespace
}  // namespace celbound
