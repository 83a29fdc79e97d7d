"""Scenes from the shared models (../shared/assets) for the fidelity check: the Cornell box with its
light, and Spot on a ground plane under a sun. A small OBJ reader (positions, faces with negative indices,
usemtl groups with the MTL's Kd), so that the bench needs no mesh library."""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from .. import primitives as prim
from ..scene import Scene

# Run from the repository root (../shared beside it), or say where: CELBOUND_ASSETS.
ASSETS = Path(os.environ.get("CELBOUND_ASSETS", Path.cwd().parent / "shared" / "assets"))


def _read_mtl(path: Path) -> dict[str, tuple[float, float, float]]:
    colours, name = {}, None
    for line in path.read_text().splitlines():
        tokens = line.split()
        if tokens[:1] == ["newmtl"]:
            name = tokens[1]
        elif tokens[:1] == ["Kd"] and name:
            colours[name] = tuple(float(t) for t in tokens[1:4])
    return colours


def read_obj(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str]]:
    """Positions (N, 3), triangles (M, 3) (polygons fanned), a material slot per triangle, slot names."""
    positions, triangles, slots, names = [], [], [], []
    slot = 0
    for line in path.read_text().splitlines():
        tokens = line.split()
        if not tokens:
            continue
        if tokens[0] == "v":
            positions.append([float(t) for t in tokens[1:4]])
        elif tokens[0] == "usemtl":
            if tokens[1] not in names:
                names.append(tokens[1])
            slot = names.index(tokens[1])
        elif tokens[0] == "f":
            idx = [int(c.split("/")[0]) for c in tokens[1:]]
            idx = [i - 1 if i > 0 else len(positions) + i for i in idx]
            for k in range(1, len(idx) - 1):
                triangles.append([idx[0], idx[k], idx[k + 1]])
                slots.append(slot)
    return (
        np.asarray(positions, np.float32),
        np.asarray(triangles, np.int32),
        np.asarray(slots, np.int32),
        names,
    )


def _require(name: str) -> Path:
    path = ASSETS / name
    if not path.exists():
        raise FileNotFoundError(f"{name} not found in {ASSETS} (the shared models)")
    return path


def cornell() -> Scene:
    positions, triangles, slots, names = read_obj(_require("CornellBox-Original.obj"))
    colours = _read_mtl(_require("CornellBox-Original.mtl"))
    scene = Scene()
    scene.set_world(color=(0.0, 0.0, 0.0), strength=0.0)
    materials = [scene.add_material(base_color=colours.get(n, (0.8, 0.8, 0.8))) for n in names]
    mesh = scene.add_mesh(positions, triangles, material_indices=slots)
    scene.add_instance(mesh, materials=materials)
    lo, hi = positions.min(axis=0), positions.max(axis=0)
    centre = (lo + hi) / 2
    scene.add_light("point", position=tuple(centre + [0.0, 0.85 * (hi - lo)[1] / 2, 0.0]), energy=40.0)
    scene.set_camera(
        prim.look_at(tuple(centre + [0.0, 0.0, 3.4]), tuple(centre), up=(0.0, 1.0, 0.0)), lens=35
    )
    return scene


def spot_on_ground() -> Scene:
    positions, triangles, _, _ = read_obj(_require("spot_triangulated.obj"))
    positions = positions[:, [0, 2, 1]] * np.array([1.0, -1.0, 1.0], np.float32)  # y-up → z-up
    positions[:, 2] -= positions[:, 2].min()
    scene = Scene()
    scene.set_world(color=(0.3, 0.35, 0.4), strength=0.3)
    cow = scene.add_material(base_color=(0.9, 0.85, 0.8))
    ground = scene.add_material(base_color=(0.6, 0.6, 0.6))
    scene.add_instance(scene.add_mesh(positions, triangles), materials=[cow])
    scene.add_instance(scene.add_mesh(*prim.plane(4.0)), materials=[ground])
    scene.add_light("sun", direction=(-0.5, -0.8, -1.0), energy=3.0)
    eye = (2.2 * math.cos(0.6), -2.2 * math.sin(0.6) - 1.0, 1.4)
    scene.set_camera(prim.look_at(eye, (0.0, 0.0, 0.5)), lens=40)
    return scene


def asset_scene(name: str) -> Scene:
    return {"cornell": cornell, "spot": spot_on_ground}[name]()
