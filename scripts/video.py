"""The video supplement: the benchmark's cinematic pan rendered by Celbound, three frame-synchronised panels
side by side, a caption per frame, H.264 at 24 fps (Debian's ffmpeg).

    .venv/bin/python scripts/video.py --output out/pan.mp4 [--paper-output out/pan-paper.mp4]
        [--width 640 --height 360] [--frames 1-240] [--png-dir DIR] [--json FILE]

Clip 1 (``--output``): pruning off | pruning exact | the exact render's ``prune`` pass as a heat map
(green: pruned node, blue: refined with no rays, yellow: needed shadow rays, red: needed bounce rays).
Clip 2 (``--paper-output``, default ``<output stem>-paper.mp4``; ``--no-paper`` skips it): pruning off |
pruning paper with the pixels that differ from off in magenta | the paper render's prune pass.

Every frame of the pan (``celbound.bench.scenes.build("pan")``, 240 frames) is rendered through the core
(``celbound.render`` after ``BenchScene.set_frame``) in the three modes, the same settings as the benchmark
(2 bands, shadows, 1 bounce × ``--samples``). The caption gives the frame, each mode's frame time (the core's
``time_total``, after a small warm-up render per mode), the pruned pixel percentage and the shadow + bounce rays cast against off's. The script also
checks, per frame, that exact's image and every pass equal off's bit for bit (``--json`` records it; it exits
1 when a frame differs). ``--png-dir`` also writes every composited frame losslessly as PNG (the very
pixels fed to ffmpeg), which the test compares exactly; H.264 itself is lossy.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import time

import numpy as np
from PIL import Image, ImageDraw, ImageFont

import celbound
from celbound.bench import scenes
from celbound.bench.figures import PRUNE_COLOURS, prune_picture

FPS = scenes.PAN_FPS
GAP = 4  # pixels between panels
MAGENTA = np.array([255, 0, 255], np.uint8)
FONT_PATHS = ("/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",)


def parse_frames(text: str) -> list[int]:
    """``"1-240"``, ``"5"`` or ``"1-10,100-110"`` → frame numbers (1 to 240)."""
    frames: list[int] = []
    for part in text.split(","):
        a, _, b = part.strip().partition("-")
        lo, hi = int(a), int(b or a)
        if not 1 <= lo <= hi <= scenes.PAN_FRAMES:
            raise argparse.ArgumentTypeError(f"--frames: {part!r} is not within 1-{scenes.PAN_FRAMES}")
        frames.extend(range(lo, hi + 1))
    return frames


def to_srgb8(image: np.ndarray) -> np.ndarray:
    """(H, W, ≥3) linear float → (H, W, 3) uint8 sRGB, as celbound.write_png does."""
    rgb = np.clip(celbound.linear_to_srgb(np.clip(image[..., :3], 0.0, 1.0)), 0.0, 1.0)
    return (rgb * 255.0 + 0.5).astype(np.uint8)


def font(size: int) -> ImageFont.ImageFont:
    for path in FONT_PATHS:
        if os.path.exists(path):
            return ImageFont.truetype(path, size)
    return ImageFont.load_default(size)


class Compositor:
    """Lays three panels side by side under a title row per panel and above a caption line."""

    def __init__(self, width: int, height: int) -> None:
        self.w, self.h = width, height
        self.size = max(9, round(height / 22))
        self.font = font(self.size)
        self.title_h = self.size + self.size // 2 + 2
        self.caption_h = self.size + self.size // 2 + 2
        self.width = 3 * width + 2 * GAP
        self.height = self.title_h + height + self.caption_h
        self.width += self.width % 2  # yuv420p wants even sizes
        self.height += self.height % 2

    def frame(
        self, panels: list[np.ndarray], titles: list[str], caption: str, legend: bool = False
    ) -> np.ndarray:
        canvas = Image.new("RGB", (self.width, self.height), (16, 16, 16))
        draw = ImageDraw.Draw(canvas)
        pad = max(2, self.size // 4)
        for i, (panel, title) in enumerate(zip(panels, titles)):
            x = i * (self.w + GAP)
            canvas.paste(Image.fromarray(panel), (x, self.title_h))
            forms = title.split("\n")  # the full title, then shorter forms for narrow panels
            fits = [t for t in forms if draw.textlength(t, font=self.font) <= self.w - 2 * pad]
            text = (fits or forms[-1:])[0]
            draw.text((x + pad, pad), text, font=self.font, fill=(235, 235, 235))
        if legend:  # the heat map's key, under the third panel's title
            x = 2 * (self.w + GAP) + pad
            y = self.title_h + pad
            box = self.size
            for colour, label in zip(PRUNE_COLOURS, ("pruned", "no rays", "shadow", "bounce")):
                rgb = tuple(int(c) for c in to_srgb8(colour[None, None, :])[0, 0])
                draw.rectangle((x, y, x + box - 1, y + box - 1), fill=rgb, outline=(0, 0, 0))
                draw.text(
                    (x + box + 2, y - 1),
                    label,
                    font=self.font,
                    fill=(255, 255, 255),
                    stroke_width=1,
                    stroke_fill=(0, 0, 0),
                )
                x += box + 4 + int(draw.textlength(label, font=self.font)) + 2 * pad
        lines = caption.split("\n")  # the full caption, then shorter forms for narrow frames
        fits = [t for t in lines if draw.textlength(t, font=self.font) <= self.width - 2 * pad]
        text = (fits or lines[-1:])[0]
        draw.text((pad, self.title_h + self.h + pad), text, font=self.font, fill=(235, 235, 235))
        return np.asarray(canvas)

    def panel_box(self, index: int) -> tuple[int, int, int, int]:
        """(x0, y0, x1, y1) of panel ``index`` in the composited frame (for tests)."""
        x = index * (self.w + GAP)
        return x, self.title_h, x + self.w, self.title_h + self.h


class Encoder:
    """ffmpeg reading raw RGB frames on stdin, writing H.264 (libx264, yuv420p) at 24 fps."""

    def __init__(self, path: str, width: int, height: int, crf: int, ffmpeg: str) -> None:
        os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
        self.path = path
        self.proc = subprocess.Popen(
            [
                ffmpeg,
                "-hide_banner",
                "-loglevel",
                "error",
                "-y",
                "-f",
                "rawvideo",
                "-pix_fmt",
                "rgb24",
                "-s",
                f"{width}x{height}",
                "-r",
                str(FPS),
                "-i",
                "-",
                "-an",
                "-c:v",
                "libx264",
                "-preset",
                "medium",
                "-crf",
                str(crf),
                "-pix_fmt",
                "yuv420p",
                "-r",
                str(FPS),
                "-movflags",
                "+faststart",
                path,
            ],
            stdin=subprocess.PIPE,
        )

    def write(self, frame: np.ndarray) -> None:
        assert self.proc.stdin is not None
        self.proc.stdin.write(np.ascontiguousarray(frame).tobytes())

    def close(self) -> None:
        assert self.proc.stdin is not None
        self.proc.stdin.close()
        if self.proc.wait() != 0:
            raise RuntimeError(f"ffmpeg failed writing {self.path} (exit {self.proc.returncode})")


def same_render(a: celbound.RenderResult, b: celbound.RenderResult) -> bool:
    """Image and every pass of ``a`` equal ``b``'s bit for bit (the prune pass exists in one only)."""
    if not np.array_equal(a.image, b.image):
        return False
    keys = (set(a.passes) & set(b.passes)) - {"prune"}
    return all(
        np.array_equal(a.passes[k], b.passes[k], equal_nan=a.passes[k].dtype.kind == "f") for k in keys
    )


def secondary_rays(stats: dict) -> int:
    return int(stats["rays_shadow"] + stats["rays_bounce"])


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="scripts/video.py", description=__doc__.splitlines()[0])
    p.add_argument(
        "--output", default="out/pan.mp4", help="clip 1: off | exact | prune pass (default %(default)s)"
    )
    p.add_argument(
        "--paper-output",
        help="clip 2: off | paper, differences in magenta | prune pass "
        "(default: OUTPUT's stem + '-paper.mp4')",
    )
    p.add_argument("--no-paper", action="store_true", help="skip clip 2 (and the paper renders)")
    p.add_argument("--width", type=int, default=640, help="width of one panel (default %(default)s)")
    p.add_argument("--height", type=int, default=360, help="height of one panel (default %(default)s)")
    p.add_argument(
        "--frames",
        type=parse_frames,
        default=parse_frames(f"1-{scenes.PAN_FRAMES}"),
        help=f"frames to render, e.g. 1-{scenes.PAN_FRAMES} (default) or 1-12,100-111",
    )
    p.add_argument("--bands", type=int, default=2)
    p.add_argument("--samples", type=int, default=8, help="bounce samples (default %(default)s)")
    p.add_argument("--threads", type=int, default=0)
    p.add_argument("--crf", type=int, default=18, help="x264 quality, lower is better (default %(default)s)")
    p.add_argument(
        "--png-dir",
        help="also write every composited frame as lossless PNG here (pan-NNNN.png, pan-paper-NNNN.png)",
    )
    p.add_argument("--json", help="write per-frame statistics here")
    p.add_argument("--ffmpeg", default=os.environ.get("FFMPEG", "ffmpeg"))
    args = p.parse_args(argv)
    if args.width < 16 or args.height < 16:
        p.error("--width and --height must be at least 16")
    if shutil.which(args.ffmpeg) is None:
        print(
            f"video: no {args.ffmpeg!r} (Debian: apt-get install ffmpeg; scripts/setup.sh installs it)",
            file=sys.stderr,
        )
        return 2
    paper_out = None
    if not args.no_paper:
        paper_out = args.paper_output or os.path.splitext(args.output)[0] + "-paper.mp4"

    bs = scenes.build("pan")
    comp = Compositor(args.width, args.height)
    common = dict(
        width=args.width,
        height=args.height,
        bands=args.bands,
        shadows=True,
        bounces=1,
        bounce_samples=args.samples,
        threads=args.threads,
    )
    modes = ["off", "exact"] + ([] if paper_out is None else ["paper"])
    settings = {m: celbound.RenderSettings(pruning=m, **common) for m in modes}
    clips = {"exact": Encoder(args.output, comp.width, comp.height, args.crf, args.ffmpeg)}
    if paper_out:
        clips["paper"] = Encoder(paper_out, comp.width, comp.height, args.crf, args.ffmpeg)
    if args.png_dir:
        os.makedirs(args.png_dir, exist_ok=True)
    # A small warm-up render per mode (threads started, BVH and pruning hierarchies built), so that the
    # first frame's times are like every other frame's: an animation pays these once.
    bs.set_frame(args.frames[0])
    for m in modes:
        celbound.render(bs.scene, celbound.RenderSettings(pruning=m, **dict(common, width=32, height=18)))
    log: list[dict] = []
    mismatched: list[int] = []
    t_start = time.perf_counter()
    try:
        for n, frame in enumerate(args.frames):
            bs.set_frame(frame)
            res = {m: celbound.render(bs.scene, settings[m]) for m in modes}
            off, exact = res["off"], res["exact"]
            ms = {m: 1000.0 * r.stats["time_total"] for m, r in res.items()}
            rays_off = secondary_rays(off.stats)
            identical = same_render(exact, off)
            if not identical:
                mismatched.append(frame)
            entry = dict(
                frame=frame,
                ms=ms,
                identical=identical,
                rays_off=rays_off,
                rays_exact=secondary_rays(exact.stats),
                pruned_pixel_percent_exact=exact.stats["pruned_pixel_percent"],
            )
            off8 = to_srgb8(off.image)

            def caption(mode: str) -> str:
                st = res[mode].stats
                rays = secondary_rays(st)
                skipped = 100.0 * (1.0 - rays / rays_off) if rays_off else 0.0
                speed = ms["off"] / max(ms[mode], 1e-6)
                return (
                    f"frame {frame}/{scenes.PAN_FRAMES}   off {ms['off']:.0f} ms   "
                    f"{mode} {ms[mode]:.0f} ms ({speed:.1f}x)   "
                    f"pixels pruned {st['pruned_pixel_percent']:.1f}%"
                    f"   shadow+bounce rays {rays_off / 1e3:.0f}k -> {rays / 1e3:.0f}k "
                    f"({skipped:.0f}% skipped)\n"
                    f"frame {frame}  off {ms['off']:.0f} ms  {mode} {ms[mode]:.0f} ms  "
                    f"pruned {st['pruned_pixel_percent']:.0f}%  rays -{skipped:.0f}%\n"
                    f"f{frame} {ms['off']:.0f}/{ms[mode]:.0f} ms -{skipped:.0f}% rays"
                )

            pictures = {
                "exact": comp.frame(
                    [off8, to_srgb8(exact.image), to_srgb8(prune_picture(exact.passes["prune"]))],
                    [
                        f"pruning off  {ms['off']:.0f} ms\noff {ms['off']:.0f} ms",
                        f"pruning exact  {ms['exact']:.0f} ms  {'= off' if identical else '!= OFF'}\n"
                        f"exact {ms['exact']:.0f} ms {'=' if identical else '!='}",
                        "prune pass (exact)\nprune pass",
                    ],
                    caption("exact"),
                    legend=True,
                )
            }
            if "paper" in res:
                paper = res["paper"]
                differ = np.any(paper.image != off.image, axis=-1)
                marked = to_srgb8(paper.image)
                marked[differ] = MAGENTA
                count = int(differ.sum())
                entry.update(
                    paper_pixels_differing=count,
                    rays_paper=secondary_rays(paper.stats),
                    pruned_pixel_percent_paper=paper.stats["pruned_pixel_percent"],
                )
                pictures["paper"] = comp.frame(
                    [off8, marked, to_srgb8(prune_picture(paper.passes["prune"]))],
                    [
                        f"pruning off  {ms['off']:.0f} ms\noff {ms['off']:.0f} ms",
                        f"pruning paper  {ms['paper']:.0f} ms  {count} px differ "
                        f"({100.0 * count / differ.size:.1f}%)\n"
                        f"paper {ms['paper']:.0f} ms, {100.0 * count / differ.size:.1f}% differ",
                        "prune pass (paper)\nprune pass",
                    ],
                    caption("paper"),
                    legend=True,
                )
            for mode, picture in pictures.items():
                clips[mode].write(picture)
                if args.png_dir:
                    name = "pan" if mode == "exact" else "pan-paper"
                    Image.fromarray(picture).save(os.path.join(args.png_dir, f"{name}-{frame:04d}.png"))
            log.append(entry)
            elapsed = time.perf_counter() - t_start
            print(
                f"video: frame {frame} ({n + 1}/{len(args.frames)}) "
                + " ".join(f"{m} {v:.0f} ms" for m, v in ms.items())
                + f"  exact {'=' if identical else '!='} off  [{elapsed:.0f} s]",
                flush=True,
            )
    finally:
        for clip in clips.values():
            clip.close()
    for clip in clips.values():
        print("video: wrote", clip.path)
    if args.json:
        os.makedirs(os.path.dirname(os.path.abspath(args.json)), exist_ok=True)
        summary = dict(
            scene="pan",
            width=args.width,
            height=args.height,
            frame_size=[comp.width, comp.height],
            panels=[comp.panel_box(i) for i in range(3)],
            fps=FPS,
            bands=args.bands,
            samples=args.samples,
            outputs={m: c.path for m, c in clips.items()},
            frames=log,
            mismatched_frames=mismatched,
        )
        with open(args.json, "w") as f:
            json.dump(summary, f, indent=1)
    if mismatched:
        print(f"video: exact differs from off in frames {mismatched}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
