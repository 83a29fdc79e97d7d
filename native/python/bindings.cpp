// Longer than 400 lines: the only file with pybind11, by design: every class and function of the module.
// The Python module celbound._core: numpy in, numpy out. The only file that includes pybind11.
#include "celbound/errors.hpp"
#include "celbound/frame_caches.hpp"
#include "celbound/render.hpp"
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
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace py = pybind11;
using namespace celbound;

namespace {

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return s;
}

[[noreturn]] void bad(const std::string& message) { throw InvalidArgument(message); }

// The Python Scene: the core's scene with what its renders keep for the next ones (the prune pass's node
// results and the irradiance cache), as the render call takes them.
struct BoundScene : Scene {
    FrameCaches caches;
    // The threads that are rendering this scene now, one entry per render in flight. Read and written only
    // with the GIL held (render_to_python changes it before it releases the GIL and after it takes it back),
    // so an edit, which runs with the GIL, never overlaps the start or the end of a render.
    std::vector<std::thread::id> rendering;
};

bool rendering_on_this_thread(const BoundScene& s) {
    return std::find(s.rendering.begin(), s.rendering.end(), std::this_thread::get_id()) != s.rendering.end();
}

// A render reads the scene without a lock while the GIL is released, and its caches take the scene's content
// version as their key: an edit while it runs (from its progress, cancel or tiles callback, or from another
// Python thread) could free what its workers read, or leave caches built from the old content under the new
// version. Refused instead.
void refuse_while_rendering(const BoundScene& s, const char* what) {
    if (!s.rendering.empty())
        throw std::runtime_error(std::string(what) +
                                 ": the scene is being rendered; edit it before or after the render, not "
                                 "during it (from a callback or another thread)");
}

// The render holds the scene's cache locks on this thread while it calls the callbacks: a second render of
// the scene, or a look-up of its indirect cache, from one of them would wait for itself.
void refuse_reentry(const BoundScene& s, const char* what) {
    if (rendering_on_this_thread(s))
        throw std::runtime_error(std::string(what) +
                                 ": the scene is being rendered on this thread (this is a progress, cancel or "
                                 "tiles callback of its render)");
}

struct RenderingMark {
    BoundScene& scene;
    explicit RenderingMark(BoundScene& s) : scene(s) { scene.rendering.push_back(std::this_thread::get_id()); }
    ~RenderingMark() {  // with the GIL held: py::gil_scoped_release's scope has ended before
        auto it = std::find(scene.rendering.begin(), scene.rendering.end(), std::this_thread::get_id());
        if (it != scene.rendering.end()) scene.rendering.erase(it);
    }
    RenderingMark(const RenderingMark&) = delete;
    RenderingMark& operator=(const RenderingMark&) = delete;
};

template <class T>
using CArray = py::array_t<T, py::array::c_style | py::array::forcecast>;

// `raw` as a C-ordered array of T: a MemoryError of the copy reaches Python as itself, any other failure
// as an InvalidArgument naming the argument (array_t::ensure would hand back a null array instead).
template <class T>
CArray<T> converted(const py::array& raw, const std::string& name) {
    try {
        return CArray<T>(raw);
    } catch (py::error_already_set& e) {
        if (e.matches(PyExc_MemoryError)) throw;
        bad(name + ": cannot convert to the required type");
    }
}

// Converts any array-like to a C-ordered array of T with `columns` columns (0: one-dimensional), naming
// the argument in every error.
template <class T>
CArray<T> as_array(const py::handle& obj, const char* name, int columns) {
    py::array raw;
    try {
        raw = py::array::ensure(obj);
    } catch (const py::error_already_set&) {
    }
    if (!raw) bad(std::string(name) + ": expected an array");
    if (columns > 0 && raw.ndim() == 1 && raw.size() == 0)  // [] : no rows
        raw = raw.attr("reshape")(0, columns).cast<py::array>();
    const char kind = raw.dtype().kind();
    if (kind != 'f' && kind != 'i' && kind != 'u' && kind != 'b')
        bad(std::string(name) + ": expected a numeric array, got dtype " + std::string(py::str(raw.dtype())));
    if constexpr (std::is_integral_v<T>) {
        // (an empty one of any numeric dtype: np.asarray([]) is float64)
        if (kind == 'f' && raw.size() > 0)
            bad(std::string(name) + ": expected an integer array, got dtype " + std::string(py::str(raw.dtype())));
        if (kind == 'u' && raw.itemsize() == 8 && raw.size() > 0 &&
            py::cast<std::uint64_t>(raw.attr("max")()) > static_cast<std::uint64_t>(INT64_MAX))
            bad(std::string(name) + ": values must be below 2**63");
    }
    auto arr = converted<T>(raw, name);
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

// The value whose name is `value` (case-insensitive) among `options`, pairs of (name, value); a ValueError
// naming the known ones otherwise.
template <class E, class Options>
E parse_choice(const std::string& value, const char* name, const Options& options) {
    const std::string v = lower(value);
    std::string known;
    for (const auto& [key, e] : options) {
        if (v == key) return static_cast<E>(e);
        if (!known.empty()) known += ", ";
        known += key;
    }
    bad(std::string(name) + ": unknown value '" + value + "' (expected one of " + known + ")");
}

template <class E>
E parse_enum(const std::string& value, const char* name, std::initializer_list<std::pair<const char*, E>> options) {
    return parse_choice<E>(value, name, options);
}

// Hands a pass's buffer to numpy without copying; the capsule owns it from then on, and when numpy frees
// the array, gives it back to the scene's spare buffers for its next renders (while the scene lives).
template <class Scalar, class T>
py::array to_numpy(PixelVector<T>&& values, std::vector<py::ssize_t> shape, std::weak_ptr<SpareBuffers> spares) {
    struct Owner {
        PixelVector<T> values;
        std::weak_ptr<SpareBuffers> spares;
        ~Owner() {
            if (auto to = spares.lock()) to->give(std::move(values));
        }
    };
    auto owner = std::make_unique<Owner>();
    owner->values = std::move(values);
    owner->spares = std::move(spares);
    auto* data = reinterpret_cast<Scalar*>(owner->values.data());
    py::capsule capsule(owner.get(), [](void* p) { std::unique_ptr<Owner>(static_cast<Owner*>(p)); });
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
    auto arr = converted<float>(raw, "texture");
    const auto h = static_cast<int>(arr.shape(0));
    const auto w = static_cast<int>(arr.shape(1));
    const auto c = static_cast<int>(arr.shape(2));
    std::vector<vec4> texels(static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
    const float* src = arr.data();
    for (std::size_t i = 0; i < texels.size(); ++i)
        texels[i] = vec4(src[i * c], src[i * c + 1], src[i * c + 2], c == 4 ? src[i * c + 3] : 1.0f);
    return make_texture(w, h, std::move(texels));
}

// A colour as Python shows it: a tuple of three floats (in double, as the literals it replaces were).
py::tuple rgb(const vec3& c) { return py::make_tuple(c.x, c.y, c.z); }

const Material kMaterial{};

// Scene.add_material's defaults (material.hpp's), for the Python side and the add-on to read instead of
// repeating the numbers; shade_color is default_shade_color(base_color).
py::dict material_defaults() {
    const Material& m = kMaterial;
    py::dict d;
    d["base_color"] = rgb(m.base_color);
    d["shade_color"] = rgb(default_shade_color(m.base_color));
    d["bands"] = m.bands;
    d["outline"] = m.outline;
    d["outline_width"] = m.outline_width;
    d["softness"] = m.softness;
    d["specular_size"] = m.specular_size;
    d["specular_threshold"] = m.specular_threshold;
    d["specular_color"] = rgb(m.specular_color);
    d["rim_width"] = m.rim_width;
    d["rim_color"] = rgb(m.rim_color);
    d["rim_facing_light"] = m.rim_facing_light;
    d["emission_color"] = rgb(m.emission_color);
    d["emission_strength"] = m.emission_strength;
    d["receives_shadows"] = m.receives_shadows;
    d["hull"] = m.hull;
    d["hull_width"] = m.hull_width;
    d["hull_width_pixels"] = m.hull_width_pixels;
    d["hull_color"] = rgb(m.hull_color);
    d["alpha"] = m.alpha;
    d["alpha_mode"] = "opaque";
    d["alpha_threshold"] = m.alpha_threshold;
    d["backface_culling"] = m.backface_culling;
    d["normal_strength"] = m.normal_strength;
    d["normal_strength_world"] = m.normal_strength_world;
    return d;
}

// The statistics dict: one row per key, in the order Python sees them.
struct StatRow {
    const char* name;
    py::object (*get)(const RenderStats&);
};

template <auto Member>
constexpr StatRow stat(const char* name) {
    return {name, [](const RenderStats& s) { return py::cast(s.*Member); }};
}

double percent(std::size_t part, std::size_t whole) {
    return whole ? 100.0 * static_cast<double>(part) / static_cast<double>(whole) : 0.0;
}

using RS = RenderStats;
const StatRow kStats[] = {
    stat<&RS::time_build>("time_build"),
    stat<&RS::time_hierarchy>("time_hierarchy"),
    stat<&RS::time_visibility>("time_visibility"),
    stat<&RS::time_raster>("time_raster"),
    stat<&RS::raster_triangles>("raster_triangles"),
    stat<&RS::pixels_raster_fallback>("pixels_raster_fallback"),
    stat<&RS::time_shading>("time_shading"),
    stat<&RS::time_outline>("time_outline"),
    stat<&RS::time_hull>("time_hull"),
    stat<&RS::hull_triangles>("hull_triangles"),
    stat<&RS::time_antialias>("time_antialias"),
    stat<&RS::time_indirect>("time_indirect"),
    stat<&RS::indirect_reused>("indirect_reused"),
    stat<&RS::indirect_grids>("indirect_grids"),
    stat<&RS::indirect_probes>("indirect_probes"),
    stat<&RS::indirect_probes_invalid>("indirect_probes_invalid"),
    stat<&RS::indirect_rays>("indirect_rays"),
    stat<&RS::indirect_memory_bytes>("indirect_memory_bytes"),
    stat<&RS::pixels_antialiased>("pixels_antialiased"),
    stat<&RS::rays_antialias>("rays_antialias"),
    stat<&RS::time_total>("time_total"),
    stat<&RS::rays_primary>("rays_primary"),
    stat<&RS::tiles_total>("tiles_total"),
    stat<&RS::tiles_culled>("tiles_culled"),
    stat<&RS::pixels_culled>("pixels_culled"),
    stat<&RS::rays_shadow>("rays_shadow"),
    stat<&RS::rays_bounce>("rays_bounce"),
    stat<&RS::shading_invocations>("shading_invocations"),
    stat<&RS::triangles>("triangles"),
    stat<&RS::triangles_instanced>("triangles_instanced"),
    stat<&RS::triangles_degenerate>("triangles_degenerate"),
    stat<&RS::bvh_nodes>("bvh_nodes"),
    stat<&RS::memory_bytes>("memory_bytes"),
    stat<&RS::threads>("threads"),
    stat<&RS::tau>("tau"),
    stat<&RS::memory_hierarchy_bytes>("memory_hierarchy_bytes"),
    stat<&RS::time_prune>("time_prune"),
    stat<&RS::nodes_total>("nodes_total"),
    stat<&RS::nodes_visited>("nodes_visited"),
    stat<&RS::nodes_pruned>("nodes_pruned"),
    stat<&RS::nodes_evaluated>("nodes_evaluated"),
    stat<&RS::nodes_reused>("nodes_reused"),
    stat<&RS::nodes_proven_lit>("nodes_proven_lit"),
    stat<&RS::nodes_proven_shadowed>("nodes_proven_shadowed"),
    stat<&RS::shaft_tests>("shaft_tests"),
    stat<&RS::time_shaft>("time_shaft"),
    stat<&RS::pixels_proof_slack>("pixels_proof_slack"),
    stat<&RS::pixels_proven_visibility>("pixels_proven_visibility"),
    {"pruned_node_percent", [](const RS& s) { return py::cast(percent(s.nodes_pruned, s.nodes_visited)); }},
    stat<&RS::pixels_shaded>("pixels_shaded"),
    stat<&RS::pixels_pruned>("pixels_pruned"),
    {"pruned_pixel_percent", [](const RS& s) { return py::cast(percent(s.pixels_pruned, s.pixels_shaded)); }},
    stat<&RS::pixels_no_rays>("pixels_no_rays"),
    stat<&RS::pixels_shadow_rays>("pixels_shadow_rays"),
    stat<&RS::pixels_bounce_rays>("pixels_bounce_rays"),
    stat<&RS::shadow_rays_skipped>("shadow_rays_skipped"),
    stat<&RS::bounce_samples_skipped>("bounce_samples_skipped"),
    stat<&RS::indirect_lookups_saved>("indirect_lookups_saved"),
    stat<&RS::paper_pixels_differing>("paper_pixels_differing"),
    stat<&RS::outline_tests_reduced>("outline_tests_reduced"),
    stat<&RS::pruning_suspended>("pruning_suspended"),
};

py::dict stats_dict(const RenderStats& s) {
    py::dict d;
    for (const StatRow& row : kStats) d[row.name] = row.get(s);
    return d;
}

// The settings as Python sees them (flat attributes, strings for enums): one row per setting, in the
// order of repr and to_dict, from which the constructor's keywords, attribute access, to_dict, repr and
// dir() are all made.
struct SettingRow {
    const char* name;
    void (*set)(RenderSettings&, const py::handle&, const char* name);
    py::object (*get)(const RenderSettings&);
};

// A setting held as it is shown: `Field` is a generic lambda giving the member of a (const) RenderSettings.
template <auto Field>
constexpr SettingRow plain(const char* name) {
    return {name,
            [](RenderSettings& s, const py::handle& v, const char*) {
                auto& field = Field(s);
                field = v.cast<std::remove_reference_t<decltype(field)>>();
            },
            [](const RenderSettings& s) { return py::cast(Field(s)); }};
}

template <class E>
struct EnumName {
    const char* name;
    E value;
};

template <class E, std::size_t N>
E parse_named(const std::string& value, const char* name, const EnumName<E> (&options)[N]) {
    return parse_choice<E>(value, name, options);
}

// An enum shown as one of the strings of `Names`.
template <auto Field, const auto& Names>
constexpr SettingRow enumerated(const char* name) {
    return {name,
            [](RenderSettings& s, const py::handle& v, const char* key) {
                Field(s) = parse_named(v.cast<std::string>(), key, Names);
            },
            [](const RenderSettings& s) -> py::object {
                for (const auto& option : Names)
                    if (option.value == Field(s)) return py::str(option.name);
                return py::none();
            }};
}

constexpr EnumName<Quantizer> kQuantizers[] = {{"uniform", Quantizer::Uniform}, {"tau", Quantizer::Tau}};
constexpr EnumName<PruningMode> kPruningModes[] = {
    {"off", PruningMode::Off}, {"exact", PruningMode::Exact}, {"paper", PruningMode::Paper}};
constexpr EnumName<HierarchyKind> kHierarchies[] = {{"bvh", HierarchyKind::Bvh}, {"octree", HierarchyKind::Octree}};
constexpr EnumName<QueueOrder> kQueueOrders[] = {{"depth_first", QueueOrder::DepthFirst},
                                                 {"best_first", QueueOrder::BestFirst}};
constexpr EnumName<IndirectEstimator> kEstimators[] = {{"cache", IndirectEstimator::Cache},
                                                       {"path", IndirectEstimator::Path}};
constexpr EnumName<Visibility> kVisibilities[] = {{"rays", Visibility::Rays}, {"raster", Visibility::Raster}};

#define CELBOUND_FIELD(path) [](auto& s) -> auto& { return s.path; }

const SettingRow kSettings[] = {
    plain<CELBOUND_FIELD(width)>("width"),
    plain<CELBOUND_FIELD(height)>("height"),
    plain<CELBOUND_FIELD(bands)>("bands"),
    enumerated<CELBOUND_FIELD(quantizer), kQuantizers>("quantizer"),
    {"tau",
     [](RenderSettings& s, const py::handle& v, const char*) {
         if (py::isinstance<py::str>(v)) {
             if (lower(v.cast<std::string>()) != "auto") bad("tau: expected a number or 'auto'");
             s.tau_auto = true;
         } else {
             s.tau = v.cast<float>();
             s.tau_auto = false;
         }
     },
     [](const RenderSettings& s) { return s.tau_auto ? py::object(py::str("auto")) : py::object(py::float_(s.tau)); }},
    plain<CELBOUND_FIELD(shadows)>("shadows"),
    plain<CELBOUND_FIELD(bounces)>("bounces"),
    plain<CELBOUND_FIELD(bounce_samples)>("bounce_samples"),
    enumerated<CELBOUND_FIELD(indirect), kEstimators>("indirect"),
    plain<CELBOUND_FIELD(indirect_resolution)>("indirect_resolution"),
    plain<CELBOUND_FIELD(indirect_rays)>("indirect_rays"),
    plain<CELBOUND_FIELD(threads)>("threads"),
    plain<CELBOUND_FIELD(seed)>("seed"),
    plain<CELBOUND_FIELD(tile_size)>("tile_size"),
    plain<CELBOUND_FIELD(packets)>("packets"),
    enumerated<CELBOUND_FIELD(visibility), kVisibilities>("visibility"),
    plain<CELBOUND_FIELD(prove_visibility)>("prove_visibility"),
    plain<CELBOUND_FIELD(outline.enabled)>("outline"),
    plain<CELBOUND_FIELD(outline.width)>("outline_width"),
    plain<CELBOUND_FIELD(outline.width_relative)>("outline_width_relative"),
    {"outline_color", [](RenderSettings& s, const py::handle& v, const char*) { s.outline.color = to_vec3(v, "outline_color"); },
     [](const RenderSettings& s) -> py::object {
         return py::make_tuple(s.outline.color.x, s.outline.color.y, s.outline.color.z);
     }},
    plain<CELBOUND_FIELD(outline.depth)>("outline_depth"),
    plain<CELBOUND_FIELD(outline.depth_threshold)>("outline_depth_threshold"),
    plain<CELBOUND_FIELD(outline.normal)>("outline_normal"),
    plain<CELBOUND_FIELD(outline.normal_angle)>("outline_angle"),
    plain<CELBOUND_FIELD(outline.object)>("outline_object"),
    plain<CELBOUND_FIELD(outline.material)>("outline_material"),
    plain<CELBOUND_FIELD(outline.silhouette)>("outline_silhouette"),
    plain<CELBOUND_FIELD(outline.reference_height)>("outline_reference_height"),
    plain<CELBOUND_FIELD(outline.falloff_start)>("outline_falloff_start"),
    plain<CELBOUND_FIELD(outline.falloff_end)>("outline_falloff_end"),
    plain<CELBOUND_FIELD(outline.falloff_min)>("outline_falloff_min"),
    plain<CELBOUND_FIELD(per_light_bands)>("per_light_bands"),
    plain<CELBOUND_FIELD(lighting_pass)>("lighting_pass"),
    plain<CELBOUND_FIELD(hull)>("hull"),
    plain<CELBOUND_FIELD(antialias)>("antialias"),
    enumerated<CELBOUND_FIELD(prune.mode), kPruningModes>("pruning"),
    enumerated<CELBOUND_FIELD(prune.hierarchy.kind), kHierarchies>("hierarchy"),
    enumerated<CELBOUND_FIELD(prune.order), kQueueOrders>("prune_order"),
    plain<CELBOUND_FIELD(prune.cone_split)>("bvh_cone_split"),
    plain<CELBOUND_FIELD(prune.hierarchy.octree_max_depth)>("octree_max_depth"),
    {"octree_min_primitives",
     [](RenderSettings& s, const py::handle& v, const char*) {
         const int n = v.cast<int>();
         if (n < 1) bad("octree_min_primitives: must be at least 1");
         s.prune.hierarchy.octree_min_primitives = static_cast<std::uint32_t>(n);
     },
     [](const RenderSettings& s) { return py::cast(s.prune.hierarchy.octree_min_primitives); }},
    plain<CELBOUND_FIELD(prune.paper_verify)>("paper_verify"),
    {"region",
     [](RenderSettings& s, const py::handle& v, const char*) {
         if (v.is_none()) {
             s.region_x0 = s.region_y0 = 0;
             s.region_x1 = s.region_y1 = -1;
             return;
         }
         const auto r = v.cast<std::vector<int>>();
         if (r.size() != 4) bad("region: expected (x0, y0, x1, y1) in pixels");
         if (r[0] < 0 || r[1] < 0 || r[2] < 0 || r[3] < 0) bad("region: pixel coordinates must be non-negative");
         s.region_x0 = r[0];
         s.region_y0 = r[1];
         s.region_x1 = r[2];
         s.region_y1 = r[3];
     },
     [](const RenderSettings& s) -> py::object {
         if (s.region_x0 == 0 && s.region_y0 == 0 && s.region_x1 < 0 && s.region_y1 < 0) return py::none();
         return py::make_tuple(s.region_x0, s.region_y0, s.region_x1 < 0 ? s.width : s.region_x1,
                               s.region_y1 < 0 ? s.height : s.region_y1);
     }},
};

#undef CELBOUND_FIELD

py::dict settings_dict(const RenderSettings& s) {
    py::dict d;
    for (const SettingRow& row : kSettings) d[row.name] = row.get(s);
    return d;
}

const SettingRow* setting_row(const std::string& key) {
    for (const SettingRow& row : kSettings)
        if (key == row.name) return &row;
    return nullptr;
}

void set_setting(RenderSettings& s, const std::string& key, const py::handle& value) {
    const SettingRow* row = setting_row(key);
    if (!row) throw py::type_error("RenderSettings: unknown setting '" + key + "'");
    try {
        row->set(s, value, row->name);
    } catch (const py::cast_error&) {
        // pybind11's own message names neither the setting nor the value ("Unable to cast Python instance
        // of type <class 'float'> to C++ type '?'", a RuntimeError): say which, as every other bad setting.
        throw py::type_error("RenderSettings." + key + ": cannot take " + std::string(py::repr(value)) +
                             " (wrong type, or an integer out of range)");
    }
}

py::object get_setting(const RenderSettings& s, const std::string& key) {
    const SettingRow* row = setting_row(key);
    if (!row) throw py::attribute_error("RenderSettings has no setting '" + key + "'");
    return row->get(s);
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

py::tuple render_to_python(BoundScene& scene, const RenderSettings& settings, const py::object& progress,
                           const py::object& cancel, const py::object& tiles, double tile_interval) {
    if (!(std::isfinite(tile_interval) && tile_interval >= 0.0))
        throw InvalidArgument("tile_interval must be finite and non-negative");
    PollFn poll;
    if (!progress.is_none() || !cancel.is_none()) {
        poll = [&progress, &cancel](double fraction) {
            py::gil_scoped_acquire gil;
            if (!progress.is_none()) progress(fraction);
            return cancel.is_none() || !static_cast<bool>(py::bool_(cancel()));  // Python truthiness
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
    refuse_reentry(scene, "render");
    // The settings as they are now: a callback or another thread may change the Python object meanwhile.
    const RenderSettings frozen = settings;
    RenderResult r;
    {
        RenderingMark mark(scene);
        py::gil_scoped_release release;
        r = render(scene, frozen, scene.caches, poll, tile_progress);
    }
    const auto h = static_cast<py::ssize_t>(r.height);
    const auto w = static_cast<py::ssize_t>(r.width);
    const std::weak_ptr<SpareBuffers> spares = scene.caches.buffers_handle();
    py::dict passes;
    passes["depth"] = to_numpy<float>(std::move(r.depth), {h, w}, spares);
    passes["normal"] = to_numpy<float>(std::move(r.normal), {h, w, 3}, spares);
    passes["band"] = to_numpy<std::int32_t>(std::move(r.band), {h, w}, spares);
    passes["outline"] = to_numpy<float>(std::move(r.outline), {h, w}, spares);
    passes["object"] = to_numpy<std::int32_t>(std::move(r.object), {h, w}, spares);
    if (!r.prune.empty()) passes["prune"] = to_numpy<std::int32_t>(std::move(r.prune), {h, w}, spares);
    if (!r.lighting.empty()) passes["lighting"] = to_numpy<float>(std::move(r.lighting), {h, w}, spares);
    return py::make_tuple(to_numpy<float>(std::move(r.image), {h, w, 4}, spares), passes, stats_dict(r.stats));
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

    py::class_<BoundScene, std::shared_ptr<BoundScene>>(m, "Scene")
        .def(py::init<>())
        .def(
            "add_mesh",
            [](BoundScene& s, const py::object& positions, const py::object& triangles, const py::object& normals,
               const py::object& uvs, const py::object& material_indices, const py::object& colors,
               const py::object& tangents) {
                refuse_while_rendering(s, "add_mesh");
                MeshData d;
                d.positions = rows_of<vec3>(positions, "positions");
                const auto tri = indices_of(triangles, "triangles", 3, d.positions.size(), "vertex count");
                d.triangles.resize(tri.size() / 3);
                if (!tri.empty()) std::memcpy(d.triangles.data(), tri.data(), tri.size() * sizeof(std::uint32_t));
                if (!normals.is_none()) d.normals = rows_of<vec3>(normals, "normals");
                if (!uvs.is_none()) d.uvs = rows_of<vec2>(uvs, "uvs");
                if (!colors.is_none()) d.colors = rows_of<vec3>(colors, "colors");
                if (!tangents.is_none()) d.tangents = rows_of<vec4>(tangents, "tangents");
                if (!material_indices.is_none())
                    d.material_slots = indices_of(material_indices, "material_indices", 0, 1u << 20, "limit");
                return s.add_mesh(std::move(d));
            },
            py::arg("positions"), py::arg("triangles"), py::arg("normals") = py::none(), py::arg("uvs") = py::none(),
            py::arg("material_indices") = py::none(), py::arg("colors") = py::none(), py::arg("tangents") = py::none())
        .def(
            "add_instance",
            [](BoundScene& s, std::int64_t mesh, const py::object& transform, std::int64_t object_id,
               const py::object& materials, bool casts_shadows, bool outline, float outline_width,
               const py::object& outline_color, bool holdout, bool camera_visible) {
                refuse_while_rendering(s, "add_instance");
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
                options.camera_visible = camera_visible;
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
            py::arg("holdout") = false, py::arg("camera_visible") = true)
        .def(
            "set_instance_transform",
            [](BoundScene& s, std::int64_t instance, const py::object& transform) {
                refuse_while_rendering(s, "set_instance_transform");
                if (instance < 0 || static_cast<std::size_t>(instance) >= s.instances().size())
                    bad("instance: no instance with id " + std::to_string(instance) + " (the scene has " +
                        std::to_string(s.instances().size()) + ")");
                s.set_instance_transform(static_cast<std::uint32_t>(instance), to_mat4(transform, "transform"));
            },
            py::arg("instance"), py::arg("transform"),
            "Moves an instance (its object-to-world matrix, row-major). The next render rebuilds only the top "
            "level of the BVH and renders exactly as a scene built with the instance there.")
        .def(
            "set_instance_mesh",
            [](BoundScene& s, std::int64_t instance, std::int64_t mesh) {
                refuse_while_rendering(s, "set_instance_mesh");
                if (instance < 0 || static_cast<std::size_t>(instance) >= s.instances().size())
                    bad("instance: no instance with id " + std::to_string(instance) + " (the scene has " +
                        std::to_string(s.instances().size()) + ")");
                if (mesh < 0 || static_cast<std::size_t>(mesh) >= s.meshes().size())
                    bad("mesh: no mesh with id " + std::to_string(mesh) + " (the scene has " +
                        std::to_string(s.meshes().size()) + ")");
                s.set_instance_mesh(static_cast<std::uint32_t>(instance), static_cast<std::uint32_t>(mesh));
            },
            py::arg("instance"), py::arg("mesh"),
            "Gives an instance another mesh (add_mesh's id): the next render rebuilds only the top level of the "
            "BVH and renders exactly as a scene built with that mesh there.")
        .def(
            "add_material",
            [](BoundScene& s, const py::object& base_color, const py::object& shade_color, int bands,
               const py::object& thresholds, const py::object& texture, bool outline, float outline_width,
               const py::object& outline_color, float softness, float specular_size, float specular_threshold,
               const py::object& specular_color, float rim_width, const py::object& rim_color, bool rim_facing_light,
               const py::object& emission_color, float emission_strength, bool receives_shadows, bool hull,
               float hull_width, bool hull_width_pixels, const py::object& hull_color,
               const std::string& texture_interpolation, const std::string& texture_extension, float alpha,
               const std::string& alpha_mode, float alpha_threshold, const py::object& texture_transform,
               const py::object& band_colors, bool backface_culling, const py::object& emission_texture,
               const py::object& normal_texture, float normal_strength, bool normal_strength_world) {
                refuse_while_rendering(s, "add_material");
                Material mat;
                mat.alpha = alpha;
                mat.alpha_threshold = alpha_threshold;
                mat.backface_culling = backface_culling;
                if (alpha_mode == "clip") mat.alpha_mode = AlphaMode::Clip;
                else if (alpha_mode == "hashed") mat.alpha_mode = AlphaMode::Hashed;
                else if (alpha_mode == "blend") mat.alpha_mode = AlphaMode::Blend;
                else if (alpha_mode != "opaque")
                    bad("alpha_mode: expected 'opaque', 'clip', 'hashed' or 'blend', got '" + alpha_mode + "'");
                mat.base_color = to_vec3(base_color, "base_color");
                mat.shade_color =
                    shade_color.is_none() ? default_shade_color(mat.base_color) : to_vec3(shade_color, "shade_color");
                mat.bands = bands;
                if (!thresholds.is_none()) {
                    auto t = as_array<float>(thresholds, "thresholds", 0);
                    mat.thresholds.assign(t.data(), t.data() + t.size());
                }
                if (!band_colors.is_none()) mat.band_colors = rows_of<vec3>(band_colors, "band_colors");
                // Every texture is sampled alike: texture_interpolation, texture_extension, texture_transform.
                // (checked with or without a texture: a misspelt name is an error, not ignored)
                if (texture_interpolation != "linear" && texture_interpolation != "closest")
                    bad("texture_interpolation: expected 'linear' or 'closest', got '" + texture_interpolation + "'");
                if (texture_extension != "repeat" && texture_extension != "extend" && texture_extension != "clip")
                    bad("texture_extension: expected 'repeat', 'extend' or 'clip', got '" + texture_extension + "'");
                const auto sampled = [&](const py::object& pixels) {
                    Texture t = texture_of(pixels);
                    if (texture_interpolation == "closest") t.interpolation = TextureInterpolation::Closest;
                    if (texture_extension == "extend") t.extension = TextureExtension::Extend;
                    else if (texture_extension == "clip") t.extension = TextureExtension::Clip;
                    return std::make_shared<const Texture>(std::move(t));
                };
                if (!texture.is_none()) mat.texture = sampled(texture);
                if (!emission_texture.is_none()) mat.emission_texture = sampled(emission_texture);
                if (!normal_texture.is_none()) mat.normal_texture = sampled(normal_texture);
                mat.normal_strength = normal_strength;
                mat.normal_strength_world = normal_strength_world;
                if (!texture_transform.is_none()) {
                    // Rows (u', v') of columns (u, v, 1), as numpy writes a 2 x 3 affine map.
                    auto m = as_array<float>(texture_transform, "texture_transform", 3);
                    if (m.shape(0) != 2) bad("texture_transform: expected a 2 x 3 matrix");
                    mat.texture_mapping = {vec2(m.at(0, 0), m.at(1, 0)), vec2(m.at(0, 1), m.at(1, 1)),
                                           vec2(m.at(0, 2), m.at(1, 2))};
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
            // Every default is material.hpp's (kMaterial, a default Material).
            py::arg("base_color") = rgb(kMaterial.base_color), py::arg("shade_color") = py::none(),
            py::arg("bands") = kMaterial.bands, py::arg("thresholds") = py::none(), py::arg("texture") = py::none(),
            py::arg("outline") = kMaterial.outline, py::arg("outline_width") = kMaterial.outline_width,
            py::arg("outline_color") = py::none(), py::kw_only(), py::arg("softness") = kMaterial.softness,
            py::arg("specular_size") = kMaterial.specular_size,
            py::arg("specular_threshold") = kMaterial.specular_threshold,
            py::arg("specular_color") = rgb(kMaterial.specular_color), py::arg("rim_width") = kMaterial.rim_width,
            py::arg("rim_color") = rgb(kMaterial.rim_color), py::arg("rim_facing_light") = kMaterial.rim_facing_light,
            py::arg("emission_color") = rgb(kMaterial.emission_color),
            py::arg("emission_strength") = kMaterial.emission_strength,
            py::arg("receives_shadows") = kMaterial.receives_shadows, py::arg("hull") = kMaterial.hull,
            py::arg("hull_width") = kMaterial.hull_width, py::arg("hull_width_pixels") = kMaterial.hull_width_pixels,
            py::arg("hull_color") = rgb(kMaterial.hull_color), py::arg("texture_interpolation") = "linear",
            py::arg("texture_extension") = "repeat", py::arg("alpha") = kMaterial.alpha,
            py::arg("alpha_mode") = "opaque", py::arg("alpha_threshold") = kMaterial.alpha_threshold,
            py::arg("texture_transform") = py::none(), py::arg("band_colors") = py::none(),
            py::arg("backface_culling") = kMaterial.backface_culling, py::arg("emission_texture") = py::none(),
            py::arg("normal_texture") = py::none(), py::arg("normal_strength") = kMaterial.normal_strength,
            py::arg("normal_strength_world") = kMaterial.normal_strength_world)
        .def(
            "_add_light",
            [](BoundScene& s, const std::string& type, const py::object& color, float energy, const py::object& position,
               const py::object& direction, float angle, float radius, float spot_size, float spot_blend,
               const std::string& shape, float size, float size_y, const py::object& axis_x,
               const py::object& spot_scale, bool cast_shadows) {
                refuse_while_rendering(s, "add_light");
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
                l.spot_scale = to_vec3(spot_scale, "spot_scale");
                l.cast_shadows = cast_shadows;
                return s.add_light(l);
            },
            py::arg("type"), py::arg("color"), py::arg("energy"), py::arg("position"), py::arg("direction"),
            py::arg("angle"), py::arg("radius"), py::arg("spot_size"), py::arg("spot_blend"), py::arg("shape"),
            py::arg("size"), py::arg("size_y"), py::arg("axis_x"), py::arg("spot_scale"),
            py::arg("cast_shadows"))
        .def(
            "indirect_light",
            [](BoundScene& s, const py::handle& positions, const py::handle& normals) {
                refuse_reentry(s, "indirect_light");
                auto p = as_array<float>(positions, "indirect_light: positions", 3);
                auto n = as_array<float>(normals, "indirect_light: normals", 3);
                if (p.shape(0) != n.shape(0))
                    bad("indirect_light: expected positions and normals as (N, 3) arrays of the same N");
                py::array_t<float> out(p.shape(0));
                const auto count = static_cast<std::size_t>(p.shape(0));
                std::vector<vec3> points(count), directions(count);
                for (std::size_t i = 0; i < count; ++i) {
                    points[i] = vec3(p.data()[3 * i], p.data()[3 * i + 1], p.data()[3 * i + 2]);
                    directions[i] = vec3(n.data()[3 * i], n.data()[3 * i + 1], n.data()[3 * i + 2]);
                    if (!all_finite(points[i]) || !all_finite(directions[i]))
                        bad("indirect_light: positions and normals must be finite (row " + std::to_string(i) + ")");
                }
                {
                    // A render in flight on another thread holds the cache's lock, and its callbacks need the GIL.
                    py::gil_scoped_release release;
                    s.caches.evaluate_indirect(points, directions, std::span(out.mutable_data(), count));
                }
                return out;
            },
            py::arg("positions"), py::arg("normals"),
            "The cached one-bounce indirect term L_indirect at world positions with shading normals, as the last "
            "render with indirect='cache' built it (0 everywhere before one).")
        .def(
            "add_irradiance_volume",
            [](BoundScene& s, const py::object& lo, const py::object& hi, const py::object& resolution) {
                refuse_while_rendering(s, "add_irradiance_volume");
                std::vector<int> r;
                try {
                    r = resolution.cast<std::vector<int>>();
                } catch (const py::cast_error&) {
                    bad("add_irradiance_volume: resolution must be three integers (nx, ny, nz)");
                }
                if (r.size() != 3) bad("add_irradiance_volume: resolution must be (nx, ny, nz)");
                return s.add_irradiance_volume(
                    IrradianceVolume{Bounds3{to_vec3(lo, "lo"), to_vec3(hi, "hi")}, glm::ivec3(r[0], r[1], r[2])});
            },
            py::arg("lo"), py::arg("hi"), py::arg("resolution"),
            "Where the indirect-light cache places a grid of probes (a Blender Irradiance Volume): the world box "
            "lo..hi and the probe count along each axis. Finer volumes take priority over the automatic grids.")
        .def("clear_lights", [](BoundScene& s) { refuse_while_rendering(s, "clear_lights"); s.clear_lights(); },
             "Removes every light; meshes, instances, their hierarchies and materials stay (a light edit "
             "without a rebuild: clear_lights, then add_light for each).")
        .def(
            "set_world",
            [](BoundScene& s, const py::object& color, float strength, bool transparent) {
                refuse_while_rendering(s, "set_world");
                s.set_world(World{to_vec3(color, "color"), strength, transparent});
            },
            py::arg("color") = py::make_tuple(0.05, 0.05, 0.05), py::arg("strength") = 1.0f,
            py::arg("transparent") = false)
        .def(
            "_set_camera",
            [](BoundScene& s, const std::string& type, const py::object& transform, float lens, float sensor_width,
               float sensor_height, const std::string& sensor_fit, float shift_x, float shift_y, float ortho_scale,
               float clip_start, float clip_end, float pixel_aspect) {
                refuse_while_rendering(s, "set_camera");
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
            [](BoundScene& s, const py::object& view, const py::object& projection) {
                refuse_while_rendering(s, "set_camera_matrices");
                Camera c;
                c.type = ProjectionType::Matrices;
                c.view = to_mat4(view, "view");
                c.projection = to_mat4(projection, "projection");
                s.set_camera(c);
            },
            py::arg("view"), py::arg("projection"))
        .def_property_readonly("mesh_count", [](const BoundScene& s) { return s.meshes().size(); })
        .def_property_readonly("instance_count", [](const BoundScene& s) { return s.instances().size(); })
        .def_property_readonly("material_count", [](const BoundScene& s) { return s.materials().size(); })
        .def_property_readonly("light_count", [](const BoundScene& s) { return s.lights().size(); })
        .def_property_readonly("triangle_count", [](const BoundScene& s) { return s.triangle_count(); });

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
            for (const SettingRow& row : kSettings) names.append(row.name);
            return names;
        })
        .def("to_dict", &settings_dict)
        .def("__copy__", [](const RenderSettings& s) { return s; })
        .def("__deepcopy__", [](const RenderSettings& s, const py::dict&) { return s; })
        .def(py::pickle(&settings_dict, [](const py::dict& d) {
            RenderSettings s;
            for (const auto& [key, value] : d) set_setting(s, py::cast<std::string>(key), value);
            return s;
        }))
        .def("__repr__", [](const RenderSettings& s) {
            std::string out = "RenderSettings(";
            for (const SettingRow& row : kSettings) {
                if (&row != kSettings) out += ", ";
                out += row.name;
                out += "=";
                out += std::string(py::repr(row.get(s)));
            }
            return out + ")";
        });

    m.def("material_defaults", &material_defaults,
          "Scene.add_material's defaults, from the core's Material (shade_color: the base colour's default shade).");
    m.def(
        "pruning_suspended_reason",
        [](const RenderSettings& s) -> py::object {
            const char* reason = pruning_suspended_reason(s);
            return reason ? py::object(py::str(reason)) : py::object(py::none());
        },
        py::arg("settings"),
        "Why pruning is asked for but does not run with these settings (e.g. 'per-light bands'), or None when "
        "it runs or is off: the core's own rule, the one its render follows.");

    m.def("_render", &render_to_python, py::arg("scene"), py::arg("settings"), py::arg("progress") = py::none(),
          py::arg("cancel") = py::none(), py::arg("tiles") = py::none(), py::arg("tile_interval") = 0.1);
}
