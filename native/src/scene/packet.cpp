#include "scene/packet.hpp"

#include "celbound/errors.hpp"
#include "celbound/hit_order.hpp"
#include "geometry/triangle.hpp"

#include "base/simd_lanes.hpp"
#include "scene/alpha.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <string>
#include <type_traits>
#include <utility>

// Every header the kernels use is included above: packet_kernel.inl is compiled below once per instruction
// set and includes nothing itself.

namespace celbound {

namespace {

// Rays of a packet as structure of arrays, the layout the kernels load lanes from.
struct alignas(64) Lanes {
    float ox[kMaxPacketRays], oy[kMaxPacketRays], oz[kMaxPacketRays];  // origin
    float dx[kMaxPacketRays], dy[kMaxPacketRays], dz[kMaxPacketRays];  // direction
    float ix[kMaxPacketRays], iy[kMaxPacketRays], iz[kMaxPacketRays];  // safe_reciprocal(direction)
    float t_min[kMaxPacketRays], t_max[kMaxPacketRays];
};

// make_watertight_ray of each lane's object-space ray, as arrays; group_axes[g] packs (kx, ky, kz) as
// kx | ky << 2 | kz << 4 where every active lane of lane group g shares them, and is -1 where they differ.
struct alignas(64) Shear {
    static constexpr int kMaxGroups = kMaxPacketRays / 4;
    float sx[kMaxPacketRays], sy[kMaxPacketRays], sz[kMaxPacketRays];
    std::uint8_t axes[kMaxPacketRays][3];
    int group_axes[kMaxGroups];

    void set_axes(int i, int kx, int ky, int kz) {
        axes[i][0] = static_cast<std::uint8_t>(kx);
        axes[i][1] = static_cast<std::uint8_t>(ky);
        axes[i][2] = static_cast<std::uint8_t>(kz);
    }
    void set(int i, const WatertightRay& w) {
        sx[i] = w.sx;
        sy[i] = w.sy;
        sz[i] = w.sz;
        set_axes(i, w.kx, w.ky, w.kz);
    }
    // Lane i's WatertightRay, as make_watertight_ray gave it.
    WatertightRay ray(const Lanes& r, int i) const {
        WatertightRay w;
        w.origin = vec3(r.ox[i], r.oy[i], r.oz[i]);
        w.kx = axes[i][0];
        w.ky = axes[i][1];
        w.kz = axes[i][2];
        w.sx = sx[i];
        w.sy = sy[i];
        w.sz = sz[i];
        return w;
    }
};

// One packet being traced: its rays in world space and in the current instance's object space, and per
// lane the best hit so far and its rank bound (hit_order.hpp; +inf while there is none). Lanes past the
// packet's rays hold copies of ray 0, so that the kernels never compute on uninitialised floats; they are
// never active, so `hits` is written only for the packet's rays.
struct Packet {
    Hit* hits = nullptr;
    Lanes world;
    Lanes object;
    Shear shear;
    alignas(64) float bound[kMaxPacketRays];
    alignas(64) float top_entry[kMaxPacketRays];  // entry into the top-level leaf of the current instance
    float group_bound[Shear::kMaxGroups];         // per lane group of the kernel: the largest bound in it
    std::uint64_t settled = 0;                    // any-hit traces: the lanes found occluded
    RayKind kind = RayKind::Secondary;            // closest hits: which rays these are
};

// Bounds over a packet's lanes of the box test's inputs (the kernels' lane_bounds and misses_all).
struct LaneBounds {
    float o_lo[3], o_hi[3];  // origin
    float i_lo[3], i_hi[3];  // safe_reciprocal(direction)
    float t_min_lo, t_max_hi;
    bool usable;
};

namespace portable {
using V = lanes::Portable;
#include "scene/packet_kernel.inl"
}  // namespace portable

#if defined(CELBOUND_LANES_SSE2)
namespace sse2 {
using V = lanes::Sse2;
#include "scene/packet_kernel.inl"
}  // namespace sse2
#endif

}  // namespace
}  // namespace celbound

#if defined(CELBOUND_LANES_AVX2)
CELBOUND_AVX2_BEGIN
namespace celbound {
namespace {
namespace avx2 {
using V = lanes::Avx2;
#include "scene/packet_kernel.inl"
}  // namespace avx2
}  // namespace
}  // namespace celbound
CELBOUND_AVX2_END
#endif

namespace celbound {

namespace {

bool cpu_has_avx2() {
#if defined(CELBOUND_LANES_AVX2)
    static const bool has = [] {
        __builtin_cpu_init();  // idempotent; needed where this could run before the library's constructors
        return __builtin_cpu_supports("avx2") != 0;
    }();
    return has;
#else
    return false;
#endif
}

}  // namespace

bool packet_kernel_available(PacketKernel kernel) {
    switch (kernel) {
    case PacketKernel::Best:
    case PacketKernel::Portable: return true;
    case PacketKernel::Sse2:
#if defined(CELBOUND_LANES_SSE2)
        return true;
#else
        return false;
#endif
    case PacketKernel::Avx2: return cpu_has_avx2();
    }
    return false;
}

PacketKernel best_packet_kernel() {
    if (cpu_has_avx2()) return PacketKernel::Avx2;
#if defined(CELBOUND_LANES_SSE2)
    return PacketKernel::Sse2;
#else
    return PacketKernel::Portable;
#endif
}

namespace {

// The checks both entry points make; returns the kernel to run.
PacketKernel checked_kernel(const char* what, std::size_t rays, std::size_t results, PacketKernel kernel) {
    if (rays != results || rays > static_cast<std::size_t>(kMaxPacketRays))
        throw InvalidArgument(std::string(what) + ": at most " + std::to_string(kMaxPacketRays) +
                              " rays, and as many results as rays");
    if (kernel == PacketKernel::Best) kernel = best_packet_kernel();
    if (!packet_kernel_available(kernel)) throw InvalidArgument(std::string(what) + ": kernel not available here");
    return kernel;
}

template <bool Occlusion>
void run_kernel(PacketKernel kernel, Packet& p, const Scene& scene, std::span<const Ray> rays) {
    switch (kernel) {
#if defined(CELBOUND_LANES_AVX2)
    case PacketKernel::Avx2: avx2::trace<Occlusion>(p, scene, rays); break;
#endif
#if defined(CELBOUND_LANES_SSE2)
    case PacketKernel::Sse2: sse2::trace<Occlusion>(p, scene, rays); break;
#endif
    default: portable::trace<Occlusion>(p, scene, rays); break;
    }
}

}  // namespace

void closest_hits(const Scene& scene, std::span<const Ray> rays, std::span<Hit> hits, PacketKernel kernel, RayKind kind) {
    kernel = checked_kernel("closest_hits", rays.size(), hits.size(), kernel);
    for (Hit& h : hits) h = Hit{};
    if (rays.empty() || scene.top_level().nodes.empty()) return;
    Packet p;
    p.hits = hits.data();
    p.kind = kind;
    run_kernel<false>(kernel, p, scene, rays);
}

void any_hits(const Scene& scene, std::span<const Ray> rays, std::span<std::uint8_t> occluded, PacketKernel kernel) {
    kernel = checked_kernel("any_hits", rays.size(), occluded.size(), kernel);
    std::fill(occluded.begin(), occluded.end(), std::uint8_t{0});
    if (rays.empty() || scene.top_level().nodes.empty()) return;
    Packet p;
    run_kernel<true>(kernel, p, scene, rays);
    for (std::size_t i = 0; i < rays.size(); ++i) occluded[i] = (p.settled >> i) & 1u;
}

}  // namespace celbound
