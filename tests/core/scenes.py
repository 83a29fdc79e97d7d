"""Scene builders, transforms and camera helpers shared by the core tests.

Conventions (docs/python-api.md): matrices are 4x4 row-major with the translation in the last column, like
Blender's ``matrix_world``; a camera looks down its local -Z axis with +Y up and +X to the right; images are
(H, W, ...) with the top row first. Pixel (row i, column j) is sampled at its centre, so in "continuous pixel
coordinates" pixel j spans [j, j + 1) and its centre is j + 0.5.
"""

from __future__ import annotations

import math
from pathlib import Path

import celbound
import numpy as np
import pytest

ASSETS = Path(__file__).resolve().parents[2].parent / "shared" / "assets"

# A tau that is a power of two, so band * TAU is exact and the tolerance "one tau" is not blurred by rounding.
TAU = 2.0**-10


def vertex_normals(positions, triangles, unit: bool = True) -> np.ndarray:
    """Area-weighted smooth normals (trimesh's own need scipy, which the tests do not depend on). With
    unit=False they keep their lengths (zero where no triangle has area), as a user might pass them."""
    p = np.asarray(positions)[triangles]
    face = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    normals = np.zeros_like(positions, dtype=float)
    for k in range(3):
        np.add.at(normals, triangles[:, k], face)
    if not unit:
        return normals
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    return np.where(length > 0, normals / np.maximum(length, 1e-30), [0.0, 0.0, 1.0])


def require_asset(name: str) -> Path:
    path = ASSETS / name
    if not path.is_file():
        pytest.skip(f"test asset {name!r} not found at {ASSETS} (the models live in ../shared/assets)")
    return path


# ---------------------------------------------------------------------------------------------- transforms


def translate(t) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = t
    return m


def scale(s) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3] = np.diag(np.broadcast_to(np.asarray(s, dtype=float), (3,)))
    return m


def rotate(axis: str, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    i, j = {"x": (1, 2), "y": (2, 0), "z": (0, 1)}[axis]
    m = np.eye(4)
    m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
    return m


def apply(m: np.ndarray, points) -> np.ndarray:
    p = np.asarray(points, dtype=float)
    return p @ m[:3, :3].T + m[:3, 3]


def normalize(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def look_at(eye, target, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """A Blender-style camera-to-world matrix: columns are right (+X), up (+Y), back (+Z), position."""
    eye = np.asarray(eye, dtype=float)
    forward = normalize(np.asarray(target, dtype=float) - eye)
    right = normalize(np.cross(forward, up))
    true_up = np.cross(right, forward)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = right, true_up, -forward, eye
    return m


# ---------------------------------------------------------------------------------------------- geometry


def uv_sphere(radius=1.0, center=(0.0, 0.0, 0.0), n_lon=96, n_lat=48, pole_axis="z"):
    """A UV sphere with single pole vertices (no degenerate triangles) and exact per-vertex normals.

    Returns (positions, triangles, normals); triangles wind counter-clockwise seen from outside.
    """
    theta = np.pi * np.arange(1, n_lat) / n_lat
    phi = 2.0 * np.pi * np.arange(n_lon) / n_lon
    st, ct = np.sin(theta)[:, None], np.cos(theta)[:, None]
    ring = np.stack([st * np.cos(phi), st * np.sin(phi), np.repeat(ct, n_lon, axis=1)], axis=-1).reshape(
        -1, 3
    )
    unit = np.vstack([[0.0, 0.0, 1.0], ring, [0.0, 0.0, -1.0]])
    south = len(unit) - 1
    k = np.arange(n_lon)
    k1 = (k + 1) % n_lon
    tris = [np.stack([np.zeros(n_lon, int), 1 + k, 1 + k1], axis=1)]
    for r in range(n_lat - 2):
        a, b = 1 + r * n_lon + k, 1 + r * n_lon + k1
        c, d = a + n_lon, b + n_lon
        tris.append(np.stack([a, c, d], axis=1))
        tris.append(np.stack([a, d, b], axis=1))
    last = 1 + (n_lat - 2) * n_lon
    tris.append(np.stack([last + k, np.full(n_lon, south), last + k1], axis=1))
    triangles = np.vstack(tris).astype(np.int64)
    if pole_axis == "y":  # a cyclic permutation of the axes keeps the winding
        unit = unit[:, [1, 2, 0]]
    elif pole_axis == "x":
        unit = unit[:, [2, 0, 1]]
    positions = unit * radius + np.asarray(center, dtype=float)
    return positions, triangles, unit.copy()


def rect(origin, edge_u, edge_v):
    """A parallelogram of two triangles: corners origin, +u, +u+v, +v; uv (0,0) at origin, (1,1) at +u+v.

    Returns (positions, triangles, normals, uvs); the front side faces u x v.
    """
    o, u, v = (np.asarray(x, dtype=float) for x in (origin, edge_u, edge_v))
    positions = np.array([o, o + u, o + u + v, o + v])
    triangles = np.array([[0, 1, 2], [0, 2, 3]])
    normals = np.repeat(normalize(np.cross(u, v))[None], 4, axis=0)
    uvs = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    return positions, triangles, normals, uvs


def plane(half_size=10.0, z=0.0, center=(0.0, 0.0)):
    """A horizontal square facing +Z: (positions, triangles, normals, uvs)."""
    cx, cy = center
    return rect((cx - half_size, cy - half_size, z), (2 * half_size, 0, 0), (0, 2 * half_size, 0))


def box(center=(0.0, 0.0, 0.0), half=1.0):
    """A closed axis-aligned box of 8 shared vertices and 12 outward-wound triangles, no normals (flat)."""
    h = np.broadcast_to(np.asarray(half, dtype=float), (3,))
    corners = np.array([[(i >> 0) & 1, (i >> 1) & 1, (i >> 2) & 1] for i in range(8)], dtype=float)
    positions = (corners * 2 - 1) * h + np.asarray(center, dtype=float)
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    tris = []
    for a, b, c, d in quads:
        tris += [(a, b, c), (a, c, d)]
    triangles = np.array(tris)
    # Make every triangle face away from the centre (winding is checked, not trusted).
    p = positions[triangles]
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    inward = np.einsum("ij,ij->i", n, p.mean(axis=1) - np.asarray(center, dtype=float)) < 0
    triangles[inward] = triangles[inward][:, [0, 2, 1]]
    return positions, triangles


# ---------------------------------------------------------------------------------------------- scenes


def dark_scene() -> celbound.Scene:
    """A scene whose world adds nothing: ambient 0 and a black background."""
    scene = celbound.Scene()
    scene.set_world(color=(0.0, 0.0, 0.0), strength=0.0)
    return scene


def add_object(scene, positions, triangles, transform=None, object_id=-1, materials=None, **mesh_kwargs):
    """add_mesh + add_instance; returns (mesh id, instance id)."""
    mesh = scene.add_mesh(positions, triangles, **mesh_kwargs)
    inst = scene.add_instance(mesh, transform=transform, object_id=object_id, materials=materials)
    return mesh, inst


def lit_scene() -> celbound.Scene:
    """A sphere on a plane under a sun, with a visible world: something of everything."""
    scene = celbound.Scene()
    scene.set_world(color=(0.1, 0.2, 0.3), strength=1.0)
    red = scene.add_material(base_color=(0.9, 0.2, 0.1))
    pp, pt, pn, _ = plane(3.0)
    add_object(scene, pp, pt, normals=pn, object_id=7)
    sp, st, sn = uv_sphere(1.0, center=(0.3, -0.2, 1.2), n_lon=48, n_lat=24)
    add_object(scene, sp, st, normals=sn, materials=[red], material_indices=np.zeros(len(st), np.int32))
    scene.add_light("sun", direction=(-0.4, 0.3, -1.0), energy=3.0)
    scene.add_light("point", position=(-1.5, 1.5, 2.5), energy=200.0)
    scene.set_camera(transform=look_at((5.0, -6.0, 4.0), (0.0, 0.0, 0.5)), type="perspective", lens=35.0)
    return scene


def analytic_settings(width=64, height=64, **overrides) -> celbound.RenderSettings:
    """Settings for analytic checks: no shadows, no bounces, no outlines unless asked for."""
    kwargs = dict(
        width=width,
        height=height,
        bands=2,
        quantizer="uniform",
        shadows=False,
        bounces=0,
        outline=False,
        seed=0,
    )
    kwargs.update(overrides)
    return celbound.RenderSettings(**kwargs)


def set_ortho_camera(scene, cam_to_world, ortho_scale):
    scene.set_camera(
        transform=cam_to_world, type="orthographic", ortho_scale=ortho_scale, clip_start=0.01, clip_end=1000.0
    )


TOP_DOWN = translate((0.0, 0.0, 10.0))  # an identity-rotation camera at z = 10 looks straight down -Z


# ---------------------------------------------------------------------------------------------- camera math


def pixel_size_ortho(width, height, ortho_scale):
    """World units per pixel of an orthographic camera with sensor_fit "auto" (fitted = larger dimension)."""
    return ortho_scale / max(width, height)


def ortho_rays(cam_to_world, width, height, ortho_scale):
    """Per-pixel ray origins (H, W, 3) through pixel centres, and the common direction (3,)."""
    pix = pixel_size_ortho(width, height, ortho_scale)
    xs = (np.arange(width) + 0.5 - width / 2.0) * pix
    ys = (height / 2.0 - (np.arange(height) + 0.5)) * pix
    x, y = np.meshgrid(xs, ys)
    rot, eye = cam_to_world[:3, :3], cam_to_world[:3, 3]
    origins = eye + x[..., None] * rot[:, 0] + y[..., None] * rot[:, 1]
    return origins, -rot[:, 2]


def hit_plane_z(origins, direction, z=0.0):
    t = (z - origins[..., 2]) / direction[2]
    return origins + t[..., None] * direction


def project_perspective(
    points, cam_to_world, width, height, lens=50.0, sensor_width=36.0, shift_x=0.0, shift_y=0.0
):
    """Continuous pixel coordinates (column, row) of world points; sensor_fit "auto"."""
    p = apply(np.linalg.inv(cam_to_world), points)
    focal_px = lens / sensor_width * max(width, height)
    col = width / 2.0 + focal_px * p[..., 0] / -p[..., 2] - shift_x * max(width, height)
    row = height / 2.0 - focal_px * p[..., 1] / -p[..., 2] + shift_y * max(width, height)
    return col, row


def mask_centroid(mask):
    """Centroid (column, row) of a boolean mask in continuous pixel coordinates (pixel centres at +0.5)."""
    rows, cols = np.nonzero(mask)
    return cols.mean() + 0.5, rows.mean() + 0.5


def transitions(values, valid):
    """Pixel-edge positions j (between pixels j-1 and j) where `values` changes between two valid pixels."""
    values, valid = np.asarray(values), np.asarray(valid)
    both = valid[1:] & valid[:-1]
    change = values[1:] != values[:-1]
    return np.nonzero(both & change)[0] + 1


def run_length_at(mask_row, start):
    """Length of the run of True values in a 1-D mask that contains index `start` (0 if it is False)."""
    if not mask_row[start]:
        return 0
    lo = start
    while lo > 0 and mask_row[lo - 1]:
        lo -= 1
    hi = start
    while hi + 1 < len(mask_row) and mask_row[hi + 1]:
        hi += 1
    return hi - lo + 1
