#include "celbound/render.hpp"

#include "celbound/errors.hpp"
#include "celbound/gbuffer.hpp"
#include "celbound/shade.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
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

struct Tile {
    int x0, y0, x1, y1;
};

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
    put(s.quantizer);
    put(s.bands);
    put(tau);
    return sig;
}

// Image-space pruning: whether any primary ray of the pixel rectangle [x0, x1) × [y0, y1) (full-frame
// pixels) can meet an instance's world box. The rectangle's four side planes (through its corner rays,
// pushed out by half a pixel, more than any rounding) bound every pixel-centre ray; a box wholly outside
// one plane meets none of them. Walks the top-level BVH.
bool rect_may_hit(const Scene& scene, const CameraFrame& frame, float x0, float y0, float x1, float y1) {
    const Bvh& top = scene.top_level();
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
}

RenderResult render(Scene& scene, const RenderSettings& settings, const PollFn& poll) {
    validate(settings);
    const auto start = Clock::now();
    // The image is the settings' region of the full frame (Blender's border render); pixel coordinates
    // below are within the region, and (x + x0, y + y0) in the full frame.
    const int x0 = settings.region_x0;
    const int y0 = settings.region_y0;
    const int width = (settings.region_x1 < 0 ? settings.width : settings.region_x1) - x0;
    const int height = (settings.region_y1 < 0 ? settings.height : settings.region_y1) - y0;
    const std::size_t pixels = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
    require_memory(frame_bytes(pixels) + scene.memory_bytes());

    RenderResult result;
    RenderStats& stats = result.stats;
    const PruneSettings& prune = settings.prune;
    const bool pruning = prune.mode != PruningMode::Off;
    // The cone-narrowing split shapes the traversal BVH too, so it applies with pruning off as well:
    // "off" and "exact" with the same settings trace the same hierarchy.
    const BuildStats build = scene.prepare(prune.cone_split ? 1.0f : 0.0f);
    stats.time_build = build.seconds;

    ThreadPool pool(settings.threads);
    stats.threads = pool.size();
    const CameraFrame frame = make_camera_frame(scene.camera(), settings.width, settings.height);
    const std::vector<Tile> tiles = make_tiles(width, height, settings.tile_size);

    // Visibility: one primary ray through each pixel centre.
    auto stage_start = Clock::now();
    GBuffer g(width, height);
    std::atomic<std::uint64_t> culled_tiles{0}, culled_pixels{0};
    pool.parallel_for(
        tiles.size(),
        [&](std::size_t i) {
            const Tile& tile = tiles[i];
            if (!rect_may_hit(scene, frame, static_cast<float>(tile.x0 + x0) - 0.5f, static_cast<float>(tile.y0 + y0) - 0.5f,
                              static_cast<float>(tile.x1 + x0) + 0.5f, static_cast<float>(tile.y1 + y0) + 0.5f)) {
                culled_tiles.fetch_add(1, std::memory_order_relaxed);
                culled_pixels.fetch_add(static_cast<std::uint64_t>(tile.x1 - tile.x0) * (tile.y1 - tile.y0),
                                        std::memory_order_relaxed);
                return;  // the G-buffer already says "background" there
            }
            for (int y = tile.y0; y < tile.y1; ++y)
                for (int x = tile.x0; x < tile.x1; ++x) {
                    const std::size_t p = static_cast<std::size_t>(y) * width + x;
                    const Ray ray =
                        primary_ray(frame, static_cast<float>(x + x0) + 0.5f, static_cast<float>(y + y0) + 0.5f);
                    Hit hit;
                    if (!scene.closest_hit(ray, hit)) continue;
                    g.instance[p] = hit.instance;
                    g.leaf[p] = hit.leaf;
                    g.triangle[p] = hit.triangle;
                    g.surface[p] = scene.surface_at(ray, hit);
                    g.back_facing[p] = g.surface[p].back_facing ? 1 : 0;
                    g.depth[p] = view_depth(frame, g.surface[p].position);
                    g.material[p] = g.surface[p].material;
                }
        },
        stage_poll(poll, 0.0, 0.2));
    stats.time_visibility = seconds_since(stage_start);
    stats.tiles_total = tiles.size();
    stats.tiles_culled = culled_tiles;
    stats.pixels_culled = culled_pixels;
    stats.rays_primary = pixels - culled_pixels;

    // Shading: lighting, band, colour.
    result.width = width;
    result.height = height;
    result.image.assign(pixels, vec4(0.0f));
    result.band.assign(pixels, -1);
    result.object.assign(pixels, -1);
    result.normal.assign(pixels, vec3(0.0f));
    const World& world = scene.world();
    const vec4 background = world.transparent ? vec4(0.0f) : vec4(world.color * world.strength, 1.0f);
    LightingContext lighting;
    lighting.scene = &scene;
    lighting.options = ShadingOptions{settings.shadows, settings.bounces, settings.bounce_samples, settings.seed};
    lighting.ambient = ambient_lighting(world);
    lighting.sample_bound = pruning && settings.bounces > 0 && settings.bounce_samples > 0
                                ? bounce_sample_bound(scene)
                                : kInfinity;
    const float tau = settings.tau_auto ? weber_tau(scene, g, lighting.ambient) : settings.tau;
    stats.tau = tau;
    std::vector<BandRule> rules;
    for (const Material& m : scene.materials()) rules.push_back(band_rule(m, settings.quantizer, settings.bands, tau));
    const BandRule default_rule = band_rule(default_material(), settings.quantizer, settings.bands, tau);

    // The prune pass, holding the scene's pruning state for the rest of the render.
    std::unique_lock<std::mutex> prune_lock;
    PruneCache* cache = nullptr;
    if (pruning) {
        stage_start = Clock::now();
        prune_lock = std::unique_lock(scene.prune_mutex());
        cache = &scene.prune_cache();
        stats.time_hierarchy = cache->prepare_hierarchies(scene, prune);
        PruneInputs inputs;
        inputs.lighting = &lighting;
        inputs.rules = &rules;
        inputs.default_rule = &default_rule;
        inputs.indirect_hi = indirect_upper_bound(lighting);
        inputs.tau = tau;
        inputs.signature = prune_signature(scene, settings, tau);
        const PruneStats ps = cache->run(scene, prune, inputs, g.instance, g.triangle, g.back_facing);
        stats.time_prune = seconds_since(stage_start);
        stats.nodes_total = ps.nodes_total;
        stats.nodes_visited = ps.nodes_visited;
        stats.nodes_pruned = ps.nodes_pruned;
        stats.nodes_evaluated = ps.nodes_evaluated;
        stats.nodes_reused = ps.nodes_reused;
        result.prune.assign(pixels, -1);
    }
    const bool paper_verify = prune.mode == PruningMode::Paper && prune.paper_verify;

    stage_start = Clock::now();
    struct Counts {
        std::atomic<std::uint64_t> shadow{0}, bounce{0}, shadow_skipped{0}, bounce_skipped{0}, shaded{0},
            invocations{0}, pruned{0}, no_rays{0}, shadow_path{0}, bounce_path{0}, differing{0};
    } counts;
    pool.parallel_for(
        tiles.size(),
        [&](std::size_t i) {
            const Tile& tile = tiles[i];
            ShadingCounters counters;
            ShadingScratch scratch;
            std::uint64_t shaded = 0, invocations = 0, differing = 0;
            std::uint64_t per_path[4] = {0, 0, 0, 0};
            for (int y = tile.y0; y < tile.y1; ++y)
                for (int x = tile.x0; x < tile.x1; ++x) {
                    const std::size_t p = static_cast<std::size_t>(y) * width + x;
                    if (g.instance[p] == kInvalidIndex) {
                        result.image[p] = background;
                        continue;
                    }
                    ++shaded;
                    const SurfacePoint& s = g.surface[p];
                    const bool has_material = s.material < scene.materials().size();
                    const Material& material = has_material ? scene.materials()[s.material] : default_material();
                    const BandRule& rule = has_material ? rules[s.material] : default_rule;
                    const auto px = static_cast<std::uint32_t>(x + x0);  // full-frame: same samples as a full render
                    const auto py = static_cast<std::uint32_t>(y + y0);
                    PointShading shading;
                    const LeafDecision* decision =
                        cache ? &cache->decision(g.instance[p], g.triangle[p], g.back_facing[p] != 0) : nullptr;
                    if (decision && decision->pruned) {
                        shading.band = band_of(rule, decision->lighting_lo);
                        shading.path = ShadingPath::Pruned;
                        if (paper_verify) {
                            ShadingCounters unused;
                            const PointShading exact =
                                shade_point(lighting, s, rule, px, py, true, scratch, unused);
                            if (exact.band != shading.band) ++differing;
                        }
                    } else {
                        shading = shade_point(lighting, s, rule, px, py, pruning, scratch, counters);
                        ++invocations;
                    }
                    ++per_path[static_cast<int>(shading.path)];
                    const vec4 texel = material.texture ? sample_bilinear(*material.texture, s.uv) : vec4(1.0f);
                    result.image[p] = vec4(band_color(material, band_value(rule, shading.band), texel), 1.0f);
                    result.band[p] = shading.band;
                    result.object[p] = s.object_id;
                    result.normal[p] = s.shading_normal;
                    if (pruning) result.prune[p] = static_cast<std::int32_t>(shading.path);
                }
            counts.shadow += counters.shadow_rays;
            counts.bounce += counters.bounce_rays;
            counts.shadow_skipped += counters.shadow_rays_skipped;
            counts.bounce_skipped += counters.bounce_samples_skipped;
            counts.shaded += shaded;
            counts.invocations += invocations;
            counts.pruned += per_path[0];
            counts.no_rays += per_path[1];
            counts.shadow_path += per_path[2];
            counts.bounce_path += per_path[3];
            counts.differing += differing;
        },
        stage_poll(poll, 0.2, 0.95));
    stats.time_shading = seconds_since(stage_start);
    stats.rays_shadow = counts.shadow;
    stats.rays_bounce = counts.bounce;
    stats.shadow_rays_skipped = counts.shadow_skipped;
    stats.bounce_samples_skipped = counts.bounce_skipped;
    stats.shading_invocations = counts.invocations;
    stats.pixels_shaded = counts.shaded;
    stats.pixels_pruned = counts.pruned;
    stats.pixels_no_rays = counts.no_rays;
    stats.pixels_shadow_rays = counts.shadow_path;
    stats.pixels_bounce_rays = counts.bounce_path;
    if (paper_verify) stats.paper_pixels_differing = static_cast<std::int64_t>(counts.differing.load());

    // Outlines from the G-buffer, drawn over the shaded image.
    stage_start = Clock::now();
    result.outline.assign(pixels, 0.0f);
    const OutlineSettings& outline = settings.outline;
    if (outline.enabled && outline_width_pixels(outline, settings.height) > 0.0f) {
        std::vector<std::uint8_t> marks(pixels, 0);
        const EdgeInputs inputs{width, height, g.depth, result.normal, result.object, g.material};
        const int rows_per_job = 16;
        const auto jobs = static_cast<std::size_t>((height + rows_per_job - 1) / rows_per_job);
        auto rows = [&](std::size_t j) {
            const int begin = static_cast<int>(j) * rows_per_job;
            return std::pair{begin, std::min(height, begin + rows_per_job)};
        };
        pool.parallel_for(
            jobs,
            [&](std::size_t j) {
                const auto [begin, end] = rows(j);
                mark_edges(inputs, outline, begin, end, marks);
            },
            stage_poll(poll, 0.95, 0.975));
        const float line_width = outline_width_pixels(outline, settings.height);
        const vec4 line_color(outline.color, 1.0f);
        pool.parallel_for(
            jobs,
            [&](std::size_t j) {
                const auto [begin, end] = rows(j);
                widen_edges(marks, width, height, line_width, begin, end, result.outline);
                for (std::size_t p = static_cast<std::size_t>(begin) * width; p < static_cast<std::size_t>(end) * width;
                     ++p)
                    if (result.outline[p] != 0.0f) result.image[p] = line_color;
            },
            stage_poll(poll, 0.975, 1.0));
    }
    stats.time_outline = seconds_since(stage_start);

    result.depth = std::move(g.depth);
    stats.triangles = scene.triangle_count();
    stats.triangles_instanced = scene.instanced_triangle_count();
    stats.triangles_degenerate = scene.degenerate_triangle_count();
    stats.bvh_nodes = scene.bvh_node_count();
    stats.memory_hierarchy_bytes = cache ? cache->memory_bytes() : 0;
    stats.memory_bytes = scene.memory_bytes() + frame_bytes(pixels) + stats.memory_hierarchy_bytes;
    stats.time_total = seconds_since(start);
    if (poll) poll(1.0);  // the work is done: a late cancel keeps the finished image
    return result;
}

}  // namespace celbound
