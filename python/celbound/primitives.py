"""Procedural meshes as (positions, triangles, normals) arrays, for demos, benchmarks and quick scenes."""

from __future__ import annotations

import numpy as np

Mesh = tuple[np.ndarray, np.ndarray, np.ndarray | None]


def uv_sphere(radius: float = 1.0, segments: int = 48, rings: int = 24) -> Mesh:
    """A UV sphere about the origin with smooth normals; single vertices at the poles."""
    theta = np.linspace(0.0, np.pi, rings + 1)[1:-1]
    phi = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    ring = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], axis=-1).reshape(-1, 3)
    normals = np.concatenate([[[0.0, 0.0, 1.0]], ring, [[0.0, 0.0, -1.0]]])
    top, bottom = 0, len(normals) - 1
    tris = []
    j = np.arange(segments)
    jn = (j + 1) % segments
    tris.append(np.stack([np.full(segments, top), 1 + j, 1 + jn], axis=1))
    for r in range(rings - 2):
        a = 1 + r * segments + j
        b = 1 + r * segments + jn
        c = a + segments
        d = b + segments
        tris.append(np.stack([a, c, b], axis=1))
        tris.append(np.stack([b, c, d], axis=1))
    last = 1 + (rings - 2) * segments
    tris.append(np.stack([last + j, np.full(segments, bottom), last + jn], axis=1))
    return normals * radius, np.concatenate(tris).astype(np.int32), normals


def box(size: tuple[float, float, float] = (1.0, 1.0, 1.0)) -> Mesh:
    """An axis-aligned box about the origin, flat-shaded (no normals: each face keeps its own)."""
    h = 0.5 * np.asarray(size, dtype=np.float64)
    corners = np.array([[x, y, z] for z in (-1, 1) for y in (-1, 1) for x in (-1, 1)], dtype=np.float64) * h
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    tris = [(a, b, c) for a, b, c, d in quads] + [(a, c, d) for a, b, c, d in quads]
    return corners, np.array(tris, dtype=np.int32), None


def plane(size: float = 2.0, subdivisions: int = 1) -> Mesh:
    """A square in the XY plane facing +Z, split into subdivisions² quads."""
    n = subdivisions + 1
    s = np.linspace(-0.5 * size, 0.5 * size, n)
    x, y = np.meshgrid(s, s, indexing="xy")
    positions = np.stack([x.ravel(), y.ravel(), np.zeros(n * n)], axis=1)
    i, j = np.meshgrid(np.arange(subdivisions), np.arange(subdivisions), indexing="ij")
    a = (i * n + j).ravel()
    tris = np.concatenate([np.stack([a, a + 1, a + n + 1], 1), np.stack([a, a + n + 1, a + n], 1)])
    return positions, tris.astype(np.int32), np.tile([0.0, 0.0, 1.0], (n * n, 1))


def torus(major: float = 1.0, minor: float = 0.3, segments: int = 48, sides: int = 16) -> Mesh:
    """A torus about the Z axis with smooth normals."""
    u = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    v = np.linspace(0.0, 2.0 * np.pi, sides, endpoint=False)
    uu, vv = np.meshgrid(u, v, indexing="ij")
    normals = np.stack([np.cos(vv) * np.cos(uu), np.cos(vv) * np.sin(uu), np.sin(vv)], -1).reshape(-1, 3)
    centres = np.stack([np.cos(uu) * major, np.sin(uu) * major, np.zeros_like(uu)], -1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(segments), np.arange(sides), indexing="ij")
    a = (i * sides + j).ravel()
    b = (i * sides + (j + 1) % sides).ravel()
    c = (((i + 1) % segments) * sides + j).ravel()
    d = (((i + 1) % segments) * sides + (j + 1) % sides).ravel()
    tris = np.concatenate([np.stack([a, c, b], 1), np.stack([b, c, d], 1)])
    return centres + normals * minor, tris.astype(np.int32), normals


def transform(translation=(0.0, 0.0, 0.0), scale=(1.0, 1.0, 1.0), rotation_z: float = 0.0) -> np.ndarray:
    """A 4x4 object-to-world matrix (row-major, Blender's layout): scale, then turn about Z, then move."""
    c, s = np.cos(rotation_z), np.sin(rotation_z)
    m = np.eye(4)
    m[:3, :3] = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ np.diag(np.broadcast_to(scale, (3,)))
    m[:3, 3] = translation
    return m


def look_at(eye, target, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """A camera-to-world matrix looking from eye to target (Blender camera: -Z forward, +Y up)."""
    eye = np.asarray(eye, dtype=np.float64)
    forward = np.asarray(target, dtype=np.float64) - eye
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, up)
    right /= np.linalg.norm(right)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = right, np.cross(right, forward), -forward, eye
    return m


class FigureMeshes:
    """The shared meshes of a toon figure (body and head spheres, eyes, a collar ring), added to a scene
    once and instanced for every figure."""

    def __init__(self, scene, detail: int = 32) -> None:
        self.sphere = scene.add_mesh(*uv_sphere(1.0, detail, max(4, detail // 2)))
        self.eye = scene.add_mesh(*uv_sphere(1.0, max(8, detail // 3), max(4, detail // 6)))
        self.ring = scene.add_mesh(*torus(0.9, 0.18, detail, max(6, detail // 3)))


def add_figure(
    scene,
    meshes: FigureMeshes,
    position,
    body: int,
    trim: int,
    eyes: int,
    object_id: int = -1,
    scale: float = 1.0,
    turn: float = 0.0,
) -> None:
    """A figure standing at `position` (its feet), about 3.6·scale tall, facing -Y turned by `turn`."""
    x, y, z = position
    c, s = np.cos(turn), np.sin(turn)

    def at(dx: float, dy: float, dz: float) -> tuple[float, float, float]:
        return (x + scale * (c * dx - s * dy), y + scale * (s * dx + c * dy), z + scale * dz)

    k = scale
    parts = [
        (meshes.sphere, at(0.0, 0.0, 1.2), (k, k, 1.2 * k), body),
        (meshes.sphere, at(0.0, 0.0, 2.9), (0.7 * k,) * 3, body),
        (meshes.eye, at(-0.25, -0.62, 3.05), (0.14 * k,) * 3, eyes),
        (meshes.eye, at(0.25, -0.62, 3.05), (0.14 * k,) * 3, eyes),
        (meshes.ring, at(0.0, 0.0, 2.25), (0.8 * k,) * 3, trim),
    ]
    for mesh, where, size, material in parts:
        scene.add_instance(
            mesh, transform=transform(where, size, turn), object_id=object_id, materials=[material]
        )
