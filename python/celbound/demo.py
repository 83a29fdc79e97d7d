"""The demo scene through the core alone: toon figures from primitives on a ground, a sun, outlines.

``python -m celbound.demo --output out/demo.png`` renders it and prints the statistics.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time

import numpy as np

from . import primitives as prim
from .image import write_png
from .render import render
from .scene import Scene
from ._core import RenderSettings


def build_demo_scene() -> Scene:
    scene = Scene()
    ground_mat = scene.add_material(base_color=(0.55, 0.75, 0.45))
    body_mats = [
        scene.add_material(base_color=c)
        for c in ((0.9, 0.35, 0.3), (0.3, 0.55, 0.9), (0.95, 0.8, 0.3), (0.7, 0.4, 0.85))
    ]
    white = scene.add_material(base_color=(0.95, 0.95, 0.95))
    dark = scene.add_material(base_color=(0.1, 0.1, 0.12))

    ground = scene.add_mesh(*prim.plane(40.0, 8)[:2])
    scene.add_instance(ground, object_id=0, materials=[ground_mat])

    figures = prim.FigureMeshes(scene, detail=48)
    crate = scene.add_mesh(*prim.box((1.0, 1.0, 1.0))[:2])
    object_id = 1
    for k, x in enumerate((-4.5, -1.5, 1.5, 4.5)):
        prim.add_figure(scene, figures, (x, 0.0, 0.0), body_mats[k], white, dark, object_id=object_id)
        object_id += 1
    rng = np.random.default_rng(7)
    for _ in range(12):
        x, y = rng.uniform(-9.0, 9.0), rng.uniform(2.5, 9.0)
        s = rng.uniform(0.6, 1.3)
        m = prim.transform((x, y, 0.5 * s), (s, s, s), rng.uniform(0.0, math.pi))
        scene.add_instance(crate, transform=m, object_id=object_id, materials=[white])
        object_id += 1

    scene.add_light("sun", direction=(0.45, 0.6, -0.65), energy=3.5, angle=math.radians(1.0))
    scene.set_world(color=(0.55, 0.65, 0.8), strength=0.25)
    scene.set_camera(prim.look_at((0.0, -13.0, 4.5), (0.0, 0.0, 1.8)), lens=35.0)
    return scene


def demo_settings(width: int, height: int) -> RenderSettings:
    return RenderSettings(
        width=width,
        height=height,
        bands=3,
        shadows=True,
        bounces=1,
        bounce_samples=8,
        outline=True,
        outline_width=0.002,
        outline_width_relative=True,
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", default="out/demo.png")
    parser.add_argument("--width", type=int, default=1280)
    parser.add_argument("--height", type=int, default=720)
    args = parser.parse_args(argv)
    scene = build_demo_scene()
    start = time.perf_counter()
    result = render(scene, demo_settings(args.width, args.height))
    elapsed = time.perf_counter() - start
    import os

    os.makedirs(os.path.dirname(os.path.abspath(args.output)), exist_ok=True)
    write_png(args.output, result.image)
    print(f"wrote {args.output} ({args.width}x{args.height}) in {elapsed:.3f} s")
    print(json.dumps(result.stats, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
