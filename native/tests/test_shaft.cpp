// Longer than 400 lines: one test suite of the shaft proofs, sharing its random scenes and soundness check.
// Shaft proofs (shaft.hpp): soundness against the renderer's own shadow rays on random scenes, and how
// much they prove on scenes where the answer is known.
#include "prune/shaft.hpp"
#include "prune/hierarchy.hpp"

#include "prune/prune.hpp"
#include "shade/shade.hpp"

#include "test_support.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

namespace celbound {
namespace {

Light sun(const vec3& to_light) {
    Light l;
    l.type = LightType::Sun;
    l.direction = -glm::normalize(to_light);
    l.energy = 3.0f;
    return l;
}

Light local(LightType type, const vec3& position, const vec3& direction = vec3(0, 0, -1)) {
    Light l;
    l.type = type;
    l.position = position;
    l.direction = glm::normalize(direction);
    l.energy = 100.0f;
    l.spot_size = 2.5f;
    return l;
}

MeshData cube(const vec3& lo, const vec3& hi) {
    MeshData d;
    for (int i = 0; i < 8; ++i)
        d.positions.push_back(vec3((i & 1) ? hi.x : lo.x, (i & 2) ? hi.y : lo.y, (i & 4) ? hi.z : lo.z));
    // Outward, counter-clockwise faces.
    const std::uint32_t q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (const auto& f : q) {
        d.triangles.push_back(uvec3(f[0], f[1], f[2]));
        d.triangles.push_back(uvec3(f[0], f[2], f[3]));
    }
    return d;
}

// One triangle at z = 1 over [-2, 2]^2 with room to spare, facing +Z.
MeshData roof() {
    MeshData d;
    d.positions = {vec3(-10, -10, 1), vec3(10, -10, 1), vec3(0, 10, 1)};
    d.triangles = {uvec3(0, 1, 2)};
    return d;
}

// Whether the ray from p along l passes through triangle t with every barycentric above `margin`.
bool passes_inside(const vec3& p, const vec3& l, const std::array<vec3, 3>& t, double margin) {
    const glm::dvec3 o(p), d(l), a(t[0]), e1 = glm::dvec3(t[1]) - a, e2 = glm::dvec3(t[2]) - a;
    const glm::dvec3 q = glm::cross(d, e2);
    const double det = glm::dot(e1, q);
    if (std::abs(det) < 1e-12) return false;
    const glm::dvec3 s = o - a;
    const double b1 = glm::dot(s, q) / det;
    const glm::dvec3 r = glm::cross(s, e1);
    const double b2 = glm::dot(d, r) / det;
    const double dist = glm::dot(e2, r) / det;
    return dist > 0.0 && b1 > margin && b2 > margin && 1.0 - b1 - b2 > margin;
}

// The surface point that the renderer shades where a ray towards `p` (a point of the triangle) from
// `eye` lands, when it lands on that triangle: Scene::closest_hit then Scene::surface_at, as the render does.
bool renderer_point(const Scene& scene, std::uint32_t instance, std::uint32_t triangle, const vec3& eye,
                    const vec3& p, SurfacePoint& s) {
    Ray ray;
    ray.origin = eye;
    ray.direction = glm::normalize(p - eye);
    Hit hit;
    if (!scene.closest_hit(ray, hit) || hit.instance != instance || hit.triangle != triangle) return false;
    s = scene.surface_at(ray, hit);
    return true;
}

// The same without a primary ray: the point itself, with surface_at's geometric normal.
SurfacePoint direct_point(const Scene& scene, std::uint32_t instance, std::uint32_t triangle, const vec3& object_p) {
    const Instance& inst = scene.instances()[instance];
    const MeshData& d = scene.meshes()[inst.mesh]->data;
    const uvec3 t = d.triangles[triangle];
    const vec3 up(0, 0, 1);
    const vec3 ng = unit_vector(
        inst.normal_to_world *
            unit_vector(glm::cross(d.positions[t.y] - d.positions[t.x], d.positions[t.z] - d.positions[t.x]), up),
        up);
    SurfacePoint s{};
    s.position = vec3(inst.object_to_world * vec4(object_p, 1.0f));
    s.geometric_normal = ng;
    s.shading_normal = ng;
    return s;
}

// Barycentric sample points: the vertices, points on and next to the edges, and random interior points.
std::vector<vec3> sample_barycentrics(std::mt19937& rng, int interior) {
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<vec3> b = {vec3(1, 0, 0), vec3(0, 1, 0), vec3(0, 0, 1), vec3(0.5f, 0.5f, 0), vec3(0, 0.5f, 0.5f),
                           vec3(0.5f, 0, 0.5f), vec3(1.0f / 3.0f)};
    for (int e = 0; e < 3; ++e) {
        const float t = u(rng);
        vec3 x(0.0f);
        x[e] = t;
        x[(e + 1) % 3] = 1.0f - t;
        b.push_back(x);
    }
    for (int i = 0; i < interior; ++i) {
        float a = u(rng), c = u(rng);
        if (a + c > 1.0f) {
            a = 1.0f - a;
            c = 1.0f - c;
        }
        b.push_back(vec3(1.0f - a - c, a, c));
    }
    return b;
}

struct Tally {
    std::size_t lit = 0, shadowed = 0, undecided = 0, points_checked = 0;
};

// Every verdict of every (instance, triangle, light) checked against the real shadow rays of sample points
// of the triangle: proven lit ⇒ light_visible, proven shadowed ⇒ not.
Tally check_soundness(const Scene& scene, std::mt19937& rng, int interior_samples, const ShaftOptions& options = {}) {
    ShaftTester tester(scene, options);
    Tally tally;
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    for (std::uint32_t li = 0; li < scene.lights().size(); ++li) {
        const Light& light = scene.lights()[li];
        for (std::uint32_t i = 0; i < scene.instances().size(); ++i) {
            const Instance& inst = scene.instances()[i];
            const MeshData& d = scene.meshes()[inst.mesh]->data;
            for (std::uint32_t t = 0; t < d.triangles.size(); ++t) {
                const ShaftVerdict v = tester.classify(i, t, light);
                if (v == ShaftVerdict::Undecided) {
                    ++tally.undecided;
                    continue;
                }
                (v == ShaftVerdict::Lit ? tally.lit : tally.shadowed)++;
                const uvec3 tri = d.triangles[t];
                for (const vec3& b : sample_barycentrics(rng, interior_samples)) {
                    const vec3 object_p = d.positions[tri.x] * b.x + d.positions[tri.y] * b.y + d.positions[tri.z] * b.z;
                    SurfacePoint points[2];
                    points[0] = direct_point(scene, i, t, object_p);
                    int n = 1;
                    // Seen from both sides, from a little way off, as primary rays would.
                    const vec3 p = points[0].position;
                    const float side = u(rng) < 0.0f ? -1.0f : 1.0f;
                    const vec3 eye = p + side * 0.7f * points[0].geometric_normal + 0.3f * vec3(u(rng), u(rng), u(rng));
                    if (renderer_point(scene, i, t, eye, p, points[1])) n = 2;
                    for (int k = 0; k < n; ++k) {
                        const LightTerm term = light_term(light, points[k]);
                        const bool visible = light_visible(scene, points[k], term);
                        ++tally.points_checked;
                        if (v == ShaftVerdict::Lit)
                            EXPECT_TRUE(visible) << "proven lit but occluded: light " << li << " instance " << i
                                                 << " triangle " << t << " point " << k;
                        else
                            EXPECT_FALSE(visible) << "proven shadowed but visible: light " << li << " instance " << i
                                                  << " triangle " << t << " point " << k;
                    }
                }
            }
        }
    }
    return tally;
}

mat4 random_transform(std::mt19937& rng, float spread) {
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    std::uniform_real_distribution<float> s(0.4f, 1.8f);
    vec3 scale(s(rng), s(rng), s(rng));
    for (int a = 0; a < 3; ++a)
        if (u(rng) < -0.6f) scale[a] = -scale[a];  // mirrors
    return test::translate(spread * vec3(u(rng), u(rng), u(rng))) * test::rotate(3.0f * u(rng), test::random_unit(rng)) *
           test::scale(scale);
}

void add_random_lights(Scene& scene, std::mt19937& rng, float spread) {
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    scene.add_light(sun(test::random_unit(rng)));
    scene.add_light(sun(vec3(0.2f * u(rng), 0.2f * u(rng), 1.0f)));
    scene.add_light(local(LightType::Point, spread * vec3(u(rng), u(rng), u(rng))));
    scene.add_light(local(LightType::Spot, spread * vec3(u(rng), u(rng), 1.0f + u(rng)), test::random_unit(rng)));
    scene.add_light(local(LightType::Area, spread * vec3(u(rng), u(rng), u(rng)), test::random_unit(rng)));
}

TEST(ShaftSoundness, RandomSoupsAndInstances) {
    Tally total;
    for (std::uint32_t seed = 1; seed <= 6; ++seed) {
        std::mt19937 rng(seed);
        Scene scene;
        const std::uint32_t soup = scene.add_mesh(test::random_soup(rng, 40, -3.0f, 3.0f, 0.6f));
        const std::uint32_t ground = scene.add_mesh(test::grid(8, 1.0f, -4.0f, 0.15f, seed));
        const std::uint32_t ball = scene.add_mesh(test::uv_sphere(0.7f, 12, 6));
        const std::uint32_t box = scene.add_mesh(cube(vec3(-0.5f), vec3(0.5f)));
        scene.add_instance(soup, mat4(1.0f), -1, {});
        scene.add_instance(ground, test::translate(vec3(0, 0, -3.5f)), -1, {});
        for (int k = 0; k < 4; ++k) scene.add_instance(ball, random_transform(rng, 3.0f), -1, {});
        ObjectOptions no_shadows;
        no_shadows.casts_shadows = false;
        for (int k = 0; k < 3; ++k)
            scene.add_instance(box, random_transform(rng, 3.0f), -1, {}, k == 0 ? no_shadows : ObjectOptions{});
        add_random_lights(scene, rng, 5.0f);
        scene.prepare();
        const Tally t = check_soundness(scene, rng, 10);
        total.lit += t.lit;
        total.shadowed += t.shadowed;
        total.undecided += t.undecided;
        total.points_checked += t.points_checked;
    }
    std::printf("random scenes: %zu lit, %zu shadowed, %zu undecided; %zu shadow rays checked\n", total.lit,
                total.shadowed, total.undecided, total.points_checked);
    EXPECT_GT(total.lit, 500u);  // the test means something only if much is proven
    EXPECT_GT(total.shadowed, 20u);
}

// Close calls: a jittered (non-convex) height field under grazing suns and nearby lights, so that
// neighbours shadow each other by small margins, and the same far from the origin (large offsets).
TEST(ShaftSoundness, JitteredHeightFieldsAndFarCoordinates) {
    Tally total;
    for (std::uint32_t seed = 1; seed <= 4; ++seed) {
        std::mt19937 rng(seed);
        for (const float far : {0.0f, 900.0f}) {
            Scene scene;
            const std::uint32_t field = scene.add_mesh(test::grid(12, 0.25f, -1.5f, 0.06f, seed));
            scene.add_instance(field, test::translate(vec3(far, -far, 0.5f * far)), -1, {});
            scene.add_instance(field, test::translate(vec3(far, -far, 0.5f * far + 0.3f)) *
                                          test::rotate(0.3f, vec3(1, 0, 0)) * test::scale(vec3(0.3f, 0.3f, -1.0f)),
                               -1, {});
            const vec3 o(far, -far, 0.5f * far);
            scene.add_light(sun(vec3(1.0f, 0.2f, 0.08f)));  // grazing
            scene.add_light(sun(vec3(-0.3f, 0.5f, 1.0f)));
            scene.add_light(local(LightType::Point, o + vec3(0.2f, 0.1f, 0.25f)));  // close above the field
            scene.add_light(local(LightType::Area, o + vec3(-3.0f, 0.0f, 0.4f)));
            scene.prepare();
            const Tally t = check_soundness(scene, rng, 12);
            total.lit += t.lit;
            total.shadowed += t.shadowed;
            total.points_checked += t.points_checked;
        }
    }
    std::printf("height fields: %zu lit, %zu shadowed; %zu shadow rays checked\n", total.lit, total.shadowed,
                total.points_checked);
    EXPECT_GT(total.lit, 200u);
}

TEST(ShaftEffectiveness, FlatSubdividedPlaneIsLitEverywhere) {
    Scene scene;
    scene.add_instance(scene.add_mesh(test::grid(16, 0.5f, -4.0f)), mat4(1.0f), -1, {});
    scene.add_light(sun(vec3(0.3f, -0.2f, 1.0f)));
    scene.add_light(sun(vec3(1.0f, 0.0f, 0.05f)));  // low, but every triangle faces it
    scene.add_light(local(LightType::Point, vec3(0.5f, 0.2f, 2.0f)));
    scene.add_light(local(LightType::Spot, vec3(-1.0f, 3.0f, 0.5f)));
    scene.prepare();
    ShaftTester tester(scene);
    const std::size_t n = scene.meshes()[0]->data.triangles.size();
    for (const Light& light : scene.lights())
        for (std::uint32_t t = 0; t < n; ++t) EXPECT_TRUE(tester.triangle_proven_lit(0, t, light)) << t;
    // The same plane seen through a mirroring, non-uniform instance.
    Scene mirrored;
    mirrored.add_instance(mirrored.add_mesh(test::grid(16, 0.5f, -4.0f)),
                          test::translate(vec3(3, 1, 2)) * test::scale(vec3(-2.0f, 0.5f, 3.0f)), -1, {});
    const Light s = sun(vec3(0.3f, -0.2f, 1.0f));
    mirrored.prepare();
    ShaftTester mirrored_tester(mirrored);
    for (std::uint32_t t = 0; t < n; ++t) EXPECT_TRUE(mirrored_tester.triangle_proven_lit(0, t, s)) << t;
}

TEST(ShaftEffectiveness, LoneSphereLitSideIsProven) {
    Scene scene;
    const MeshData ball = test::uv_sphere(1.0f, 32, 16);
    scene.add_instance(scene.add_mesh(ball), test::translate(vec3(0.5f, 0, 0)), -1, {});
    const vec3 l = glm::normalize(vec3(0.4f, 0.3f, 1.0f));
    scene.add_light(sun(l));
    scene.prepare();
    ShaftTester tester(scene);
    std::size_t facing = 0, proven = 0;
    for (std::uint32_t t = 0; t < ball.triangles.size(); ++t) {
        const bool lit = tester.triangle_proven_lit(0, t, scene.lights()[0]);
        if (glm::dot(face_normal(ball, t), l) > 0.01f) {
            ++facing;
            EXPECT_TRUE(lit) << t;
            proven += lit;
        } else if (glm::dot(face_normal(ball, t), l) < 0.0f) {
            EXPECT_FALSE(lit) << t;  // its rays leave from the inside
        }
    }
    std::printf("sphere: %zu of %zu light-facing triangles proven lit (%.1f us per verdict)\n", proven, facing,
                1e6 * tester.stats().seconds / static_cast<double>(tester.stats().shaft_tests));
}

TEST(ShaftEffectiveness, GroundUnderFloatingCube) {
    Scene scene;
    const MeshData ground = test::grid(80, 0.25f, -10.0f);
    scene.add_instance(scene.add_mesh(ground), mat4(1.0f), -1, {});
    const MeshData box = cube(vec3(-1, -1, 1), vec3(1, 1, 2));
    scene.add_instance(scene.add_mesh(box), mat4(1.0f), -1, {});
    const vec3 l = glm::normalize(vec3(0.5f, 0.0f, 1.0f));
    scene.add_light(sun(l));
    scene.prepare();
    ShaftTester tester(scene);
    // The cube's shadow on z = 0: the cube's points moved along -l to the ground.
    auto shadow_distance = [&](const vec3& p) {  // 0 inside the shadow, else an upper bound of the distance
        double best = 1e9;
        for (float z : {1.0f, 2.0f}) {
            const vec3 shift = -l * (z / l.z);
            const vec2 lo = vec2(-1, -1) + vec2(shift), hi = vec2(1, 1) + vec2(shift);
            const vec2 q(p);
            const vec2 out = glm::max(glm::max(lo - q, q - hi), vec2(0.0f));
            best = std::min(best, static_cast<double>(glm::length(out)));
        }
        return best;
    };
    std::size_t far_total = 0, far_lit = 0, under = 0, under_shadowed = 0, coverable = 0, covered = 0;
    for (std::uint32_t t = 0; t < ground.triangles.size(); ++t) {
        const uvec3 tri = ground.triangles[t];
        double d_min = 1e9, d_max = 0.0;
        for (int k = 0; k < 3; ++k) {
            const double d = shadow_distance(ground.positions[tri[k]]);
            d_min = std::min(d_min, d);
            d_max = std::max(d_max, d);
        }
        const ShaftVerdict v = tester.classify(0, t, scene.lights()[0]);
        if (d_min > 1.0) {
            ++far_total;
            far_lit += v == ShaftVerdict::Lit;
        }
        // A shadow region is not convex in general, but here it is the hull of the two squares' shadows;
        // vertices inside the top square's shadow put the triangle wholly in shadow.
        if (d_max == 0.0) {
            EXPECT_NE(v, ShaftVerdict::Lit) << t;
            ++under;
            under_shadowed += v == ShaftVerdict::Shadowed;
        }
        // Wholly behind one face triangle of the cube, clear of its edges: that proof should succeed.
        for (const uvec3& f : box.triangles) {
            const std::array<vec3, 3> face = {box.positions[f.x], box.positions[f.y], box.positions[f.z]};
            bool all = true;
            for (int k = 0; k < 3; ++k) all = all && passes_inside(ground.positions[tri[k]], l, face, 0.02);
            if (all) {
                ++coverable;
                covered += v == ShaftVerdict::Shadowed;
                EXPECT_EQ(v, ShaftVerdict::Shadowed) << t;
                break;
            }
        }
    }
    EXPECT_EQ(far_lit, far_total);
    EXPECT_GT(under, 20u);
    EXPECT_GT(coverable, 4u);
    std::printf("ground + cube: %zu of %zu ground triangles away from the shadow proven lit; %zu of %zu wholly in "
                "it proven shadowed (%zu of the %zu behind one face triangle); %.1f us per verdict, %.1f candidates\n",
                far_lit, far_total, under_shadowed, under, covered, coverable,
                1e6 * tester.stats().seconds / static_cast<double>(tester.stats().shaft_tests),
                static_cast<double>(tester.stats().candidates_tested) / static_cast<double>(tester.stats().shaft_tests));
}

// One quad of half-side `half` on z = 0 (two triangles, counter-clockwise seen from +Z): a Blender ground.
MeshData ground_quad(float half) {
    MeshData d;
    d.positions = {vec3(-half, -half, 0), vec3(half, -half, 0), vec3(half, half, 0), vec3(-half, half, 0)};
    d.triangles = {uvec3(0, 1, 2), uvec3(0, 2, 3)};
    return d;
}

// Huge ground quads (10 m … 2 km, one quad of two triangles, built large or scaled by the instance, at the
// origin and far from it, turned about Z) with casters on them, under suns high and low and local lights:
// every verdict against real shadow rays from vertices, edges and interior points, and from primary hits
// (Scene::closest_hit + surface_at) seen by cameras at realistic distances, where the proofs' surface slack
// holds for them.
TEST(ShaftSoundness, HugeGroundQuadsWithCasters) {
    Tally total;
    std::size_t camera_points = 0, ground_lit = 0;
    std::uint32_t seed = 7;
    for (const float size : {10.0f, 120.0f, 1000.0f, 2000.0f}) {
        for (const vec3 centre : {vec3(0.0f), vec3(3000.0f, -2000.0f, 40.0f)}) {
            for (int form = 0; form < 3; ++form) {
                std::mt19937 rng(++seed);
                std::uniform_real_distribution<float> u(-1.0f, 1.0f);
                Scene scene;
                const float half = 0.5f * size;
                mat4 place = test::translate(centre);
                if (form == 2) place = place * test::rotate(0.4f, vec3(0, 0, 1));
                // Quad A carries the casters; quad B, beside it, has nothing on it.
                const vec3 beside = centre + vec3(1.25f * size, 0.0f, 0.0f);
                auto add_ground = [&](const vec3& at) {
                    mat4 place = test::translate(at);
                    if (form == 2) place = place * test::rotate(0.4f, vec3(0, 0, 1));
                    return form == 1 ? scene.add_instance(scene.add_mesh(ground_quad(1.0f)),
                                                          place * test::scale(vec3(half, half, 1.0f)), -1, {})
                                     : scene.add_instance(scene.add_mesh(ground_quad(half)), place, -1, {});
                };
                const std::uint32_t grounds[2] = {add_ground(centre), add_ground(beside)};
                const std::uint32_t box = scene.add_mesh(cube(vec3(-0.5f, -0.5f, 0.0f), vec3(0.5f, 0.5f, 1.0f)));
                scene.add_instance(box, test::translate(centre + vec3(1.5f, 0.7f, 0.0f)), -1, {});  // standing on it
                scene.add_instance(box, test::translate(centre + vec3(-2.0f, 1.0f, 0.5f)) * test::scale(vec3(2.0f)), -1,
                                   {});  // floating
                scene.add_instance(scene.add_mesh(roof()), test::translate(centre + vec3(0.3f * half, 0, 2.0f)), -1, {});
                scene.add_light(sun(vec3(0.3f, -0.2f, 1.0f)));
                scene.add_light(sun(vec3(0.35f, 0.55f, 0.75f)));
                scene.add_light(sun(vec3(1.0f, 0.3f, 0.15f)));  // low: its ray's largest component is not Z
                scene.add_light(local(LightType::Point, centre + vec3(3.0f, -2.0f, 6.0f)));
                scene.add_light(local(LightType::Spot, centre + vec3(-8.0f, 5.0f, 12.0f), vec3(0.3f, -0.2f, -1.0f)));
                scene.add_light(local(LightType::Area, centre + vec3(2.0f, -0.2f * half, 4.0f), vec3(0, 0.3f, -1.0f)));
                scene.prepare();
                ShaftOptions options;
                options.surface_slack = kProofSurfaceSlack;
                const Tally t = check_soundness(scene, rng, 10, options);
                total.lit += t.lit;
                total.shadowed += t.shadowed;
                total.undecided += t.undecided;
                total.points_checked += t.points_checked;
                // Cameras at eye height to 40 m up, up to a few hundred metres off, looking at the ground.
                ShaftTester tester(scene, options);
                for (std::uint32_t li = 0; li < scene.lights().size(); ++li) {
                    const Light& light = scene.lights()[li];
                    ShaftVerdict v[2][2];
                    for (int g = 0; g < 2; ++g)
                        for (std::uint32_t t = 0; t < 2; ++t) {
                            v[g][t] = tester.classify(grounds[g], t, light);
                            ground_lit += v[g][t] == ShaftVerdict::Lit;
                        }
                    for (int c = 0; c < 80; ++c) {
                        const int g = c % 2;
                        const vec3 at = g == 0 ? centre : beside;
                        const float reach = std::min(half, 300.0f);
                        const vec3 eye = at + vec3(reach * u(rng), reach * u(rng), 21.0f + 19.5f * u(rng));
                        const vec3 target = at + vec3(std::min(half, 60.0f) * u(rng), std::min(half, 60.0f) * u(rng), 0.0f);
                        Ray ray;
                        ray.origin = eye;
                        ray.direction = glm::normalize(target - eye);
                        Hit hit;
                        if (!scene.closest_hit(ray, hit) || hit.instance != grounds[g]) continue;
                        const SurfacePoint s = scene.surface_at(ray, hit);
                        const float origin_max = std::max({std::abs(eye.x), std::abs(eye.y), std::abs(eye.z)});
                        if (!surface_slack_holds(s.position, origin_max)) continue;
                        const ShaftVerdict verdict = v[g][hit.triangle];
                        if (verdict == ShaftVerdict::Undecided) continue;
                        ++camera_points;
                        const bool visible = light_visible(scene, s, light_term(light, s));
                        EXPECT_EQ(visible, verdict == ShaftVerdict::Lit)
                            << "size " << size << " form " << form << " light " << li << " triangle " << hit.triangle;
                    }
                }
            }
        }
    }
    std::printf("huge ground quads: %zu lit, %zu shadowed, %zu undecided; %zu shadow rays checked, %zu from cameras; "
                "%zu ground verdicts lit\n",
                total.lit, total.shadowed, total.undecided, total.points_checked, camera_points, ground_lit);
    EXPECT_GT(camera_points, 1000u);
    EXPECT_GT(ground_lit, 100u);
}

// A 1 km ground quad with nothing on it is lit by every sun that faces it and by local lights above it,
// and the 1 km ground as a subdivided grid with a cube on it is lit away from the cube's shadow: the
// receiver and its coplanar neighbours are told apart from its shaft exactly (shaft.cpp step 3b), at the
// widest surface slack the options allow (at the prune pass's, the shaft clears them by itself).
TEST(ShaftEffectiveness, KilometreGroundIsProvenLit) {
    for (int form = 0; form < 2; ++form) {
        for (const vec3 centre : {vec3(0.0f), vec3(-4000.0f, 2500.0f, 30.0f)}) {
            Scene scene;
            const std::uint32_t ground =
                form == 0 ? scene.add_instance(scene.add_mesh(ground_quad(500.0f)), test::translate(centre), -1, {})
                          : scene.add_instance(scene.add_mesh(ground_quad(1.0f)),
                                               test::translate(centre) * test::scale(vec3(500.0f, 500.0f, 1.0f)), -1, {});
            scene.add_light(sun(vec3(0.3f, -0.2f, 1.0f)));
            scene.add_light(sun(vec3(0.35f, 0.55f, 0.75f)));  // the bench pan scene's
            scene.add_light(local(LightType::Point, centre + vec3(3.0f, -2.0f, 600.0f)));
            scene.prepare();
            ShaftOptions options;
            options.surface_slack = 0.5;
            ShaftTester tester(scene, options);
            for (std::uint32_t li = 0; li < scene.lights().size(); ++li)
                for (std::uint32_t t = 0; t < 2; ++t)
                    EXPECT_EQ(tester.classify(ground, t, scene.lights()[li]), ShaftVerdict::Lit)
                        << "form " << form << " light " << li << " triangle " << t;
            EXPECT_GT(tester.stats().coplanar_skipped, 0u);
        }
    }
    Scene scene;
    const MeshData grid = test::grid(50, 20.0f, -500.0f);  // 1 km, 20 m cells
    const std::uint32_t ground = scene.add_instance(scene.add_mesh(grid), mat4(1.0f), -1, {});
    scene.add_instance(scene.add_mesh(cube(vec3(-1, -1, 0), vec3(1, 1, 2))), mat4(1.0f), -1, {});
    const vec3 l = glm::normalize(vec3(0.35f, 0.55f, 0.75f));
    scene.add_light(sun(l));
    scene.prepare();
    ShaftOptions options;
    options.surface_slack = kProofSurfaceSlack;
    ShaftTester tester(scene, options);
    std::size_t lit = 0, away = 0;
    for (std::uint32_t t = 0; t < grid.triangles.size(); ++t) {
        bool near_shadow = false;
        for (int k = 0; k < 3; ++k) {
            const vec3 p = grid.positions[grid.triangles[t][k]];
            near_shadow = near_shadow || glm::length(vec2(p)) < 60.0f;
        }
        if (near_shadow) continue;
        ++away;
        lit += tester.classify(ground, t, scene.lights()[0]) == ShaftVerdict::Lit;
    }
    std::printf("1 km grid: %zu of %zu triangles away from the cube proven lit (%.1f us per verdict)\n", lit, away,
                1e6 * tester.stats().seconds / static_cast<double>(tester.stats().shaft_tests));
    EXPECT_EQ(lit, away);
}

// The vertices and faces of an OBJ file (faces fanned into triangles); empty when it cannot be read.
MeshData load_obj(const std::string& path) {
    MeshData d;
    std::ifstream in(path);
    std::string line;
    while (std::getline(in, line)) {
        std::istringstream ls(line);
        std::string tag;
        ls >> tag;
        if (tag == "v") {
            vec3 p;
            ls >> p.x >> p.y >> p.z;
            d.positions.push_back(p);
        } else if (tag == "f") {
            std::vector<std::uint32_t> face;
            std::string corner;
            while (ls >> corner) {
                const long i = std::stol(corner.substr(0, corner.find('/')));
                face.push_back(static_cast<std::uint32_t>(i > 0 ? i - 1 : static_cast<long>(d.positions.size()) + i));
            }
            for (std::size_t k = 2; k < face.size(); ++k) d.triangles.push_back(uvec3(face[0], face[k - 1], face[k]));
        }
    }
    return d;
}

std::string asset_path(const std::string& name) {
    const char* dir = std::getenv("CELBOUND_ASSETS");
    return std::string(dir ? dir : CELBOUND_ASSETS_DIR) + "/" + name;
}

// The proven share on a shared model, lit as tests/core/test_assets.py lights it (a sun from (0.5, 1, 0.8)),
// alone and standing on a ground plane; a sample of the verdicts is checked against real shadow rays.
TEST(ShaftModels, BunnyProvenShare) {
    const MeshData bunny = load_obj(asset_path("stanford-bunny.obj"));
    if (bunny.triangles.empty()) GTEST_SKIP() << "stanford-bunny.obj not found (the models live in ../shared/assets)";
    const vec3 l = glm::normalize(vec3(0.5f, 1.0f, 0.8f));
    for (const bool on_ground : {false, true}) {
        Scene scene;
        scene.add_instance(scene.add_mesh(bunny), mat4(1.0f), -1, {});
        if (on_ground) {
            Bounds3 b;
            for (const vec3& p : bunny.positions) grow(b, p);
            // A subdivided ground (y up) under the bunny, reaching well past its shadow.
            const mat4 to_y_up = test::translate(vec3(0.0f, b.lo.y, 0.0f)) * test::rotate(-0.5f * kPi, vec3(1, 0, 0));
            scene.add_instance(scene.add_mesh(test::grid(40, 0.02f, -0.4f)), to_y_up, -1, {});
        }
        scene.add_light(sun(l));
        scene.prepare();
        ShaftTester tester(scene);
        std::size_t facing = 0, lit = 0, shadowed = 0, ground_lit = 0, ground = 0;
        for (std::uint32_t t = 0; t < bunny.triangles.size(); ++t) {
            const ShaftVerdict v = tester.classify(0, t, scene.lights()[0]);
            const uvec3 tri = bunny.triangles[t];
            const vec3 n = glm::cross(bunny.positions[tri.y] - bunny.positions[tri.x],
                                      bunny.positions[tri.z] - bunny.positions[tri.x]);
            facing += glm::dot(n, l) > 0.0f;
            lit += v == ShaftVerdict::Lit;
            shadowed += v == ShaftVerdict::Shadowed;
        }
        if (on_ground) {
            ground = scene.meshes()[1]->data.triangles.size();
            for (std::uint32_t t = 0; t < ground; ++t) ground_lit += tester.triangle_proven_lit(1, t, scene.lights()[0]);
        }
        const ShaftStats& s = tester.stats();
        std::printf("bunny%s: %zu triangles, %zu face the sun; proven lit %zu (%.1f%% of all, %.1f%% of those facing), "
                    "shadowed %zu (%.1f%%)",
                    on_ground ? " on a ground" : "", bunny.triangles.size(), facing, lit,
                    100.0 * static_cast<double>(lit) / static_cast<double>(bunny.triangles.size()),
                    100.0 * static_cast<double>(lit) / static_cast<double>(facing), shadowed,
                    100.0 * static_cast<double>(shadowed) / static_cast<double>(bunny.triangles.size()));
        if (on_ground) std::printf("; ground %zu of %zu proven lit", ground_lit, ground);
        std::printf("; %.2f us per verdict, %.1f boxes and %.1f candidates per shaft\n",
                    1e6 * s.seconds / static_cast<double>(s.shaft_tests),
                    static_cast<double>(s.boxes_tested) / static_cast<double>(s.shaft_tests),
                    static_cast<double>(s.candidates_tested) / static_cast<double>(s.shaft_tests));
        EXPECT_GT(lit, facing / 4);
        // A sample of the verdicts against the real shadow rays.
        const Scene& checked = scene;
        ShaftTester sample_tester(checked);
        std::mt19937 rng(7);
        for (std::uint32_t t = 0; t < bunny.triangles.size(); t += 97) {
            const ShaftVerdict v = sample_tester.classify(0, t, checked.lights()[0]);
            if (v == ShaftVerdict::Undecided) continue;
            const uvec3 tri = bunny.triangles[t];
            for (const vec3& b : sample_barycentrics(rng, 4)) {
                const vec3 p = bunny.positions[tri.x] * b.x + bunny.positions[tri.y] * b.y + bunny.positions[tri.z] * b.z;
                const SurfacePoint sp = direct_point(checked, 0, t, p);
                EXPECT_EQ(light_visible(checked, sp, light_term(checked.lights()[0], sp)), v == ShaftVerdict::Lit) << t;
            }
        }
    }
}

TEST(ShaftFlags, ShadowlessInstancesAndLightsNeedNoProof) {
    Scene scene;
    scene.add_instance(scene.add_mesh(test::grid(4, 1.0f, -2.0f)), mat4(1.0f), -1, {});
    ObjectOptions no_shadows;
    no_shadows.casts_shadows = false;
    scene.add_instance(scene.add_mesh(test::quad(-3, -3, 3, 3, 1.0f)), mat4(1.0f), -1, {}, no_shadows);
    scene.add_light(sun(vec3(0, 0, 1)));
    Light off = sun(vec3(0, 0, 1));
    off.cast_shadows = false;
    scene.add_light(off);
    scene.prepare();
    ShaftTester tester(scene);
    for (std::uint32_t t = 0; t < 32; ++t) EXPECT_TRUE(tester.triangle_proven_lit(0, t, scene.lights()[0])) << t;
    // With the roof casting shadows, the ground is proven shadowed; a light that casts none still lights it.
    Scene roofed;
    roofed.add_instance(roofed.add_mesh(test::grid(4, 1.0f, -2.0f)), mat4(1.0f), -1, {});
    roofed.add_instance(roofed.add_mesh(roof()), mat4(1.0f), -1, {});
    roofed.add_light(sun(vec3(0, 0, 1)));
    roofed.add_light(off);
    roofed.prepare();
    ShaftTester roofed_tester(roofed);
    for (std::uint32_t t = 0; t < 32; ++t) {
        EXPECT_EQ(roofed_tester.classify(0, t, roofed.lights()[0]), ShaftVerdict::Shadowed) << t;
        EXPECT_EQ(roofed_tester.classify(0, t, roofed.lights()[1]), ShaftVerdict::Lit) << t;
    }
}

TEST(ShaftFlags, DegenerateTrianglesAreNeverProven) {
    Scene scene;
    MeshData d = test::quad(-1, -1, 1, 1, 0);
    d.positions.push_back(vec3(2, 0, 0));
    d.positions.push_back(vec3(3, 0, 0));
    d.positions.push_back(vec3(4, 0, 0));
    d.triangles.push_back(uvec3(0, 4, 5));  // a proper triangle beside the quad
    d.triangles.push_back(uvec3(4, 5, 6));  // collinear: zero area
    d.triangles.push_back(uvec3(4, 4, 5));  // repeated vertex
    scene.add_instance(scene.add_mesh(d), mat4(1.0f), -1, {});
    scene.add_light(sun(vec3(0, 0, 1)));
    scene.prepare();
    ShaftTester tester(scene);
    EXPECT_TRUE(tester.triangle_proven_lit(0, 0, scene.lights()[0]));
    EXPECT_EQ(tester.classify(0, 3, scene.lights()[0]), ShaftVerdict::Undecided);
    EXPECT_EQ(tester.classify(0, 4, scene.lights()[0]), ShaftVerdict::Undecided);
    EXPECT_EQ(tester.classify(0, 99, scene.lights()[0]), ShaftVerdict::Undecided);  // no such triangle
    EXPECT_EQ(tester.classify(7, 0, scene.lights()[0]), ShaftVerdict::Undecided);   // no such instance
}

// The hierarchies (without cells) of a scene's meshes and their receiver counts, as the prune pass keeps them.
struct Hierarchies {
    std::vector<PruneHierarchy> meshes;
    std::vector<std::size_t> receivers;
    explicit Hierarchies(const Scene& scene) {
        for (const auto& mesh : scene.meshes()) {
            meshes.push_back(build_prune_hierarchy(*mesh, HierarchyOptions{}));
            receivers.push_back(meshes.back().receiver_count());
        }
    }
};

TEST(ShaftCache, VerdictsAreKeptUntilTheSceneChanges) {
    Scene scene;
    scene.add_instance(scene.add_mesh(test::grid(4, 1.0f, -2.0f)), mat4(1.0f), -1, {});
    scene.add_light(sun(vec3(0, 0, 1)));
    scene.prepare();
    ShaftVerdictCache cache;
    {
        const Hierarchies h(scene);
        cache.sync(scene, h.receivers);
        ShaftTester tester(scene);
        const std::vector<std::uint32_t> all = {0, 1, 2, 3, 4, 5, 6, 7};
        EXPECT_EQ(cache.node_verdict(tester, 0, 0, all, h.meshes[0]), ShaftVerdict::Lit);
        EXPECT_EQ(tester.stats().shaft_tests, all.size());
        EXPECT_EQ(cache.node_verdict(tester, 0, 0, all, h.meshes[0]), ShaftVerdict::Lit);
        EXPECT_EQ(tester.stats().shaft_tests, all.size());  // all from the cache
        EXPECT_EQ(tester.classify_all(0, {}, scene.lights()[0]), ShaftVerdict::Lit);
    }
    // A roof added: the version changes and the verdicts are computed again.
    scene.add_instance(scene.add_mesh(roof()), mat4(1.0f), -1, {});
    scene.prepare();
    const Hierarchies h(scene);
    cache.sync(scene, h.receivers);
    ShaftTester tester(scene);
    EXPECT_EQ(cache.verdict(tester, 0, 0, 3, h.meshes[0]), ShaftVerdict::Shadowed);
    ShaftTester fresh(scene);
    EXPECT_EQ(cache.verdict(tester, 0, 1, 0, h.meshes[1]), fresh.classify(1, 0, scene.lights()[0]));  // the roof
    EXPECT_EQ(cache.verdict(tester, 0, 9, 0, h.meshes[0]), ShaftVerdict::Undecided);  // no such instance
    EXPECT_EQ(cache.verdict(tester, 0, 0, 999, h.meshes[0]), ShaftVerdict::Undecided);  // no such receiver
}

// A part of a triangle (a cell) is proven on its own: a large ground triangle half under a roof is
// neither lit nor shadowed as a whole, while its part under the roof is shadowed and its far part lit.
TEST(ShaftRegion, PartsOfATriangleAreProvenOnTheirOwn) {
    Scene scene;
    MeshData ground;
    ground.positions = {vec3(-8, -8, 0), vec3(8, -8, 0), vec3(-8, 8, 0)};
    ground.triangles = {uvec3(0, 1, 2)};
    scene.add_instance(scene.add_mesh(ground), mat4(1.0f), -1, {});
    MeshData cover;  // over x < −2, y < −2 (and more)
    cover.positions = {vec3(-12, -12, 2), vec3(-2, -12, 2), vec3(-12, -2, 2), vec3(-2, -2, 2)};
    cover.triangles = {uvec3(0, 1, 3), uvec3(0, 3, 2)};
    scene.add_instance(scene.add_mesh(cover), mat4(1.0f), -1, {});
    scene.add_light(sun(vec3(0, 0, 1)));
    scene.prepare();
    ShaftTester tester(scene);
    const Light& light = scene.lights()[0];
    EXPECT_EQ(tester.classify(0, 0, light), ShaftVerdict::Undecided);
    // (b1, b2) corners: near vertex 0 (−8, −8) under the cover, near the far edge in the open.
    const std::array<glm::dvec2, 3> under = {glm::dvec2(0.0, 0.0), glm::dvec2(0.2, 0.0), glm::dvec2(0.0, 0.2)};
    const std::array<glm::dvec2, 3> open = {glm::dvec2(0.8, 0.0), glm::dvec2(0.5, 0.3), glm::dvec2(0.5, 0.0)};
    const std::array<glm::dvec2, 3> across = {glm::dvec2(0.1, 0.1), glm::dvec2(0.6, 0.1), glm::dvec2(0.1, 0.6)};
    // The cover is two triangles: neither alone covers the shaft of `under`, which crosses its diagonal.
    const std::array<glm::dvec2, 3> under_one = {glm::dvec2(0.05, 0.02), glm::dvec2(0.2, 0.02), glm::dvec2(0.2, 0.08)};
    EXPECT_EQ(tester.classify(0, 0, light, &open), ShaftVerdict::Lit);
    EXPECT_EQ(tester.classify(0, 0, light, &across), ShaftVerdict::Undecided);
    EXPECT_EQ(tester.classify(0, 0, light, &under_one), ShaftVerdict::Shadowed);
    EXPECT_NE(tester.classify(0, 0, light, &under), ShaftVerdict::Lit);
}

}  // namespace
}  // namespace celbound
