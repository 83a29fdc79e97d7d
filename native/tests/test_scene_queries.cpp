// Longer than 400 lines: one test suite of the scene's queries, sharing the brute-force reference.
// The scene's ray queries against brute force (scene/ray_queries.cpp, surface_points.cpp): closest and any
// hit over the two BVH levels, ties, surfaces, degenerate triangles and malformed input.
#include "celbound/errors.hpp"
#include "celbound/mesh.hpp"
#include "celbound/scene.hpp"
#include "geometry/triangle.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace celbound {
namespace {

using test::random_in_box;
using test::random_unit;

// ---------------------------------------------------------------------------------------------------------
// Scene ray queries against brute force

struct BruteHit {
    float t = kInfinity;
    float second_t = kInfinity;  // the nearest t of any other triangle
    std::uint32_t instance = kInvalidIndex;
    std::uint32_t triangle = 0;
    float b1 = 0.0f, b2 = 0.0f;
};

// Every non-degenerate triangle of every instance, tested with the ray taken into the instance's object space
// exactly as the scene does it: the BVH may only change how fast the answer comes, never the answer.
BruteHit brute_force(const Scene& scene, const Ray& ray) {
    BruteHit best;
    for (std::uint32_t i = 0; i < scene.instances().size(); ++i) {
        const Instance& inst = scene.instances()[i];
        const MeshData& d = scene.meshes()[inst.mesh]->data;
        const vec3 o = vec3(inst.world_to_object * vec4(ray.origin, 1.0f));
        const vec3 dir = mat3(inst.world_to_object) * ray.direction;
        const WatertightRay wray = make_watertight_ray(o, dir);
        for (std::uint32_t tri = 0; tri < d.triangles.size(); ++tri) {
            if (!test::kept_by_mesh(d, tri)) continue;
            const uvec3 t = d.triangles[tri];
            TriangleHit th;
            if (!intersect_triangle(wray, d.positions[t.x], d.positions[t.y], d.positions[t.z], ray.t_min,
                                    ray.t_max, th))
                continue;
            if (th.t < best.t) {
                best.second_t = best.t;
                best.t = th.t;
                best.instance = i;
                best.triangle = tri;
                best.b1 = th.b1;
                best.b2 = th.b2;
            } else if (th.t < best.second_t) {
                best.second_t = th.t;
            }
        }
    }
    return best;
}

// A random ray: half of them aimed at a random point of a random triangle (so that many hit), some with
// axis-aligned directions (zero components), some with a finite t_max.
Ray random_ray(std::mt19937& rng, const Scene& scene, const Bounds3& region) {
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    Ray ray;
    ray.origin = random_in_box(rng, region.lo, region.hi);
    const float kind = u(rng);
    if (kind < 0.5f) {
        const auto i = static_cast<std::uint32_t>(u(rng) * static_cast<float>(scene.instances().size())) %
                       static_cast<std::uint32_t>(scene.instances().size());
        const Instance& inst = scene.instances()[i];
        const MeshData& d = scene.meshes()[inst.mesh]->data;
        if (!d.triangles.empty()) {
            const auto tri = static_cast<std::size_t>(u(rng) * static_cast<float>(d.triangles.size())) %
                             d.triangles.size();
            float b1 = u(rng), b2 = u(rng);
            if (b1 + b2 > 1.0f) {
                b1 = 1.0f - b1;
                b2 = 1.0f - b2;
            }
            const uvec3 t = d.triangles[tri];
            const vec3 p = d.positions[t.x] * (1.0f - b1 - b2) + d.positions[t.y] * b1 + d.positions[t.z] * b2;
            const vec3 target = vec3(inst.object_to_world * vec4(p, 1.0f));
            const vec3 dir = target - ray.origin;
            if (glm::length(dir) > 1e-4f) ray.direction = glm::normalize(dir);
            else ray.direction = random_unit(rng);
        } else {
            ray.direction = random_unit(rng);
        }
    } else if (kind < 0.6f) {
        const int axis = static_cast<int>(u(rng) * 3.0f) % 3;
        ray.direction = vec3(0.0f);
        ray.direction[axis] = u(rng) < 0.5f ? -1.0f : 1.0f;
    } else {
        ray.direction = random_unit(rng);
    }
    if (u(rng) < 0.2f) ray.t_max = 1.0f + 20.0f * u(rng);
    if (u(rng) < 0.1f) ray.t_min = 0.5f * u(rng);
    return ray;
}

struct QueryCounts {
    int hits = 0;
    int unambiguous = 0;
};

QueryCounts compare_with_brute_force(Scene& scene, const Bounds3& region, int rays, std::uint32_t seed) {
    scene.prepare();
    std::mt19937 rng(seed);
    QueryCounts counts;
    int failures = 0;
    for (int r = 0; r < rays && failures < 10; ++r) {
        const Ray ray = random_ray(rng, scene, region);
        const BruteHit expected = brute_force(scene, ray);
        Hit hit;
        const bool found = scene.closest_hit(ray, hit);
        const bool any = scene.any_hit(ray);
        const bool expected_found = expected.instance != kInvalidIndex;
        const bool ok_found = found == expected_found && hit.found() == found && any == found;
        EXPECT_EQ(found, expected_found) << "ray " << r << " from (" << ray.origin.x << ", " << ray.origin.y << ", "
                                         << ray.origin.z << ") dir (" << ray.direction.x << ", " << ray.direction.y
                                         << ", " << ray.direction.z << ") brute t " << expected.t << " bvh t "
                                         << hit.t;
        EXPECT_EQ(hit.found(), found);
        EXPECT_EQ(any, found) << "any_hit disagrees with closest_hit, ray " << r;
        if (!ok_found) {
            ++failures;
            continue;
        }
        if (!found) continue;
        ++counts.hits;
        const float tol = 1e-5f * std::max(1.0f, expected.t);
        EXPECT_NEAR(hit.t, expected.t, tol) << "ray " << r;
        EXPECT_GT(hit.t, ray.t_min);
        EXPECT_LT(hit.t, ray.t_max);
        // The leaf reported holds the triangle.
        const Mesh& mesh = *scene.meshes()[scene.instances()[hit.instance].mesh];
        EXPECT_LT(hit.leaf, mesh.bvh.nodes.size());
        if (hit.leaf >= mesh.bvh.nodes.size()) {
            ++failures;
            continue;
        }
        const BvhNode& leaf = mesh.bvh.nodes[hit.leaf];
        EXPECT_TRUE(leaf.is_leaf());
        bool in_leaf = false;
        for (std::uint32_t k = leaf.first; k < leaf.first + leaf.count && k < mesh.bvh.primitives.size(); ++k)
            in_leaf = in_leaf || mesh.bvh.primitives[k] == hit.triangle;
        EXPECT_TRUE(in_leaf) << "hit.leaf does not hold hit.triangle, ray " << r;
        if (expected.second_t > expected.t + 1e-4f * std::max(1.0f, expected.t)) {
            ++counts.unambiguous;
            EXPECT_EQ(hit.instance, expected.instance) << "ray " << r;
            EXPECT_EQ(hit.triangle, expected.triangle) << "ray " << r;
            EXPECT_NEAR(hit.b1, expected.b1, 1e-5f);
            EXPECT_NEAR(hit.b2, expected.b2, 1e-5f);
            // t means the same distance in world space: the world hit point lies on the world triangle's plane.
            const Instance& inst = scene.instances()[hit.instance];
            const uvec3 t = mesh.data.triangles[hit.triangle];
            const vec3 w0 = vec3(inst.object_to_world * vec4(mesh.data.positions[t.x], 1.0f));
            const vec3 w1 = vec3(inst.object_to_world * vec4(mesh.data.positions[t.y], 1.0f));
            const vec3 w2 = vec3(inst.object_to_world * vec4(mesh.data.positions[t.z], 1.0f));
            const vec3 n = glm::normalize(glm::cross(w1 - w0, w2 - w0));
            const vec3 p = ray.origin + ray.direction * hit.t;
            EXPECT_NEAR(glm::dot(p - w0, n), 0.0f, 1e-3f * std::max(1.0f, glm::length(p))) << "ray " << r;
        }
        if (::testing::Test::HasFailure()) ++failures;
    }
    return counts;
}

Bounds3 region_around(const Scene& scene, float margin) {
    Bounds3 all;
    for (const Instance& inst : scene.instances()) {
        const Mesh& m = *scene.meshes()[inst.mesh];
        if (!is_empty(m.bounds)) grow(all, transform_bounds(inst.object_to_world, m.bounds));
    }
    all.lo -= vec3(margin);
    all.hi += vec3(margin);
    return all;
}

TEST(SceneQueries, SoupMatchesBruteForce) {
    std::mt19937 rng(2024);
    Scene scene;
    const auto m = scene.add_mesh(test::random_soup(rng, 600, -5.0f, 5.0f, 1.0f));
    scene.add_instance(m, mat4(1.0f), 0, {});
    const QueryCounts c = compare_with_brute_force(scene, region_around(scene, 2.0f), 10000, 11);
    EXPECT_GT(c.hits, 3000);
    EXPECT_GT(c.unambiguous, 2500);
}

TEST(SceneQueries, TransformedInstancesMatchBruteForce) {
    std::mt19937 rng(77);
    Scene scene;
    const auto soup = scene.add_mesh(test::random_soup(rng, 200, -2.0f, 2.0f, 0.6f));
    const auto sphere = scene.add_mesh(test::uv_sphere(1.5f, 16, 8));
    const auto plane = scene.add_mesh(test::grid(8, 0.5f, -2.0f, 0.1f, 5));
    using test::rotate;
    using test::scale;
    using test::translate;
    // Rotation; non-uniform scale; negative (mirroring) scale; a sheared matrix; a plain translation.
    scene.add_instance(soup, translate(vec3(0, 0, 0)) * rotate(0.7f, glm::normalize(vec3(1, 2, 3))), 0, {});
    scene.add_instance(sphere, translate(vec3(4, 1, -1)) * rotate(1.1f, vec3(0, 0, 1)) * scale(vec3(1.0f, 3.0f, 0.5f)),
                       1, {});
    scene.add_instance(plane, translate(vec3(-3, 2, 1)) * rotate(-0.4f, vec3(1, 0, 0)) * scale(vec3(-1.0f, 1.5f, 2.0f)),
                       2, {});
    mat4 shear(1.0f);
    shear[1][0] = 0.6f;  // x += 0.6 y
    shear[2][1] = -0.3f;
    scene.add_instance(sphere, translate(vec3(-2, -4, 2)) * shear * scale(vec3(0.7f, -1.2f, 1.0f)), 3, {});
    scene.add_instance(soup, translate(vec3(3, -3, 3)) * rotate(2.5f, vec3(0, 1, 0)) * scale(vec3(2.0f, 0.5f, -1.0f)),
                       4, {});
    const QueryCounts c = compare_with_brute_force(scene, region_around(scene, 3.0f), 10000, 12);
    EXPECT_GT(c.hits, 3000);
    EXPECT_GT(c.unambiguous, 2500);
}

TEST(SceneQueries, OverlappingInstancesAndSharedEdges) {
    // Two instances of one grid at the same place (every hit is ambiguous between them), and a grid whose
    // rays often land on shared edges: hit/no-hit and t must still agree with brute force.
    Scene scene;
    const auto g = scene.add_mesh(test::grid(16, 0.25f, -2.0f));
    scene.add_instance(g, mat4(1.0f), 0, {});
    scene.add_instance(g, mat4(1.0f), 1, {});
    scene.add_instance(g, test::translate(vec3(0, 0, 1)) * test::rotate(0.3f, vec3(0, 0, 1)), 2, {});
    const QueryCounts c = compare_with_brute_force(scene, region_around(scene, 3.0f), 10000, 13);
    EXPECT_GT(c.hits, 3000);
}

TEST(SceneQueries, RaysAtExactGridVerticesFindTheGrid) {
    // Hits exactly on vertices and edges of an axis-aligned grid lie on the faces of the BVH's boxes: the box
    // test must not lose them to rounding where the watertight triangle test finds them.
    Scene scene;
    const int n = 16;
    const float step = 0.2f;
    const auto g = scene.add_mesh(test::grid(n, step, -1.6f));
    scene.add_instance(g, mat4(1.0f), 0, {});
    scene.add_instance(g, test::translate(vec3(0.0f, 0.0f, -2.0f)) * test::scale(vec3(1.0f, 1.0f, -1.0f)), 1, {});
    scene.prepare();
    std::mt19937 rng(21);
    const MeshData& d = scene.meshes()[g]->data;
    int tested = 0;
    for (int r = 0; r < 14000; ++r) {
        const std::size_t v = static_cast<std::size_t>(rng() % d.positions.size());
        vec3 target = d.positions[v];
        if (r % 2) target = 0.5f * (target + d.positions[(v + 1) % d.positions.size()]);
        if (std::abs(target.x) > 1.55f || std::abs(target.y) > 1.55f) continue;  // interior only
        Ray ray;
        ray.origin = target + random_in_box(rng, vec3(-3.0f, -3.0f, 0.5f), vec3(3.0f, 3.0f, 4.0f));
        ray.direction = glm::normalize(target - ray.origin);
        const BruteHit expected = brute_force(scene, ray);
        ASSERT_NE(expected.instance, kInvalidIndex) << "the brute-force test itself let a ray slip through";
        Hit hit;
        ASSERT_TRUE(scene.closest_hit(ray, hit)) << "ray " << r << " at (" << target.x << ", " << target.y << ")";
        EXPECT_NEAR(hit.t, expected.t, 1e-5f * expected.t);
        ASSERT_TRUE(scene.any_hit(ray)) << "ray " << r;
        ++tested;
    }
    EXPECT_GT(tested, 10000);
}

TEST(SceneQueries, ManyInstancesOfOneMesh) {
    // A top level with many leaves: a 4 x 4 x 2 array of rotated, squashed small spheres.
    Scene scene;
    const auto s = scene.add_mesh(test::uv_sphere(0.4f, 8, 4));
    std::int32_t id = 0;
    for (int z = 0; z < 2; ++z)
        for (int y = 0; y < 4; ++y)
            for (int x = 0; x < 4; ++x, ++id)
                scene.add_instance(s,
                                   test::translate(vec3(x, y, z)) * test::rotate(0.3f * static_cast<float>(id), vec3(1, 1, 0)) *
                                       test::scale(vec3(1.0f, 0.5f + 0.1f * static_cast<float>(id % 5), 1.0f)),
                                   id, {});
    const QueryCounts c = compare_with_brute_force(scene, region_around(scene, 1.0f), 10000, 14);
    EXPECT_GT(c.hits, 3000);
}

TEST(SceneQueries, TiesGoToTheLowerInstanceAndTriangle) {
    // Exact ties in t: the same triangles twice in one mesh, and two instances of it at one place. The
    // closest-hit rule (hit_order.hpp) gives the lower instance, then the lower triangle, whatever order the
    // traversal found them in.
    MeshData d = test::grid(4, 0.5f, -1.0f);
    const std::size_t n = d.triangles.size();
    for (std::size_t i = 0; i < n; ++i) d.triangles.push_back(d.triangles[i]);
    Scene scene;
    const auto m = scene.add_mesh(d);
    scene.add_instance(m, test::translate(vec3(0.0f, 0.0f, -1.0f)), 0, {});
    scene.add_instance(m, test::translate(vec3(0.0f, 0.0f, -1.0f)), 1, {});
    scene.prepare();
    std::mt19937 rng(5);
    int hits = 0;
    for (int r = 0; r < 2000; ++r) {
        Ray ray;
        ray.origin = random_in_box(rng, vec3(-1.0f, -1.0f, 1.0f), vec3(1.0f, 1.0f, 3.0f));
        const vec3 target = random_in_box(rng, vec3(-0.9f, -0.9f, -1.0f), vec3(0.9f, 0.9f, -1.0f));
        ray.direction = glm::normalize(target - ray.origin);
        Hit hit;
        if (!scene.closest_hit(ray, hit)) continue;
        ++hits;
        EXPECT_EQ(hit.instance, 0u) << "ray " << r;
        EXPECT_LT(hit.triangle, n) << "ray " << r;
    }
    EXPECT_GT(hits, 1900);
}

TEST(SceneQueries, ObjectSpaceIsGlmsTransform) {
    // to_object_space writes out glm's m * vec4(o, 1) and mat3(m) * d; the kernels repeat its operations.
    std::mt19937 rng(8);
    std::uniform_real_distribution<float> u(-3.0f, 3.0f);
    for (int i = 0; i < 2000; ++i) {
        Instance inst;
        for (int c = 0; c < 4; ++c)
            for (int r = 0; r < 4; ++r) inst.world_to_object[c][r] = r == 3 ? (c == 3 ? 1.0f : 0.0f) : u(rng);
        const vec3 o(u(rng), u(rng), i % 5 == 0 ? -0.0f : u(rng)), d = random_unit(rng);
        const ObjectRay r = to_object_space(inst, o, d);
        const vec3 go = vec3(inst.world_to_object * vec4(o, 1.0f));
        const vec3 gd = mat3(inst.world_to_object) * d;
        EXPECT_EQ(std::memcmp(&r.origin, &go, sizeof(vec3)), 0);
        EXPECT_EQ(std::memcmp(&r.direction, &gd, sizeof(vec3)), 0);
    }
}

TEST(SceneQueries, SurfacesAtIsSurfaceAt) {
    // The batched surface points against surface_at: smooth and flat meshes, mirrored and squashed instances,
    // uv coordinates, zero, cancelling and overflowing vertex normals (the fallbacks), hits from both sides.
    Scene scene;
    std::mt19937 build_rng(10);
    const auto soup = scene.add_mesh(test::random_soup(build_rng, 300, -1.5f, 1.5f, 0.5f));
    const auto sphere = scene.add_mesh(test::uv_sphere(1.0f, 24, 12));
    scene.add_instance(soup, test::rotate(0.7f, glm::normalize(vec3(1, 2, 3))), 0, {});
    scene.add_instance(sphere, test::translate(vec3(2.5f, 1, -0.5f)) * test::scale(vec3(1.0f, 2.0f, 0.5f)), 1, {});
    scene.add_instance(sphere, test::translate(vec3(-1, -2.5f, 1)) * test::scale(vec3(0.7f, -1.2f, 1.0f)), 2, {});
    MeshData odd = test::grid(6, 0.5f, -1.5f, 0.1f, 3);
    odd.normals.assign(odd.positions.size(), vec3(0.0f, 0.0f, 1.0f));
    for (std::size_t v = 0; v < odd.normals.size(); v += 3) odd.normals[v] = vec3(0.0f);  // zero
    for (std::size_t v = 1; v < odd.normals.size(); v += 5) odd.normals[v] = vec3(0, 0, -1);  // cancelling
    for (const vec3& p : odd.positions) odd.uvs.push_back(vec2(p.x, p.y));
    const auto m = scene.add_mesh(odd);
    scene.add_instance(m, test::translate(vec3(0, 0, 3)) * test::scale(vec3(1e-3f, 2.0f, -1.0f)), 100, {});
    scene.add_instance(m, test::translate(vec3(0, 0, -3)) * test::rotate(1.0f, vec3(1, 0, 0)), 101, {});
    odd.normals.assign(odd.positions.size(), vec3(0.0f));  // no usable normal anywhere: ns = ng
    const mat4 right = test::translate(vec3(3, 0, 0)) * test::rotate(0.5f * kPi, vec3(0, 1, 0));
    scene.add_instance(scene.add_mesh(odd), right, 102, {});
    odd.normals.assign(odd.positions.size(), vec3(3e38f, -3e38f, 3e38f));  // overflows when interpolated
    const mat4 left = test::translate(vec3(-3, 0, 0)) * test::rotate(-0.5f * kPi, vec3(0, 1, 0));
    scene.add_instance(scene.add_mesh(odd), left, 103, {});
    scene.prepare();
    std::mt19937 rng(11);
    std::vector<Ray> rays;
    for (int i = 0; i < 6000; ++i) {
        Ray r;
        r.origin = random_in_box(rng, vec3(-6.0f), vec3(6.0f));
        r.direction = i % 2 ? random_unit(rng) : glm::normalize(random_in_box(rng, vec3(-1.5f), vec3(1.5f)) - r.origin);
        rays.push_back(r);
    }
    std::vector<Hit> hits(rays.size());
    int found = 0;
    for (std::size_t i = 0; i < rays.size(); ++i) found += scene.closest_hit(rays[i], hits[i]);
    ASSERT_GT(found, 2000);
    for (std::size_t size : {std::size_t{64}, std::size_t{5}, std::size_t{1}}) {
        std::vector<SurfacePoint> got(rays.size());
        for (std::size_t first = 0; first < rays.size(); first += size) {
            const std::size_t n = std::min(size, rays.size() - first);
            scene.surfaces_at(std::span<const Ray>(rays.data() + first, n),
                              std::span<const Hit>(hits.data() + first, n), std::span<SurfacePoint>(got.data() + first, n));
        }
        int failures = 0;
        for (std::size_t i = 0; i < rays.size() && failures < 5; ++i) {
            if (!hits[i].found()) continue;
            const SurfacePoint want = scene.surface_at(rays[i], hits[i]);
            const SurfacePoint& g = got[i];
            const bool same = std::memcmp(&g.position, &want.position, sizeof(vec3)) == 0 &&
                              std::memcmp(&g.geometric_normal, &want.geometric_normal, sizeof(vec3)) == 0 &&
                              std::memcmp(&g.shading_normal, &want.shading_normal, sizeof(vec3)) == 0 &&
                              std::memcmp(&g.uv, &want.uv, sizeof(vec2)) == 0 && g.back_facing == want.back_facing &&
                              g.material == want.material && g.object_id == want.object_id;
            if (!same) {
                ++failures;
                ADD_FAILURE() << "hit " << i << " (instance " << hits[i].instance << ", triangle " << hits[i].triangle
                              << "): shading normal " << g.shading_normal.x << " " << g.shading_normal.y << " "
                              << g.shading_normal.z << " vs " << want.shading_normal.x << " " << want.shading_normal.y
                              << " " << want.shading_normal.z;
            }
        }
    }
}

// A wall whose custom normals all point up (a foliage card shaded like the ground), leaning so that its face
// normal points 2° below the horizon: the shading normal is the given one, up, on the front (and down from
// behind, turned with the face), as Cycles shades it, not turned over to the face's side.
TEST(SceneQueries, CustomNormalsBehindTheFaceAreKept) {
    Scene scene;
    MeshData wall;
    const float lean = std::tan(0.035f);  // its top 2° further along −y than its foot
    wall.positions = {vec3(-1, 0, -1), vec3(1, 0, -1), vec3(1, -2 * lean, 1), vec3(-1, -2 * lean, 1)};
    wall.triangles = {uvec3(0, 1, 2), uvec3(0, 2, 3)};
    wall.normals.assign(4, vec3(0.0f, 0.0f, 1.0f));
    const vec3 ng = glm::normalize(glm::cross(wall.positions[1] - wall.positions[0], wall.positions[2] - wall.positions[0]));
    ASSERT_LT(ng.z, -0.03f);  // below the horizon: the up normals lie 92° from it
    ASSERT_LT(ng.y, -0.99f);
    scene.add_instance(scene.add_mesh(wall), mat4(1.0f), 0, {});
    scene.prepare();
    for (const bool front : {true, false}) {
        Ray ray;
        ray.origin = vec3(0.2f, 0.0f, 0.1f) + (front ? 5.0f : -5.0f) * ng;
        ray.direction = front ? -ng : ng;
        Hit hit;
        ASSERT_TRUE(scene.closest_hit(ray, hit));
        const SurfacePoint s = scene.surface_at(ray, hit);
        EXPECT_EQ(s.back_facing, !front);
        EXPECT_GT(s.shading_normal.z * (front ? 1.0f : -1.0f), 0.999f) << (front ? "front" : "back");
        SurfacePoint batched;
        scene.surfaces_at(std::span<const Ray>(&ray, 1), std::span<const Hit>(&hit, 1), std::span<SurfacePoint>(&batched, 1));
        EXPECT_EQ(std::memcmp(&batched.shading_normal, &s.shading_normal, sizeof(vec3)), 0);
    }
}

TEST(SceneQueries, EmptyScenesHitNothing) {
    Scene empty;
    empty.prepare();
    Hit hit;
    Ray ray;
    EXPECT_FALSE(empty.closest_hit(ray, hit));
    EXPECT_FALSE(hit.found());
    EXPECT_FALSE(empty.any_hit(ray));

    // A mesh with no triangles at all, instanced.
    Scene none;
    none.add_instance(none.add_mesh(MeshData{}), mat4(1.0f), 0, {});
    none.prepare();
    EXPECT_FALSE(none.closest_hit(ray, hit));
    EXPECT_FALSE(none.any_hit(ray));
}

// ---------------------------------------------------------------------------------------------------------
// Degenerate triangles

MeshData mesh_with_degenerates() {
    MeshData d = test::quad(-1, -1, 1, 1, -3);  // triangles 0, 1 are fine
    const auto base = static_cast<std::uint32_t>(d.positions.size());
    d.positions.push_back(vec3(0, 0, -2));      // base
    d.positions.push_back(vec3(0.5f, 0, -2));   // base + 1
    d.positions.push_back(vec3(1.0f, 0, -2));   // base + 2: collinear with the two above
    d.positions.push_back(vec3(0, 0, -2));      // base + 3: a duplicate of base
    d.positions.push_back(vec3(1e-30f, 0, -2)); // base + 4: underflowing area
    d.positions.push_back(vec3(0, 1e-30f, -2)); // base + 5
    d.triangles.push_back(uvec3(base, base, base + 1));         // repeated index
    d.triangles.push_back(uvec3(base, base + 1, base + 2));     // collinear
    d.triangles.push_back(uvec3(base, base + 3, base + 1));     // coincident positions
    d.triangles.push_back(uvec3(base, base + 4, base + 5));     // area underflows in float
    d.triangles.push_back(uvec3(0, 1, base + 2));                // fine: meets y = 0 only at (1, 0, -2)
    return d;
}

TEST(Degenerates, SkippedAndCounted) {
    Mesh mesh = make_mesh(mesh_with_degenerates());
    EXPECT_TRUE(ensure_built(mesh));
    EXPECT_FALSE(ensure_built(mesh));
    EXPECT_EQ(mesh.degenerate_count, 4u);
    ASSERT_EQ(mesh.bvh.primitives.size(), 3u);
    std::vector<std::uint32_t> prims = mesh.bvh.primitives;
    std::sort(prims.begin(), prims.end());
    EXPECT_EQ(prims, (std::vector<std::uint32_t>{0, 1, 6}));
    ASSERT_EQ(mesh.leaf_vertices.size(), 3u);
    for (std::size_t k = 0; k < 3; ++k) {
        const uvec3 t = mesh.data.triangles[mesh.bvh.primitives[k]];
        EXPECT_EQ(mesh.leaf_vertices[k][0], mesh.data.positions[t.x]);
        EXPECT_EQ(mesh.leaf_vertices[k][1], mesh.data.positions[t.y]);
        EXPECT_EQ(mesh.leaf_vertices[k][2], mesh.data.positions[t.z]);
    }
}

TEST(Degenerates, SceneCountsOncePerMeshAndNeverHitsThem) {
    Scene scene;
    const auto m = scene.add_mesh(mesh_with_degenerates());
    scene.add_instance(m, mat4(1.0f), 0, {});
    scene.add_instance(m, test::translate(vec3(5, 0, 0)), 1, {});
    MeshData all_bad;
    all_bad.positions = {vec3(0.0f), vec3(1, 0, 0), vec3(2, 0, 0)};
    all_bad.triangles = {uvec3(0, 1, 2), uvec3(0, 0, 0)};
    const auto bad = scene.add_mesh(all_bad);
    scene.add_instance(bad, mat4(1.0f), 2, {});
    scene.prepare();
    EXPECT_EQ(scene.degenerate_triangle_count(), 6u);
    EXPECT_EQ(scene.triangle_count(), 7u + 2u);
    EXPECT_TRUE(scene.meshes()[bad]->bvh.nodes.empty());

    // Rays straight down onto the degenerate triangles' line land on the quad below (z = -3), not on them.
    for (float x : {0.0f, 0.25f, 0.5f, 0.75f}) {
        Ray ray;
        ray.origin = vec3(x, 0.0f, 0.0f);
        ray.direction = vec3(0, 0, -1);
        Hit hit;
        ASSERT_TRUE(scene.closest_hit(ray, hit));
        EXPECT_NEAR(hit.t, 3.0f, 1e-5f);
        EXPECT_LT(hit.triangle, 2u);
    }
    // The all-degenerate mesh never hits.
    Ray ray;
    ray.origin = vec3(1, 0, 1);
    ray.direction = vec3(0, 0, -1);
    ray.t_max = 2.0f;
    Hit hit;
    EXPECT_FALSE(scene.closest_hit(ray, hit));
}

TEST(SceneInput, RejectsMalformedMeshesAndTransforms) {
    Scene scene;
    MeshData d = test::quad(0, 0, 1, 1, 0);
    d.triangles.push_back(uvec3(0, 1, 4));
    EXPECT_THROW(scene.add_mesh(d), InvalidArgument);
    d = test::quad(0, 0, 1, 1, 0);
    d.positions[1].y = std::numeric_limits<float>::quiet_NaN();
    EXPECT_THROW(scene.add_mesh(d), InvalidArgument);
    d = test::quad(0, 0, 1, 1, 0);
    d.normals = {vec3(0, 0, 1)};
    EXPECT_THROW(scene.add_mesh(d), InvalidArgument);
    const auto m = scene.add_mesh(test::quad(0, 0, 1, 1, 0));
    EXPECT_THROW(scene.add_instance(m + 1, mat4(1.0f), 0, {}), InvalidArgument);
    EXPECT_THROW(scene.add_instance(m, test::scale(vec3(1, 0, 1)), 0, {}), InvalidArgument);
    mat4 bad(1.0f);
    bad[3][0] = kInfinity;
    EXPECT_THROW(scene.add_instance(m, bad, 0, {}), InvalidArgument);
    // A projective last row: points would go to the world by the upper 3 x 4, rays back by the whole
    // inverse, two different maps (the fuzzer's exact != off).
    mat4 projective(1.0f);
    projective[0].w = 0.25f;
    EXPECT_THROW(scene.add_instance(m, projective, 0, {}), InvalidArgument);
    projective = mat4(2.0f);  // w = 2: a uniform scale of 1/2 to a renderer that divides, 2 to one that does not
    EXPECT_THROW(scene.add_instance(m, projective, 0, {}), InvalidArgument);
    const auto kept = scene.add_instance(m, mat4(1.0f), 0, {});
    EXPECT_THROW(scene.set_instance_transform(kept, projective), InvalidArgument);
    EXPECT_EQ(scene.instances()[kept].object_to_world, mat4(1.0f));
}

// Rays reach an instance through its float inverse. A rotation and scale keeps their rounding (each
// object-space coordinate's 1/s meets its s on the way back), whatever the scales; a shear of a scale near
// zero spreads the 1/s over every coordinate, and above 1000-fold the core refuses it (the add-on then puts
// the triangles in in world space). The fuzzer's shear of condition number 5e7 made rays "hit" noise.
// A transform that is fine by itself (determinant 1) but places the mesh beyond float's range is refused
// at the edit, where the caller can still change it, not at every later render; so is a mesh that the
// instance's transform would place so.
TEST(SceneInput, PlacementsBeyondFloatRangeAreRefusedAtTheEdit) {
    Scene scene;
    const auto m = scene.add_mesh(test::quad(0, 0, 1, 1, 0));
    const auto big = scene.add_mesh(test::quad(0, 0, 1e30f, 1e30f, 0));
    const mat4 far = test::translate(vec3(3.39e38f, 0, 0)) * test::scale(vec3(1e37f, 1e-37f, 1));
    EXPECT_THROW(scene.add_instance(m, far, 0, {}), InvalidArgument);
    const auto inst = scene.add_instance(m, mat4(1.0f), 0, {});
    EXPECT_THROW(scene.set_instance_transform(inst, far), InvalidArgument);
    const mat4 scaled = test::scale(vec3(1e9f, 1e9f, 1.0f));
    scene.set_instance_transform(inst, scaled);
    EXPECT_THROW(scene.set_instance_mesh(inst, big), InvalidArgument);
    EXPECT_EQ(scene.instances()[inst].mesh, m);
    EXPECT_EQ(scene.instances()[inst].object_to_world, scaled);
    EXPECT_NO_THROW(scene.prepare());
}

TEST(SceneInput, ShearsOfANearZeroScaleAreRefusedRotatedScalesAreNot) {
    Scene scene;
    const auto m = scene.add_mesh(test::quad(0, 0, 1, 1, 0));
    const mat4 turn = test::rotate(0.7f, vec3(1, 0, 0));
    const mat4 strip = test::translate(vec3(3, -2, 1)) * turn * test::scale(vec3(1e3f, 1e-3f, 1e-6f));
    const auto thin = scene.add_instance(m, strip, 0, {});
    EXPECT_NO_THROW(scene.add_instance(m, turn * test::scale(vec3(0.1f, 1, 1)) * test::rotate(0.6f, vec3(0, 0, 1)), 1, {}));
    const mat4 shear = turn * test::scale(vec3(1e-4f, 1, 1)) * test::rotate(0.6f, vec3(0, 0, 1));
    EXPECT_THROW(scene.add_instance(m, shear, 2, {}), InvalidArgument);
    EXPECT_THROW(scene.set_instance_transform(thin, shear), InvalidArgument);
    EXPECT_EQ(scene.instances()[thin].object_to_world, strip);
    scene.prepare();
    // A ray down the strip's normal meets it where its world-space triangles are, at (0.5, 0.5) of the quad.
    const vec3 centre(strip * vec4(0.5f, 0.5f, 0.0f, 1.0f));
    const vec3 normal = glm::normalize(vec3(turn * vec4(0, 0, 1, 0)));
    Ray ray;
    ray.origin = centre + 10.0f * normal;
    ray.direction = -normal;
    Hit hit;
    ASSERT_TRUE(scene.closest_hit(ray, hit));
    EXPECT_EQ(hit.instance, thin);
    EXPECT_NEAR(hit.t, 10.0f, 1e-4f);
}

}  // namespace
}  // namespace celbound
