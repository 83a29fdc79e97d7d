// Triangle setup for the visibility rasterizer (visibility_raster.hpp): the camera as affine functionals
// of the world point, frustum culling of boxes, near/far clipping and the screen-space edge and depth
// equations of one triangle. Internal to native/src.
//
// Coordinates: full-frame pixels, x to the right and y down, pixel (i, j) centred at (i + 0.5, j + 0.5),
// exactly the positions primary_ray(frame, x, y) maps (camera.hpp).
#pragma once

#include "celbound/camera.hpp"
#include "celbound/geometry.hpp"

#include <array>
#include <cstdint>
#include <vector>

namespace celbound::raster {

// Distance in pixels from an edge within which coverage is not trusted: such pixels are resolved by a
// traced ray. It exceeds, by more than an order of magnitude, the float error of projecting a vertex and of the
// primary ray's direction for scenes whose coordinates are within ~100x the camera distance.
inline constexpr float kEdgeSlack = 1.0f / 256.0f;
// Relative depth-key difference below which two candidates of a pixel count as a tie (the ray decides).
inline constexpr double kKeySlack = 1e-4;

// The six affine functionals of a homogeneous point (x, y, z, 1): X, Y, Z, W with pixel = (X/W, Y/W) and
// depth key Z/W (smaller is nearer, affine in screen space), and the near and far plane functions, >= 0
// inside (slackened by kKeySlack so that whatever a ray can hit within its (t_min, t_max) survives).
//   perspective:  W = view depth, Z = -1 (key = -1 / depth);   orthographic: W = 1, Z = view depth;
//   matrices:     (X, Y) from clip x, y, w; Z = clip z, W = clip w (key = NDC z).
struct ClipRows {
    std::array<glm::dvec4, 6> rows{};
    enum { X = 0, Y = 1, Z = 2, W = 3, Near = 4, Far = 5 };
};

ClipRows world_clip_rows(const CameraFrame& frame);
// rows * object_to_world: the same functionals of an object-space point.
ClipRows object_clip_rows(const ClipRows& world, const mat4& object_to_world);

// The region's pixel rectangle [x0, x1) x [y0, y1) (full frame).
struct PixelRect {
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};

// False when no point of the box can project into the rectangle grown by one pixel within the clip range
// (the box wholly outside one of the six planes). Conservative in exact arithmetic; done in double.
bool box_may_be_visible(const ClipRows& rows, const PixelRect& rect, const Bounds3& box);

// One screen-space triangle (a whole triangle, or one fan piece of its clipped polygon), oriented so that
// the three edge functions E_i = (a_i x + b_i y) + c_i are positive inside and measure signed distance in
// pixels. `owner` indexes the raster's list of source triangles (instance, triangle, leaf, slot).
struct ScreenTriangle {
    float a[3], b[3], c[3];
    float ka = 0.0f, kb = 0.0f, kc = 0.0f;  // depth key plane
    float key_min = 0.0f, key_max = 0.0f;   // clamp of the key to the vertices' range
    float slack = 0.0f;                     // the key's uncertainty at any pixel of the triangle
    std::uint32_t top_left = 0;             // bit i: edge i is a top or left edge (top-left fill rule)
    std::uint32_t owner = 0;
    bool unsure = false;  // degenerate on screen: every pixel of its box is uncertain (lo = key_min - slack)
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // pixels whose centre may lie within kEdgeSlack of it, x1/y1 exclusive
};

// A vertex under the six functionals (they interpolate linearly along an edge).
struct ClipVertex {
    double v[6];
};
ClipVertex clip_vertex(const ClipRows& rows, const vec3& p);

// How far, in pixels times the clip W of the point, a traced ray's rounding can move what it meets: twice
// the float rounding (6e-8) of `scale`, the coordinates' magnitude as coordinate_scale gives it (the eye's,
// the instance's box', times its ray amplification over a rotation's), through the largest pixel motion
// a unit world step makes over the region. A triangle where this, over its least W, exceeds kEdgeSlack is
// left to rays wholly (a camera far from the origin with a narrow lens, an instance that grows rounding):
// its edges' slack would not cover what the rays do.
double ray_rounding_pixels(const ClipRows& world, const PixelRect& rect, double scale);

// Sets up the triangle of clip vertices (v0, v1, v2) (clip_vertex under object_clip_rows): culls it, clips it against
// the near and far planes and appends its screen triangles (none, one, or a fan of up to three) to `out`.
// `scale` is the magnitude of the coordinates involved (for the key's absolute error), `rounding`
// ray_rounding_pixels'. Returns the number of screen triangles appended.
int setup_triangle(const PixelRect& rect, bool perspective_key, double scale, double rounding, const ClipVertex& v0,
                   const ClipVertex& v1, const ClipVertex& v2, std::uint32_t owner, std::vector<ScreenTriangle>& out);

}  // namespace celbound::raster
