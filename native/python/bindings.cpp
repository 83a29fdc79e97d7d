// The Python module celbound._core: numpy in, numpy out. The only file that includes pybind11.
#include "celbound/errors.hpp"
#include "celbound/render.hpp"
#include "indirect/irradiance_cache.hpp"
#include "celbound/scene.hpp"

#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <memory>
#include <span>
#include <string>

namespace py = pybind11;
using namespace celbound;

namespace {

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return s;
}

[[noreturn]] void bad(const std::string& message) { throw InvalidArgument(message); }

// Converts any array-like to a C-ordered array of T with `columns` columns (0: one-dimensional), naming
// the argument in every error.
template <class T>
py::array_t<T, py::array::c_style | py::array::forcecast> as_array(const py::handle& obj, const char* name,
                                                                    int columns) {
    py::array raw;
    try {
        raw = py::array::ensure(obj);
    } catch (const py::error_already_set&) {
    }
    if (!raw) bad(std::string(name) + ": expected an array");
    const char kind = raw.dtype().kind();
    if (kind != 'f' && kind != 'i' && kind != 'u' && kind != 'b')
        bad(std::string(name) + ": expected a numeric array, got dtype " + std::string(py::str(raw.dtype())));
    if constexpr (std::is_integral_v<T>) {
        if (kind == 'f') bad(std::string(name) + ": expected an integer array, got dtype " +
                             std::string(py::str(raw.dtype())));
    }
    auto arr = py::array_t<T, py::array::c_style | py::array::forcecast>::ensure(raw);
    if (!arr) bad(std::string(name) + ": cannot convert to the required type");
    if (columns == 0) {
        if (arr.ndim() != 1) bad(std::string(name) + ": expected a one-dimensional array");
    } else if (arr.ndim() != 2 || arr.shape(1) != columns) {
        std::string shape = "(";
        for (py::ssize_t d = 0; d < arr.ndim(); ++d) {
            if (d) shape += ", ";
            shape += std::to_string(arr.shape(d));
        }
        bad(std::string(name) + ": expected shape (N, " + std::to_string(columns) + "), got " + shape + ")");
    }
    return arr;
}

template <class V>
std::vector<V> rows_of(const py::handle& obj, const char* name) {
    constexpr int n = V::length();
    auto arr = as_array<float>(obj, name, n);
    std::vector<V> out(static_cast<std::size_t>(arr.shape(0)));
    if (!out.empty()) std::memcpy(out.data(), arr.data(), out.size() * sizeof(V));
    return out;
}

vec3 to_vec3(const py::handle& obj, const char* name) {
    auto arr = as_array<float>(obj, name, 0);
    if (arr.shape(0) != 3) bad(std::string(name) + ": expected 3 values");
    const vec3 v(arr.at(0), arr.at(1), arr.at(2));
    if (!all_finite(v)) bad(std::string(name) + ": must be finite");
    return v;
}

mat4 to_mat4(const py::handle& obj, const char* name) {
    if (obj.is_none()) return mat4(1.0f);
    auto arr = as_array<float>(obj, name, 4);
    if (arr.shape(0) != 4) bad(std::string(name) + ": expected a 4x4 matrix");
    mat4 m;
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) m[c][r] = arr.at(r, c);  // numpy is row-major, glm column-major
    for (int c = 0; c < 4; ++c)
        if (!all_finite(vec3(m[c])) || !std::isfinite(m[c].w)) bad(std::string(name) + ": must be finite");
    return m;
}

std::vector<std::uint32_t> indices_of(const py::handle& obj, const char* name, std::size_t columns,
                                      std::size_t limit, const char* what) {
    auto arr = as_array<std::int64_t>(obj, name, static_cast<int>(columns));
    std::vector<std::uint32_t> out(static_cast<std::size_t>(arr.size()));
    const std::int64_t* data = arr.data();
    for (std::size_t i = 0; i < out.size(); ++i) {
        if (data[i] < 0 || static_cast<std::uint64_t>(data[i]) >= limit)
            bad(std::string(name) + ": index " + std::to_string(data[i]) + " out of range (" + what + " " +
                std::to_string(limit) + ")");
        out[i] = static_cast<std::uint32_t>(data[i]);
    }
    return out;
}

template <class E>
E parse_enum(const std::string& value, const char* name, std::initializer_list<std::pair<const char*, E>> options) {
    const std::string v = lower(value);
    std::string known;
    for (const auto& [key, e] : options) {
        if (v == key) return e;
        if (!known.empty()) known += ", ";
        known += key;
    }
    bad(std::string(name) + ": unknown value '" + value + "' (expected one of " + known + ")");
}

// Hands a vector's buffer to numpy without copying; the capsule owns it from then on.
template <class Scalar, class T, class Allocator>
py::array to_numpy(std::vector<T, Allocator>&& values, std::vector<py::ssize_t> shape) {
    using Vector = std::vector<T, Allocator>;
    auto owner = std::make_unique<Vector>(std::move(values));
    auto* data = reinterpret_cast<Scalar*>(owner->data());
    py::capsule capsule(owner.get(), [](void* p) { std::unique_ptr<Vector>(static_cast<Vector*>(p)); });
    owner.release();
    return py::array_t<Scalar>(shape, data, capsule);
}

Texture texture_of(const py::handle& obj) {
    py::array raw;
    try {
        raw = py::array::ensure(obj);
    } catch (const py::error_already_set&) {
    }
    if (!raw || raw.ndim() != 3 || (raw.shape(2) != 3 && raw.shape(2) != 4))
        bad("texture: expected an (H, W, 3) or (H, W, 4) array");
    const char kind = raw.dtype().kind();
    if (kind != 'f' && kind != 'u' && kind != 'i') bad("texture: expected a numeric array");
    auto arr = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(raw);
    const auto h = static_cast<int>(arr.shape(0));
    const auto w = static_cast<int>(arr.shape(1));
    const auto c = static_cast<int>(arr.shape(2));
    std::vector<vec4> texels(static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
    const float* src = arr.data();
    for (std::size_t i = 0; i < texels.size(); ++i)
        texels[i] = vec4(src[i * c], src[i * c + 1], src[i * c + 2], c == 4 ? src[i * c + 3] : 1.0f);
    return make_texture(w, h, std::move(texels));
}

py::dict stats_dict(const RenderStats& s) {
    py::dict d;
    d["time_build"] = s.time_build;
    d["time_hierarchy"] = s.time_hierarchy;
    d["time_visibility"] = s.time_visibility;
    d["time_raster"] = s.time_raster;
    d["raster_triangles"] = s.raster_triangles;
    d["pixels_raster_fallback"] = s.pixels_raster_fallback;
    d["time_shading"] = s.time_shading;
    d["time_outline"] = s.time_outline;
    d["time_hull"] = s.time_hull;
    d["hull_triangles"] = s.hull_triangles;
    d["time_antialias"] = s.time_antialias;
    d["time_indirect"] = s.time_indirect;
    d["indirect_reused"] = s.indirect_reused;
    d["indirect_grids"] = s.indirect_grids;
    d["indirect_probes"] = s.indirect_probes;
    d["indirect_probes_invalid"] = s.indirect_probes_invalid;
    d["indirect_rays"] = s.indirect_rays;
    d["indirect_memory_bytes"] = s.indirect_memory_bytes;
    d["pixels_antialiased"] = s.pixels_antialiased;
    d["rays_antialias"] = s.rays_antialias;
    d["time_total"] = s.time_total;
    d["rays_primary"] = s.rays_primary;
    d["tiles_total"] = s.tiles_total;
    d["tiles_culled"] = s.tiles_culled;
    d["pixels_culled"] = s.pixels_culled;
    d["rays_shadow"] = s.rays_shadow;
    d["rays_bounce"] = s.rays_bounce;
    d["shading_invocations"] = s.shading_invocations;
    d["triangles"] = s.triangles;
    d["triangles_instanced"] = s.triangles_instanced;
    d["triangles_degenerate"] = s.triangles_degenerate;
    d["bvh_nodes"] = s.bvh_nodes;
    d["memory_bytes"] = s.memory_bytes;
    d["threads"] = s.threads;
    d["tau"] = s.tau;
    d["memory_hierarchy_bytes"] = s.memory_hierarchy_bytes;
    d["time_prune"] = s.time_prune;
    d["nodes_total"] = s.nodes_total;
    d["nodes_visited"] = s.nodes_visited;
    d["nodes_pruned"] = s.nodes_pruned;
    d["nodes_evaluated"] = s.nodes_evaluated;
    d["nodes_reused"] = s.nodes_reused;
    d["nodes_proven_lit"] = s.nodes_proven_lit;
    d["nodes_proven_shadowed"] = s.nodes_proven_shadowed;
    d["shaft_tests"] = s.shaft_tests;
    d["time_shaft"] = s.time_shaft;
    d["pixels_proof_slack"] = s.pixels_proof_slack;
    d["pixels_proven_visibility"] = s.pixels_proven_visibility;
    d["pruned_node_percent"] = s.nodes_visited ? 100.0 * static_cast<double>(s.nodes_pruned) / static_cast<double>(s.nodes_visited) : 0.0;
    d["pixels_shaded"] = s.pixels_shaded;
    d["pixels_pruned"] = s.pixels_pruned;
    d["pruned_pixel_percent"] = s.pixels_shaded ? 100.0 * static_cast<double>(s.pixels_pruned) / static_cast<double>(s.pixels_shaded) : 0.0;
    d["pixels_no_rays"] = s.pixels_no_rays;
    d["pixels_shadow_rays"] = s.pixels_shadow_rays;
    d["pixels_bounce_rays"] = s.pixels_bounce_rays;
    d["shadow_rays_skipped"] = s.shadow_rays_skipped;
    d["bounce_samples_skipped"] = s.bounce_samples_skipped;
    d["paper_pixels_differing"] = s.paper_pixels_differing;
    d["outline_tests_reduced"] = s.outline_tests_reduced;
    d["pruning_suspended"] = s.pruning_suspended;
    return d;
}

// The settings as Python sees them: flat attributes, strings for enums.
void set_setting(RenderSettings& s, const std::string& key, const py::handle& value) {
    OutlineSettings& o = s.outline;
    if (key == "width") s.width = value.cast<int>();
    else if (key == "height") s.height = value.cast<int>();
    else if (key == "bands") s.bands = value.cast<int>();
    else if (key == "quantizer")
        s.quantizer = parse_enum<Quantizer>(value.cast<std::string>(), "quantizer",
                                            {{"uniform", Quantizer::Uniform}, {"tau", Quantizer::Tau}});
    else if (key == "tau") {
        if (py::isinstance<py::str>(value)) {
            if (lower(value.cast<std::string>()) != "auto") bad("tau: expected a number or 'auto'");
            s.tau_auto = true;
        } else {
            s.tau = value.cast<float>();
            s.tau_auto = false;
        }
    }
    else if (key == "pruning")
        s.prune.mode = parse_enum<PruningMode>(value.cast<std::string>(), "pruning",
                                               {{"off", PruningMode::Off},
                                                {"exact", PruningMode::Exact},
                                                {"paper", PruningMode::Paper}});
    else if (key == "hierarchy")
        s.prune.hierarchy.kind = parse_enum<HierarchyKind>(value.cast<std::string>(), "hierarchy",
                                                           {{"bvh", HierarchyKind::Bvh}, {"octree", HierarchyKind::Octree}});
    else if (key == "prune_order")
        s.prune.order = parse_enum<QueueOrder>(value.cast<std::string>(), "prune_order",
                                               {{"depth_first", QueueOrder::DepthFirst},
                                                {"best_first", QueueOrder::BestFirst}});
    else if (key == "bvh_cone_split") s.prune.cone_split = value.cast<bool>();
    else if (key == "octree_max_depth") s.prune.hierarchy.octree_max_depth = value.cast<int>();
    else if (key == "octree_min_primitives") {
        const int v = value.cast<int>();
        if (v < 1) bad("octree_min_primitives: must be at least 1");
        s.prune.hierarchy.octree_min_primitives = static_cast<std::uint32_t>(v);
    }
    else if (key == "paper_verify") s.prune.paper_verify = value.cast<bool>();
    else if (key == "region") {
        if (value.is_none()) {
            s.region_x0 = s.region_y0 = 0;
            s.region_x1 = s.region_y1 = -1;
        } else {
            const auto r = value.cast<std::vector<int>>();
            if (r.size() != 4) bad("region: expected (x0, y0, x1, y1) in pixels");
            s.region_x0 = r[0];
            s.region_y0 = r[1];
            s.region_x1 = r[2];
            s.region_y1 = r[3];
        }
    }
    else if (key == "shadows") s.shadows = value.cast<bool>();
    else if (key == "bounces") s.bounces = value.cast<int>();
    else if (key == "bounce_samples") s.bounce_samples = value.cast<int>();
    else if (key == "indirect")
        s.indirect = parse_enum<IndirectEstimator>(value.cast<std::string>(), "indirect",
                                                   {{"cache", IndirectEstimator::Cache}, {"path", IndirectEstimator::Path}});
    else if (key == "indirect_resolution") s.indirect_resolution = value.cast<int>();
    else if (key == "indirect_rays") s.indirect_rays = value.cast<int>();
    else if (key == "threads") s.threads = value.cast<int>();
    else if (key == "seed") s.seed = value.cast<std::uint32_t>();
    else if (key == "tile_size") s.tile_size = value.cast<int>();
    else if (key == "packets") s.packets = value.cast<bool>();
    else if (key == "visibility")
        s.visibility = parse_enum<Visibility>(value.cast<std::string>(), "visibility",
                                              {{"rays", Visibility::Rays}, {"raster", Visibility::Raster}});
    else if (key == "prove_visibility") s.prove_visibility = value.cast<bool>();
    else if (key == "outline") o.enabled = value.cast<bool>();
    else if (key == "outline_width") o.width = value.cast<float>();
    else if (key == "outline_width_relative") o.width_relative = value.cast<bool>();
    else if (key == "outline_color") o.color = to_vec3(value, "outline_color");
    else if (key == "outline_depth") o.depth = value.cast<bool>();
    else if (key == "outline_depth_threshold") o.depth_threshold = value.cast<float>();
    else if (key == "outline_normal") o.normal = value.cast<bool>();
    else if (key == "outline_angle") o.normal_angle = value.cast<float>();
    else if (key == "outline_object") o.object = value.cast<bool>();
    else if (key == "outline_material") o.material = value.cast<bool>();
    else if (key == "outline_silhouette") o.silhouette = value.cast<bool>();
    else if (key == "outline_reference_height") o.reference_height = value.cast<int>();
    else if (key == "outline_falloff_start") o.falloff_start = value.cast<float>();
    else if (key == "outline_falloff_end") o.falloff_end = value.cast<float>();
    else if (key == "outline_falloff_min") o.falloff_min = value.cast<float>();
    else if (key == "per_light_bands") s.per_light_bands = value.cast<bool>();
    else if (key == "lighting_pass") s.lighting_pass = value.cast<bool>();
    else if (key == "hull") s.hull = value.cast<bool>();
    else if (key == "antialias") s.antialias = value.cast<int>();
    else throw py::type_error("RenderSettings: unknown setting '" + key + "'");
}

const char* const kSettingNames[] = {"width", "height", "bands", "quantizer", "tau", "shadows", "bounces",
                                     "bounce_samples", "indirect", "indirect_resolution", "indirect_rays", "threads", "seed", "tile_size", "packets", "visibility", "prove_visibility", "outline",
                                     "outline_width", "outline_width_relative", "outline_color", "outline_depth",
                                     "outline_depth_threshold", "outline_normal", "outline_angle",
                                     "outline_object", "outline_material", "outline_silhouette",
                                     "outline_reference_height", "outline_falloff_start", "outline_falloff_end",
                                     "outline_falloff_min", "per_light_bands", "lighting_pass", "hull", "antialias", "pruning", "hierarchy", "prune_order",
                                     "bvh_cone_split", "octree_max_depth", "octree_min_primitives", "paper_verify", "region"};

py::object get_setting(const RenderSettings& s, const std::string& key) {
    const OutlineSettings& o = s.outline;
    if (key == "width") return py::int_(s.width);
    if (key == "height") return py::int_(s.height);
    if (key == "bands") return py::int_(s.bands);
    if (key == "quantizer") return py::str(s.quantizer == Quantizer::Tau ? "tau" : "uniform");
    if (key == "tau") return s.tau_auto ? py::object(py::str("auto")) : py::object(py::float_(s.tau));
    if (key == "pruning") {
        const char* names[] = {"off", "exact", "paper"};
        return py::str(names[static_cast<int>(s.prune.mode)]);
    }
    if (key == "hierarchy") return py::str(s.prune.hierarchy.kind == HierarchyKind::Bvh ? "bvh" : "octree");
    if (key == "prune_order") return py::str(s.prune.order == QueueOrder::DepthFirst ? "depth_first" : "best_first");
    if (key == "bvh_cone_split") return py::bool_(s.prune.cone_split);
    if (key == "octree_max_depth") return py::int_(s.prune.hierarchy.octree_max_depth);
    if (key == "octree_min_primitives") return py::int_(s.prune.hierarchy.octree_min_primitives);
    if (key == "paper_verify") return py::bool_(s.prune.paper_verify);
    if (key == "region") {
        if (s.region_x0 == 0 && s.region_y0 == 0 && s.region_x1 < 0 && s.region_y1 < 0) return py::none();
        return py::make_tuple(s.region_x0, s.region_y0, s.region_x1 < 0 ? s.width : s.region_x1,
                              s.region_y1 < 0 ? s.height : s.region_y1);
    }
    if (key == "shadows") return py::bool_(s.shadows);
    if (key == "bounces") return py::int_(s.bounces);
    if (key == "bounce_samples") return py::int_(s.bounce_samples);
    if (key == "indirect") return py::str(s.indirect == IndirectEstimator::Cache ? "cache" : "path");
    if (key == "indirect_resolution") return py::int_(s.indirect_resolution);
    if (key == "indirect_rays") return py::int_(s.indirect_rays);
    if (key == "threads") return py::int_(s.threads);
    if (key == "seed") return py::int_(s.seed);
    if (key == "tile_size") return py::int_(s.tile_size);
    if (key == "packets") return py::bool_(s.packets);
    if (key == "visibility") return py::str(s.visibility == Visibility::Raster ? "raster" : "rays");
    if (key == "prove_visibility") return py::bool_(s.prove_visibility);
    if (key == "outline") return py::bool_(o.enabled);
    if (key == "outline_width") return py::float_(o.width);
    if (key == "outline_width_relative") return py::bool_(o.width_relative);
    if (key == "outline_color") return py::make_tuple(o.color.x, o.color.y, o.color.z);
    if (key == "outline_depth") return py::bool_(o.depth);
    if (key == "outline_depth_threshold") return py::float_(o.depth_threshold);
    if (key == "outline_normal") return py::bool_(o.normal);
    if (key == "outline_angle") return py::float_(o.normal_angle);
    if (key == "outline_object") return py::bool_(o.object);
    if (key == "outline_material") return py::bool_(o.material);
    if (key == "outline_silhouette") return py::bool_(o.silhouette);
    if (key == "outline_reference_height") return py::int_(o.reference_height);
    if (key == "outline_falloff_start") return py::float_(o.falloff_start);
    if (key == "outline_falloff_end") return py::float_(o.falloff_end);
    if (key == "outline_falloff_min") return py::float_(o.falloff_min);
    if (key == "per_light_bands") return py::bool_(s.per_light_bands);
    if (key == "lighting_pass") return py::bool_(s.lighting_pass);
    if (key == "hull") return py::bool_(s.hull);
    if (key == "antialias") return py::int_(s.antialias);
    throw py::attribute_error("RenderSettings has no setting '" + key + "'");
}

// Finished tiles as Python sees them: a list of (x0, y0, x1, y1, pixels), pixels an (h, w, 4) float32 copy
// of the tile's colour, top row first, in the result's coordinates.
py::list tiles_to_python(std::span<const FinishedTile> tiles) {
    py::list out;
    for (const FinishedTile& t : tiles) {
        const auto h = static_cast<py::ssize_t>(t.y1 - t.y0);
        const auto w = static_cast<py::ssize_t>(t.x1 - t.x0);
        py::array_t<float> pixels(std::vector<py::ssize_t>{h, w, 4});
        float* dst = pixels.mutable_data();
        for (py::ssize_t y = 0; y < h; ++y)
            std::memcpy(dst + y * w * 4, t.pixels + static_cast<std::size_t>(y) * t.row_stride,
                        static_cast<std::size_t>(w) * sizeof(vec4));
        out.append(py::make_tuple(t.x0, t.y0, t.x1, t.y1, std::move(pixels)));
    }
    return out;
}

py::tuple render_to_python(Scene& scene, const RenderSettings& settings, const py::object& progress,
                           const py::object& cancel, const py::object& tiles, double tile_interval) {
    if (!(std::isfinite(tile_interval) && tile_interval >= 0.0))
        throw InvalidArgument("tile_interval must be finite and non-negative");
    PollFn poll;
    if (!progress.is_none() || !cancel.is_none()) {
        poll = [&progress, &cancel](double fraction) {
            py::gil_scoped_acquire gil;
            if (!progress.is_none()) progress(fraction);
            return cancel.is_none() || !py::cast<bool>(cancel());
        };
    }
    // Called on this thread from the core's poll, with the GIL released around the render: take it back.
    TileProgress tile_progress;
    tile_progress.interval = tile_interval;
    if (!tiles.is_none()) {
        tile_progress.deliver = [&tiles](std::span<const FinishedTile> finished, std::size_t total) {
            py::gil_scoped_acquire gil;
            tiles(tiles_to_python(finished), total);
        };
    }
    RenderResult r;
    {
        py::gil_scoped_release release;
        r = render(scene, settings, poll, tile_progress);
    }
    const auto h = static_cast<py::ssize_t>(r.height);
    const auto w = static_cast<py::ssize_t>(r.width);
    py::dict passes;
    passes["depth"] = to_numpy<float>(std::move(r.depth), {h, w});
    passes["normal"] = to_numpy<float>(std::move(r.normal), {h, w, 3});
    passes["band"] = to_numpy<std::int32_t>(std::move(r.band), {h, w});
    passes["outline"] = to_numpy<float>(std::move(r.outline), {h, w});
    passes["object"] = to_numpy<std::int32_t>(std::move(r.object), {h, w});
    if (!r.prune.empty()) passes["prune"] = to_numpy<std::int32_t>(std::move(r.prune), {h, w});
    if (!r.lighting.empty()) passes["lighting"] = to_numpy<float>(std::move(r.lighting), {h, w});
    return py::make_tuple(to_numpy<float>(std::move(r.image), {h, w, 4}), passes, stats_dict(r.stats));
}

}  // namespace

PYBIND11_MODULE(_core, m) {
    m.doc() = "Celbound's C++ core: scene, hierarchy, toon shading, outlines";

    static py::exception<Cancelled> cancelled_error(m, "CancelledError", PyExc_RuntimeError);
    py::register_exception_translator([](std::exception_ptr p) {
        try {
            if (p) std::rethrow_exception(p);
        } catch (const Cancelled& e) {
            py::set_error(cancelled_error, e.what());
        } catch (const InvalidArgument& e) {
            py::set_error(PyExc_ValueError, e.what());
        } catch (const OutOfMemory& e) {
            py::set_error(PyExc_MemoryError, e.what());
        }
    });

    py::class_<Scene, std::shared_ptr<Scene>>(m, "Scene")
        .def(py::init<>())
        .def(
            "add_mesh",
            [](Scene& s, const py::object& positions, const py::object& triangles, const py::object& normals,
               const py::object& uvs, const py::object& material_indices, const py::object& colors) {
                MeshData d;
                d.positions = rows_of<vec3>(positions, "positions");
                const auto tri = indices_of(triangles, "triangles", 3, d.positions.size(), "vertex count");
                d.triangles.resize(tri.size() / 3);
                if (!tri.empty()) std::memcpy(d.triangles.data(), tri.data(), tri.size() * sizeof(std::uint32_t));
                if (!normals.is_none()) d.normals = rows_of<vec3>(normals, "normals");
                if (!uvs.is_none()) d.uvs = rows_of<vec2>(uvs, "uvs");
                if (!colors.is_none()) d.colors = rows_of<vec3>(colors, "colors");
                if (!material_indices.is_none())
                    d.material_slots = indices_of(material_indices, "material_indices", 0, 1u << 20, "limit");
                return s.add_mesh(std::move(d));
            },
            py::arg("positions"), py::arg("triangles"), py::arg("normals") = py::none(), py::arg("uvs") = py::none(),
            py::arg("material_indices") = py::none(), py::arg("colors") = py::none())
        .def(
            "add_instance",
            [](Scene& s, std::int64_t mesh, const py::object& transform, std::int64_t object_id,
               const py::object& materials, bool casts_shadows, bool outline, float outline_width,
               const py::object& outline_color, bool holdout) {
                if (mesh < 0 || static_cast<std::size_t>(mesh) >= s.meshes().size())
                    bad("mesh: no mesh with id " + std::to_string(mesh) + " (the scene has " +
                        std::to_string(s.meshes().size()) + ")");
                if (object_id < -1 || object_id > std::numeric_limits<std::int32_t>::max())
                    bad("object_id: must be -1 or a non-negative 32-bit integer");
                std::vector<std::uint32_t> map;
                if (!materials.is_none())
                    map = indices_of(materials, "materials", 0, std::numeric_limits<std::uint32_t>::max(), "limit");
                ObjectOptions options;
                options.casts_shadows = casts_shadows;
                options.holdout = holdout;
                options.outline = outline;
                options.outline_width = outline_width;
                if (!outline_color.is_none()) {
                    options.has_outline_color = true;
                    options.outline_color = to_vec3(outline_color, "outline_color");
                }
                return s.add_instance(static_cast<std::uint32_t>(mesh), to_mat4(transform, "transform"),
                                      static_cast<std::int32_t>(object_id), std::move(map), options);
            },
            py::arg("mesh"), py::arg("transform") = py::none(), py::arg("object_id") = -1,
            py::arg("materials") = py::none(), py::kw_only(), py::arg("casts_shadows") = true,
            py::arg("outline") = true, py::arg("outline_width") = 0.0f, py::arg("outline_color") = py::none(),
            py::arg("holdout") = false)
        .def(
            "add_material",
            [](Scene& s, const py::object& base_color, const py::object& shade_color, int bands,
               const py::object& thresholds, const py::object& texture, bool outline, float outline_width,
               const py::object& outline_color, float softness, float specular_size, float specular_threshold,
               const py::object& specular_color, float rim_width, const py::object& rim_color, bool rim_facing_light,
               const py::object& emission_color, float emission_strength, bool receives_shadows, bool hull,
               float hull_width, bool hull_width_pixels, const py::object& hull_color,
               const std::string& texture_interpolation, const std::string& texture_extension) {
                Material mat;
                mat.base_color = to_vec3(base_color, "base_color");
                mat.shade_color =
                    shade_color.is_none() ? default_shade_color(mat.base_color) : to_vec3(shade_color, "shade_color");
                mat.bands = bands;
                if (!thresholds.is_none()) {
                    auto t = as_array<float>(thresholds, "thresholds", 0);
                    mat.thresholds.assign(t.data(), t.data() + t.size());
                }
                if (!texture.is_none()) {
                    Texture t = texture_of(texture);
                    if (texture_interpolation == "closest") t.interpolation = TextureInterpolation::Closest;
                    else if (texture_interpolation != "linear")
                        bad("texture_interpolation: expected 'linear' or 'closest', got '" + texture_interpolation + "'");
                    if (texture_extension == "extend") t.extension = TextureExtension::Extend;
                    else if (texture_extension == "clip") t.extension = TextureExtension::Clip;
                    else if (texture_extension != "repeat")
                        bad("texture_extension: expected 'repeat', 'extend' or 'clip', got '" + texture_extension + "'");
                    mat.texture = std::make_shared<const Texture>(std::move(t));
                }
                mat.outline = outline;
                mat.outline_width = outline_width;
                if (!outline_color.is_none()) {
                    mat.has_outline_color = true;
                    mat.outline_color = to_vec3(outline_color, "outline_color");
                }
                mat.softness = softness;
                mat.specular_size = specular_size;
                mat.specular_threshold = specular_threshold;
                mat.specular_color = to_vec3(specular_color, "specular_color");
                mat.rim_width = rim_width;
                mat.rim_color = to_vec3(rim_color, "rim_color");
                mat.rim_facing_light = rim_facing_light;
                mat.emission_color = to_vec3(emission_color, "emission_color");
                mat.emission_strength = emission_strength;
                mat.receives_shadows = receives_shadows;
                mat.hull = hull;
                mat.hull_width = hull_width;
                mat.hull_width_pixels = hull_width_pixels;
                mat.hull_color = to_vec3(hull_color, "hull_color");
                return s.add_material(std::move(mat));
            },
            py::arg("base_color") = py::make_tuple(0.8, 0.8, 0.8), py::arg("shade_color") = py::none(),
            py::arg("bands") = 0, py::arg("thresholds") = py::none(), py::arg("texture") = py::none(),
            py::arg("outline") = true, py::arg("outline_width") = 0.0f, py::arg("outline_color") = py::none(),
            py::kw_only(), py::arg("softness") = 0.0f, py::arg("specular_size") = 0.0f,
            py::arg("specular_threshold") = 0.0f, py::arg("specular_color") = py::make_tuple(1.0, 1.0, 1.0),
            py::arg("rim_width") = 0.0f, py::arg("rim_color") = py::make_tuple(1.0, 1.0, 1.0),
            py::arg("rim_facing_light") = false, py::arg("emission_color") = py::make_tuple(0.0, 0.0, 0.0),
            py::arg("emission_strength") = 0.0f, py::arg("receives_shadows") = true, py::arg("hull") = false,
            py::arg("hull_width") = 0.02f, py::arg("hull_width_pixels") = false,
            py::arg("hull_color") = py::make_tuple(0.0, 0.0, 0.0), py::arg("texture_interpolation") = "linear",
            py::arg("texture_extension") = "repeat")
        .def(
            "_add_light",
            [](Scene& s, const std::string& type, const py::object& color, float energy, const py::object& position,
               const py::object& direction, float angle, float radius, float spot_size, float spot_blend,
               const std::string& shape, float size, float size_y, const py::object& axis_x, bool cast_shadows) {
                Light l;
                l.type = parse_enum<LightType>(type, "type",
                                               {{"sun", LightType::Sun},
                                                {"point", LightType::Point},
                                                {"spot", LightType::Spot},
                                                {"area", LightType::Area}});
                l.color = to_vec3(color, "color");
                l.energy = energy;
                l.position = to_vec3(position, "position");
                l.direction = to_vec3(direction, "direction");
                l.angle = angle;
                l.radius = radius;
                l.spot_size = spot_size;
                l.spot_blend = spot_blend;
                l.shape = parse_enum<AreaShape>(shape, "shape",
                                                {{"square", AreaShape::Square},
                                                 {"rectangle", AreaShape::Rectangle},
                                                 {"disk", AreaShape::Disk},
                                                 {"ellipse", AreaShape::Ellipse}});
                l.size_x = size;
                l.size_y = size_y;
                l.axis_x = to_vec3(axis_x, "axis_x");
                l.cast_shadows = cast_shadows;
                return s.add_light(l);
            },
            py::arg("type"), py::arg("color"), py::arg("energy"), py::arg("position"), py::arg("direction"),
            py::arg("angle"), py::arg("radius"), py::arg("spot_size"), py::arg("spot_blend"), py::arg("shape"),
            py::arg("size"), py::arg("size_y"), py::arg("axis_x"),
            py::arg("cast_shadows"))
        .def(
            "indirect_light",
            [](Scene& s, const py::handle& positions, const py::handle& normals) {
                auto p = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(positions);
                auto n = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(normals);
                if (!p || !n || p.ndim() != 2 || p.shape(1) != 3 || n.ndim() != 2 || n.shape(1) != 3 ||
                    p.shape(0) != n.shape(0))
                    bad("indirect_light: expected positions and normals as (N, 3) arrays of the same N");
                py::array_t<float> out(p.shape(0));
                std::lock_guard lock(s.indirect_mutex());
                const IrradianceCache& cache = s.indirect_cache();
                const float* pp = p.data();
                const float* nn = n.data();
                float* o = out.mutable_data();
                for (py::ssize_t i = 0; i < p.shape(0); ++i)
                    o[i] = cache.evaluate(vec3(pp[3 * i], pp[3 * i + 1], pp[3 * i + 2]),
                                          vec3(nn[3 * i], nn[3 * i + 1], nn[3 * i + 2]));
                return out;
            },
            py::arg("positions"), py::arg("normals"),
            "The cached one-bounce indirect term L_indirect at world positions with shading normals, as the last "
            "render with indirect='cache' built it (0 everywhere before one).")
        .def(
            "add_irradiance_volume",
            [](Scene& s, const py::object& lo, const py::object& hi, const py::object& resolution) {
                const auto r = resolution.cast<std::vector<int>>();
                if (r.size() != 3) bad("add_irradiance_volume: resolution must be (nx, ny, nz)");
                return s.add_irradiance_volume(
                    IrradianceVolume{Bounds3{to_vec3(lo, "lo"), to_vec3(hi, "hi")}, glm::ivec3(r[0], r[1], r[2])});
            },
            py::arg("lo"), py::arg("hi"), py::arg("resolution"),
            "Where the indirect-light cache places a grid of probes (a Blender Irradiance Volume): the world box "
            "lo..hi and the probe count along each axis. Finer volumes take priority over the automatic grids.")
        .def(
            "set_world",
            [](Scene& s, const py::object& color, float strength, bool transparent) {
                s.set_world(World{to_vec3(color, "color"), strength, transparent});
            },
            py::arg("color") = py::make_tuple(0.05, 0.05, 0.05), py::arg("strength") = 1.0f,
            py::arg("transparent") = false)
        .def(
            "_set_camera",
            [](Scene& s, const std::string& type, const py::object& transform, float lens, float sensor_width,
               float sensor_height, const std::string& sensor_fit, float shift_x, float shift_y, float ortho_scale,
               float clip_start, float clip_end, float pixel_aspect) {
                Camera c;
                c.type = parse_enum<ProjectionType>(type, "type",
                                                    {{"perspective", ProjectionType::Perspective},
                                                     {"persp", ProjectionType::Perspective},
                                                     {"orthographic", ProjectionType::Orthographic},
                                                     {"ortho", ProjectionType::Orthographic}});
                c.camera_to_world = to_mat4(transform, "transform");
                c.lens = lens;
                c.sensor_width = sensor_width;
                c.sensor_height = sensor_height;
                c.sensor_fit = parse_enum<SensorFit>(sensor_fit, "sensor_fit",
                                                     {{"auto", SensorFit::Auto},
                                                      {"horizontal", SensorFit::Horizontal},
                                                      {"vertical", SensorFit::Vertical}});
                c.shift_x = shift_x;
                c.shift_y = shift_y;
                c.ortho_scale = ortho_scale;
                c.clip_start = clip_start;
                c.clip_end = clip_end;
                c.pixel_aspect = pixel_aspect;
                s.set_camera(c);
            },
            py::arg("type"), py::arg("transform"), py::arg("lens"), py::arg("sensor_width"), py::arg("sensor_height"),
            py::arg("sensor_fit"), py::arg("shift_x"), py::arg("shift_y"), py::arg("ortho_scale"),
            py::arg("clip_start"), py::arg("clip_end"), py::arg("pixel_aspect"))
        .def(
            "set_camera_matrices",
            [](Scene& s, const py::object& view, const py::object& projection) {
                Camera c;
                c.type = ProjectionType::Matrices;
                c.view = to_mat4(view, "view");
                c.projection = to_mat4(projection, "projection");
                s.set_camera(c);
            },
            py::arg("view"), py::arg("projection"))
        .def_property_readonly("mesh_count", [](const Scene& s) { return s.meshes().size(); })
        .def_property_readonly("instance_count", [](const Scene& s) { return s.instances().size(); })
        .def_property_readonly("material_count", [](const Scene& s) { return s.materials().size(); })
        .def_property_readonly("light_count", [](const Scene& s) { return s.lights().size(); })
        .def_property_readonly("triangle_count", [](const Scene& s) { return s.triangle_count(); });

    py::class_<RenderSettings>(m, "RenderSettings")
        .def(py::init([](const py::kwargs& kwargs) {
            RenderSettings s;
            for (const auto& [key, value] : kwargs) set_setting(s, py::cast<std::string>(key), value);
            return s;
        }))
        .def("__getattr__", [](const RenderSettings& s, const std::string& key) { return get_setting(s, key); })
        .def("__setattr__", [](RenderSettings& s, const std::string& key, const py::object& value) {
            set_setting(s, key, value);
        })
        .def("__dir__", [](const RenderSettings&) {
            py::list names;
            for (const char* n : kSettingNames) names.append(n);
            return names;
        })
        .def("to_dict", [](const RenderSettings& s) {
            py::dict d;
            for (const char* n : kSettingNames) d[n] = get_setting(s, n);
            return d;
        })
        .def("__repr__", [](const RenderSettings& s) {
            std::string out = "RenderSettings(";
            bool first = true;
            for (const char* n : kSettingNames) {
                if (!first) out += ", ";
                out += n;
                out += "=";
                out += std::string(py::repr(get_setting(s, n)));
                first = false;
            }
            return out + ")";
        });

    m.def("_render", &render_to_python, py::arg("scene"), py::arg("settings"), py::arg("progress") = py::none(),
          py::arg("cancel") = py::none(), py::arg("tiles") = py::none(), py::arg("tile_interval") = 0.1);
}
