"""Meshes: evaluated Blender meshes → per-corner triangle arrays, through ``foreach_get`` only, and the digest
of what they read (:func:`mesh_content`), by which :class:`.ids.IdMap` shares and keeps the exports."""

from __future__ import annotations

import hashlib
from typing import Any, NamedTuple

import numpy as np

from .. import compat
from . import color_nodes
from .description import ExportError, MeshData


class CornerLayers(NamedTuple):
    """Which per-corner layers an object's materials read: per material slot, the colour attribute its Base
    Color multiplies by (None: none, "" the render colour; ``colors`` is () where no slot reads one) and
    what colour nodes its colours go through (``chains``, a :class:`.color_nodes.Expr` or None per slot;
    () for none), the UV map (None: the render UV map), and whether some slot's normal map needs the UV
    map's tangents (``tangents``)."""

    colors: tuple[str | None, ...] = ()
    uv: str | None = None
    chains: tuple[Any, ...] = ()
    tangents: bool = False


def _get(collection: Any, attr: str, count: int, dtype: type, width: int = 1) -> np.ndarray:
    out = np.empty(count * width, dtype=dtype)
    if count:
        collection.foreach_get(attr, out)
    return out.reshape(-1, width) if width > 1 else out


# Two evaluations of one mesh may differ by a few ulp (Bevel's UVs, from frame to frame), which must not count
# as a change, while any larger change must, however small (a slow fade of a colour, a scrolling UV): meshes
# are found by their float arrays on a grid, and told apart by the arrays themselves, within this share of
# each array's largest magnitude (some 32 ulp of it).
_SAME_WITHIN = 2.0**-18


def _on_grid(values: np.ndarray, step: float) -> bytes:
    with np.errstate(invalid="ignore"):  # NaN (a broken mesh, refused by export_mesh) hashes as any value
        return np.round(values.astype(np.float64) / step).astype(np.int64).tobytes()


def _close(a: np.ndarray, b: np.ndarray) -> bool:
    if a.shape != b.shape:
        return False
    if np.array_equal(a, b, equal_nan=True):
        return True
    scale = max(
        float(np.max(np.abs(x), initial=0.0, where=np.isfinite(x))) for x in (a, b)
    )  # (a non-finite value is refused or zeroed by the export)
    with np.errstate(invalid="ignore"):
        return bool(np.all(np.abs(a - b) <= _SAME_WITHIN * scale))


class MeshContent(NamedTuple):
    """What the export of a mesh reads, as :class:`.ids.IdMap` tells meshes apart: ``grid_key`` digests it with
    its float arrays on a grid (evaluation noise seldom moves a value to another cell), ``floats`` are those
    arrays as read; :meth:`exact_key` digests them bit for bit."""

    grid_key: str
    floats: tuple[np.ndarray, ...]

    def same_as(self, floats: tuple[np.ndarray, ...]) -> bool:
        """Whether a mesh of this grid key whose arrays were ``floats`` shows the same (within a few ulp)."""
        return len(floats) == len(self.floats) and all(_close(a, b) for a, b in zip(self.floats, floats))

    def exact_key(self) -> str:
        h = hashlib.blake2b(self.grid_key.encode(), digest_size=16)
        for values in self.floats:
            h.update(values.tobytes())
        return h.hexdigest()


def corner_faces(mesh: Any) -> np.ndarray:
    """(corners,) the face of each corner: a face's corners are contiguous, the faces' in turn."""
    nf = len(mesh.polygons)
    starts = _get(mesh.polygons, "loop_start", nf, np.int32)
    totals = _get(mesh.polygons, "loop_total", nf, np.int32)
    order = np.argsort(starts, kind="stable")
    return np.repeat(order, totals[order])


def layer_colors(mesh: Any, layer: str, corner_vertex: np.ndarray | None = None) -> np.ndarray | None:
    """(corners, 3) linear RGB of the colour attribute ``layer`` ("" the render colour), or None where the mesh
    has no such attribute. Point- and face-domain values are spread to the corners; legacy (pre-3.2) sRGB
    byte layers are made linear."""
    found = compat.color_attribute(mesh, layer)
    if found is None:
        return None
    attr, domain = found
    nl = len(mesh.loops)
    # (A legacy layer has no data type: colours.)
    width, key, dtype = compat.NUMERIC_ATTRIBUTES.get(
        getattr(attr, "data_type", ""), (4, "color", np.float32)
    )
    count = {"POINT": len(mesh.vertices), "FACE": len(mesh.polygons)}.get(domain, nl)
    values = _get(attr.data, key, count, dtype, width).reshape(count, width).astype(np.float32)
    if width == 1:  # a number reads as grey
        values = np.repeat(values, 3, axis=1)
    elif width == 2:  # a 2-D vector as (x, y, 0)
        values = np.concatenate([values, np.zeros((count, 1), np.float32)], axis=1)
    values = values[:, :3]
    if domain == "POINT":
        if corner_vertex is None:
            corner_vertex = _get(mesh.loops, "vertex_index", nl, np.int32)
        values = values[corner_vertex]
    elif domain == "FACE":
        values = values[corner_faces(mesh)]
    elif domain == "CORNER_SRGB":
        from .colorspace import srgb_to_linear

        values = srgb_to_linear(values)
    return np.ascontiguousarray(values, dtype=np.float32)


def corner_colors(
    mesh: Any, layers: CornerLayers, corner_vertex: np.ndarray | None = None
) -> np.ndarray | None:
    """(corners, 3) linear RGB that each corner's material multiplies its colour by, or None where no slot
    reads a colour attribute: a face's corners take its slot's layer (``layers.colors``, per slot; a face
    past the last slot takes the last, as export_mesh) through its slot's colour nodes (``layers.chains``),
    white where its material reads none, and black where the mesh lacks the attribute it names (as Cycles
    and EEVEE read a missing attribute)."""
    colors = layers.colors
    if not any(c is not None for c in colors):
        return None
    chains = layers.chains or (None,) * len(colors)
    nl = len(mesh.loops)

    def through(values: np.ndarray | None, count: int, s: int) -> np.ndarray:
        if values is None:
            values = np.zeros((count, 3), np.float32)
        return values if chains[s] is None else color_nodes.bake_colors(chains[s], values)

    if len(set(zip(colors, chains))) == 1:  # one layer everywhere
        return through(layer_colors(mesh, colors[0], corner_vertex), nl, 0)  # type: ignore[arg-type]
    nf = len(mesh.polygons)
    slot = np.clip(_get(mesh.polygons, "material_index", nf, np.int32), 0, len(colors) - 1)
    corner_slot = slot[corner_faces(mesh)]
    out = np.ones((nl, 3), np.float32)
    read: dict[str, np.ndarray | None] = {}  # each layer once, however many slots read it
    for s, name in enumerate(colors):
        if name is None:
            continue
        mine = corner_slot == s
        if mine.any():
            if name not in read:
                read[name] = layer_colors(mesh, name, corner_vertex)
            values = read[name]
            out[mine] = through(values[mine] if values is not None else None, int(mine.sum()), s)
    return out


def render_uv_layer(mesh: Any, name: str | None = None) -> Any:
    """The UV map named ``name`` (a UV Map node's), else the one Blender renders with (marked for rendering,
    not the one active for editing)."""
    named = mesh.uv_layers.get(name) if name else None
    if named is not None:
        return named
    return next((layer for layer in mesh.uv_layers if layer.active_render), mesh.uv_layers.active)


def mesh_content(mesh: Any, layers: CornerLayers = CornerLayers()) -> MeshContent:
    """What the export reads: vertex positions, corners, faces, UVs, the colours, and what the corner normals
    follow from: the faces' smooth flags, the sharp edges, custom normals, 3.x's Auto Smooth."""
    h = hashlib.blake2b(digest_size=16)
    floats: list[np.ndarray] = []

    def add_floats(values: np.ndarray, step: float) -> None:
        floats.append(values)
        h.update(_on_grid(values, step))

    nv, nl, nf = len(mesh.vertices), len(mesh.loops), len(mesh.polygons)
    h.update(np.array([nv, nl, nf], dtype=np.int64).tobytes())
    add_floats(_get(mesh.vertices, "co", nv, np.float32, 3), 2.0**-20)
    h.update(_get(mesh.loops, "vertex_index", nl, np.int32).tobytes())
    h.update(_get(mesh.polygons, "loop_start", nf, np.int32).tobytes())
    h.update(_get(mesh.polygons, "material_index", nf, np.int32).tobytes())
    h.update(np.array([len(mesh.materials)], dtype=np.int64).tobytes())  # clamps the slots (export_mesh)
    h.update(_get(mesh.polygons, "use_smooth", nf, bool).tobytes())  # (4.1+: not "sharp_face")
    sharp = compat.sharp_edges(mesh)  # they split the corner normals
    if sharp is not None:
        h.update(b"sharp edges")
        h.update(_get(mesh.loops, "edge_index", nl, np.int32).tobytes())
        h.update(sharp.tobytes())
    uv = render_uv_layer(mesh, layers.uv)
    if uv is not None:
        add_floats(_get(uv.data, "uv", nl, np.float32, 2), 2.0**-16)
    if getattr(mesh, "has_custom_normals", False):
        add_floats(compat.corner_normals(mesh), 2.0**-16)
    h.update(
        repr((getattr(mesh, "use_auto_smooth", False), getattr(mesh, "auto_smooth_angle", 0.0))).encode()
    )
    h.update(repr(("tangents", layers.tangents)).encode())  # they follow from the UVs, normals and corners
    if layers.colors:
        h.update(repr(("colors", layers.colors, layers.chains)).encode())
        # The attribute's colours before the chains: the repr above has the chains.
        colors = corner_colors(mesh, layers._replace(chains=()))
        if colors is not None:
            add_floats(colors, 2.0**-12)
    return MeshContent(h.hexdigest(), tuple(floats))


def export_mesh(mesh: Any, key: str, layers: CornerLayers = CornerLayers()) -> MeshData | None:
    """Per-corner arrays of an evaluated mesh, or None when it has no triangles."""
    compat.prepare_mesh(mesh)
    nt = len(mesh.loop_triangles)
    if nt == 0:
        return None
    nl = len(mesh.loops)
    triangles = _get(mesh.loop_triangles, "loops", nt, np.int32, 3)
    # A face's slot past the last one takes the last (as Blender renders it: a Boolean's cutter faces, or
    # slots removed after the faces were assigned).
    material_indices = np.clip(
        _get(mesh.loop_triangles, "material_index", nt, np.int32), 0, max(len(mesh.materials) - 1, 0)
    )
    co = _get(mesh.vertices, "co", len(mesh.vertices), np.float32, 3)
    corner_vertex = _get(mesh.loops, "vertex_index", nl, np.int32)
    positions = co[corner_vertex]
    # (Blender 3.4 keeps an infinite coordinate as ±FLT_MAX, whose normals overflow.)
    if not np.all(np.isfinite(positions)) or (positions.size and float(np.abs(positions).max()) > 1e30):
        raise ExportError(
            f"mesh {mesh.name!r}: vertex positions are not finite (NaN, infinity or beyond 1e30)"
        )
    notes: list[str] = []
    # A NaN in an attribute (an importer's, a degenerate face's unwrap) spoils one corner in Cycles, not the
    # object: those corners take 0 (a zero normal or tangent: the face's own), with a warning.
    normals = _finite(compat.corner_normals(mesh), "custom normals", notes)
    uv_layer = render_uv_layer(mesh, layers.uv)
    uvs = (
        _finite(_get(uv_layer.data, "uv", nl, np.float32, 2), f"UV coordinates ({uv_layer.name!r})", notes)
        if uv_layer is not None
        else None
    )
    tangents = (
        corner_tangents(mesh, uv_layer, positions, normals, uvs, triangles) if layers.tangents else None
    )
    return MeshData(
        key=key,
        positions=positions,
        triangles=triangles,
        normals=normals,
        uvs=uvs,
        material_indices=material_indices,
        colors=_finite(corner_colors(mesh, layers, corner_vertex), "vertex colours", notes),
        tangents=_finite(tangents, "normal-map tangents", notes),
        notes=tuple(notes),
    )


def _finite(values: np.ndarray | None, what: str, notes: list[str]) -> np.ndarray | None:
    """``values`` with each corner that has a NaN or infinite component set to 0, noted in ``notes``."""
    if values is None or bool(np.all(np.isfinite(values))):
        return values
    bad = ~np.all(np.isfinite(values), axis=1)
    notes.append(f"{int(bad.sum())} of {len(values)} corners' {what} are not finite: 0 there")
    out = np.array(values, dtype=np.float32)
    out[bad] = 0.0
    return out


def corner_tangents(
    mesh: Any,
    uv_layer: Any,
    positions: np.ndarray,
    normals: np.ndarray,
    uvs: np.ndarray | None,
    triangles: np.ndarray,
) -> np.ndarray | None:
    """(corners, 4) tangent and bitangent sign of each face corner for a tangent-space normal map: Blender's
    MikkTSpace tangents of the UV map (``Mesh.calc_tangents``, which Cycles uses too), or where Blender
    cannot make them (faces of more than four corners) each loop triangle's own tangent from its UVs,
    orthogonal to the corner's normal. None without a UV map."""
    if uv_layer is None or uvs is None:
        return None
    nl = len(mesh.loops)
    try:
        mesh.calc_tangents(uvmap=uv_layer.name)
    except RuntimeError:  # an n-gon: "Tangent space can only be computed for tris/quads"
        return _triangle_tangents(positions, normals, uvs, triangles)
    try:
        tangents = np.empty((nl, 4), np.float32)
        tangents[:, :3] = _get(mesh.loops, "tangent", nl, np.float32, 3)
        tangents[:, 3] = _get(mesh.loops, "bitangent_sign", nl, np.float32)
    finally:
        mesh.free_tangents()
    return tangents


def _triangle_tangents(
    positions: np.ndarray, normals: np.ndarray, uvs: np.ndarray, triangles: np.ndarray
) -> np.ndarray:
    """Each loop triangle's tangent (the direction of increasing u over it) and handedness, written to its
    corners and made orthogonal to each corner's normal; corners a triangle's UVs cannot orient keep x."""
    p, uv = positions[triangles].astype(np.float64), uvs[triangles].astype(np.float64)
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    d1, d2 = uv[:, 1] - uv[:, 0], uv[:, 2] - uv[:, 0]
    det = d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1]
    safe = np.where(np.abs(det) > 1e-20, det, 1.0)[:, None]
    t = (e1 * d2[:, 1:2] - e2 * d1[:, 1:2]) / safe
    b = (e2 * d1[:, 0:1] - e1 * d2[:, 0:1]) / safe
    out = np.zeros((len(positions), 4), np.float32)
    out[:, 0], out[:, 3] = 1.0, 1.0
    for k in range(3):
        corner = triangles[:, k]
        n = normals[corner].astype(np.float64)
        tk = t - n * np.sum(n * t, axis=1, keepdims=True)
        length = np.linalg.norm(tk, axis=1)
        ok = (np.abs(det) > 1e-20) & (length > 1e-20)
        sign = np.where(np.sum(np.cross(n, tk) * b, axis=1) < 0.0, -1.0, 1.0)
        out[corner[ok], :3] = tk[ok] / length[ok, None]
        out[corner[ok], 3] = sign[ok]
    return out
