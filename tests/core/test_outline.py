"""Outlines (docs/python-api.md "Outlines"): edges between neighbouring pixels, the nearer pixel marked,
widened to a disk of `outline_width` pixels (or `outline_width * height` when relative)."""

from __future__ import annotations

import math

import celbound
from celbound import primitives as prim
import numpy as np
import pytest

from .scenes import (
    TOP_DOWN,
    add_object,
    analytic_settings,
    box,
    look_at,
    rect,
    rotate,
    run_length_at,
    set_ortho_camera,
    translate,
    uv_sphere,
)

GREY = (0.6, 0.6, 0.6)
RED = (1.0, 0.0, 0.0)


def world_lit_scene():
    """World light only (L = 1.5: every surface in its top band), black opaque background."""
    scene = celbound.Scene()
    scene.set_world(color=(1.0, 1.0, 1.0), strength=1.5, transparent=True)
    return scene


def outline_settings(W, H, **kw):
    base = dict(
        outline=True,
        outline_width=1.0,
        outline_color=RED,
        outline_depth=True,
        outline_normal=True,
        outline_object=True,
        outline_material=True,
    )
    base.update(kw)
    return analytic_settings(W, H, **base)


def shift_any(mask):
    """Pixels with a 4-neighbour in `mask` (edges of the image count as not in the mask)."""
    out = np.zeros_like(mask)
    out[1:] |= mask[:-1]
    out[:-1] |= mask[1:]
    out[:, 1:] |= mask[:, :-1]
    out[:, :-1] |= mask[:, 1:]
    return out


def shift_any8(mask):
    out = shift_any(mask)
    out[1:, 1:] |= mask[:-1, :-1]
    out[1:, :-1] |= mask[:-1, 1:]
    out[:-1, 1:] |= mask[1:, :-1]
    out[:-1, :-1] |= mask[1:, 1:]
    return out


def face_on_cube_scene():
    """A cube seen face-on from above: one square face, 50 x 50 px in a 100 x 100 view."""
    scene = world_lit_scene()
    mat = scene.add_material(base_color=GREY)
    bp, bt = box(half=1.0)
    add_object(scene, bp, bt, materials=[mat], material_indices=np.zeros(len(bt), np.int32))
    set_ortho_camera(scene, TOP_DOWN, 4.0)
    return scene


def sphere_scene():
    scene = world_lit_scene()
    mat = scene.add_material(base_color=GREY)
    sp, st, sn = uv_sphere(1.6, n_lon=96, n_lat=48)
    add_object(scene, sp, st, normals=sn, materials=[mat], material_indices=np.zeros(len(st), np.int32))
    set_ortho_camera(scene, TOP_DOWN, 4.0)
    return scene


@pytest.mark.parametrize("make_scene", [face_on_cube_scene, sphere_scene], ids=["cube", "sphere"])
def test_silhouette_is_marked_on_the_object_side(make_scene):
    res = celbound.render(make_scene(), outline_settings(100, 100))
    outline, obj, img = res.passes["outline"], res.passes["object"], res.image
    hit = obj >= 0
    miss = ~hit
    assert set(np.unique(outline).tolist()) <= {0.0, 1.0}
    ring4 = hit & shift_any(miss)
    ring8 = hit & shift_any8(miss)
    # Width 1: exactly the hit pixels next to a miss (whether diagonal neighbours count is not specified).
    assert np.all(outline[ring4] == 1.0), "every silhouette pixel on the object side is marked"
    assert np.all(outline[~ring8] == 0.0), "nothing else is marked: not the background, not the interior"
    if make_scene is face_on_cube_scene:
        rows, cols = np.nonzero(hit)
        assert (rows.min(), rows.max(), cols.min(), cols.max()) == (25, 74, 25, 74)
        np.testing.assert_array_equal(outline == 1.0, ring4)
    # Drawn in the outline colour, opaque; elsewhere the object keeps its own colour.
    drawn = outline == 1.0
    np.testing.assert_allclose(img[drawn], np.broadcast_to([*RED, 1.0], img[drawn].shape), atol=1e-6)
    interior = hit & ~drawn
    np.testing.assert_allclose(img[interior][:, :3], np.broadcast_to(GREY, (interior.sum(), 3)), atol=1e-6)


def test_outline_off_gives_an_empty_pass_and_no_outline_colour():
    res = celbound.render(face_on_cube_scene(), outline_settings(100, 100, outline=False))
    np.testing.assert_array_equal(res.passes["outline"], 0.0)
    hit = res.passes["object"] >= 0
    np.testing.assert_allclose(res.image[hit][:, :3], np.broadcast_to(GREY, (hit.sum(), 3)), atol=1e-6)


def _left_line_width(res):
    """Width in pixels of the outline run at the left silhouette, along the centre row."""
    H = res.image.shape[0]
    row = H // 2
    hit_cols = np.nonzero(res.passes["object"][row] >= 0)[0]
    return run_length_at(res.passes["outline"][row] == 1.0, hit_cols.min())


def test_absolute_width_is_in_pixels():
    widths = [
        _left_line_width(celbound.render(face_on_cube_scene(), outline_settings(W, H, outline_width=3.0)))
        for W, H in [(160, 120), (320, 240)]
    ]
    assert widths[0] == widths[1], widths
    assert abs(widths[0] - 3) <= 1, widths  # a disk 3 px across, centred on a pixel


def test_relative_width_scales_with_resolution():
    widths = []
    for W, H in [(160, 120), (320, 240)]:
        res = celbound.render(
            face_on_cube_scene(), outline_settings(W, H, outline_width=0.05, outline_width_relative=True)
        )
        widths.append(_left_line_width(res))
    # 0.05 * height: 6 px, then 12 px; a disk centred on a pixel covers that +-1 px along a row.
    assert abs(widths[0] - 6) <= 1, widths
    assert abs(widths[1] - 2 * widths[0]) <= 1, widths


def crease_scene():
    """A flat-shaded cube turned 45 deg about Z, seen horizontally: two faces meet at a vertical edge in the
    middle of the view, their normals 90 deg apart, depth continuous across it."""
    scene = world_lit_scene()
    mat = scene.add_material(base_color=GREY)
    bp, bt = box(half=1.0)
    add_object(
        scene,
        bp,
        bt,
        transform=rotate("z", math.pi / 4),
        materials=[mat],
        material_indices=np.zeros(len(bt), np.int32),
    )
    set_ortho_camera(scene, look_at((0.0, -10.0, 0.0), (0.0, 0.0, 0.0)), 4.0)
    return scene


@pytest.mark.parametrize(
    "angle_deg, use_normal, drawn", [(80.0, True, True), (100.0, True, False), (80.0, False, False)]
)
def test_normal_angle_edge(angle_deg, use_normal, drawn):
    res = celbound.render(
        crease_scene(),
        outline_settings(
            100, 100, outline_depth=False, outline_normal=use_normal, outline_angle=math.radians(angle_deg)
        ),
    )
    outline, normal = res.passes["outline"], res.passes["normal"]
    rows = slice(30, 70)  # z in (-0.8, 0.8): away from the top and bottom silhouette
    # Test set-up: the two faces are where they should be, normals 90 deg apart.
    np.testing.assert_allclose(normal[50, 30], [-math.sqrt(0.5), -math.sqrt(0.5), 0.0], atol=1e-5)
    np.testing.assert_allclose(normal[50, 70], [math.sqrt(0.5), -math.sqrt(0.5), 0.0], atol=1e-5)
    # The crease is at x = 0, the edge between columns 49 and 50.
    crease = outline[rows, 49:51].max(axis=1)
    assert np.all(crease == (1.0 if drawn else 0.0)), crease
    assert np.all(outline[rows, 20:48] == 0.0) and np.all(outline[rows, 52:80] == 0.0)
    if drawn:
        assert np.all(outline[rows, 49:51].sum(axis=1) <= 2)


def _two_squares(scene, same_object, same_material):
    """Two unit squares side by side at z = 0, touching along x = 0."""
    m0 = scene.add_material(base_color=GREY)
    m1 = m0 if same_material else scene.add_material(base_color=(0.3, 0.6, 0.9))
    lp, lt, _, _ = rect((-1.0, -0.5, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0))
    rp, rt, _, _ = rect((0.0, -0.5, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0))
    if same_object:
        add_object(
            scene,
            np.vstack([lp, rp]),
            np.vstack([lt, rt + 4]),
            materials=[m0, m1],
            material_indices=[0, 0, 1, 1],
        )
    else:
        add_object(scene, lp, lt, object_id=1, materials=[m0], material_indices=[0, 0])
        add_object(scene, rp, rt, object_id=2, materials=[m1], material_indices=[0, 0])


@pytest.mark.parametrize("which", ["object", "material"])
@pytest.mark.parametrize("enabled", [True, False])
def test_object_and_material_id_edges(which, enabled):
    scene = world_lit_scene()
    _two_squares(scene, same_object=which == "material", same_material=which == "object")
    set_ortho_camera(scene, TOP_DOWN, 4.0)
    flags = {"outline_object": True, "outline_material": True, f"outline_{which}": enabled}
    res = celbound.render(scene, outline_settings(64, 64, outline_depth=False, outline_normal=False, **flags))
    outline = res.passes["outline"]
    # 16 px per unit: the squares span rows 24..39 and the seam is between columns 31 and 32.
    rows = slice(26, 38)
    seam = outline[rows, 31:33].max(axis=1)
    assert np.all(seam == (1.0 if enabled else 0.0)), seam
    assert np.all(outline[rows, 19:30] == 0.0) and np.all(outline[rows, 34:45] == 0.0)


def test_a_material_edge_on_a_floor_seen_level_is_a_straight_line():
    """Two materials meeting along x = 0 on a floor, the camera beside the seam with no roll: along each
    image row the floor lies at one depth, which only float rounding tells apart, so the line's side is a
    tie (left/top pixel). It used to follow the rounding and wobble by a pixel back and forth along the
    straight edge; now its column moves one way only, row by row."""
    scene = world_lit_scene()
    m0, m1 = scene.add_material(base_color=GREY), scene.add_material(base_color=(0.3, 0.6, 0.9))
    lp, lt, _, _ = rect((-4.0, -4.0, 0.0), (4.0, 0.0, 0.0), (0.0, 8.0, 0.0))
    rp, rt, _, _ = rect((0.0, -4.0, 0.0), (4.0, 0.0, 0.0), (0.0, 8.0, 0.0))
    add_object(
        scene, np.vstack([lp, rp]), np.vstack([lt, rt + 4]), materials=[m0, m1], material_indices=[0, 0, 1, 1]
    )
    scene.set_camera(look_at((0.37, -6.0, 4.0), (0.37, 0.0, 0.0)), lens=50.0)
    settings = outline_settings(320, 240, outline_depth=False, outline_normal=False, outline_object=False)
    outline = celbound.render(scene, settings).passes["outline"]
    columns = [int(np.flatnonzero(outline[y] == 1.0).mean()) for y in range(40, 200) if outline[y].any()]
    assert len(columns) > 150, columns
    steps = np.diff(columns)
    assert np.all(steps >= 0) or np.all(steps <= 0), columns


@pytest.mark.parametrize("use_depth", [True, False])
def test_depth_edge_marks_the_nearer_pixel(use_depth):
    """A small square 2 units above a big one (relative depth step 0.25 > 0.05): one mesh, one material,
    same normals, so only the depth test can draw the edge, and it must be drawn on the near square."""
    scene = world_lit_scene()
    bp, bt, _, _ = rect((-5.0, -5.0, 0.0), (10.0, 0.0, 0.0), (0.0, 10.0, 0.0))  # fills the view
    sp, st, _, _ = rect((-1.0, -1.0, 2.0), (2.0, 0.0, 0.0), (0.0, 2.0, 0.0))
    add_object(scene, np.vstack([bp, sp]), np.vstack([bt, st + 4]))
    set_ortho_camera(scene, TOP_DOWN, 4.0)
    res = celbound.render(scene, outline_settings(64, 64, outline_depth=use_depth, outline_normal=True))
    outline, depth = res.passes["outline"], res.passes["depth"]
    near = depth < 9.0
    assert near.sum() == 32 * 32
    if not use_depth:
        np.testing.assert_array_equal(outline, 0.0)
        return
    ring = near & shift_any(~near)
    np.testing.assert_array_equal(outline == 1.0, ring)


@pytest.mark.parametrize("orthographic", [False, True])
def test_a_floor_seen_at_a_grazing_angle_draws_no_depth_lines(orthographic):
    """A 1 km floor under a low camera: towards the horizon its depth grows by far more than the 5%
    threshold from one row to the next, but evenly (in inverse depth for a perspective camera, in depth for
    an orthographic one), so no line lies on it: only the horizon's silhouette against the sky and the box's
    own lines. Before, a band of depth lines some 15 pixels high blackened the horizon."""
    scene = world_lit_scene()
    fp, ft, _, _ = rect((-500.0, -500.0, 0.0), (1000.0, 0.0, 0.0), (0.0, 1000.0, 0.0))
    add_object(scene, fp, ft, object_id=0)
    bp, bt = box((0.0, 21.0, 1.0), 1.0)
    add_object(scene, bp, bt, object_id=1)
    eye = np.array([0.0, 0.0, 1.7])
    if orthographic:
        set_ortho_camera(scene, look_at(eye, (0.0, 100.0, 1.0)), 8.0)
    else:
        scene.set_camera(look_at(eye, (0.0, 100.0, 1.2)), lens=35.0)
    res = celbound.render(scene, outline_settings(240, 136, outline_normal=False, outline_object=True))
    outline, obj, depth = res.passes["outline"] == 1.0, res.passes["object"], res.passes["depth"]
    floor = obj == 0
    step = np.abs(np.diff(np.where(floor, depth, np.nan), axis=0)) / np.minimum(depth[1:], depth[:-1])
    assert np.nanmax(step) > 0.2, "the floor's depth must step far over the threshold somewhere"
    # Floor pixels with a line: only next to the sky (the horizon) or next to the box.
    near_other = shift_any(~floor)
    assert not (outline & floor & ~near_other).any()
    assert (outline & (obj == 1)).sum() > 10  # the box keeps its outline


def test_per_material_outline_on_off_width_and_colour():
    """A material's own outline settings change its lines, and only its lines."""
    scene = celbound.Scene()
    plain = scene.add_material(base_color=(0.5, 0.5, 0.5))
    styled = scene.add_material(base_color=(0.5, 0.5, 0.5), outline_width=5.0, outline_color=(1.0, 0.0, 0.0))
    hidden = scene.add_material(base_color=(0.5, 0.5, 0.5), outline=False)
    cube = scene.add_mesh(*prim.box((1.5, 1.5, 1.5))[:2])
    for k, mat in enumerate((plain, styled, hidden)):
        scene.add_instance(cube, transform=prim.transform(((k - 1) * 3.0, 0.0, 0.0)), materials=[mat])
    scene.set_world(color=(1.0, 1.0, 1.0), strength=1.0)
    scene.set_camera(prim.look_at((0.0, -10.0, 0.0), (0.0, 0.0, 0.0)), type="orthographic", ortho_scale=10.0)
    r = celbound.render(scene, celbound.RenderSettings(width=200, height=100, shadows=False, bounces=0))
    obj = r.passes["object"]
    line = r.passes["outline"] > 0
    third = [slice(0, 66), slice(67, 133), slice(134, 200)]
    counts = [int(line[:, s].sum()) for s in third]
    assert counts[0] > 0 and counts[1] > 2 * counts[0] and counts[2] == 0
    red = np.all(r.image[..., :3] == (1.0, 0.0, 0.0), axis=-1)
    assert np.array_equal(red[:, third[1]], line[:, third[1]])  # the styled cube's lines are red ...
    assert not red[:, third[0]].any() and np.all(
        r.image[:, third[0]][line[:, third[0]]][:, :3] == 0.0
    )  # ... only
    assert np.any(obj[:, third[2]] >= 0)
    with pytest.raises(ValueError, match="outline_width"):
        scene.add_material(outline_width=-1.0)


def test_silhouette_toggle_removes_only_background_edges():
    on = celbound.render(sphere_scene(), outline_settings(100, 100))
    off = celbound.render(sphere_scene(), outline_settings(100, 100, outline_silhouette=False))
    assert on.passes["outline"].sum() > 100
    # A smooth sphere against the background has no other edge: nothing is left.
    np.testing.assert_array_equal(off.passes["outline"], 0.0)


def test_reference_height_widths_scale_with_resolution():
    widths = []
    for W, H in [(160, 120), (320, 240), (640, 480)]:
        s = outline_settings(W, H, outline_width=3.0, outline_reference_height=120)
        widths.append(_left_line_width(celbound.render(face_on_cube_scene(), s)))
    # 3 px at 120 rows, 6 at 240, 12 at 480 (a disk centred on a pixel: +-1 along a row).
    assert abs(widths[0] - 3) <= 1 and abs(widths[1] - 6) <= 1 and abs(widths[2] - 12) <= 1, widths
    assert widths[0] < widths[1] < widths[2]


def two_boxes_scene(object_options=({}, {}), material_kwargs=({}, {})):
    """Two unit boxes seen from above, left (object 0) and right (object 1), each of its own material."""
    scene = world_lit_scene()
    bp, bt = box(half=0.6)
    for k, x in enumerate((-1.0, 1.0)):
        mat = scene.add_material(base_color=GREY, **material_kwargs[k])
        mesh = scene.add_mesh(bp, bt, material_indices=np.zeros(len(bt), np.int32))
        scene.add_instance(mesh, transform=translate((x, 0.0, 0.0)), materials=[mat], **object_options[k])
    set_ortho_camera(scene, TOP_DOWN, 4.0)
    return scene


def _colour_mask(res, colour):
    return np.all(np.abs(res.image[..., :3] - np.asarray(colour)) < 1e-6, axis=-1)


def test_per_object_line_colour_width_and_off():
    W = H = 100
    plain = celbound.render(two_boxes_scene(), outline_settings(W, H))
    styled = celbound.render(
        two_boxes_scene(({"outline_color": (0, 0, 1), "outline_width": 3.0}, {"outline": False})),
        outline_settings(W, H),
    )
    left = np.zeros((H, W), bool)
    left[:, : W // 2] = True
    # Object 0: blue lines, wider than the plain ones; object 1: no lines at all.
    blue = _colour_mask(styled, (0, 0, 1))
    assert blue.any() and not (blue & ~left).any()
    assert (styled.passes["outline"][left] == 1.0).sum() > 1.5 * (plain.passes["outline"][left] == 1.0).sum()
    np.testing.assert_array_equal(styled.passes["outline"][~left], 0.0)
    # A material's own line colour wins over its object's.
    mixed = celbound.render(
        two_boxes_scene(({"outline_color": (0, 0, 1)}, {}), ({"outline_color": (0, 1, 0)}, {})),
        outline_settings(W, H),
    )
    assert _colour_mask(mixed, (0, 1, 0)).any() and not _colour_mask(mixed, (0, 0, 1)).any()


def test_width_falloff_with_depth():
    """Two equal boxes, one far below the other, seen by a perspective camera: with the falloff the far
    box's lines thin to the minimum width, the near box's keep theirs."""

    def scene():
        s = world_lit_scene()
        mat = s.add_material(base_color=GREY)
        bp, bt = box(half=0.5)
        for x, z in ((-0.8, 0.0), (0.8, -6.0)):
            mesh = s.add_mesh(bp, bt, material_indices=np.zeros(len(bt), np.int32))
            s.add_instance(mesh, transform=translate((x, 0.0, z)), materials=[mat])
        s.set_camera(transform=translate((0.0, 0.0, 5.0)), lens=30.0)
        return s

    W = H = 160
    full = celbound.render(scene(), outline_settings(W, H, outline_width=5.0))
    fall = celbound.render(
        scene(),
        outline_settings(
            W,
            H,
            outline_width=5.0,
            outline_falloff_start=6.0,
            outline_falloff_end=10.0,
            outline_falloff_min=0.2,
        ),
    )
    depth = full.passes["depth"]
    near = np.isfinite(depth) & (depth < 6.0)
    lines_full, lines_fall = full.passes["outline"] == 1.0, fall.passes["outline"] == 1.0
    left = np.zeros((H, W), bool)
    left[:, : W // 2] = True
    # The near box (left, depth < 6) keeps its lines pixel for pixel; the far one's shrink to width 1.
    np.testing.assert_array_equal(lines_full[left], lines_fall[left])
    assert near[left].any()
    far_full, far_fall = lines_full[~left].sum(), lines_fall[~left].sum()
    assert 0 < far_fall < 0.5 * far_full, (far_fall, far_full)
