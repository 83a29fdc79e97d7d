#include "render/stages.hpp"

#include "lines/line_style.hpp"

#include <atomic>
#include <utility>

namespace celbound {

namespace {

// Fills f.styles (a block of one style per material plus the default material's, then one such block per
// object with line options of its own) and returns each pixel's style index; empty when no object has
// options, so that the material ids index the first block.
std::vector<std::uint32_t> line_styles(FrameContext& f) {
    const OutlineSettings& o = f.settings.outline;
    const auto& instances = f.scene.instances();
    const std::size_t block = f.scene.materials().size() + 1;
    f.styles.clear();
    auto add_block = [&](const ObjectOptions& obj) {
        for (std::size_t m = 0; m < block; ++m)
            f.styles.push_back(line_style(o, f.settings.height, f.scene.material(static_cast<std::uint32_t>(m)), obj));
    };
    add_block(ObjectOptions{});
    std::vector<std::uint32_t> base(instances.size(), 0);
    for (std::size_t i = 0; i < instances.size(); ++i)
        if (has_line_options(instances[i].options)) {
            base[i] = static_cast<std::uint32_t>(f.styles.size());
            add_block(instances[i].options);
        }
    if (f.styles.size() == block) return {};
    std::vector<std::uint32_t> style(f.pixels, kInvalidIndex);
    for (std::size_t p = 0; p < f.pixels; ++p)
        if (f.g.instance[p] != kInvalidIndex)
            style[p] = base[f.g.instance[p]] + std::min<std::uint32_t>(f.g.material[p], static_cast<std::uint32_t>(block - 1));
    return style;
}

}  // namespace

// Edges from the G-buffer, widened to the line width and drawn over the shaded image.
void draw_outlines(FrameContext& f) {
    const auto start = Clock::now();
    const OutlineSettings& outline = f.settings.outline;
    const float line_width = outline_width_pixels(outline, f.settings.height);
    std::atomic<std::uint64_t> reduced{0};  // edge tests that smooth regions cut to the depth test
    SpareBuffers& buffers = f.caches.buffers();
    buffers.take(f.result.outline, f.pixels);
    if (!(outline.enabled && line_width > 0.0f)) {
        std::fill(f.result.outline.begin(), f.result.outline.end(), 0.0f);
    } else {
        const std::vector<std::uint32_t> style = line_styles(f);
        // Sized, not filled: each job writes its rows of all three (mark_edges the marks, widen_edges the rest).
        PixelVector<std::uint8_t> marks;
        PixelVector<std::uint32_t> line_style;
        buffers.take(marks, f.pixels);
        buffers.take(line_style, f.pixels);
        const EdgeInputs inputs{f.width,  f.height, f.g.depth,       f.result.normal,     f.result.object,
                                f.g.material, f.styles, style, f.smooth_region, f.frame.affine_depth};
        const int rows_per_job = 16;
        const auto jobs = static_cast<std::size_t>((f.height + rows_per_job - 1) / rows_per_job);
        auto rows = [&](std::size_t j) {
            const int begin = static_cast<int>(j) * rows_per_job;
            return std::pair{begin, std::min(f.height, begin + rows_per_job)};
        };
        f.pool.parallel_for(
            jobs,
            [&](std::size_t j) {
                const auto [begin, end] = rows(j);
                reduced += mark_edges(inputs, outline, begin, end, marks);
            },
            stage_poll(f.poll, 0.95, 0.975));
        f.pool.parallel_for(
            jobs,
            [&](std::size_t j) {
                const auto [begin, end] = rows(j);
                widen_edges(marks, inputs, outline, line_width, begin, end, f.result.outline, line_style,
                            f.settings.antialias > 0);
                for (auto p = static_cast<std::size_t>(begin) * f.width; p < static_cast<std::size_t>(end) * f.width; ++p) {
                    if (f.holdout_at(p)) f.result.outline[p] = 0.0f;  // no lines on a holdout
                    const float c = f.result.outline[p];
                    if (c == 0.0f) continue;
                    const vec4 color(style_of(inputs, line_style[p])->color, 1.0f);
                    f.result.image[p] = c >= 1.0f ? color : f.result.image[p] + (color - f.result.image[p]) * c;
                }
            },
            stage_poll(f.poll, 0.975, 1.0));
        buffers.give(std::move(marks));
        buffers.give(std::move(line_style));
    }
    for (std::size_t p = 0; p < f.hull.size(); ++p)  // hull pixels are outline pixels too
        if (f.hull[p] != kInvalidIndex) f.result.outline[p] = 1.0f;
    f.result.stats.time_outline = seconds_since(start);
    f.result.stats.outline_tests_reduced = reduced;
}

}  // namespace celbound
