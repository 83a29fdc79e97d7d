#include "celbound/camera.hpp"

#include "celbound/errors.hpp"

#include "base/simd_lanes.hpp"

#include <cmath>
#include <string>

namespace celbound {

namespace {

void require(bool ok, const char* what) {
    if (!ok) throw InvalidArgument(std::string("camera: ") + what);
}

bool in_range(float v, float lo, float hi) { return v >= lo && v <= hi; }  // false for NaN

bool finite_matrix(const mat4& m) {
    for (int c = 0; c < 4; ++c)
        if (!all_finite(vec3(m[c])) || !std::isfinite(m[c].w)) return false;
    return true;
}

constexpr const char* kReverseDepth =
    "projection must map the near plane to clip z = -1 and the far plane to +1 (OpenGL's convention, as "
    "Blender's matrices are): this one puts the near plane at infinity or behind the far plane (a reverse-Z "
    "projection?)";

// Whether primary rays, which start on the plane clip z = -1 and run towards z = +1 (primary_ray), start on
// the near plane: that plane is a finite distance away and, for a perspective projection, nearer the eye
// (the point clip (0, 0, 1, 0) comes from) than the far plane or, for a far plane at infinity, than the
// plane z = 0. An orthographic projection has no eye to tell which end is near: OpenGL's convention holds.
bool near_plane_first(const Camera& camera) {
    const glm::dmat4 world_from_clip = glm::inverse(glm::dmat4(camera.projection) * glm::dmat4(camera.view));
    const glm::dvec4 near_h = world_from_clip * glm::dvec4(0.0, 0.0, -1.0, 1.0);
    const glm::dvec4 far_h = world_from_clip * glm::dvec4(0.0, 0.0, 1.0, 1.0);
    const glm::dvec4 eye_h = world_from_clip * glm::dvec4(0.0, 0.0, 1.0, 0.0);
    auto finite_point = [](const glm::dvec4& h) {
        return std::abs(h.w) > 1e-12 * glm::length(glm::dvec3(h)) && std::isfinite(glm::length(glm::dvec3(h) / h.w));
    };
    if (!finite_point(near_h)) return false;
    if (!finite_point(eye_h)) return true;  // orthographic
    const glm::dvec3 near_p = glm::dvec3(near_h) / near_h.w;
    const glm::dvec3 eye = glm::dvec3(eye_h) / eye_h.w;
    const glm::dvec4 toward_h = far_h.w * near_h.w > 0.0 && finite_point(far_h)
                                    ? far_h
                                    : world_from_clip * glm::dvec4(0.0, 0.0, 0.0, 1.0);
    const glm::dvec3 toward = glm::dvec3(toward_h) / toward_h.w;
    return glm::dot(toward - near_p, near_p - eye) > 0.0;
}

}  // namespace

Camera validated(Camera camera) {
    require(finite_matrix(camera.camera_to_world), "transform must be finite");
    // Scale is ignored: what must hold is that the axes, each made unit length, span space.
    const mat3 linear(camera.camera_to_world);
    const vec3 zero(0.0f);
    const mat3 axes(unit_vector(linear[0], zero), unit_vector(linear[1], zero), unit_vector(linear[2], zero));
    require(std::abs(glm::determinant(axes)) > 1e-6f, "transform must not be singular");
    // Bounded, not only positive: their ratios make the projection, and a lens or sensor of 1e-39 mm (or a
    // pixel aspect of 1e-39) overflows it, where rasterised and traced visibility part. The bounds hold
    // Blender's ranges (lens and sensor from 1 mm, ortho_scale from 0.001, pixel aspect 1/200 to 200).
    require(in_range(camera.lens, 1e-3f, 1e6f), "lens must be positive, from 0.001 to 1e6 (mm)");
    require(in_range(camera.sensor_width, 1e-3f, 1e6f), "sensor_width must be positive, from 0.001 to 1e6 (mm)");
    require(in_range(camera.sensor_height, 1e-3f, 1e6f), "sensor_height must be positive, from 0.001 to 1e6 (mm)");
    require(std::isfinite(camera.shift_x) && std::isfinite(camera.shift_y), "shift must be finite");
    require(in_range(camera.ortho_scale, 1e-6f, 1e9f), "ortho_scale must be positive, from 1e-6 to 1e9");
    require(std::isfinite(camera.clip_start) && std::isfinite(camera.clip_end) && camera.clip_start >= 0.0f &&
                camera.clip_end > camera.clip_start,
            "clip range must satisfy 0 <= clip_start < clip_end");
    require(camera.type != ProjectionType::Perspective || camera.clip_start > 0.0f,
            "clip_start must be positive for a perspective camera");
    require(in_range(camera.pixel_aspect, 1e-3f, 1e3f), "pixel_aspect must be positive, from 0.001 to 1000");
    if (camera.type == ProjectionType::Matrices) {
        require(finite_matrix(camera.view) && finite_matrix(camera.projection), "matrices must be finite");
        require(std::abs(glm::determinant(camera.projection * camera.view)) > 0.0f,
                "view * projection must be invertible");
        require(near_plane_first(camera), kReverseDepth);
    }
    return camera;
}

CameraFrame make_camera_frame(const Camera& camera, int width, int height) {
    CameraFrame f;
    f.width = width;
    f.height = height;
    if (camera.type == ProjectionType::Matrices) {
        f.from_matrices = true;
        f.world_to_camera = camera.view;
        f.clip_from_world = glm::dmat4(camera.projection) * glm::dmat4(camera.view);
        f.world_from_clip = glm::inverse(f.clip_from_world);
        const mat4 camera_to_world = glm::inverse(camera.view);
        f.eye = vec3(camera_to_world[3]);
        f.affine_depth = camera.projection[2][3] == 0.0f;  // clip w does not depend on z
        return f;
    }
    // Blender drops the camera's scale: only its rotation and position count.
    const mat4& m = camera.camera_to_world;
    f.rotation = mat3(unit_vector(vec3(m[0]), vec3(1, 0, 0)), unit_vector(vec3(m[1]), vec3(0, 1, 0)),
                      unit_vector(vec3(m[2]), vec3(0, 0, 1)));
    f.eye = vec3(m[3]);
    mat4 camera_to_world(1.0f);
    camera_to_world[0] = vec4(f.rotation[0], 0.0f);
    camera_to_world[1] = vec4(f.rotation[1], 0.0f);
    camera_to_world[2] = vec4(f.rotation[2], 0.0f);
    camera_to_world[3] = vec4(f.eye, 1.0f);
    f.world_to_camera = glm::inverse(camera_to_world);
    f.orthographic = camera.type == ProjectionType::Orthographic;
    f.affine_depth = f.orthographic;
    f.clip_start = camera.clip_start;
    f.clip_end = camera.clip_end;

    // As Blender's camera view plane: the sensor (or the ortho scale) spans the fitted image dimension,
    // and the shift moves the plane in units of that dimension.
    // Pixels pixel_aspect times as wide as tall stretch the film along x (Blender's aspx·winx, aspy·winy).
    const float image_x = camera.pixel_aspect * static_cast<float>(width);
    const float image_y = static_cast<float>(height);
    SensorFit fit = camera.sensor_fit;
    if (fit == SensorFit::Auto) fit = image_x >= image_y ? SensorFit::Horizontal : SensorFit::Vertical;
    const float sensor = (camera.sensor_fit == SensorFit::Vertical) ? camera.sensor_height : camera.sensor_width;
    // At z = -1 for perspective (the plane's size scales with depth), at the film for orthographic.
    const float span = f.orthographic ? camera.ortho_scale : sensor / camera.lens;
    const float fitted = fit == SensorFit::Horizontal ? image_x : image_y;
    const float unit = span / fitted;  // view-plane size of one (aspect-corrected) pixel
    const float dx = camera.shift_x * span;
    const float dy = camera.shift_y * span;
    f.x_min = -0.5f * image_x * unit + dx;
    f.x_max = 0.5f * image_x * unit + dx;
    f.y_min = -0.5f * image_y * unit + dy;
    f.y_max = 0.5f * image_y * unit + dy;
    return f;
}

// The perspective and orthographic rays below are written out operation by operation (as glm evaluates
// normalize, mat3 * vec3 and the rest), because primary_rays repeats the same operations four rays at a time.

Ray primary_ray(const CameraFrame& f, float x, float y) {
    const float u = x / static_cast<float>(f.width);
    const float v = y / static_cast<float>(f.height);
    Ray ray;
    if (f.from_matrices) {
        // The near and far plane points of the pixel, in double. A far plane at (or, rounded, past)
        // infinity, as a float projection matrix of a clip range beyond ~1e7 has it: the ray through the
        // plane z = 0 (always in front of the near plane), unbounded.
        const glm::dvec2 ndc(2.0 * static_cast<double>(u) - 1.0, 1.0 - 2.0 * static_cast<double>(v));
        const glm::dvec4 near_h = f.world_from_clip * glm::dvec4(ndc, -1.0, 1.0);
        const glm::dvec4 far_h = f.world_from_clip * glm::dvec4(ndc, 1.0, 1.0);
        const glm::dvec3 near_p = glm::dvec3(near_h) / near_h.w;
        const bool far_finite = far_h.w * near_h.w > 0.0 && std::abs(far_h.w) > 1e-12 * std::abs(near_h.w);
        const glm::dvec4 toward_h = far_finite ? far_h : f.world_from_clip * glm::dvec4(ndc, 0.0, 1.0);
        const glm::dvec3 span = glm::dvec3(toward_h) / toward_h.w - near_p;
        const double length = glm::length(span);
        ray.origin = vec3(near_p);
        ray.direction = vec3(span / length);
        ray.t_min = 0.0f;
        ray.t_max = far_finite ? static_cast<float>(length) : kInfinity;
        return ray;
    }
    const float px = f.x_min + u * (f.x_max - f.x_min);
    const float py = f.y_max - v * (f.y_max - f.y_min);
    const mat3& r = f.rotation;
    if (f.orthographic) {
        // eye + rotation * (px, py, 0)
        for (int i = 0; i < 3; ++i) ray.origin[i] = f.eye[i] + ((r[0][i] * px + r[1][i] * py) + r[2][i] * 0.0f);
        ray.direction = -r[2];
        ray.t_min = f.clip_start;
        ray.t_max = f.clip_end;
        return ray;
    }
    // local = normalize((px, py, -1)): times 1 / sqrt(dot), the dot summed left to right.
    const float s = 1.0f / std::sqrt((px * px + py * py) + 1.0f);
    const vec3 local(px * s, py * s, -1.0f * s);
    ray.origin = f.eye;
    for (int i = 0; i < 3; ++i) ray.direction[i] = (r[0][i] * local.x + r[1][i] * local.y) + r[2][i] * local.z;
    // The clip planes are planes of constant depth: along this ray depth grows by -local.z per unit.
    ray.t_min = f.clip_start / -local.z;
    ray.t_max = f.clip_end / -local.z;
    return ray;
}

namespace {

// primary_rays for the perspective and orthographic cameras, width rays per vector; each lane performs
// primary_ray's operations in its order (IEEE single precision, no contraction), so the rays are its rays.
template <class V>
void camera_rays(const CameraFrame& f, int x0, int y0, int w, int h, Ray* rays) {
    using F = typename V::F;
    constexpr int n = V::width;
    const F width = V::splat(static_cast<float>(f.width)), height = V::splat(static_cast<float>(f.height));
    const F x_min = V::splat(f.x_min), x_span = V::splat(f.x_max - f.x_min);
    const F y_max = V::splat(f.y_max), y_span = V::splat(f.y_max - f.y_min);
    const mat3& r = f.rotation;
    const vec3 back = -r[2];
    alignas(64) float xs[n], out[6][n];
    for (int j = 0; j < h; ++j) {
        const float y = static_cast<float>(y0 + j) + 0.5f;
        const F py = V::sub(y_max, V::mul(V::div(V::splat(y), height), y_span));
        for (int i = 0; i < w; i += n) {
            for (int k = 0; k < n; ++k) xs[k] = static_cast<float>(x0 + i + k) + 0.5f;
            const F px = V::add(x_min, V::mul(V::div(V::load(xs), width), x_span));
            if (f.orthographic) {
                for (int c = 0; c < 3; ++c)
                    V::store(out[c], V::add(V::splat(f.eye[c]),
                                            V::add(V::add(V::mul(V::splat(r[0][c]), px), V::mul(V::splat(r[1][c]), py)),
                                                   V::splat(r[2][c] * 0.0f))));
            } else {
                const F dot = V::add(V::add(V::mul(px, px), V::mul(py, py)), V::splat(1.0f));
                const F s = V::div(V::splat(1.0f), V::sqrt(dot));
                const F lx = V::mul(px, s), ly = V::mul(py, s), lz = V::mul(V::splat(-1.0f), s);
                for (int c = 0; c < 3; ++c)
                    V::store(out[c], V::add(V::add(V::mul(V::splat(r[0][c]), lx), V::mul(V::splat(r[1][c]), ly)),
                                            V::mul(V::splat(r[2][c]), lz)));
                const F depth_rate = V::neg(lz);  // -local.z
                V::store(out[3], V::div(V::splat(f.clip_start), depth_rate));
                V::store(out[4], V::div(V::splat(f.clip_end), depth_rate));
            }
            for (int k = 0; k < n && i + k < w; ++k) {
                Ray& ray = rays[static_cast<std::size_t>(j) * w + i + k];
                if (f.orthographic) {
                    ray.origin = vec3(out[0][k], out[1][k], out[2][k]);
                    ray.direction = back;
                    ray.t_min = f.clip_start;
                    ray.t_max = f.clip_end;
                } else {
                    ray.origin = f.eye;
                    ray.direction = vec3(out[0][k], out[1][k], out[2][k]);
                    ray.t_min = out[3][k];
                    ray.t_max = out[4][k];
                }
            }
        }
    }
}

}  // namespace

void primary_rays(const CameraFrame& f, int x0, int y0, int w, int h, Ray* rays) {
    if (f.from_matrices) {
        for (int j = 0; j < h; ++j)
            for (int i = 0; i < w; ++i)
                rays[static_cast<std::size_t>(j) * w + i] =
                    primary_ray(f, static_cast<float>(x0 + i) + 0.5f, static_cast<float>(y0 + j) + 0.5f);
        return;
    }
#if defined(CELBOUND_LANES_SSE2)
    camera_rays<lanes::Sse2>(f, x0, y0, w, h, rays);
#else
    camera_rays<lanes::Portable>(f, x0, y0, w, h, rays);
#endif
}

}  // namespace celbound
