"""``python -m celbound.bench``: renders the canonical scenes in every mode, alternating, in one process,
and prints the table as it goes (median of the repeats after a warm-up)."""

from __future__ import annotations

import argparse
import json
import math
import platform
import resource
import statistics
import sys
import time
from dataclasses import asdict, dataclass, field

import numpy as np

from .. import RenderSettings, render
from . import scenes
from .metrics import islands_per_100k

MODES = ("off", "exact", "exact_aa", "paper", "floor")
# Also accepted by --modes: primary visibility alone with one ray at a time (the packets' baseline), and
# with visibility="raster" (the rasterized visibility buffer) whatever --visibility says.
EXTRA_MODES = ("floor_single", "floor_raster")
AA_SAMPLES = 4  # exact_aa: exact pruning with 4 extra samples in edge pixels (docs/python-api.md)


@dataclass
class Row:
    scene: str
    hierarchy: str
    order: str
    triangles: int
    instances: int
    objects: int
    lights: int
    width: int
    height: int
    samples: int
    median_ms: dict[str, float] = field(default_factory=dict)
    speedup: dict[str, float] = field(default_factory=dict)
    differing_pixels: dict[str, int] = field(default_factory=dict)
    stats: dict[str, dict[str, float]] = field(default_factory=dict)
    visibility_ms: dict[str, float] = field(default_factory=dict)  # median time_visibility per mode
    islands: dict[str, float] = field(default_factory=dict)  # per 100k object pixels: "no_bounce", "exact"
    cache_build_ms: float = 0.0  # building the irradiance cache (once per scene content)


def settings_for(mode: str, args: argparse.Namespace, hierarchy: str, order: str) -> RenderSettings:
    """The paper's baseline (two bands, τ = 0.05, normal-based outlines) plus shadows and one bounce.
    "floor" is primary visibility and the frame around it (each pixel's lights unshadowed, its band, colour and
    passes): no shadows, no bounces, no outlines; "floor_single"
    the same with primary rays traced one at a time instead of in packets. "exact_aa" is "exact" with
    anti-aliasing of edge pixels."""
    common = dict(
        width=args.width,
        height=args.height,
        bands=2,
        tau=0.05,
        hierarchy=hierarchy,
        prune_order=order,
        threads=args.threads,
        visibility="raster" if mode == "floor_raster" else args.visibility,
    )
    if mode in ("floor", "floor_single", "floor_raster"):
        return RenderSettings(
            pruning="off", shadows=False, bounces=0, outline=False, packets=mode != "floor_single", **common
        )
    return RenderSettings(
        pruning="exact" if mode == "exact_aa" else mode,
        antialias=AA_SAMPLES if mode == "exact_aa" else 0,
        shadows=True,
        bounces=1,
        indirect=args.indirect,
        bounce_samples=args.samples,
        outline=True,
        outline_depth=False,
        outline_object=False,
        outline_material=False,
        **common,
    )


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def bench_scene(bs: scenes.BenchScene, args: argparse.Namespace, hierarchy: str, order: str) -> Row:
    row = Row(
        bs.name,
        hierarchy,
        order,
        bs.triangles,
        bs.instances,
        bs.objects,
        bs.lights,
        args.width,
        args.height,
        args.samples,
    )
    times: dict[str, list[float]] = {m: [] for m in args.modes}
    vis_times: dict[str, list[float]] = {m: [] for m in args.modes}
    # The floor scene: the same geometry and camera without lights; mode "floor" renders with the
    # lights' contribution switched off by its settings (no shading work but the band look-up).
    log(f"[{bs.name}/{hierarchy}/{order}] warm-up")
    for mode in args.modes:
        warm = render(bs.scene, settings_for(mode, args, hierarchy, order))
        if warm.stats.get("time_indirect", 0.0) > 0.0:  # the cache's build (later frames reuse it)
            row.cache_build_ms = 1000.0 * warm.stats["time_indirect"]
    for rep in range(args.repeats):
        reference = None
        for mode in args.modes:  # alternating modes within each repeat
            start = time.perf_counter()
            r = render(bs.scene, settings_for(mode, args, hierarchy, order))
            times[mode].append(time.perf_counter() - start)
            vis_times[mode].append(r.stats["time_visibility"])
            if mode == "off":
                reference = r
            if rep == 0:
                row.stats[mode] = {k: float(v) for k, v in r.stats.items()}
            if mode == "exact" and rep == 0:
                row.islands["exact"] = islands_per_100k(r)
            if reference is not None and mode in ("exact", "paper") and rep == 0:
                row.differing_pixels[mode] = int(
                    np.count_nonzero(np.any(r.image != reference.image, axis=-1))
                )
        log(
            f"[{bs.name}/{hierarchy}/{order}] repeat {rep + 1}/{args.repeats}: "
            + ", ".join(f"{m} {1000 * times[m][-1]:.0f} ms" for m in args.modes)
        )
    if "exact" in args.modes:
        no_bounce = settings_for("exact", args, hierarchy, order)
        no_bounce.bounces = 0
        row.islands["no_bounce"] = islands_per_100k(render(bs.scene, no_bounce))
    row.median_ms = {m: 1000.0 * statistics.median(v) for m, v in times.items()}
    row.visibility_ms = {m: 1000.0 * statistics.median(v) for m, v in vis_times.items()}
    if "off" in row.median_ms:
        row.speedup = {m: row.median_ms["off"] / t for m, t in row.median_ms.items() if m != "off" and t > 0}
    return row


def pan_reuse(args: argparse.Namespace) -> dict[str, float]:
    """Frames of the pan rendered in sequence with one scene (node results reused while only the camera
    moves) against the same frames each in a freshly built scene."""
    frames = [1, 2, 3, 4, 5] if args.quick else list(range(100, 110))
    kw = settings_for("exact", args, "bvh", "depth_first")
    bs = scenes.build("pan", args.quick)
    render(bs.scene, kw)
    reused, evaluated, t_reuse = 0, 0, 0.0
    for f in frames:
        bs.set_frame(f)
        r = render(bs.scene, kw)
        t_reuse += r.stats["time_prune"]
        reused += int(r.stats["nodes_reused"])
        evaluated += int(r.stats["nodes_evaluated"])
    t_fresh = 0.0
    for f in frames:
        fresh = scenes.build("pan", args.quick)
        fresh.set_frame(f)
        r = render(fresh.scene, kw)
        t_fresh += r.stats["time_prune"]
    return {
        "frames": len(frames),
        "nodes_reused": reused,
        "nodes_evaluated": evaluated,
        "prune_ms_per_frame_reused": 1000 * t_reuse / len(frames),
        "prune_ms_per_frame_fresh": 1000 * t_fresh / len(frames),
    }


HEAD = (
    "| Scene | Hier. | Queue | Tris (unique / instanced) | Inst. | Off ms | Exact ms | Paper ms | Floor ms | Exact × | Paper × "
    f"| Exact+AA{AA_SAMPLES} ms | AA px % "
    "| Pruned nodes % | Pruned px % | Shading inv. (off → exact) | Shadow rays (off → exact) "
    "| Bounce rays (off → exact) | Prune ms | Diff px exact | Diff px paper | Hier. MB "
    "| Cache ms (probes) | Islands /100k (no bounce → exact) |"
)
RULE = "|" + "---|" * (HEAD.count("|") - 1)


def table_row(r: Row) -> str:
    ex, off = r.stats.get("exact", {}), r.stats.get("off", {})
    tris = f"{r.triangles:,} / {off.get('triangles_instanced', ex.get('triangles_instanced', 0)):,.0f}"
    aa = r.stats.get("exact_aa", {})
    aa_percent = 100.0 * aa.get("pixels_antialiased", 0) / max(1, r.width * r.height) if aa else float("nan")
    return (
        f"| {r.scene} | {r.hierarchy} | {r.order} | {tris} | {r.instances:,} "
        f"| {r.median_ms.get('off', float('nan')):.0f} | {r.median_ms.get('exact', float('nan')):.0f} "
        f"| {r.median_ms.get('paper', float('nan')):.0f} | {r.median_ms.get('floor', float('nan')):.0f} "
        f"| {r.speedup.get('exact', float('nan')):.2f} | {r.speedup.get('paper', float('nan')):.2f} "
        f"| {r.median_ms.get('exact_aa', float('nan')):.0f} | {aa_percent:.1f} "
        f"| {ex.get('pruned_node_percent', 0):.1f} | {ex.get('pruned_pixel_percent', 0):.1f} "
        f"| {off.get('shading_invocations', 0):,.0f} → {ex.get('shading_invocations', 0):,.0f} "
        f"| {off.get('rays_shadow', 0):,.0f} → {ex.get('rays_shadow', 0):,.0f} "
        f"| {off.get('rays_bounce', 0):,.0f} → {ex.get('rays_bounce', 0):,.0f} "
        f"| {ex.get('time_prune', 0) * 1000:.1f} | {r.differing_pixels.get('exact', -1)} "
        f"| {r.differing_pixels.get('paper', -1)} | {ex.get('memory_hierarchy_bytes', 0) / 2**20:.1f} "
        f"| {r.cache_build_ms:.0f} ({ex.get('indirect_probes', 0):,.0f}) "
        f"| {r.islands.get('no_bounce', float('nan')):.1f} → {r.islands.get('exact', float('nan')):.1f} |"
    )


def scaling(args: argparse.Namespace) -> dict[str, list[dict[str, float]]]:
    """Frame time against triangle count (one finely tessellated sphere field) and against resolution
    (the crowd), the BVH build rate and the primary-ray rate (the floor render: primary rays only)."""
    from .. import Scene
    from .. import primitives as prim

    out: dict[str, list[dict[str, float]]] = {"triangles": [], "resolution": []}
    counts = [10_000, 100_000] if args.quick else [10_000, 100_000, 1_000_000, 3_000_000]
    w, h = (320, 180) if args.quick else (960, 540)
    for target in counts:
        # Nine spheres whose tessellation gives about `target` triangles in all.
        seg = max(8, int(math.sqrt(target / 9.0)))
        scene = Scene()
        mesh = scene.add_mesh(*prim.uv_sphere(1.0, seg, seg))
        mat = scene.add_material(base_color=(0.8, 0.6, 0.5))
        for i in range(9):
            scene.add_instance(
                mesh, prim.transform(((i % 3 - 1) * 2.5, (i // 3 - 1) * 2.5, 0.0)), materials=[mat]
            )
        scene.add_light("sun", direction=(0.3, 0.5, -1.0), energy=3.0)
        scene.set_world(color=(1, 1, 1), strength=0.15)
        scene.set_camera(prim.look_at((0.0, -9.0, 6.0), (0.0, 0.0, 0.0)), lens=35.0)
        entry: dict[str, float] = {"triangles": float(scene.triangle_count * 9)}
        for mode in ("floor", "off", "exact"):
            st = settings_for(mode, args, "bvh", "depth_first")
            st.width, st.height = w, h
            first = render(scene, st)
            if mode == "floor":
                entry["build_mtris_per_s"] = scene.triangle_count / max(first.stats["time_build"], 1e-9) / 1e6
            r = render(scene, st)
            entry[f"{mode}_ms"] = 1000.0 * r.stats["time_total"]
            if mode == "floor":
                entry["primary_mrays_per_s"] = r.stats["rays_primary"] / r.stats["time_visibility"] / 1e6
        out["triangles"].append(entry)
        log(f"scaling: {entry}")
    bs = scenes.build("crowd", args.quick)
    sizes = [(320, 180), (640, 360)] if args.quick else [(960, 540), (1920, 1080), (3840, 2160)]
    for w, h in sizes:
        entry = {"width": float(w), "height": float(h)}
        for mode in ("floor", "exact"):
            st = settings_for(mode, args, "bvh", "depth_first")
            st.width, st.height = w, h
            r = render(bs.scene, st)
            entry[f"{mode}_ms"] = 1000.0 * r.stats["time_total"]
        out["resolution"].append(entry)
        log(f"scaling: {entry}")
    return out


def table(rows: list[Row]) -> str:
    return "\n".join([HEAD, RULE] + [table_row(r) for r in rows])


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m celbound.bench", description=__doc__.splitlines()[0])
    p.add_argument(
        "--scene", default="pan,layered,crowd", help="comma-separated: pan, layered, crowd, dense, lamps"
    )
    p.add_argument("--width", type=int, default=1920)
    p.add_argument("--height", type=int, default=1080)
    p.add_argument(
        "--modes", default=",".join(MODES), help="comma-separated of " + ", ".join(MODES + EXTRA_MODES)
    )
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--samples", type=int, default=8, help="bounce samples per pixel (indirect=path)")
    p.add_argument("--indirect", choices=("cache", "path"), default="cache", help="the one-bounce estimator")
    p.add_argument("--hierarchy", default="bvh", help="comma-separated: bvh, octree")
    p.add_argument("--order", default="depth_first", help="comma-separated: depth_first, best_first")
    p.add_argument("--threads", type=int, default=0)
    p.add_argument(
        "--visibility", choices=("rays", "raster"), default="rays", help="primary visibility of every mode"
    )
    p.add_argument("--no-reuse", action="store_true", help="skip the pan's frame-to-frame reuse measurement")
    p.add_argument(
        "--scaling", action="store_true", help="also measure scaling with triangles and resolution"
    )
    p.add_argument("--json", help="write every figure to this file")
    p.add_argument("--quick", action="store_true", help="a small smoke run: small scenes, 320x180, 1 repeat")
    args = p.parse_args(argv)
    if args.quick:
        args.width, args.height, args.repeats = 320, 180, 1
    args.modes = [m for m in args.modes.split(",") if m]
    for m in args.modes:
        if m not in MODES + EXTRA_MODES:
            p.error(f"unknown mode {m!r}")
    if "off" in args.modes:  # the reference renders first in each repeat
        args.modes.remove("off")
        args.modes.insert(0, "off")
    rows = []
    print(HEAD + "\n" + RULE, flush=True)
    for name in args.scene.split(","):
        bs = scenes.build(name, args.quick)
        log(
            f"{name}: {bs.description}; {bs.triangles:,} triangles, {bs.instances:,} instances, "
            f"{bs.lights} light(s)"
        )
        for hierarchy in args.hierarchy.split(","):
            for order in args.order.split(","):
                rows.append(bench_scene(bs, args, hierarchy, order))
                print(table_row(rows[-1]), flush=True)
    for r in rows:
        if "floor" in r.median_ms and "floor_raster" in r.median_ms:
            st = r.stats["floor_raster"]
            print(
                f"{r.scene}: floor {r.median_ms['floor']:.0f} ms ({args.visibility}), "
                f"{r.median_ms['floor_raster']:.0f} ms rasterized; visibility "
                f"{r.visibility_ms['floor']:.0f} vs {r.visibility_ms['floor_raster']:.0f} ms (medians); "
                f"raster: {1000 * st['time_raster']:.0f} ms, {st['raster_triangles']:.0f} triangles, "
                f"{st['pixels_raster_fallback']:.0f} pixels traced "
                f"({100 * st['pixels_raster_fallback'] / max(1.0, st['rays_primary']):.2f}%)",
                flush=True,
            )
        if "floor" in r.median_ms and "floor_single" in r.median_ms:
            vis = {m: 1000 * r.stats[m]["time_visibility"] for m in ("floor", "floor_single")}
            packed, single = r.median_ms["floor"], r.median_ms["floor_single"]
            print(
                f"{r.scene}: floor {packed:.0f} ms with packets, {single:.0f} ms one ray at a time "
                f"(x{single / packed:.2f}); visibility {vis['floor']:.0f} vs {vis['floor_single']:.0f} ms "
                "in the first repeat",
                flush=True,
            )
    reuse = None
    if not args.no_reuse and "pan" in args.scene:
        reuse = pan_reuse(args)
        print(
            f"\npan, frames in sequence: {reuse['nodes_reused']:,} node results reused, "
            f"{reuse['nodes_evaluated']:,} evaluated over {reuse['frames']} frames; prune pass "
            f"{reuse['prune_ms_per_frame_reused']:.1f} ms/frame reused vs "
            f"{reuse['prune_ms_per_frame_fresh']:.1f} ms/frame fresh"
        )
    scale = scaling(args) if args.scaling else None
    if scale:
        print(
            "\n| Triangles | BVH build Mtris/s | Primary Mrays/s | Floor ms | Off ms | Exact ms |\n|---|---|---|---|---|---|"
        )
        for e in scale["triangles"]:
            print(
                f"| {e['triangles']:,.0f} | {e['build_mtris_per_s']:.2f} | {e['primary_mrays_per_s']:.2f} "
                f"| {e['floor_ms']:.0f} | {e['off_ms']:.0f} | {e['exact_ms']:.0f} |"
            )
        print("\n| Resolution | Floor ms | Exact ms |\n|---|---|---|")
        for e in scale["resolution"]:
            print(f"| {e['width']:.0f}×{e['height']:.0f} | {e['floor_ms']:.0f} | {e['exact_ms']:.0f} |")
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(
        f"\npeak memory (process) {peak:.0f} MiB; {platform.machine()}, {platform.processor() or ''} "
        f"python {platform.python_version()}"
    )
    if args.json:
        with open(args.json, "w") as f:
            json.dump(
                {
                    "rows": [asdict(r) for r in rows],
                    "pan_reuse": reuse,
                    "scaling": scale,
                    "peak_mib": peak,
                    "argv": sys.argv,
                    "settings": {
                        "width": args.width,
                        "height": args.height,
                        "samples": args.samples,
                        "repeats": args.repeats,
                    },
                },
                f,
                indent=1,
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
