// The prune pass (prune/prune.hpp) checked by sampling, as the render drives it: on random small scenes
// the pass runs over the visible triangles of a G-buffer traced here, and every pruned leaf decision is
// compared with the full per-pixel evaluation (shade_point without branch and bound, as pruning off
// shades) at sampled primary hits of its triangles: the band must be the decision's band, and the value
// that band's flat value. The visibility proofs the pass used are checked against real shadow rays.
#include "prune/prune.hpp"

#include "indirect/irradiance_cache.hpp"
#include "shade/shade.hpp"

#include "test_support.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <random>
#include <set>
#include <tuple>

namespace celbound {
namespace {

Light random_light(std::mt19937& rng, int type) {
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    Light l;
    l.type = static_cast<LightType>(type);
    l.color = vec3(0.6f + 0.4f * u(rng), 0.6f + 0.4f * u(rng), 0.6f + 0.4f * u(rng));
    l.position = test::random_in_box(rng, vec3(-4.0f, -4.0f, 1.5f), vec3(4.0f, 4.0f, 5.0f));
    l.direction = glm::normalize(-l.position + test::random_in_box(rng, vec3(-1.0f), vec3(1.0f)));
    l.energy = l.type == LightType::Sun ? 1.0f + 3.0f * u(rng) : 50.0f + 400.0f * u(rng);
    l.spot_size = 0.6f + 2.0f * u(rng);
    l.spot_blend = u(rng) < 0.3f ? 0.0f : u(rng);
    l.shape = static_cast<AreaShape>(static_cast<int>(4.0f * u(rng)) % 4);
    l.size_x = 0.2f + 2.0f * u(rng);
    l.size_y = 0.2f + 2.0f * u(rng);
    l.axis_x = test::random_unit(rng);
    l.cast_shadows = u(rng) > 0.15f;
    return validated(l);
}

mat4 random_placement(std::mt19937& rng) {
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    vec3 s(0.6f + 0.3f * u(rng));
    if (u(rng) < -0.7f) s.x = -s.x;  // a mirror now and then
    return test::translate(vec3(2.5f * u(rng), 2.5f * u(rng), 0.4f + 0.6f * u(rng))) *
           test::rotate(3.0f * u(rng), test::random_unit(rng)) * test::scale(s);
}

struct Case {
    bool shadows = true;
    int bounces = 0;
    HierarchyKind kind = HierarchyKind::Bvh;
    Quantizer quantizer = Quantizer::Uniform;
    int bands = 3;
    bool cells = true;
};

// A ground, spheres, a soup and a roof under 1 to 3 lights; a few materials with different band rules.
void build_scene(Scene& scene, std::mt19937& rng, std::uint32_t seed) {
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    Material plain;
    Material four;
    four.bands = 4;
    four.base_color = vec3(0.9f, 0.5f, 0.3f);
    Material thresholds;
    thresholds.thresholds = {0.15f, 0.4f};
    Material soft;
    soft.softness = 0.05f;
    soft.receives_shadows = seed % 3 != 0;
    const std::uint32_t materials[4] = {scene.add_material(plain), scene.add_material(four),
                                        scene.add_material(thresholds), scene.add_material(soft)};
    auto pick = [&]() { return std::vector<std::uint32_t>{materials[rng() % 4]}; };
    const std::uint32_t ground = scene.add_mesh(test::grid(10, 1.0f, -5.0f, seed % 2 ? 0.1f : 0.0f, seed));
    const std::uint32_t ball = scene.add_mesh(test::uv_sphere(0.8f, 16, 8));
    const std::uint32_t soup = scene.add_mesh(test::random_soup(rng, 30, -1.0f, 1.0f, 0.4f));
    scene.add_instance(ground, mat4(1.0f), 0, pick());
    for (int k = 0; k < 3; ++k) scene.add_instance(ball, random_placement(rng), 1 + k, pick());
    ObjectOptions no_shadows;
    no_shadows.casts_shadows = false;
    scene.add_instance(soup, random_placement(rng), 4, pick(), seed % 2 ? no_shadows : ObjectOptions{});
    // A roof over part of the ground: shadows wide enough for the proofs to prove some shadowed.
    scene.add_instance(scene.add_mesh(test::quad(-3.0f, -2.0f, 0.0f, 2.0f, 1.8f)), mat4(1.0f), 5, pick());
    const int lights = 1 + static_cast<int>(seed % 3);
    for (int k = 0; k < lights; ++k) {
        Light light = random_light(rng, static_cast<int>((seed + k) % 4));
        if (light.type == LightType::Spot && seed % 3 != 0)  // an unevenly scaled object: an elliptical cone
            light.spot_scale = vec3(0.5f + 0.3f * static_cast<float>(seed % 5),
                                    1.7f - 0.3f * static_cast<float>(seed % 4), 0.8f + 0.2f * static_cast<float>(k));
        scene.add_light(validated(light));
    }
    World world;
    world.color = vec3(0.05f + 0.1f * u(rng));
    scene.set_world(world);
    scene.prepare();
}

// A small G-buffer: per "pixel" ray from an eye above the scene, the closest hit's instance, triangle
// and side, as the render's primary visibility stores them.
struct GBufferLite {
    std::vector<std::uint32_t> instance, triangle;
    std::vector<std::uint8_t> back_facing;
    std::vector<vec3> position;
    float origin_max = 0.0f;
};

GBufferLite trace_view(const Scene& scene, const vec3& eye, int n) {
    GBufferLite g;
    g.origin_max = std::max({std::abs(eye.x), std::abs(eye.y), std::abs(eye.z)}) * (1.0f + 1e-5f);
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
            const vec3 target(-6.0f + 12.0f * (static_cast<float>(x) + 0.5f) / static_cast<float>(n),
                              -6.0f + 12.0f * (static_cast<float>(y) + 0.5f) / static_cast<float>(n), 0.0f);
            Ray ray;
            ray.origin = eye;
            ray.direction = glm::normalize(target - eye);
            Hit hit;
            if (!scene.closest_hit(ray, hit)) {
                g.instance.push_back(kInvalidIndex);
                g.triangle.push_back(0);
                g.back_facing.push_back(0);
                g.position.push_back(vec3(0.0f));
                continue;
            }
            const SurfacePoint s = scene.surface_at(ray, hit);
            g.instance.push_back(hit.instance);
            g.triangle.push_back(hit.triangle);
            g.back_facing.push_back(s.back_facing ? 1 : 0);
            g.position.push_back(s.position);
        }
    return g;
}

struct Tally {
    std::size_t leaves = 0, cell_leaves = 0, triangles = 0, points = 0, cell_points = 0, slack_skipped = 0,
                unlocated = 0, proven_lit = 0, proven_shadowed = 0, shadow_rays = 0, indirect_points = 0,
                indirect_unpruned = 0;
};

// A primary hit on (instance, triangle) seen from `side` (back_facing), at barycentrics (b1, b2): a ray
// from a point off the triangle on that side, kept only when it lands on that triangle from that side.
bool sampled_hit(const Scene& scene, std::mt19937& rng, std::uint32_t instance, std::uint32_t triangle, bool side,
                 SurfacePoint& s, float& origin_max) {
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    const Instance& inst = scene.instances()[instance];
    const MeshData& d = scene.meshes()[inst.mesh]->data;
    const uvec3 t = d.triangles[triangle];
    float b1 = u(rng), b2 = u(rng);
    if (b1 + b2 > 1.0f) {
        b1 = 1.0f - b1;
        b2 = 1.0f - b2;
    }
    const vec3 object_p = d.positions[t.x] * (1.0f - b1 - b2) + d.positions[t.y] * b1 + d.positions[t.z] * b2;
    const vec3 p = vec3(inst.object_to_world * vec4(object_p, 1.0f));
    const vec3 ng = unit_vector(inst.normal_to_world * face_normal(d, triangle), vec3(0, 0, 1));
    const vec3 off = (side ? -ng : ng) * (0.2f + 3.0f * u(rng)) + 0.5f * test::random_in_box(rng, vec3(-1.0f), vec3(1.0f));
    Ray ray;
    ray.origin = p + off;
    ray.direction = glm::normalize(p - ray.origin);
    Hit hit;
    if (!scene.closest_hit(ray, hit) || hit.instance != instance || hit.triangle != triangle) return false;
    s = scene.surface_at(ray, hit);
    origin_max = std::max({std::abs(ray.origin.x), std::abs(ray.origin.y), std::abs(ray.origin.z)}) * (1.0f + 1e-5f);
    return s.back_facing == side;
}

void check_case(std::uint32_t seed, const Case& c, Tally& tally) {
    std::mt19937 rng(seed);
    Scene scene;
    build_scene(scene, rng, seed);
    ThreadPool pool(2);
    IrradianceCache indirect;
    LightingContext lighting;
    lighting.scene = &scene;
    lighting.options = ShadingOptions{c.shadows, c.bounces, 8, IndirectEstimator::Cache, seed, false};
    lighting.ambient = ambient_lighting(scene.world());
    if (c.bounces > 0) {
        indirect.prepare(scene, IrradianceCacheOptions{c.shadows, 10, 24}, pool, {});
        if (!indirect.empty()) lighting.cache = &indirect;
    }
    lighting.sample_bound = traces_bounces(lighting.options) ? bounce_sample_bound(scene) : kInfinity;
    const float tau = 0.05f;
    std::vector<BandRule> rules;
    for (const Material& m : scene.materials()) rules.push_back(band_rule(m, c.quantizer, c.bands, tau));
    const BandRule default_rule = band_rule(default_material(), c.quantizer, c.bands, tau);
    PruneInputs inputs;
    inputs.lighting = &lighting;
    inputs.rules = &rules;
    inputs.default_rule = &default_rule;
    inputs.indirect_hi = indirect_upper_bound(lighting);
    inputs.tau = tau;
    inputs.prove_visibility = true;
    inputs.signature = "seed " + std::to_string(seed);
    PruneSettings settings;
    settings.mode = PruningMode::Exact;
    settings.hierarchy.kind = c.kind;
    settings.hierarchy.octree_min_primitives = 4;
    settings.hierarchy.cells = c.cells;

    PruneCache cache;
    cache.prepare_hierarchies(scene, settings);
    const vec3 eye = test::random_in_box(rng, vec3(-6.0f, -6.0f, 5.0f), vec3(6.0f, 6.0f, 9.0f));
    const GBufferLite g = trace_view(scene, eye, 64);
    std::vector<std::uint32_t> pixel_leaf(g.instance.size(), kInvalidIndex);
    PruneCache::LocateMemo memo;
    for (std::size_t p = 0; p < g.instance.size(); ++p)
        if (g.instance[p] != kInvalidIndex)
            pixel_leaf[p] = cache.locate(scene, g.instance[p], g.triangle[p], g.position[p], g.origin_max, memo);
    const PruneStats stats = cache.run(scene, settings, inputs, g.instance, pixel_leaf, g.back_facing, &pool);
    EXPECT_GT(stats.nodes_visited, 0u);

    // The visible (instance, leaf, side) triples, whose decisions the pass resolved, and the visible
    // (instance, triangle, side) ones whose hits are sampled (each sample finds its own leaf, a cell of a
    // large triangle perhaps, as the render does).
    std::set<std::tuple<std::uint32_t, std::uint32_t, bool>> leaves, triangles;
    for (std::size_t p = 0; p < g.instance.size(); ++p) {
        if (g.instance[p] == kInvalidIndex || pixel_leaf[p] == kInvalidIndex) continue;
        leaves.insert({g.instance[p], pixel_leaf[p], g.back_facing[p] != 0});
        triangles.insert({g.instance[p], g.triangle[p], g.back_facing[p] != 0});
    }
    for (const auto& [instance, leaf, side] : leaves) {
        ++tally.leaves;
        tally.cell_leaves += cache.hierarchy(scene.instances()[instance].mesh).nodes[leaf].cell != kInvalidIndex;
    }
    ShadingScratch scratch;
    ShadingCounters counters;
    const std::string where = "seed " + std::to_string(seed) + " shadows " + std::to_string(c.shadows) + " bounces " +
                              std::to_string(c.bounces) + (c.kind == HierarchyKind::Bvh ? " bvh" : " octree") +
                              (c.cells ? "" : " no cells");
    for (const auto& [instance, t, side] : triangles) {
        ++tally.triangles;
        const PruneHierarchy& h = cache.hierarchy(scene.instances()[instance].mesh);
        const bool split = h.nodes[h.leaf_of_triangle[t]].cell != kInvalidIndex;
        for (int k = 0; k < (split ? 96 : 12); ++k) {
            SurfacePoint s;
            float origin_max;
            if (!sampled_hit(scene, rng, instance, t, side, s, origin_max)) continue;
            const std::uint32_t leaf = cache.locate(scene, instance, t, s.position, origin_max, memo);
            if (leaf == kInvalidIndex) {  // the render shades such a hit in full
                ++tally.unlocated;
                continue;
            }
            if (!leaves.count({instance, leaf, side})) continue;  // a leaf this frame did not see
            const LeafDecision& decision = cache.decision(instance, leaf, side);
            const bool slack = surface_slack_holds(s.position, origin_max);
            for (std::uint32_t l = 0; l < scene.lights().size(); ++l) {
                const std::int8_t proven = cache.proven_visibility(l, instance, t, leaf);
                if (proven == -1 || !slack) continue;
                tally.proven_lit += proven == 1;
                tally.proven_shadowed += proven == 0;
                const bool visible = light_visible(scene, s, light_term(scene.lights()[l], s));
                ++tally.shadow_rays;
                EXPECT_EQ(visible, proven == 1) << where << ": light " << l << " instance " << instance << " triangle "
                                                << t << " leaf " << leaf << " at (" << s.position.x << ", "
                                                << s.position.y << ", " << s.position.z << ")";
            }
            // Pruned or not, the leaf's bounds on the cached indirect term hold at the point: a pixel that
            // shades tries them before its look-up.
            if (lighting.cache && decision.indirect_hi < kInfinity) {
                const float v = cached_indirect(lighting, s);
                ++tally.indirect_points;
                tally.indirect_unpruned += !decision.pruned;
                EXPECT_TRUE(v >= decision.indirect_lo && v <= decision.indirect_hi)
                    << where << ": instance " << instance << " triangle " << t << " leaf " << leaf << " side " << side
                    << " indirect " << v << " not in [" << decision.indirect_lo << ", " << decision.indirect_hi << "]";
            }
            if (!decision.pruned) continue;
            if (decision.proven && !slack) {  // the render shades this point in full
                ++tally.slack_skipped;
                continue;
            }
            const BandRule& rule = s.material < rules.size() ? rules[s.material] : default_rule;
            scratch.proven.clear();  // pruning off: no proofs
            const PointShading full = shade_point(lighting, s, rule, 0, 0, false, scratch, counters);
            const std::int32_t band = band_of(rule, decision.lighting_lo);
            ++tally.points;
            tally.cell_points += split;
            ASSERT_EQ(full.band, band) << where << ": instance " << instance << " triangle " << t << " leaf " << leaf
                                       << " side " << side << " node " << decision.node << " lighting "
                                       << full.lighting << " node lo " << decision.lighting_lo << " proven "
                                       << decision.proven;
            EXPECT_EQ(full.value, band_value(rule, band)) << where << ": node " << decision.node;
        }
    }
}

Tally run_cases(const std::vector<Case>& cases, std::uint32_t seeds, const char* name) {
    Tally tally;
    for (std::uint32_t seed = 1; seed <= seeds; ++seed)
        for (const Case& c : cases) check_case(seed, c, tally);
    std::printf("%s: %zu visible leaves (%zu cells) of %zu triangles, %zu pruned points shaded in full (%zu in "
                "cells), %zu skipped for slack, %zu without a leaf; proofs: %zu lit, %zu shadowed, %zu shadow rays\n",
                name, tally.leaves, tally.cell_leaves, tally.triangles, tally.points, tally.cell_points,
                tally.slack_skipped, tally.unlocated, tally.proven_lit, tally.proven_shadowed, tally.shadow_rays);
    EXPECT_GT(tally.points, 1000u);  // pruning happened: the check is not vacuous
    EXPECT_GT(tally.cell_points, 100u);                  // in cells of large triangles
    EXPECT_GT(tally.points - tally.cell_points, 100u);   // and in leaves of whole triangles
    return tally;
}

TEST(PrunePass, PrunedLeavesMatchTheFullEvaluationWithoutBounces) {
    std::vector<Case> cases;
    for (const bool shadows : {true, false})
        for (const HierarchyKind kind : {HierarchyKind::Bvh, HierarchyKind::Octree})
            cases.push_back(Case{shadows, 0, kind, Quantizer::Uniform, 3});
    cases.push_back(Case{true, 0, HierarchyKind::Bvh, Quantizer::Tau, 3});
    cases.push_back(Case{true, 0, HierarchyKind::Bvh, Quantizer::Uniform, 3, false});  // whole triangles only
    cases.push_back(Case{true, 0, HierarchyKind::Octree, Quantizer::Uniform, 3, false});
    run_cases(cases, 12, "no bounces");
}

TEST(PrunePass, PrunedLeavesMatchTheFullEvaluationWithTheIrradianceCache) {
    std::vector<Case> cases;
    for (const bool shadows : {true, false})
        cases.push_back(Case{shadows, 1, shadows ? HierarchyKind::Bvh : HierarchyKind::Octree, Quantizer::Uniform, 2});
    cases.push_back(Case{true, 1, HierarchyKind::Bvh, Quantizer::Uniform, 2, false});
    const Tally tally = run_cases(cases, 8, "irradiance cache");
    std::printf("irradiance cache: the leaves' indirect bounds held at %zu points (%zu in leaves not pruned)\n",
                tally.indirect_points, tally.indirect_unpruned);
    EXPECT_GT(tally.indirect_unpruned, 1000u);  // the bounds reach the leaves that shade, too
}

}  // namespace
}  // namespace celbound
