// Cameras as Blender defines them: field of view from lens and sensor, sensor fit, shift, orthographic
// scale, matrices and view depth (test_camera_validation.cpp: what is refused).
#include "celbound/camera.hpp"
#include "celbound/errors.hpp"

#include "test_support.hpp"

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <tuple>
#include <vector>

namespace celbound {
namespace {


// The slope of a camera-space direction: x / -z and y / -z.
vec2 slope(const vec3& camera_dir) { return vec2(camera_dir.x, camera_dir.y) / -camera_dir.z; }

void expect_vec_near(const vec3& a, const vec3& b, float tol, const char* what = "") {
    EXPECT_NEAR(a.x, b.x, tol) << what;
    EXPECT_NEAR(a.y, b.y, tol) << what;
    EXPECT_NEAR(a.z, b.z, tol) << what;
}

TEST(PerspectiveCamera, CentreRayAtIdentityPointsDownMinusZ) {
    const Camera cam = validated(Camera{});
    for (auto [w, h] : {std::pair{101, 51}, std::pair{64, 48}, std::pair{1, 1}}) {
        const CameraFrame f = make_camera_frame(cam, w, h);
        const Ray centre = primary_ray(f, 0.5f * static_cast<float>(w), 0.5f * static_cast<float>(h));
        expect_vec_near(centre.direction, vec3(0, 0, -1), 1e-6f);
        expect_vec_near(centre.origin, vec3(0.0f), 0.0f);
        EXPECT_NEAR(glm::length(centre.direction), 1.0f, 1e-6f);
        EXPECT_NEAR(centre.t_min, cam.clip_start, 1e-6f);
        EXPECT_NEAR(centre.t_max, cam.clip_end, 1e-3f);
    }
    // The centre pixel of an odd-sized image is the centre ray.
    const CameraFrame f = make_camera_frame(cam, 101, 51);
    expect_vec_near(primary_ray(f, 50.5f, 25.5f).direction, vec3(0, 0, -1), 1e-6f);
}

TEST(PerspectiveCamera, ImageEdgesMatchTheFieldOfView) {
    Camera cam;
    cam.lens = 50.0f;
    cam.sensor_width = 36.0f;
    cam.sensor_height = 24.0f;
    cam = validated(cam);
    // Landscape, auto fit: the sensor width spans the image width.
    {
        const CameraFrame f = make_camera_frame(cam, 200, 100);
        const float half = 36.0f / (2.0f * 50.0f);  // tan(fov / 2)
        const vec3 left = primary_ray(f, 0.0f, 50.0f).direction;
        const vec3 right = primary_ray(f, 200.0f, 50.0f).direction;
        const vec3 top = primary_ray(f, 100.0f, 0.0f).direction;
        const vec3 bottom = primary_ray(f, 100.0f, 100.0f).direction;
        EXPECT_NEAR(slope(left).x, -half, 1e-5f);
        EXPECT_NEAR(slope(right).x, half, 1e-5f);
        EXPECT_NEAR(slope(left).y, 0.0f, 1e-6f);
        EXPECT_NEAR(slope(top).y, 0.5f * half, 1e-5f);  // y up: the top row looks up
        EXPECT_NEAR(slope(bottom).y, -0.5f * half, 1e-5f);
        EXPECT_NEAR(std::acos(glm::dot(left, right)), 2.0f * std::atan(half), 1e-4f);
        // A corner ray: both slopes at once.
        const vec2 corner = slope(primary_ray(f, 0.0f, 0.0f).direction);
        EXPECT_NEAR(corner.x, -half, 1e-5f);
        EXPECT_NEAR(corner.y, 0.5f * half, 1e-5f);
    }
    // Portrait, auto fit: Blender puts the sensor width along the larger (vertical) dimension.
    {
        const CameraFrame f = make_camera_frame(cam, 100, 200);
        const float half = 36.0f / (2.0f * 50.0f);
        EXPECT_NEAR(slope(primary_ray(f, 50.0f, 0.0f).direction).y, half, 1e-5f);
        EXPECT_NEAR(slope(primary_ray(f, 0.0f, 100.0f).direction).x, -0.5f * half, 1e-5f);
    }
    // Vertical fit on a landscape image: the sensor height spans the image height.
    {
        Camera v = cam;
        v.sensor_fit = SensorFit::Vertical;
        const CameraFrame f = make_camera_frame(validated(v), 200, 100);
        const float half = 24.0f / (2.0f * 50.0f);
        EXPECT_NEAR(slope(primary_ray(f, 100.0f, 0.0f).direction).y, half, 1e-5f);
        EXPECT_NEAR(slope(primary_ray(f, 200.0f, 50.0f).direction).x, 2.0f * half, 1e-5f);
    }
    // Horizontal fit on a portrait image: the sensor width spans the (smaller) width.
    {
        Camera hfit = cam;
        hfit.sensor_fit = SensorFit::Horizontal;
        const CameraFrame f = make_camera_frame(validated(hfit), 100, 200);
        const float half = 36.0f / (2.0f * 50.0f);
        EXPECT_NEAR(slope(primary_ray(f, 100.0f, 100.0f).direction).x, half, 1e-5f);
        EXPECT_NEAR(slope(primary_ray(f, 50.0f, 200.0f).direction).y, -2.0f * half, 1e-5f);
    }
    // A longer lens narrows the view in proportion.
    {
        Camera tele = cam;
        tele.lens = 200.0f;
        const CameraFrame f = make_camera_frame(validated(tele), 200, 100);
        EXPECT_NEAR(slope(primary_ray(f, 200.0f, 50.0f).direction).x, 36.0f / 400.0f, 1e-6f);
    }
}

TEST(PerspectiveCamera, FieldOfViewAngle) {
    Camera cam;
    cam.lens = 35.0f;
    cam.sensor_width = 36.0f;
    const CameraFrame f = make_camera_frame(validated(cam), 320, 240);
    const vec3 left = primary_ray(f, 0.0f, 120.0f).direction;
    const vec3 right = primary_ray(f, 320.0f, 120.0f).direction;
    const float fov = 2.0f * std::atan(36.0f / (2.0f * 35.0f));
    EXPECT_NEAR(std::acos(glm::dot(left, right)), fov, 1e-4f);
}

TEST(PerspectiveCamera, ShiftMovesTheViewByTheFittedDimension) {
    Camera cam = validated(Camera{});
    cam.shift_x = 0.5f;
    const float half = 36.0f / (2.0f * 50.0f);
    CameraFrame f = make_camera_frame(validated(cam), 200, 100);
    // The left edge now looks where the centre looked, and the centre where the right edge looked.
    expect_vec_near(primary_ray(f, 0.0f, 50.0f).direction, vec3(0, 0, -1), 1e-6f);
    EXPECT_NEAR(slope(primary_ray(f, 100.0f, 50.0f).direction).x, half, 1e-5f);
    EXPECT_NEAR(slope(primary_ray(f, 200.0f, 50.0f).direction).x, 2.0f * half, 1e-5f);
    // shift_y is in units of the fitted (here horizontal) dimension too.
    cam.shift_x = 0.0f;
    cam.shift_y = 0.5f;
    f = make_camera_frame(validated(cam), 200, 100);
    EXPECT_NEAR(slope(primary_ray(f, 100.0f, 50.0f).direction).y, half, 1e-5f);
    EXPECT_NEAR(slope(primary_ray(f, 100.0f, 50.0f).direction).x, 0.0f, 1e-6f);
    // Negative shift on a vertical fit.
    cam.shift_y = -0.25f;
    cam.sensor_fit = SensorFit::Vertical;
    f = make_camera_frame(validated(cam), 200, 100);
    EXPECT_NEAR(slope(primary_ray(f, 100.0f, 50.0f).direction).y, -0.25f * 24.0f / 50.0f, 1e-5f);
}

TEST(PerspectiveCamera, PixelAspectWidensTheImageAlongTheWiderPixels) {
    // pixel_aspect = pixel width / pixel height. With pixels twice as wide as tall, a 100 x 100 image is
    // twice as wide as tall on the film (as Cycles: xratio = width * aspect_x, yratio = height * aspect_y),
    // so auto fit puts the sensor width along x and the view is half as tall as it is wide.
    Camera cam;
    cam.pixel_aspect = 2.0f;
    const CameraFrame f = make_camera_frame(validated(cam), 100, 100);
    const float half = 36.0f / (2.0f * 50.0f);
    EXPECT_NEAR(slope(primary_ray(f, 100.0f, 50.0f).direction).x, half, 1e-5f);
    EXPECT_NEAR(slope(primary_ray(f, 50.0f, 0.0f).direction).y, 0.5f * half, 1e-5f);
    EXPECT_NEAR(f.x_max - f.x_min, 2.0f * (f.y_max - f.y_min), 1e-5f);
    // And the other way round: pixels half as wide as tall make the image tall.
    cam.pixel_aspect = 0.5f;
    const CameraFrame g = make_camera_frame(validated(cam), 100, 100);
    EXPECT_NEAR(g.y_max - g.y_min, 2.0f * (g.x_max - g.x_min), 1e-5f);
}

TEST(PerspectiveCamera, TransformRotatesAndMovesRaysAndIgnoresScale) {
    const mat4 pose = test::translate(vec3(1, 2, 3)) * test::rotate(0.8f, glm::normalize(vec3(1, -2, 0.5f)));
    Camera cam;
    cam.camera_to_world = pose;
    const CameraFrame f = make_camera_frame(validated(cam), 64, 48);
    Camera scaled = cam;
    scaled.camera_to_world = pose * test::scale(vec3(2.0f, 0.5f, 3.0f));
    const CameraFrame fs = make_camera_frame(validated(scaled), 64, 48);
    const CameraFrame fi = make_camera_frame(validated(Camera{}), 64, 48);
    for (float y : {0.0f, 13.5f, 48.0f})
        for (float x : {0.0f, 31.0f, 64.0f}) {
            const Ray r = primary_ray(f, x, y);
            const Ray ri = primary_ray(fi, x, y);
            expect_vec_near(r.origin, vec3(1, 2, 3), 1e-6f);
            expect_vec_near(r.direction, mat3(pose) * ri.direction, 1e-5f);
            const Ray rs = primary_ray(fs, x, y);
            expect_vec_near(rs.direction, r.direction, 1e-5f, "scale must be ignored");
            expect_vec_near(rs.origin, r.origin, 1e-6f);
        }
    expect_vec_near(primary_ray(f, 32.0f, 24.0f).direction, -vec3(pose[2]), 1e-5f);
}

TEST(PerspectiveCamera, ClipRangeIsInViewDepth) {
    Camera cam;
    cam.clip_start = 0.5f;
    cam.clip_end = 40.0f;
    cam.camera_to_world = test::translate(vec3(0, 0, 10)) * test::rotate(0.3f, vec3(0, 1, 0));
    const CameraFrame f = make_camera_frame(validated(cam), 80, 60);
    for (auto [x, y] : {std::pair{0.0f, 0.0f}, std::pair{80.0f, 60.0f}, std::pair{40.0f, 30.0f}}) {
        const Ray r = primary_ray(f, x, y);
        EXPECT_NEAR(view_depth(f, r.origin + r.direction * r.t_min), 0.5f, 1e-5f);
        EXPECT_NEAR(view_depth(f, r.origin + r.direction * r.t_max), 40.0f, 1e-3f);
    }
}

TEST(PerspectiveCamera, ViewDepthIsTheCameraSpaceDistance) {
    Camera cam;
    const mat4 pose = test::translate(vec3(-2, 5, 1)) * test::rotate(1.2f, glm::normalize(vec3(0.3f, 1, 0.2f)));
    cam.camera_to_world = pose;
    const CameraFrame f = make_camera_frame(validated(cam), 64, 64);
    // A point at camera-space (1, 2, -7) is 7 deep.
    EXPECT_NEAR(view_depth(f, vec3(pose * vec4(1, 2, -7, 1))), 7.0f, 1e-5f);
    EXPECT_NEAR(view_depth(f, vec3(pose * vec4(-3, 0.5f, -0.25f, 1))), 0.25f, 1e-5f);
    // Along a ray, depth = t · cos(angle to the view axis).
    const Ray r = primary_ray(f, 3.0f, 60.0f);
    const float cos_axis = glm::dot(r.direction, -vec3(pose[2]));
    EXPECT_NEAR(view_depth(f, r.origin + r.direction * 12.0f), 12.0f * cos_axis, 1e-4f);
}

TEST(OrthographicCamera, RaysAreParallelAndSpanTheOrthoScale) {
    Camera cam;
    cam.type = ProjectionType::Orthographic;
    cam.ortho_scale = 6.0f;
    cam.clip_start = 0.0f;
    cam = validated(cam);
    const CameraFrame f = make_camera_frame(cam, 300, 200);
    const Ray left = primary_ray(f, 0.0f, 100.0f);
    const Ray right = primary_ray(f, 300.0f, 100.0f);
    const Ray top = primary_ray(f, 150.0f, 0.0f);
    const Ray bottom = primary_ray(f, 150.0f, 200.0f);
    for (const Ray& r : {left, right, top, bottom, primary_ray(f, 17.5f, 133.5f)})
        expect_vec_near(r.direction, vec3(0, 0, -1), 0.0f);
    EXPECT_NEAR(right.origin.x - left.origin.x, 6.0f, 1e-5f);
    EXPECT_NEAR(left.origin.x, -3.0f, 1e-5f);
    EXPECT_NEAR(top.origin.y - bottom.origin.y, 4.0f, 1e-5f);
    EXPECT_NEAR(top.origin.y, 2.0f, 1e-5f);
    EXPECT_NEAR(left.origin.z, 0.0f, 1e-6f);
    EXPECT_EQ(left.t_min, cam.clip_start);
    EXPECT_EQ(left.t_max, cam.clip_end);
    // Portrait: the scale spans the height.
    const CameraFrame p = make_camera_frame(cam, 100, 400);
    EXPECT_NEAR(primary_ray(p, 50.0f, 0.0f).origin.y - primary_ray(p, 50.0f, 400.0f).origin.y, 6.0f, 1e-5f);
    // Rotated and moved: every ray points along the camera's -Z.
    Camera moved = cam;
    moved.camera_to_world = test::translate(vec3(4, 0, 2)) * test::rotate(0.5f, vec3(1, 0, 0));
    const CameraFrame m = make_camera_frame(validated(moved), 300, 200);
    const vec3 forward = -vec3(moved.camera_to_world[2]);
    for (float x : {0.0f, 150.0f, 299.5f}) expect_vec_near(primary_ray(m, x, 20.0f).direction, forward, 1e-6f);
    expect_vec_near(primary_ray(m, 150.0f, 100.0f).origin, vec3(4, 0, 2), 1e-5f);
    // The film turns with the camera: the top edge lies 2 units along the camera's +Y.
    expect_vec_near(primary_ray(m, 150.0f, 0.0f).origin, vec3(4, 0, 2) + 2.0f * vec3(moved.camera_to_world[1]), 1e-5f);
    // Ortho depth of a point is its distance along the view axis.
    EXPECT_NEAR(view_depth(m, vec3(4, 0, 2) + forward * 9.0f), 9.0f, 1e-5f);
}

// Over a plane, depth is affine in the pixel position for orthographic projections (from matrices too), its
// inverse for perspective ones (the outline's depth test relies on it): a floor's values down a column.
TEST(CameraFrame, AffineDepthForOrthographicProjectionsOnly) {
    const Camera m{.type = ProjectionType::Matrices, .projection = glm::ortho(-2.0f, 2.0f, -1.5f, 1.5f, 0.1f, 100.0f)};
    EXPECT_TRUE(make_camera_frame(validated(m), 64, 48).affine_depth);
    for (const bool ortho : {false, true}) {
        Camera c;
        c.type = ortho ? ProjectionType::Orthographic : ProjectionType::Perspective;
        c.camera_to_world = glm::inverse(glm::lookAt(vec3(0, 0, 1.7f), vec3(0, 50, 1.0f), vec3(0, 0, 1)));
        const CameraFrame f = make_camera_frame(validated(c), 64, 400);
        EXPECT_EQ(f.affine_depth, ortho);
        std::vector<float> q;
        for (const Ray& r : {primary_ray(f, 32.5f, 250.5f), primary_ray(f, 32.5f, 251.5f), primary_ray(f, 32.5f, 252.5f)}) {
            const float d = view_depth(f, r.origin - r.origin.z / r.direction.z * r.direction);  // on z = 0
            q.push_back(ortho ? d : 1.0f / d);
        }
        EXPECT_NEAR(q[2] - q[1], q[1] - q[0], 1e-3f * std::abs(q[1] - q[0])) << ortho;
    }
}

TEST(MatricesCamera, LookAtPerspectiveMatchesTheEquivalentCamera) {
    const vec3 eye(3, -4, 2), target(0, 0, 0.5f), up(0, 0, 1);
    const int w = 160, h = 90;
    const float fovy = 0.6f;
    const float near = 0.1f, far = 100.0f;
    Camera m;
    m.type = ProjectionType::Matrices;
    m.view = glm::lookAt(eye, target, up);
    m.projection = glm::perspective(fovy, static_cast<float>(w) / static_cast<float>(h), near, far);
    m = validated(m);
    Camera p;
    p.camera_to_world = glm::inverse(m.view);
    p.sensor_fit = SensorFit::Vertical;
    p.sensor_height = 24.0f;
    p.lens = 12.0f / std::tan(0.5f * fovy);
    p.clip_start = near;
    p.clip_end = far;
    p = validated(p);
    const CameraFrame fm = make_camera_frame(m, w, h);
    const CameraFrame fp = make_camera_frame(p, w, h);
    EXPECT_FALSE(fm.affine_depth);  // a perspective projection: inverse depth is affine over a plane
    for (float y = 0.0f; y <= static_cast<float>(h); y += 7.5f)
        for (float x = 0.0f; x <= static_cast<float>(w); x += 10.0f) {
            const Ray rm = primary_ray(fm, x, y);
            const Ray rp = primary_ray(fp, x, y);
            expect_vec_near(rm.direction, rp.direction, 1e-5f);
            // The matrices ray starts on the near plane, where the perspective ray's range begins.
            expect_vec_near(rm.origin, rp.origin + rp.direction * rp.t_min, 1e-4f);
            EXPECT_NEAR(view_depth(fm, rm.origin), near, 1e-4f);
            EXPECT_NEAR(view_depth(fp, rp.origin + rp.direction * 20.0f), view_depth(fm, rp.origin + rp.direction * 20.0f),
                        1e-3f);
        }
}

// primary_ray as glm writes it (the formulas camera.cpp spells out operation by operation).
Ray glm_primary_ray(const CameraFrame& f, float x, float y) {
    const float u = x / static_cast<float>(f.width);
    const float v = y / static_cast<float>(f.height);
    const float px = f.x_min + u * (f.x_max - f.x_min);
    const float py = f.y_max - v * (f.y_max - f.y_min);
    Ray ray;
    if (f.orthographic) {
        ray.origin = f.eye + f.rotation * vec3(px, py, 0.0f);
        ray.direction = -f.rotation[2];
        ray.t_min = f.clip_start;
        ray.t_max = f.clip_end;
        return ray;
    }
    const vec3 local = glm::normalize(vec3(px, py, -1.0f));
    ray.origin = f.eye;
    ray.direction = f.rotation * local;
    ray.t_min = f.clip_start / -local.z;
    ray.t_max = f.clip_end / -local.z;
    return ray;
}

bool same_ray(const Ray& a, const Ray& b) { return std::memcmp(&a, &b, sizeof(Ray)) == 0; }

// Cameras of every kind, turned, shifted, fitted and clipped in various ways.
std::vector<Camera> assorted_cameras() {
    std::vector<Camera> cams;
    std::mt19937 rng(12);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    for (int i = 0; i < 12; ++i) {
        Camera c;
        c.type = i % 3 == 0 ? ProjectionType::Orthographic : ProjectionType::Perspective;
        c.camera_to_world = test::translate(vec3(3.0f * u(rng), 3.0f * u(rng), 3.0f * u(rng))) *
                            test::rotate(3.0f * u(rng), glm::normalize(vec3(u(rng), u(rng), u(rng)) + vec3(0.01f)));
        if (i == 4) c.camera_to_world = mat4(1.0f);
        c.lens = 20.0f + 30.0f * (u(rng) + 1.0f);
        c.sensor_fit = i % 4 == 1 ? SensorFit::Vertical : SensorFit::Auto;
        c.shift_x = 0.2f * u(rng);
        c.shift_y = 0.2f * u(rng);
        c.ortho_scale = 2.0f + 5.0f * (u(rng) + 1.0f);
        c.clip_start = i % 3 == 0 && i % 2 == 0 ? 0.0f : 0.05f + 0.2f * (u(rng) + 1.0f);
        c.pixel_aspect = i % 5 == 2 ? 1.5f : 1.0f;
        cams.push_back(validated(c));
    }
    Camera m;
    m.type = ProjectionType::Matrices;
    m.view = glm::lookAt(vec3(4, -3, 2), vec3(0.0f), vec3(0, 0, 1));
    m.projection = glm::perspective(0.8f, 1.3f, 0.1f, 50.0f);
    cams.push_back(validated(m));
    return cams;
}

TEST(PrimaryRays, WrittenOutFormulasAreGlms) {
    for (const Camera& c : assorted_cameras()) {
        if (c.type == ProjectionType::Matrices) continue;
        for (auto [w, h] : {std::pair{97, 61}, std::pair{64, 64}, std::pair{1920, 1080}}) {
            const CameraFrame f = make_camera_frame(c, w, h);
            for (int y = 0; y < h; y += (h > 100 ? 37 : 1))
                for (int x = 0; x < w; x += (w > 100 ? 13 : 1)) {
                    const float fx = static_cast<float>(x) + 0.5f, fy = static_cast<float>(y) + 0.5f;
                    ASSERT_TRUE(same_ray(primary_ray(f, fx, fy), glm_primary_ray(f, fx, fy))) << x << ", " << y;
                }
        }
    }
}

TEST(PrimaryRays, BlocksAreTheRaysOfTheirPixels) {
    for (const Camera& c : assorted_cameras()) {
        for (auto [w, h] : {std::pair{97, 61}, std::pair{1920, 1080}}) {
            const CameraFrame f = make_camera_frame(c, w, h);
            // Blocks of assorted sizes and places, partial ones at the image edge included.
            for (auto [x0, y0, bw, bh] : {std::tuple{0, 0, 8, 8}, std::tuple{w - 5, h - 3, 5, 3},
                                          std::tuple{17, 9, 13, 7}, std::tuple{3, 1, 1, 1}, std::tuple{0, 0, w, 2}}) {
                std::vector<Ray> rays(static_cast<std::size_t>(bw) * bh);
                primary_rays(f, x0, y0, bw, bh, rays.data());
                for (int j = 0; j < bh; ++j)
                    for (int i = 0; i < bw; ++i) {
                        const Ray want =
                            primary_ray(f, static_cast<float>(x0 + i) + 0.5f, static_cast<float>(y0 + j) + 0.5f);
                        ASSERT_TRUE(same_ray(rays[static_cast<std::size_t>(j) * bw + i], want))
                            << "pixel " << x0 + i << ", " << y0 + j << " of a " << w << " x " << h << " image";
                    }
            }
        }
    }
}

}  // namespace
}  // namespace celbound
