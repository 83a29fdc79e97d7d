// Cameras as Blender defines them, and the primary rays they shoot through pixels.
#pragma once

#include "celbound/geometry.hpp"

namespace celbound {

enum class ProjectionType { Perspective, Orthographic, Matrices };
enum class SensorFit { Auto, Horizontal, Vertical };

struct Camera {
    ProjectionType type = ProjectionType::Perspective;
    mat4 camera_to_world{1.0f};  // looks down its -Z axis with +Y up; scale is ignored
    float lens = 50.0f;          // mm
    float sensor_width = 36.0f;  // mm
    float sensor_height = 24.0f;
    SensorFit sensor_fit = SensorFit::Auto;
    float shift_x = 0.0f;  // in units of the fitted image dimension
    float shift_y = 0.0f;
    float ortho_scale = 6.0f;
    float clip_start = 0.1f;
    float clip_end = 1000.0f;
    float pixel_aspect = 1.0f;  // pixel width / pixel height
    // ProjectionType::Matrices: OpenGL conventions (camera looks down -Z, clip space z in [-1, 1]).
    mat4 view{1.0f};
    mat4 projection{1.0f};
};

// Throws InvalidArgument for non-finite or out-of-range parameters and singular matrices.
Camera validated(Camera camera);

// A camera prepared for one image size: everything a primary ray needs, computed once per frame.
struct CameraFrame {
    int width = 0;
    int height = 0;
    bool orthographic = false;
    bool from_matrices = false;
    // Over a plane the view depth is affine in the pixel position (orthographic projections, from matrices
    // too); else its inverse is.
    bool affine_depth = false;
    vec3 eye{0.0f};
    mat3 rotation{1.0f};  // camera axes in world space (columns X, Y, Z)
    // The view plane at z = -1 (perspective) or the film rectangle (orthographic), in camera space.
    float x_min = -1.0f, x_max = 1.0f, y_min = -1.0f, y_max = 1.0f;
    float clip_start = 0.1f, clip_end = 1000.0f;
    // From matrices, in double: the float matrices of a wide clip range (1 mm to 100 km) compose and invert
    // too coarsely in float, which moved or emptied the image.
    glm::dmat4 clip_from_world{1.0};
    glm::dmat4 world_from_clip{1.0};
    mat4 world_to_camera{1.0f};
};

CameraFrame make_camera_frame(const Camera& camera, int width, int height);

// The primary ray through image position (x, y) in pixels, x to the right and y down from the top-left
// corner; pixel (i, j) has its centre at (i + 0.5, j + 0.5). Rays span the clip range: t in (t_min, t_max).
Ray primary_ray(const CameraFrame& frame, float x, float y);

// The primary rays through the pixel centres of the block [x0, x0 + w) x [y0, y0 + h), row by row:
// rays[j * w + i] is primary_ray(frame, x0 + i + 0.5, y0 + j + 0.5) bit for bit, computed several at a time.
void primary_rays(const CameraFrame& frame, int x0, int y0, int w, int h, Ray* rays);

// Camera-space distance along the view axis of a world-space point (the depth pass).
inline float view_depth(const CameraFrame& frame, const vec3& point) {
    return -(frame.world_to_camera * vec4(point, 1.0f)).z;
}

}  // namespace celbound
