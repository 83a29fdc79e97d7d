"""Anti-aliasing where it shows (docs/python-api.md, "Anti-aliasing"): extra samples only in pixels where a
band, object, material, hull or highlight edge passes, soft line edges, and nothing else changes."""

from __future__ import annotations

import celbound
import numpy as np

from .scenes import TOP_DOWN, add_object, analytic_settings, dark_scene, set_ortho_camera, uv_sphere

BASE = np.array([0.9, 0.5, 0.1], np.float32)
SHADE = np.array([0.1, 0.2, 0.6], np.float32)


def scene():
    s = dark_scene()
    mat = s.add_material(base_color=tuple(BASE), shade_color=tuple(SHADE))
    sp, st, sn = uv_sphere(1.0, n_lon=96, n_lat=48)
    add_object(s, sp, st, normals=sn, materials=[mat])
    s.add_light("sun", direction=(-0.6, 0.0, -1.0), energy=3.0)
    set_ortho_camera(s, TOP_DOWN, 2.5)
    return s


def edges(res):
    """Pixels whose band or object differs from a 4-neighbour's."""
    key = res.passes["band"].astype(np.int64) * 1000 + res.passes["object"]
    out = np.zeros(key.shape, bool)
    d = key[:, 1:] != key[:, :-1]
    out[:, 1:] |= d
    out[:, :-1] |= d
    d = key[1:] != key[:-1]
    out[1:] |= d
    out[:-1] |= d
    return out


def test_only_edge_pixels_get_samples_and_they_blend():
    plain = celbound.render(scene(), analytic_settings(80, 80))
    aa = celbound.render(scene(), analytic_settings(80, 80, antialias=4))
    edge = edges(plain)
    np.testing.assert_array_equal(aa.image[~edge], plain.image[~edge])  # nothing else changes
    for name in ("band", "object", "depth", "outline"):
        np.testing.assert_array_equal(aa.passes[name], plain.passes[name])  # passes stay the centre sample's
    assert aa.stats["pixels_antialiased"] == edge.sum() > 50
    assert aa.stats["rays_antialias"] == 4 * edge.sum()
    assert plain.stats["pixels_antialiased"] == 0
    # Band edges: some pixels strictly between the shade and the lit colour, on the line between them.
    hit = plain.passes["object"] >= 0
    inside = hit.copy()  # pixels whose 4 neighbours hit too: their footprint lies on the sphere
    inside[1:-1, 1:-1] &= hit[:-2, 1:-1] & hit[2:, 1:-1] & hit[1:-1, :-2] & hit[1:-1, 2:]
    band_edge = edge & inside
    c = aa.image[band_edge][:, :3]
    t = (c - SHADE) / (BASE - SHADE)
    mixed = (t[:, 0] > 0.01) & (t[:, 0] < 0.99)
    assert mixed.sum() > 10
    np.testing.assert_allclose(t[mixed], np.repeat(t[mixed][:, :1], 3, axis=1), atol=1e-5)
    # Silhouette pixels blend with the black background.
    sil = edge & (plain.passes["object"] < 0)
    assert (aa.image[sil][:, :3].sum(-1) > 0).any()


def test_soft_line_edges():
    kw = dict(outline=True, outline_width=3.0, outline_color=(1.0, 1.0, 1.0))
    hard = celbound.render(scene(), analytic_settings(80, 80, **kw))
    soft = celbound.render(scene(), analytic_settings(80, 80, antialias=2, **kw))
    assert set(np.unique(hard.passes["outline"]).tolist()) <= {0.0, 1.0}
    o = soft.passes["outline"]
    assert ((o > 0) & (o < 1)).any() and o.min() >= 0.0 and o.max() == 1.0
    # Full coverage exactly where the hard disk covers (its radius is (w - 1)/2 = 1, the soft one's 1.5).
    np.testing.assert_array_equal(o[hard.passes["outline"] == 1.0], 1.0)
    # One-pixel lines stay one pixel, fully covered.
    one = celbound.render(scene(), analytic_settings(80, 80, antialias=2, outline=True, outline_width=1.0))
    assert set(np.unique(one.passes["outline"]).tolist()) <= {0.0, 1.0}
