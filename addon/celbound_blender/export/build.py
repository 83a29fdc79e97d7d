"""A :class:`SceneDescription` → a ``celbound.Scene``, and a sync's edit applied to one (the only place that
calls the core's scene API)."""

from __future__ import annotations

from typing import Any

import celbound

from .description import SceneDescription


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
    # edits that keep the scene.
    scene.instance_ids = {}
    scene.mesh_ids = mesh_ids
    for index, inst in enumerate(desc.instances):
        if inst.mesh in mesh_ids:
            scene.instance_ids[index] = scene.add_instance(
                mesh_ids[inst.mesh],
                transform=inst.transform,
                materials=[material_ids[i] for i in inst.materials],
                casts_shadows=inst.casts_shadows,
                outline=inst.outline,
                outline_width=inst.outline_width,
                outline_color=inst.outline_color,
                holdout=inst.holdout,
            )
    for v in desc.volumes:
        scene.add_irradiance_volume(v.lo, v.hi, v.resolution)
    set_lighting(scene, desc)
    set_camera(scene, desc)
    scene.build_warnings = desc.warnings[before:]  # said again with every edit that keeps the scene
    return scene


def apply_edit(edit: Any, scene: celbound.Scene | None) -> celbound.Scene:
    """The core scene for ``edit`` (:class:`..sync.SceneEdit`): a new one when it rebuilds (or there is none,
    or an edited object's instance or new mesh is one the core refuses), else ``scene`` with its instances
    moved and given their new meshes; the camera is the edit's description's either way."""
    if edit.rebuild or scene is None or any(i not in scene.instance_ids for i in edit.remeshed):
        scene = None  # free the old one before building the next
        return build_scene(edit.desc)
    try:
        for key in sorted(set(edit.remeshed.values()) - set(scene.mesh_ids)):
            scene.mesh_ids[key] = add_mesh(scene, edit.desc.meshes[key])
    except ValueError:  # the core refuses the new mesh: build_scene skips that object with a warning
        scene = None
        return build_scene(edit.desc)
    for index, key in sorted(edit.remeshed.items()):
        scene.set_instance_mesh(scene.instance_ids[index], scene.mesh_ids[key])
    for index, transform in sorted(edit.moves.items()):
        core_index = scene.instance_ids.get(index)
        if core_index is not None:  # an object the core refused stays out
            scene.set_instance_transform(core_index, transform)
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


def add_mesh(scene: celbound.Scene, m) -> int:
    return scene.add_mesh(
        m.positions,
        m.triangles,
        normals=m.normals,
        uvs=m.uvs,
        material_indices=m.material_indices,
        colors=m.colors,
    )


def set_camera(scene: celbound.Scene, desc: SceneDescription) -> None:
    scene.set_camera_matrices(desc.camera.view, desc.camera.projection)
