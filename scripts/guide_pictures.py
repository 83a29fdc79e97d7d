"""Regenerates the guide's transparency pictures (docs/guide.md, "Transparency") with the core alone:

- docs/guide/alpha-clip.png: the VRM avatar (../shared/assets/cryptovoxels.vrm) among alpha-clipped leaf cards
  (a procedural leaf texture's alpha on plain quads) whose shadows have the leaves' shapes, behind a
  half-transparent (blend) pane;
- docs/guide/coloured-light.png: the same scene under a warm sun and a blue point light.

Usage: .venv/bin/python scripts/guide_pictures.py [--out docs/guide]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

import celbound
from celbound import primitives as prim

ROOT = Path(__file__).resolve().parents[1]
VRM = ROOT.parent / "shared" / "assets" / "cryptovoxels.vrm"


def leaf_texture(n: int = 128) -> np.ndarray:
    """RGBA: three green leaves (alpha 1) on alpha 0, each a pointed ellipse with a lighter midrib."""
    v, u = (np.mgrid[0:n, 0:n] + 0.5) / n
    rgba = np.zeros((n, n, 4), np.float32)
    for cx, cy, angle in ((0.3, 0.35, 0.6), (0.68, 0.4, -0.5), (0.5, 0.72, 0.1)):
        c, s = math.cos(angle), math.sin(angle)
        x, y = (u - cx) * c + (v - cy) * s, -(u - cx) * s + (v - cy) * c
        width = 0.11 * np.clip(1.0 - (x / 0.24) ** 2, 0.0, 1.0)  # pointed at both tips
        inside = (np.abs(x) < 0.24) & (np.abs(y) < width)
        rib = inside & (np.abs(y) < 0.008)
        rgba[inside] = (0.15, 0.55, 0.12, 1.0)
        rgba[rib] = (0.45, 0.8, 0.3, 1.0)
    return rgba


def add_vrm(scene: celbound.Scene, material: int) -> None:
    import trimesh  # requirements-dev.txt

    loaded = trimesh.load(VRM, file_type="glb", process=False)
    (geometry,) = loaded.geometry.values()
    p = np.asarray(geometry.vertices, dtype=np.float64)
    # glTF is +Y up and faces +Z: turn it to Blender's +Z up, facing -Y (towards the camera).
    p = np.stack([p[:, 0], -p[:, 2], p[:, 1]], axis=1)
    mesh = scene.add_mesh(p, np.asarray(geometry.faces), normals=None)
    scene.add_instance(mesh, transform=prim.transform((0.0, 0.0, 0.0), (1.2, 1.2, 1.2)), materials=[material])


def card(scene: celbound.Scene, material: int, centre, size: float, angle: float) -> None:
    """A vertical square card facing -Y (turned by `angle` about Z), uv 0..1 across it."""
    h = size / 2
    p = np.array([[-h, 0, -h], [h, 0, -h], [h, 0, h], [-h, 0, h]], dtype=float)
    uv = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
    m = prim.transform(centre, rotation_z=angle)
    mesh = scene.add_mesh(
        p, np.array([[0, 1, 2], [0, 2, 3]]), normals=np.tile([0.0, -1.0, 0.0], (4, 1)), uvs=uv
    )
    scene.add_instance(mesh, transform=m, materials=[material])


def build(coloured: bool) -> celbound.Scene:
    scene = celbound.Scene()
    scene.set_world(color=(0.55, 0.65, 0.8), strength=0.35)
    ground = scene.add_material(base_color=(0.85, 0.8, 0.7), bands=3)
    body = scene.add_material(base_color=(0.9, 0.75, 0.65), shade_color=(0.45, 0.3, 0.35), bands=3)
    leaves = scene.add_material(
        base_color=(1.0, 1.0, 1.0), texture=leaf_texture(), alpha_mode="clip", alpha_threshold=0.5, bands=2
    )
    glass = scene.add_material(base_color=(0.6, 0.85, 1.0), alpha=0.35, alpha_mode="blend", outline=False)
    p, t, n = prim.plane(30.0)
    scene.add_instance(scene.add_mesh(p, t, normals=n), materials=[ground])
    add_vrm(scene, body)
    for x, y, z, s, a in (
        (-1.3, 0.4, 0.9, 1.2, 0.3),
        (1.25, 0.2, 0.75, 1.0, -0.4),
        (-0.6, 1.2, 1.5, 1.4, 0.1),
        (0.9, 1.1, 1.6, 1.3, -0.2),
        (1.7, -0.6, 0.5, 0.8, 0.8),
    ):
        card(scene, leaves, (x, y, z), s, a)
    pane = scene.add_mesh(*prim.plane(0.7)[:2])
    scene.add_instance(
        pane, transform=prim.transform((-0.35, -1.0, 0.45)) @ _rot_x(math.pi / 2), materials=[glass]
    )
    if coloured:
        scene.add_light("sun", energy=3.2, color=(1.0, 0.62, 0.3), direction=(0.5, 0.7, -0.6))
        scene.add_light(
            "point", energy=450.0, color=(0.25, 0.45, 1.0), position=(-2.5, -2.0, 2.2), radius=0.1
        )
    else:
        scene.add_light("sun", energy=3.5, direction=(0.5, 0.7, -0.6))
    scene.set_camera(prim.look_at((0.4, -5.2, 1.6), (0.0, 0.0, 0.95)), lens=40.0)
    return scene


def _rot_x(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    m = np.eye(4)
    m[1, 1], m[1, 2], m[2, 1], m[2, 2] = c, -s, s, c
    return m


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "guide")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    settings = dict(width=480, height=360, bands=3, shadows=True, bounces=0, antialias=2, outline_width=1.5)
    for name, coloured in (("alpha-clip.png", False), ("coloured-light.png", True)):
        result = celbound.render(build(coloured), celbound.RenderSettings(**settings))
        celbound.write_png(str(args.out / name), result.image)
        print(args.out / name, f"{result.stats['time_total']:.2f} s")


if __name__ == "__main__":
    main()
