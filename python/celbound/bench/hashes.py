"""Hashes of every image, pass and ray count of the bench scenes and the demo, for refactors that must
change nothing (``python -m celbound.bench.hashes [--width W --height H] > hashes.txt``; diff two runs).

Each line is ``scene mode what sha256``: ``what`` is ``image``, a pass name, or ``stats`` (the sorted
counters of the stats dict: rays, nodes, pixels — every key that is not a time or a memory figure)."""

from __future__ import annotations

import argparse
import hashlib
import sys

import numpy as np

from .. import RenderSettings
from ..demo import build_demo_scene, demo_settings
from ..render import render
from . import scenes
from .__main__ import settings_for


def _digest(array: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(array).tobytes()).hexdigest()[:16]


def _counters(stats: dict) -> str:
    keep = {k: v for k, v in stats.items() if not k.startswith("time_") and "memory" not in k}
    return hashlib.sha256(repr(sorted(keep.items())).encode()).hexdigest()[:16]


def _settings(mode: str, width: int, height: int, hierarchy: str) -> RenderSettings:
    """The bench table's settings (``settings_for``); "exact_raster" is "exact" with rasterized visibility."""
    args = argparse.Namespace(
        width=width, height=height, threads=0, visibility="raster" if mode == "exact_raster" else "rays",
        indirect="cache", samples=8,
    )  # fmt: skip
    return settings_for("exact" if mode == "exact_raster" else mode, args, hierarchy, "depth_first")


def lines(width: int, height: int) -> list[str]:
    out: list[str] = []

    def record(name: str, mode: str, result) -> None:
        out.append(f"{name} {mode} image {_digest(result.image)}")
        for pass_name in sorted(result.passes):
            out.append(f"{name} {mode} {pass_name} {_digest(result.passes[pass_name])}")
        out.append(f"{name} {mode} stats {_counters(result.stats)}")

    for name in ("pan", "layered", "crowd"):
        bs = scenes.build(name)
        if bs.camera_at is not None:
            bs.set_frame(0)
        for mode in ("floor", "off", "exact", "paper", "exact_aa", "exact_raster"):
            for hierarchy in ("bvh", "octree") if mode == "exact" else ("bvh",):
                label = mode if hierarchy == "bvh" else f"{mode}_octree"
                record(name, label, render(bs.scene, _settings(mode, width, height, hierarchy)))
    demo = build_demo_scene()
    record("demo", "default", render(demo, demo_settings(width, height)))
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--width", type=int, default=960)
    parser.add_argument("--height", type=int, default=540)
    args = parser.parse_args(argv)
    for line in lines(args.width, args.height):
        print(line)
    sys.stdout.flush()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
