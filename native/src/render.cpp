#include "celbound/render.hpp"

#include "celbound/errors.hpp"
#include "celbound/gbuffer.hpp"
#include "celbound/highlight.hpp"
#include "celbound/hull.hpp"
#include "celbound/packet.hpp"
#include "celbound/shade.hpp"
#include "celbound/tile_progress.hpp"
#include "celbound/tint.hpp"
#include "indirect/irradiance_cache.hpp"
#include "raster/visibility_raster.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <mutex>
#include <string>

namespace celbound {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
    return std::chrono::duration<double>(Clock::now() - start).count();
}

void require(bool ok, const std::string& what) {
    if (!ok) throw InvalidArgument(what);
}

// Bytes of the per-pixel buffers of one render: G-buffer, image and passes.
std::size_t frame_bytes(std::size_t pixels) {
    return pixels * (GBuffer::bytes_per_pixel + sizeof(vec4) + 2 * sizeof(float) + sizeof(vec3) +
                     2 * sizeof(std::int32_t) + 1);
}

// Refuses up front what the machine cannot hold: with overcommit, a failed allocation would otherwise
// surface as the process being killed part-way through filling the buffers.
void require_memory(std::size_t bytes) {
    const long pages = sysconf(_SC_PHYS_PAGES);
    const long page_size = sysconf(_SC_PAGE_SIZE);
    if (pages <= 0 || page_size <= 0) return;
    const double physical = static_cast<double>(pages) * static_cast<double>(page_size);
    if (static_cast<double>(bytes) > 0.8 * physical)
        throw OutOfMemory("render: the image needs " + std::to_string(bytes >> 20) + " MiB for its buffers, more than " +
                          std::to_string(static_cast<long long>(0.8 * physical) >> 20) + " MiB this machine can give");
}

// The prune pass's code for a pixel shaded without rays because visibility proofs answered its shadow
// tests (after ShadingPath's 0..3).
constexpr std::int32_t kPruneProvenNoRays = 4;

// Primary visibility and the first shadow rays work in blocks of kPacketBlock x kPacketBlock pixels (one
// packet each).
constexpr int kPacketBlock = 8;
static_assert(kPacketBlock * kPacketBlock <= kMaxPacketRays);

struct Tile {
    int x0, y0, x1, y1;
};

// Calls block(bx, by, w, h) for each kPacketBlock x kPacketBlock block of the tile (smaller at its edges).
template <class BlockFn>
void for_each_block(const Tile& tile, BlockFn&& block) {
    for (int by = tile.y0; by < tile.y1; by += kPacketBlock)
        for (int bx = tile.x0; bx < tile.x1; bx += kPacketBlock)
            block(bx, by, std::min(tile.x1, bx + kPacketBlock) - bx, std::min(tile.y1, by + kPacketBlock) - by);
}

std::vector<Tile> make_tiles(int width, int height, int size) {
    std::vector<Tile> tiles;
    for (int y = 0; y < height; y += size)
        for (int x = 0; x < width; x += size)
            tiles.push_back({x, y, std::min(width, x + size), std::min(height, y + size)});
    return tiles;
}

// A poll for one stage: maps the stage's own fraction into the whole render's progress.
// Also asks once up front, so that a cancel is seen before a stage starts, however short it is.
PollFn stage_poll(const PollFn& poll, double begin, double end) {
    if (!poll) return {};
    if (!poll(begin)) throw Cancelled();
    return [&poll, begin, end](double f) { return poll(begin + (end - begin) * f); };
}

// Weber's law: a just-noticeable difference of 4% of the mean lighting of the visible surfaces (ambient
// plus unshadowed direct light, no rays), as τ.
float weber_tau(const Scene& scene, const GBuffer& g, float ambient) {
    double sum = 0.0;
    std::size_t n = 0;
    for (std::size_t p = 0; p < g.pixels(); ++p) {
        if (g.instance[p] == kInvalidIndex) continue;
        double direct = 0.0;
        for (const Light& light : scene.lights()) direct += light_term(light, g.surface[p]).value;
        sum += ambient + direct / kPi;
        ++n;
    }
    const double mean = n ? sum / static_cast<double>(n) : 0.0;
    const double tau = 0.04 * mean;
    return tau > 1e-6 ? static_cast<float>(tau) : 1e-6f;
}

// Everything that node results depend on, except the camera: a changed signature drops them.
std::string prune_signature(const Scene& scene, const RenderSettings& s, float tau) {
    std::string sig;
    auto put = [&sig](const auto& v) { sig.append(reinterpret_cast<const char*>(&v), sizeof(v)); };
    put(scene.content_version());
    put(s.prune.mode);
    put(s.prune.hierarchy.kind);
    put(s.prune.hierarchy.octree_max_depth);
    put(s.prune.hierarchy.octree_min_primitives);
    put(s.prune.cone_split);
    put(s.shadows);
    put(s.bounces);
    put(s.bounce_samples);
    put(s.prove_visibility);
    put(s.indirect);
    put(s.indirect_resolution);
    put(s.indirect_rays);
    put(scene.indirect_cache().version());
    put(s.quantizer);
    put(s.bands);
    put(tau);
    return sig;
}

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
    for (const Ray& r : corner)
        if (!segment_inside(r, 1e-4f)) return true;
    if (!segment_inside(middle, 0.0f)) return true;
    std::uint32_t stack[64];
    int top_index = 0;
    stack[top_index++] = 0;
    while (top_index > 0) {
        const BvhNode& node = top.nodes[stack[--top_index]];
        bool outside = false;
        for (const Plane& p : planes) {
            const vec3 far(p.normal.x > 0.0f ? node.box.hi.x : node.box.lo.x, p.normal.y > 0.0f ? node.box.hi.y : node.box.lo.y,
                           p.normal.z > 0.0f ? node.box.hi.z : node.box.lo.z);
            if (glm::dot(p.normal, far - p.point) < 0.0f) {
                outside = true;
                break;
            }
        }
        if (outside) continue;
        if (node.is_leaf()) return true;
        stack[top_index++] = node.first;
        stack[top_index++] = node.first + 1;
    }
    return false;
}

}  // namespace

void validate(const RenderSettings& s) {
    require(s.width > 0 && s.height > 0, "width and height must be positive, got " + std::to_string(s.width) + "x" +
                                             std::to_string(s.height));
    require(s.width <= 65536 && s.height <= 65536, "width and height must be at most 65536");
    require(s.bands >= 1 && s.bands <= 65536, "bands must lie in [1, 65536]");
    require(std::isfinite(s.tau) && s.tau > 0.0f, "tau must be positive and finite");
    require(s.bounces == 0 || s.bounces == 1, "bounces must be 0 or 1");
    require(s.bounce_samples >= 0 && s.bounce_samples <= 4096, "bounce_samples must lie in [0, 4096]");
    require(s.indirect_resolution >= 2 && s.indirect_resolution <= 128, "indirect_resolution must lie in [2, 128]");
    require(s.indirect_rays >= 1 && s.indirect_rays <= 65536, "indirect_rays must lie in [1, 65536]");
    require(s.threads >= 0 && s.threads <= 1024, "threads must lie in [0, 1024]");
    require(s.tile_size >= 1 && s.tile_size <= 4096, "tile_size must lie in [1, 4096]");
    require(s.prune.hierarchy.octree_max_depth >= 0 && s.prune.hierarchy.octree_max_depth <= 30,
            "octree_max_depth must lie in [0, 30]");
    require(s.prune.hierarchy.octree_min_primitives >= 1, "octree_min_primitives must be at least 1");
    const OutlineSettings& o = s.outline;
    require(std::isfinite(o.width) && o.width >= 0.0f, "outline_width must be finite and non-negative");
    require(outline_width_pixels(o, s.height) <= 512.0f, "outline_width must give at most 512 pixels");
    const int x1 = s.region_x1 < 0 ? s.width : s.region_x1;
    const int y1 = s.region_y1 < 0 ? s.height : s.region_y1;
    require(s.region_x0 >= 0 && s.region_y0 >= 0 && s.region_x0 < x1 && s.region_y0 < y1 && x1 <= s.width &&
                y1 <= s.height,
            "region must be a non-empty rectangle inside the image (x0 < x1 <= width, y0 < y1 <= height)");
    require(all_finite(o.color), "outline_color must be finite");
    require(std::isfinite(o.depth_threshold) && o.depth_threshold >= 0.0f,
            "outline_depth_threshold must be finite and non-negative");
    require(std::isfinite(o.normal_angle) && o.normal_angle >= 0.0f, "outline_angle must be finite and non-negative");
    require(s.antialias >= 0 && s.antialias <= 64, "antialias must lie in [0, 64]");
    require(o.reference_height >= 0 && o.reference_height <= 65536, "outline_reference_height must lie in [0, 65536]");
    require(std::isfinite(o.falloff_start) && std::isfinite(o.falloff_end) && o.falloff_start >= 0.0f &&
                o.falloff_end >= 0.0f,
            "outline_falloff_start and outline_falloff_end must be finite and non-negative");
    require(std::isfinite(o.falloff_min) && o.falloff_min >= 0.0f && o.falloff_min <= 1.0f,
            "outline_falloff_min must lie in [0, 1]");
}

namespace {

// One render call, stage by stage (DESIGN.md, "Data flow of one frame"): visibility, prune pass, shading,
// outlines. The image is the settings' region of the full frame (Blender's border render); pixel
// coordinates are within the region, and (x + x0, y + y0) in the full frame.
class FrameRenderer {
public:
    FrameRenderer(Scene& scene, const RenderSettings& settings, const PollFn& poll,
                  const TileProgress& tile_progress)
        : scene_(scene), settings_(settings), poll_(poll), tile_progress_(tile_progress),
          region_(traced_region(scene, settings)), x0_(region_.x0), y0_(region_.y0), width_(region_.x1 - region_.x0), height_(region_.y1 - region_.y0),
          pixels_(static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_)),
          pruning_(settings.prune.mode != PruningMode::Off && !settings.lighting_pass && !settings.per_light_bands),
          pool_(settings.threads) {}

    RenderResult run() {
        const auto start = Clock::now();
        require_memory(frame_bytes(pixels_) + scene_.memory_bytes());
        RenderStats& stats = result_.stats;
        // The cone-narrowing split shapes the traversal BVH too, so it applies with pruning off as well:
        // "off" and "exact" with the same settings trace the same hierarchy.
        stats.time_build = scene_.prepare(settings_.prune.cone_split ? 1.0f : 0.0f).seconds;
        stats.threads = pool_.size();
        stats.pruning_suspended = settings_.prune.mode != PruningMode::Off && !pruning_;
        frame_ = make_camera_frame(scene_.camera(), settings_.width, settings_.height);
        tiles_ = make_tiles(width_, height_, settings_.tile_size);
        g_ = GBuffer(width_, height_);
        build_hulls();

        trace_visibility();
        // The indirect cache is read by shading (and its bounds by the prune pass) for the rest of the render.
        std::unique_lock<std::mutex> indirect_lock;
        if (settings_.bounces > 0 && settings_.indirect == IndirectEstimator::Cache) {
            indirect_lock = std::unique_lock(scene_.indirect_mutex());
            prepare_indirect_cache();
        }
        prepare_lighting();
        // The prune pass holds the scene's pruning state for the rest of the render.
        std::unique_lock<std::mutex> prune_lock;
        if (pruning_) {
            prune_lock = std::unique_lock(scene_.prune_mutex());
            cache_ = &scene_.prune_cache();
            run_prune_pass();
        }
        shade();
        antialias_edges();
        draw_outlines();

        result_.depth = std::move(g_.depth);
        crop_to_region();
        stats.triangles = scene_.triangle_count();
        stats.triangles_instanced = scene_.instanced_triangle_count();
        stats.triangles_degenerate = scene_.degenerate_triangle_count();
        stats.bvh_nodes = scene_.bvh_node_count();
        stats.memory_hierarchy_bytes = cache_ ? cache_->memory_bytes() : 0;
        stats.memory_bytes = scene_.memory_bytes() + frame_bytes(pixels_) + stats.memory_hierarchy_bytes +
                             stats.indirect_memory_bytes;
        stats.time_total = seconds_since(start);
        if (poll_) poll_(1.0);  // the work is done: a late cancel keeps the finished image
        return std::move(result_);
    }

private:
    // This frame's hull shells, when some material asks for one.
    void build_hulls() {
        if (!settings_.hull) return;
        if (std::none_of(scene_.materials().begin(), scene_.materials().end(), [](const Material& m) { return m.hull; }))
            return;
        const auto start = Clock::now();
        auto layer = std::make_unique<HullLayer>(scene_, frame_, settings_.outline, settings_.height);
        result_.stats.time_hull = seconds_since(start);
        result_.stats.hull_triangles = layer->triangle_count();
        if (layer->empty()) return;
        hulls_ = std::move(layer);
        hull_.assign(pixels_, kInvalidIndex);
    }

    // One primary ray through each pixel centre, except in tiles no ray of which can meet an instance (or a
    // hull). Each 8 x 8 block of a tile gets its rays, hits and surface points together: with
    // settings.packets its rays are traced as one packet (packet.hpp), else one at a time, with the same
    // hits either way. A hull met before the surface marks the pixel with the hull's material.
    void trace_visibility() {
        const auto start = Clock::now();
        std::atomic<std::uint64_t> culled_tiles{0}, culled_pixels{0}, fallback{0}, raster_ns{0};
        std::unique_ptr<raster::VisibilityRaster> raster;
        const raster::PixelRect region{x0_, y0_, x0_ + width_, y0_ + height_};
        if (settings_.visibility == Visibility::Raster && raster::VisibilityRaster::supports(frame_, region))
            raster = std::make_unique<raster::VisibilityRaster>(scene_, frame_, region, settings_.tile_size, pool_);
        pool_.parallel_for(
            tiles_.size(),
            [&](std::size_t i) {
                const Tile& tile = tiles_[i];
                auto may_hit = [&](const Bvh& top) {
                    return rect_may_hit(top, frame_, static_cast<float>(tile.x0 + x0_) - 0.5f,
                                        static_cast<float>(tile.y0 + y0_) - 0.5f, static_cast<float>(tile.x1 + x0_) + 0.5f,
                                        static_cast<float>(tile.y1 + y0_) + 0.5f);
                };
                if (!may_hit(scene_.top_level()) && !(hulls_ && may_hit(hulls_->top_level()))) {
                    culled_tiles.fetch_add(1, std::memory_order_relaxed);
                    culled_pixels.fetch_add(static_cast<std::uint64_t>(tile.x1 - tile.x0) * (tile.y1 - tile.y0),
                                            std::memory_order_relaxed);
                    for (int y = tile.y0; y < tile.y1; ++y)
                        for (int x = tile.x0; x < tile.x1; ++x) g_.set_background(static_cast<std::size_t>(y) * width_ + x);
                    return;
                }
                Ray rays[kMaxPacketRays];
                Hit hits[kMaxPacketRays];
                SurfacePoint surfaces[kMaxPacketRays];
                raster::TileSamples samples;
                if (raster) {
                    const auto raster_start = Clock::now();
                    raster->rasterize_tile({tile.x0 + x0_, tile.y0 + y0_, tile.x1 + x0_, tile.y1 + y0_}, samples);
                    raster_ns += static_cast<std::uint64_t>(1e9 * seconds_since(raster_start));
                }
                for_each_block(tile, [&](int bx, int by, int w, int h) {
                    const auto n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
                    primary_rays(frame_, bx + x0_, by + y0_, w, h, rays);
                    if (raster) {
                        fallback += raster->resolve(samples, bx + x0_, by + y0_, w, h, rays, hits);
                    } else if (settings_.packets) {
                        closest_hits(scene_, std::span<const Ray>(rays, n), std::span<Hit>(hits, n));
                    } else {
                        for (std::size_t k = 0; k < n; ++k) scene_.closest_hit(rays[k], hits[k]);
                    }
                    scene_.surfaces_at(std::span<const Ray>(rays, n), std::span<const Hit>(hits, n),
                                       std::span<SurfacePoint>(surfaces, n));
                    for (int dy = 0; dy < h; ++dy)
                        for (int dx = 0; dx < w; ++dx) {
                            const std::size_t k = static_cast<std::size_t>(dy) * w + dx;
                            store_primary_hit(bx + dx, by + dy, rays[k], hits[k], surfaces[k]);
                        }
                });
            },
            stage_poll(poll_, 0.0, 0.15));
        RenderStats& stats = result_.stats;
        stats.time_visibility = seconds_since(start);
        stats.tiles_total = tiles_.size();
        stats.tiles_culled = culled_tiles;
        stats.pixels_culled = culled_pixels;
        stats.rays_primary = pixels_ - culled_pixels;
        if (raster) {
            stats.time_raster = raster->setup_seconds() + 1e-9 * static_cast<double>(raster_ns) / pool_.size();
            stats.raster_triangles = raster->triangles();
            stats.pixels_raster_fallback = fallback;
        }
    }

    // The G-buffer entry (and hull) of pixel (x, y) of the traced region from its primary ray, that ray's
    // closest hit and, where it hit, the surface there.
    void store_primary_hit(int x, int y, const Ray& ray, const Hit& hit, const SurfacePoint& surface) {
        const std::size_t p = static_cast<std::size_t>(y) * width_ + x;
        if (hulls_) hull_[p] = hulls_->hull_before(ray, hit);
        if (!hit.found()) {
            g_.set_background(p);
            return;
        }
        g_.instance[p] = hit.instance;
        g_.triangle[p] = hit.triangle;
        g_.surface[p] = surface;
        g_.back_facing[p] = surface.back_facing ? 1 : 0;
        g_.depth[p] = view_depth(frame_, surface.position);
        g_.material[p] = surface.material;
    }

    // The scene's irradiance cache, built for this content or kept from an earlier render.
    void prepare_indirect_cache() {
        IrradianceCache& cache = scene_.indirect_cache();
        const IrradianceCacheOptions options{settings_.shadows, settings_.indirect_resolution, settings_.indirect_rays};
        const IrradianceCacheStats& cs = cache.prepare(scene_, options, pool_, stage_poll(poll_, 0.15, 0.2));
        RenderStats& stats = result_.stats;
        stats.time_indirect = cs.seconds;
        stats.indirect_reused = cs.reused;
        stats.indirect_grids = cs.grids;
        stats.indirect_probes = cs.probes;
        stats.indirect_probes_invalid = cs.probes_invalid;
        stats.indirect_rays = cs.reused ? 0 : cs.rays;
        stats.indirect_memory_bytes = cs.memory_bytes;
        if (!cache.empty()) lighting_.cache = &cache;
    }

    // What shading needs once per frame: the lighting context, τ and the band rule of every material.
    void prepare_lighting() {
        lighting_.scene = &scene_;
        lighting_.options = ShadingOptions{settings_.shadows,  settings_.bounces, settings_.bounce_samples,
                                           settings_.indirect, settings_.seed,    settings_.per_light_bands};
        lighting_.ambient = ambient_lighting(scene_.world());
        tint_ = light_tint(scene_);
        lighting_.sample_bound = pruning_ && traces_bounces(lighting_.options) ? bounce_sample_bound(scene_) : kInfinity;
        tau_ = settings_.tau_auto ? weber_tau(scene_, g_, lighting_.ambient) : settings_.tau;
        result_.stats.tau = tau_;
        for (const Material& m : scene_.materials())
            rules_.push_back(band_rule(m, settings_.quantizer, settings_.bands, tau_));
        default_rule_ = band_rule(default_material(), settings_.quantizer, settings_.bands, tau_);
    }

    void run_prune_pass() {
        const auto start = Clock::now();
        RenderStats& stats = result_.stats;
        stats.time_hierarchy = cache_->prepare_hierarchies(scene_, settings_.prune);
        PruneInputs inputs;
        inputs.lighting = &lighting_;
        inputs.rules = &rules_;
        inputs.default_rule = &default_rule_;
        inputs.indirect_hi = indirect_upper_bound(lighting_);
        inputs.tau = tau_;
        inputs.prove_visibility = settings_.prove_visibility;
        inputs.signature = prune_signature(scene_, settings_, tau_);
        const PruneStats ps = cache_->run(scene_, settings_.prune, inputs, g_.instance, g_.triangle, g_.back_facing,
                                          &pool_, stage_poll(poll_, 0.2, 0.2));
        stats.time_prune = seconds_since(start);
        stats.nodes_total = ps.nodes_total;
        stats.nodes_visited = ps.nodes_visited;
        stats.nodes_pruned = ps.nodes_pruned;
        stats.nodes_evaluated = ps.nodes_evaluated;
        stats.nodes_reused = ps.nodes_reused;
        stats.nodes_proven_lit = ps.nodes_proven_lit;
        stats.nodes_proven_shadowed = ps.nodes_proven_shadowed;
        stats.shaft_tests = ps.shaft_tests;
        stats.time_shaft = ps.shaft_seconds;
        origin_max_ = primary_origin_magnitude();
        result_.prune.resize(pixels_);  // shading writes every pixel
    }

    // The highlight band at a point that the primary ray `ray` found; terms_known as for highlight_at.
    Highlight highlight_of(const SurfacePoint& s, const Material& material, const Ray& ray, bool terms_known,
                           ShadingScratch& scratch, ShadingCounters& counters) const {
        const vec3 to_eye = unit_vector(-ray.direction, s.shading_normal);
        return highlight_at(lighting_, material, s, to_eye, terms_known, scratch, counters);
    }

    // The colour one primary ray through full-frame position (fx, fy) of pixel (px, py) sees: a hull, the
    // background or a surface shaded by the branch and bound (exact in every mode; no node look-up, as the
    // prune pass resolved only the leaves the pixel centres see).
    vec4 sample_color(float fx, float fy, std::uint32_t px, std::uint32_t py, ShadingScratch& scratch,
                      ShadingCounters& counters) const {
        const Ray ray = primary_ray(frame_, fx, fy);
        scratch.proven.clear();  // a sample's own hit: the proofs of the pixel's hit do not cover it
        Hit hit;
        const bool found = scene_.closest_hit(ray, hit);
        if (hulls_) {
            const std::uint32_t h = hulls_->hull_before(ray, hit);
            if (h != kInvalidIndex) return vec4(scene_.material(h).hull_color, 1.0f);
        }
        if (!found) return background_;
        if (scene_.instances()[hit.instance].options.holdout) return vec4(0.0f);
        const SurfacePoint s = scene_.surface_at(ray, hit);
        const Material& material = scene_.material(s.material);
        const BandRule& rule = rule_of(s);
        const PointShading shading = shade_point(lighting_, s, rule, px, py, pruning_, scratch, counters);
        const Highlight highlight =
            material.has_highlights() ? highlight_of(s, material, ray, true, scratch, counters) : Highlight::None;
        return vec4(surface_color(s, material, shading.value, highlight), 1.0f);
    }

    // The colour of a shaded point: the band colour (times the texture), a highlight band's colour over it,
    // plus emission.
    // Light and world colour tint it (tint.hpp): a function of the point alone, the same pruned or not.
    vec3 surface_color(const SurfacePoint& s, const Material& material, float value, Highlight highlight) const {
        vec4 texel = material.texture ? sample_texture(*material.texture, s.uv) : vec4(1.0f);
        if (s.colored) texel *= vec4(s.color, 1.0f);
        const vec3 lit = value > 0.0f ? lit_tint(tint_, scene_, s) : vec3(1.0f);
        vec3 color = band_color(material, value, texel, tint_.world, lit);
        if (highlight == Highlight::Specular) color = material.specular_color;
        if (highlight == Highlight::Rim) color = material.rim_color;
        return color + material.emission_color * material.emission_strength;
    }

    // Whether pixel p's visible surface belongs to a holdout instance.
    bool holdout_at(std::size_t p) const {
        return g_.instance[p] != kInvalidIndex && scene_.instances()[g_.instance[p]].options.holdout;
    }

    const BandRule& rule_of(const SurfacePoint& s) const {
        return s.material < rules_.size() ? rules_[s.material] : default_rule_;
    }

    // The prune pass's decision for the leaf that pixel p sees (none without pruning).
    const LeafDecision* decision_at(std::size_t p) const {
        return cache_ ? &cache_->decision(g_.instance[p], g_.triangle[p], g_.back_facing[p] != 0) : nullptr;
    }

    // Pixel p's pruned decision, or null where it shades: no pruned node, or one decided by visibility
    // proofs that do not cover a hit this far from the primary ray's precision (surface_slack_holds).
    const LeafDecision* pruned_decision(std::size_t p, bool& slack_failed) const {
        slack_failed = false;
        const LeafDecision* d = decision_at(p);
        if (!d || !d->pruned) return nullptr;
        if (d->proven && !surface_slack_holds(g_.surface[p].position, origin_max_)) {
            slack_failed = true;
            return nullptr;
        }
        return d;
    }

    // Fills scratch.proven with what the prune pass's visibility proofs know of each light at pixel p's
    // triangle (where they cover its hit), or empties it. Returns whether some light is known.
    bool set_proven(std::size_t p, ShadingScratch& scratch) const {
        scratch.proven.clear();
        if (!cache_ || !surface_slack_holds(g_.surface[p].position, origin_max_)) return false;
        const std::size_t n = scene_.lights().size();
        scratch.proven.resize(n);
        bool any = false;
        for (std::size_t i = 0; i < n; ++i) {
            scratch.proven[i] = cache_->proven_visibility(static_cast<std::uint32_t>(i), g_.instance[p], g_.triangle[p]);
            any = any || scratch.proven[i] != -1;
        }
        return any;
    }

    // The largest max-norm of a primary ray origin over the traced region: origins are affine in the pixel
    // position for every camera, so a convex norm peaks at a corner.
    float primary_origin_magnitude() const {
        float m = 0.0f;
        for (const float x : {static_cast<float>(x0_), static_cast<float>(x0_ + width_)})
            for (const float y : {static_cast<float>(y0_), static_cast<float>(y0_ + height_)}) {
                const vec3 o = primary_ray(frame_, x, y).origin;
                m = std::max({m, std::abs(o.x), std::abs(o.y), std::abs(o.z)});
            }
        return m * (1.0f + 1e-5f);
    }

    // The shadow rays that shade_point casts first in the pixels of the w x h block at (bx, by) of the
    // region, traced together as one packet (any_hits gives each exactly any_hit's answer); known[k] gets
    // block pixel k's answer, or none where its shading casts no shadow ray or the pixel is not shaded.
    void first_shadow_rays(int bx, int by, int w, int h, ShadingScratch& scratch, KnownVisibility* known) const {
        Ray rays[kMaxPacketRays];
        int slot[kMaxPacketRays];
        std::size_t n = 0;
        for (int k = 0; k < w * h; ++k) {
            known[k] = KnownVisibility{};
            const std::size_t p = static_cast<std::size_t>(by + k / w) * width_ + static_cast<std::size_t>(bx + k % w);
            if (g_.instance[p] == kInvalidIndex) continue;
            bool unused;
            if (pruned_decision(p, unused)) continue;
            set_proven(p, scratch);
            const SurfacePoint& s = g_.surface[p];
            const std::uint32_t light = first_shadow_light(lighting_, s, rule_of(s), pruning_, scratch, known[k].indirect);
            if (light == kInvalidIndex) continue;
            known[k].light = light;
            rays[n] = shadow_ray(s, scratch.terms[light]);
            slot[n++] = k;
        }
        if (n == 0) return;
        std::uint8_t occluded[kMaxPacketRays];
        any_hits(scene_, std::span<const Ray>(rays, n), std::span<std::uint8_t>(occluded, n));
        for (std::size_t i = 0; i < n; ++i) known[slot[i]].visible = occluded[i] == 0;
    }

    // Lighting, band and colour of every pixel: a table look-up in pruned nodes, the branch and bound (or,
    // with pruning off, the full evaluation) elsewhere.
    void shade() {
        const auto start = Clock::now();
        result_.width = width_;
        result_.height = height_;
        // Sized, not filled: every pixel is written below, by the thread that shades its tile.
        result_.image.resize(pixels_);
        result_.band.resize(pixels_);
        result_.object.resize(pixels_);
        result_.normal.resize(pixels_);
        if (settings_.lighting_pass) result_.lighting.resize(pixels_);
        if (settings_.antialias > 0) highlight_.assign(pixels_, 0);
        const World& world = scene_.world();
        background_ = world.transparent ? vec4(0.0f) : vec4(world.color * world.strength, 1.0f);
        const bool paper_verify = settings_.prune.mode == PruningMode::Paper && settings_.prune.paper_verify;
        const OutlineSettings& outline = settings_.outline;
        if (pruning_ && outline.enabled) smooth_region_.assign(pixels_, 0);
        struct Counts {
            std::atomic<std::uint64_t> shadow{0}, bounce{0}, shadow_skipped{0}, bounce_skipped{0}, shaded{0},
                invocations{0}, differing{0}, slack{0}, proven{0};
            std::atomic<std::uint64_t> per_path[4] = {0, 0, 0, 0};
        } counts;
        // With packets, the first shadow ray of each pixel of an 8 x 8 block is traced with its neighbours'.
        const bool shadow_packets = settings_.packets && settings_.shadows && !scene_.lights().empty();
        // Finished tiles go out as shading runs (on cancel too: the collector's destructor hands them over).
        TileCollector finished_tiles(tile_progress_, result_.image.data(), width_, height_, settings_.tile_size,
                                     settings_.region_x0 - x0_, settings_.region_y0 - y0_, requested_width(),
                                     requested_height());
        pool_.parallel_for(
            tiles_.size(),
            [&](std::size_t i) {
                const Tile& tile = tiles_[i];
                ShadingCounters counters;
                ShadingScratch scratch;
                std::uint64_t shaded = 0, invocations = 0, differing = 0, slack_pixels = 0, proven_pixels = 0;
                std::uint64_t per_path[4] = {0, 0, 0, 0};
                auto shade_pixel = [&](int x, int y, const KnownVisibility& known) {
                    const std::size_t p = static_cast<std::size_t>(y) * width_ + x;
                    if (g_.instance[p] == kInvalidIndex) {
                        result_.image[p] = background_;
                        result_.band[p] = -1;
                        result_.object[p] = -1;
                        result_.normal[p] = vec3(0.0f);
                        if (!result_.lighting.empty()) result_.lighting[p] = 0.0f;
                        if (pruning_) result_.prune[p] = -1;
                        return;
                    }
                    const SurfacePoint& s = g_.surface[p];
                    if (holdout_at(p)) {  // a hole in the image; the object and normal passes keep it
                        result_.image[p] = vec4(0.0f);
                        result_.band[p] = -1;
                        result_.object[p] = s.object_id;
                        result_.normal[p] = s.shading_normal;
                        if (!result_.lighting.empty()) result_.lighting[p] = 0.0f;
                        if (pruning_) result_.prune[p] = -1;
                        return;
                    }
                    ++shaded;
                    const Material& material = scene_.material(s.material);
                    const BandRule& rule = rule_of(s);
                    // Full-frame coordinates: a region gets the same samples as a full render.
                    const auto px = static_cast<std::uint32_t>(x + x0_);
                    const auto py = static_cast<std::uint32_t>(y + y0_);
                    PointShading shading;
                    bool proof_code = false;  // shaded without rays because proofs answered its shadow tests
                    bool slack_failed;
                    const LeafDecision* decision = pruned_decision(p, slack_failed);
                    const bool pruned = decision != nullptr;
                    slack_pixels += slack_failed ? 1 : 0;
                    set_proven(p, scratch);
                    if (pruned) {
                        shading.band = band_of(rule, decision->lighting_lo);
                        shading.value = band_value(rule, shading.band);  // the node lies off soft ramps
                        shading.path = ShadingPath::Pruned;
                        // Two normals in a cone of half-angle θ are at most 2θ apart.
                        if (!smooth_region_.empty() && decision->one_material &&
                            (!outline.normal || 2.0f * decision->cone_angle + 1e-3f < outline.normal_angle))
                            smooth_region_[p] = ((std::uint64_t{g_.instance[p]} << 33) ^
                                                 (std::uint64_t{decision->node} << 1) ^ g_.back_facing[p]) + 1;
                        if (paper_verify) {
                            ShadingCounters unused;
                            if (shade_point(lighting_, s, rule, px, py, true, scratch, unused).band != shading.band)
                                ++differing;
                        }
                    } else {
                        shading = shade_point(lighting_, s, rule, px, py, pruning_, scratch, counters, known);
                        ++invocations;
                        if (scratch.proofs_applied > 0) {
                            ++proven_pixels;
                            if (shading.path == ShadingPath::NoRays) proof_code = true;
                        }
                    }
                    ++per_path[static_cast<int>(shading.path)];
                    const Highlight highlight =
                        material.has_highlights()
                            ? highlight_of(s, material,
                                           primary_ray(frame_, static_cast<float>(px) + 0.5f, static_cast<float>(py) + 0.5f),
                                           !pruned, scratch, counters)
                            : Highlight::None;
                    if (!highlight_.empty()) highlight_[p] = static_cast<std::uint8_t>(highlight);
                    const vec3 color = surface_color(s, material, shading.value, highlight);
                    result_.image[p] = vec4(color, 1.0f);
                    result_.band[p] = shading.band;
                    result_.object[p] = s.object_id;
                    result_.normal[p] = s.shading_normal;
                    if (!result_.lighting.empty()) result_.lighting[p] = shading.lighting;
                    if (pruning_) result_.prune[p] = proof_code ? kPruneProvenNoRays : static_cast<std::int32_t>(shading.path);
                };
                KnownVisibility known[kMaxPacketRays];
                for_each_block(tile, [&](int bx, int by, int w, int h) {
                    if (shadow_packets) first_shadow_rays(bx, by, w, h, scratch, known);
                    for (int dy = 0; dy < h; ++dy)
                        for (int dx = 0; dx < w; ++dx) shade_pixel(bx + dx, by + dy, known[dy * w + dx]);
                });
                counts.shadow += counters.shadow_rays;
                counts.bounce += counters.bounce_rays;
                counts.shadow_skipped += counters.shadow_rays_skipped;
                counts.bounce_skipped += counters.bounce_samples_skipped;
                counts.shaded += shaded;
                counts.invocations += invocations;
                counts.differing += differing;
                counts.slack += slack_pixels;
                counts.proven += proven_pixels;
                for (int k = 0; k < 4; ++k) counts.per_path[k] += per_path[k];
                cover_with_hulls(tile);
                finished_tiles.finished(tile.x0, tile.y0, tile.x1, tile.y1);
            },
            finished_tiles.poll(stage_poll(poll_, 0.2, 0.9)));
        finished_tiles.deliver_all();
        RenderStats& stats = result_.stats;
        stats.time_shading = seconds_since(start);
        stats.rays_shadow = counts.shadow;
        stats.rays_bounce = counts.bounce;
        stats.shadow_rays_skipped = counts.shadow_skipped;
        stats.bounce_samples_skipped = counts.bounce_skipped;
        stats.shading_invocations = counts.invocations;
        stats.pixels_shaded = counts.shaded;
        stats.pixels_pruned = counts.per_path[0];
        stats.pixels_no_rays = counts.per_path[1];
        stats.pixels_shadow_rays = counts.per_path[2];
        stats.pixels_bounce_rays = counts.per_path[3];
        stats.pixels_proof_slack = counts.slack;
        stats.pixels_proven_visibility = counts.proven;
        if (paper_verify) stats.paper_pixels_differing = static_cast<std::int64_t>(counts.differing.load());
    }

    // The requested region's size (the result's, after crop_to_region).
    int requested_width() const {
        return (settings_.region_x1 < 0 ? settings_.width : settings_.region_x1) - settings_.region_x0;
    }
    int requested_height() const {
        return (settings_.region_y1 < 0 ? settings_.height : settings_.region_y1) - settings_.region_y0;
    }

    // Hulls cover what lies behind them (per tile, so that a finished tile shows them).
    void cover_with_hulls(const Tile& tile) {
        if (hull_.empty()) return;
        for (int y = tile.y0; y < tile.y1; ++y)
            for (int x = tile.x0; x < tile.x1; ++x) {
                const std::size_t p = static_cast<std::size_t>(y) * width_ + x;
                if (hull_[p] != kInvalidIndex) result_.image[p] = vec4(scene_.material(hull_[p]).hull_color, 1.0f);
            }
    }

    // Anti-aliasing where it shows: a pixel whose band, object, material, hull or highlight band differs
    // from a 4-neighbour's gets `antialias` more samples (an R2 low-discrepancy pattern in the pixel), each
    // traced and shaded as sample_color does, and the mean of them and its centre sample. Those images are
    // bit-identical with pruning on or off, so are the pixels chosen and their samples.
    void antialias_edges() {
        const int extra = settings_.antialias;
        if (extra <= 0) return;
        const auto start = Clock::now();
        auto differs = [&](std::size_t p, std::size_t q) {
            return result_.band[p] != result_.band[q] || result_.object[p] != result_.object[q] ||
                   g_.material[p] != g_.material[q] || highlight_[p] != highlight_[q] ||
                   (!hull_.empty() && hull_[p] != hull_[q]);
        };
        std::atomic<std::uint64_t> edge_pixels{0}, shadow_rays{0}, bounce_rays{0};
        pool_.parallel_for(
            tiles_.size(),
            [&](std::size_t i) {
                const Tile& tile = tiles_[i];
                ShadingCounters counters;
                ShadingScratch scratch;
                std::uint64_t edges = 0;
                for (int y = tile.y0; y < tile.y1; ++y)
                    for (int x = tile.x0; x < tile.x1; ++x) {
                        const std::size_t p = static_cast<std::size_t>(y) * width_ + x;
                        const bool edge = (x > 0 && differs(p, p - 1)) || (x + 1 < width_ && differs(p, p + 1)) ||
                                          (y > 0 && differs(p, p - width_)) || (y + 1 < height_ && differs(p, p + width_));
                        if (!edge) continue;
                        ++edges;
                        const auto px = static_cast<std::uint32_t>(x + x0_);
                        const auto py = static_cast<std::uint32_t>(y + y0_);
                        vec4 sum = result_.image[p];
                        for (int k = 1; k <= extra; ++k) {
                            const float u = std::fmod(0.5f + 0.7548776662f * static_cast<float>(k), 1.0f);
                            const float v = std::fmod(0.5f + 0.5698402909f * static_cast<float>(k), 1.0f);
                            sum += sample_color(static_cast<float>(px) + u, static_cast<float>(py) + v, px, py, scratch,
                                                counters);
                        }
                        result_.image[p] = sum / static_cast<float>(extra + 1);  // only p reads its colour
                    }
                edge_pixels += edges;
                shadow_rays += counters.shadow_rays;
                bounce_rays += counters.bounce_rays;
            },
            stage_poll(poll_, 0.9, 0.95));
        RenderStats& stats = result_.stats;
        stats.pixels_antialiased = edge_pixels;
        stats.rays_antialias = edge_pixels * static_cast<std::uint64_t>(extra);
        stats.rays_shadow += shadow_rays;
        stats.rays_bounce += bounce_rays;
        stats.time_antialias = seconds_since(start);
    }

    // The line style of a material on an object: the material's own width and colour first, then the
    // object's, then the settings'; drawn where both material and object draw lines. Widths are capped at
    // 512 pixels, as the settings' width is.
    static LineStyle line_style(const OutlineSettings& o, int height, const Material& m, const ObjectOptions& obj) {
        const float width = m.outline_width > 0.0f ? m.outline_width : obj.outline_width > 0.0f ? obj.outline_width : o.width;
        const vec3 color = m.has_outline_color ? m.outline_color : obj.has_outline_color ? obj.outline_color : o.color;
        return LineStyle{m.outline && obj.outline, std::min(line_width_pixels(o, width, height), 512.0f), color};
    }

    static bool has_line_options(const ObjectOptions& o) {
        return !o.outline || o.outline_width > 0.0f || o.has_outline_color;
    }

    // Fills styles_ (a block of one style per material plus the default material's, then one such block per
    // object with line options of its own) and returns each pixel's style index; empty when no object has
    // options, so that the material ids index the first block.
    std::vector<std::uint32_t> line_styles() {
        const OutlineSettings& o = settings_.outline;
        const auto& instances = scene_.instances();
        const std::size_t block = scene_.materials().size() + 1;
        styles_.clear();
        auto add_block = [&](const ObjectOptions& obj) {
            for (std::size_t m = 0; m < block; ++m)
                styles_.push_back(line_style(o, settings_.height, scene_.material(static_cast<std::uint32_t>(m)), obj));
        };
        add_block(ObjectOptions{});
        std::vector<std::uint32_t> base(instances.size(), 0);
        for (std::size_t i = 0; i < instances.size(); ++i)
            if (has_line_options(instances[i].options)) {
                base[i] = static_cast<std::uint32_t>(styles_.size());
                add_block(instances[i].options);
            }
        if (styles_.size() == block) return {};
        std::vector<std::uint32_t> style(pixels_, kInvalidIndex);
        for (std::size_t p = 0; p < pixels_; ++p)
            if (g_.instance[p] != kInvalidIndex)
                style[p] = base[g_.instance[p]] + std::min<std::uint32_t>(g_.material[p], static_cast<std::uint32_t>(block - 1));
        return style;
    }

    // Edges from the G-buffer, widened to the line width and drawn over the shaded image.
    void draw_outlines() {
        const auto start = Clock::now();
        result_.outline.assign(pixels_, 0.0f);
        const OutlineSettings& outline = settings_.outline;
        const float line_width = outline_width_pixels(outline, settings_.height);
        std::atomic<std::uint64_t> reduced{0};  // edge tests that smooth regions cut to the depth test
        if (outline.enabled && line_width > 0.0f) {
            const std::vector<std::uint32_t> style = line_styles();
            std::vector<std::uint8_t> marks(pixels_, 0);
            std::vector<std::uint32_t> line_style(pixels_, kInvalidIndex);
            const EdgeInputs inputs{width_,  height_, g_.depth, result_.normal, result_.object, g_.material,
                                    styles_, style,   smooth_region_};
            const int rows_per_job = 16;
            const auto jobs = static_cast<std::size_t>((height_ + rows_per_job - 1) / rows_per_job);
            auto rows = [&](std::size_t j) {
                const int begin = static_cast<int>(j) * rows_per_job;
                return std::pair{begin, std::min(height_, begin + rows_per_job)};
            };
            pool_.parallel_for(
                jobs,
                [&](std::size_t j) {
                    const auto [begin, end] = rows(j);
                    reduced += mark_edges(inputs, outline, begin, end, marks);
                },
                stage_poll(poll_, 0.95, 0.975));
            pool_.parallel_for(
                jobs,
                [&](std::size_t j) {
                    const auto [begin, end] = rows(j);
                    widen_edges(marks, inputs, outline, line_width, begin, end, result_.outline, line_style,
                                settings_.antialias > 0);
                    for (auto p = static_cast<std::size_t>(begin) * width_; p < static_cast<std::size_t>(end) * width_; ++p) {
                        if (holdout_at(p)) result_.outline[p] = 0.0f;  // no lines on a holdout
                        const float c = result_.outline[p];
                        if (c == 0.0f) continue;
                        const vec4 color(style_of(inputs, line_style[p])->color, 1.0f);
                        result_.image[p] = c >= 1.0f ? color : result_.image[p] + (color - result_.image[p]) * c;
                    }
                },
                stage_poll(poll_, 0.975, 1.0));
        }
        for (std::size_t p = 0; p < hull_.size(); ++p)  // hull pixels are outline pixels too
            if (hull_[p] != kInvalidIndex) result_.outline[p] = 1.0f;
        result_.stats.time_outline = seconds_since(start);
        result_.stats.outline_tests_reduced = reduced;
    }

    // The requested region, grown by the reach of the outlines (the widened line radius, one more with soft
    // edges, plus the one-pixel neighbourhood of an edge test) and of anti-aliasing (one pixel), so that
    // lines and anti-aliased pixels at the region's border are the full frame's.
    static Tile traced_region(const Scene& scene, const RenderSettings& s) {
        Tile r{s.region_x0, s.region_y0, s.region_x1 < 0 ? s.width : s.region_x1, s.region_y1 < 0 ? s.height : s.region_y1};
        if (!s.outline.enabled && s.antialias == 0) return r;
        int reach = 1;
        if (s.outline.enabled) {
            float widest = outline_width_pixels(s.outline, s.height);
            auto widen = [&](float width) {
                if (width > 0.0f) widest = std::max(widest, std::min(512.0f, line_width_pixels(s.outline, width, s.height)));
            };
            for (const Material& m : scene.materials()) widen(m.outline_width);
            for (const Instance& inst : scene.instances()) widen(inst.options.outline_width);
            const float radius = std::max(0.0f, 0.5f * (widest - 1.0f));
            reach = static_cast<int>(std::ceil(radius)) + 1 + (s.antialias > 0 ? 1 : 0);
        }
        return Tile{std::max(0, r.x0 - reach), std::max(0, r.y0 - reach), std::min(s.width, r.x1 + reach),
                    std::min(s.height, r.y1 + reach)};
    }

    // Cuts the traced region down to the requested one.
    void crop_to_region() {
        const int rx0 = settings_.region_x0;
        const int ry0 = settings_.region_y0;
        const int w = (settings_.region_x1 < 0 ? settings_.width : settings_.region_x1) - rx0;
        const int h = (settings_.region_y1 < 0 ? settings_.height : settings_.region_y1) - ry0;
        if (w == width_ && h == height_) return;
        auto crop = [&](auto& v) {
            if (v.empty()) return;
            std::remove_reference_t<decltype(v)> out(static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
            for (int y = 0; y < h; ++y) {
                const auto src = v.begin() + static_cast<std::ptrdiff_t>(y + ry0 - y0_) * width_ + (rx0 - x0_);
                std::copy(src, src + w, out.begin() + static_cast<std::ptrdiff_t>(y) * w);
            }
            v = std::move(out);
        };
        crop(result_.image);
        crop(result_.depth);
        crop(result_.normal);
        crop(result_.band);
        crop(result_.outline);
        crop(result_.object);
        crop(result_.prune);
        crop(result_.lighting);
        result_.width = w;
        result_.height = h;
    }

    Scene& scene_;
    const RenderSettings& settings_;
    const PollFn& poll_;
    const TileProgress& tile_progress_;
    const Tile region_;
    const int x0_, y0_, width_, height_;
    const std::size_t pixels_;
    const bool pruning_;
    ThreadPool pool_;
    CameraFrame frame_;
    std::vector<Tile> tiles_;
    GBuffer g_;
    LightingContext lighting_;
    LightTint tint_;
    float tau_ = 0.05f;
    std::vector<BandRule> rules_;
    BandRule default_rule_;
    PruneCache* cache_ = nullptr;
    float origin_max_ = 0.0f;  // primary_origin_magnitude() (with pruning)
    std::vector<std::uint64_t> smooth_region_;  // per pixel: its pruned node's id where edges need only depth
    std::vector<LineStyle> styles_;             // line styles (line_styles())
    std::unique_ptr<HullLayer> hulls_;          // this frame's hull shells (null: none)
    std::vector<std::uint32_t> hull_;           // per pixel: the material whose hull covers it, or kInvalidIndex
    std::vector<std::uint8_t> highlight_;       // with antialias: per pixel, its Highlight
    vec4 background_{0.0f};
    RenderResult result_;
};

}  // namespace

RenderResult render(Scene& scene, const RenderSettings& settings, const PollFn& poll, const TileProgress& tiles) {
    validate(settings);
    return FrameRenderer(scene, settings, poll, tiles).run();
}

}  // namespace celbound
