"""Image output without extra dependencies: linear float → sRGB 8-bit PNG."""

from __future__ import annotations

import os
import struct
import zlib

import numpy as np


def linear_to_srgb(x: np.ndarray) -> np.ndarray:
    """The sRGB transfer function on linear values, clamped to [0, 1] (NaN counts as 0)."""
    x = _unit(x)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1.0 / 2.4) - 0.055)


def _unit(x: np.ndarray) -> np.ndarray:
    """Values clamped to [0, 1] as float32, NaN as 0 (+inf as 1)."""
    return np.clip(np.nan_to_num(np.asarray(x, dtype=np.float32), nan=0.0, posinf=1.0, neginf=0.0), 0.0, 1.0)


def write_png(path: str | os.PathLike[str], image: np.ndarray) -> None:
    """Writes an (H, W, 3) or (H, W, 4) linear float image as an 8-bit sRGB PNG (alpha kept linear; NaN
    values are written as 0). PNG has no empty images: H and W must be at least 1."""
    img = np.asarray(image)
    if img.ndim != 3 or img.shape[2] not in (3, 4):
        raise ValueError(f"image: expected shape (H, W, 3) or (H, W, 4), got {img.shape}")
    h, w, c = img.shape
    if h == 0 or w == 0:
        raise ValueError(f"image: a PNG needs at least one pixel, got {w} x {h}")
    out = np.empty((h, w, c), dtype=np.uint8)
    out[..., :3] = np.round(linear_to_srgb(img[..., :3]) * 255.0)
    if c == 4:
        out[..., 3] = np.round(_unit(img[..., 3]) * 255.0)
    raw = np.concatenate([np.zeros((h, 1), dtype=np.uint8), out.reshape(h, w * c)], axis=1)

    def chunk(tag: bytes, data: bytes) -> bytes:
        return (
            struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)
        )

    header = struct.pack(">IIBBBBB", w, h, 8, 6 if c == 4 else 2, 0, 0, 0)
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n")
        f.write(chunk(b"IHDR", header))
        f.write(chunk(b"IDAT", zlib.compress(raw.tobytes(), 6)))
        f.write(chunk(b"IEND", b""))
