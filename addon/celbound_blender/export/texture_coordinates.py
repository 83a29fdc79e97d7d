"""Where an Image Texture node reads its image: the UV map a UV Map node names, and the affine map of
the Mapping nodes between it and the texture."""

from __future__ import annotations

from typing import Any

import numpy as np

from .node_tree import through_reroutes

Affine = "tuple[tuple[float, float, float], tuple[float, float, float]]"


def texture_coordinates(image_node: Any) -> tuple[Affine | None, str | None, str | None]:
    """Where an Image Texture node reads its image: (the 2 x 3 affine map of (u, v, 1) that Mapping nodes
    between it and the UV map make, None for none; the UV map named by a UV Map node, None for the mesh's
    render UV map; what was not followed, or None). Followed: an unlinked Vector (the render UV map), UV Map
    nodes, a Texture Coordinate node's UV output and chains of Mapping nodes (Point, Texture and Vector, with
    unlinked Location, Rotation and Scale), as Blender evaluates them with the UV's z = 0 and the image's
    flat projection reading x and y. Anything else (other coordinates, vector math, a linked Mapping input,
    Normal mapping, a non-flat projection) reads the render UV map as it is, and is named."""
    affine = np.eye(3)  # acting on (u, v, 0) lifted to 3D: rows x, y, z; the offset kept apart
    offset = np.zeros(3)
    if getattr(image_node, "projection", "FLAT") != "FLAT":
        return (
            None,
            None,
            f"the image's {image_node.projection.lower()} projection is not followed (flat, on the UV map)",
        )
    socket = image_node.inputs.get("Vector")
    for _ in range(16):
        if socket is None or not socket.is_linked:
            break
        link = through_reroutes(socket.links[0])
        node = link.from_node
        if node.type == "UVMAP":
            return _as_affine(affine, offset), str(node.uv_map) or None, None
        if node.type == "TEX_COORD" and link.from_socket.name == "UV":
            return _as_affine(affine, offset), None, None
        if node.type == "REROUTE":  # a Reroute whose input is unlinked: nothing further
            break
        if node.type != "MAPPING":
            return (
                None,
                None,
                f"its image's Vector comes from a {node.type} node, which is not followed (the UV map is used)",
            )
        step = _mapping_affine(node)
        if step is None:
            return (
                None,
                None,
                "a Mapping node with a linked input or Normal type is not followed (the UV map is used)",
            )
        matrix, shift = step
        affine, offset = affine @ matrix, affine @ shift + offset
        socket = node.inputs.get("Vector")
        if socket is not None and not socket.is_linked:  # a Mapping of the zero vector, as Blender reads it
            return _as_affine(np.zeros((3, 3)), offset), None, None
    else:
        return (
            None,
            None,
            "a chain of more than 16 nodes before its image is not followed (the UV map is used)",
        )
    return _as_affine(affine, offset), None, None


def _mapping_affine(node: Any) -> tuple[np.ndarray, np.ndarray] | None:
    """A Mapping node as (M, t), out = M·in + t (Blender's node_shader_mapping: Point R·(S∘v) + L; Texture
    (Rᵀ·(v − L)) ⊘ S, a zero scale giving 0; Vector R·(S∘v); the rotation Euler XYZ), or None where it cannot
    be followed."""
    kind = getattr(node, "vector_type", "POINT")
    names = ("Location", "Rotation", "Scale")
    sockets = [node.inputs.get(n) for n in names]
    if kind == "NORMAL" or any(s is not None and s.is_linked for s in sockets):
        return None
    location, rotation, scale = (
        np.zeros(3) if s is None else np.asarray(tuple(s.default_value), dtype=np.float64) for s in sockets
    )
    if sockets[2] is None:
        scale = np.ones(3)
    rx, ry, rz = rotation
    cx, sx, cy, sy, cz, sz = np.cos(rx), np.sin(rx), np.cos(ry), np.sin(ry), np.cos(rz), np.sin(rz)
    r = (
        np.array([[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]])
        @ np.array([[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]])
        @ np.array([[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]])
    )
    if kind == "TEXTURE":
        inverse_scale = np.divide(1.0, scale, out=np.zeros(3), where=scale != 0.0)
        m = inverse_scale[:, None] * r.T
        return m, -(m @ location)
    m = r * scale[None, :]
    return m, (location if kind == "POINT" else np.zeros(3))


def _as_affine(affine: np.ndarray, offset: np.ndarray) -> Affine | None:
    """The (u, v, 1) → (x, y) part of out = affine·(u, v, 0) + offset, or None for the identity."""
    rows = tuple(tuple(float(x) for x in (affine[i, 0], affine[i, 1], offset[i])) for i in range(2))
    return None if rows == ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0)) else rows  # type: ignore[return-value]
