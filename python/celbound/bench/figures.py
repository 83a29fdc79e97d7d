"""Pictures for bench/RESULTS.md: frame-time bars and scaling curves from a benchmark JSON (matplotlib,
the `bench` extra), and the prune pass of each scene with the off / exact / paper frames side by side.

``python -m celbound.bench.figures --json bench/results.json --out bench/``
"""

from __future__ import annotations

import argparse
import json
import os
import sys

import numpy as np

from .. import RenderSettings, render, write_png
from . import scenes

# The prune pass as colours: pruned node, refined without rays, shadow rays, bounce rays; background.
PRUNE_COLOURS = np.array(
    [[0.05, 0.6, 0.15], [0.2, 0.45, 0.95], [0.95, 0.8, 0.1], [0.85, 0.15, 0.1], [0.1, 0.85, 0.85]], np.float32
)


def prune_picture(prune: np.ndarray) -> np.ndarray:
    """An (H, W, 3) linear image of a prune pass (codes 0..4, −1 background in dark grey)."""
    out = np.full(prune.shape + (3,), 0.02, dtype=np.float32)
    hit = prune >= 0
    out[hit] = PRUNE_COLOURS[prune[hit]]
    return out


def side_by_side(name: str, width: int, height: int, samples: int, out_dir: str) -> str:
    bs = scenes.build(name)
    common = dict(width=width, height=height, bands=2, bounces=1, bounce_samples=samples)
    frames = {m: render(bs.scene, RenderSettings(pruning=m, **common)) for m in ("off", "exact", "paper")}
    diff = np.any(frames["paper"].image != frames["off"].image, axis=-1)
    paper_marked = frames["paper"].image[..., :3].copy()
    paper_marked[diff] = (1.0, 0.0, 1.0)  # differing pixels in magenta
    panels = [
        frames["off"].image[..., :3],
        frames["exact"].image[..., :3],
        paper_marked,
        prune_picture(frames["exact"].passes["prune"]),
        prune_picture(frames["paper"].passes["prune"]),
    ]
    gap = np.ones((height, 4, 3), np.float32)
    strip = np.concatenate([x for p in panels for x in (p, gap)][:-1], axis=1)
    path = os.path.join(out_dir, f"{name}.png")
    write_png(path, strip)
    return path


def charts(data: dict, out_dir: str) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    rows = [r for r in data["rows"] if r["hierarchy"] == "bvh" and r["order"] == "depth_first"] or data[
        "rows"
    ]
    modes = [m for m in ("off", "exact", "exact_aa", "paper", "floor") if m in rows[0]["median_ms"]]
    fig, ax = plt.subplots(figsize=(7, 3.2), dpi=100)
    x = np.arange(len(rows))
    width = 0.8 / len(modes)
    for i, m in enumerate(modes):
        ax.bar(x + (i - len(modes) / 2 + 0.5) * width, [r["median_ms"][m] for r in rows], width, label=m)
    ax.set_xticks(x, [r["scene"] for r in rows])
    ax.set_ylabel("frame time (ms, median)")
    ax.set_title(
        f"{data['settings']['width']}×{data['settings']['height']}, shadows, 1 bounce × "
        f"{data['settings']['samples']} samples"
    )
    ax.legend()
    fig.tight_layout()
    paths.append(os.path.join(out_dir, "frame_times.png"))
    fig.savefig(paths[-1])
    plt.close(fig)
    if data.get("scaling"):
        fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.2), dpi=100)
        tri = data["scaling"]["triangles"]
        for m in ("floor", "off", "exact"):
            a.loglog([e["triangles"] for e in tri], [e[f"{m}_ms"] for e in tri], "o-", label=m)
        a.set_xlabel("triangles (instanced)")
        a.set_ylabel("frame time (ms)")
        a.legend()
        res = data["scaling"]["resolution"]
        for m in ("floor", "exact"):
            b.loglog([e["width"] * e["height"] for e in res], [e[f"{m}_ms"] for e in res], "o-", label=m)
        b.set_xlabel("pixels (crowd)")
        b.legend()
        fig.tight_layout()
        paths.append(os.path.join(out_dir, "scaling.png"))
        fig.savefig(paths[-1])
        plt.close(fig)
    return paths


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m celbound.bench.figures", description=__doc__.splitlines()[0])
    p.add_argument("--json", required=True)
    p.add_argument("--out", default="bench")
    p.add_argument("--width", type=int, default=480)
    p.add_argument("--height", type=int, default=270)
    args = p.parse_args(argv)
    with open(args.json) as f:
        data = json.load(f)
    os.makedirs(args.out, exist_ok=True)
    for path in charts(data, args.out):
        print("wrote", path)
    for name in ("pan", "layered", "crowd"):
        print("wrote", side_by_side(name, args.width, args.height, data["settings"]["samples"], args.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
