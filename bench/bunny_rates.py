"""Primary-ray rate and BVH build rate on the Stanford bunny (issue #2's closing figures):
``.venv/bin/python bench/bunny_rates.py`` (needs ../shared/assets/stanford-bunny.obj and trimesh)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh

import celbound
from celbound import primitives as prim

path = Path(__file__).resolve().parents[1].parent / "shared" / "assets" / "stanford-bunny.obj"
m = trimesh.load(path, force="mesh", process=False)
v = np.asarray(m.vertices)
f = np.asarray(m.faces)
v = (v - v.mean(0)) / np.ptp(v, 0).max() * 4
scene = celbound.Scene()
scene.add_instance(scene.add_mesh(v, f))
scene.set_camera(prim.look_at((0, -6, 1), (0, 0, 0)), lens=40)
first = celbound.render(scene, celbound.RenderSettings(width=8, height=8, pruning="off"))
print(
    f"BVH build: {len(f):,} triangles in {first.stats['time_build']:.3f} s = "
    f"{len(f) / first.stats['time_build'] / 1e6:.2f} Mtris/s"
)
for threads in (1, 2):
    kw = dict(
        width=1920, height=1080, shadows=False, bounces=0, outline=False, pruning="off", threads=threads
    )
    r = min(
        (celbound.render(scene, celbound.RenderSettings(**kw)) for _ in range(3)),
        key=lambda r: r.stats["time_visibility"],
    )
    print(
        f"primary rays, {threads} thread(s): {r.stats['rays_primary'] / r.stats['time_visibility'] / 1e6:.2f} Mrays/s "
        f"({r.stats['rays_primary']:,} rays, best of 3)"
    )
