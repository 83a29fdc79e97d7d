"""Page faults per later frame: how much of a frame's memory the kernel maps and zero-fills afresh.

A 1920×1080 frame fills some 90–110 MB of passes and scratch buffers. Rendered in a loop that lets each
result go, a scene's later frames reuse those buffers (native/include/celbound/spare_buffers.hpp) and fault
almost none of them in again; without the spares every frame faulted them all in (22–27 thousand 4 KiB
pages). Counts are exact (Linux's minor faults of this process), so unlike timings they do not depend on
what else the machine runs.

    .venv/bin/python bench/page_faults.py --scenes pan,crowd --modes floor,exact
"""

from __future__ import annotations

import argparse
import resource

from celbound import render
from celbound.bench import scenes
from celbound.bench.__main__ import settings_for


def faults() -> int:
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenes", default="pan,layered,crowd")
    p.add_argument("--modes", default="floor,exact")
    p.add_argument("--frames", type=int, default=3)
    args = p.parse_args()
    bench = argparse.Namespace(
        width=1920, height=1080, threads=0, visibility="rays", indirect="cache", samples=8
    )
    print("| scene | mode | page faults per later frame | MB |")
    print("|---|---|---:|---:|")
    for name in args.scenes.split(","):
        bs = scenes.build(name)
        if bs.camera_at is not None:
            bs.set_frame(0)
        for mode in args.modes.split(","):
            s = settings_for(mode, bench, "bvh", "depth_first")
            for _ in range(2):  # the first frames build the caches and the buffers
                render(bs.scene, s)
            start = faults()
            for _ in range(args.frames):
                render(bs.scene, s)
            per_frame = (faults() - start) / args.frames
            print(f"| {name} | {mode} | {per_frame:,.0f} | {per_frame * 4096 / 1e6:.1f} |", flush=True)


if __name__ == "__main__":
    main()
