"""Input the core refuses, or takes, as docs/python-api.md "Errors" says (QA, this round): a clear exception
naming the argument and nothing changed, or a correct render — never a crash, a NaN pixel or a cache thrown
away for an edit that did not happen."""

from __future__ import annotations

import copy
import pickle
import subprocess
import sys
import textwrap

import celbound
import numpy as np
import pytest

from .scenes import lit_scene

SMALL = dict(width=64, height=48, threads=1)


def test_a_texture_too_big_to_convert_is_an_error_not_a_crash():
    """A broadcast view whose float32 copy cannot exist: pybind11's ensure() handed back a null array, read
    as if it were one (a segfault). Run in a child process, so that a crash fails only this test."""
    script = textwrap.dedent(
        """
        import numpy as np, celbound
        big = np.broadcast_to(np.ones((1, 1, 3), np.float16), (2**30, 2**30, 3))  # no float32 copy can exist
        try:
            celbound.Scene().add_material(texture=big)
        except (ValueError, MemoryError) as error:
            print(type(error).__name__, error)
        """
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "texture" in done.stdout or done.stdout.startswith("MemoryError"), done.stdout


def test_lights_whose_sum_passes_float_range_give_finite_pixels():
    """Two suns of 3e38 each under a coloured world (the per-point light tint): the sum of their terms
    overflowed float and every lit pixel was NaN. The tint is summed in double: both lights are white, so the
    lit pixels are as bright a white-lit red as they can be."""
    scene = lit_scene()
    scene.clear_lights()
    scene.add_light("sun", direction=(-0.4, 0.3, -1.0), energy=3e38)
    scene.add_light("sun", direction=(-0.4, 0.3, -1.0), energy=3e38)
    result = celbound.render(scene, celbound.RenderSettings(**SMALL))
    assert np.isfinite(result.image).all()
    exact = celbound.render(scene, celbound.RenderSettings(**SMALL, pruning="off"))
    np.testing.assert_array_equal(result.image, exact.image)


def test_a_light_whose_power_passes_float_range_is_refused():
    """energy × the colour's luminance beyond float (each finite): refused at add_light, naming the energy."""
    scene = lit_scene()
    with pytest.raises(ValueError, match="energy"):
        scene.add_light("sun", direction=(0.0, 0.0, -1.0), energy=1e38, color=(1e30, 1e30, 1e30))
    with pytest.raises(ValueError, match="world"):
        scene.set_world(color=(1e30, 1e30, 1e30), strength=1e30)


def test_a_refused_mesh_keeps_the_scene_caches():
    """A mesh the core refuses (NaN positions) is not added, and the next render reuses the prune pass's
    node results and the irradiance cache, as after any refused edit (it bumped the content version first)."""
    scene = lit_scene()
    settings = celbound.RenderSettings(**SMALL)
    celbound.render(scene, settings)
    before = celbound.render(scene, settings)
    assert before.stats["nodes_reused"] > 0 and before.stats["indirect_reused"]
    with pytest.raises(ValueError, match="positions"):
        scene.add_mesh([[0.0, 0.0, np.nan], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], [[0, 1, 2]])
    after = celbound.render(scene, settings)
    assert after.stats["nodes_reused"] == before.stats["nodes_reused"] and after.stats["indirect_reused"]
    np.testing.assert_array_equal(after.image, before.image)


@pytest.mark.parametrize("change", [(0, 0, 4, 4), None])
def test_the_tiles_partial_image_has_the_size_the_render_was_called_with(change):
    """A progress callback that changes the region: the render takes its settings as they were when called,
    and so does the PartialImage the tiles callback gets (it was sized from the settings at the first tile:
    a numpy broadcast error, or a partial image of another size than the result)."""
    scene = lit_scene()
    settings = celbound.RenderSettings(**SMALL, region=(8, 8, 40, 40) if change is None else None)
    shapes = set()

    def progress(_fraction):
        settings.region = change

    result = celbound.render(
        scene, settings, progress=progress, tiles=lambda _batch, partial: shapes.add(partial.image.shape)
    )
    assert shapes == {result.image.shape}


@pytest.mark.parametrize("region", [(0, 0, -7, -3), (0, 0, -5, 10), (-1, 0, 8, 8)])
def test_a_region_of_negative_coordinates_is_refused(region):
    """A negative end was read as the unset marker ('to the frame's edge'): another rectangle, no error."""
    with pytest.raises(ValueError, match="region"):
        celbound.RenderSettings(width=64, height=48, region=region)


@pytest.mark.parametrize("name, value", [("texture_interpolation", "cubic"), ("texture_extension", "mirror")])
def test_a_misspelt_texture_option_is_refused_without_a_texture_too(name, value):
    with pytest.raises(ValueError, match=name):
        celbound.Scene().add_material(**{name: value})


@pytest.mark.parametrize(
    "positions, normals, match",
    [
        (np.zeros((1, 3), complex), np.ones((1, 3)), "positions"),
        (np.array([[None] * 3]), np.ones((1, 3)), "positions"),
        (np.full((1, 3), np.nan), np.ones((1, 3)), "finite"),
        (np.zeros((1, 3)), np.full((1, 3), np.inf), "finite"),
        (np.zeros((2, 3)), np.ones((1, 3)), "same N"),
    ],
)
def test_indirect_light_checks_its_arrays_as_every_argument_is_checked(positions, normals, match):
    """Complex values lost their imaginary part, None read as 0, NaN positions gave 0: all silently."""
    with pytest.raises(ValueError, match=match):
        celbound.Scene().indirect_light(positions, normals)


def test_an_empty_list_of_triangles_is_a_mesh_without_faces():
    """np.asarray([]) is float64: it was refused as 'expected an integer array'."""
    scene = celbound.Scene()
    scene.add_instance(scene.add_mesh([[0.0, 0.0, 0.0]], []))
    assert celbound.render(scene, celbound.RenderSettings(width=8, height=8)).image.shape == (8, 8, 4)


def test_an_unsigned_index_beyond_int64_is_named_not_wrapped():
    with pytest.raises(ValueError, match="2\\*\\*63"):
        celbound.Scene().add_mesh(np.zeros((3, 3)), np.array([[0, 1, 2**63 + 5]], np.uint64))


def test_a_field_of_view_beyond_the_lens_range_names_the_fov():
    """fov near π (a lens of 2e-5 mm) failed with a message about 'lens', which the caller never gave."""
    with pytest.raises(ValueError, match="fov: 3.14159"):
        celbound.Scene().set_camera(fov=3.14159)


def test_render_settings_copy_deepcopy_and_pickle():
    settings = celbound.RenderSettings(width=33, region=(1, 2, 5, 6), pruning="off", outline_color=(1, 0, 0))
    for copied in (copy.copy(settings), copy.deepcopy(settings), pickle.loads(pickle.dumps(settings))):
        assert copied.to_dict() == settings.to_dict()
    copied = copy.copy(settings)
    copied.width = 99
    assert settings.width == 33  # a copy, not the same settings
    assert pickle.loads(pickle.dumps(celbound.RenderSettings())).region is None
