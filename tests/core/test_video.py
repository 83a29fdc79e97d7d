"""scripts/video.py (the video supplement) on a few low-resolution frames: both clips are H.264 at 24 fps with
the right frame count and size, and the off and exact panels show the same pixels (exactly in the lossless
PNGs the script writes beside the clips, nearly in the decoded H.264)."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
FRAMES = 6
WIDTH, HEIGHT = 160, 90

pytestmark = pytest.mark.skipif(
    shutil.which("ffmpeg") is None or shutil.which("ffprobe") is None,
    reason="no ffmpeg/ffprobe (Debian: apt-get install ffmpeg; scripts/setup.sh does)",
)


@pytest.fixture(scope="module")
def video(tmp_path_factory):
    out = tmp_path_factory.mktemp("video")
    run = subprocess.run(
        [
            sys.executable,
            str(ROOT / "scripts" / "video.py"),
            "--output",
            str(out / "pan.mp4"),
            "--width",
            str(WIDTH),
            "--height",
            str(HEIGHT),
            "--frames",
            f"1-{FRAMES}",
            "--png-dir",
            str(out / "png"),
            "--json",
            str(out / "pan.json"),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 0, run.stdout + run.stderr
    return out, json.loads((out / "pan.json").read_text())


def probe(path: Path) -> dict:
    run = subprocess.run(
        [
            "ffprobe",
            "-v",
            "error",
            "-select_streams",
            "v:0",
            "-count_frames",
            "-show_entries",
            "stream=codec_name,width,height,r_frame_rate,nb_read_frames,pix_fmt",
            "-of",
            "json",
            str(path),
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(run.stdout)["streams"][0]


def decode(path: Path, width: int, height: int) -> np.ndarray:
    """Every frame of the clip as (N, H, W, 3) uint8 RGB."""
    raw = subprocess.run(
        ["ffmpeg", "-v", "error", "-i", str(path), "-f", "rawvideo", "-pix_fmt", "rgb24", "-"],
        capture_output=True,
        check=True,
    ).stdout
    return np.frombuffer(raw, np.uint8).reshape(-1, height, width, 3)


def panels(frame: np.ndarray, boxes: list) -> list[np.ndarray]:
    return [frame[y0:y1, x0:x1].astype(np.int16) for x0, y0, x1, y1 in boxes]


def png(path: Path) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(path).convert("RGB"))


def test_both_clips_are_h264_at_24_fps_with_every_frame(video):
    out, info = video
    width, height = info["frame_size"]
    assert width >= 3 * WIDTH and height > HEIGHT and width % 2 == 0 and height % 2 == 0
    for name in ("pan.mp4", "pan-paper.mp4"):
        stream = probe(out / name)
        assert stream["codec_name"] == "h264" and stream["pix_fmt"] == "yuv420p"
        assert stream["r_frame_rate"] == "24/1"
        assert int(stream["nb_read_frames"]) == FRAMES
        assert (stream["width"], stream["height"]) == (width, height)
    assert [f["frame"] for f in info["frames"]] == list(range(1, FRAMES + 1))
    for box in info["panels"]:
        assert (box[2] - box[0], box[3] - box[1]) == (WIDTH, HEIGHT)


def test_exact_equals_off_bit_for_bit_and_in_the_lossless_frames(video):
    out, info = video
    # The script compares the renders themselves (float image and every pass) ...
    assert info["mismatched_frames"] == [] and all(f["identical"] for f in info["frames"])
    # ... and the PNGs hold the very pixels sent to ffmpeg: the off and exact panels are identical.
    for f in range(1, FRAMES + 1):
        off, exact, heat = panels(png(out / "png" / f"pan-{f:04d}.png"), info["panels"])
        assert np.array_equal(off, exact), f"frame {f}"
        assert not np.array_equal(off, heat)


def test_exact_and_off_panels_match_in_the_decoded_h264(video):
    """H.264 is lossy: yuv420p halves the chroma resolution and x264 quantises each 16x16 macroblock. The
    panels start at x = 0, 164 and 328, not on the same macroblock grid, so identical panels are coded a
    little differently; on these outline-heavy 160x90 frames the mean error is about 3 levels of 255 and a few
    outline pixels reach ~80. So the decoded panels are compared with a tolerance (mean < 5, 99th percentile
    < 40), which the paper clip's off and paper panels (magenta where they differ) fail: the tolerance is
    tight enough to notice a real difference. The exact comparison is the PNG test above."""
    out, info = video
    width, height = info["frame_size"]
    clip = decode(out / "pan.mp4", width, height)
    paper_clip = decode(out / "pan-paper.mp4", width, height)
    assert len(clip) == len(paper_clip) == FRAMES
    for f in range(FRAMES):
        off, exact, _ = panels(clip[f], info["panels"])
        d = np.abs(off - exact)
        assert d.mean() < 5 and np.percentile(d, 99) < 40, (f, d.mean(), np.percentile(d, 99))
        # the decoded frame is the one written (same tolerance against the lossless PNG)
        ref = panels(png(out / "png" / f"pan-{f + 1:04d}.png"), info["panels"])[0]
        e = np.abs(off - ref)
        assert e.mean() < 6 and np.percentile(e, 99) < 40
    if sum(f["paper_pixels_differing"] for f in info["frames"]) > 0.01 * FRAMES * WIDTH * HEIGHT:
        off, paper, _ = panels(paper_clip[FRAMES // 2], info["panels"])
        d = np.abs(off - paper)
        assert d.mean() >= 5 or np.percentile(d, 99) >= 40


def test_paper_clip_marks_the_differing_pixels(video):
    out, info = video
    for f in info["frames"]:
        _, paper, _ = panels(png(out / "png" / f"pan-paper-{f['frame']:04d}.png"), info["panels"])
        magenta = np.all(paper == (255, 0, 255), axis=-1)
        assert magenta.sum() == f["paper_pixels_differing"]
