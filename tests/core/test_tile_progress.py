"""Finished tiles during a render (``celbound.render(..., tiles=...)``, issue #18's F12): every tile once,
on the calling thread, with the final image's pixels wherever outlines and anti-aliasing (full-frame passes
after shading) leave them; the final image unchanged; a cancel keeps the finished tiles on the error."""

from __future__ import annotations

import threading

import celbound
import numpy as np
import pytest

from .scenes import analytic_settings, lit_scene


class Recorder:
    """A ``tiles`` callback that counts how often each pixel was handed over."""

    def __init__(self) -> None:
        self.calls = 0
        self.tiles: list[celbound.Tile] = []
        self.threads: set[int] = set()
        self.partial: celbound.PartialImage | None = None

    def __call__(self, tiles, partial) -> None:
        self.calls += 1
        self.tiles.extend(tiles)
        self.threads.add(threading.get_ident())
        self.partial = partial

    def coverage(self, height: int, width: int) -> np.ndarray:
        count = np.zeros((height, width), np.int32)
        for t in self.tiles:
            assert t.pixels.shape == (t.y1 - t.y0, t.x1 - t.x0, 4) and t.pixels.dtype == np.float32
            count[t.y0 : t.y1, t.x0 : t.x1] += 1
        return count


def test_every_tile_once_with_the_final_pixels_and_the_same_image():
    scene = lit_scene()
    settings = analytic_settings(100, 70, shadows=True, tile_size=16, threads=2)
    plain = celbound.render(scene, settings)
    got = Recorder()
    res = celbound.render(scene, settings, tiles=got, tile_interval=0.0)
    np.testing.assert_array_equal(res.image, plain.image)  # handing tiles out changes nothing
    for key in plain.passes:
        np.testing.assert_array_equal(res.passes[key], plain.passes[key], err_msg=key)
    assert got.threads == {threading.get_ident()}
    assert (got.coverage(70, 100) == 1).all()
    assert len(got.tiles) == got.partial.tiles_total == got.partial.tiles_done == 7 * 5
    for t in got.tiles:  # no line, no anti-aliasing: every pixel is final
        np.testing.assert_array_equal(t.pixels, res.image[t.y0 : t.y1, t.x0 : t.x1])
    np.testing.assert_array_equal(got.partial.image, res.image)


def test_tiles_equal_the_final_image_except_at_lines_and_antialiased_edges():
    scene = lit_scene()
    settings = analytic_settings(
        120, 90, shadows=True, tile_size=16, threads=2, outline=True, outline_width=2.0, antialias=4,
        region=(10, 6, 111, 80),
    )  # fmt: skip
    plain = celbound.render(scene, settings)
    got = Recorder()
    res = celbound.render(scene, settings, tiles=got, tile_interval=10.0)
    np.testing.assert_array_equal(res.image, plain.image)
    # A long interval: the first hand-over as soon as a poll sees a finished tile, then only the last one.
    assert 1 <= got.calls <= 2
    h, w = res.image.shape[:2]
    assert (got.coverage(h, w) == 1).all()  # clipped to the region: the traced margin is not handed out
    differs = (got.partial.image != res.image).any(axis=2)
    band, obj = res.passes["band"], res.passes["object"]
    edge = res.passes["outline"] > 0
    pad_b = np.pad(band, 1, mode="constant", constant_values=-2)
    pad_o = np.pad(obj, 1, mode="constant", constant_values=-2)
    for dy, dx in ((0, 1), (2, 1), (1, 0), (1, 2)):  # a 4-neighbour with another band or object
        edge |= pad_b[dy : dy + h, dx : dx + w] != band
        edge |= pad_o[dy : dy + h, dx : dx + w] != obj
    assert differs.any()
    assert not (differs & ~edge).any(), np.argwhere(differs & ~edge)[:5]


def test_cancel_during_shading_keeps_the_finished_tiles_on_the_error():
    scene = lit_scene()
    # Pruning off traces every bounce sample: shading takes ~0.2 s, many polls (every ~10 ms), so the cancel
    # that follows the first hand-over lands while shading runs, however fast the machine.
    settings = analytic_settings(
        96,
        96,
        shadows=True,
        bounces=1,
        indirect="path",
        bounce_samples=1024,
        tile_size=8,
        threads=2,
        pruning="off",
    )
    full = celbound.render(scene, settings)
    got = Recorder()

    def cancel() -> bool:  # Esc as soon as the first tiles are out
        return bool(got.tiles)

    with pytest.raises(celbound.CancelledError) as caught:
        celbound.render(scene, settings, cancel=cancel, tiles=got, tile_interval=0.0)
    partial = caught.value.partial
    assert partial is got.partial
    assert 0 < partial.tiles_done == len(got.tiles) < partial.tiles_total == 12 * 12
    covered = got.coverage(96, 96)
    assert covered.max() == 1
    done = covered == 1
    np.testing.assert_array_equal(partial.image[done], full.image[done])
    assert (partial.image[~done] == 0).all()  # not rendered: transparent


def test_cancel_before_shading_has_no_partial_image():
    got = Recorder()
    with pytest.raises(celbound.CancelledError) as caught:
        celbound.render(lit_scene(), analytic_settings(32, 32), cancel=lambda: True, tiles=got)
    assert caught.value.partial is None and got.calls == 0


def test_bad_tile_interval_is_refused():
    with pytest.raises(ValueError, match="tile_interval"):
        celbound.render(lit_scene(), analytic_settings(8, 8), tiles=Recorder(), tile_interval=-1.0)
