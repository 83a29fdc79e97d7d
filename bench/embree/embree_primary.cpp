// Reference for our traversal (issue #5, benchmark only): the same primary rays traced by Celbound's BVH (one
// ray at a time, and 8 x 8 packets: issue #8) and by Embree 3 (rtcIntersect1 and 16-wide packets), on one
// procedural mesh, single-threaded.
// Build and run: bash bench/embree/run.sh [triangles] [width] [height] [repeats]
#include "celbound/camera.hpp"
#include "celbound/packet.hpp"
#include "celbound/scene.hpp"

#include <embree3/rtcore.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

using namespace celbound;

namespace {

// A UV sphere of about `target` triangles (no degenerate ones: single pole vertices).
MeshData sphere(int target) {
    const int seg = std::max(8, static_cast<int>(std::sqrt(target / 2.0)));
    MeshData d;
    const int rings = seg;
    d.positions.push_back({0, 0, 1});
    for (int r = 1; r < rings; ++r)
        for (int s = 0; s < seg; ++s) {
            const float t = kPi * r / rings, p = 2 * kPi * s / seg;
            d.positions.push_back({std::sin(t) * std::cos(p), std::sin(t) * std::sin(p), std::cos(t)});
        }
    d.positions.push_back({0, 0, -1});
    const auto last = static_cast<std::uint32_t>(d.positions.size() - 1);
    for (int s = 0; s < seg; ++s) d.triangles.push_back(uvec3(0, 1 + s, 1 + (s + 1) % seg));
    for (int r = 0; r < rings - 2; ++r)
        for (int s = 0; s < seg; ++s) {
            const std::uint32_t a = 1 + r * seg + s, b = 1 + r * seg + (s + 1) % seg, c = a + seg, e = b + seg;
            d.triangles.push_back(uvec3(a, c, b));
            d.triangles.push_back(uvec3(b, c, e));
        }
    const std::uint32_t base = 1 + (rings - 2) * seg;
    for (int s = 0; s < seg; ++s) d.triangles.push_back(uvec3(base + s, last, base + (s + 1) % seg));
    return d;
}

double seconds(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

int main(int argc, char** argv) {
    const int target = argc > 1 ? std::atoi(argv[1]) : 1700000;
    const int width = argc > 2 ? std::atoi(argv[2]) : 1920;
    const int height = argc > 3 ? std::atoi(argv[3]) : 1080;
    const int repeats = argc > 4 ? std::max(1, std::atoi(argv[4])) : 5;
    const MeshData mesh = sphere(target);
    Scene scene;
    scene.add_instance(scene.add_mesh(mesh), mat4(1.0f), -1, {});
    Camera cam;
    cam.camera_to_world = mat4(1.0f);
    cam.camera_to_world[3] = vec4(0.0f, 0.0f, 3.2f, 1.0f);
    cam.lens = 40.0f;
    scene.set_camera(cam);
    auto t = std::chrono::steady_clock::now();
    scene.prepare();
    const double build_ours = seconds(t);
    const CameraFrame frame = make_camera_frame(scene.camera(), width, height);
    std::vector<Ray> rays;
    rays.reserve(static_cast<std::size_t>(width) * height);
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) rays.push_back(primary_ray(frame, x + 0.5f, y + 0.5f));

    // Embree: one triangle geometry with the same vertices.
    RTCDevice device = rtcNewDevice(nullptr);
    RTCScene es = rtcNewScene(device);
    RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                          3 * sizeof(float), mesh.positions.size()));
    for (std::size_t i = 0; i < mesh.positions.size(); ++i)
        for (int k = 0; k < 3; ++k) v[3 * i + k] = mesh.positions[i][k];
    auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                               3 * sizeof(unsigned), mesh.triangles.size()));
    for (std::size_t i = 0; i < mesh.triangles.size(); ++i)
        for (int k = 0; k < 3; ++k) idx[3 * i + k] = mesh.triangles[i][k];
    rtcCommitGeometry(geom);
    rtcAttachGeometry(es, geom);
    rtcReleaseGeometry(geom);
    t = std::chrono::steady_clock::now();
    rtcCommitScene(es);
    const double build_embree = seconds(t);
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);

    // The tracers, each counting its hits.
    std::vector<Hit> single(rays.size());
    auto celbound_single = [&] {
        std::size_t hits = 0;
        for (std::size_t i = 0; i < rays.size(); ++i) hits += scene.closest_hit(rays[i], single[i]) ? 1 : 0;
        return hits;
    };
    // Celbound packets of 8 x 8 pixel blocks; `differing` counts hits unlike the single rays' (bitwise).
    std::size_t differing = 0;
    auto celbound_packets = [&] {
        std::size_t hits = 0;
        differing = 0;
        for (int by = 0; by < height; by += 8)
            for (int bx = 0; bx < width; bx += 8) {
                Ray block[kMaxPacketRays];
                Hit found[kMaxPacketRays];
                std::size_t n = 0;
                for (int y = by; y < std::min(height, by + 8); ++y)
                    for (int x = bx; x < std::min(width, bx + 8); ++x)
                        block[n++] = rays[static_cast<std::size_t>(y) * width + x];
                closest_hits(scene, std::span<const Ray>(block, n), std::span<Hit>(found, n));
                n = 0;
                for (int y = by; y < std::min(height, by + 8); ++y)
                    for (int x = bx; x < std::min(width, bx + 8); ++x, ++n) {
                        hits += found[n].found() ? 1 : 0;
                        const Hit& want = single[static_cast<std::size_t>(y) * width + x];
                        differing += std::memcmp(&found[n], &want, sizeof(Hit)) != 0 ? 1 : 0;
                    }
            }
        return hits;
    };
    auto embree_single = [&] {
        std::size_t hits = 0;
        for (const Ray& r : rays) {
            RTCRayHit rh{};
            rh.ray.org_x = r.origin.x, rh.ray.org_y = r.origin.y, rh.ray.org_z = r.origin.z;
            rh.ray.dir_x = r.direction.x, rh.ray.dir_y = r.direction.y, rh.ray.dir_z = r.direction.z;
            rh.ray.tnear = r.t_min, rh.ray.tfar = r.t_max, rh.ray.mask = 0xffffffffu;
            rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
            rtcIntersect1(es, &ctx, &rh);
            hits += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
        }
        return hits;
    };
    // 16-wide packets of 4x4 pixel blocks (coherent primary rays).
    auto embree_packets = [&] {
        std::size_t hits = 0;
        for (int by = 0; by < height; by += 4)
            for (int bx = 0; bx < width; bx += 4) {
                alignas(64) RTCRayHit16 p{};
                alignas(64) int valid[16];
                for (int k = 0; k < 16; ++k) {
                    const int x = bx + k % 4, y = by + k / 4;
                    valid[k] = (x < width && y < height) ? -1 : 0;
                    const Ray& r =
                        rays[static_cast<std::size_t>(std::min(y, height - 1)) * width + std::min(x, width - 1)];
                    p.ray.org_x[k] = r.origin.x, p.ray.org_y[k] = r.origin.y, p.ray.org_z[k] = r.origin.z;
                    p.ray.dir_x[k] = r.direction.x, p.ray.dir_y[k] = r.direction.y, p.ray.dir_z[k] = r.direction.z;
                    p.ray.tnear[k] = r.t_min, p.ray.tfar[k] = r.t_max, p.ray.mask[k] = 0xffffffffu;
                    p.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
                }
                rtcIntersect16(valid, es, &ctx, &p);
                for (int k = 0; k < 16; ++k) hits += valid[k] && p.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
            }
        return hits;
    };
    // Best of `repeats`, the tracers alternating within each repeat (the machine may be shared).
    double ours = 1e30, packets = 1e30, e1 = 1e30, e16 = 1e30;
    std::size_t hits_ours = 0, hits_packets = 0, hits_e1 = 0, hits_e16 = 0;
    for (int rep = 0; rep < repeats; ++rep) {
        t = std::chrono::steady_clock::now();
        hits_ours = celbound_single();
        ours = std::min(ours, seconds(t));
        t = std::chrono::steady_clock::now();
        hits_packets = celbound_packets();
        packets = std::min(packets, seconds(t));
        t = std::chrono::steady_clock::now();
        hits_e1 = embree_single();
        e1 = std::min(e1, seconds(t));
        t = std::chrono::steady_clock::now();
        hits_e16 = embree_packets();
        e16 = std::min(e16, seconds(t));
    }
    const double n = static_cast<double>(rays.size());
    std::printf("triangles %zu, rays %zu (%dx%d), single thread, best of %d\n", mesh.triangles.size(), rays.size(),
                width, height, repeats);
    std::printf("| tracer | build s | Mrays/s | hits |\n|---|---|---|---|\n");
    std::printf("| Celbound (binary BVH, scalar) | %.3f | %.2f | %zu |\n", build_ours, n / ours / 1e6, hits_ours);
    std::printf("| Celbound packets (8x8, binary BVH) | %.3f | %.2f | %zu (%zu differ from scalar) |\n", build_ours,
                n / packets / 1e6, hits_packets, differing);
    std::printf("| Embree 3 rtcIntersect1 | %.3f | %.2f | %zu |\n", build_embree, n / e1 / 1e6, hits_e1);
    std::printf("| Embree 3 rtcIntersect16 (4x4 packets) | %.3f | %.2f | %zu |\n", build_embree, n / e16 / 1e6, hits_e16);
    rtcReleaseScene(es);
    rtcReleaseDevice(device);
    return 0;
}
