// Watertight ray/triangle intersection (Woop, Benthin and Wald, JCGT 2013): no ray slips between two
// triangles that share an edge, and hits are reported with barycentric coordinates.
#pragma once

#include "celbound/geometry.hpp"

namespace celbound {

// The per-ray part of the test: a shear that maps the ray onto the +Z axis, computed once per ray.
struct WatertightRay {
    vec3 origin{0.0f};
    int kx = 0, ky = 1, kz = 2;
    float sx = 0.0f, sy = 0.0f, sz = 1.0f;
};

WatertightRay make_watertight_ray(const vec3& origin, const vec3& direction);

struct TriangleHit {
    float t = kInfinity;
    float b1 = 0.0f;  // weight of vertex 1
    float b2 = 0.0f;  // weight of vertex 2 (vertex 0 has 1 - b1 - b2)
};

// True on a hit with t in (t_min, t_max); then `hit` holds its distance and barycentrics.
bool intersect_triangle(const WatertightRay& ray, const vec3& v0, const vec3& v1, const vec3& v2, float t_min,
                        float t_max, TriangleHit& hit);

}  // namespace celbound
