#!/usr/bin/env python3
"""Writes the seed corpus of the fuzz target (native/fuzz/corpus/) from scenes described here, and the
reproducers of the bugs it found (native/fuzz/crashes/, see the README there).

The byte format is the one native/fuzz/fuzz_render.cpp decodes (see its header comment): each seed is a
small, meaningful scene -- mostly valid, some deliberately bad -- that the fuzzer mutates from. The output
is deterministic: run `python3 native/fuzz/make_corpus.py` and commit what changed.
Only the standard library is used, so it runs before any set-up.
"""

from __future__ import annotations

import math
import pathlib
import shutil
import struct
import sys

OUT = pathlib.Path(__file__).resolve().parent / "corpus"
CRASHES = pathlib.Path(__file__).resolve().parent / "crashes"

NAN = float("nan")
INF = float("inf")


def f32(x: float) -> float:
    return struct.unpack("<f", struct.pack("<f", x))[0]


class Encoder:
    """Mirrors the decoder of fuzz_render.cpp field by field."""

    def __init__(self) -> None:
        self.out = bytearray()

    # ------------------------------------------------------------------------------------ field encodings

    def u8(self, b: int) -> None:
        assert 0 <= b <= 255, b
        self.out.append(b)

    def bit(self, v: bool) -> None:
        self.u8(1 if v else 0)

    def raw(self, x: float) -> None:
        self.out += struct.pack("<f", x)

    def real(self, x: float, s: float) -> None:
        if math.isnan(x):
            return self.u8(241)
        specials = {0.0: 240, INF: 242, -INF: 243, 1e30: 244, -1e30: 245, 3.4028234663852886e38: 246}
        if x in specials:
            return self.u8(specials[x])
        if x == f32(1e-40):
            return self.u8(247)
        b = round(x / s * 120.0 + 120.0)
        # The decoder computes (b - 120) / 120 * s in float32; use the byte only where it gives x exactly.
        if 0 <= b < 240 and f32(f32(f32(b - 120.0) / 120.0) * f32(s)) == f32(x):
            return self.u8(b)
        if f32(x) == f32(-s):
            return self.u8(248)
        self.u8(249)
        self.raw(x)

    def real3(self, v, s: float) -> None:
        for x in v:
            self.real(float(x), s)

    def positive(self, x: float, a: float, b: float) -> None:
        if math.isnan(x):
            return self.u8(252)
        specials = {INF: 253, 1e30: 254}
        if x in specials:
            return self.u8(specials[x])
        v = round((x - a) / (b - a) * 249.0) if b > a else 0
        if 0 <= v < 250 and f32(f32(a) + f32(f32(f32(b) - f32(a)) * f32(v)) / 249.0) == f32(x):
            return self.u8(v)
        if x == 0.0:
            return self.u8(250)
        if x == -1.0:
            return self.u8(251)
        self.u8(255)
        self.raw(x)

    def unit(self, x: float) -> None:
        self.u8(max(0, min(255, round(x * 255.0))))

    def unit3(self, v, s: float = 1.0) -> None:
        for x in v:
            self.unit(float(x) / s)

    def matrix(self, m, s: float = 3.0) -> None:
        for row in m:
            for x in row:
                self.real(float(x), s)

    # ------------------------------------------------------------------------------------ commands

    def mesh(self, positions, triangles, normals=None, uvs=None, slots=None) -> Encoder:
        nv, nt = len(positions), len(triangles)
        assert nv <= 48 and nt <= 32, (nv, nt)
        self.u8(0)
        self.u8(nv)
        self.u8(nt)
        self.u8(
            (1 if normals is not None else 0)
            | (2 if uvs is not None else 0)
            | (4 if slots is not None else 0)
        )
        for p in positions:
            self.real3(p, 2.0)
        for t in triangles:
            for i in t:
                assert 0 <= i <= nv
                self.u8(255 if i == nv else i)
        if normals is not None:
            for n in normals:
                self.real3(n, 1.0)
        if uvs is not None:
            for uv in uvs:
                self.real3(uv, 2.0)
        if slots is not None:
            for s in slots:
                self.u8(s)
        return self

    def _trs(self, t=(0, 0, 0), axis=(0, 0, 1), angle=0.0, scale=(1, 1, 1)) -> None:
        self.real3(t, 4.0)
        self.real3(axis, 1.0)
        self.real(angle, 4.0)
        self.real3(scale, 2.0)

    def instance(
        self,
        mesh=0,
        t=None,
        axis=(0, 0, 1),
        angle=0.0,
        scale=(1, 1, 1),
        matrix=None,
        nested=False,
        object_id=-1,
        materials=(),
    ) -> Encoder:
        self.u8(1)
        self.u8(mesh)
        if matrix is not None:
            self.u8(2)
            self.matrix(matrix)
        elif nested:
            self.u8(3)
            self._trs(t or (0, 0, 0), axis, angle, scale)
        elif t is None and angle == 0.0 and tuple(scale) == (1, 1, 1):
            self.u8(0)
        else:
            self.u8(1)
            self._trs(t or (0, 0, 0), axis, angle, scale)
        self.u8(0 if object_id < 0 else 128 + object_id)
        self.u8(len(materials))
        for m in materials:
            self.u8(m)
        return self

    def material(
        self,
        base=(0.8, 0.8, 0.8),
        shade=None,
        bands=0,
        thresholds=(),
        sort=True,
        texture=None,
        outline=True,
        outline_width=0.0,
        outline_color=None,
    ):
        self.u8(2)
        self.unit3(base, 1.5)
        self.unit3(shade if shade is not None else [0.4 * c for c in base], 1.5)
        self.u8(bands)
        self.u8(len(thresholds))
        self.bit(sort)
        for t in thresholds:
            self.real(t, 1.5)
        if texture is None:
            self.bit(False)
        else:
            w, h, texels = texture
            self.bit(True)
            self.u8(w)
            self.u8(h)
            for t in texels:
                self.unit3(t)
        self.bit(outline)
        self.positive(outline_width, 0.0, 4.0)
        self.bit(outline_color is not None)
        self.unit3(outline_color or (0.0, 0.0, 0.0))
        return self

    def controls(
        self,
        softness=0.0,
        specular_size=0.0,
        specular_threshold=0.0,
        specular_color=(1, 1, 1),
        rim_width=0.0,
        rim_color=(1, 1, 1),
        rim_facing=False,
        emission=(0, 0, 0),
        emission_strength=0.0,
        receives_shadows=True,
        hull=False,
        hull_width=0.0,
        hull_pixels=False,
        hull_color=(0, 0, 0),
        casts_shadows=True,
        object_outline=True,
        object_outline_width=0.0,
        object_outline_color=None,
        light_cast_shadows=True,
        per_light_bands=False,
        lighting_pass=False,
        render_hull=True,
        antialias=0,
        silhouette=True,
        reference_height=0,
        falloff_start=0.0,
        falloff_end=0.0,
        falloff_min=0.25,
    ):
        """The artist controls that the following materials, instances, lights and renders take."""
        self.u8(245)
        self.positive(softness, 0.0, 0.5)
        self.positive(specular_size, 0.0, 1.6)
        self.positive(specular_threshold, 0.0, 1.0)
        self.unit3(specular_color)
        self.positive(rim_width, 0.0, 1.0)
        self.unit3(rim_color)
        self.bit(rim_facing)
        self.unit3(emission)
        self.positive(emission_strength, 0.0, 2.0)
        self.bit(receives_shadows)
        self.bit(hull)
        self.positive(hull_width, 0.0, 0.5)
        self.bit(hull_pixels)
        self.unit3(hull_color)
        self.bit(casts_shadows)
        self.bit(object_outline)
        self.positive(object_outline_width, 0.0, 4.0)
        self.bit(object_outline_color is not None)
        self.unit3(object_outline_color or (0, 0, 0))
        self.bit(light_cast_shadows)
        self.bit(per_light_bands)
        self.bit(lighting_pass)
        self.bit(render_hull)
        self.u8(antialias)
        self.bit(silhouette)
        self.u8(reference_height // 4)
        self.positive(falloff_start, 0.0, 20.0)
        self.positive(falloff_end, 0.0, 40.0)
        self.unit(falloff_min)
        return self

    LIGHTS = {"sun": 0, "point": 1, "spot": 2, "area": 3}
    SHAPES = {"square": 0, "rectangle": 1, "disk": 2, "ellipse": 3}

    def light(
        self,
        type="sun",
        color=(1, 1, 1),
        energy=3.0,
        position=(0, 0, 4),
        direction=(0, 0, -1),
        angle=0.0,
        radius=0.1,
        spot_size=0.785,
        blend=0.15,
        shape="square",
        size=1.0,
        size_y=1.0,
    ) -> Encoder:
        self.u8(3)
        self.u8(self.LIGHTS[type])
        self.unit3(color, 2.0)
        self.positive(energy, 0.0, 2000.0)
        self.real3(position, 8.0)
        self.real3(direction, 1.0)
        self.positive(angle, 0.0, math.pi)
        self.positive(radius, 0.0, 1.0)
        self.positive(spot_size, 0.01, math.pi)
        self.unit(blend)
        self.u8(self.SHAPES[shape])
        self.positive(size, 0.0, 4.0)
        self.positive(size_y, 0.0, 4.0)
        return self

    def world(self, color=(0.05, 0.05, 0.05), strength=1.0, transparent=False) -> Encoder:
        self.u8(4)
        self.unit3(color)
        self.positive(strength, 0.0, 4.0)
        self.bit(transparent)
        return self

    def camera(
        self,
        type="perspective",
        eye=None,
        target=(0, 0, 0),
        matrix=None,
        lens=50.0,
        sensor_width=36.0,
        sensor_height=24.0,
        fit="auto",
        shift=(0.0, 0.0),
        ortho_scale=6.0,
        clip_start=0.1,
        clip_end=1000.0,
        pixel_aspect=1.0,
    ) -> Encoder:
        self.u8(5)
        self.u8({"perspective": 0, "orthographic": 1}[type])
        if matrix is not None:
            self.u8(2)
            self.matrix(matrix)
        elif eye is not None:
            self.u8(1)
            self.real3(eye, 10.0)
            self.real3(target, 3.0)
        else:
            self.u8(0)
        self.positive(lens, 1.0, 200.0)
        self.positive(sensor_width, 1.0, 50.0)
        self.positive(sensor_height, 1.0, 50.0)
        self.u8({"auto": 0, "horizontal": 1, "vertical": 2}[fit])
        self.real(shift[0], 1.0)
        self.real(shift[1], 1.0)
        self.positive(ortho_scale, 0.1, 20.0)
        self.positive(clip_start, 0.0, 2.0)
        self.positive(clip_end, 1.0, 1000.0)
        self.positive(pixel_aspect, 0.25, 4.0)
        return self

    def camera_matrices(
        self,
        eye,
        target=(0, 0, 0),
        kind="perspective",
        fovy=0.8,
        aspect=1.0,
        near=0.1,
        far=100.0,
        half=3.0,
        projection=None,
    ) -> Encoder:
        self.u8(5)
        self.u8(2)
        self.real3(eye, 10.0)
        self.real3(target, 3.0)
        if projection is not None:
            self.u8(2)
            self.matrix(projection)
        elif kind == "perspective":
            self.u8(0)
            self.positive(fovy, 0.1, 3.0)
            self.positive(aspect, 0.25, 4.0)
            self.positive(near, 0.01, 1.0)
            self.positive(far, 2.0, 1000.0)
        else:
            self.u8(1)
            self.positive(half, 0.1, 10.0)
            self.positive(near, 0.01, 1.0)
            self.positive(far, 2.0, 1000.0)
        return self

    def render(
        self,
        width=16,
        height=16,
        bands=2,
        quantizer="uniform",
        tau=0.05,
        tau_auto=False,
        shadows=True,
        bounces=0,
        bounce_samples=4,
        threads=1,
        seed=0,
        tile_size=8,
        outline=True,
        outline_relative=False,
        outline_width=1.0,
        outline_color=(0, 0, 0),
        outline_depth=True,
        depth_threshold=0.05,
        outline_normal=True,
        outline_angle=1.0,
        outline_object=True,
        outline_material=True,
        region=None,
        pruning="exact",
        hierarchy="bvh",
        order="depth_first",
        cone_split=False,
        octree_max_depth=10,
        octree_min_primitives=8,
        paper_verify=False,
        cancel_after=None,
    ) -> Encoder:
        self.u8(6)
        self.u8(255 if width == 0 else width - 1)
        self.u8(255 if height <= 0 else height - 1)
        self.u8(255 if bands == 0 else bands - 1)
        self.bit(quantizer == "tau")
        self.positive(tau, 0.01, 1.0)
        self.bit(tau_auto)
        self.bit(shadows)
        self.u8(bounces)
        self.u8(bounce_samples)
        self.u8(threads)
        self.u8(seed)
        self.u8(tile_size - 1)
        self.bit(outline)
        self.bit(outline_relative)
        if outline_relative:
            self.unit(outline_width / 0.2)
        else:
            self.u8(round(outline_width * 2))
        self.unit3(outline_color)
        self.bit(outline_depth)
        self.positive(depth_threshold, 0.0, 1.0)
        self.bit(outline_normal)
        self.positive(outline_angle, 0.0, 3.2)
        self.bit(outline_object)
        self.bit(outline_material)
        if region is None:
            self.bit(False)
        else:
            x0, y0, x1, y1 = region
            self.bit(True)
            self.u8(x0)
            self.u8(y0)
            self.u8(x1 - x0 - 1)
            self.u8(y1 - y0 - 1)
        self.u8({"off": 0, "exact": 1, "paper": 2}[pruning])
        self.bit(hierarchy == "octree")
        self.bit(order == "best_first")
        self.bit(cone_split)
        self.u8(octree_max_depth)
        self.u8(octree_min_primitives - 1)
        self.bit(paper_verify)
        self.u8(0 if cancel_after is None else 200 + cancel_after)
        return self


# ---------------------------------------------------------------------------------------------- geometry


def quad(size=1.0, z=0.0):
    s = size
    return [(-s, -s, z), (s, -s, z), (s, s, z), (-s, s, z)], [(0, 1, 2), (0, 2, 3)]


def octahedron(r=1.0):
    p = [(r, 0, 0), (-r, 0, 0), (0, r, 0), (0, -r, 0), (0, 0, r), (0, 0, -r)]
    t = [(0, 2, 4), (2, 1, 4), (1, 3, 4), (3, 0, 4), (2, 0, 5), (1, 2, 5), (3, 1, 5), (0, 3, 5)]
    return p, t


def sphere(r=1.0, seg=5, rings=4):
    """A UV sphere of 2·seg·(rings−1) triangles with smooth normals."""
    p = [(0.0, 0.0, r)]
    for i in range(1, rings):
        th = math.pi * i / rings
        for j in range(seg):
            ph = 2 * math.pi * j / seg
            p.append((r * math.sin(th) * math.cos(ph), r * math.sin(th) * math.sin(ph), r * math.cos(th)))
    p.append((0.0, 0.0, -r))
    t = [(0, 1 + j, 1 + (j + 1) % seg) for j in range(seg)]
    for i in range(rings - 2):
        for j in range(seg):
            a, b = 1 + i * seg + j, 1 + i * seg + (j + 1) % seg
            t += [(a, a + seg, b), (b, a + seg, b + seg)]
    last, bottom = 1 + (rings - 2) * seg, len(p) - 1
    t += [(last + j, bottom, last + (j + 1) % seg) for j in range(seg)]
    n = [tuple(c / r for c in q) for q in p]
    return p, t, n


def cube(h=0.5):
    p = [(x, y, z) for x in (-h, h) for y in (-h, h) for z in (-h, h)]
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    t = []
    for a, b, c, d in quads:
        t += [(a, b, c), (a, c, d)]
    return p, t


def grid(n=4):
    p = [(-1 + 2 * i / n, -1 + 2 * j / n, 0.0) for j in range(n + 1) for i in range(n + 1)]
    t = []
    row = n + 1
    for j in range(n):
        for i in range(n):
            a = j * row + i
            t += [(a, a + 1, a + row + 1), (a, a + row + 1, a + row)]
    return p, t


def lit_scene(e: Encoder, sun=True) -> Encoder:
    """World, a sun from above-front and the default camera (at the origin, looking down -Z)."""
    e.world((0.1, 0.1, 0.12), 1.0)
    if sun:
        e.light("sun", energy=3.0, direction=(0.3, -0.2, -1.0))
    return e


# ---------------------------------------------------------------------------------------------- seeds


def seeds():
    s = {}

    s["empty_scene"] = Encoder().render()
    s["background_only_transparent"] = Encoder().world((0.3, 0.2, 0.1), 2.0, transparent=True).render(8, 4)

    e = lit_scene(Encoder())
    e.mesh(*quad()).instance(0, t=(0, 0, -4)).render()
    s["quad_sun"] = e

    e = lit_scene(Encoder())
    e.mesh([(-1, -1, 0), (1, -1, 0), (0, 1, 0)], [(0, 1, 2)]).instance(0, t=(0, 0, -4)).render()
    s["single_triangle"] = e

    p, t, n = sphere()
    e = lit_scene(Encoder(), sun=False)
    e.light("point", energy=800.0, position=(2, 2, 0), radius=0.2)
    e.mesh(p, t, normals=n).instance(0, t=(0, 0, -4)).render(bounces=1, bounce_samples=4, bands=3)
    s["sphere_point_bounce"] = e

    e = lit_scene(Encoder(), sun=False)
    e.light("spot", energy=1500.0, position=(0, 0, 1), direction=(0, 0, -1), spot_size=1.0, blend=0.3)
    e.mesh(*quad(2.0)).instance(0, t=(0, 0, -4))
    e.mesh(*cube(0.4)).instance(1, t=(0, 0, -3))
    e.render(shadows=True)
    s["spot_shadow_cube_on_floor"] = e

    for shape in ("square", "rectangle", "disk", "ellipse"):
        e = lit_scene(Encoder(), sun=False)
        e.light(
            "area",
            energy=400.0,
            position=(0, 1, -2),
            direction=(0, -1, -1),
            shape=shape,
            size=1.0,
            size_y=0.5,
        )
        e.mesh(*quad(1.5)).instance(0, t=(0, 0, -4), axis=(1, 0, 0), angle=-0.5).render(bands=4)
        s[f"area_{shape}"] = e

    p, t = quad()
    e = lit_scene(Encoder())
    e.material((1, 1, 1), texture=(2, 2, [(1, 0, 0, 1), (0, 1, 0, 1), (0, 0, 1, 1), (1, 1, 1, 0.5)]))
    e.mesh(p, t, uvs=[(0, 0), (1, 0), (1, 1), (0, 1)], slots=[0, 0]).instance(0, t=(0, 0, -4)).render()
    s["textured_quad"] = e

    e = lit_scene(Encoder())
    e.material((0.9, 0.3, 0.2), bands=3).material((0.2, 0.9, 0.3), thresholds=(0.1, 0.5, 1.0))
    e.material((0.2, 0.3, 0.9), thresholds=(0.8, 0.2), sort=False)  # not ascending: refused
    p, t, n = sphere()
    e.mesh(p, t, normals=n, slots=[i % 3 for i in range(len(t))]).instance(0, t=(0, 0, -4))
    e.render(quantizer="tau", tau=0.1).render(tau_auto=True, quantizer="tau")
    s["materials_thresholds_tau"] = e

    e = lit_scene(Encoder())
    e.mesh(*octahedron(0.3))
    for i in range(12):
        e.instance(
            0, t=(-2 + (i % 4) * 1.3, -1 + (i // 4), -5), axis=(1, 1, 0), angle=0.3 * i, object_id=i % 3
        )
    e.render(pruning="exact", order="best_first")
    s["many_instances"] = e

    e = lit_scene(Encoder())
    e.mesh(*cube(0.3)).instance(0, t=(0, 0, -5))
    for _ in range(6):  # instances of instances: each transform composed with the previous one
        e.instance(0, t=(0.4, 0.1, 0.0), axis=(0, 0, 1), angle=0.4, scale=(0.9, 0.9, 0.9), nested=True)
    e.render()
    s["nested_instances"] = e

    e = lit_scene(Encoder())
    p, t, n = sphere()
    e.mesh(p, t, normals=n)
    e.instance(0, t=(-1, 0, -4), scale=(-1, 1, 1)).instance(0, t=(1, 0, -4), scale=(1, -0.5, 1))
    e.render(pruning="exact").render(pruning="off")
    s["negative_scales"] = e

    e = lit_scene(Encoder())
    p, t = quad()
    p = p + [(2, 2, 0), (2, 2, 0), (3, 3, 0)]
    t = t + [
        (0, 0, 1),
        (4, 5, 6),
        (2, 2, 2),
        (0, 1, 2),
        (0, 1, 2),
    ]  # degenerate, collinear, point, duplicates
    e.mesh(p, t).instance(0, t=(0, 0, -4)).render()
    s["degenerate_duplicate_triangles"] = e

    e = lit_scene(Encoder())
    p, t = quad()
    e.mesh(p, t, normals=[(0, 0, 0), (0, 0, 0), (0, 0, 1), (0, 0, -1)]).instance(0, t=(0, 0, -4)).render()
    s["zero_length_normals"] = e

    e = lit_scene(Encoder())
    p, t = quad()
    e.mesh([(NAN, 0, 0)] + p[1:], t)  # refused
    e.mesh([(INF, 0, 0)] + p[1:], t)  # refused
    e.mesh(p, t).instance(0, t=(0, 0, -4)).render()
    s["nan_inf_positions"] = e

    # Triangles whose area overflows float32 are skipped as degenerate. (A finite-area triangle with a
    # vertex at 1e30 crashed the invariants: native/fuzz/crashes/huge-triangle-zero-normal.)
    e = lit_scene(Encoder())
    p, t = quad()
    e.mesh(p, t).instance(0, t=(0, 0, -4))
    e.mesh([(-1e30, -1e30, 0), (1e30, -1e30, 0), (0, 1e30, 0)], [(0, 1, 2)]).instance(1, t=(0, 0, -4))
    e.mesh([(3.4028234663852886e38, 0, 0), (-3.4028234663852886e38, 0, 0), (0, 1e30, 0)], [(0, 1, 2)])
    e.instance(2, t=(0, 0, -4)).render()
    s["huge_coordinates"] = e

    e = lit_scene(Encoder())
    p, t = quad()
    e.mesh(p, [(0, 1, 4)])  # index 4 of 4 vertices: refused
    e.mesh(p, t).instance(0, t=(0, 0, -4)).instance(1).render()  # mesh 1 does not exist: refused
    s["out_of_range_indices"] = e

    e = lit_scene(Encoder())
    e.mesh(*cube(1.0)).instance(0).render(shadows=True, bounces=1)  # the camera sits inside the cube
    e.mesh(*quad(0.5)).instance(1, t=(0, 0, -0.1)).camera(clip_start=0.0001).render()
    s["object_at_camera"] = e

    e = lit_scene(Encoder())
    e.light("point", energy=100.0, position=(0, 0, -2)).render()
    s["camera_no_object"] = e

    e = lit_scene(Encoder())
    e.mesh(*cube(0.5)).instance(0, t=(0, 0, -4))
    e.render(width=0).render(height=0).render(bands=0).render(width=1, height=1).render(16, 1)
    s["zero_resolution"] = e

    e = lit_scene(Encoder(), sun=False)
    e.mesh(*quad()).instance(0, t=(0, 0, -4))
    for i in range(16):
        e.light("point", energy=0.0 if i % 2 else 50.0, position=(math.cos(i) * 3, math.sin(i) * 3, -2))
    e.render(shadows=True)
    s["sixteen_lights_half_zero_energy"] = e

    e = lit_scene(Encoder(), sun=False)
    e.light("sun", energy=0.0).light("point", energy=0.0).mesh(*quad()).instance(0, t=(0, 0, -4)).render()
    s["zero_energy_lights"] = e

    e = lit_scene(Encoder())
    for i in range(8):
        e.material((i / 8, 1 - i / 8, 0.5))
    p, t = grid(4)
    e.mesh(p, t, slots=[i % 8 for i in range(len(t))]).instance(0, t=(0, 0, -4), materials=(7, 6, 5, 19))
    e.render(outline_material=True)
    s["many_material_slots"] = e

    e = lit_scene(Encoder())
    e.mesh(*cube(0.7)).instance(0, t=(0, 0, -4), axis=(1, 1, 0), angle=0.6)
    e.camera("orthographic", ortho_scale=4.0).render(pruning="paper", paper_verify=True)
    e.camera("orthographic", ortho_scale=4.0, fit="vertical", pixel_aspect=2.0).render(12, 6)
    s["orthographic_paper"] = e

    e = lit_scene(Encoder())
    e.mesh(*cube(0.7)).instance(0)
    e.camera_matrices(eye=(3, -3, 3)).render().camera_matrices(eye=(0, -5, 0), kind="orthographic").render()
    s["camera_matrices"] = e

    e = lit_scene(Encoder())
    e.mesh(*octahedron(1.0)).instance(0)
    e.camera(eye=(0, -6, 2), lens=35.0, fit="horizontal", shift=(0.1, -0.2)).render(16, 9)
    e.camera(eye=(0, -6, 2), sensor_width=10.0, sensor_height=30.0, fit="vertical").render(9, 16)
    s["camera_look_at_shift_fit"] = e

    e = lit_scene(Encoder())
    e.mesh(*octahedron(1.0)).instance(0, t=(0, 0, -4)).render(region=(3, 2, 11, 15))
    s["region"] = e

    p, t = grid(4)
    e = lit_scene(Encoder())
    e.mesh(p, t).instance(0, t=(0, 0, -4), axis=(1, 0, 0), angle=-0.8)
    e.render(hierarchy="octree", octree_max_depth=3, octree_min_primitives=1)
    e.render(hierarchy="octree", order="best_first", cone_split=True)
    s["octree"] = e

    e = lit_scene(Encoder())
    e.mesh(*octahedron(1.0)).instance(0, t=(0, 0, -4))
    for n in range(4):  # cancelled at each stage; the scene stays usable
        e.render(cancel_after=n, threads=2, tile_size=2)
    e.render()
    s["cancel_each_stage"] = e

    e = lit_scene(Encoder())
    e.mesh(*cube(0.6)).instance(0, t=(0, 0, -4)).render()
    e.camera(eye=(1, -1, 1), target=(0, 0, -4)).render()  # camera-only change: node results reused
    e.light("point", energy=300.0, position=(1, 1, -2)).render()  # new light: results dropped
    e.instance(0, t=(1, 0, -5)).render()
    s["rerender_after_changes"] = e

    e = lit_scene(Encoder())
    e.mesh(*cube(0.6)).instance(0, t=(0, 0, -4))
    e.render(outline_relative=True, outline_width=0.1, outline_color=(1, 0, 0), outline_angle=0.2)
    e.render(outline_width=3.5, outline_depth=False, outline_normal=False, depth_threshold=0.0)
    s["outlines"] = e

    e = lit_scene(Encoder())  # per-material lines: off, wide and coloured, default
    e.material((0.9, 0.2, 0.2), outline=False).material(
        (0.2, 0.9, 0.2), outline_width=3.0, outline_color=(0, 0, 1)
    )
    e.material((0.2, 0.2, 0.9))
    e.mesh(*cube(0.5))
    for i in range(3):
        e.instance(0, t=(-1.4 + 1.4 * i, 0, -4), axis=(1, 1, 0), angle=0.5, materials=(i,))
    e.render(outline_width=1.5).render(outline_relative=True, outline_width=0.1, region=(2, 2, 14, 14))
    s["material_outlines"] = e

    e = lit_scene(Encoder())
    e.mesh(*quad()).instance(
        0, matrix=[(1, 0.3, 0, 0), (0, 1, 0, 0.2), (0, 0, 1, -3), (0, 0, 0, 1)]
    )  # a shear
    e.instance(0, matrix=[(1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 0, 0), (0, 0, 0, 1)])  # singular: refused
    e.instance(0, t=(0, 0, -3), scale=(1, 0, 1))  # zero scale: refused
    e.render()
    s["raw_and_singular_transforms"] = e

    e = lit_scene(Encoder())
    p, t = grid(4)
    for i in range(8):
        e.mesh(p, t).instance(i, t=(-1.5 + (i % 4), -0.5 + i // 4, -6), scale=(0.4, 0.4, 0.4))
    e.render(bounces=1, bounce_samples=8, threads=2)
    s["max_triangles"] = e

    e = lit_scene(Encoder(), sun=False)
    e.light("sun", energy=2.0, direction=(0, 1, -1), angle=0.5)
    e.light("point", energy=200.0, position=(0, 0, -3.5), radius=1.0)  # a light inside the geometry
    e.mesh(*cube(1.0)).instance(0, t=(0, 0, -4)).render(bounces=1, bounce_samples=2, pruning="exact")
    s["light_inside_object"] = e

    e = Encoder()
    e.world((0.5, 0.5, 0.5), 4.0).mesh(*quad()).instance(0, t=(0, 0, -4)).render(bands=8, shadows=False)
    s["ambient_only"] = e

    e = lit_scene(Encoder())
    e.mesh(*quad()).instance(0, t=(0, 0, -4))
    e.camera(clip_start=5.0, clip_end=6.0).render()  # everything clipped
    e.camera(clip_start=2.0, clip_end=1.0).render()  # refused
    s["clip_range"] = e

    # Artist controls: every one on, then hulls in pixels with anti-aliasing, then the two settings that
    # suspend pruning, then values the core must refuse.
    p, t, n = sphere()
    e = lit_scene(Encoder())
    e.controls(
        softness=0.1,
        specular_size=0.4,
        specular_threshold=0.1,
        rim_width=0.3,
        rim_facing=True,
        emission=(0.2, 0, 0),
        emission_strength=0.5,
        receives_shadows=False,
        hull=True,
        hull_width=0.05,
        casts_shadows=False,
        object_outline_width=2.0,
        object_outline_color=(1, 0, 0),
        light_cast_shadows=False,
        antialias=2,
        reference_height=8,
        falloff_start=3.0,
        falloff_end=6.0,
        falloff_min=0.5,
    )
    e.material((0.8, 0.5, 0.3)).light("point", energy=300.0, position=(1.0, 1.0, 0.0))
    e.mesh(p, t, normals=n).instance(0, t=(0, 0, -4), materials=[0])
    e.mesh(*quad(6.0)).instance(1, t=(0, 0, -6), materials=[0])
    e.render(bounces=1, pruning="exact").render(bounces=1, pruning="off", region=(2, 3, 12, 11))
    e.controls(hull=True, hull_width=0.5, hull_pixels=True, antialias=4, silhouette=False)
    e.material((0.3, 0.6, 0.9)).instance(0, t=(1, 0, -5), materials=[1]).render(pruning="exact")
    e.controls(per_light_bands=True, lighting_pass=True).render(pruning="exact")
    e.controls(softness=-1.0, hull_width=-1.0).material().render()  # refused material
    s["artist_controls"] = e
    return s


# ---------------------------------------------------------------------------------------------- crashes


def crash_reproducers():
    """The inputs that broke the core (native/fuzz/crashes/README.md), re-encoded from what the fuzzer
    found so that they survive changes of the byte format: regenerate them with the seeds."""
    s = {}

    d = 5.5e-40  # a denormal: two centroids this far apart make the BVH's bin scale infinite
    e = lit_scene(Encoder())
    e.mesh([(0, 0, 0), (0, 1, 0), (0, 0, 1), (d, 0, 0), (d, 1, 0), (d, 0, 1)], [(0, 1, 2), (3, 4, 5)])
    e.instance(0, t=(0, 0, -4)).render()
    s["bvh-bin-index-float-cast-overflow"] = e

    # An orthographic camera whose Y axis has a component of 1.25e33 (as the fuzzer found it).
    e = Encoder()
    e.mesh(
        [
            (-1.7833333, -1.4, -2),
            (-2, -1.1666666, -1.1833333),
            (0.35, -1.4, -0.033333335),
            (-0.033333335, -0.033333335, -0.033333335),
            (-0.033333335, -0.033333335, -0.033333335),
            (-0.033333335, -0.033333335, 1.4),
            (-0.73333335, 0.6333333, -0.1),
            (-1.7, 1.1833333, -1.8833333),
            (-1.9666667, -1.8833333, -1.95),
            (-1.95, -1.8833333, -1.8666667),
            (-2, -2, -2),
            (-2, -2, -2),
        ],
        [(0, 0, 7), (5, 9, 10), (5, 10, 1), (1, 10, 6), (6, 11, 7), (7, 11, 0), (7, 0, 8)],
    )
    e.instance(
        0,
        matrix=[
            (0.431565166, -1.4926666, -0.807545125, -3.73333335),
            (-0.820440888, 0.512081683, -1.51223159, -3.5666666),
            (-1.48429382, -0.717051804, 0.60108608, -3.70000005),
            (0, 0, 0, 1),
        ],
    )
    e.camera(
        "orthographic",
        matrix=[
            (-1.42499995, 0, -0.0500000045, -0.0500000045),
            (2.0999999, -1.67499995, 1.80000007, -0.625),
            (-1.44999993, 1.24971455e33, -0.0500000045, -0.0500000045),
            (-0.0500000045, -0.0500000045, -0.0500000045, -0.0500000045),
        ],
        lens=95.3052,
        sensor_width=24.2209,
        sensor_height=24.2209,
        fit="horizontal",
        shift=(-0.0166667, -0.0166667),
        ortho_scale=9.53052,
        clip_start=0.947791,
        clip_end=474.422,
        pixel_aspect=2.02711,
    )
    e.render(
        13,
        1,
        bands=1,
        tau=0.01,
        shadows=False,
        bounces=0,
        bounce_samples=0,
        threads=0,
        tile_size=1,
        outline=False,
        pruning="off",
    )
    s["camera-huge-axis-nan-depth"] = e

    # A triangle with a vertex at 1e30: its cross product is finite, its squared length is not.
    e = lit_scene(Encoder())
    p, t = quad()
    e.mesh([(1e30, 0, 0)] + p[1:], t).instance(0, t=(0, 0, -4)).render()
    s["huge-triangle-zero-normal"] = e

    # Two instances squashing the object x axis to ~1e-38; exact pruning differs from pruning off.
    e = Encoder().world((0.101961, 0.101961, 0.121569), 1.0)
    e.light("sun", color=(1.00392, 1.00392, 1.00392), energy=3.0, direction=(0.3, -0.2, -1.0), radius=0.0)
    e.mesh([(1, 0, 1), (1, 1, -2), (-1.98333335, 0, 0)], [(0, 1, 2)])
    e.instance(
        0,
        matrix=[
            (1.47756974e-38, 0.778836668, 0, 0.4),
            (6.24706422e-39, -1.84212196, 0, 0.1),
            (0, 0, -1.98333335, 0),
            (0, 0, 0, 1),
        ],
    )
    e.instance(
        0,
        matrix=[
            (1.0058938e-38, 1.29124093, 0, 0.696534276),
            (1.03570698e-38, -1.25407195, 0, 0.323086083),
            (0, 0, -1.78499997, 0),
            (0, 0, 0, 1),
        ],
    )
    e.render(
        16,
        16,
        bands=2,
        tau_auto=True,
        shadows=False,
        bounces=1,
        bounce_samples=1,
        threads=0,
        tile_size=1,
        outline=False,
        pruning="exact",
    )
    s["exact-pruning-near-singular-instance"] = e

    # No lights, and a soft band edge around the ambient value (the bounds never decide it): exact pruning's
    # bounce samples took references into the empty per-light arrays (UBSan).
    e = Encoder().world((0.3, 0.3, 0.3), 1.0).controls(softness=0.5)
    e.material()
    e.mesh(*octahedron()).instance(0, t=(0, 0, -4), materials=(0,))
    e.render(16, 16, bands=2, shadows=False, bounces=1, bounce_samples=2, pruning="exact")
    s["bounces-without-lights"] = e
    return s


def main() -> int:
    if OUT.exists():
        shutil.rmtree(OUT)
    OUT.mkdir(parents=True)
    for name, enc in sorted(seeds().items()):
        (OUT / name).write_bytes(bytes(enc.out))
    print(f"make_corpus: wrote {len(list(OUT.iterdir()))} seeds to {OUT}")
    CRASHES.mkdir(exist_ok=True)
    for name, enc in sorted(crash_reproducers().items()):
        (CRASHES / name).write_bytes(bytes(enc.out))
    print(f"make_corpus: wrote {len(crash_reproducers())} reproducers to {CRASHES}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
