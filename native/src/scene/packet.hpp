// Closest hits (and any hits) of coherent rays traced together: packet traversal of the scene's two-level BVH. Each node
// is tested against every ray of the packet that reached it, several rays per SIMD instruction; a node is
// entered where any ray meets it, each ray keeps its own culling bound, and leaves test their triangles for
// the rays that met the leaf only. The result is, per ray, exactly Scene::closest_hit's (the closest-hit rule
// of hit_order.hpp makes it independent of the visiting order; every per-ray computation is the single-ray
// one, operation for operation).
#pragma once

#include "celbound/scene.hpp"

#include <cstdint>
#include <span>

namespace celbound {

inline constexpr int kMaxPacketRays = 64;

// The instruction set of the traversal kernel. Best picks the widest one the processor runs (AVX2 where the
// CPU has it, else SSE2 on x86-64, else the portable one); the others are for tests and benchmarks.
enum class PacketKernel { Best, Avx2, Sse2, Portable };

// Whether `kernel` is compiled in and this processor runs it (Best and Portable always are).
bool packet_kernel_available(PacketKernel kernel);

// The kernel Best stands for on this processor.
PacketKernel best_packet_kernel();

// Fills hits[i] with exactly what scene.closest_hit(rays[i], hits[i], Culling::None, kind) gives for each of at most
// kMaxPacketRays rays (rays.size() == hits.size()). Fast when the rays are coherent (neighbouring primary
// rays), correct for any. Valid after scene.prepare(). Throws InvalidArgument for a kernel not available.
void closest_hits(const Scene& scene, std::span<const Ray> rays, std::span<Hit> hits,
                  PacketKernel kernel = PacketKernel::Best, RayKind kind = RayKind::Secondary);

// Sets occluded[i] to exactly scene.any_hit(rays[i]) (1: something that casts shadows lies on the ray
// within its (t_min, t_max)) for each of at most kMaxPacketRays rays (as many results as rays). Fast for
// coherent rays, such as the shadow rays of neighbouring surface points towards one light. Valid after
// scene.prepare(). Throws InvalidArgument for a kernel not available.
void any_hits(const Scene& scene, std::span<const Ray> rays, std::span<std::uint8_t> occluded,
              PacketKernel kernel = PacketKernel::Best);

}  // namespace celbound
