"""Branch-and-bound pruning (issue #3): `exact` is bit-identical to `off`, `paper` differs in a reported
number of pixels, and camera-only changes reuse node results without changing the image."""

from __future__ import annotations


import numpy as np
import pytest

import celbound
from celbound import primitives as prim

from . import scenes
from .scenes import require_asset, vertex_normals

PASSES = ("depth", "normal", "band", "outline", "object")


def assert_identical(a: celbound.RenderResult, b: celbound.RenderResult) -> None:
    """Bit-for-bit equality of the image and every pass the unpruned renderer makes."""
    diff = np.any(a.image != b.image, axis=-1)
    assert not diff.any(), f"{int(diff.sum())} pixels of the image differ"
    for name in PASSES:
        x, y = a.passes[name], b.passes[name]
        assert x.dtype == y.dtype and x.shape == y.shape
        assert np.array_equal(x, y), f"pass {name!r} differs in {int(np.sum(x != y))} values"


def render(scene, **kw) -> celbound.RenderResult:
    return celbound.render(scene, celbound.RenderSettings(**kw))


def random_rotation(rng) -> np.ndarray:
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def random_mesh(rng):
    kind = rng.integers(0, 5)
    if kind == 0:
        return prim.uv_sphere(1.0, int(rng.integers(8, 40)), int(rng.integers(5, 20)))
    if kind == 1:
        return prim.box(tuple(rng.uniform(0.3, 2.0, size=3)))
    if kind == 2:
        return prim.torus(
            1.0, float(rng.uniform(0.1, 0.5)), int(rng.integers(8, 32)), int(rng.integers(4, 12))
        )
    if kind == 3:  # a bumpy height field with smooth normals
        p, t, n = prim.plane(4.0, int(rng.integers(3, 16)))
        p = p.copy()
        p[:, 2] = 0.3 * np.sin(p[:, 0] * rng.uniform(0.5, 3)) * np.cos(p[:, 1] * rng.uniform(0.5, 3))
        return p, t, None
    # a random triangle soup, flat-shaded
    m = int(rng.integers(5, 60))
    p = rng.uniform(-1.0, 1.0, size=(3 * m, 3))
    return p, np.arange(3 * m).reshape(m, 3), None


def random_controls(rng) -> dict:
    """Random values of the artist controls of a material, each on or off."""
    on = rng.uniform(size=6) < 0.6
    kwargs = {}
    if on[0]:
        kwargs["softness"] = float(rng.uniform(0.0, 0.3))
    if on[1]:
        kwargs |= dict(
            specular_size=float(rng.uniform(0.05, 0.8)), specular_threshold=float(rng.uniform(0, 0.5))
        )
    if on[2]:
        kwargs |= dict(rim_width=float(rng.uniform(0.05, 0.6)), rim_facing_light=bool(rng.uniform() < 0.5))
    if on[3]:
        kwargs |= dict(
            emission_color=tuple(rng.uniform(0, 1, size=3)), emission_strength=float(rng.uniform(0, 0.5))
        )
    kwargs["receives_shadows"] = bool(on[4])
    if on[5]:
        pixels = bool(rng.uniform() < 0.5)
        kwargs |= dict(
            hull=True,
            hull_width_pixels=pixels,
            hull_width=float(rng.uniform(0.5, 3) if pixels else rng.uniform(0.01, 0.2)),
        )
    return kwargs


def random_scene(seed: int, controls: bool = False) -> celbound.Scene:
    """A random scene; with `controls`, random artist controls on its materials, objects and lights (drawn from
    a second generator, so that the scene is otherwise the one without them)."""
    rng = np.random.default_rng(seed)
    crng = np.random.default_rng(seed + 7919) if controls else None
    scene = celbound.Scene()
    materials = []
    for k in range(int(rng.integers(1, 5))):
        kwargs = {"base_color": tuple(rng.uniform(0.05, 1.0, size=3))}
        choice = rng.integers(0, 4)
        if choice == 1:
            kwargs["thresholds"] = np.sort(rng.uniform(0.0, 1.2, size=int(rng.integers(1, 4))))
        elif choice == 2:
            kwargs["bands"] = int(rng.integers(2, 6))
        elif choice == 3:
            kwargs["texture"] = rng.uniform(0.0, 1.0, size=(4, 4, 3))
        if crng is not None:
            kwargs |= random_controls(crng)
        materials.append(scene.add_material(**kwargs))
    ground = scene.add_mesh(*prim.plane(30.0, 2)[:2])
    scene.add_instance(ground, transform=prim.transform((0, 0, -1.5)), materials=[materials[0]])
    meshes = []
    for _ in range(int(rng.integers(1, 5))):
        p, t, n = random_mesh(rng)
        slots = rng.integers(0, 3, size=len(t))
        uvs = rng.uniform(0, 1, size=(len(p), 2))
        meshes.append(scene.add_mesh(p, t, normals=n, uvs=uvs, material_indices=slots))
    for _ in range(int(rng.integers(1, 12))):
        m = np.eye(4)
        scale = rng.uniform(0.3, 1.5, size=3) * (
            1.0 if rng.uniform() < 0.6 else rng.choice([-1.0, 1.0], size=3)
        )
        if rng.uniform() < 0.4:
            scale[:] = scale[0]  # uniform scale
        m[:3, :3] = random_rotation(rng) @ np.diag(scale)
        m[:3, 3] = rng.uniform(-4, 4, size=3) * (1, 1, 0.3)
        options = {}
        if crng is not None:
            options = dict(
                casts_shadows=bool(crng.uniform() < 0.7), outline_width=float(crng.choice([0.0, 2.0]))
            )
        scene.add_instance(
            int(rng.choice(meshes)),
            transform=m,
            materials=[int(rng.choice(materials)) for _ in range(3)],
            **options,
        )
    for _ in range(int(rng.integers(1, 4))):
        kind = rng.choice(["sun", "point", "spot", "area"])
        pos = rng.uniform(-6, 6, size=3) * (1, 1, 0) + (0, 0, rng.uniform(2, 8))
        direction = -pos + rng.normal(scale=2.0, size=3)
        energy = {"sun": rng.uniform(0.5, 5.0)}.get(kind, rng.uniform(50.0, 3000.0))
        scene.add_light(
            kind,
            position=pos,
            direction=direction,
            energy=float(energy),
            color=tuple(rng.uniform(0.5, 1.0, size=3)),
            spot_size=float(rng.uniform(0.3, 2.5)),
            spot_blend=float(rng.choice([0.0, rng.uniform(0, 1)])),
            size=float(rng.uniform(0.1, 2)),
            cast_shadows=bool(crng.uniform() < 0.7) if crng is not None else True,
        )
    scene.set_world(color=tuple(rng.uniform(0, 1, size=3)), strength=float(rng.uniform(0.0, 0.5)))
    eye = np.array([rng.uniform(-3, 3), -rng.uniform(8, 14), rng.uniform(2, 7)])
    if rng.uniform() < 0.25:
        scene.set_camera(prim.look_at(eye, (0, 0, 0)), type="orthographic", ortho_scale=12.0)
    else:
        scene.set_camera(prim.look_at(eye, (0, 0, 0)), lens=float(rng.uniform(20, 60)))
    return scene


SETTINGS_VARIANTS = [
    dict(bands=2),
    dict(bands=3, hierarchy="octree"),
    dict(bands=4, prune_order="best_first"),
    dict(quantizer="tau", tau=0.25, hierarchy="octree", prune_order="best_first"),
    dict(bands=2, shadows=False, bounces=0),
    dict(bands=2, bvh_cone_split=True),
]


def assert_exact_equals_off_with_a_variant(scene, seed: int) -> None:
    """Exact and off with the settings variant of ``seed`` (SETTINGS_VARIANTS), shadows and one bounce."""
    variant = SETTINGS_VARIANTS[seed % len(SETTINGS_VARIANTS)]
    kw = dict(width=80, height=60, shadows=True, bounces=1, bounce_samples=4, seed=seed) | variant
    off = render(scene, pruning="off", **kw)
    exact = render(scene, pruning="exact", **kw)
    assert_identical(off, exact)
    assert exact.stats["nodes_visited"] > 0


@pytest.mark.parametrize("seed", range(24))
def test_exact_equals_off_on_random_scenes(seed):
    assert_exact_equals_off_with_a_variant(random_scene(seed), seed)


@pytest.mark.parametrize("seed", range(24))
def test_exact_equals_off_on_random_scenes_with_controls(seed):
    scene = random_scene(500 + seed, controls=True)
    variant = SETTINGS_VARIANTS[seed % len(SETTINGS_VARIANTS)]
    kw = (
        dict(width=80, height=60, shadows=True, bounces=1, bounce_samples=4, seed=seed, antialias=seed % 3)
        | variant
    )
    assert_identical(render(scene, pruning="off", **kw), render(scene, pruning="exact", **kw))


@pytest.mark.parametrize("seed", range(12))
def test_exact_equals_off_with_scaled_spots(seed):
    """Spots whose objects are scaled unevenly (elliptical cones, in random frames) light random scenes."""
    scene = random_scene(900 + seed)
    rng = np.random.default_rng(seed)
    for _ in range(int(rng.integers(1, 3))):
        pos = rng.uniform(-4, 4, size=3) * (1, 1, 0) + (0, 0, rng.uniform(3, 7))
        z = pos - rng.normal(scale=1.5, size=3)  # the light's +Z: it points down -Z, at the scene
        z /= np.linalg.norm(z)
        x = np.cross(z, rng.normal(size=3))
        x /= np.linalg.norm(x)
        m = np.eye(4)
        m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = x, np.cross(z, x), z, pos
        scale = np.exp2(rng.uniform(-1.5, 1.5, size=3))
        if seed % 4 == 0:
            scale[2] = 1.0
        scene.add_light(
            "spot",
            transform=m,
            spot_scale=tuple(scale),
            energy=float(rng.uniform(300.0, 3000.0)),
            spot_size=float(rng.uniform(0.4, 2.0)),
            spot_blend=float(rng.choice([0.0, rng.uniform(0, 1)])),
        )
    assert_exact_equals_off_with_a_variant(scene, seed)


@pytest.mark.parametrize("hierarchy", ["bvh", "octree"])
@pytest.mark.parametrize("order", ["depth_first", "best_first"])
@pytest.mark.parametrize("bands,quantizer,tau", [(2, "uniform", 0.05), (3, "uniform", 0.05), (0, "tau", 0.1)])
def test_exact_equals_off_every_hierarchy_and_order(hierarchy, order, bands, quantizer, tau):
    scene = random_scene(1000 + bands)
    kw = dict(width=96, height=72, bands=max(bands, 1), quantizer=quantizer, tau=tau, bounce_samples=4)
    off = render(scene, pruning="off", **kw)
    exact = render(scene, pruning="exact", hierarchy=hierarchy, prune_order=order, **kw)
    assert_identical(off, exact)


def test_queue_order_changes_no_decision():
    scene = random_scene(7)
    a = render(scene, width=96, height=72, prune_order="depth_first", shadows=False, bounces=0)
    b = render(scene, width=96, height=72, prune_order="best_first", shadows=False, bounces=0)
    assert np.array_equal(a.passes["prune"], b.passes["prune"])
    assert a.stats["nodes_pruned"] == b.stats["nodes_pruned"]


SHARED_MODELS = [
    "stanford-bunny.obj",
    "spot_triangulated.obj",
    "teapot.obj",
    "CornellBox-Original.obj",
    "Suzanne.glb",
    "Duck.glb",
    "CesiumMan.glb",
    "cryptovoxels.vrm",
]

# Every artist control on at once (docs/python-api.md, "Artist controls").
CONTROLS = dict(
    softness=0.08,
    specular_size=0.3,
    specular_threshold=0.2,
    specular_color=(1.0, 1.0, 0.8),
    rim_width=0.25,
    rim_color=(0.3, 0.5, 1.0),
    rim_facing_light=True,
    emission_color=(0.05, 0.0, 0.1),
    emission_strength=1.0,
    outline_width=2.0,
    hull=True,
    hull_width=2.0,
    hull_width_pixels=True,
    hull_color=(0.1, 0.0, 0.3),
)
CONTROL_SETTINGS = dict(
    outline_reference_height=48,
    outline_falloff_start=8.0,
    outline_falloff_end=16.0,
    outline_falloff_min=0.5,
)


def _load_asset_scene(name: str, controls: bool = False) -> celbound.Scene:
    trimesh = pytest.importorskip("trimesh")
    path = require_asset(name)
    # A .vrm is a glTF binary: tell trimesh so.
    file_type = "glb" if name.endswith(".vrm") else None
    loaded = trimesh.load(path, file_type=file_type, force="mesh", process=False)
    scene = celbound.Scene()
    mat = scene.add_material(base_color=(0.8, 0.7, 0.6), **(CONTROLS if controls else {}))
    ground_mat = (
        scene.add_material(base_color=(0.5, 0.6, 0.5), receives_shadows=not controls) if controls else mat
    )
    v = np.asarray(loaded.vertices, dtype=np.float64)
    centre = 0.5 * (v.min(0) + v.max(0))
    size = float(np.max(v.max(0) - v.min(0)))
    v = (v - centre) / size * 4.0
    f = np.asarray(loaded.faces)
    # Normals as a user might give them: not unit length, zero where no triangle has area.
    mesh = scene.add_mesh(v, f, normals=vertex_normals(v, f, unit=False))
    scene.add_instance(mesh, materials=[mat])
    # With the controls: the second copy casts no shadows and has lines of its own.
    options = dict(casts_shadows=False, outline_color=(0.6, 0.0, 0.0), outline_width=3.0) if controls else {}
    scene.add_instance(
        mesh, transform=prim.transform((3.0, 1.0, 0.0), (1.0, 0.6, 1.3), 0.7), materials=[mat], **options
    )
    ground = scene.add_mesh(*prim.plane(30.0, 1)[:2])
    scene.add_instance(ground, transform=prim.transform((0, 0, -2.0)), materials=[ground_mat])
    scene.add_light("sun", direction=(0.4, 0.5, -1.0), energy=3.0, cast_shadows=not controls)
    scene.add_light("point", position=(-3.0, -3.0, 4.0), energy=400.0)
    scene.add_light("spot", position=(3.0, -4.0, 5.0), direction=(-0.3, 0.5, -1.0), energy=800.0)
    scene.add_light("area", position=(0.0, -2.0, 6.0), direction=(0, 0.2, -1.0), energy=300.0)
    scene.set_world(color=(1.0, 1.0, 1.0), strength=0.1)
    scene.set_camera(prim.look_at((1.0, -11.0, 4.0), (1.0, 0.0, 0.0)), lens=40.0)
    return scene


@pytest.mark.parametrize("name", SHARED_MODELS)
@pytest.mark.parametrize("hierarchy", ["bvh", "octree"])
def test_exact_equals_off_on_shared_models(name, hierarchy):
    scene = _load_asset_scene(name)
    for bands in (2, 3):
        kw = dict(width=96, height=72, bands=bands, bounce_samples=4, hierarchy=hierarchy)
        assert_identical(render(scene, pruning="off", **kw), render(scene, pruning="exact", **kw))


@pytest.mark.parametrize("name", SHARED_MODELS)
def test_exact_equals_off_with_every_control_on(name):
    scene = _load_asset_scene(name, controls=True)
    for bands, antialias in ((2, 0), (3, 2)):
        kw = dict(width=96, height=72, bands=bands, bounce_samples=4, antialias=antialias, **CONTROL_SETTINGS)
        off, exact = render(scene, pruning="off", **kw), render(scene, pruning="exact", **kw)
        assert_identical(off, exact)
        assert exact.stats["pixels_pruned"] + exact.stats["shadow_rays_skipped"] > 0  # pruning did work


def test_paper_mode_differs_in_a_reported_small_number_of_pixels():
    from celbound.demo import build_demo_scene

    scene = build_demo_scene()
    kw = dict(width=160, height=90, bands=2, bounce_samples=4, indirect="path")
    off = render(scene, pruning="off", **kw)
    paper = render(scene, pruning="paper", paper_verify=True, **kw)
    differing = int(np.count_nonzero(paper.passes["band"] != off.passes["band"]))
    assert paper.stats["paper_pixels_differing"] == differing
    assert 0 < differing < 0.25 * off.stats["pixels_shaded"]
    assert paper.stats["pruned_pixel_percent"] > 0
    assert render(scene, pruning="exact", **kw).stats["paper_pixels_differing"] == -1


def test_camera_only_change_reuses_node_results():
    from celbound.demo import build_demo_scene

    scene = build_demo_scene()
    kw = dict(width=120, height=68, bands=2, shadows=False, bounces=0)
    first = render(scene, **kw)
    assert first.stats["nodes_evaluated"] > 0
    again = render(scene, **kw)
    assert again.stats["nodes_evaluated"] == 0 and again.stats["nodes_reused"] == first.stats["nodes_visited"]
    assert_identical(first, again)
    # Move the camera: results come from the cache where the new view sees the same nodes ...
    scene.set_camera(prim.look_at((2.0, -12.0, 5.0), (0.0, 0.0, 1.5)), lens=35.0)
    moved = render(scene, **kw)
    assert moved.stats["nodes_reused"] > 0
    # ... and the image is the one a fresh scene gives.
    fresh_scene = build_demo_scene()
    fresh_scene.set_camera(prim.look_at((2.0, -12.0, 5.0), (0.0, 0.0, 1.5)), lens=35.0)
    fresh = render(fresh_scene, **kw)
    assert fresh.stats["nodes_reused"] == 0
    assert_identical(moved, fresh)
    assert np.array_equal(moved.passes["prune"], fresh.passes["prune"])
    # A lighting change drops the cached results.
    scene.add_light("point", position=(0.0, -3.0, 3.0), energy=100.0)
    relit = render(scene, **kw)
    assert relit.stats["nodes_reused"] == 0


def test_prune_pass_codes():
    from celbound.demo import build_demo_scene

    # At 480×270: proofs are tried only where a node covers 8 pixels per receiver, which the demo's
    # figures do from about this size on.
    r = render(build_demo_scene(), width=480, height=270, bands=2, bounce_samples=4)
    prune = r.passes["prune"]
    hit = r.passes["object"] >= 0
    assert np.all(prune[~hit] == -1)
    assert set(np.unique(prune[hit])) <= {0, 1, 2, 3, 4}
    # 4: shaded without rays because the shaft proofs answered its shadow tests (the demo's sun proves most
    # of its lit surfaces); those pixels count as decided without rays.
    assert np.sum(prune == 4) > 0
    assert r.stats["pixels_no_rays"] == int(np.sum(prune == 1) + np.sum(prune == 4))
    assert r.stats["pixels_pruned"] == int(np.sum(prune == 0))
    assert r.stats["pixels_shadow_rays"] == int(np.sum(prune == 2))
    assert r.stats["pixels_bounce_rays"] == int(np.sum(prune == 3))
    assert "prune" not in render(build_demo_scene(), width=32, height=18, pruning="off").passes


def test_pruning_saves_rays_without_changing_pixels():
    from celbound.demo import build_demo_scene

    scene = build_demo_scene()
    kw = dict(
        width=160, height=90, bands=2, bounce_samples=8, indirect="path"
    )  # the per-pixel bounce's branch and bound
    off = render(scene, pruning="off", **kw)
    exact = render(scene, pruning="exact", **kw)
    assert_identical(off, exact)
    assert exact.stats["rays_shadow"] + exact.stats["rays_bounce"] < 0.5 * (
        off.stats["rays_shadow"] + off.stats["rays_bounce"]
    )
    assert exact.stats["bounce_samples_skipped"] > 0


def test_tau_auto_follows_webers_law():
    from celbound.demo import build_demo_scene

    scene = build_demo_scene()
    r = render(scene, width=64, height=36, quantizer="tau", tau="auto", bounces=0)
    assert 0.0 < r.stats["tau"] < 0.2
    s = celbound.RenderSettings(tau="auto")
    assert s.tau == "auto"
    s.tau = 0.1
    assert s.tau == pytest.approx(0.1)
    off = render(scene, width=64, height=36, quantizer="tau", tau="auto", bounces=0, pruning="off")
    assert_identical(off, r)


def test_outline_tests_reduced_in_pruned_nodes_give_identical_lines():
    """Inside a pruned node with one material and a narrow cone only depth edges can exist: the outline
    pass tests only depth there, and its lines stay the unpruned ones."""
    from celbound.demo import build_demo_scene

    scene = build_demo_scene()
    for angle in (1.0472, 0.2):  # with a small edge angle fewer nodes qualify
        kw = dict(
            width=200, height=112, bands=2, shadows=False, bounces=0, outline_angle=angle, outline_width=2.0
        )
        off = render(scene, pruning="off", **kw)
        exact = render(scene, pruning="exact", **kw)
        assert_identical(off, exact)
        assert off.stats["outline_tests_reduced"] == 0
        if angle > 1.0:
            assert exact.stats["outline_tests_reduced"] > 0


@pytest.mark.parametrize("seed", [3, 11])
def test_prune_pass_is_the_same_for_every_thread_count(seed):
    """The prune pass runs the visible instances in parallel (issue #16): decisions, proofs and their
    counters, and the image do not depend on the thread count (each render on a fresh copy, so the verdict
    cache starts empty every time)."""
    kw = dict(width=96, height=72, shadows=True, bounces=1, bounce_samples=4, seed=seed, pruning="exact")
    keys = (
        "nodes_total",
        "nodes_visited",
        "nodes_pruned",
        "nodes_evaluated",
        "nodes_proven_lit",
        "nodes_proven_shadowed",
        "shaft_tests",
        "pixels_proof_slack",
        "rays_shadow",
    )
    results = {threads: render(random_scene(seed), threads=threads, **kw) for threads in (1, 2, 4, 7)}
    one = results[1]
    assert one.stats["nodes_visited"] > 0 and one.stats["shaft_tests"] > 0
    for threads, r in results.items():
        assert_identical(one, r)
        for key in keys:
            assert r.stats[key] == one.stats[key], (threads, key)


def _dense_spheres_scene(camera) -> celbound.Scene:
    """Dense spheres on a ground plane under one sun: a pixel or less per triangle from afar, many up close."""
    from .scenes import add_object, plane, uv_sphere

    scene = celbound.Scene()
    ground = scene.add_material(base_color=(0.5, 0.55, 0.5))
    body = scene.add_material(base_color=(0.8, 0.4, 0.3))
    pp, pt, pn, _ = plane(12.0)
    add_object(scene, pp, pt, normals=pn, materials=[ground])
    for i in range(3):
        sp, st, sn = uv_sphere(1.0, center=(3.0 * (i - 1), 0.0, 1.0), n_lon=64, n_lat=32)
        add_object(scene, sp, st, normals=sn, materials=[body])
    scene.add_light("sun", direction=(0.4, 0.6, -0.7), energy=3.0)
    scene.set_world(color=(0.6, 0.7, 0.9), strength=0.2)
    scene.set_camera(camera, lens=50.0)
    return scene


_NEAR = prim.look_at((0.0, -3.2, 1.8), (0.0, 0.0, 1.0))
_FAR = prim.look_at((0.0, -60.0, 30.0), (0.0, 0.0, 1.0))
_DENSE_KW = dict(width=160, height=120, bands=2, shadows=True, bounces=0, pruning="exact")
_PROOF_STATS = (
    "nodes_visited",
    "nodes_pruned",
    "pixels_pruned",
    "pixels_proven_visibility",
    "rays_shadow",
    "shadow_rays_skipped",
    "pixels_shadow_rays",
)


def test_proofs_only_where_their_pixels_pay():
    """A node tries its visibility proofs only where it covers enough of the frame's pixels per receiver
    (kProofPixelsPerReceiver, 4): seen from afar, the spheres' triangles each cover far less than a pixel
    and cost no shaft test; up close the same scene proves its lit sides and skips shadow rays. The
    images stay those of `off` either way."""
    stats = {}
    for name, camera in (("far", _FAR), ("near", _NEAR)):
        exact = render(_dense_spheres_scene(camera), **_DENSE_KW)
        assert_identical(exact, render(_dense_spheres_scene(camera), **{**_DENSE_KW, "pruning": "off"}))
        stats[name] = exact.stats
    far, near = stats["far"], stats["near"]
    # From afar only the ground's cells (large triangles, many pixels each) are worth a proof.
    assert far["shaft_tests"] < far["pixels_shaded"] / 4, far["shaft_tests"]
    assert near["shaft_tests"] > 10 * far["shaft_tests"]
    assert near["pixels_proven_visibility"] > 0.05 * near["pixels_shaded"]


@pytest.mark.parametrize(
    "first, second", [(_NEAR, _FAR), (_FAR, _NEAR)], ids=["near-then-far", "far-then-near"]
)
def test_proofs_a_frame_uses_do_not_depend_on_earlier_frames(first, second):
    """Whether a node uses its proofs depends on this frame's pixels: after a close-up has proven nodes (or
    a distant view has left them untried), the next view's pixels use exactly the proofs a fresh render of
    it uses — the same decisions, shadow rays and prune pass, not the verdicts the earlier frame left."""
    scene = _dense_spheres_scene(first)
    render(scene, **_DENSE_KW)
    scene.set_camera(second, lens=50.0)
    again = render(scene, **_DENSE_KW)
    fresh = render(_dense_spheres_scene(second), **_DENSE_KW)
    assert_identical(again, fresh)
    assert np.array_equal(again.passes["prune"], fresh.passes["prune"])
    for key in _PROOF_STATS:
        assert again.stats[key] == fresh.stats[key], key


@pytest.mark.parametrize("scale", [1e10, 1e14, 1e20])
def test_exact_equals_off_under_a_dome_of_huge_coordinates(scale):
    """A sky-dome sphere of radius 0.6·scale around a small scene (QA: an artist's dome scaled 1e14, which
    the add-on puts in world space). Past ~6e12 the float watertight test overflows and reports no hit, so
    the sun's shadow rays pass the dome; the shaft proof must not call that shadowed (it did)."""
    scene = celbound.Scene()
    p, t, n, _ = scenes.plane(10.0)
    scene.add_instance(scene.add_mesh(p, t, normals=n))
    scene.add_instance(scene.add_mesh(*scenes.box((0.0, 0.0, 0.5), 0.5)))
    p, t, n = scenes.uv_sphere(0.6, n_lon=32, n_lat=16)
    scene.add_instance(scene.add_mesh(p * scale + (0.0, 0.0, 0.6), t, normals=n))
    scene.add_light("sun", direction=(-0.3, 0.4, -1.0), energy=3.0)
    scene.set_camera(scenes.look_at((0, -8, 3), (0, 0, 0.6)), lens=35.0)
    kw = dict(width=96, height=72, shadows=True, bounces=0)
    assert_identical(render(scene, pruning="off", **kw), render(scene, pruning="exact", **kw))


def _ground_under_a_shadowing_plane(ground: tuple, slots, materials: list) -> tuple:
    """Renders off and exact (checked bit-identical) of a ground mesh (positions, triangles) with `slots`
    (material indices or None) and `materials` (their receives_shadows flags) under a plane 3 m up
    that the visibility proofs show shadows all of it from a sun straight above. Returns (off, the ground's
    pixels, exact)."""
    scene = celbound.Scene()
    scene.set_world(color=(0, 0, 0), strength=0.0)
    ids = [scene.add_material(base_color=(0.8, 0.8, 0.8), receives_shadows=r) for r in materials]
    scene.add_instance(scene.add_mesh(*ground, material_indices=slots), materials=ids)
    plain = scene.add_material(base_color=(0.8, 0.8, 0.8))
    p, t, _ = prim.plane(40.0, 1)  # one-sided, above the ground
    scene.add_instance(scene.add_mesh(p, t), transform=prim.transform((0, 0, 3)), materials=[plain])
    scene.add_light("sun", direction=(0, 0, -1), energy=3.0)
    scene.set_camera(prim.look_at((0, -3, 2), (0, 0, 0)), lens=30.0)
    kw = dict(width=64, height=48, bands=2, shadows=True, bounces=0, outline=False)
    off = render(scene, pruning="off", **kw)
    exact = render(scene, pruning="exact", **kw)
    assert_identical(off, exact)
    return off, off.passes["object"] == 0, exact


def test_a_material_that_receives_no_shadows_is_not_proven_shadowed():
    """A ground whose material receives no shadows, under a plane that the visibility proofs show shadows
    it: off renders it lit, and exact must too (a shadowed proof counts only for materials that receive
    shadows)."""
    p, t, _ = prim.plane(4.0, 1)
    off, ground, exact = _ground_under_a_shadowing_plane((p, t), None, [False])
    assert ground.sum() > 1000 and np.all(off.passes["band"][ground] == 1)  # lit: it receives no shadows
    assert np.sum(exact.passes["prune"][ground] == 0) > 1000  # and pruned there


def test_a_mesh_partly_receiving_no_shadows_keeps_both_materials_bands():
    """One ground mesh of two materials, one of which receives no shadows, under a plane that the proofs
    show shadows all of it: off shades the one lit and the other shadowed, and exact must too (a node of
    both materials takes a shadowed verdict for neither)."""
    p, t, _ = prim.plane(4.0, 8)
    slots = (p[t].mean(axis=1)[:, 0] > 0).astype(np.uint32)  # the right half receives no shadows
    off, ground, _ = _ground_under_a_shadowing_plane((p, t), slots, [True, False])
    assert set(np.unique(off.passes["band"][ground])) == {0, 1}


def test_a_huge_ground_triangle_near_the_camera_keeps_its_shadow_rays_own_answer():
    """One ground quad 3 km across seen from near the origin: the watertight test's rounding scales with the
    triangle's coordinates, so a few of off's shadow rays meet the ground itself. The proofs' slack must
    count the triangle's size, so that exact shades those pixels in full and matches off bit for bit."""
    scene = celbound.Scene()
    scene.set_world(color=(0, 0, 0), strength=0.0)
    half = 1500.0
    p = np.array([[-half, -half, 0], [half, -half, 0], [-half, half, 0], [half, half, 0.0]])
    m = np.eye(4)
    m[2, 3] = -0.5
    scene.add_instance(scene.add_mesh(p, np.array([[0, 1, 3], [0, 3, 2]])), transform=m)
    scene.add_light("sun", direction=(2.619, 2.146, -4.831), energy=1.3)
    cam = np.array(
        [
            [0.964, 0.186, -0.188, -0.526],
            [-0.265, 0.679, -0.684, -1.534],
            [0.0, 0.71, 0.704, 1.713],
            [0, 0, 0, 1.0],
        ]
    )
    scene.set_camera(transform=cam, lens=21.0, clip_start=0.001, clip_end=1e5)
    kw = dict(width=96, height=60, bands=8, shadows=True, bounces=0, outline=False)
    off = render(scene, pruning="off", **kw)
    exact = render(scene, pruning="exact", **kw)
    assert_identical(off, exact)
    assert exact.stats["pixels_proof_slack"] > 0  # the proofs' slack did not hold there


@pytest.mark.parametrize("size", [1e-30, 1e-12, 1e-8, 1e-5])
def test_exact_equals_off_for_an_area_light_tiny_for_its_distance(size):
    """Lambert's edge sum cancels for a light far smaller than its distance (a relative error of about
    1e-16 · (d / size)²): off shaded the plane dark where the bounds, and a light of size 0, light it. The
    term is now the far-field one there, so both modes agree and the plane is lit as by size 0."""
    results = []
    for s in (size, 0.0):
        scene = celbound.Scene()
        plane = scene.add_mesh([(-5, -5, 0), (5, -5, 0), (5, 5, 0), (-5, 5, 0)], [(0, 1, 2), (0, 2, 3)])
        scene.add_instance(plane)
        scene.add_light("area", position=(0, 0, 5), direction=(0, 0, -1), size=s, energy=2000.0)
        scene.set_camera(prim.look_at((0, 0.01, 12), (0, 0, 0)), clip_start=0.1, clip_end=100)
        kw = dict(width=64, height=48, shadows=False, bounces=0, bands=2)
        off, exact = render(scene, pruning="off", **kw), render(scene, pruning="exact", **kw)
        assert_identical(off, exact)
        results.append(off)
    assert np.array_equal(results[0].passes["band"], results[1].passes["band"])
    assert (results[0].passes["band"] == 1).mean() > 0.5  # lit, not dark
