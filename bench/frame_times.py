"""Median frame time of benchmark scenes in one mode, with the benchmark's settings, for before/after
comparisons of two builds: run it once per build, alternating, each with its own module on PYTHONPATH:

    PYTHONPATH=/path/to/other/python .venv/bin/python bench/frame_times.py pan exact --repeats 3
    PYTHONPATH=python .venv/bin/python bench/frame_times.py pan exact --repeats 3

Prints one line per scene: the median over the repeats after a warm-up render (wall time of
``celbound.render``) and the stage times of the last render. ``--bounces 0`` renders without the bounce."""

from __future__ import annotations

import argparse
import statistics
import time

from celbound import render
from celbound.bench import scenes
from celbound.bench.__main__ import MODES, EXTRA_MODES, settings_for

p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
p.add_argument("scenes", help="comma-separated: pan, layered, crowd")
p.add_argument("mode", choices=MODES + EXTRA_MODES)
p.add_argument("--repeats", type=int, default=3)
p.add_argument("--width", type=int, default=1920)
p.add_argument("--height", type=int, default=1080)
p.add_argument("--threads", type=int, default=2)
p.add_argument("--samples", type=int, default=8)
p.add_argument("--bounces", type=int, default=None, help="override the mode's bounces")
args = p.parse_args()

for name in args.scenes.split(","):
    bs = scenes.build(name)
    settings = settings_for(args.mode, args, "bvh", "depth_first")
    if args.bounces is not None:
        settings.bounces = args.bounces
    render(bs.scene, settings)
    times = []
    for _ in range(args.repeats):
        start = time.perf_counter()
        r = render(bs.scene, settings)
        times.append(1000.0 * (time.perf_counter() - start))
    stages = {k[5:]: round(1000.0 * v) for k, v in r.stats.items() if k.startswith("time_")}
    print(
        f"{name} {args.mode}: median {statistics.median(times):.0f} ms of {args.repeats}; last render's stages (ms) {stages}"
    )
