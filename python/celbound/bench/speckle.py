"""Whose islands are they? Single-pixel band islands of the cache against a converged path reference and
against smooth-shift controls (issue #15's speckle figure).

The speckle acceptance counts single-pixel band islands (``metrics.band_islands``) per 100k object pixels
and compares the cache with ``bounces=0``. Adding any indirect term, even a perfectly smooth one, moves each
band edge to another iso-contour of the lighting; where the direct term itself has pixel-scale detail
(interpolated normals of small, coarse meshes, shadow-terminator crossings), the new contour makes islands
of its own. This module separates that from estimator noise. For each bench scene, with the bench's
shading settings (two bands, hard shadows, one bounce) at ``--width`` × ``--height``:

- ``none``: ``bounces=0``;
- ``cache``: the default irradiance cache;
- ``path N``: the per-pixel path estimate; ``--reference-seeds`` k independent renders of
  ``--reference-samples`` samples (seeds 0, 1, …) and the means of 2, 4, … of them (estimates with 2, 4, …
  times the samples): the counts' trend shows what is left of the estimate's own noise, and the mean of all
  k is the converged ``reference``; ``reference, in both halves``: the islands that the means of the first and
  of the second half of the k renders both have (residual noise seldom makes the same island twice);
- ``shift``: ``bounces=0`` with every object pixel's lighting raised by the cache's mean indirect term (over
  object pixels): a smooth (constant) indirect term of the cache's size;
- ``object shift``: the same with each object's own mean cache indirect term (a per-object constant).

Islands per 100k object pixels (and their change over ``none``). A second table: the islands gained and lost
over ``none`` (the net change is their difference), the count's range under constant shifts from 0 to
twice the cache's mean indirect term, the count with the reference's indirect term rescaled to the cache's
mean, and the islands the cache has where the reference has none and the
other way round. Bands are requantized from the ``lighting`` pass with the bench scenes' uniform rule
(checked against the renderer's band pass of every render). ``--objects N``: the N objects whose island
count changes most. ``--cache-variants``: the cache under other settings (rays, resolution), with its band
agreement and indirect error against the reference (as ``bench.fidelity``). ``--save DIR`` keeps every
render's lighting pass and reuses it in later runs.

    python -m celbound.bench.speckle --width 960 --height 540 --reference-samples 256 --reference-seeds 4
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

from .. import RenderSettings, render
from . import scenes
from .metrics import island_mask

BANDS = 2


def band_of(lighting: np.ndarray) -> np.ndarray:
    """The uniform quantizer of the bench settings (toon.cpp band_of, two bands; 0 below 0 and for NaN)."""
    q = np.floor(lighting.astype(np.float32) * np.float32(BANDS))
    q = np.where(lighting >= 0, q, 0)
    return np.minimum(q, BANDS - 1).astype(np.int32)


def settings(width: int, height: int, **kw) -> RenderSettings:
    """The bench's shading (two bands, hard shadows; outlines do not touch the band pass) with the lighting
    pass."""
    return RenderSettings(
        width=width,
        height=height,
        bands=BANDS,
        tau=0.05,
        shadows=True,
        outline=False,
        lighting_pass=True,
        **kw,
    )


def measure(name: str, args: argparse.Namespace) -> dict:
    bs = scenes.build(name)
    w, h = args.width, args.height

    def run(label: str, **kw):
        """The lighting and object passes of one render (kept in --save, and taken from there when a
        previous run saved them for the same scene, size and settings)."""
        key = "_".join(f"{k}-{v}" for k, v in sorted(kw.items()))
        path = os.path.join(args.save, f"{name}_{w}x{h}_{key}.npz") if args.save else None
        if path and os.path.exists(path):
            d = np.load(path)
            print(f"[{name}] {label}: from {path}", file=sys.stderr, flush=True)
            return d["lighting"], d["object"], float(d["seconds"])
        start = time.perf_counter()
        r = render(bs.scene, settings(w, h, **kw))
        seconds = time.perf_counter() - start
        print(f"[{name}] {label}: {seconds:.1f} s", file=sys.stderr, flush=True)
        lighting = r.passes["lighting"]
        obj = r.passes["object"]
        assert np.array_equal(band_of(lighting)[obj >= 0], r.passes["band"][obj >= 0]), "band rule differs"
        if path:
            os.makedirs(args.save, exist_ok=True)
            np.savez_compressed(path, lighting=lighting, object=obj, seconds=seconds)
        return lighting, obj, seconds

    none, obj, _ = run("bounces=0", bounces=0)
    cache, _, cache_seconds = run("cache", bounces=1, indirect="cache")
    refs = [
        run(
            f"path {args.reference_samples} seed {s}",
            bounces=1,
            indirect="path",
            bounce_samples=args.reference_samples,
            seed=s,
        )[0]
        for s in range(args.reference_seeds)
    ]
    on = obj >= 0
    pixels = int(on.sum())

    def per_100k(mask: np.ndarray) -> float:
        return 1e5 * float(mask.sum()) / max(1, pixels)

    def islands(lighting: np.ndarray) -> np.ndarray:
        return island_mask(band_of(lighting), obj)

    indirect = cache - none
    mean_indirect = float(indirect[on].mean())
    object_shift = np.zeros_like(none)
    for o in np.unique(obj[on]):
        m = obj == o
        object_shift[m] = indirect[m].mean()
    k, n = args.reference_seeds, args.reference_samples
    reference = sum(refs) / np.float32(k)  # the mean of k independent n-sample estimates: n·k samples
    masks = {
        "none": islands(none),
        "cache": islands(cache),
        "reference": islands(reference),
        "shift": islands(none + np.float32(mean_indirect)),
        "object shift": islands(none + object_shift),
    }
    # The reference's convergence: islands of n·g-sample estimates (means of g of the k renders, averaged
    # over the k/g disjoint groups) for g = 1, 2, 4, …: what is left of its own noise shows in the trend.
    convergence = {}
    g = 1
    while g <= k:
        counts = [per_100k(islands(sum(refs[a : a + g]) / np.float32(g))) for a in range(0, k - g + 1, g)]
        convergence[n * g] = float(np.mean(counts))
        g *= 2
    # A count that the reference's residual noise hardly reaches: islands of both half-means (each of n·k/2
    # samples). Noise makes islands in one half or the other, rarely in both; an island of the converged field
    # with a margin above the noise is in both (so this undercounts those with smaller margins).
    half = k // 2
    both_halves = float("nan")
    if half:
        first, second = sum(refs[:half]) / np.float32(half), sum(refs[half : 2 * half]) / np.float32(half)
        both_halves = per_100k(islands(first) & islands(second))
    # The metric under a constant shift of the lighting from 0 to twice the cache's mean indirect term: how
    # far the count moves when only the iso-contour that the band edge follows changes.
    sweep = [per_100k(islands(none + np.float32(t))) for t in np.linspace(0.0, 2.0 * mean_indirect, 9)]
    # The reference's indirect term rescaled to the cache's mean: how much of a difference in islands
    # between the two follows their difference in overall level alone.
    ref_mean = float((reference - none)[on].mean())
    rescaled = per_100k(islands(none + (reference - none) * np.float32(mean_indirect / max(ref_mean, 1e-12))))

    def churn(mask: np.ndarray) -> tuple[int, int]:
        return int((mask & ~masks["none"]).sum()), int((masks["none"] & ~mask).sum())

    def net_by_object(mask: np.ndarray) -> list[tuple[int, int]]:
        ids = np.unique(obj[on])
        net = [(int(o), int((mask & (obj == o)).sum() - (masks["none"] & (obj == o)).sum())) for o in ids]
        return sorted(net, key=lambda t: -abs(t[1]))[: args.objects]

    # The cache under other settings ("indirect_rays=256", "indirect_resolution=48,indirect_rays=32"):
    # islands, and band agreement and indirect error against the reference (as bench.fidelity computes them).
    variants = {}
    ref_indirect = reference - none
    for spec in args.cache_variants.split(";") if args.cache_variants else []:
        kw = {k: int(v) for k, v in (item.split("=") for item in spec.split(","))} if spec else {}
        lighting = cache if not kw else run(f"cache {spec}", bounces=1, indirect="cache", **kw)[0]
        variants[spec or "default"] = (
            per_100k(islands(lighting)),
            100.0 * float(np.mean(band_of(lighting)[on] == band_of(reference)[on])),
            float(np.abs((lighting - none) - ref_indirect)[on].mean()) / max(ref_mean, 1e-12),
        )

    return {
        "scene": name,
        "variants": variants,
        "object_pixels": pixels,
        "mean_indirect": mean_indirect,
        "mean_indirect_reference": float((reference - none)[on].mean()),
        "reference_samples": n * k,
        "cache_render_s": cache_seconds,
        "per_100k": {label: per_100k(m) for label, m in masks.items()},
        "convergence": convergence,
        "both_halves": both_halves,
        "sweep": (min(sweep), max(sweep)),
        "rescaled_reference": rescaled,
        "churn": {label: churn(masks[label]) for label in ("cache", "reference", "shift")},
        "cache_only": int((masks["cache"] & ~masks["reference"]).sum()),
        "reference_only": int((masks["reference"] & ~masks["cache"]).sum()),
        "objects": {label: net_by_object(masks[label]) for label in ("cache", "reference", "shift")},
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenes", default="pan,layered,crowd")
    p.add_argument("--width", type=int, default=960)
    p.add_argument("--height", type=int, default=540)
    p.add_argument("--reference-samples", type=int, default=256)
    p.add_argument("--reference-seeds", type=int, default=2)
    p.add_argument(
        "--cache-variants",
        default="",
        help="';'-separated cache settings to compare as well, each 'name=value,…' of integer RenderSettings "
        "(an empty item: the default cache)",
    )
    p.add_argument("--objects", type=int, default=0, help="list the N objects holding the most islands")
    p.add_argument(
        "--save",
        default=None,
        help="a folder that keeps each render's lighting pass (npz) and "
        "gives it back to later runs with the same scene, size and settings",
    )
    args = p.parse_args(argv)
    rows = [measure(name, args) for name in args.scenes.split(",")]
    samples = list(rows[0]["convergence"])
    print(
        "| Scene | Object px | Mean indirect (cache / reference) | none | cache | "
        + " | ".join(f"path {s}" for s in samples)
        + " | reference, in both halves | shift | object shift |"
    )
    print("|---|---|---|---|---|" + "---|" * len(samples) + "---|---|---|")
    for r in rows:
        v, none = r["per_100k"], r["per_100k"]["none"]

        def cell(x: float) -> str:
            return f"{x:.1f} ({x - none:+.1f})"

        print(
            f"| {r['scene']} | {r['object_pixels']:,} "
            f"| {r['mean_indirect']:.3f} / {r['mean_indirect_reference']:.3f} "
            f"| {none:.1f} | {cell(v['cache'])} | "
            + " | ".join(cell(x) for x in r["convergence"].values())
            + f" | {cell(r['both_halves'])} | {cell(v['shift'])} | {cell(v['object shift'])} |"
        )
    print()
    print(
        "| Scene | Islands gained / lost over none: cache | reference | shift | Constant shift 0–2× mean: "
        "islands min–max | Reference rescaled to the cache's mean | Cache only / reference only |"
    )
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        c = r["churn"]
        lo, hi = r["sweep"]
        print(
            f"| {r['scene']} | {c['cache'][0]} / {c['cache'][1]} | {c['reference'][0]} / {c['reference'][1]} "
            f"| {c['shift'][0]} / {c['shift'][1]} | {lo:.1f}–{hi:.1f} | {r['rescaled_reference']:.1f} "
            f"({r['rescaled_reference'] - r['per_100k']['none']:+.1f}) "
            f"| {r['cache_only']} / {r['reference_only']} |"
        )
    if rows[0]["variants"]:
        print()
        heads = [f"{r['scene']}: islands (Δ none) / band agr. % / MAE" for r in rows]
        print("| Cache settings | " + " | ".join(heads) + " |")
        print("|---|" + "---|" * len(rows))
        for spec in rows[0]["variants"]:
            cells = []
            for r in rows:
                isl, agree, mae = r["variants"][spec]
                cells.append(f"{isl:.1f} ({isl - r['per_100k']['none']:+.1f}) / {agree:.2f} / {mae:.3f}")
            print(f"| {spec} | " + " | ".join(cells) + " |")
    if args.objects:
        print()
        for r in rows:
            for label, objs in r["objects"].items():
                nets = ", ".join(f"#{o} {d:+d}" for o, d in objs)
                print(f"{r['scene']} {label}, net islands by object: {nets}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
