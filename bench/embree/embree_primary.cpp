// Reference for our traversal (issue #5, benchmark only): the same primary rays traced by Celbound's BVH and
// by Embree 3 (rtcIntersect1 and 16-wide packets), on one procedural mesh, single-threaded.
// Build and run: bash bench/embree/run.sh [triangles] [width] [height]
#include "celbound/camera.hpp"
#include "celbound/scene.hpp"

#include <embree3/rtcore.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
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

    // Celbound.
    t = std::chrono::steady_clock::now();
    std::size_t hits_ours = 0;
    for (const Ray& r : rays) {
        Hit h;
        hits_ours += scene.closest_hit(r, h) ? 1 : 0;
    }
    const double ours = seconds(t);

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
    t = std::chrono::steady_clock::now();
    std::size_t hits_e1 = 0;
    for (const Ray& r : rays) {
        RTCRayHit rh{};
        rh.ray.org_x = r.origin.x, rh.ray.org_y = r.origin.y, rh.ray.org_z = r.origin.z;
        rh.ray.dir_x = r.direction.x, rh.ray.dir_y = r.direction.y, rh.ray.dir_z = r.direction.z;
        rh.ray.tnear = r.t_min, rh.ray.tfar = r.t_max, rh.ray.mask = 0xffffffffu;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(es, &ctx, &rh);
        hits_e1 += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
    }
    const double e1 = seconds(t);
    // 16-wide packets of 4x4 pixel blocks (coherent primary rays).
    t = std::chrono::steady_clock::now();
    std::size_t hits_e16 = 0;
    for (int by = 0; by < height; by += 4)
        for (int bx = 0; bx < width; bx += 4) {
            alignas(64) RTCRayHit16 p{};
            alignas(64) int valid[16];
            for (int k = 0; k < 16; ++k) {
                const int x = bx + k % 4, y = by + k / 4;
                valid[k] = (x < width && y < height) ? -1 : 0;
                const Ray& r = rays[static_cast<std::size_t>(std::min(y, height - 1)) * width + std::min(x, width - 1)];
                p.ray.org_x[k] = r.origin.x, p.ray.org_y[k] = r.origin.y, p.ray.org_z[k] = r.origin.z;
                p.ray.dir_x[k] = r.direction.x, p.ray.dir_y[k] = r.direction.y, p.ray.dir_z[k] = r.direction.z;
                p.ray.tnear[k] = r.t_min, p.ray.tfar[k] = r.t_max, p.ray.mask[k] = 0xffffffffu;
                p.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
            }
            rtcIntersect16(valid, es, &ctx, &p);
            for (int k = 0; k < 16; ++k) hits_e16 += valid[k] && p.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
        }
    const double e16 = seconds(t);
    const double n = static_cast<double>(rays.size());
    std::printf("triangles %zu, rays %zu (%dx%d), single thread\n", mesh.triangles.size(), rays.size(), width, height);
    std::printf("| tracer | build s | Mrays/s | hits |\n|---|---|---|---|\n");
    std::printf("| Celbound (binary BVH, scalar) | %.3f | %.2f | %zu |\n", build_ours, n / ours / 1e6, hits_ours);
    std::printf("| Embree 3 rtcIntersect1 | %.3f | %.2f | %zu |\n", build_embree, n / e1 / 1e6, hits_e1);
    std::printf("| Embree 3 rtcIntersect16 (4x4 packets) | %.3f | %.2f | %zu |\n", build_embree, n / e16 / 1e6, hits_e16);
    rtcReleaseScene(es);
    rtcReleaseDevice(device);
    return 0;
}
