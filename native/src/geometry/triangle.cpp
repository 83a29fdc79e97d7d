#include "geometry/triangle.hpp"

#include <cmath>

namespace celbound {

WatertightRay make_watertight_ray(const vec3& origin, const vec3& direction) {
    WatertightRay r;
    r.origin = origin;
    const vec3 a = glm::abs(direction);
    r.kz = a.x > a.y ? (a.x > a.z ? 0 : 2) : (a.y > a.z ? 1 : 2);
    r.kx = (r.kz + 1) % 3;
    r.ky = (r.kx + 1) % 3;
    // Keep the winding: swap x and y when the dominant component is negative.
    if (direction[r.kz] < 0.0f) std::swap(r.kx, r.ky);
    r.sx = direction[r.kx] / direction[r.kz];
    r.sy = direction[r.ky] / direction[r.kz];
    r.sz = 1.0f / direction[r.kz];
    return r;
}

bool intersect_triangle(const WatertightRay& ray, const vec3& v0, const vec3& v1, const vec3& v2, float t_min,
                        float t_max, TriangleHit& hit) {
    const vec3 a = v0 - ray.origin;
    const vec3 b = v1 - ray.origin;
    const vec3 c = v2 - ray.origin;
    const float ax = a[ray.kx] - ray.sx * a[ray.kz];
    const float ay = a[ray.ky] - ray.sy * a[ray.kz];
    const float bx = b[ray.kx] - ray.sx * b[ray.kz];
    const float by = b[ray.ky] - ray.sy * b[ray.kz];
    const float cx = c[ray.kx] - ray.sx * c[ray.kz];
    const float cy = c[ray.ky] - ray.sy * c[ray.kz];
    float u = cx * by - cy * bx;
    float v = ax * cy - ay * cx;
    float w = bx * ay - by * ax;
    // On an edge in float: decide in double so that neighbouring triangles agree.
    if (u == 0.0f || v == 0.0f || w == 0.0f) {
        u = static_cast<float>(static_cast<double>(cx) * by - static_cast<double>(cy) * bx);
        v = static_cast<float>(static_cast<double>(ax) * cy - static_cast<double>(ay) * cx);
        w = static_cast<float>(static_cast<double>(bx) * ay - static_cast<double>(by) * ax);
    }
    if ((u < 0.0f || v < 0.0f || w < 0.0f) && (u > 0.0f || v > 0.0f || w > 0.0f)) return false;
    const float det = u + v + w;
    if (det == 0.0f) return false;
    const float az = ray.sz * a[ray.kz];
    const float bz = ray.sz * b[ray.kz];
    const float cz = ray.sz * c[ray.kz];
    const float t_scaled = u * az + v * bz + w * cz;
    const float inv_det = 1.0f / det;
    const float t = t_scaled * inv_det;
    if (!(t > t_min && t < t_max)) return false;
    hit.t = t;
    hit.b1 = v * inv_det;
    hit.b2 = w * inv_det;
    return true;
}

}  // namespace celbound
