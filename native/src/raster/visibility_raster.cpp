#include "raster/visibility_raster.hpp"

#include "geometry/triangle.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace celbound::raster {

namespace {

// The largest coordinate magnitude a ray query against this instance involves (its world box and the eye),
// times how much the instance grows a ray's rounding over a rotation's (Instance::ray_amplification / 3).
double coordinate_scale(const Instance& inst, const Mesh& mesh, const CameraFrame& frame) {
    const Bounds3 box = transform_bounds(inst.object_to_world, mesh.bvh.nodes[0].box);
    double s = 0.0;
    for (int k = 0; k < 3; ++k)
        s = std::max({s, std::abs(static_cast<double>(box.lo[k])), std::abs(static_cast<double>(box.hi[k])),
                      std::abs(static_cast<double>(frame.eye[k]))});
    return s * std::max(1.0, inst.ray_amplification / 3.0);
}

// One instance's triangles that may show: its mesh BVH walked with the frustum test, leaves in walk order.
void setup_instance(const Scene& scene, const CameraFrame& frame, const ClipRows& world, const PixelRect& region,
                    std::uint32_t index, std::vector<ScreenTriangle>& screen, std::vector<RasterSource>& sources) {
    const Instance& inst = scene.instances()[index];
    const Mesh& mesh = *scene.meshes()[inst.mesh];
    if (mesh.bvh.nodes.empty()) return;
    const ClipRows rows = object_clip_rows(world, inst.object_to_world);
    const bool perspective_key = !frame.orthographic && !frame.from_matrices;
    const double scale = coordinate_scale(inst, mesh, frame);
    const double rounding = ray_rounding_pixels(world, region, scale);
    // Each vertex under the clip functionals once (on first use).
    const MeshData& d = mesh.data;
    std::vector<ClipVertex> clip(d.positions.size());
    std::vector<std::uint8_t> done(d.positions.size(), 0);
    auto vertex = [&](std::uint32_t i) -> const ClipVertex& {
        if (!done[i]) clip[i] = clip_vertex(rows, d.positions[i]), done[i] = 1;
        return clip[i];
    };
    std::uint32_t stack[2 * kMaxBvhDepth + 2];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
        const std::uint32_t node_index = stack[--top];
        const BvhNode& node = mesh.bvh.nodes[node_index];
        if (!box_may_be_visible(rows, region, node.box)) continue;
        if (!node.is_leaf()) {
            stack[top++] = node.first + 1;
            stack[top++] = node.first;
            continue;
        }
        for (std::uint32_t k = node.first; k < node.first + node.count; ++k) {
            // leaf_vertices[k] are these positions, in this order (mesh.hpp).
            const std::uint32_t triangle = mesh.bvh.primitives[k];
            const uvec3 t = d.triangles[triangle];
            const auto owner = static_cast<std::uint32_t>(sources.size());
            if (setup_triangle(region, perspective_key, scale, rounding, vertex(t.x), vertex(t.y), vertex(t.z), owner,
                               screen) > 0)
                sources.push_back({index, triangle, node_index, k});
        }
    }
}

}  // namespace

bool VisibilityRaster::supports(const Scene& scene, const CameraFrame& frame, const PixelRect& region) {
    return !scene.has_transparent_materials() && supports(frame, region);
}

bool VisibilityRaster::supports(const CameraFrame& frame, const PixelRect& region) {
    if (!frame.from_matrices) return true;
    const ClipRows rows = world_clip_rows(frame);
    const glm::dvec4& w = rows.rows[ClipRows::W];
    const float xs[3] = {static_cast<float>(region.x0), 0.5f * static_cast<float>(region.x0 + region.x1),
                         static_cast<float>(region.x1)};
    const float ys[3] = {static_cast<float>(region.y0), 0.5f * static_cast<float>(region.y0 + region.y1),
                         static_cast<float>(region.y1)};
    for (const float x : xs)
        for (const float y : ys) {
            const Ray ray = primary_ray(frame, x, y);
            if (!std::isfinite(ray.t_max)) return false;  // a far plane at infinity: traced instead
            const float far = ray.t_max;
            for (const float t : {ray.t_min, far}) {
                const vec3 p = ray.origin + ray.direction * t;
                if (!all_finite(p) || !(glm::dot(w, glm::dvec4(p.x, p.y, p.z, 1.0)) > 0.0)) return false;
            }
        }
    return true;
}

VisibilityRaster::VisibilityRaster(const Scene& scene, const CameraFrame& frame, const PixelRect& region,
                                   int tile_size, ThreadPool& pool)
    : scene_(scene), region_(region), tile_size_(std::max(1, tile_size)) {
    const auto start = std::chrono::steady_clock::now();
    tiles_x_ = (region.x1 - region.x0 + tile_size_ - 1) / tile_size_;
    tiles_y_ = (region.y1 - region.y0 + tile_size_ - 1) / tile_size_;
    if (frame.from_matrices) {
        near_key_ = -1.0f, far_key_ = 1.0f;
    } else if (frame.orthographic) {
        near_key_ = frame.clip_start, far_key_ = frame.clip_end;
    } else {
        near_key_ = -1.0f / frame.clip_start, far_key_ = -1.0f / frame.clip_end;
    }
    const ClipRows world = world_clip_rows(frame);

    // The instances whose world box the frustum meets, in index order (the order of the setup output).
    std::vector<std::uint32_t> visible;
    const Bvh& top = scene.top_level();
    if (!top.nodes.empty()) {
        std::vector<std::uint32_t> stack{0};
        while (!stack.empty()) {
            const BvhNode& node = top.nodes[stack.back()];
            stack.pop_back();
            if (!box_may_be_visible(world, region, node.box)) continue;
            if (node.is_leaf()) {
                for (std::uint32_t k = node.first; k < node.first + node.count; ++k)
                    if (scene.instances()[top.primitives[k]].options.seen_by(RayKind::Camera)) visible.push_back(top.primitives[k]);
            } else {
                stack.push_back(node.first);
                stack.push_back(node.first + 1);
            }
        }
    }
    std::sort(visible.begin(), visible.end());

    std::vector<std::vector<ScreenTriangle>> screens(visible.size());
    std::vector<std::vector<RasterSource>> sources(visible.size());
    pool.parallel_for(
        visible.size(),
        [&](std::size_t i) { setup_instance(scene, frame, world, region, visible[i], screens[i], sources[i]); }, {});
    std::size_t n_sources = 0;
    std::vector<std::uint32_t> offsets(visible.size());
    for (std::size_t i = 0; i < visible.size(); ++i) {
        offsets[i] = static_cast<std::uint32_t>(n_sources);
        n_sources += sources[i].size();
        screen_count_ += screens[i].size();
    }
    sources_.reserve(n_sources);
    for (std::size_t i = 0; i < visible.size(); ++i) sources_.insert(sources_.end(), sources[i].begin(), sources[i].end());

    // Bins: every screen triangle in each tile its pixel box meets, in setup order (instance by instance).
    const auto bins = static_cast<std::size_t>(tiles_x_) * static_cast<std::size_t>(tiles_y_);
    bin_start_.assign(bins + 1, 0);
    auto for_tiles = [&](const ScreenTriangle& t, auto&& fn) {
        const int tx0 = (t.x0 - region_.x0) / tile_size_, tx1 = (t.x1 - 1 - region_.x0) / tile_size_;
        const int ty0 = (t.y0 - region_.y0) / tile_size_, ty1 = (t.y1 - 1 - region_.y0) / tile_size_;
        for (int ty = ty0; ty <= ty1; ++ty)
            for (int tx = tx0; tx <= tx1; ++tx)
                fn(static_cast<std::size_t>(ty) * static_cast<std::size_t>(tiles_x_) + static_cast<std::size_t>(tx));
    };
    for (const auto& list : screens)
        for (const ScreenTriangle& t : list) for_tiles(t, [&](std::size_t b) { ++bin_start_[b + 1]; });
    for (std::size_t b = 0; b < bins; ++b) bin_start_[b + 1] += bin_start_[b];
    bin_items_.resize(bin_start_[bins]);
    std::vector<std::uint32_t> fill(bin_start_.begin(), bin_start_.end() - 1);
    for (std::size_t i = 0; i < visible.size(); ++i)
        for (ScreenTriangle t : screens[i]) {
            t.owner += offsets[i];
            for_tiles(t, [&](std::size_t b) { bin_items_[fill[b]++] = t; });
        }
    setup_seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

std::size_t VisibilityRaster::bin_of(const PixelRect& tile) const {
    const int tx = (tile.x0 - region_.x0) / tile_size_, ty = (tile.y0 - region_.y0) / tile_size_;
    return static_cast<std::size_t>(ty) * static_cast<std::size_t>(tiles_x_) + static_cast<std::size_t>(tx);
}

std::uint64_t VisibilityRaster::resolve(const TileSamples& samples, int bx, int by, int w, int h, const Ray* rays,
                                        Hit* hits) const {
    std::uint64_t traced = 0;
    for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i) {
            const std::size_t k = static_cast<std::size_t>(j) * static_cast<std::size_t>(w) + static_cast<std::size_t>(i);
            const std::size_t p = static_cast<std::size_t>(by + j - samples.rect.y0) * static_cast<std::size_t>(samples.stride) +
                                  static_cast<std::size_t>(bx + i - samples.rect.x0);
            const Ray& ray = rays[k];
            Hit& hit = hits[k];
            hit = Hit{};
            if (samples.sure[p]) {
                if (samples.owner[p] == kInvalidIndex) continue;  // sure background
                // The ray tracer's own test of the rasterized triangle: the same object ray, watertight
                // shear and vertices, so the same t and barycentrics.
                const RasterSource& src = sources_[samples.owner[p]];
                const Instance& inst = scene_.instances()[src.instance];
                const Mesh& mesh = *scene_.meshes()[inst.mesh];
                const ObjectRay r = to_object_space(inst, ray.origin, ray.direction);
                const WatertightRay wray = make_watertight_ray(r.origin, r.direction);
                const auto& v = mesh.leaf_vertices[src.slot];
                TriangleHit th;
                if (intersect_triangle(wray, v[0], v[1], v[2], ray.t_min, ray.t_max, th)) {
                    hit.t = th.t;
                    hit.instance = src.instance;
                    hit.triangle = src.triangle;
                    hit.leaf = src.leaf;
                    hit.b1 = th.b1;
                    hit.b2 = th.b2;
                    continue;
                }
            }
            scene_.closest_hit(ray, hit, Culling::None, RayKind::Camera);
            ++traced;
        }
    return traced;
}

VisibilityImage rasterize_region(const Scene& scene, const CameraFrame& frame, const PixelRect& region, int tile_size,
                                 ThreadPool& pool) {
    const VisibilityRaster raster(scene, frame, region, tile_size, pool);
    VisibilityImage image;
    image.rect = region;
    const int width = region.x1 - region.x0, height = region.y1 - region.y0;
    const auto pixels = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
    image.instance.assign(pixels, kInvalidIndex);
    image.triangle.assign(pixels, kInvalidIndex);
    image.sure.assign(pixels, 0);
    const int ts = std::max(1, tile_size);
    const int tiles_x = (width + ts - 1) / ts, tiles_y = (height + ts - 1) / ts;
    pool.parallel_for(
        static_cast<std::size_t>(tiles_x) * static_cast<std::size_t>(tiles_y),
        [&](std::size_t t) {
            const int tx = static_cast<int>(t % static_cast<std::size_t>(tiles_x)), ty = static_cast<int>(t / static_cast<std::size_t>(tiles_x));
            const PixelRect tile{region.x0 + tx * ts, region.y0 + ty * ts, std::min(region.x1, region.x0 + (tx + 1) * ts),
                                 std::min(region.y1, region.y0 + (ty + 1) * ts)};
            TileSamples samples;
            raster.rasterize_tile(tile, samples);
            for (int y = tile.y0; y < tile.y1; ++y)
                for (int x = tile.x0; x < tile.x1; ++x) {
                    const std::size_t q = static_cast<std::size_t>(y - tile.y0) * static_cast<std::size_t>(samples.stride) +
                                          static_cast<std::size_t>(x - tile.x0);
                    const std::size_t p = static_cast<std::size_t>(y - region.y0) * static_cast<std::size_t>(width) +
                                          static_cast<std::size_t>(x - region.x0);
                    image.sure[p] = samples.sure[q];
                    if (samples.owner[q] == kInvalidIndex) continue;
                    image.instance[p] = raster.source(samples.owner[q]).instance;
                    image.triangle[p] = raster.source(samples.owner[q]).triangle;
                }
        },
        {});
    return image;
}

}  // namespace celbound::raster
