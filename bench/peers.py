"""Celbound beside Blender's own toon routes, on the same machine and the same scenes, all through Blender.

    .venv/bin/python bench/peers.py [--quick] [--scenes pan,layered,crowd] [--width W --height H]
                                    [--repeats N] [--renderers celbound,cycles,eevee] [--json FILE]
                                    [--pictures DIR]

The scenes are bench/blender_scenes.py's (built from the core's recordings, celbound.bench.scenes). Each
renderer runs in its own Python process with bpy (bpy is a process-wide singleton), one after the other,
never at the same time; each times ``bpy.ops.render.render()`` (F12: scene sync/export included) after a
warm-up render, the median of ``--repeats`` (default 3; ``--quick``: 1, small scenes at 320x180):

- ``cycles``: Cycles on the CPU with the Toon BSDF (diffuse, size 0.75, smooth 0: two bands), 16 samples
  (adaptive sampling off), max bounces 1, no denoising; lines by Freestyle (``--cycles-lines none``: none);
- ``eevee``: EEVEE (BLENDER_EEVEE_NEXT) with Diffuse → Shader to RGB → ColorRamp (constant, two stops)
  → Emission, 16 samples, and Freestyle lines; if it cannot render here its exact error is the result;
- ``celbound``: the CELBOUND engine (the add-on from addon/, registered as tests/blender/bpy_helpers.py
  does) with scene.celbound: 2 uniform bands, tau 0.05, shadows, 1 bounce of 8 samples, normal-based
  outlines of 1 px (as ``python -m celbound.bench``), pruning exact, off and paper, alternating.

Freestyle for both peers: silhouette, border and crease edges (crease angle 120°, i.e. Celbound's 60° normal
outline angle), 1 px absolute thickness. Prints a markdown table (scene, renderer, median ms, ratio to
Celbound exact), writes ``--json``, and the three frames (Celbound exact, Cycles toon, EEVEE or its error)
as small PNGs into ``--pictures`` (default bench/pictures for full runs, none for ``--quick``).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
RENDERERS = ("celbound", "cycles", "eevee")
SCENES = ("pan", "layered", "crowd")
CELBOUND_MODES = ("exact", "off", "paper")
LOOK = {"celbound": "celbound", "cycles": "cycles_toon", "eevee": "eevee_toon"}
PICTURE_WIDTH = 480
SAMPLES = 16  # Cycles path samples and EEVEE anti-aliasing samples
CELBOUND_SETTINGS = dict(
    bands=2,
    quantizer="UNIFORM",
    tau=0.05,
    use_auto_tau=False,
    shadows=True,
    bounces=1,
    bounce_samples=8,
    hierarchy="BVH",
    prune_order="DEPTH_FIRST",
    outline=True,
    outline_width=1.0,
    outline_normal=True,
    outline_depth=False,
    outline_object=False,
    outline_material=False,
    threads=0,
)
FREESTYLE_CREASE_DEG = 120.0
LINE_PX = 1.0


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


# ======================================================================================= worker (in bpy)
def _freestyle(scene: Any) -> None:
    import math

    import bpy

    scene.render.use_freestyle = True
    scene.render.line_thickness_mode = "ABSOLUTE"
    scene.render.line_thickness = LINE_PX
    vl = scene.view_layers[0]
    vl.use_freestyle = True
    fs = vl.freestyle_settings
    fs.mode = "EDITOR"
    fs.crease_angle = math.radians(FREESTYLE_CREASE_DEG)
    lineset = fs.linesets[0] if len(fs.linesets) else fs.linesets.new("LineSet")
    lineset.select_by_visibility = True
    lineset.visibility = "VISIBLE"
    lineset.select_by_edge_types = True
    lineset.select_silhouette = lineset.select_border = lineset.select_crease = True
    if lineset.linestyle is None:
        lineset.linestyle = bpy.data.linestyles.new("LineStyle")
    lineset.linestyle.thickness = LINE_PX
    lineset.linestyle.color = (0.0, 0.0, 0.0)


def configure(scene: Any, renderer: str, args: argparse.Namespace) -> dict[str, Any]:
    """Engine and settings of a renderer; returns them as stated in the JSON."""
    import blender_scenes

    if renderer == "cycles":
        scene.render.engine = "CYCLES"
        c = scene.cycles
        c.device = "CPU"
        c.samples = SAMPLES
        c.use_adaptive_sampling = False
        c.use_denoising = False
        c.max_bounces = 1
        for attr in (
            "diffuse_bounces",
            "glossy_bounces",
            "transmission_bounces",
            "volume_bounces",
            "transparent_max_bounces",
        ):
            setattr(c, attr, min(getattr(c, attr), 1))
        lines = args.cycles_lines == "freestyle"
        if lines:
            _freestyle(scene)
        return {
            "engine": "CYCLES",
            "device": "CPU",
            "samples": SAMPLES,
            "adaptive": False,
            "denoise": False,
            "max_bounces": 1,
            "toon_size": blender_scenes.TOON_SIZE,
            "toon_smooth": blender_scenes.TOON_SMOOTH,
            "lines": "freestyle" if lines else "none",
            "threads": scene.render.threads,
        }
    if renderer == "eevee":
        scene.render.engine = "BLENDER_EEVEE_NEXT"
        scene.eevee.taa_render_samples = SAMPLES
        _freestyle(scene)
        return {
            "engine": "BLENDER_EEVEE_NEXT",
            "samples": SAMPLES,
            "lines": "freestyle",
            "ramp": "constant, shade colour below 0.5, base colour from 0.5",
        }
    scene.render.engine = "CELBOUND"
    cb = scene.celbound
    for k, v in CELBOUND_SETTINGS.items():
        setattr(cb, k, v)
    cb.pruning = "EXACT"
    return {"engine": "CELBOUND", **CELBOUND_SETTINGS}


def _save_picture(path: Path, tmpdir: Path) -> None:
    """The last render result as a small sRGB PNG (Standard view transform)."""
    import bpy

    scene = bpy.context.scene
    s = scene.render.image_settings
    s.file_format, s.color_mode, s.color_depth = "PNG", "RGB", "8"
    s.compression = 90
    full = tmpdir / f"full_{path.name}"
    bpy.data.images["Render Result"].save_render(filepath=str(full), scene=scene)
    img = bpy.data.images.load(str(full), check_existing=False)
    w, h = img.size
    if w > PICTURE_WIDTH:
        img.scale(PICTURE_WIDTH, max(1, round(h * PICTURE_WIDTH / w)))
    path.parent.mkdir(parents=True, exist_ok=True)
    img.filepath_raw = str(path)
    img.file_format = "PNG"
    img.save()
    bpy.data.images.remove(img)


def _render_result_linear(tmpdir: Path) -> Any:
    """The last render result as (H, W, 4) linear float32, top row first (through a 32-bit EXR)."""
    import bpy
    import numpy as np

    scene = bpy.context.scene
    s = scene.render.image_settings
    s.file_format, s.color_mode, s.color_depth = "OPEN_EXR", "RGBA", "32"
    exr = tmpdir / "result.exr"
    bpy.data.images["Render Result"].save_render(filepath=str(exr), scene=scene)
    img = bpy.data.images.load(str(exr), check_existing=False)
    w, h = img.size
    buf = np.empty(w * h * 4, dtype=np.float32)
    img.pixels.foreach_get(buf)
    bpy.data.images.remove(img)
    return buf.reshape(h, w, 4)[::-1].copy()


def _timed_render() -> float:
    import bpy

    t0 = time.perf_counter()
    bpy.ops.render.render()
    return 1000.0 * (time.perf_counter() - t0)


def worker_scene(renderer: str, name: str, args: argparse.Namespace, tmpdir: Path) -> dict[str, Any]:
    import bpy

    import blender_scenes

    t0 = time.perf_counter()
    bs, counts = blender_scenes.build(name, args.quick, LOOK[renderer], args.width, args.height)
    entry: dict[str, Any] = {
        "scene": name,
        "renderer": renderer,
        "counts": counts,
        "build_s": time.perf_counter() - t0,
        "frame": 1,
        "description": bs.description,
    }
    scene = bpy.context.scene
    scene.frame_set(1)
    entry["settings"] = configure(scene, renderer, args)
    modes = CELBOUND_MODES if renderer == "celbound" else (renderer,)
    times: dict[str, list[float]] = {m: [] for m in modes}
    core_ms: dict[str, list[float]] = {m: [] for m in modes}

    def set_mode(mode: str) -> None:
        if renderer == "celbound":
            scene.celbound.pruning = mode.upper()

    def record_core(mode: str) -> None:
        if renderer == "celbound":
            from celbound_blender import engine

            if not engine.last_stats:
                raise RuntimeError(f"Celbound rendered nothing: {engine.last_info or 'no stats'}")
            core_ms[mode].append(1000.0 * float(engine.last_stats.get("time_total", float("nan"))))

    log(
        f"[{renderer}/{name}] {counts['triangles']:,} triangles ({counts['triangles_instanced']:,} instanced), "
        f"{counts['instances']:,} objects; warm-up"
    )
    warm: dict[str, float] = {}
    for mode in modes:
        set_mode(mode)
        warm[mode] = _timed_render()
        record_core(mode)
    entry["warmup_ms"] = warm
    repeats = args.eevee_repeats if renderer == "eevee" and args.eevee_repeats else args.repeats
    entry["repeats"] = repeats
    for rep in range(repeats):
        for mode in modes:  # alternating, as python -m celbound.bench does
            set_mode(mode)
            times[mode].append(_timed_render())
            record_core(mode)
        log(
            f"[{renderer}/{name}] repeat {rep + 1}/{repeats}: "
            + ", ".join(f"{m} {times[m][-1]:.0f} ms" for m in modes)
        )
    entry["times_ms"] = times
    entry["median_ms"] = {m: statistics.median(v) for m, v in times.items()}
    if renderer == "celbound":
        entry["core_render_ms"] = {m: statistics.median(v) for m, v in core_ms.items() if v}
        # The frame Celbound renders through Blender against the core's own render of the recording.
        import celbound
        import numpy as np
        from celbound_blender import engine
        from celbound_blender.export.settings import frame_of, render_settings

        set_mode("exact")
        bpy.ops.render.render()
        entry["stats_exact"] = {k: float(v) for k, v in engine.last_stats.items()}
        through_blender = _render_result_linear(tmpdir)
        direct = celbound.render(bs.scene, render_settings(scene, frame_of(scene.render))).image
        diff = np.any(through_blender != direct, axis=-1)
        entry["pixels_differing_from_core"] = int(np.count_nonzero(diff))
        entry["max_abs_difference_from_core"] = float(np.abs(through_blender - direct).max())
        entry["core_triangles_instanced"] = float(entry["stats_exact"].get("triangles_instanced", 0))
    if args.pictures:
        pic = Path(args.pictures) / f"{name}_{renderer}.png"
        _save_picture(pic, tmpdir)
        entry["picture"] = str(pic)
    if renderer == "eevee":
        try:
            import gpu

            entry["gpu"] = (
                f"{gpu.platform.vendor_get()} / {gpu.platform.renderer_get()} / "
                f"{gpu.platform.version_get()} ({gpu.platform.backend_type_get()})"
            )
        except Exception as exc:  # noqa: BLE001
            entry["gpu"] = f"unknown ({exc})"
    return entry


def worker(args: argparse.Namespace) -> int:
    sys.path[:0] = [str(HERE)]
    import blender_scenes  # noqa: F401  (puts addon/ on sys.path)
    import bpy

    out: dict[str, Any] = {
        "renderer": args.worker,
        "blender": bpy.app.version_string,
        "scenes": {},
        "errors": {},
    }

    def dump() -> None:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=1, default=lambda o: o.tolist() if hasattr(o, "tolist") else str(o))

    if args.worker == "celbound":
        import celbound_blender

        celbound_blender.register()
    with tempfile.TemporaryDirectory(prefix="celbound_peers_") as tmp:
        for name in args.scenes.split(","):
            try:
                out["scenes"][name] = worker_scene(args.worker, name, args, Path(tmp))
            except Exception as exc:  # noqa: BLE001  (an expected outcome for EEVEE without a GPU)
                import traceback

                out["errors"][name] = f"{type(exc).__name__}: {exc}"
                out.setdefault("tracebacks", {})[name] = traceback.format_exc()
                log(f"[{args.worker}/{name}] failed: {type(exc).__name__}: {exc}")
            dump()
    dump()
    return 0


# ============================================================================================== parent
def machine() -> dict[str, Any]:
    cpu = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = ""
    try:
        kb = int(
            next(
                line for line in Path("/proc/meminfo").read_text().splitlines() if line.startswith("MemTotal")
            ).split()[1]
        )
        mem = f"{kb / 2**20:.1f} GiB"
    except (OSError, StopIteration, ValueError):
        pass
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "memory": mem,
        "os": platform.platform(),
        "python": platform.python_version(),
    }


def error_of(log_text: str, rc: int | None) -> str:
    """The lines of a dead worker's output that say why (Blender's own error lines first)."""
    lines = [ln for ln in log_text.splitlines() if ln.strip() and not ln.startswith("Fra:")]
    errs = [ln for ln in lines if "rror" in ln or "EGL" in ln or "GPU" in ln or "ailed" in ln]
    tail = errs[-6:] if errs else lines[-6:]
    return f"worker exited with rc {rc}: " + " | ".join(tail)


def run_worker(renderer: str, args: argparse.Namespace, tmp: Path) -> dict[str, Any]:
    out_json = tmp / f"{renderer}.json"
    log_file = tmp / f"{renderer}.log"
    cmd = [
        sys.executable,
        str(Path(__file__).resolve()),
        "--worker",
        renderer,
        "--scenes",
        args.scenes,
        "--width",
        str(args.width),
        "--height",
        str(args.height),
        "--repeats",
        str(args.repeats),
        "--json",
        str(out_json),
        "--cycles-lines",
        args.cycles_lines,
    ]
    if args.eevee_repeats:
        cmd += ["--eevee-repeats", str(args.eevee_repeats)]
    if args.quick:
        cmd.append("--quick")
    if args.pictures:
        cmd += ["--pictures", str(Path(args.pictures).resolve())]
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(
        [str(ROOT / "addon")] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else [])
    )
    log(f"== {renderer}: {' '.join(cmd)}")
    t0 = time.perf_counter()
    rc: int | None
    with open(log_file, "w") as f:
        try:
            proc = subprocess.Popen(cmd, cwd=str(ROOT), env=env, stdout=f, stderr=subprocess.STDOUT)
            # Relay the worker's progress lines while it runs.
            rc = None
            pos = 0
            while rc is None:
                try:
                    rc = proc.wait(timeout=2.0)
                except subprocess.TimeoutExpired:
                    if time.perf_counter() - t0 > args.timeout:
                        proc.kill()
                        proc.wait()
                        rc = "timeout"  # type: ignore[assignment]
                pos = _relay(log_file, pos)
        except OSError as exc:
            return {
                "renderer": renderer,
                "scenes": {},
                "errors": {s: f"could not start: {exc}" for s in args.scenes.split(",")},
            }
    text = log_file.read_text(errors="replace")
    data: dict[str, Any] = {"renderer": renderer, "scenes": {}, "errors": {}}
    if out_json.exists():
        data = json.loads(out_json.read_text())
    missing = [s for s in args.scenes.split(",") if s not in data["scenes"] and s not in data["errors"]]
    for s in missing:
        data["errors"][s] = f"timed out after {args.timeout:.0f} s" if rc == "timeout" else error_of(text, rc)
    data["wall_s"] = time.perf_counter() - t0
    data["log_tail"] = "\n".join([ln for ln in text.splitlines() if not ln.startswith("Fra:")][-40:])
    return data


def _relay(log_file: Path, pos: int) -> int:
    with open(log_file, errors="replace") as f:
        f.seek(pos)
        chunk = f.read()
        for line in chunk.splitlines():
            if line.startswith("[") and "/" in line.split("]")[0]:
                log("   " + line)
        return f.tell()


LABELS = {
    ("celbound", "exact"): "Celbound exact (F12)",
    ("celbound", "off"): "Celbound off (F12)",
    ("celbound", "paper"): "Celbound paper (F12)",
    ("cycles", "cycles"): "Cycles Toon BSDF",
    ("eevee", "eevee"): "EEVEE Shader-to-RGB ramp",
}


def table(results: dict[str, dict[str, Any]], scenes: list[str]) -> tuple[str, list[dict[str, Any]]]:
    head = (
        "| Scene | Tris (unique / instanced) | Objects | Renderer | Median ms | × Celbound exact |\n"
        "|---|---|---|---|---|---|"
    )
    lines, rows = [head], []
    for name in scenes:
        cb = results.get("celbound", {}).get("scenes", {}).get(name)
        ref = cb["median_ms"].get("exact") if cb else None
        counts = next(
            (r["scenes"][name]["counts"] for r in results.values() if name in r.get("scenes", {})), None
        )
        size = (
            (f"{counts['triangles']:,} / {counts['triangles_instanced']:,}", f"{counts['instances']:,}")
            if counts
            else ("?", "?")
        )
        for renderer in RENDERERS:
            if renderer not in results:
                continue
            res = results[renderer]
            entry = res.get("scenes", {}).get(name)
            if entry is None:
                err = res.get("errors", {}).get(name, "not run")
                row = {
                    "scene": name,
                    "renderer": renderer,
                    "mode": renderer,
                    "median_ms": None,
                    "ratio_to_celbound_exact": None,
                    "error": err,
                }
                rows.append(row)
                short = err if len(err) < 160 else err[:157] + "..."
                lines.append(
                    f"| {name} | {size[0]} | {size[1]} | {LABELS.get((renderer, renderer), renderer)} "
                    f"| error: {short.replace('|', '/')} | — |"
                )
                continue
            for mode, ms in entry["median_ms"].items():
                ratio = ms / ref if ref else None
                rows.append(
                    {
                        "scene": name,
                        "renderer": renderer,
                        "mode": mode,
                        "median_ms": ms,
                        "ratio_to_celbound_exact": ratio,
                        "times_ms": entry["times_ms"][mode],
                    }
                )
                lines.append(
                    f"| {name} | {size[0]} | {size[1]} | {LABELS.get((renderer, mode), mode)} "
                    f"| {ms:,.0f} | {'—' if ratio is None else f'{ratio:.2f}'} |"
                )
    return "\n".join(lines), rows


def side_by_side(results: dict[str, dict[str, Any]], scenes: list[str], pictures: Path) -> list[str]:
    """``<scene>_side_by_side.png``: Celbound exact | Cycles toon | EEVEE (or its error as text). Needs PIL."""
    try:
        from PIL import Image, ImageDraw
    except ImportError:
        log("side by side: PIL missing, only the single frames were written")
        return []
    made = []
    for name in scenes:
        panels = []
        for renderer, title in (
            ("celbound", "Celbound exact"),
            ("cycles", "Cycles Toon BSDF"),
            ("eevee", "EEVEE ramp + Freestyle"),
        ):
            entry = results.get(renderer, {}).get("scenes", {}).get(name)
            pic = entry.get("picture") if entry else None
            if pic and Path(pic).exists():
                im = Image.open(pic).convert("RGB")
                text = (
                    f"{title}: {entry['median_ms'].get('exact', entry['median_ms'].get(renderer, 0)):,.0f} ms"
                )
            else:
                im = None
                err = results.get(renderer, {}).get("errors", {}).get(name, "not run")
                text = f"{title}: {err}"
            panels.append((im, text))
        size = next((im.size for im, _ in panels if im is not None), None)
        if size is None:
            continue
        w, h = size
        sheet = Image.new("RGB", (3 * w, h + 16), (255, 255, 255))
        draw = ImageDraw.Draw(sheet)
        for i, (im, text) in enumerate(panels):
            if im is not None:
                sheet.paste(im.resize((w, h)), (i * w, 16))
            else:
                words, line, y = text.split(), "", 24
                for word in words:
                    if len(line) + len(word) > w // 7:
                        draw.text((i * w + 6, y), line, fill=(160, 0, 0))
                        line, y = "", y + 12
                    line += word + " "
                draw.text((i * w + 6, y), line, fill=(160, 0, 0))
                text = text.split(":")[0] + ": error"
            draw.text((i * w + 4, 2), text[: w // 6], fill=(0, 0, 0))
        path = pictures / f"{name}_side_by_side.png"
        sheet.quantize(256, dither=Image.Dither.NONE).save(path, optimize=True)  # a few hundred KB at most
        made.append(str(path))
    return made


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="small scenes at 320x180, 1 repeat")
    p.add_argument("--scenes", default=",".join(SCENES), help="comma-separated: pan, layered, crowd")
    p.add_argument("--width", type=int, default=None, help="default 1920 (quick: 320)")
    p.add_argument("--height", type=int, default=None, help="default 1080 (quick: 180)")
    p.add_argument(
        "--repeats", type=int, default=None, help="timed renders after the warm-up (default 3; quick 1)"
    )
    p.add_argument(
        "--eevee-repeats",
        type=int,
        default=None,
        help="EEVEE's timed renders, where it is too slow for --repeats (software OpenGL)",
    )
    p.add_argument(
        "--renderers", default=",".join(RENDERERS), help="comma-separated: celbound, cycles, eevee"
    )
    p.add_argument(
        "--cycles-lines",
        choices=("freestyle", "none"),
        default="freestyle",
        help="Cycles' outlines: Freestyle (default) or none",
    )
    p.add_argument("--json", help="write every figure to this file")
    p.add_argument("--pictures", help="folder for the frames (default bench/pictures; quick: none)")
    p.add_argument(
        "--timeout", type=float, default=None, help="seconds per renderer process (default 3600; quick 600)"
    )
    p.add_argument("--worker", choices=RENDERERS, help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.worker:
        return worker(args)
    if args.width is None:
        args.width = 320 if args.quick else 1920
    if args.height is None:
        args.height = 180 if args.quick else 1080
    if args.repeats is None:
        args.repeats = 1 if args.quick else 3
    if args.timeout is None:
        args.timeout = 600.0 if args.quick else 3600.0
    if args.pictures is None and not args.quick:
        args.pictures = str(HERE / "pictures")
    scenes = [s for s in args.scenes.split(",") if s]
    for s in scenes:
        if s not in SCENES:
            p.error(f"unknown scene {s!r}")
    renderers = [r for r in args.renderers.split(",") if r]
    for r in renderers:
        if r not in RENDERERS:
            p.error(f"unknown renderer {r!r}")
    if args.pictures:
        Path(args.pictures).mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    results: dict[str, dict[str, Any]] = {}
    with tempfile.TemporaryDirectory(prefix="celbound_peers_") as tmp:
        for renderer in renderers:
            results[renderer] = run_worker(renderer, args, Path(tmp))
    text, rows = table(results, scenes)
    print(text, flush=True)
    blender = next((r.get("blender") for r in results.values() if r.get("blender")), "?")
    host = machine()
    eevee_note = f" (EEVEE: {args.eevee_repeats})" if args.eevee_repeats else ""
    print(
        f"\n{args.width}x{args.height}, median of {args.repeats}{eevee_note} after a warm-up, frame 1 of the pan; "
        f"Blender {blender} (bpy); {host['cpu']}, {host['cores']} cores"
    )
    for name in scenes:
        cb = results.get("celbound", {}).get("scenes", {}).get(name)
        if cb and "pixels_differing_from_core" in cb:
            print(
                f"{name}: Celbound through Blender vs the core's own render of the recording: "
                f"{cb['pixels_differing_from_core']} differing pixels"
            )
    gpu = next((e["gpu"] for e in results.get("eevee", {}).get("scenes", {}).values() if e.get("gpu")), None)
    if gpu:
        print(f"EEVEE's OpenGL: {gpu}")
    for renderer, res in results.items():
        for name, err in res.get("errors", {}).items():
            print(f"{renderer}/{name}: ERROR {err}")
    sheets = side_by_side(results, scenes, Path(args.pictures)) if args.pictures else []
    if args.json:
        with open(args.json, "w") as f:
            json.dump(
                {
                    "rows": rows,
                    "results": results,
                    "machine": host,
                    "blender": blender,
                    "settings": {
                        "width": args.width,
                        "height": args.height,
                        "repeats": args.repeats,
                        "eevee_repeats": args.eevee_repeats or args.repeats,
                        "quick": args.quick,
                        "scenes": scenes,
                        "renderers": renderers,
                        "samples": SAMPLES,
                        "celbound": CELBOUND_SETTINGS,
                        "cycles_lines": args.cycles_lines,
                        "freestyle_crease_deg": FREESTYLE_CREASE_DEG,
                        "line_px": LINE_PX,
                    },
                    "pictures": sheets,
                    "argv": sys.argv,
                    "wall_s": time.perf_counter() - t0,
                },
                f,
                indent=1,
            )
    return 0


if __name__ == "__main__":
    if "--worker" in sys.argv:
        rc = 1
        try:
            rc = main()
        except SystemExit as exc:
            rc = exc.code if isinstance(exc.code, int) else 2
        except BaseException:  # noqa: BLE001
            import traceback

            traceback.print_exc()
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(rc)  # the bpy module can hang in its atexit clean-up
    sys.exit(main())
