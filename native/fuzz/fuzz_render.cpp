// Longer than 400 lines: one libFuzzer target, its byte decoder, scene builder and oracles in one
// translation unit (libFuzzer links one target per program).
//
// libFuzzer target (issue #7): builds a scene from arbitrary bytes through the C++ API and renders it
// small. Bad input may be refused with InvalidArgument, OutOfMemory or Cancelled; anything else -- a
// crash, another exception, a sanitizer report, a broken invariant of the result, a hang -- is a bug.
//
// Input format (native/fuzz/make_corpus.py writes the same): a list of commands, each an opcode byte
// (taken modulo 7) followed by its fields; reading past the end yields zero bytes, so every input decodes.
//   0 mesh      nv:u8%49  nt:u8%33  flags:u8 (1 normals, 2 uvs, 4 material slots)
//               nv×(x y z: real(2))  nt×(3×index)  [nv×normal: 3×real(1)] [nv×uv: 2×real(2)] [nt×slot:u8%8]
//               index: u8; 255 is the out-of-range index nv, else u8 % max(nv, 1)
//   1 instance  mesh:u8%(meshes+1)  transform  object_id:u8 (<128: -1, else u8-128)
//               map_count:u8%5  map_count×u8%20
//               transform: kind:u8%4; 0 identity; 1 TRS; 2 16×real(3) row-major, the last row then set to
//               0 0 0 1 (the core refuses projective ones; unit tests check that); 3 TRS × the transform of the
//               previous instance (an instance of an instance, flattened)
//               TRS: translation 3×real(4), axis 3×real(1), angle real(4), scale 3×real(2)
//   2 material  base 3×unit·1.5  shade 3×unit·1.5  bands:u8%5  thresholds: n:u8%4, sorted:u8&1, n×real(1.5)
//               texture:u8&1 [w:u8%5 h:u8%5 w·h×(4×unit)]  outline:u8&1  outline_width:positive(0,4)
//               has_outline_color:u8&1  outline_color 3×unit
//   3 light     type:u8%4  color 3×unit·2  energy:positive(0,2000)  position 3×real(8)
//               direction 3×real(1)  angle:positive(0,π)  radius:positive(0,1)  spot_size:positive(0.01,π)
//               spot_blend:unit  shape:u8%4  size_x:positive(0,4)  size_y:positive(0,4)
//   4 world     color 3×unit  strength:positive(0,4)  transparent:u8&1
//   5 camera    type:u8%3 (perspective, orthographic, matrices); for the first two: transform lens:positive(1,200)
//               sensor_width:positive(1,50) sensor_height:positive(1,50) fit:u8%3 shift_x:real(1)
//               shift_y:real(1) ortho_scale:positive(0.1,20) clip_start:positive(0,2)
//               clip_end:positive(1,1000) pixel_aspect:positive(0.25,4)
//               transform: kind:u8%3; 0 identity; 1 look-at (eye 3×real(10), target 3×real(3)); 2 16×real(3)
//               matrices: view = look-at, then kind:u8%3: 0 perspective (fovy:positive(0.1,3), aspect:
//               positive(0.25,4), near:positive(0.01,1), far:positive(2,1000)); 1 ortho (half-width
//               positive(0.1,10), near, far as above); 2 16×real(3)
//   6 render    settings (see read_settings) then renders; later commands may change the scene and render
//               again (cached hierarchies and node results must notice).
//   controls    (an opcode byte >= 245, not taken modulo 7) the artist controls that later materials,
//               instances, lights and renders take: material softness:positive(0,0.5)
//               specular_size:positive(0,1.6) specular_threshold:positive(0,1) specular_color 3×unit
//               rim_width:positive(0,1) rim_color 3×unit rim_facing:u8&1 emission 3×unit
//               emission_strength:positive(0,2) receives_shadows:u8&1 hull:u8&1 hull_width:positive(0,0.5)
//               hull_pixels:u8&1 hull_color 3×unit; object casts_shadows:u8&1 outline:u8&1
//               outline_width:positive(0,4) has_color:u8&1 color 3×unit; light cast_shadows:u8&1; render
//               per_light_bands:u8&1 lighting_pass:u8&1 hull:u8&1 antialias:u8%5 silhouette:u8&1
//               reference_height:u8 (×4) falloff_start:positive(0,20) falloff_end:positive(0,40)
//               falloff_min:unit
//   real(s):        u8 b < 240: (b − 120)/120·s; 240 → 0, 241 NaN, 242 +inf, 243 −inf, 244 1e30, 245 −1e30,
//                   246 FLT_MAX, 247 1e-40 (denormal), 248 −s; 249–255: a raw little-endian float32 follows
//   positive(a, b): u8 b < 250: a + (b−a)·u/249; 250 → 0, 251 −1, 252 NaN, 253 +inf, 254 1e30, 255 raw float32
//   unit:           u8/255
//
// Counts are capped (meshes, triangles, instances, materials, lights, renders, commands) and the image is at
// most 16×16, so that no input can take long. Set CELBOUND_FUZZ_ORACLES=1 to also compare each render with
// pruning off (exact pruning must be bit-identical) and with another thread count (must be identical).
// CELBOUND_FUZZ_VERBOSE=1 prints what each command did.
#include "celbound/errors.hpp"
#include "celbound/render.hpp"
#include "celbound/scene.hpp"

#include <glm/gtc/matrix_access.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

namespace {

using namespace celbound;

constexpr int kMaxCommands = 64;
constexpr std::size_t kMaxMeshes = 8;
constexpr std::size_t kMaxTriangles = 256;  // over all meshes
constexpr std::size_t kMaxInstances = 32;
constexpr std::size_t kMaxMaterials = 16;
constexpr std::size_t kMaxLights = 16;
constexpr int kMaxRenders = 6;
constexpr int kMaxSize = 16;

bool env_flag(const char* name) {
    const char* v = std::getenv(name);
    return v && *v && std::strcmp(v, "0") != 0;
}

const bool kVerbose = env_flag("CELBOUND_FUZZ_VERBOSE");
const bool kOracles = env_flag("CELBOUND_FUZZ_ORACLES");

#define LOG(...)                                   \
    do {                                           \
        if (kVerbose) std::fprintf(stderr, __VA_ARGS__); \
    } while (0)

[[noreturn]] void bug(const std::string& what) {
    std::fprintf(stderr, "celbound fuzz: BUG: %s\n", what.c_str());
    std::fflush(stderr);
    std::abort();
}

void check(bool ok, const std::string& what) {
    if (!ok) bug(what);
}

class Bytes {
public:
    Bytes(const std::uint8_t* data, std::size_t size) : p_(data), n_(size) {}
    bool empty() const { return n_ == 0; }
    std::uint8_t u8() {
        if (n_ == 0) return 0;
        --n_;
        return *p_++;
    }
    bool bit() { return (u8() & 1) != 0; }
    float raw_f32() {
        std::uint8_t b[4] = {u8(), u8(), u8(), u8()};
        std::uint32_t bits = static_cast<std::uint32_t>(b[0]) | static_cast<std::uint32_t>(b[1]) << 8 |
                             static_cast<std::uint32_t>(b[2]) << 16 | static_cast<std::uint32_t>(b[3]) << 24;
        float f;
        std::memcpy(&f, &bits, sizeof f);
        return f;
    }
    float real(float s) {
        const std::uint8_t b = u8();
        if (b < 240) return (static_cast<float>(b) - 120.0f) / 120.0f * s;
        switch (b) {
            case 240: return 0.0f;
            case 241: return std::nanf("");
            case 242: return INFINITY;
            case 243: return -INFINITY;
            case 244: return 1e30f;
            case 245: return -1e30f;
            case 246: return FLT_MAX;
            case 247: return 1e-40f;
            case 248: return -s;
            default: return raw_f32();
        }
    }
    float positive(float a, float b) {
        const std::uint8_t v = u8();
        if (v < 250) return a + (b - a) * static_cast<float>(v) / 249.0f;
        switch (v) {
            case 250: return 0.0f;
            case 251: return -1.0f;
            case 252: return std::nanf("");
            case 253: return INFINITY;
            case 254: return 1e30f;
            default: return raw_f32();
        }
    }
    float unit() { return static_cast<float>(u8()) / 255.0f; }
    vec3 real3(float s) {
        const float x = real(s), y = real(s), z = real(s);
        return vec3(x, y, z);
    }
    vec3 unit3(float s) {
        const float x = unit(), y = unit(), z = unit();
        return vec3(x, y, z) * s;
    }
    mat4 raw_matrix(float s) {
        mat4 m;
        for (int r = 0; r < 4; ++r)
            for (int c = 0; c < 4; ++c) m[c][r] = real(s);  // row-major like Blender's matrix_world
        return m;
    }

private:
    const std::uint8_t* p_;
    std::size_t n_;
};

mat4 read_trs(Bytes& in) {
    const vec3 t = in.real3(4.0f);
    vec3 axis = in.real3(1.0f);
    const float angle = in.real(4.0f);
    const vec3 s = in.real3(2.0f);
    if (!(glm::dot(axis, axis) > 1e-12f) || !all_finite(axis)) axis = vec3(0, 0, 1);
    mat4 m = glm::translate(mat4(1.0f), t);
    m = glm::rotate(m, angle, glm::normalize(axis));
    return glm::scale(m, s);
}

mat4 look_at_camera_to_world(Bytes& in) {
    const vec3 eye = in.real3(10.0f);
    const vec3 target = in.real3(3.0f);
    vec3 up(0, 0, 1);
    const vec3 d = target - eye;
    if (std::abs(d.x) < 1e-6f && std::abs(d.y) < 1e-6f) up = vec3(0, 1, 0);
    return glm::inverse(glm::lookAt(eye, target, up));  // NaN for eye == target: set_camera must refuse it
}

// The controls command's values, applied to what later commands create.
struct Controls {
    Material material;  // only its control fields are used
    ObjectOptions object;
    bool light_cast_shadows = true;
    RenderSettings settings;  // only per_light_bands, lighting_pass, hull, antialias and outline extras
};

struct Fuzz {
    Scene scene;
    FrameCaches caches;  // kept across the renders of one input, as the Python Scene keeps them
    std::size_t triangles = 0;
    int renders = 0;
    mat4 last_instance{1.0f};
    Controls controls;

    void read_controls(Bytes& in) {
        Material& m = controls.material;
        m.softness = in.positive(0.0f, 0.5f);
        m.specular_size = in.positive(0.0f, 1.6f);
        m.specular_threshold = in.positive(0.0f, 1.0f);
        m.specular_color = in.unit3(1.0f);
        m.rim_width = in.positive(0.0f, 1.0f);
        m.rim_color = in.unit3(1.0f);
        m.rim_facing_light = in.bit();
        m.emission_color = in.unit3(1.0f);
        m.emission_strength = in.positive(0.0f, 2.0f);
        m.receives_shadows = in.bit();
        m.hull = in.bit();
        m.hull_width = in.positive(0.0f, 0.5f);
        m.hull_width_pixels = in.bit();
        m.hull_color = in.unit3(1.0f);
        ObjectOptions& o = controls.object;
        o.casts_shadows = in.bit();
        o.outline = in.bit();
        o.outline_width = in.positive(0.0f, 4.0f);
        o.has_outline_color = in.bit();
        o.outline_color = in.unit3(1.0f);
        controls.light_cast_shadows = in.bit();
        RenderSettings& s = controls.settings;
        s.per_light_bands = in.bit();
        s.lighting_pass = in.bit();
        s.hull = in.bit();
        s.antialias = in.u8() % 5;
        s.outline.silhouette = in.bit();
        s.outline.reference_height = 4 * in.u8();
        s.outline.falloff_start = in.positive(0.0f, 20.0f);
        s.outline.falloff_end = in.positive(0.0f, 40.0f);
        s.outline.falloff_min = in.unit();
        LOG("controls: softness %g specular %g/%g rim %g hull %d %g aa %d per-light %d lighting %d\n", m.softness,
            m.specular_size, m.specular_threshold, m.rim_width, m.hull, m.hull_width, s.antialias, s.per_light_bands,
            s.lighting_pass);
    }

    void mesh(Bytes& in) {
        MeshData d;
        const int nv = in.u8() % 49;
        int nt = in.u8() % 33;
        const std::uint8_t flags = in.u8();
        if (triangles + static_cast<std::size_t>(nt) > kMaxTriangles) nt = static_cast<int>(kMaxTriangles - triangles);
        for (int i = 0; i < nv; ++i) d.positions.push_back(in.real3(2.0f));
        const auto index = [&]() -> std::uint32_t {
            const std::uint8_t b = in.u8();
            if (b == 255) return static_cast<std::uint32_t>(nv);
            return b % static_cast<std::uint32_t>(nv > 0 ? nv : 1);
        };
        for (int i = 0; i < nt; ++i) {
            const std::uint32_t a = index(), b = index(), c = index();
            d.triangles.push_back(uvec3(a, b, c));
        }
        if (flags & 1)
            for (int i = 0; i < nv; ++i) d.normals.push_back(in.real3(1.0f));
        if (flags & 2)
            for (int i = 0; i < nv; ++i) {
                const float u = in.real(2.0f), v = in.real(2.0f);
                d.uvs.push_back(vec2(u, v));
            }
        if (flags & 4)
            for (int i = 0; i < nt; ++i) d.material_slots.push_back(in.u8() % 8);
        if (scene.meshes().size() >= kMaxMeshes) return;
        triangles += d.triangles.size();
        const auto id = scene.add_mesh(std::move(d));
        LOG("mesh %u: %d vertices, %d triangles, flags %d\n", id, nv, nt, flags);
        if (kVerbose) {
            const MeshData& m = scene.meshes()[id]->data;
            for (const vec3& p : m.positions) LOG("  v %.9g %.9g %.9g\n", p.x, p.y, p.z);
            for (const uvec3& t : m.triangles) LOG("  f %u %u %u\n", t.x, t.y, t.z);
        }
    }

    void instance(Bytes& in) {
        const std::uint32_t mesh = in.u8() % static_cast<std::uint32_t>(scene.meshes().size() + 1);
        mat4 m(1.0f);
        switch (in.u8() % 4) {
            case 0: break;
            case 1: m = read_trs(in); break;
            case 2:
                m = in.raw_matrix(3.0f);
                m = glm::row(m, 3, vec4(0.0f, 0.0f, 0.0f, 1.0f));
                break;
            default: m = read_trs(in) * last_instance; break;
        }
        const std::uint8_t id_byte = in.u8();
        const std::int32_t object_id = id_byte < 128 ? -1 : id_byte - 128;
        std::vector<std::uint32_t> map(in.u8() % 5);
        for (auto& e : map) e = in.u8() % 20;
        if (scene.instances().size() >= kMaxInstances) return;
        const auto id = scene.add_instance(mesh, m, object_id, std::move(map), controls.object);
        last_instance = m;
        LOG("instance %u of mesh %u\n", id, mesh);
        for (int r = 0; r < 4 && kVerbose; ++r) LOG("  | %.9g %.9g %.9g %.9g\n", m[0][r], m[1][r], m[2][r], m[3][r]);
    }

    void material(Bytes& in) {
        Material mat;
        mat.base_color = in.unit3(1.5f);
        mat.shade_color = in.unit3(1.5f);
        mat.bands = in.u8() % 5;
        const int n = in.u8() % 4;
        const bool sorted = in.bit();
        for (int i = 0; i < n; ++i) mat.thresholds.push_back(in.real(1.5f));
        if (sorted) std::sort(mat.thresholds.begin(), mat.thresholds.end());  // NaNs stay: add_material refuses them
        if (in.bit()) {
            const int w = in.u8() % 5, h = in.u8() % 5;
            std::vector<vec4> texels(static_cast<std::size_t>(w * h));
            for (auto& t : texels) {
                const float r = in.unit(), g = in.unit(), b = in.unit(), a = in.unit();
                t = vec4(r, g, b, a);
            }
            mat.texture = std::make_shared<const Texture>(make_texture(w, h, std::move(texels)));
        }
        mat.outline = in.bit();
        mat.outline_width = in.positive(0.0f, 4.0f);
        mat.has_outline_color = in.bit();
        mat.outline_color = in.unit3(1.0f);
        const Material& c = controls.material;
        mat.softness = c.softness;
        mat.specular_size = c.specular_size;
        mat.specular_threshold = c.specular_threshold;
        mat.specular_color = c.specular_color;
        mat.rim_width = c.rim_width;
        mat.rim_color = c.rim_color;
        mat.rim_facing_light = c.rim_facing_light;
        mat.emission_color = c.emission_color;
        mat.emission_strength = c.emission_strength;
        mat.receives_shadows = c.receives_shadows;
        mat.hull = c.hull;
        mat.hull_width = c.hull_width;
        mat.hull_width_pixels = c.hull_width_pixels;
        mat.hull_color = c.hull_color;
        if (scene.materials().size() >= kMaxMaterials) return;
        const auto id = scene.add_material(std::move(mat));
        LOG("material %u\n", id);
    }

    void light(Bytes& in) {
        Light l;
        l.type = static_cast<LightType>(in.u8() % 4);
        l.color = in.unit3(2.0f);
        l.energy = in.positive(0.0f, 2000.0f);
        l.position = in.real3(8.0f);
        l.direction = in.real3(1.0f);
        l.angle = in.positive(0.0f, kPi);
        l.radius = in.positive(0.0f, 1.0f);
        l.spot_size = in.positive(0.01f, kPi);
        l.spot_blend = in.unit();
        l.shape = static_cast<AreaShape>(in.u8() % 4);
        l.size_x = in.positive(0.0f, 4.0f);
        l.size_y = in.positive(0.0f, 4.0f);
        l.cast_shadows = controls.light_cast_shadows;
        if (scene.lights().size() >= kMaxLights) return;
        const auto id = scene.add_light(l);
        LOG("light %u type %d color %g %g %g energy %g position %g %g %g direction %g %g %g angle %g radius %g "
            "spot %g %g shape %d size %g %g\n",
            id, static_cast<int>(l.type), l.color.x, l.color.y, l.color.z, l.energy, l.position.x, l.position.y,
            l.position.z, l.direction.x, l.direction.y, l.direction.z, l.angle, l.radius, l.spot_size, l.spot_blend,
            static_cast<int>(l.shape), l.size_x, l.size_y);
    }

    void world(Bytes& in) {
        World w;
        w.color = in.unit3(1.0f);
        w.strength = in.positive(0.0f, 4.0f);
        w.transparent = in.bit();
        scene.set_world(w);
        LOG("world %g %g %g strength %g transparent %d\n", w.color.x, w.color.y, w.color.z, w.strength, w.transparent);
    }

    void camera(Bytes& in) {
        Camera c;
        const int type = in.u8() % 3;
        if (type < 2) {
            c.type = type == 0 ? ProjectionType::Perspective : ProjectionType::Orthographic;
            switch (in.u8() % 3) {
                case 0: break;
                case 1: c.camera_to_world = look_at_camera_to_world(in); break;
                default: c.camera_to_world = in.raw_matrix(3.0f); break;
            }
            c.lens = in.positive(1.0f, 200.0f);
            c.sensor_width = in.positive(1.0f, 50.0f);
            c.sensor_height = in.positive(1.0f, 50.0f);
            c.sensor_fit = static_cast<SensorFit>(in.u8() % 3);
            c.shift_x = in.real(1.0f);
            c.shift_y = in.real(1.0f);
            c.ortho_scale = in.positive(0.1f, 20.0f);
            c.clip_start = in.positive(0.0f, 2.0f);
            c.clip_end = in.positive(1.0f, 1000.0f);
            c.pixel_aspect = in.positive(0.25f, 4.0f);
        } else {
            c.type = ProjectionType::Matrices;
            c.view = glm::inverse(look_at_camera_to_world(in));
            switch (in.u8() % 3) {
                case 0: {
                    const float fovy = in.positive(0.1f, 3.0f), aspect = in.positive(0.25f, 4.0f);
                    const float near = in.positive(0.01f, 1.0f), far = in.positive(2.0f, 1000.0f);
                    c.projection = glm::perspective(fovy, aspect, near, far);
                    break;
                }
                case 1: {
                    const float half = in.positive(0.1f, 10.0f);
                    const float near = in.positive(0.01f, 1.0f), far = in.positive(2.0f, 1000.0f);
                    c.projection = glm::ortho(-half, half, -half, half, near, far);
                    break;
                }
                default: c.projection = in.raw_matrix(3.0f); break;
            }
        }
        scene.set_camera(c);
        LOG("camera type %d lens %g sensor %g x %g fit %d shift %g %g ortho %g clip %g..%g aspect %g\n", type, c.lens,
            c.sensor_width, c.sensor_height, static_cast<int>(c.sensor_fit), c.shift_x, c.shift_y, c.ortho_scale,
            c.clip_start, c.clip_end, c.pixel_aspect);
        const mat4& cm = type < 2 ? c.camera_to_world : c.projection;
        for (int r = 0; r < 4 && kVerbose; ++r)
            LOG("  | %.9g %.9g %.9g %.9g\n", cm[0][r], cm[1][r], cm[2][r], cm[3][r]);
        for (int r = 0; r < 4 && kVerbose && type == 2; ++r)
            LOG("  view | %.9g %.9g %.9g %.9g\n", c.view[0][r], c.view[1][r], c.view[2][r], c.view[3][r]);
    }

    RenderSettings read_settings(Bytes& in, int& cancel_after) const {
        RenderSettings s;
        const RenderSettings& extra = controls.settings;
        s.per_light_bands = extra.per_light_bands;
        s.lighting_pass = extra.lighting_pass;
        s.hull = extra.hull;
        s.antialias = extra.antialias;
        s.outline.silhouette = extra.outline.silhouette;
        s.outline.reference_height = extra.outline.reference_height;
        s.outline.falloff_start = extra.outline.falloff_start;
        s.outline.falloff_end = extra.outline.falloff_end;
        s.outline.falloff_min = extra.outline.falloff_min;
        const std::uint8_t w = in.u8(), h = in.u8();
        s.width = w == 255 ? 0 : 1 + w % kMaxSize;
        s.height = h == 255 ? -1 : 1 + h % kMaxSize;
        const std::uint8_t bands = in.u8();
        s.bands = bands == 255 ? 0 : 1 + bands % 8;
        s.quantizer = in.bit() ? Quantizer::Tau : Quantizer::Uniform;
        s.tau = in.positive(0.01f, 1.0f);
        s.tau_auto = in.bit();
        s.shadows = in.bit();
        s.bounces = in.u8() % 2;
        s.bounce_samples = in.u8() % 9;
        s.threads = in.u8() % 3;
        s.seed = in.u8();
        s.tile_size = 1 + in.u8() % 16;
        // The bounce estimator and a small irradiance cache, from bytes already read (the corpus keeps its
        // meaning): a full-size cache takes seconds under the sanitizers.
        s.indirect = s.bounce_samples % 2 ? IndirectEstimator::Path : IndirectEstimator::Cache;
        s.indirect_resolution = 2 + static_cast<int>(s.seed % 5);
        s.indirect_rays = 4 + 4 * static_cast<int>(s.seed % 8);
        OutlineSettings& o = s.outline;
        o.enabled = in.bit();
        o.width_relative = in.bit();
        o.width = o.width_relative ? in.unit() * 0.2f : static_cast<float>(in.u8() % 8) * 0.5f;
        o.color = in.unit3(1.0f);
        o.depth = in.bit();
        o.depth_threshold = in.positive(0.0f, 1.0f);
        o.normal = in.bit();
        o.normal_angle = in.positive(0.0f, 3.2f);
        o.object = in.bit();
        o.material = in.bit();
        if (in.bit() && s.width > 0 && s.height > 0) {
            s.region_x0 = in.u8() % s.width;
            s.region_y0 = in.u8() % s.height;
            s.region_x1 = s.region_x0 + 1 + in.u8() % (s.width - s.region_x0);
            s.region_y1 = s.region_y0 + 1 + in.u8() % (s.height - s.region_y0);
        }
        s.prune.mode = static_cast<PruningMode>(in.u8() % 3);
        s.prune.hierarchy.kind = in.bit() ? HierarchyKind::Octree : HierarchyKind::Bvh;
        s.prune.order = in.bit() ? QueueOrder::BestFirst : QueueOrder::DepthFirst;
        s.prune.cone_split = in.bit();
        s.prune.hierarchy.octree_max_depth = in.u8() % 12;
        s.prune.hierarchy.octree_min_primitives = 1 + in.u8() % 8;
        s.prune.paper_verify = in.bit();
        const std::uint8_t c = in.u8();
        cancel_after = c < 200 ? -1 : c - 200;
        return s;
    }

    // What every result must satisfy, whatever the scene (docs/python-api.md).
    static void check_result(const RenderResult& r, const RenderSettings& s) {
        const int w = (s.region_x1 < 0 ? s.width : s.region_x1) - s.region_x0;
        const int h = (s.region_y1 < 0 ? s.height : s.region_y1) - s.region_y0;
        check(r.width == w && r.height == h, "result size differs from the region");
        const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
        check(r.image.size() == n && r.depth.size() == n && r.normal.size() == n && r.band.size() == n &&
                  r.outline.size() == n && r.object.size() == n,
              "a pass has the wrong size");
        const bool pruning = s.prune.mode != PruningMode::Off && !s.lighting_pass && !s.per_light_bands;
        check(r.prune.size() == (pruning ? n : 0), "the prune pass has the wrong size");
        check(r.lighting.size() == (s.lighting_pass ? n : 0), "the lighting pass has the wrong size");
        check(r.stats.pruning_suspended == (s.prune.mode != PruningMode::Off && !pruning), "pruning_suspended is wrong");
        for (std::size_t p = 0; p < n; ++p) {
            const vec4& c = r.image[p];
            // Alpha is 0 or 1, except where anti-aliasing averages a silhouette with a transparent background.
            const bool alpha_ok = s.antialias == 0 ? (c.w == 0.0f || c.w == 1.0f) : (c.w >= 0.0f && c.w <= 1.0f);
            check(std::isfinite(c.x) && std::isfinite(c.y) && std::isfinite(c.z) && alpha_ok,
                  "image pixel " + std::to_string(p) + " is not finite or its alpha is out of range");
            if (s.antialias == 0)
                check(r.outline[p] == 0.0f || r.outline[p] == 1.0f, "outline pass is not 0 or 1");
            else
                check(r.outline[p] >= 0.0f && r.outline[p] <= 1.0f, "outline coverage outside [0, 1]");
            const bool background = r.object[p] == -1;
            check(background == (r.band[p] == -1), "band and object passes disagree on the background");
            check(r.object[p] >= -1, "object id below -1");
            if (background) {
                check(r.depth[p] == INFINITY, "background depth is not +inf");
                check(r.normal[p] == vec3(0.0f), "background normal is not 0");
                if (pruning) check(r.prune[p] == -1, "background prune value is not -1");
            } else {
                check(!std::isnan(r.depth[p]), "depth is NaN on a hit");
                const vec3& nrm = r.normal[p];
                check(all_finite(nrm) && std::abs(glm::length(nrm) - 1.0f) < 1e-3f,
                      "the normal of a hit pixel is not a unit vector");
                if (pruning) check(r.prune[p] >= 0 && r.prune[p] <= 4, "prune value out of [0, 4]");
            }
        }
    }

    template <class T>
    static std::string describe(const T& v) {
        char text[128];
        if constexpr (std::is_arithmetic_v<T>) {
            std::snprintf(text, sizeof text, "%.9g", static_cast<double>(v));
        } else {
            std::string list;
            for (int i = 0; i < v.length(); ++i) {
                if (i > 0) list += ' ';
                list += describe(v[i]);
            }
            return "(" + list + ")";
        }
        return text;
    }

    // Empty where a and b are the same bits, else which pass differs first and at which pixel.
    static std::string difference(const RenderResult& a, const RenderResult& b) {
        std::string what;
        auto compare = [&](const char* name, const auto& x, const auto& y) {
            if (!what.empty()) return;
            if (x.size() != y.size()) {
                what = std::string(name) + " pass sizes differ";
                return;
            }
            for (std::size_t p = 0; p < x.size(); ++p)
                if (std::memcmp(&x[p], &y[p], sizeof(x[p])) != 0) {
                    const auto w = static_cast<std::size_t>(std::max(a.width, 1));
                    what = std::string(name) + " pass differs first at pixel (" + std::to_string(p % w) + ", " +
                           std::to_string(p / w) + "): " + describe(x[p]) + " against " + describe(y[p]);
                    if (p < a.object.size() && p < b.object.size() && p < a.depth.size() && p < b.depth.size())
                        what += "; object " + describe(a.object[p]) + " against " + describe(b.object[p]) + ", depth " +
                                describe(a.depth[p]) + " against " + describe(b.depth[p]);
                    return;
                }
        };
        compare("image", a.image, b.image);
        compare("band", a.band, b.band);
        compare("depth", a.depth, b.depth);
        compare("normal", a.normal, b.normal);
        compare("object", a.object, b.object);
        compare("outline", a.outline, b.outline);
        compare("lighting", a.lighting, b.lighting);
        return what;
    }

    // The same work per pixel: the prune pass image and the ray counts (which thread, tile or packet traced
    // a ray must not matter; pruning on or off does change them).
    static bool same_work(const RenderResult& a, const RenderResult& b) {
        const RenderStats &x = a.stats, &y = b.stats;
        return a.prune == b.prune && x.rays_shadow == y.rays_shadow && x.rays_bounce == y.rays_bounce &&
               x.shadow_rays_skipped == y.shadow_rays_skipped && x.bounce_samples_skipped == y.bounce_samples_skipped &&
               x.indirect_lookups_saved == y.indirect_lookups_saved && x.pixels_antialiased == y.pixels_antialiased;
    }

    void render_command(Bytes& in) {
        int cancel_after = -1;
        const RenderSettings s = read_settings(in, cancel_after);
        if (renders >= kMaxRenders) return;
        LOG("render %dx%d region %d %d %d %d bands %d quantizer %d tau %g%s shadows %d bounces %d/%d threads %d "
            "tile %d pruning %d hierarchy %d cancel %d\n",
            s.width, s.height, s.region_x0, s.region_y0, s.region_x1, s.region_y1, s.bands,
            static_cast<int>(s.quantizer), s.tau, s.tau_auto ? " (auto)" : "", s.shadows, s.bounces, s.bounce_samples,
            s.threads, s.tile_size, static_cast<int>(s.prune.mode), static_cast<int>(s.prune.hierarchy.kind),
            cancel_after);
        ++renders;
        int polls = 0;
        PollFn poll;
        if (cancel_after >= 0) poll = [&polls, cancel_after](double) { return polls++ < cancel_after; };
        RenderResult r;
        try {
            r = render(scene, s, caches, poll);
        } catch (const Cancelled&) {
            check(cancel_after >= 0, "Cancelled thrown without a cancel request");
            LOG("render %dx%d: cancelled after %d polls\n", s.width, s.height, polls);
            return;
        }
        check_result(r, s);
        LOG("render %dx%d: %llu pixels hit\n", s.width, s.height,
            static_cast<unsigned long long>(r.stats.pixels_shaded));
        if (!kOracles || cancel_after >= 0) return;
        RenderSettings other = s;
        other.threads = s.threads == 1 ? 2 : 1;
        other.tile_size = s.tile_size == 3 ? 5 : 3;
        other.packets = !s.packets;  // packets (primary and first shadow rays) against one ray at a time
        // and rasterized visibility against traced rays
        other.visibility = s.visibility == Visibility::Rays ? Visibility::Raster : Visibility::Rays;
        const RenderResult again = render(scene, other, caches);
        const std::string changed = difference(r, again);
        check(changed.empty(), "the image depends on the thread count, tile size, packets or visibility: " + changed);
        check(same_work(r, again), "the prune pass or ray counts depend on the thread count, tile size, packets or visibility");
        if (s.prune.mode == PruningMode::Exact) {
            RenderSettings off = s;
            off.prune.mode = PruningMode::Off;
            const std::string differs = difference(r, render(scene, off, caches));
            check(differs.empty(), "exact pruning differs from pruning off: " + differs);
        }
    }

    void run(Bytes& in) {
        for (int i = 0; i < kMaxCommands && !in.empty(); ++i) {
            const std::uint8_t byte = in.u8();
            const int op = byte >= 245 ? 7 : byte % 7;
            try {
                switch (op) {
                    case 0: mesh(in); break;
                    case 1: instance(in); break;
                    case 2: material(in); break;
                    case 3: light(in); break;
                    case 4: world(in); break;
                    case 5: camera(in); break;
                    case 6: render_command(in); break;
                    default: read_controls(in); break;
                }
            } catch (const InvalidArgument& e) {
                LOG("op %d refused: %s\n", op, e.what());  // bad input; the scene stays usable
            } catch (const OutOfMemory& e) {
                LOG("op %d out of memory: %s\n", op, e.what());
            }
        }
    }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    Bytes in(data, size);
    try {
        Fuzz fuzz;
        fuzz.run(in);
    } catch (const std::exception& e) {
        bug(std::string("unexpected exception: ") + e.what());
    } catch (...) {
        bug("unexpected non-standard exception");
    }
    return 0;
}
