"""Primary-ray rate and BVH build rate on the Stanford bunny (issue #2's closing figures; issue #8 adds the
packet path): ``.venv/bin/python bench/bunny_rates.py [--repeats N]`` (needs the bunny of ../shared/assets
and trimesh). Primary rays are traced as packets (the default) and one at a time (``packets=False``),
alternating in this process; each rate is the best of the repeats."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import trimesh

import celbound
from celbound import primitives as prim

p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
p.add_argument("--repeats", type=int, default=3)
args = p.parse_args()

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
    best: dict[bool, celbound.RenderResult] = {}
    for _ in range(args.repeats):
        for packets in (True, False):
            r = celbound.render(scene, celbound.RenderSettings(packets=packets, **kw))
            if packets not in best or r.stats["time_visibility"] < best[packets].stats["time_visibility"]:
                best[packets] = r
    rate = {k: r.stats["rays_primary"] / r.stats["time_visibility"] / 1e6 for k, r in best.items()}
    print(
        f"primary rays, {threads} thread(s): packets {rate[True]:.2f} Mrays/s, single rays {rate[False]:.2f} "
        f"Mrays/s (x{rate[True] / rate[False]:.2f}; {best[True].stats['rays_primary']:,} rays, "
        f"best of {args.repeats})"
    )
