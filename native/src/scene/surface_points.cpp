// The surface point at a ray's hit: position, normals, uv, vertex colour and material, one hit at a time
// or several per SIMD instruction with the same bits.
#include "celbound/scene.hpp"

#include "base/simd_lanes.hpp"

#include <algorithm>
#include <cmath>

namespace celbound {

namespace {

// Cycles' Normal Map node in tangent space (svm_node_normal_map) with its strength (in tangent space, or
// Blender 3.x's mix of world normals): the normal map's texel
// at the point's uv (through the material's mapping) as 2·rgb − 1 in the interpolated object-space frame
// (tangent T, bitangent w·(N × T) with the interpolated sign w, the interpolated vertex normal N, or the face
// normal of a flat mesh), to world space by the instance's normal matrix, then mixed with the unbent
// shading normal by the strength. Worked out on the object's side of the surface and turned to the ray as
// the shading normal was, so that surface_at and surfaces_at give the same bits.
void bend_shading_normal(const Instance& inst, const MeshData& d, const Material& m, const Hit& hit, SurfacePoint& s) {
    const uvec3 tri = d.triangles[hit.triangle];
    const float b0 = 1.0f - hit.b1 - hit.b2;
    const vec4 tangent = d.tangents[tri.x] * b0 + d.tangents[tri.y] * hit.b1 + d.tangents[tri.z] * hit.b2;
    const vec3 t(tangent);
    const vec3 n = d.normals.empty() ? face_normal(d, hit.triangle)
                                     : d.normals[tri.x] * b0 + d.normals[tri.y] * hit.b1 + d.normals[tri.z] * hit.b2;
    const vec3 texel(sample_texture(*m.normal_texture, m.texture_mapping.apply(s.uv)));
    vec3 c = 2.0f * (texel - vec3(0.5f));
    const float strength = std::max(m.normal_strength, 0.0f);
    if (!m.normal_strength_world) {
        c.x *= strength;
        c.y *= strength;
        c.z = glm::mix(1.0f, c.z, std::min(strength, 1.0f));
    }
    const vec3 object_bent = c.x * t + c.y * (tangent.w * glm::cross(n, t)) + c.z * n;
    const vec3 zero(0.0f);
    vec3 bent = unit_vector(inst.normal_to_world * unit_vector(object_bent, zero), zero);
    const vec3 unbent = s.back_facing ? -s.shading_normal : s.shading_normal;
    if (m.normal_strength_world && m.normal_strength != 1.0f && bent != zero)
        bent = unit_vector(unbent + (bent - unbent) * strength, zero);
    if (bent == zero) return;  // a texel that cancels the frame: the normal stays
    s.shading_normal = s.back_facing ? -bent : bent;
}

}  // namespace

// Bends the point's shading normal where its material has a normal map and its mesh tangents.
void Scene::apply_normal_map(const Hit& hit, SurfacePoint& s) const {
    const Instance& inst = instances_[hit.instance];
    const MeshData& d = meshes_[inst.mesh]->data;
    if (d.tangents.empty()) return;
    const Material& m = material(s.material);
    if (m.normal_texture) bend_shading_normal(inst, d, m, hit, s);
}

SurfacePoint Scene::surface_at(const Ray& ray, const Hit& hit) const {
    const Instance& inst = instances_[hit.instance];
    const MeshData& d = meshes_[inst.mesh]->data;
    const uvec3 tri = d.triangles[hit.triangle];
    const float b0 = 1.0f - hit.b1 - hit.b2;
    SurfacePoint s{};
    s.position = ray.origin + ray.direction * hit.t;
    const vec3 object_ng = glm::cross(d.positions[tri.y] - d.positions[tri.x], d.positions[tri.z] - d.positions[tri.x]);
    // Only directions matter: each vector is made unit length before and after the normal matrix, so that
    // huge triangles, normals or scales cannot overflow (the normal matrix itself is scaled to entries <= 1).
    vec3 ng = unit_vector(inst.normal_to_world * unit_vector(object_ng, vec3(0.0f, 0.0f, 1.0f)), vec3(0.0f, 0.0f, 1.0f));
    vec3 ns = ng;
    if (!d.normals.empty()) {
        const vec3 object_ns = d.normals[tri.x] * b0 + d.normals[tri.y] * hit.b1 + d.normals[tri.z] * hit.b2;
        // Zero-length or cancelling vertex normals fall back to the face normal.
        const vec3 zero(0.0f);
        const vec3 world_ns = unit_vector(inst.normal_to_world * unit_vector(object_ns, zero), zero);
        // As given, also where it points behind the face (custom normals in the face's plane, normals
        // transferred from a proxy): Cycles turns it only with the face, to the ray.
        if (world_ns != zero) ns = world_ns;
    }
    // Two-sided: face the ray.
    const bool back_facing = glm::dot(ng, ray.direction) > 0.0f;
    if (back_facing) {
        ng = -ng;
        ns = -ns;
    }
    s.geometric_normal = ng;
    s.shading_normal = ns;
    s.back_facing = back_facing;
    if (!d.uvs.empty()) s.uv = d.uvs[tri.x] * b0 + d.uvs[tri.y] * hit.b1 + d.uvs[tri.z] * hit.b2;
    if (!d.colors.empty()) {
        s.color = d.colors[tri.x] * b0 + d.colors[tri.y] * hit.b1 + d.colors[tri.z] * hit.b2;
        s.colored = true;
    }
    s.material = material_index_of(inst, hit.triangle);
    s.object_id = inst.object_id;
    apply_normal_map(hit, s);
    return s;
}

namespace {

// Vectors of lanes for surfaces_at: each function repeats, lane by lane, the glm or geometry.hpp function
// named beside it, operation for operation.
template <class V>
struct Vec3s {
    typename V::F x, y, z;
};

template <class V>
Vec3s<V> load3(const float (*a)[V::width], int k) {  // rows 3k, 3k + 1, 3k + 2 of lanes
    return {V::load(a[0 + 3 * k]), V::load(a[1 + 3 * k]), V::load(a[2 + 3 * k])};
}

template <class V>
Vec3s<V> select3(typename V::M m, const Vec3s<V>& a, const Vec3s<V>& b) {
    return {V::select(m, a.x, b.x), V::select(m, a.y, b.y), V::select(m, a.z, b.z)};
}

template <class V>
Vec3s<V> neg3(const Vec3s<V>& a) {
    return {V::neg(a.x), V::neg(a.y), V::neg(a.z)};
}

template <class V>
typename V::F dot3(const Vec3s<V>& a, const Vec3s<V>& b) {  // glm::dot: (x*x' + y*y') + z*z'
    return V::add(V::add(V::mul(a.x, b.x), V::mul(a.y, b.y)), V::mul(a.z, b.z));
}

template <class V>
Vec3s<V> cross3(const Vec3s<V>& a, const Vec3s<V>& b) {  // glm::cross
    return {V::sub(V::mul(a.y, b.z), V::mul(b.y, a.z)), V::sub(V::mul(a.z, b.x), V::mul(b.z, a.x)),
            V::sub(V::mul(a.x, b.y), V::mul(b.x, a.y))};
}

// mat3 * v for a matrix per lane, m[c][r] the lanes of column c, row r: (m0r * x + m1r * y) + m2r * z.
template <class V>
Vec3s<V> transform3(const typename V::F (&m)[3][3], const Vec3s<V>& v) {
    typename V::F r[3];
    for (int i = 0; i < 3; ++i) r[i] = V::add(V::add(V::mul(m[0][i], v.x), V::mul(m[1][i], v.y)), V::mul(m[2][i], v.z));
    return {r[0], r[1], r[2]};
}

template <class V>
Vec3s<V> unit_vector3(const Vec3s<V>& v, const vec3& fallback) {  // unit_vector (geometry.hpp)
    // m = std::max({|x|, |y|, |z|}), which folds left with std::max.
    const typename V::F m = V::std_max(V::std_max(V::abs(v.x), V::abs(v.y)), V::abs(v.z));
    const typename V::M ok = V::both(V::gt(m, V::splat(0.0f)), V::lt(m, V::splat(kInfinity)));
    const Vec3s<V> s{V::div(v.x, m), V::div(v.y, m), V::div(v.z, m)};
    const typename V::F length = V::sqrt(dot3<V>(s, s));
    return select3<V>(ok, {V::div(s.x, length), V::div(s.y, length), V::div(s.z, length)},
                      {V::splat(fallback.x), V::splat(fallback.y), V::splat(fallback.z)});
}

}  // namespace

void Scene::surfaces_at(std::span<const Ray> rays, std::span<const Hit> hits, std::span<SurfacePoint> result) const {
    using V = lanes::Baseline;
    using F = typename V::F;
    constexpr int n = V::width;
    const std::size_t count = std::min({rays.size(), hits.size(), result.size()});
    std::size_t next = 0;
    for (;;) {
        // The next n hits (fewer at the end; the rest of the lanes repeat the first).
        std::size_t lane_of[n];
        int lanes = 0;
        for (; next < count && lanes < n; ++next)
            if (hits[next].found()) lane_of[lanes++] = next;
        if (lanes == 0) return;
        for (int k = lanes; k < n; ++k) lane_of[k] = lane_of[0];
        // Gathered by lane: vertex positions, vertex normals (0 without), the instance's normal matrix, ray.
        alignas(16) float p[9][n], nv[9][n], nm[9][n], o[3][n], d[3][n], t[n], b1[n], b2[n];
        unsigned smooth = 0;
        for (int k = 0; k < n; ++k) {
            const Hit& hit = hits[lane_of[k]];
            const Ray& ray = rays[lane_of[k]];
            const Instance& inst = instances_[hit.instance];
            const MeshData& md = meshes_[inst.mesh]->data;
            const uvec3 tri = md.triangles[hit.triangle];
            for (int v = 0; v < 3; ++v)
                for (int c = 0; c < 3; ++c) {
                    p[3 * v + c][k] = md.positions[tri[v]][c];
                    nv[3 * v + c][k] = md.normals.empty() ? 0.0f : md.normals[tri[v]][c];
                    nm[3 * v + c][k] = inst.normal_to_world[v][c];
                }
            if (!md.normals.empty()) smooth |= 1u << k;
            for (int c = 0; c < 3; ++c) {
                o[c][k] = ray.origin[c];
                d[c][k] = ray.direction[c];
            }
            t[k] = hit.t;
            b1[k] = hit.b1;
            b2[k] = hit.b2;
        }
        F normal_matrix[3][3];
        for (int c = 0; c < 3; ++c)
            for (int r = 0; r < 3; ++r) normal_matrix[c][r] = V::load(nm[3 * c + r]);
        const F w1 = V::load(b1), w2 = V::load(b2);
        const F w0 = V::sub(V::sub(V::splat(1.0f), w1), w2);  // 1 - b1 - b2
        const F tt = V::load(t);
        const Vec3s<V> dir{V::load(d[0]), V::load(d[1]), V::load(d[2])};
        const Vec3s<V> position{V::add(V::load(o[0]), V::mul(dir.x, tt)), V::add(V::load(o[1]), V::mul(dir.y, tt)),
                                V::add(V::load(o[2]), V::mul(dir.z, tt))};
        const Vec3s<V> p0 = load3<V>(p, 0), p1 = load3<V>(p, 1), p2 = load3<V>(p, 2);
        const Vec3s<V> e1{V::sub(p1.x, p0.x), V::sub(p1.y, p0.y), V::sub(p1.z, p0.z)};
        const Vec3s<V> e2{V::sub(p2.x, p0.x), V::sub(p2.y, p0.y), V::sub(p2.z, p0.z)};
        const vec3 up(0.0f, 0.0f, 1.0f), zero(0.0f);
        Vec3s<V> ng = unit_vector3<V>(transform3<V>(normal_matrix, unit_vector3<V>(cross3<V>(e1, e2), up)), up);
        // Interpolated normals: (n0 * b0 + n1 * b1) + n2 * b2.
        const Vec3s<V> n0 = load3<V>(nv, 0), n1 = load3<V>(nv, 1), n2 = load3<V>(nv, 2);
        const Vec3s<V> object_ns{V::add(V::add(V::mul(n0.x, w0), V::mul(n1.x, w1)), V::mul(n2.x, w2)),
                                 V::add(V::add(V::mul(n0.y, w0), V::mul(n1.y, w1)), V::mul(n2.y, w2)),
                                 V::add(V::add(V::mul(n0.z, w0), V::mul(n1.z, w1)), V::mul(n2.z, w2))};
        const Vec3s<V> world_ns = unit_vector3<V>(transform3<V>(normal_matrix, unit_vector3<V>(object_ns, zero)), zero);
        // world_ns != 0 (a zero vector comes only from the fallback).
        const F z = V::splat(0.0f);
        const unsigned nonzero =
            ~V::bits(V::both(V::both(V::eq(world_ns.x, z), V::eq(world_ns.y, z)), V::eq(world_ns.z, z)));
        const unsigned back_facing = V::bits(V::gt(dot3<V>(ng, dir), z));
        // Lane values for the scalar assembly below: position, ng, world_ns (each also negated: -x is exact).
        alignas(16) float out[5][3][n];
        const Vec3s<V> rows[5] = {position, ng, neg3<V>(ng), world_ns, neg3<V>(world_ns)};
        for (int r = 0; r < 5; ++r) {
            V::store(out[r][0], rows[r].x);
            V::store(out[r][1], rows[r].y);
            V::store(out[r][2], rows[r].z);
        }
        auto lane = [&out](int r, int k) { return vec3(out[r][0][k], out[r][1][k], out[r][2][k]); };
        for (int k = 0; k < lanes; ++k) {
            const std::size_t i = lane_of[k];
            const Hit& hit = hits[i];
            const Instance& inst = instances_[hit.instance];
            const MeshData& md = meshes_[inst.mesh]->data;
            SurfacePoint& s = result[i];
            s = SurfacePoint{};
            s.position = lane(0, k);
            // As surface_at: ns = ng, or the interpolated normal; both turned to the ray.
            const bool interpolated = (smooth >> k) & (nonzero >> k) & 1u;
            s.back_facing = (back_facing >> k) & 1u;
            s.geometric_normal = lane(s.back_facing ? 2 : 1, k);
            s.shading_normal = interpolated ? lane(s.back_facing ? 4 : 3, k) : lane(s.back_facing ? 2 : 1, k);
            const uvec3 tri = md.triangles[hit.triangle];
            const float b0 = 1.0f - hit.b1 - hit.b2;
            if (!md.uvs.empty()) s.uv = md.uvs[tri.x] * b0 + md.uvs[tri.y] * hit.b1 + md.uvs[tri.z] * hit.b2;
            if (!md.colors.empty()) {
                s.color = md.colors[tri.x] * b0 + md.colors[tri.y] * hit.b1 + md.colors[tri.z] * hit.b2;
                s.colored = true;
            }
            s.material = material_index_of(inst, hit.triangle);
            s.object_id = inst.object_id;
            apply_normal_map(hit, s);
        }
    }
}

}  // namespace celbound
