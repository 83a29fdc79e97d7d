"""Real models from ../shared/assets (SOURCES.md) render at a small size with shadows and one bounce."""

from __future__ import annotations

import io
import math
from dataclasses import dataclass, field

import celbound
import numpy as np
import pytest

from .scenes import ASSETS, look_at, normalize, require_asset, vertex_normals

trimesh = pytest.importorskip("trimesh")
PIL_Image = pytest.importorskip("PIL.Image")

W, H = 160, 120


@dataclass
class Model:
    positions: np.ndarray
    triangles: np.ndarray
    normals: np.ndarray | None = None
    uvs: np.ndarray | None = None
    material_indices: np.ndarray | None = None
    materials: list[dict] = field(default_factory=list)
    up: tuple = (0.0, 1.0, 0.0)


def _absolute_obj_text(path):
    """The OBJ text with relative (negative) face indices made absolute and whitespace normalised.

    trimesh 4.5 neither resolves relative indices ("f -4 -3 -2 -1", as in the Cornell box) nor reads
    tab-separated vertex lines; this is a rewrite of those two things, the parsing stays trimesh's.
    """
    out, nv, nvt, nvn = [], 0, 0, 0
    for line in path.read_text().splitlines():
        tokens = line.split()
        if not tokens:
            out.append("")
            continue
        key = tokens[0]
        nv += key == "v"
        nvt += key == "vt"
        nvn += key == "vn"
        if key == "f":
            fixed = []
            for corner in tokens[1:]:
                parts = corner.split("/")
                for slot, count in zip(range(len(parts)), (nv, nvt, nvn)):
                    if parts[slot] and int(parts[slot]) < 0:
                        parts[slot] = str(count + 1 + int(parts[slot]))
                fixed.append("/".join(parts))
            tokens = ["f"] + fixed
        out.append(" ".join(tokens))
    return "\n".join(out) + "\n"


def load_single_mesh(name, smooth=False, with_uvs=False, up=(0.0, 1.0, 0.0)):
    mesh = trimesh.load(str(require_asset(name)), force="mesh", process=False)
    model = Model(np.asarray(mesh.vertices), np.asarray(mesh.faces), up=up)
    if smooth:
        model.normals = vertex_normals(model.positions, model.triangles)
    if with_uvs:
        model.uvs = np.asarray(mesh.visual.uv)
    return model


def load_bunny():
    return load_single_mesh("stanford-bunny.obj")


def load_teapot():
    return load_single_mesh("teapot.obj", smooth=True)


def load_spot():
    model = load_single_mesh("spot_triangulated.obj", smooth=True, with_uvs=True)
    image = PIL_Image.open(require_asset("spot_texture.png")).convert("RGB")
    texture = (np.asarray(image, dtype=np.float32) / 255.0) ** 2.2  # sRGB-ish 8 bit -> linear
    model.materials = [dict(base_color=(1.0, 1.0, 1.0), texture=texture)]
    model.material_indices = np.zeros(len(model.triangles), np.int32)
    return model


def load_cornell_box():
    path = require_asset("CornellBox-Original.obj")
    require_asset("CornellBox-Original.mtl")
    scene = trimesh.load(
        io.BytesIO(_absolute_obj_text(path).encode()),
        file_type="obj",
        resolver=trimesh.resolvers.FilePathResolver(str(ASSETS)),
        process=False,
        force="scene",
    )
    positions, triangles, slots, materials = [], [], [], []
    offset = 0
    for slot, (name, geom) in enumerate(scene.geometry.items()):
        positions.append(np.asarray(geom.vertices))
        triangles.append(np.asarray(geom.faces) + offset)
        slots.append(np.full(len(geom.faces), slot))
        offset += len(geom.vertices)
        kd = np.asarray(geom.visual.material.diffuse[:3], dtype=float) / 255.0
        materials.append(dict(base_color=tuple(kd)))
    assert len(materials) == 8, list(scene.geometry)  # SOURCES.md: 8 materials
    return Model(
        np.vstack(positions),
        np.vstack(triangles),
        material_indices=np.concatenate(slots),
        materials=materials,
    )


LOADERS = {"bunny": load_bunny, "spot": load_spot, "teapot": load_teapot, "cornell": load_cornell_box}
EXPECTED_TRIANGLES = {"bunny": 69451, "spot": 5856, "teapot": 6320, "cornell": 36}


def render_model(model, name, **settings_kw):
    scene = celbound.Scene()
    scene.set_world(color=(0.3, 0.35, 0.4), strength=0.3)
    mat_ids = [scene.add_material(**m) for m in model.materials]
    mesh = scene.add_mesh(
        model.positions,
        model.triangles,
        normals=model.normals,
        uvs=model.uvs,
        material_indices=model.material_indices,
    )
    scene.add_instance(mesh, materials=mat_ids or None)

    lo, hi = model.positions.min(axis=0), model.positions.max(axis=0)
    centre, radius = (lo + hi) / 2, float(np.linalg.norm(hi - lo)) / 2
    fov = math.radians(40.0)
    if name == "cornell":  # look into the open side of the box
        eye = centre + np.array([0.0, 0.0, 3.4])
        scene.add_light("point", position=tuple(centre + [0.0, 0.85 * (hi - lo)[1] / 2, 0.0]), energy=40.0)
    else:
        eye = centre + normalize((0.35, 0.3, 1.0)) * radius / math.tan(fov / 2) * 1.1
        scene.add_light("sun", direction=tuple(-normalize((0.5, 1.0, 0.8))), energy=3.0)
    scene.set_camera(
        transform=look_at(eye, centre, up=model.up),
        type="perspective",
        fov=fov,
        clip_start=radius * 0.01,
        clip_end=radius * 100,
    )
    kw = dict(width=W, height=H, shadows=True, bounces=1, bounce_samples=4, bands=3)
    kw.update(settings_kw)
    return celbound.render(scene, celbound.RenderSettings(**kw))


@pytest.mark.parametrize("name", list(LOADERS))
def test_asset_renders(name):
    model = LOADERS[name]()
    assert len(model.triangles) == EXPECTED_TRIANGLES[name]
    res = render_model(model, name)
    obj = res.passes["object"]
    hit = obj >= 0
    assert 0.05 < hit.mean(), f"{name}: the model should fill part of the view ({hit.mean():.3f})"
    if name == "cornell":
        assert hit.mean() > 0.6, "the box fills most of the view"
    assert np.all(np.isfinite(res.image)) and res.image.dtype == np.float32
    assert np.all(np.isfinite(res.passes["depth"][hit]))
    np.testing.assert_allclose(np.linalg.norm(res.passes["normal"][hit], axis=-1), 1.0, atol=1e-3)
    assert np.all(res.passes["band"][hit] >= 0) and np.all(res.passes["band"][hit] <= 2)
    # The lighting is not flat: both lit and shadowed bands appear.
    assert len(np.unique(res.passes["band"][hit])) >= 2
    stats = res.stats
    assert stats["triangles_instanced"] == stats["triangles"]
    n = len(model.triangles)
    assert stats["triangles"] in (
        n,
        n - stats["triangles_degenerate"],
    )  # counted with or without skipped ones
    assert stats["rays_shadow"] > 0 and stats["indirect_probes"] > 0  # one bounce, from the irradiance cache


def test_cornell_box_shows_its_material_colours():
    res = render_model(load_cornell_box(), "cornell", outline=False)
    img, hit = res.image, res.passes["object"] >= 0
    rgb = img[hit][:, :3]
    reddish = (rgb[:, 0] > 2 * rgb[:, 1]) & (rgb[:, 0] > 2 * rgb[:, 2])
    greenish = (rgb[:, 1] > 1.5 * rgb[:, 0]) & (rgb[:, 1] > 1.5 * rgb[:, 2])
    assert reddish.mean() > 0.05 and greenish.mean() > 0.05, (reddish.mean(), greenish.mean())
    # The red wall is on the left (x < 0), the green one on the right.
    cols = np.nonzero(hit)[1]
    assert cols[reddish].mean() < W / 2 < cols[greenish].mean()


def test_spot_shows_its_texture():
    model = load_spot()
    textured = render_model(model, "spot", outline=False)
    hit = textured.passes["object"] >= 0
    colours = np.unique(np.round(textured.image[hit][:, :3] * 255).astype(int), axis=0)
    assert len(colours) > 50, f"only {len(colours)} distinct colours on the textured model"
    # Control: without the texture the toon shading gives one colour per band.
    model.materials = [dict(base_color=(1.0, 1.0, 1.0))]
    plain = render_model(model, "spot", outline=False)
    plain_hit = plain.passes["object"] >= 0
    # (by luminance: the bluish world's tint varies the hue within a band, not a white material's luminance)
    rgb = plain.image[plain_hit][:, :3]
    plain_levels = np.unique(np.round((rgb @ np.array([0.2126, 0.7152, 0.0722])) * 50).astype(int))
    assert len(plain_levels) <= 3
