"""Image Texture sampling (docs/guide.md, "Textures"): add_material's texture_interpolation ("linear",
"closest") and texture_extension ("repeat", "extend", "clip"), as Blender's Image Texture node samples."""

from __future__ import annotations

import numpy as np
import pytest

import celbound
from celbound import primitives as prim

from .test_pruning import assert_identical, render


def textured_quad(uv_scale=1.0, alpha_checker=False, **material):
    """A 2 x 2 checker (black, white) on a quad that fills the orthographic view; uvs span [0, uv_scale]
    shifted to centre on 0.5. With alpha_checker the black texels are transparent (alpha 0)."""
    scene = celbound.Scene()
    tex = np.zeros((2, 2, 4), dtype=np.float32)
    tex[..., 3] = 0.0 if alpha_checker else 1.0
    tex[0, 1, :3] = tex[1, 0, :3] = 1.0
    tex[0, 1, 3] = tex[1, 0, 3] = 1.0
    mat = scene.add_material(base_color=(1.0, 1.0, 1.0), shade_color=(1.0, 1.0, 1.0), texture=tex, **material)
    p = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], dtype=np.float32)
    lo, hi = 0.5 - 0.5 * uv_scale, 0.5 + 0.5 * uv_scale
    uv = np.array([[lo, lo], [hi, lo], [hi, hi], [lo, hi]], dtype=np.float32)
    scene.add_instance(scene.add_mesh(p, np.array([[0, 1, 2], [0, 2, 3]]), uvs=uv), materials=[mat])
    scene.set_world(color=(1.0, 1.0, 1.0), strength=1.0)
    scene.set_camera(
        prim.look_at(np.array([0.0, 0.0, 5.0]), (0, 0, 0), up=(0, 1, 0)), type="orthographic", ortho_scale=2.0
    )
    return scene


def image(scene, **kw):
    return render(scene, width=32, height=32, bands=1, bounces=0, shadows=False, outline=False, **kw).image[
        ..., 0
    ]


def test_closest_gives_only_texel_values_and_linear_blends():
    closest = image(textured_quad(texture_interpolation="closest"))
    linear = image(textured_quad())
    assert set(np.unique(np.round(closest, 6))) <= {0.0, 1.0}
    assert np.count_nonzero((linear > 0.05) & (linear < 0.95)) > 100
    # Texel (row 0, col 1) is white: the top-right quarter of the image.
    assert closest[4, 28] == 1.0 and closest[4, 4] == 0.0 and closest[28, 4] == 1.0


def test_extensions_outside_the_unit_square():
    # uvs over [-0.5, 1.5]: the image is the middle half of the quad.
    rep = image(textured_quad(3.0, texture_interpolation="closest", texture_extension="repeat"))
    ext = image(textured_quad(3.0, texture_interpolation="closest", texture_extension="extend"))
    clip = image(textured_quad(3.0, texture_interpolation="closest", texture_extension="clip"))
    inner = np.zeros((32, 32), bool)
    inner[11:21, 11:21] = True
    np.testing.assert_array_equal(rep[inner], clip[inner])
    np.testing.assert_array_equal(rep[inner], ext[inner])
    assert np.all(clip[:4, :] == 0.0) and np.all(clip[:, :4] == 0.0), "clip: transparent black outside"
    assert ext[1, 30] == ext[11, 21] and ext[30, 1] == ext[21, 11], "extend: border texels continue"
    assert not np.array_equal(rep, ext) and len(np.unique(rep[:4, :])) == 2, "repeat: the checker repeats"


def test_bad_names_are_refused_and_pruning_stays_exact():
    with pytest.raises(ValueError, match="texture_interpolation"):
        textured_quad(texture_interpolation="cubic")
    with pytest.raises(ValueError, match="texture_extension"):
        textured_quad(texture_extension="mirror")
    scene = textured_quad(3.0, texture_interpolation="closest", texture_extension="clip")
    scene.add_light("sun", direction=(0.2, 0.1, -1.0), energy=3.0)
    for kw in (dict(bands=2, bounces=0), dict(bands=3, bounces=1, bounce_samples=4, indirect="path")):
        assert_identical(
            render(scene, width=40, height=40, pruning="off", **kw),
            render(scene, width=40, height=40, pruning="exact", **kw),
        )


def test_texture_transform_maps_uvs_as_scaled_uvs_would():
    # u' = 2u − 0.5, v' = 2v − 0.5 (a Mapping node's scale 2 about the centre) on uvs over [0, 1] reads what
    # uvs over [−0.5, 1.5] read: exactly, as doubling and subtracting a half are exact in float here.
    mapped = image(
        textured_quad(1.0, texture_interpolation="closest", texture_transform=[[2, 0, -0.5], [0, 2, -0.5]])
    )
    scaled = image(textured_quad(2.0, texture_interpolation="closest"))
    np.testing.assert_array_equal(mapped, scaled)
    # Swapping u and v mirrors the checker across the diagonal: a 2 x 2 checker is symmetric, so the image
    # stays; u' = u + 0.5 shifts it by one texel, which inverts a 2 x 2 checker.
    plain = image(textured_quad(texture_interpolation="closest"))
    np.testing.assert_array_equal(
        image(textured_quad(texture_interpolation="closest", texture_transform=[[0, 1, 0], [1, 0, 0]])), plain
    )
    shifted = image(
        textured_quad(texture_interpolation="closest", texture_transform=[[1, 0, 0.5], [0, 1, 0]])
    )
    np.testing.assert_array_equal(shifted, 1.0 - plain)
    # The identity given explicitly changes no bit.
    linear = image(textured_quad(1.3))
    np.testing.assert_array_equal(image(textured_quad(1.3, texture_transform=[[1, 0, 0], [0, 1, 0]])), linear)


def test_texture_transform_is_validated_and_keeps_pruning_exact():
    for bad in ([[1, 0], [0, 1]], [[1, 0, 0]], [[1, 0, float("nan")], [0, 1, 0]], "x"):
        with pytest.raises(ValueError, match="texture_transform"):
            textured_quad(texture_transform=bad)
    # The alpha test reads the mapped texture too: a clip material whose holes the transform moves.
    scene = textured_quad(
        1.0, alpha_checker=True, texture_transform=[[3.0, 0.4, 0.1], [-0.4, 3.0, 0.2]], alpha_mode="clip"
    )
    scene.add_light("sun", direction=(0.2, 0.1, -1.0), energy=3.0)
    holes = render(scene, width=40, height=40).passes["object"] < 0
    unmapped = textured_quad(1.0, alpha_checker=True, alpha_mode="clip")
    assert 0.3 < holes.mean() < 0.7
    assert np.count_nonzero(holes != (render(unmapped, width=40, height=40).passes["object"] < 0)) > 100
    for kw in (
        dict(bands=2, bounces=0),
        dict(bands=3, bounces=1, bounce_samples=4, indirect="path"),
        dict(bands=3),
    ):
        assert_identical(
            render(scene, width=40, height=40, pruning="off", **kw),
            render(scene, width=40, height=40, pruning="exact", **kw),
        )
