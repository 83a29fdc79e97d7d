"""A scene's renders reuse the buffers of results their owners have let go (native/include/celbound/
spare_buffers.hpp): the pages stay mapped, so a later frame faults none of its passes in again. What is
claimed here: the memory is reused, a reused buffer's old contents never show (every render equals the same
render on a fresh scene, bit for bit, after renders that left other contents in the buffers), a result that
is still held is never written to, and arrays may outlive their scene."""

from __future__ import annotations

import gc
import resource
import sys

import numpy as np
import pytest

import celbound

from .scenes import lit_scene, look_at


def settings(**kw) -> celbound.RenderSettings:
    base = dict(width=96, height=64, bands=3, shadows=True, bounces=1, outline=True, pruning="exact")
    base.update(kw)
    return celbound.RenderSettings(**base)


# Renders that size and fill the buffers differently: pruning on and off (the prune pass and smooth
# regions), the lighting pass, wide lines, anti-aliasing, a region (its crop), another size.
VARIANTS = [
    dict(),
    dict(pruning="off"),
    dict(pruning="off", lighting_pass=True),
    dict(outline_width=4.0),
    dict(antialias=1),
    dict(region=(10, 8, 70, 50)),
    dict(width=120, height=80),
    dict(outline=False, bounces=0, shadows=False),
]


def arrays(result: celbound.RenderResult) -> dict[str, np.ndarray]:
    out = {"image": result.image}
    out.update(result.passes)
    return out


def address(a: np.ndarray) -> int:
    return a.__array_interface__["data"][0]


def camera_elsewhere(scene: celbound.Scene) -> None:
    scene.set_camera(transform=look_at((-4.0, 5.0, 3.0), (0.0, 0.0, 0.5)), type="perspective", lens=50.0)


def test_a_frame_reuses_the_buffers_of_the_result_let_go_before_it():
    scene = lit_scene()
    first = celbound.render(scene, settings())
    before = {name: address(a) for name, a in arrays(first).items()}
    del first
    gc.collect()
    second = celbound.render(scene, settings())
    after = {name: address(a) for name, a in arrays(second).items()}
    assert set(before.values()) == set(after.values())


def test_a_result_still_held_is_never_written_to():
    scene = lit_scene()
    held = celbound.render(scene, settings())
    copies = {name: a.copy() for name, a in arrays(held).items()}
    camera_elsewhere(scene)
    for variant in VARIANTS:
        celbound.render(scene, settings(**variant))
        gc.collect()
    for name, a in arrays(held).items():
        assert np.array_equal(a, copies[name], equal_nan=True), name


@pytest.mark.parametrize(
    "variant", VARIANTS, ids=lambda v: ",".join(f"{k}={x}" for k, x in v.items()) or "default"
)
def test_reused_buffers_show_nothing_of_earlier_frames(variant):
    """Each variant, rendered after all the others have left their contents in the scene's spare buffers,
    equals the same render on a fresh scene (which has no spares)."""
    fresh = arrays(celbound.render(lit_scene(), settings(**variant)))
    scene = lit_scene()
    for other in VARIANTS:  # each leaves its contents in the spares when it is let go
        camera_elsewhere(scene)
        celbound.render(scene, settings(**other))
        scene.set_camera(transform=look_at((5.0, -6.0, 4.0), (0.0, 0.0, 0.5)), type="perspective", lens=35.0)
        celbound.render(scene, settings(**other))
        gc.collect()
    again = arrays(celbound.render(scene, settings(**variant)))
    assert again.keys() == fresh.keys()
    for name in fresh:
        assert np.array_equal(again[name], fresh[name], equal_nan=True), name


def test_arrays_may_outlive_their_scene():
    scene = lit_scene()
    result = celbound.render(scene, settings())
    image = result.image.copy()
    del scene
    gc.collect()
    assert np.array_equal(result.image, image)
    del result  # hands its buffers back to nothing: they are freed
    gc.collect()


@pytest.mark.skipif(sys.platform != "linux", reason="minor page faults as Linux counts them")
def test_later_frames_fault_in_almost_none_of_their_buffers():
    """Without the spares, a 960×540 frame faults its ~25 MB of passes in again: some 6,000 pages."""
    scene = lit_scene()
    s = settings(width=960, height=540)
    for _ in range(2):
        celbound.render(scene, s)
    faults = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    for _ in range(3):
        celbound.render(scene, s)
    per_frame = (resource.getrusage(resource.RUSAGE_SELF).ru_minflt - faults) / 3
    assert per_frame < 600
