// Longer than 400 lines: building the cache, looking it up and bounding it share the grid and cube
// conventions at the top of this file (docs/indirect.md).
#include "indirect/irradiance_cache.hpp"

#include "base/simd_lanes.hpp"
#include "celbound/errors.hpp"
#include "celbound/scene.hpp"
#include "geometry/sampling.hpp"
#include "lighting/direct_light.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>

#include <glm/gtc/quaternion.hpp>
#include <glm/gtx/component_wise.hpp>

namespace celbound {

namespace {

// The share of a probe's rays that may meet back faces before it counts as inside geometry (as DDGI's
// probe classification: a probe in the open sees front faces only, one inside a closed mesh or under a
// one-sided ground sees back faces in a large share of directions).
constexpr float kBackFaceShare = 0.25f;
// The most probes an automatic grid gets (the build traces rays × probes).
constexpr long long kMaxGridProbes = 16384;
// Interpolation weight of an invalid probe, relative to a valid one.
constexpr float kInvalidWeight = 1e-3f;
// The facing weight's floor: a probe behind the surface still counts a little, so that the weights never
// all vanish and the interpolation stays continuous.
constexpr float kFacingFloor = 0.05f;

const vec3 kFaceAxis[6] = {{1.0f, 0.0f, 0.0f}, {-1.0f, 0.0f, 0.0f}, {0.0f, 1.0f, 0.0f},
                           {0.0f, -1.0f, 0.0f}, {0.0f, 0.0f, 1.0f}, {0.0f, 0.0f, -1.0f}};

// A cube's value for unit normal n: Σ_i e_i·n_i² + o_i·n_i, with the even part e_i = (face(+e_i) +
// face(−e_i))/2 weighted as the ambient cube weights it and the odd part o_i = (face(+e_i) − face(−e_i))/2
// linear in n, as irradiance's odd (first-order) part is exactly: the faces are cosine lobes, whose
// difference (1/2π)∫ L(ω) ω_i dω is the first moment. (Σ n_i² · face(sign n_i, i), the classic ambient cube,
// agrees on the axes and makes the odd part n_i·|n_i|: flat near each axis, too dark between two lit
// faces, too bright turned towards an unlit one.) At least 0 after interpolation. As weights of the faces: plus_i = (w_i + n_i)/2 for face(+e_i),
// minus_i = (w_i − n_i)/2 for face(−e_i), with w_i = n_i² / Σ n_j² (1 up to rounding).
struct CubeLookup {
    float plus[3];
    float minus[3];
};

CubeLookup cube_lookup(const vec3& n, const vec3& w) {
    CubeLookup look{};
    for (int i = 0; i < 3; ++i) {
        look.plus[i] = 0.5f * (w[i] + n[i]);
        look.minus[i] = 0.5f * (w[i] - n[i]);
    }
    return look;
}

// Direction k of n on the unit sphere: a spherical Fibonacci point set (equal areas, stratified in z).
vec3 fibonacci_direction(int k, int n) {
    constexpr double golden_angle = 2.39996322972865332;
    const double z = 1.0 - (2.0 * k + 1.0) / n;
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double phi = golden_angle * k;
    return vec3(static_cast<float>(r * std::cos(phi)), static_cast<float>(r * std::sin(phi)), static_cast<float>(z));
}

// Positions the cache answers: finite and far from float's range, so that its differences cannot overflow.
bool in_range(const vec3& p) {
    constexpr float limit = 1e30f;
    return std::abs(p.x) < limit && std::abs(p.y) < limit && std::abs(p.z) < limit;
}

// A box's diagonal, in double: float's length overflows for coordinates past 1e19.
double diagonal(const vec3& size) { return glm::length(glm::dvec3(size)); }

// The union of the instances' world boxes, skipping boxes beyond in_range (the cache gives no light
// there); empty without geometry.
Bounds3 geometry_bounds(const Scene& scene, double max_diagonal) {
    Bounds3 all;
    for (const Instance& inst : scene.instances()) {
        const Mesh& mesh = *scene.meshes()[inst.mesh];
        if (mesh.bvh.nodes.empty()) continue;
        const Bounds3 b = transform_bounds(inst.object_to_world, mesh.bvh.nodes[0].box);
        if (is_empty(b) || !in_range(b.lo) || !in_range(b.hi)) continue;
        if (diagonal(b.hi - b.lo) > max_diagonal) continue;
        grow(all, b);
    }
    return all;
}

// A grid over `box` (grown by `pad` of its size) with `resolution` probes along its longest side.
ProbeGrid make_grid(Bounds3 box, glm::ivec3 dims, float falloff_cells) {
    ProbeGrid g;
    const vec3 size = glm::max(box.hi - box.lo, vec3(1e-6f * std::max(1.0f, glm::compMax(box.hi - box.lo))));
    g.box = Bounds3{box.lo, box.lo + size};
    g.dims = glm::max(dims, glm::ivec3(2));
    g.cell = size / vec3(g.dims);
    g.normal_bias = 0.3f * std::min({g.cell.x, g.cell.y, g.cell.z});
    g.falloff = falloff_cells * std::max({g.cell.x, g.cell.y, g.cell.z});
    return g;
}

// The probe counts of an automatic grid: `resolution` along its longest side and proportionally fewer along
// the others (at least 4 along every axis: a flat scene still gets probes above and below its figures'
// middles), coarsened evenly where that would exceed kMaxGridProbes (a cubic scene).
glm::ivec3 dims_for(const vec3& size, int resolution) {
    const float longest = std::max({size.x, size.y, size.z});
    if (!(longest > 0.0f)) return glm::ivec3(4);
    for (int r = std::max(4, resolution);; r = std::max(4, r * 7 / 8)) {
        glm::ivec3 d;
        for (int a = 0; a < 3; ++a) d[a] = static_cast<int>(std::ceil(static_cast<float>(r) * size[a] / longest));
        d = glm::clamp(d, glm::ivec3(4), glm::ivec3(r));
        if (r == 4 || static_cast<long long>(d.x) * d.y * d.z <= kMaxGridProbes) return d;
    }
}

Bounds3 grown(const Bounds3& b, float relative, float absolute) {
    const vec3 m = (b.hi - b.lo) * relative + vec3(absolute);
    return Bounds3{b.lo - m, b.hi + m};
}

// The weight of a grid at p: 1 deep inside, falling linearly to 0 over `falloff` at its faces.
float grid_weight(const ProbeGrid& g, const vec3& p) {
    if (g.falloff <= 0.0f) return 1.0f;
    const vec3 inside = glm::min(p - g.box.lo, g.box.hi - p);
    const float d = std::min({inside.x, inside.y, inside.z});
    return std::clamp(d / g.falloff, 0.0f, 1.0f);
}

// The grid's interpolation at p for unit normal n (w: the cube's even weights, n_i² normalised): per corner
// c of the cell (dx = c & 1, dy = c >> 1 & 1, dz = c >> 2), the trilinear weight times the facing weight (a
// valid probe's, or kInvalidWeight of it), then Σ weight·cube / Σ weight in corner order, at least 0. Four
// corners per SIMD instruction, each lane the scalar expression's operations in their order (IEEE, no fused
// multiply-add): the same bits as corner by corner, at a quarter of the square roots and divisions.
float grid_value(const ProbeGrid& g, const vec3& p, const vec3& n, const vec3& w) {
    using V = lanes::Baseline;
    static_assert(V::width == 4);
    using F = typename V::F;
    const vec3 q = p + n * g.normal_bias;
    const vec3 f = glm::clamp((q - g.box.lo) / g.cell - 0.5f, vec3(0.0f), vec3(g.dims - 1));
    const glm::ivec3 i0 = glm::min(glm::ivec3(glm::floor(f)), g.dims - 2);
    const vec3 t = f - vec3(i0);
    const float eps = 1e-3f * std::min({g.cell.x, g.cell.y, g.cell.z});
    // The cube's value for the normal, Σ_i plus_i·face(+e_i) + minus_i·face(−e_i) (cube_lookup), with
    // weights that are the same for every corner.
    const CubeLookup look = cube_lookup(n, w);
    // Per corner: the probe's grid coordinates, the trilinear factors, its cube's value and validity.
    alignas(16) float cx[8], cy[8], cz[8], tx[8], ty[8], tz[8], value[8], invalid[8];
    for (int c = 0; c < 8; ++c) {
        const int dx = c & 1, dy = (c >> 1) & 1, dz = (c >> 2) & 1;
        const int x = i0.x + dx, y = i0.y + dy, z = i0.z + dz;
        cx[c] = static_cast<float>(x);
        cy[c] = static_cast<float>(y);
        cz[c] = static_cast<float>(z);
        tx[c] = dx ? t.x : 1.0f - t.x;
        ty[c] = dy ? t.y : 1.0f - t.y;
        tz[c] = dz ? t.z : 1.0f - t.z;
        const std::size_t k = g.index(x, y, z);
        const float* face = g.probes[k].face;
        // Axis by axis (plus·face₊ + minus·face₋), summed x + y, then + z.
        value[c] = ((look.plus[0] * face[0] + look.minus[0] * face[1]) + (look.plus[1] * face[2] + look.minus[1] * face[3])) +
                   (look.plus[2] * face[4] + look.minus[2] * face[5]);
        invalid[c] = g.valid[k] ? 1.0f : kInvalidWeight;  // × 1 leaves a valid probe's weight as it is
    }
    alignas(16) float weights[8], weighted[8];
    const F half = V::splat(0.5f), one = V::splat(1.0f);
    for (int h = 0; h < 8; h += 4) {
        // d = probe_position(x, y, z) - p, probe_position = lo + (i + 0.5) * cell.
        const F dx = V::sub(V::add(V::splat(g.box.lo.x), V::mul(V::add(V::load(cx + h), half), V::splat(g.cell.x))), V::splat(p.x));
        const F dy = V::sub(V::add(V::splat(g.box.lo.y), V::mul(V::add(V::load(cy + h), half), V::splat(g.cell.y))), V::splat(p.y));
        const F dz = V::sub(V::add(V::splat(g.box.lo.z), V::mul(V::add(V::load(cz + h), half), V::splat(g.cell.z))), V::splat(p.z));
        // facing = 0.5 (dot(d, n) / (length(d) + eps) + 1), glm's dot (x + y) + z.
        const F dn = V::add(V::add(V::mul(dx, V::splat(n.x)), V::mul(dy, V::splat(n.y))), V::mul(dz, V::splat(n.z)));
        const F length = V::sqrt(V::add(V::add(V::mul(dx, dx), V::mul(dy, dy)), V::mul(dz, dz)));
        const F facing = V::mul(half, V::add(V::div(dn, V::add(length, V::splat(eps))), one));
        const F w_tri = V::mul(V::mul(V::load(tx + h), V::load(ty + h)), V::load(tz + h));
        const F weight =
            V::mul(V::mul(w_tri, V::add(V::mul(facing, facing), V::splat(kFacingFloor))), V::load(invalid + h));
        V::store(weights + h, weight);
        V::store(weighted + h, V::mul(weight, V::load(value + h)));
    }
    float sum_w = 0.0f, sum_wv = 0.0f;
    for (int c = 0; c < 8; ++c) {
        sum_w += weights[c];
        sum_wv += weighted[c];
    }
    return sum_w > 0.0f ? std::max(0.0f, sum_wv / sum_w) : 0.0f;
}

// What a normal cone allows of a cube's weights (cube_lookup): per axis, the range of the even weight n_i²
// over the cone, and the cone itself for the odd part. With a margin of a milliradian on the angles and
// 1e-6 on the weights, for the rounding of the float normal and of its normalisation.
struct CubeWeights {
    double lo[3] = {0.0, 0.0, 0.0};
    double hi[3] = {1.0, 1.0, 1.0};
    glm::dvec3 axis{0.0, 0.0, 1.0};
    double theta = 2.0 * kPi;  // the cone's half-angle with the margin; ≥ π: every direction
};

CubeWeights cube_weights(const NormalCone& cone) {
    CubeWeights w;
    constexpr double margin = 1e-3;
    const glm::dvec3 axis(cone.axis);
    if (!(glm::length(axis) > 0.0)) return w;  // no axis: every direction (the defaults)
    w.axis = glm::normalize(axis);
    w.theta = static_cast<double>(cone.half_angle) + margin;
    if (cone.half_angle >= 0.5f * kPi) return w;
    for (int i = 0; i < 3; ++i) {
        const double to_plus = angle_between(cone.axis, kFaceAxis[2 * i]);  // angle to +e_i, in [0, π]
        const double to_pole = std::min(to_plus, kPi - to_plus);            // to the nearer of ±e_i
        // |n_i| = cos(angle to the nearer pole) over the cone: largest nearest the pole, smallest farthest.
        const double nearest = std::max(0.0, to_pole - w.theta);
        const double farthest = std::min(0.5 * kPi, to_pole + w.theta);
        w.hi[i] = std::min(1.0, std::cos(nearest) * std::cos(nearest) + 1e-6);
        w.lo[i] = std::max(0.0, std::cos(farthest) * std::cos(farthest) - 1e-6);
    }
    return w;
}

// The least (or, with largest, the greatest) value of a cube over the cone. Its even part Σ w_i·e_i
// (e_i = (face(+e_i) + face(−e_i))/2) over the weights the cone allows (w_i in [lo_i, hi_i], Σ w_i = 1):
// each axis takes its lower weight, then the rest goes to the axes with the least (greatest) e first, up to
// their upper weights — the optimum of a linear function over a box cut by the simplex. Its odd part o·n
// (o_i = (face(+e_i) − face(−e_i))/2) over the cone: |o| times the cosine of the angle from o to the
// cone's nearest (farthest) direction. The two parts are taken apart, which can only widen the range.
double cube_extreme(const AmbientCube& c, const CubeWeights& w, bool largest) {
    double even[3];
    glm::dvec3 odd;
    for (int i = 0; i < 3; ++i) {
        const double plus = c.face[2 * i], minus = c.face[2 * i + 1];
        even[i] = 0.5 * (plus + minus);
        odd[i] = 0.5 * (plus - minus);
    }
    int order[3] = {0, 1, 2};
    std::sort(order, order + 3, [&](int a, int b) { return largest ? even[a] > even[b] : even[a] < even[b]; });
    double rest = 1.0, sum = 0.0;
    for (int i = 0; i < 3; ++i) {
        sum += w.lo[i] * even[i];
        rest -= w.lo[i];
    }
    for (const int i : order) {
        const double extra = std::clamp(rest, 0.0, w.hi[i] - w.lo[i]);
        sum += extra * even[i];
        rest -= extra;
    }
    const double length = glm::length(odd);
    if (!(length > 0.0)) return sum;
    const double psi = std::acos(std::clamp(glm::dot(w.axis, odd) / length, -1.0, 1.0));  // from the axis to o
    const double angle = largest ? std::max(0.0, psi - w.theta) : std::min(static_cast<double>(kPi), psi + w.theta);
    return sum + length * std::cos(angle);
}

// Probe index range per axis that trilinear interpolation can use for lookup positions in [lo, hi]. The
// slack covers the float rounding of a pixel's lookup position (relative to its coordinates' magnitude).
void probe_range(const ProbeGrid& g, const vec3& lo, const vec3& hi, glm::ivec3& first, glm::ivec3& last) {
    const float magnitude = std::max({glm::compMax(glm::abs(lo)), glm::compMax(glm::abs(hi)), glm::compMax(glm::abs(g.box.lo)),
                                      glm::compMax(glm::abs(g.box.hi))});
    const vec3 slack = vec3(1e-3f) + vec3(1e-5f * magnitude) / g.cell;
    const vec3 f_lo = glm::clamp((lo - g.box.lo) / g.cell - 0.5f - slack, vec3(0.0f), vec3(g.dims - 1));
    const vec3 f_hi = glm::clamp((hi - g.box.lo) / g.cell - 0.5f + slack, vec3(0.0f), vec3(g.dims - 1));
    first = glm::min(glm::ivec3(glm::floor(f_lo)), g.dims - 2);
    last = glm::min(glm::ivec3(glm::floor(f_hi)), g.dims - 2) + 1;
}

// A rotation drawn from a probe's index (a uniform random rotation from three hashed numbers in [0, 1),
// Shoemake's method), so that neighbouring probes sample the sphere along different directions.
glm::mat3 probe_rotation(std::uint64_t index) {
    auto unit = [](std::uint64_t h) {  // the finaliser of MurmurHash3's 64-bit variant, to 53 bits
        h ^= h >> 33;
        h *= 0xff51afd7ed558ccdULL;
        h ^= h >> 33;
        h *= 0xc4ceb9fe1a85ec53ULL;
        h ^= h >> 33;
        return static_cast<double>(h >> 11) * 0x1.0p-53;
    };
    const double u1 = unit(3 * index + 1), u2 = unit(3 * index + 2), u3 = unit(3 * index + 3);
    const double a = std::sqrt(1.0 - u1), b = std::sqrt(u1);
    const glm::dquat q(b * std::cos(2.0 * kPi * u3), a * std::sin(2.0 * kPi * u2), a * std::cos(2.0 * kPi * u2),
                       b * std::sin(2.0 * kPi * u3));
    return glm::mat3(glm::mat3_cast(q));
}

// The one-bounce cube of a probe: for each ray (the probe's turned direction set), the radiance a bounce
// sample would gather there (albedo × direct light with shadows, as the path estimator's samples; where
// more than light_samples lights need a shadow ray there, an unbiased estimate of it from that many rays),
// weighted by the ray's cosine with each face axis; 4/N · Σ L·max(0, d·ω) estimates (1/π) ∫ L(ω) max(0, d·ω) dω.
void bake_probe(const Scene& scene, const vec3& position, std::uint64_t index, const IrradianceCacheOptions& o,
                AmbientCube& cube, std::uint8_t& valid, std::uint64_t& rays) {
    ShadingCounters counters;
    std::vector<LightTerm> terms;
    double sums[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    int back = 0;
    const glm::mat3 turn = probe_rotation(index);
    for (int k = 0; k < o.rays; ++k) {
        const vec3 dir = glm::normalize(turn * fibonacci_direction(k, o.rays));
        Ray ray;
        ray.origin = position;
        ray.direction = dir;
        ++rays;
        Hit hit;
        if (!scene.closest_hit(ray, hit)) continue;
        const SurfacePoint q = scene.surface_at(ray, hit);
        if (q.back_facing) ++back;
        const float a = albedo(scene.material(q.material), q);
        if (!(a > 0.0f)) continue;
        // The hit's light sampling offset, from the probe's index and the ray's.
        const float u = unit_float(pcg_hash(pcg_hash(static_cast<std::uint32_t>(index)) + static_cast<std::uint32_t>(k)));
        const double radiance =
            static_cast<double>(a) * sampled_direct_lighting(scene, q, o.shadows, std::max(1, o.light_samples), u, terms, counters);
        for (int f = 0; f < 6; ++f) {
            const double c = glm::dot(dir, kFaceAxis[f]);
            if (c > 0.0) sums[f] += radiance * c;
        }
    }
    for (int f = 0; f < 6; ++f) cube.face[f] = static_cast<float>(4.0 * sums[f] / o.rays);
    valid = static_cast<float>(back) <= kBackFaceShare * static_cast<float>(o.rays) ? 1 : 0;
    rays += counters.shadow_rays;
}

// Calls visit(n, off_axes, index) for the probe at p and each of its 26 neighbours inside the grid, z, then
// y, then x ascending (`off_axes`: along how many axes n differs from p).
template <class Visit>
void for_each_neighbour(const ProbeGrid& g, const glm::ivec3& p, Visit&& visit) {
    for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
                const glm::ivec3 n = p + glm::ivec3(dx, dy, dz);
                if (glm::any(glm::lessThan(n, glm::ivec3(0))) || glm::any(glm::greaterThanEqual(n, g.dims))) continue;
                visit(n, std::abs(dx) + std::abs(dy) + std::abs(dz), g.index(n.x, n.y, n.z));
            }
}

// Each valid probe's cube becomes the weighted mean of its own and those of its valid 26 neighbours that it
// sees (the segment between the two probes meets nothing): tent weights 1, 1/2, 1/4, 1/8 by the number of
// axes they are off by. Each probe's 64 directions (rotated per probe) see a small object far away by one
// ray or none; the mean over the neighbourhood's some 1,700 directions turns those hits into a smooth
// field without reaching through walls.
void filter_probes(const Scene& scene, ProbeGrid& g, ThreadPool& pool, const PollFn& poll,
                   std::atomic<std::uint64_t>& rays) {
    std::vector<AmbientCube> out = g.probes;
    const auto rows_y = static_cast<std::size_t>(g.dims.y);
    pool.parallel_for(static_cast<std::size_t>(g.dims.z) * rows_y, [&](std::size_t row) {
        const int y = static_cast<int>(row % rows_y), z = static_cast<int>(row / rows_y);
        std::uint64_t local = 0;
        for (int x = 0; x < g.dims.x; ++x) {
            const std::size_t i = g.index(x, y, z);
            if (!g.valid[i]) continue;
            const vec3 from = g.probe_position(x, y, z);
            double sum[6] = {0, 0, 0, 0, 0, 0}, weights = 0.0;
            for_each_neighbour(g, glm::ivec3(x, y, z), [&](const glm::ivec3& n, int off_axes, std::size_t j) {
                if (!g.valid[j]) return;
                if (j != i) {
                    Ray ray;
                    ray.origin = from;
                    ray.direction = g.probe_position(n.x, n.y, n.z) - from;
                    ray.t_max = 1.0f;
                    ++local;
                    if (scene.any_hit(ray)) return;
                }
                const double w = 1.0 / static_cast<double>(1 << off_axes);
                for (int f = 0; f < 6; ++f) sum[f] += w * g.probes[j].face[f];
                weights += w;
            });
            for (int f = 0; f < 6; ++f) out[i].face[f] = static_cast<float>(sum[f] / weights);
        }
        rays += local;
    }, poll);
    g.probes = std::move(out);
}

// Gives each invalid probe the mean of its valid neighbours (26-neighbourhood), a few rings deep; those
// with none within reach take the grid's mean of valid probes. Probes inside geometry then neither darken
// nor light the surfaces next to them.
void fill_invalid(ProbeGrid& g) {
    std::vector<std::uint8_t> known = g.valid;
    for (int pass = 0; pass < 3; ++pass) {
        std::vector<std::uint8_t> next = known;
        bool changed = false;
        for (int z = 0; z < g.dims.z; ++z)
            for (int y = 0; y < g.dims.y; ++y)
                for (int x = 0; x < g.dims.x; ++x) {
                    const std::size_t i = g.index(x, y, z);
                    if (known[i]) continue;
                    double sum[6] = {0, 0, 0, 0, 0, 0};
                    int count = 0;
                    for_each_neighbour(g, glm::ivec3(x, y, z), [&](const glm::ivec3&, int, std::size_t j) {
                        if (!known[j]) return;
                        for (int f = 0; f < 6; ++f) sum[f] += g.probes[j].face[f];
                        ++count;
                    });
                    if (count == 0) continue;
                    for (int f = 0; f < 6; ++f) g.probes[i].face[f] = static_cast<float>(sum[f] / count);
                    next[i] = 1;
                    changed = true;
                }
        known = std::move(next);
        if (!changed) break;
    }
    double mean[6] = {0, 0, 0, 0, 0, 0};
    std::size_t count = 0;
    for (std::size_t i = 0; i < g.probes.size(); ++i)
        if (g.valid[i]) {
            for (int f = 0; f < 6; ++f) mean[f] += g.probes[i].face[f];
            ++count;
        }
    for (std::size_t i = 0; i < g.probes.size(); ++i)
        if (!known[i])
            for (int f = 0; f < 6; ++f) g.probes[i].face[f] = count ? static_cast<float>(mean[f] / static_cast<double>(count)) : 0.0f;
}

}  // namespace

std::vector<ProbeGrid> plan_grids(const Scene& scene, int resolution) {
    std::vector<ProbeGrid> grids;
    const Bounds3 all = geometry_bounds(scene, kInfinity);
    if (is_empty(all)) return grids;
    const Bounds3 global = grown(all, 0.02f, 1e-3f);
    const vec3 global_size = global.hi - global.lo;
    // Blender's irradiance volumes, as placed by the artist, finest first.
    for (const IrradianceVolume& v : scene.irradiance_volumes()) grids.push_back(make_grid(v.box, v.resolution, 1.0f));
    // Without them: a detail grid over the small objects, where the global grid's cells would be far larger
    // than they are (a figure on a 1 km ground plane). "Small": a box diagonal under a tenth of the scene's.
    // The grid reaches half the figures' extent beyond them, where their bounce (and the ground's onto
    // them) still matters.
    if (grids.empty()) {
        const Bounds3 small = geometry_bounds(scene, 0.1 * diagonal(global_size));
        if (!is_empty(small)) {
            const vec3 small_size = small.hi - small.lo;
            const Bounds3 detail = grown(small, 0.0f, 0.5f * std::max({small_size.x, small_size.y, small_size.z}) + 1e-3f);
            const vec3 size = detail.hi - detail.lo;
            if (std::max({size.x, size.y, size.z}) < 0.35f * std::max({global_size.x, global_size.y, global_size.z}))
                grids.push_back(make_grid(detail, dims_for(size, resolution), 1.0f));
        }
    }
    grids.push_back(make_grid(global, dims_for(global_size, resolution), 0.0f));
    for (ProbeGrid& g : grids) {
        const auto n = static_cast<std::size_t>(g.dims.x) * g.dims.y * g.dims.z;
        g.probes.assign(n, AmbientCube{});
        g.valid.assign(n, 1);
    }
    return grids;
}

const IrradianceCacheStats& IrradianceCache::prepare(const Scene& scene, const IrradianceCacheOptions& options,
                                                     ThreadPool& pool, const PollFn& poll) {
    if (built_ && options_ == options && content_version_ == scene.content_version()) {
        stats_.seconds = 0.0;
        stats_.reused = true;
        return stats_;
    }
    const auto start = std::chrono::steady_clock::now();
    built_ = false;
    grids_ = plan_grids(scene, options.resolution);
    std::vector<std::pair<std::uint32_t, std::uint32_t>> probes;  // (grid, probe)
    for (std::size_t g = 0; g < grids_.size(); ++g)
        for (std::size_t i = 0; i < grids_[g].probes.size(); ++i)
            probes.emplace_back(static_cast<std::uint32_t>(g), static_cast<std::uint32_t>(i));
    constexpr std::size_t kChunk = 16;
    constexpr double kBakeShare = 0.8;  // of the build's fractions: the bake traces most of its rays
    std::atomic<std::uint64_t> rays{0};
    try {
        pool.parallel_for(
            (probes.size() + kChunk - 1) / kChunk,
            [&](std::size_t chunk) {
                std::uint64_t local = 0;
                const std::size_t end = std::min(probes.size(), (chunk + 1) * kChunk);
                for (std::size_t k = chunk * kChunk; k < end; ++k) {
                    ProbeGrid& g = grids_[probes[k].first];
                    const std::size_t i = probes[k].second;
                    const auto x = static_cast<int>(i % static_cast<std::size_t>(g.dims.x));
                    const auto y = static_cast<int>((i / static_cast<std::size_t>(g.dims.x)) % static_cast<std::size_t>(g.dims.y));
                    const auto z = static_cast<int>(i / (static_cast<std::size_t>(g.dims.x) * g.dims.y));
                    bake_probe(scene, g.probe_position(x, y, z), k, options, g.probes[i], g.valid[i], local);
                }
                rays.fetch_add(local, std::memory_order_relaxed);
            },
            poll_slice(poll, 0.0, kBakeShare));
        // The filter passes share the rest of the fractions, one slice a grid, so progress never goes back.
        const double share = (1.0 - kBakeShare) / static_cast<double>(grids_.size());
        for (std::size_t g = 0; g < grids_.size(); ++g) {
            const double begin = kBakeShare + share * static_cast<double>(g);
            filter_probes(scene, grids_[g], pool, poll_slice(poll, begin, begin + share), rays);
        }
    } catch (...) {
        grids_.clear();
        throw;
    }
    stats_ = IrradianceCacheStats{};
    for (ProbeGrid& g : grids_) {
        for (const std::uint8_t v : g.valid) stats_.probes_invalid += v ? 0 : 1;
        fill_invalid(g);
        stats_.probes += g.probes.size();
        stats_.memory_bytes += g.probes.capacity() * sizeof(AmbientCube) + g.valid.capacity();
    }
    stats_.grids = grids_.size();
    stats_.rays = rays;
    stats_.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    options_ = options;
    content_version_ = scene.content_version();
    ++version_;
    built_ = true;
    return stats_;
}

float IrradianceCache::evaluate(const vec3& p, const vec3& normal) const {
    const float len2 = glm::dot(normal, normal);
    // A point or normal that is not finite (or beyond 1e30) gets no indirect light; bounds() allows 0 for
    // any box that reaches there.
    if (grids_.empty() || !(len2 > 0.0f) || !std::isfinite(len2) || !in_range(p)) return 0.0f;
    const vec3 n = normal / std::sqrt(len2);
    const vec3 n2 = n * n;
    const float norm = n2.x + n2.y + n2.z;  // 1 up to rounding: the cube's weights are divided by it
    const vec3 even = n2 / norm;
    float value = 0.0f, remaining = 1.0f;
    for (const ProbeGrid& g : grids_) {
        const float w = grid_weight(g, p);
        if (!(w > 0.0f)) continue;
        value += remaining * w * grid_value(g, p, n, even);
        remaining *= 1.0f - w;
        if (!(remaining > 0.0f)) break;
    }
    return value;
}

Interval IrradianceCache::bounds(const Bounds3& box, const NormalCone& cone) const {
    if (grids_.empty() || cone.is_empty()) return Interval{0.0, 0.0};
    constexpr double margin = 1e-5;  // see the end
    if (!in_range(box.lo) || !in_range(box.hi)) {
        double top = 0.0;
        for (const ProbeGrid& g : grids_)
            for (const AmbientCube& c : g.probes)
                for (const float f : c.face) top = std::max(top, static_cast<double>(f));
        // A cube's face weights plus_i, minus_i (cube_lookup) have positive parts summing to
        // (1 + Σ|n_i|)/2 ≤ (1 + √3)/2: no cube value exceeds that many times its largest face.
        constexpr double most = 0.5 * (1.0 + 1.7320508075688772);
        return Interval{0.0, top * most * (1.0 + margin) + margin * top};
    }
    const CubeWeights weights = cube_weights(cone);
    double lo = kInfinity, hi = 0.0, top = 0.0;
    for (const ProbeGrid& g : grids_) {
        // The grid's weight over the box: none where the box misses its interior, and all of it where the
        // box lies a falloff inside (the grids after it then have no weight anywhere in the box).
        const bool reaches = g.falloff <= 0.0f || (glm::all(glm::lessThanEqual(box.lo, g.box.hi)) &&
                                                   glm::all(glm::greaterThanEqual(box.hi, g.box.lo)));
        if (!reaches) continue;
        const vec3 bias(g.normal_bias * 1.001f);
        glm::ivec3 first, last;
        probe_range(g, box.lo - bias, box.hi + bias, first, last);
        for (int z = first.z; z <= last.z; ++z)
            for (int y = first.y; y <= last.y; ++y)
                for (int x = first.x; x <= last.x; ++x) {
                    const AmbientCube& c = g.probes[g.index(x, y, z)];
                    lo = std::min(lo, cube_extreme(c, weights, false));
                    hi = std::max(hi, cube_extreme(c, weights, true));
                    for (const float f : c.face) top = std::max(top, static_cast<double>(f));
                }
        // (A percent of slack: grid_weight's float arithmetic must reach 1 there too.)
        const vec3 inner(1.01f * g.falloff);
        const bool covers = g.falloff <= 0.0f || (glm::all(glm::greaterThanEqual(box.lo, g.box.lo + inner)) &&
                                                  glm::all(glm::lessThanEqual(box.hi, g.box.hi - inner)));
        if (covers) break;
    }
    if (lo > hi) return Interval{0.0, 0.0};
    // evaluate() forms the cubes' sums and their convex combinations in float: a few dozen roundings, each
    // of relative size 2^-24 of terms no larger than the largest face (a cube's terms can cancel).
    return Interval{std::max(0.0, lo - margin * (std::abs(lo) + top)), hi + margin * (hi + top)};
}

}  // namespace celbound
