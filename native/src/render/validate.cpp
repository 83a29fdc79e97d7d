#include "render/stages.hpp"

#include "celbound/errors.hpp"
#include "celbound/material.hpp"

#include <unistd.h>

#include <cmath>
#include <string>

namespace celbound {

namespace {

void require(bool ok, const std::string& what) {
    if (!ok) throw InvalidArgument(what);
}

}  // namespace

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

void validate(const RenderSettings& s) {
    require(s.width > 0 && s.height > 0, "width and height must be positive, got " + std::to_string(s.width) + "x" +
                                             std::to_string(s.height));
    require(s.width <= 65536 && s.height <= 65536, "width and height must be at most 65536");
    require(s.bands >= 1 && s.bands <= kMaxBands, "bands must lie in [1, " + std::to_string(kMaxBands) + "]");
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
    const Tile r = requested_region(s);
    require(r.x0 >= 0 && r.y0 >= 0 && r.x0 < r.x1 && r.y0 < r.y1 && r.x1 <= s.width && r.y1 <= s.height,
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

}  // namespace celbound
