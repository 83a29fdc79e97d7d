"""Exact pruning's cost on scenes of many point lights: a ground and a box under L lights in a 10 × 10 ×
L/100 grid, 48 × 32 pixels, no bounce, `off` against `exact` (wall time of one render each, after a
warm-up). The per-pixel branch and bound used to sum every light's term again after each shadow ray
(O(L²) a pixel); shade/direct_screen.hpp keeps that to where the sum can decide.

    .venv/bin/python bench/many_lights.py --lights 300,1000,3000
"""

from __future__ import annotations

import argparse
import time

import celbound
from celbound.primitives import look_at


def scene(lights: int) -> celbound.Scene:
    s = celbound.Scene()
    ground = [(-3.0, -3.0, 0.0), (3.0, -3.0, 0.0), (3.0, 3.0, 0.0), (-3.0, 3.0, 0.0)]
    s.add_instance(s.add_mesh(ground, [(0, 1, 2), (0, 2, 3)]))
    corners = [(x, y, z) for z in (0.0, 1.0) for y in (-0.5, 0.5) for x in (-0.5, 0.5)]
    faces = [(0, 2, 1), (1, 2, 3), (4, 5, 6), (5, 7, 6), (0, 1, 4), (1, 5, 4)]
    faces += [(2, 6, 3), (3, 6, 7), (0, 4, 2), (2, 4, 6), (1, 3, 5), (3, 7, 5)]
    s.add_instance(s.add_mesh(corners, faces))
    for i in range(lights):
        s.add_light("point", position=(i % 10 - 5.0, i // 10 % 10 - 5.0, 3.0 + i // 100 * 0.1), energy=1.0)
    s.set_camera(transform=look_at((4.0, -5.0, 3.0), (0.0, 0.0, 0.5)), lens=35.0)
    return s


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--lights", default="300,1000,3000")
    args = p.parse_args()
    print("| lights | off s | exact s | shadow rays off → exact |")
    print("|---:|---:|---:|---|")
    for n in (int(v) for v in args.lights.split(",")):
        s = scene(n)
        row = {}
        for mode in ("off", "exact"):
            settings = celbound.RenderSettings(width=48, height=32, bounces=0, pruning=mode, threads=2)
            celbound.render(s, settings)
            start = time.perf_counter()
            r = celbound.render(s, settings)
            row[mode] = (time.perf_counter() - start, int(r.stats["rays_shadow"]))
        print(
            f"| {n} | {row['off'][0]:.2f} | {row['exact'][0]:.2f} | {row['off'][1]:,} → {row['exact'][1]:,} |"
        )


if __name__ == "__main__":
    main()
