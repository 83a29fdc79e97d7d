"""How close the one-bounce estimators come to a many-sample reference (issue #11's fidelity check).

For each scene: a `path` render with `--reference-samples` samples per pixel is the reference; the cache
(default settings) and the 8-sample `path` default are compared with it by the share of object pixels whose
band agrees, and by the mean absolute error of the indirect term (lighting pass with one bounce minus the
lighting pass without, per pixel) relative to the reference's mean indirect term. Also the single-pixel band
islands per 100k object pixels with no bounce and with each estimator.

    python -m celbound.bench.fidelity --width 320 --height 180 --reference-samples 1024
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from .. import RenderSettings, render
from . import scenes
from .metrics import islands_per_100k


def _scene(name: str):
    if name in ("pan", "layered", "crowd"):
        bs = scenes.build(name)
        if bs.camera_at is not None:
            bs.set_frame(0)
        return bs.scene
    from .asset_scenes import asset_scene

    return asset_scene(name)


def compare(
    name: str, width: int, height: int, reference_samples: int, cache: dict[str, int]
) -> dict[str, float]:
    scene = _scene(name)
    common = dict(width=width, height=height, bands=2, tau=0.05, outline=False, **cache)

    def lighting(**kw):
        return render(scene, RenderSettings(lighting_pass=True, **(common | kw)))

    start = time.perf_counter()
    none = lighting(bounces=0)
    reference = lighting(indirect="path", bounce_samples=reference_samples)
    cache = lighting(indirect="cache")
    path8 = lighting(indirect="path", bounce_samples=8)
    obj = none.passes["object"] >= 0
    ref_indirect = reference.passes["lighting"] - none.passes["lighting"]
    mean_ref = float(np.mean(ref_indirect[obj])) if obj.any() else 0.0
    out = {"seconds": time.perf_counter() - start, "object_pixels": int(obj.sum()), "mean_indirect": mean_ref}
    for label, r in (("cache", cache), ("path8", path8)):
        agree = r.passes["band"][obj] == reference.passes["band"][obj]
        indirect = r.passes["lighting"] - none.passes["lighting"]
        out[f"{label}_band_agreement"] = 100.0 * float(np.mean(agree))
        out[f"{label}_mae_rel"] = float(np.mean(np.abs(indirect - ref_indirect)[obj])) / max(mean_ref, 1e-12)
        out[f"{label}_islands"] = islands_per_100k(r)
    out["none_islands"] = islands_per_100k(none)
    out["reference_islands"] = islands_per_100k(reference)
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenes", default="pan,layered,crowd,cornell,spot")
    p.add_argument("--width", type=int, default=320)
    p.add_argument("--height", type=int, default=180)
    p.add_argument("--reference-samples", type=int, default=1024)
    p.add_argument(
        "--resolution", type=int, default=None, help="the cache's indirect_resolution (default: its default)"
    )
    p.add_argument("--rays", type=int, default=None, help="the cache's indirect_rays (default: its default)")
    args = p.parse_args(argv)
    print(
        "| Scene | Band agreement, cache % | Band agreement, path 8 % | Indirect MAE / mean, cache "
        "| Indirect MAE / mean, path 8 | Islands /100k: none / cache / path 8 / reference |"
    )
    print("|---|---|---|---|---|---|")
    for name in args.scenes.split(","):
        cache = {
            k: v for k, v in (("indirect_resolution", args.resolution), ("indirect_rays", args.rays)) if v
        }
        r = compare(name, args.width, args.height, args.reference_samples, cache)
        print(
            f"| {name} | {r['cache_band_agreement']:.2f} | {r['path8_band_agreement']:.2f} "
            f"| {r['cache_mae_rel']:.3f} | {r['path8_mae_rel']:.3f} "
            f"| {r['none_islands']:.1f} / {r['cache_islands']:.1f} / {r['path8_islands']:.1f} / "
            f"{r['reference_islands']:.1f} |",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
