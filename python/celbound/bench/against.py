"""Frame times of this build against another one, alternating in one run (``scripts/bench_against.sh REV``).

Each repeat renders every scene once with each build, the builds taking turns, each in a fresh process that
builds the scene, renders a warm-up frame (hierarchies, caches) and then times one frame per mode, with the
bench table's settings (``celbound.bench.__main__.settings_for``). The table gives medians over the repeats
and the ratio new / old. The worker uses only what both builds have."""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys

WORKER = r"""
import argparse, json, sys, time
from celbound import render
from celbound.bench import scenes
from celbound.bench.__main__ import settings_for
name, width, height, modes = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4].split(",")
bench_args = argparse.Namespace(width=width, height=height, threads=0, visibility="rays", indirect="cache", samples=8)
bs = scenes.build(name)
if bs.camera_at is not None:
    bs.set_frame(0)
out = {}
for mode in modes:
    settings = settings_for(mode, bench_args, "bvh", "depth_first")  # the bench table's settings
    render(bs.scene, settings)
    start = time.perf_counter()
    render(bs.scene, settings)
    out[mode] = 1000.0 * (time.perf_counter() - start)
print(json.dumps(out))
"""


def run_worker(site: str | None, scene: str, width: int, height: int, modes: list[str]) -> dict[str, float]:
    env = dict(os.environ)
    if site:
        env["PYTHONPATH"] = site + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    out = subprocess.run(
        [sys.executable, "-c", WORKER, scene, str(width), str(height), ",".join(modes)],
        env=env, check=True, capture_output=True, text=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--old", required=True, help="site directory of the other build (pip install --target)")
    p.add_argument("--label", default="old", help="the other build's name in the table")
    p.add_argument("--scene", default="pan,layered,crowd")
    p.add_argument("--modes", default="floor,off,exact")
    p.add_argument("--width", type=int, default=1920)
    p.add_argument("--height", type=int, default=1080)
    p.add_argument("--repeats", type=int, default=5)
    args = p.parse_args(argv)
    modes = args.modes.split(",")
    times: dict[tuple[str, str, str], list[float]] = {}
    for rep in range(args.repeats):
        for scene in args.scene.split(","):
            for build, site in ((args.label, args.old), ("new", None)):
                for mode, ms in run_worker(site, scene, args.width, args.height, modes).items():
                    times.setdefault((scene, mode, build), []).append(ms)
        print(f"repeat {rep + 1}/{args.repeats} done", file=sys.stderr, flush=True)
    print(f"| scene | mode | {args.label} ms | new ms | new / {args.label} |")
    print("|---|---|---:|---:|---:|")
    for scene in args.scene.split(","):
        for mode in modes:
            old = statistics.median(times[(scene, mode, args.label)])
            new = statistics.median(times[(scene, mode, "new")])
            print(f"| {scene} | {mode} | {old:.0f} | {new:.0f} | {new / old:.3f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
