"""Frame times of this build against another one, alternating in one run (``scripts/bench_against.sh REV``).

Each repeat renders every scene once with each build, the builds taking turns, each in a fresh process that
builds the scene, renders a warm-up frame (hierarchies, caches) and then times one frame per mode, with the
bench table's settings (``celbound.bench.__main__.settings_for``). With ``--first-frame`` it times instead
the first frame of a scene built afresh for each mode, as a still render (F12, ``blender -b``) sees it:
every hierarchy, cache and proof made for it. With ``--session N`` it times N frames of one unchanged view
of a freshly built scene per mode (a view that lingers: the viewport, a still re-rendered), and the table
gives the first frame, the median of the last five and the session's total. With ``--cpu`` every figure is
the process's CPU time (all its threads) instead of wall time: on a machine that other work shares, wall
times wander with the load while CPU times stay close. The table gives medians over the repeats and the
ratio new / old. The worker uses only what both builds have; the scenes come from this checkout's
``bench/scenes.py`` (loaded into the other build's package), so both builds render the same ones."""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys

WORKER = r"""
import argparse, importlib.util, json, sys, time
from celbound import render
from celbound.bench.__main__ import settings_for
name, width, height, modes, frames, scenes_path = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4].split(","), int(sys.argv[5]), sys.argv[6]
clock = time.process_time if sys.argv[7] == "cpu" else time.perf_counter
first_frame = frames > 0
spec = importlib.util.spec_from_file_location("celbound.bench._scenes_of_checkout", scenes_path)
scenes = sys.modules[spec.name] = importlib.util.module_from_spec(spec)
spec.loader.exec_module(scenes)
bench_args = argparse.Namespace(width=width, height=height, threads=0, visibility="rays", indirect="cache", samples=8)
def fresh():
    bs = scenes.build(name)
    if bs.camera_at is not None:
        bs.set_frame(0)
    return bs
bs = None if first_frame else fresh()
out = {}
for mode in modes:
    settings = settings_for(mode, bench_args, "bvh", "depth_first")  # the bench table's settings
    if first_frame:
        bs = fresh()
    else:
        render(bs.scene, settings)
    out[mode] = []
    for _ in range(max(frames, 1)):
        start = clock()
        render(bs.scene, settings)
        out[mode].append(1000.0 * (clock() - start))
print(json.dumps(out))
"""

SCENES = os.path.join(os.path.dirname(os.path.abspath(__file__)), "scenes.py")


def run_worker(
    site: str | None, scene: str, width: int, height: int, modes: list[str], frames: int, clock: str = "wall"
) -> dict[str, list[float]]:
    """Each mode's frame times (ms, by ``clock``: "wall" or "cpu"): one frame after a warm-up when ``frames``
    is 0, else the first ``frames`` frames of a freshly built scene."""
    env = dict(os.environ)
    if site:
        env["PYTHONPATH"] = site + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    out = subprocess.run(
        [
            sys.executable,
            "-c",
            WORKER,
            scene,
            str(width),
            str(height),
            ",".join(modes),
            str(frames),
            SCENES,
            clock,
        ],
        env=env,
        check=True,
        capture_output=True,
        text=True,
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
    p.add_argument(
        "--first-frame", action="store_true", help="time each mode's first frame of a freshly built scene"
    )
    p.add_argument(
        "--session",
        type=int,
        default=0,
        metavar="N",
        help="time the first N frames of one unchanged view of a freshly built scene per mode",
    )
    p.add_argument(
        "--cpu",
        action="store_true",
        help="the process's CPU time (all its threads) instead of wall time: steadier on a shared machine",
    )
    args = p.parse_args(argv)
    if args.session < 0 or (args.session and args.session < 5):
        p.error("--session needs at least 5 frames")
    modes = args.modes.split(",")
    frames = args.session or (1 if args.first_frame else 0)
    times: dict[tuple[str, str, str], list[list[float]]] = {}
    for rep in range(args.repeats):
        for scene in args.scene.split(","):
            for build, site in ((args.label, args.old), ("new", None)):
                clock = "cpu" if args.cpu else "wall"
                for mode, ms in run_worker(
                    site, scene, args.width, args.height, modes, frames, clock
                ).items():
                    times.setdefault((scene, mode, build), []).append(ms)
        print(f"repeat {rep + 1}/{args.repeats} done", file=sys.stderr, flush=True)

    def median_of(scene: str, mode: str, build: str, figure) -> float:
        return statistics.median(figure(run) for run in times[(scene, mode, build)])

    figures = [("CPU ms" if args.cpu else "ms", lambda run: run[0])]
    if args.session:
        figures = [
            ("frame 1 ms", lambda run: run[0]),
            (f"frames {args.session - 4}–{args.session} ms", lambda run: statistics.median(run[-5:])),
            (f"{args.session} frames s", lambda run: sum(run) / 1000.0),
        ]
    head = " | ".join(f"{args.label} {name} | new {name} | new / {args.label}" for name, _ in figures)
    print(f"| scene | mode | {head} |")
    print("|---|---|" + "---:|---:|---:|" * len(figures))
    for scene in args.scene.split(","):
        for mode in modes:
            cells = []
            for name, figure in figures:
                old = median_of(scene, mode, args.label, figure)
                new = median_of(scene, mode, "new", figure)
                digits = 1 if name.endswith(" s") else 0
                cells.append(f"{old:.{digits}f} | {new:.{digits}f} | {new / old:.3f}")
            print(f"| {scene} | {mode} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
