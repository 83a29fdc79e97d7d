#include "raster/raster_setup.hpp"

#include <algorithm>
#include <cmath>

namespace celbound::raster {

namespace {

using glm::dvec4;

dvec4 row_of(const glm::dmat4& m, int i) { return dvec4(m[0][i], m[1][i], m[2][i], m[3][i]); }

// Sutherland–Hodgman against functional `plane` >= 0; returns the new vertex count.
int clip_polygon(const ClipVertex* in, int n, int plane, ClipVertex* out) {
    int m = 0;
    for (int i = 0; i < n; ++i) {
        const ClipVertex& a = in[i];
        const ClipVertex& b = in[(i + 1) % n];
        const double da = a.v[plane], db = b.v[plane];
        if (da >= 0.0) out[m++] = a;
        if ((da >= 0.0) != (db >= 0.0)) {
            // From the endpoint nearer the plane (t <= 1/2): from the other, t rounds to 1 and the far
            // endpoint's size (a vertex at 1e20) is left in the point as its rounding error.
            const bool from_a = std::abs(da) <= std::abs(db);
            const ClipVertex& s = from_a ? a : b;
            const ClipVertex& e = from_a ? b : a;
            const double t = s.v[plane] / (s.v[plane] - e.v[plane]);
            ClipVertex c{};
            for (int k = 0; k < 6; ++k) c.v[k] = s.v[k] + t * (e.v[k] - s.v[k]);
            c.v[plane] = 0.0;
            out[m++] = c;
        }
    }
    return m;
}

struct ScreenVertex {
    double x, y, key, w;
};

bool finite(double v) { return std::isfinite(v); }

// The key's absolute error at a vertex (see kKeySlack): relative rounding plus the error that world
// coordinates of magnitude `scale` carry into the depth, as seen through the key.
double key_error(double key, double w, bool perspective_key, double scale) {
    const double depth_error = 4e-7 * scale;
    if (perspective_key) return kKeySlack * std::abs(key) + depth_error / (w * w);
    return kKeySlack * std::abs(key) + depth_error + 1e-6;
}

void emit(const ScreenVertex& p0, ScreenVertex p1, ScreenVertex p2, const PixelRect& rect, bool perspective_key,
          double scale, double rounding, std::uint32_t owner, std::vector<ScreenTriangle>& out) {
    double area2 = (p1.x - p0.x) * (p2.y - p0.y) - (p2.x - p0.x) * (p1.y - p0.y);
    if (area2 < 0.0) {
        std::swap(p1, p2);
        area2 = -area2;
    }
    const ScreenVertex* p[3] = {&p0, &p1, &p2};
    const double min_x = std::min({p0.x, p1.x, p2.x}), max_x = std::max({p0.x, p1.x, p2.x});
    const double min_y = std::min({p0.y, p1.y, p2.y}), max_y = std::max({p0.y, p1.y, p2.y});
    // The rays' rounding here, in pixels, at the triangle's least W (W is affine and positive over it:
    // least at a vertex); refined below where the key plane gives W.
    double ray_error = rounding / std::min({p0.w, p1.w, p2.w});
    ScreenTriangle t{};
    t.owner = owner;
    // The pixels whose centre may lie within `margin` of it. Clamped to the region in double before the
    // conversion: a box wholly off it (at 1e35 pixels) must not convert to int out of range.
    auto set_box = [&](double margin) {
        auto column = [&](double v) { return std::clamp(v, rect.x0 - 1.0, rect.x1 + 1.0); };
        auto row = [&](double v) { return std::clamp(v, rect.y0 - 1.0, rect.y1 + 1.0); };
        t.x0 = std::max(rect.x0, static_cast<int>(std::ceil(column(min_x - 0.5 - margin))));
        t.x1 = std::min(rect.x1, static_cast<int>(std::floor(column(max_x - 0.5 + margin))) + 1);
        t.y0 = std::max(rect.y0, static_cast<int>(std::ceil(row(min_y - 0.5 - margin))));
        t.y1 = std::min(rect.y1, static_cast<int>(std::floor(row(max_y - 0.5 + margin))) + 1);
    };
    set_box(kEdgeSlack + 1e-3);
    if (t.x0 >= t.x1 || t.y0 >= t.y1) return;
    double key_min = std::min({p0.key, p1.key, p2.key}), key_max = std::max({p0.key, p1.key, p2.key});
    double err = 0.0;
    for (const ScreenVertex* v : p) err = std::max(err, key_error(v->key, v->w, perspective_key, scale));
    double length[3], max_length = 0.0, min_length = kInfinity;
    for (int i = 0; i < 3; ++i) {
        const ScreenVertex& a = *p[i];
        const ScreenVertex& b = *p[(i + 1) % 3];
        length[i] = std::sqrt((b.x - a.x) * (b.x - a.x) + (b.y - a.y) * (b.y - a.y));
        max_length = std::max(max_length, length[i]);
        min_length = std::min(min_length, length[i]);
    }
    // Every pixel of its box left to a ray, the box grown by the rays' rounding where that exceeds the slack.
    auto leave_to_rays = [&] {
        if (!(ray_error <= kEdgeSlack)) set_box(kEdgeSlack + 1e-3 + std::min(ray_error, 1e9));
        t.unsure = true;
        t.key_min = t.key_max = t.kc = static_cast<float>(key_min);
        t.slack = static_cast<float>(err);
        out.push_back(t);
    };
    // Thinner than the edge slack (or degenerate): its orientation and edges are not to be trusted.
    if (!(min_length > 0.0) || !(area2 > max_length * kEdgeSlack) || !finite(area2)) {
        leave_to_rays();
        return;
    }
    auto size = [](const ScreenVertex& v) { return std::abs(v.x) + std::abs(v.y); };
    for (int i = 0; i < 3; ++i) {
        const ScreenVertex& a = *p[i];
        const ScreenVertex& b = *p[(i + 1) % 3];
        const double inv = 1.0 / length[i];
        const double ea = -(b.y - a.y) * inv, eb = (b.x - a.x) * inv;
        t.a[i] = static_cast<float>(ea);
        t.b[i] = static_cast<float>(eb);
        // The offset through the endpoint nearer the origin: through one far off screen (a vertex at 1e32
        // pixels whose edge still crosses the frame) the two products cancel to nothing of the edge's
        // place. Where even the nearer one is far enough for double's rounding to near the edge slack,
        // the edges are not trusted (both endpoints far: an edge from 1e14 to -1e14 pixels).
        const ScreenVertex& n = size(a) <= size(b) ? a : b;
        if (!(size(n) * 1e-15 < kEdgeSlack * (1.0 / 64.0))) t.unsure = true;
        t.c[i] = static_cast<float>(-(ea * n.x + eb * n.y));
        // Top-left rule (y down, E > 0 inside): a left edge has its inside towards +x, a top edge
        // (horizontal) towards +y. Pixel centres exactly on an edge belong to the triangle only there.
        if (t.a[i] > 0.0f || (t.a[i] == 0.0f && t.b[i] > 0.0f)) t.top_left |= 1u << i;
    }
    const double dk1 = p1.key - p0.key, dk2 = p2.key - p0.key;
    const double inv_area2 = 1.0 / area2;
    const double ka = (dk1 * (p2.y - p0.y) - dk2 * (p1.y - p0.y)) * inv_area2;
    const double kb = ((p1.x - p0.x) * dk2 - (p2.x - p0.x) * dk1) * inv_area2;
    const ScreenVertex& n = **std::min_element(p, p + 3, [&](const ScreenVertex* u, const ScreenVertex* v) {
        return size(*u) < size(*v);
    });
    const double kc = n.key - ka * n.x - kb * n.y;  // through the vertex nearest the origin, as c above
    if (!(ray_error <= kEdgeSlack)) {
        // 1/W is affine on screen (the perspective-correct interpolant): over the pixels of the box it is
        // at most its largest value at a corner (a ground quad crossing the near plane is seen far from it).
        const double i0 = 1.0 / p0.w, d1 = 1.0 / p1.w - i0, d2 = 1.0 / p2.w - i0;
        const double ia = (d1 * (p2.y - p0.y) - d2 * (p1.y - p0.y)) * inv_area2;
        const double ib = ((p1.x - p0.x) * d2 - (p2.x - p0.x) * d1) * inv_area2;
        const double ic = 1.0 / n.w - ia * n.x - ib * n.y;
        double inv_w = 0.0;
        for (const double x : {t.x0 + 0.5, t.x1 - 0.5})
            for (const double y : {t.y0 + 0.5, t.y1 - 0.5}) inv_w = std::max(inv_w, ia * x + ib * y + ic);
        ray_error = std::min(ray_error, rounding * inv_w * (1.0 + 1e-6));
    }
    if (!(ray_error <= kEdgeSlack)) {
        leave_to_rays();
        return;
    }
    t.ka = static_cast<float>(ka);
    t.kb = static_cast<float>(kb);
    t.kc = static_cast<float>(kc);
    t.key_min = static_cast<float>(key_min);
    t.key_max = static_cast<float>(key_max);
    // The key at a pixel: its vertices' error, a shift of the triangle by up to kEdgeSlack pixels, and the
    // float evaluation of the plane.
    const double eval = 4e-7 * (std::abs(ka) * std::max(std::abs(min_x), std::abs(max_x)) +
                                std::abs(kb) * std::max(std::abs(min_y), std::abs(max_y)) + std::abs(kc));
    t.slack = static_cast<float>(err + (std::abs(ka) + std::abs(kb)) * kEdgeSlack + eval);
    out.push_back(t);
}

}  // namespace

ClipVertex clip_vertex(const ClipRows& rows, const vec3& p) {
    const dvec4 h(p.x, p.y, p.z, 1.0);
    ClipVertex c{};
    for (int i = 0; i < 6; ++i) c.v[i] = glm::dot(rows.rows[static_cast<std::size_t>(i)], h);
    return c;
}

ClipRows world_clip_rows(const CameraFrame& f) {
    ClipRows r;
    const dvec4 one(0.0, 0.0, 0.0, 1.0);
    const double width = f.width, height = f.height;
    if (f.from_matrices) {
        const glm::dmat4& clip = f.clip_from_world;
        const dvec4 cx = row_of(clip, 0), cy = row_of(clip, 1), cz = row_of(clip, 2), cw = row_of(clip, 3);
        r.rows[ClipRows::X] = (cx + cw) * (0.5 * width);
        r.rows[ClipRows::Y] = (cw - cy) * (0.5 * height);
        r.rows[ClipRows::Z] = cz;
        r.rows[ClipRows::W] = cw;
        r.rows[ClipRows::Near] = cz + cw * (1.0 + kKeySlack);
        r.rows[ClipRows::Far] = cw * (1.0 + kKeySlack) - cz;
        return r;
    }
    const glm::dmat4 view(f.world_to_camera);
    const dvec4 r0 = row_of(view, 0), r1 = row_of(view, 1), r2 = row_of(view, 2);
    const double sx = width / (static_cast<double>(f.x_max) - f.x_min);
    const double sy = height / (static_cast<double>(f.y_max) - f.y_min);
    if (f.orthographic) {
        const double s = kKeySlack * f.clip_start + 1e-5 * f.clip_end;
        r.rows[ClipRows::X] = (r0 - one * static_cast<double>(f.x_min)) * sx;
        r.rows[ClipRows::Y] = (one * static_cast<double>(f.y_max) - r1) * sy;
        r.rows[ClipRows::Z] = -r2;
        r.rows[ClipRows::W] = one;
        r.rows[ClipRows::Near] = -r2 - one * (f.clip_start - s);
        r.rows[ClipRows::Far] = r2 + one * (f.clip_end + s);
        return r;
    }
    r.rows[ClipRows::X] = (r0 + r2 * static_cast<double>(f.x_min)) * sx;
    r.rows[ClipRows::Y] = (-r2 * static_cast<double>(f.y_max) - r1) * sy;
    r.rows[ClipRows::Z] = -one;
    r.rows[ClipRows::W] = -r2;
    r.rows[ClipRows::Near] = -r2 - one * (f.clip_start * (1.0 - kKeySlack));
    r.rows[ClipRows::Far] = r2 + one * (f.clip_end * (1.0 + kKeySlack));
    return r;
}

ClipRows object_clip_rows(const ClipRows& world, const mat4& object_to_world) {
    const glm::dmat4 m(object_to_world);
    ClipRows r;
    for (std::size_t i = 0; i < 6; ++i) r.rows[i] = world.rows[i] * m;
    return r;
}

bool box_may_be_visible(const ClipRows& rows, const PixelRect& rect, const Bounds3& box) {
    const dvec4& x = rows.rows[ClipRows::X];
    const dvec4& y = rows.rows[ClipRows::Y];
    const dvec4& w = rows.rows[ClipRows::W];
    const dvec4 planes[6] = {x - w * (rect.x0 - 1.0), w * (rect.x1 + 1.0) - x, y - w * (rect.y0 - 1.0),
                             w * (rect.y1 + 1.0) - y, rows.rows[ClipRows::Near], rows.rows[ClipRows::Far]};
    for (const dvec4& p : planes) {
        // The largest value of an affine function over a box, one axis at a time.
        double hi = p.w;
        for (int k = 0; k < 3; ++k) hi += std::max(p[k] * box.lo[k], p[k] * box.hi[k]);
        if (hi < 0.0) return false;
    }
    return true;
}

double ray_rounding_pixels(const ClipRows& world, const PixelRect& rect, double scale) {
    // d(X/W) = (X - x·W)·dp / W per world step dp: the linear parts' combination is largest at an end of
    // the region's range of x (a norm of an affine function of x), likewise for y.
    auto linear = [&](int row) { return glm::dvec3(world.rows[static_cast<std::size_t>(row)]); };
    const glm::dvec3 x = linear(ClipRows::X), y = linear(ClipRows::Y), w = linear(ClipRows::W);
    auto widest = [&](const glm::dvec3& row, double lo, double hi) {
        return std::max(glm::length(row - w * lo), glm::length(row - w * hi));
    };
    const double per_unit = widest(x, rect.x0 - 1.0, rect.x1 + 1.0) + widest(y, rect.y0 - 1.0, rect.y1 + 1.0);
    return 2.0 * 6e-8 * scale * per_unit;
}

int setup_triangle(const PixelRect& rect, bool perspective_key, double scale, double rounding, const ClipVertex& v0,
                   const ClipVertex& v1, const ClipVertex& v2, std::uint32_t owner, std::vector<ScreenTriangle>& out) {
    // Wholly behind the near or beyond the far plane.
    for (const int plane : {static_cast<int>(ClipRows::Near), static_cast<int>(ClipRows::Far)})
        if (v0.v[plane] < 0.0 && v1.v[plane] < 0.0 && v2.v[plane] < 0.0) return 0;
    ClipVertex poly[8], tmp[8];
    poly[0] = v0;
    poly[1] = v1;
    poly[2] = v2;
    int n = 3;
    for (const int plane : {static_cast<int>(ClipRows::Near), static_cast<int>(ClipRows::Far)}) {
        bool all_in = true;
        for (int i = 0; i < n; ++i) all_in = all_in && poly[i].v[plane] >= 0.0;
        if (all_in) continue;
        n = clip_polygon(poly, n, plane, tmp);
        std::copy(tmp, tmp + n, poly);
        if (n < 3) return 0;
    }
    ScreenVertex s[8];
    bool ok = true;
    double min_x = kInfinity, max_x = -kInfinity, min_y = kInfinity, max_y = -kInfinity;
    for (int i = 0; i < n; ++i) {
        const double w = poly[i].v[ClipRows::W];
        if (!(w > 0.0)) ok = false;
        const double inv_w = 1.0 / w;
        s[i] = {poly[i].v[ClipRows::X] * inv_w, poly[i].v[ClipRows::Y] * inv_w, poly[i].v[ClipRows::Z] * inv_w, w};
        if (!finite(s[i].x) || !finite(s[i].y) || !finite(s[i].key)) ok = false;
        min_x = std::min(min_x, s[i].x);
        max_x = std::max(max_x, s[i].x);
        min_y = std::min(min_y, s[i].y);
        max_y = std::max(max_y, s[i].y);
    }
    const std::size_t before = out.size();
    if (!ok) {
        // Nothing on screen can be trusted about it: the whole region is left to rays.
        ScreenTriangle t{};
        t.unsure = true;
        t.owner = owner;
        t.key_min = t.key_max = t.kc = -kInfinity;
        t.x0 = rect.x0, t.y0 = rect.y0, t.x1 = rect.x1, t.y1 = rect.y1;
        out.push_back(t);
        return 1;
    }
    if (max_x < rect.x0 - 1.0 || min_x > rect.x1 + 1.0 || max_y < rect.y0 - 1.0 || min_y > rect.y1 + 1.0) return 0;
    for (int i = 1; i + 1 < n; ++i) emit(s[0], s[i], s[i + 1], rect, perspective_key, scale, rounding, owner, out);
    return static_cast<int>(out.size() - before);
}

}  // namespace celbound::raster
