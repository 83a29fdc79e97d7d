#include "render/stages.hpp"

#include "accel/tree_walk.hpp"
#include "raster/visibility_raster.hpp"
#include "scene/packet.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <vector>

namespace celbound {

namespace {

// Image-space pruning: whether any primary ray of the pixel rectangle [x0, x1) × [y0, y1) (full-frame
// pixels) can meet an instance's world box. The rectangle's four side planes (through its corner rays,
// pushed out by half a pixel, more than any rounding) bound every pixel-centre ray; a box wholly outside
// one plane meets none of them. Walks a top-level BVH (the scene's or the hulls').
bool rect_may_hit(const Bvh& top, const CameraFrame& frame, float x0, float y0, float x1, float y1) {
    if (top.nodes.empty()) return false;
    const Ray corner[4] = {primary_ray(frame, x0, y0), primary_ray(frame, x1, y0), primary_ray(frame, x1, y1),
                           primary_ray(frame, x0, y1)};
    const Ray middle = primary_ray(frame, 0.5f * (x0 + x1), 0.5f * (y0 + y1));
    struct Plane {
        vec3 point, normal;
    };
    Plane planes[4];
    for (int i = 0; i < 4; ++i) {
        const Ray& a = corner[i];
        const Ray& b = corner[(i + 1) % 4];
        // The plane holding ray a and a point of ray b (perspective, orthographic and matrix cameras alike).
        vec3 n = glm::cross(a.direction, (b.origin + b.direction) - a.origin);
        if (glm::dot(n, (middle.origin + middle.direction) - a.origin) < 0.0f) n = -n;
        if (!all_finite(n) || glm::dot(n, n) == 0.0f) return true;  // degenerate: do not prune
        planes[i] = {a.origin, n};
    }
    // The planes bound every pixel ray only if they hold the corner rays' segments, which they do when the
    // rays meet in one eye point or are parallel and the segments lie on one side of the eye. A matrix camera
    // can break that (skew rays, or a near plane behind the eye): then every segment end of the corner rays
    // and of the middle ray must still lie inside, or nothing is culled.
    auto inside = [&](const vec3& q, float slack) {
        for (const Plane& p : planes) {
            const vec3 d = q - p.point;
            if (glm::dot(p.normal, d) < -slack * glm::length(p.normal) * (glm::length(d) + 1.0f)) return false;
        }
        return true;
    };
    auto segment_inside = [&](const Ray& r, float slack) {
        const float far = std::isfinite(r.t_max) ? r.t_max : r.t_min + 1.0f;
        return inside(r.origin + r.direction * r.t_min, slack) && inside(r.origin + r.direction * far, slack);
    };
    // Unbounded rays of a matrix camera (its far plane at infinity) need not stay between the planes past
    // any segment end: nothing is culled.
    for (const Ray& r : corner)
        if (!segment_inside(r, 1e-4f) || (frame.from_matrices && !std::isfinite(r.t_max))) return true;
    if (!segment_inside(middle, 0.0f) || (frame.from_matrices && !std::isfinite(middle.t_max))) return true;
    std::vector<std::uint32_t> stack;
    auto meets_box = [&](std::uint32_t, const BvhNode& node) {
        for (const Plane& p : planes) {
            const vec3 far(p.normal.x > 0.0f ? node.box.hi.x : node.box.lo.x, p.normal.y > 0.0f ? node.box.hi.y : node.box.lo.y,
                           p.normal.z > 0.0f ? node.box.hi.z : node.box.lo.z);
            if (glm::dot(p.normal, far - p.point) < 0.0f) return false;
        }
        return true;
    };
    return walk_top_down(top.nodes, 0, stack, meets_box, [](std::uint32_t, const BvhNode&) { return true; });
}

// The G-buffer entry (and hull) of pixel (x, y) of the traced region from its primary ray, that ray's
// closest hit and, where it hit, the surface there.
// Pixel p of the traced region sees no surface (nor, with pruning, a hierarchy leaf).
void store_background(FrameContext& f, std::size_t p) {
    f.g.set_background(p);
    if (f.cache) f.g.leaf[p] = kInvalidIndex;
}

// Whether the proofs' surface slack holds at a primary hit (surface_slack_holds), with the hit triangle's
// largest coordinate as the magnitude that the watertight test rounds by: in world space, and in object
// space times the instance's ‖matrix‖∞ (what its roundings there amount to in the world). The instance's
// bound on it (its mesh's box, both ways) answers first, and only where that fails is the triangle's own
// computed; the last instance's and triangle's are kept (neighbouring pixels mostly share them): one per
// thread.
class SlackTest {
public:
    bool holds(const Scene& scene, const Hit& hit, const vec3& p, float origin_max) {
        const Instance& inst = scene.instances()[hit.instance];
        const Mesh& mesh = *scene.meshes()[inst.mesh];
        if (instance_ != hit.instance) {
            instance_ = hit.instance;
            triangle_ = kInvalidIndex;
            m_ = glm::dmat4(inst.object_to_world);
            norm_ = 0.0;
            for (int r = 0; r < 3; ++r)
                norm_ = std::max(norm_, std::abs(m_[0][r]) + std::abs(m_[1][r]) + std::abs(m_[2][r]));
            instance_bound_ = 0.0;
            for (int c = 0; c < 8; ++c) {
                const glm::dvec3 o(c & 1 ? mesh.bounds.hi.x : mesh.bounds.lo.x, c & 2 ? mesh.bounds.hi.y : mesh.bounds.lo.y,
                                   c & 4 ? mesh.bounds.hi.z : mesh.bounds.lo.z);
                instance_bound_ = std::max(instance_bound_, magnitude(o));
            }
        }
        if (surface_slack_holds(p, origin_max, instance_bound_)) return true;
        if (triangle_ != hit.triangle) {
            triangle_ = hit.triangle;
            triangle_bound_ = 0.0;
            const uvec3 t = mesh.data.triangles[hit.triangle];
            for (const std::uint32_t v : {t.x, t.y, t.z})
                triangle_bound_ = std::max(triangle_bound_, magnitude(glm::dvec3(mesh.data.positions[v])));
        }
        return surface_slack_holds(p, origin_max, triangle_bound_);
    }

private:
    // An object-space point's largest coordinate in the world and times the matrix's norm.
    double magnitude(const glm::dvec3& o) const {
        const glm::dvec3 w(m_ * glm::dvec4(o, 1.0));
        return std::max({std::abs(w.x), std::abs(w.y), std::abs(w.z), norm_ * std::max({std::abs(o.x), std::abs(o.y), std::abs(o.z)})});
    }

    std::uint32_t instance_ = kInvalidIndex, triangle_ = kInvalidIndex;
    glm::dmat4 m_{1.0};
    double norm_ = 0.0, instance_bound_ = 0.0, triangle_bound_ = 0.0;
};

// With pruning, also its hierarchy leaf and whether the proofs' slack holds there (while the surface is at hand).
void store_primary_hit(FrameContext& f, int x, int y, const Ray& ray, const Hit& hit, const SurfacePoint& surface,
                       PruneCache::LocateMemo& memo, SlackTest& slack) {
    const std::size_t p = static_cast<std::size_t>(y) * f.width + x;
    if (f.hulls) f.hull[p] = f.hulls->hull_before(ray, hit);
    if (!hit.found()) {
        store_background(f, p);
        return;
    }
    f.g.instance[p] = hit.instance;
    f.g.triangle[p] = hit.triangle;
    f.g.surface[p] = surface;
    f.g.back_facing[p] = surface.back_facing ? 1 : 0;
    f.g.depth[p] = view_depth(f.frame, surface.position);
    f.g.material[p] = surface.material;
    if (f.cache) {
        f.g.leaf[p] = f.cache->locate(f.scene, hit.instance, hit.triangle, surface.position, f.origin_max, memo);
        f.g.slack_holds[p] = slack.holds(f.scene, hit, surface.position, f.origin_max) ? 1 : 0;
    }
}

}  // namespace

// This frame's hull shells, when some material asks for one.
void build_hulls(FrameContext& f) {
    if (!f.settings.hull) return;
    if (std::none_of(f.scene.materials().begin(), f.scene.materials().end(), [](const Material& m) { return m.hull; }))
        return;
    const auto start = Clock::now();
    auto layer = std::make_unique<HullLayer>(f.scene, f.frame, f.settings.outline, f.settings.height);
    f.result.stats.time_hull = seconds_since(start);
    f.result.stats.hull_triangles = layer->triangle_count();
    if (layer->empty()) return;
    f.hulls = std::move(layer);
    f.hull.assign(f.pixels, kInvalidIndex);
}

// One primary ray through each pixel centre, except in tiles no ray of which can meet an instance (or a
// hull). Each 8 x 8 block of a tile gets its rays, hits and surface points together: with
// settings.packets its rays are traced as one packet (packet.hpp), else one at a time, with the same
// hits either way. A hull met before the surface marks the pixel with the hull's material.
void trace_visibility(FrameContext& f) {
    const auto start = Clock::now();
    std::atomic<std::uint64_t> culled_tiles{0}, culled_pixels{0}, fallback{0}, raster_ns{0};
    std::unique_ptr<raster::VisibilityRaster> raster;
    const raster::PixelRect region{f.x0, f.y0, f.x0 + f.width, f.y0 + f.height};
    if (f.settings.visibility == Visibility::Raster && raster::VisibilityRaster::supports(f.scene, f.frame, region))
        raster = std::make_unique<raster::VisibilityRaster>(f.scene, f.frame, region, f.settings.tile_size, f.pool);
    f.pool.parallel_for(
        f.tiles.size(),
        [&](std::size_t i) {
            const Tile& tile = f.tiles[i];
            auto may_hit = [&](const Bvh& top) {
                return rect_may_hit(top, f.frame, static_cast<float>(tile.x0 + f.x0) - 0.5f,
                                    static_cast<float>(tile.y0 + f.y0) - 0.5f, static_cast<float>(tile.x1 + f.x0) + 0.5f,
                                    static_cast<float>(tile.y1 + f.y0) + 0.5f);
            };
            if (!may_hit(f.scene.top_level()) && !(f.hulls && may_hit(f.hulls->top_level()))) {
                culled_tiles.fetch_add(1, std::memory_order_relaxed);
                culled_pixels.fetch_add(static_cast<std::uint64_t>(tile.x1 - tile.x0) * (tile.y1 - tile.y0),
                                        std::memory_order_relaxed);
                for (int y = tile.y0; y < tile.y1; ++y)
                    for (int x = tile.x0; x < tile.x1; ++x) store_background(f, static_cast<std::size_t>(y) * f.width + x);
                return;
            }
            Ray rays[kMaxPacketRays];
            Hit hits[kMaxPacketRays];
            SurfacePoint surfaces[kMaxPacketRays];
            PruneCache::LocateMemo memo;
            SlackTest slack;
            raster::TileSamples samples;
            if (raster) {
                const auto raster_start = Clock::now();
                raster->rasterize_tile({tile.x0 + f.x0, tile.y0 + f.y0, tile.x1 + f.x0, tile.y1 + f.y0}, samples);
                raster_ns += static_cast<std::uint64_t>(1e9 * seconds_since(raster_start));
            }
            for_each_block(tile, [&](int bx, int by, int w, int h) {
                const auto n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
                primary_rays(f.frame, bx + f.x0, by + f.y0, w, h, rays);
                if (raster) {
                    fallback += raster->resolve(samples, bx + f.x0, by + f.y0, w, h, rays, hits);
                } else if (f.settings.packets) {
                    closest_hits(f.scene, std::span<const Ray>(rays, n), std::span<Hit>(hits, n), PacketKernel::Best,
                                 RayKind::Camera);
                } else {
                    for (std::size_t k = 0; k < n; ++k) f.scene.closest_hit(rays[k], hits[k], Culling::None, RayKind::Camera);
                }
                f.scene.surfaces_at(std::span<const Ray>(rays, n), std::span<const Hit>(hits, n),
                                   std::span<SurfacePoint>(surfaces, n));
                for (int dy = 0; dy < h; ++dy)
                    for (int dx = 0; dx < w; ++dx) {
                        const std::size_t k = static_cast<std::size_t>(dy) * w + dx;
                        store_primary_hit(f, bx + dx, by + dy, rays[k], hits[k], surfaces[k], memo, slack);
                    }
            });
        },
        stage_poll(f.poll, 0.0, 0.15));
    RenderStats& stats = f.result.stats;
    stats.time_visibility = seconds_since(start);
    stats.tiles_total = f.tiles.size();
    stats.tiles_culled = culled_tiles;
    stats.pixels_culled = culled_pixels;
    stats.rays_primary = f.pixels - culled_pixels;
    if (raster) {
        stats.time_raster = raster->setup_seconds() + 1e-9 * static_cast<double>(raster_ns) / f.pool.size();
        stats.raster_triangles = raster->triangles();
        stats.pixels_raster_fallback = fallback;
    }
}

}  // namespace celbound
