"""A :class:`SceneDescription` → a ``celbound.Scene``, and a sync's edit applied to one (the only place that
calls the core's scene API)."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

import celbound

from .description import CameraData, MeshData, SceneDescription


def build_scene(desc: SceneDescription) -> celbound.Scene:
    before = len(desc.warnings)
    scene = celbound.Scene()
    mesh_ids = {}
    broken: dict[str, str] = {}
    for key, m in desc.meshes.items():
        try:
            mesh_ids[key] = add_mesh(scene, m)
        except ValueError as exc:  # the core refuses it: the objects using it are skipped, the rest render
            broken[key] = str(exc)
    for inst in desc.instances:
        if inst.mesh in broken:
            desc.warnings.append(f"object {inst.name!r} skipped: {broken[inst.mesh]}")
    material_ids = [scene.add_material(**mat.core_kwargs()) for mat in desc.materials]
    # Description index -> core instance (skipped objects have none) and mesh key -> core mesh, for the
    # edits that keep the scene; `flattened`: the indices whose triangles went in in world space.
    scene.instance_ids = {}
    scene.mesh_ids = mesh_ids
    scene.flattened = set()
    for index, inst in enumerate(desc.instances):
        if inst.mesh not in mesh_ids:
            continue
        options = dict(
            materials=[material_ids[i] for i in inst.materials],
            casts_shadows=inst.casts_shadows,
            outline=inst.outline,
            outline_width=inst.outline_width,
            outline_color=inst.outline_color,
            holdout=inst.holdout,
            camera_visible=inst.camera_visible,
        )
        if not np.all(np.isfinite(inst.transform)):
            desc.warnings.append(f"object {inst.name!r} skipped: its transform is not finite")
            continue
        try:
            scene.instance_ids[index] = scene.add_instance(
                mesh_ids[inst.mesh], transform=inst.transform, **options
            )
            continue
        except ValueError:
            pass
        # Scaled to zero along some axis (artists hide or flatten objects so), or a rotated child of a parent
        # squashed nearly flat: the core instances only what it can invert with float rays, so the triangles
        # go in in world space, as Blender renders them (flat, or nothing where no area is left).
        flat = flattened_mesh(desc.meshes[inst.mesh], inst.transform)
        try:
            flat_id = add_mesh(scene, flat)
        except ValueError as exc:  # placed beyond float's range: skipped, the rest renders
            desc.warnings.append(f"object {inst.name!r} skipped: {exc}")
            continue
        scene.add_instance(flat_id, transform=np.eye(4), **options)
        scene.flattened.add(index)
    for v in desc.volumes:
        scene.add_irradiance_volume(v.lo, v.hi, v.resolution)
    set_lighting(scene, desc)
    set_camera(scene, desc)
    scene.build_warnings = desc.warnings[before:]  # said again with every edit that keeps the scene
    return scene


def _refused_placement(scene: celbound.Scene, desc: SceneDescription, index: int) -> bool:
    """Whether build_scene skipped an instance for where it was placed (a transform not finite, or beyond
    float's range), not for its mesh: moved, it may go in now (an object NaN on one frame only)."""
    return index not in scene.instance_ids and desc.instances[index].mesh in scene.mesh_ids


def apply_edit(edit: Any, scene: celbound.Scene | None) -> celbound.Scene:
    """The core scene for ``edit`` (:class:`..sync.SceneEdit`): a new one when it rebuilds (or there is none,
    or an edited object's instance or new mesh is one the core refuses), else ``scene`` with its instances
    moved and given their new meshes; the camera is the edit's description's either way."""
    if (
        edit.rebuild
        or scene is None
        or any(i not in scene.instance_ids for i in edit.remeshed)
        or any(i in scene.flattened or _refused_placement(scene, edit.desc, i) for i in edit.moves)
    ):
        scene = None  # free the old one before building the next (which flattens what must be)
        return build_scene(edit.desc)
    try:
        for key in sorted(set(edit.remeshed.values()) - set(scene.mesh_ids)):
            scene.mesh_ids[key] = add_mesh(scene, edit.desc.meshes[key])
    except ValueError:  # the core refuses the new mesh: build_scene skips that object with a warning
        scene = None
        return build_scene(edit.desc)
    for index, key in sorted(edit.remeshed.items()):
        scene.set_instance_mesh(scene.instance_ids[index], scene.mesh_ids[key])
    try:
        for index, transform in sorted(edit.moves.items()):
            core_index = scene.instance_ids.get(index)
            if core_index is not None:  # (one refused for its mesh stays out)
                scene.set_instance_transform(core_index, transform)
    except ValueError:  # a move the core cannot instance: build_scene puts that object in in world space
        scene = None
        return build_scene(edit.desc)
    if edit.relight:
        set_lighting(scene, edit.desc)
    set_camera(scene, edit.desc)
    edit.desc.warnings.extend(scene.build_warnings)
    return scene


def set_lighting(scene: celbound.Scene, desc: SceneDescription) -> None:
    """The description's lights (in its order, as a fresh scene gets them) and world, in place of the
    scene's: meshes, instances and their hierarchies stay."""
    scene.clear_lights()
    for li in desc.lights:
        scene.add_light(
            li.type,
            transform=li.transform,
            energy=li.energy,
            color=li.color,
            cast_shadows=li.cast_shadows,
            **li.params,
        )
    scene.set_world(color=desc.world.color, strength=desc.world.strength, transparent=desc.world.transparent)


def flattened_mesh(m: MeshData, transform: np.ndarray) -> MeshData:
    """``m`` moved into world space by a transform the core cannot instance (singular): its positions
    transformed, its normals left to its faces (every face left with an area lies in the one plane or line
    the transform keeps, and so does a normal map: its tangents are dropped)."""
    t = np.asarray(transform, dtype=np.float64)
    positions = (m.positions.astype(np.float64) @ t[:3, :3].T + t[:3, 3]).astype(np.float32)
    return dataclasses.replace(m, positions=np.ascontiguousarray(positions), normals=None, tangents=None)


def add_mesh(scene: celbound.Scene, m) -> int:
    return scene.add_mesh(
        m.positions,
        m.triangles,
        normals=m.normals,
        uvs=m.uvs,
        material_indices=m.material_indices,
        colors=m.colors,
        tangents=m.tangents,
    )


def set_camera(scene: celbound.Scene, desc: SceneDescription) -> None:
    set_view_camera(scene, desc.camera)


def set_view_camera(scene: celbound.Scene, camera: CameraData) -> None:
    """Only the camera (a stereo or multi-view view's, ``camera.view_of_engine``): the rest of the scene and
    its frame caches stay, as between two frames where only the camera moved."""
    scene.set_camera_matrices(camera.view, camera.projection)
