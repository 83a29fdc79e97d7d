"""Blender data → a :class:`~.description.SceneDescription` (numpy arrays, no core objects), one module per
datatype like Cycles' ``blender/`` sync code; :mod:`.build` turns a description into a ``celbound.Scene``."""

from __future__ import annotations

from typing import Any

from . import camera, light, material, mesh, object, probe, settings, world
from .description import ExportCancelled, ExportError, SceneDescription
from .ids import IdMap


def export_depsgraph(
    depsgraph: Any, view: camera.View, ids: IdMap | None = None, progress: object.Progress | None = None
) -> SceneDescription:
    """Everything Celbound renders from the evaluated depsgraph, seen through ``view`` (the camera and the
    render settings come with it: :class:`.camera.View`). ``ids``: the sync's cache by datablock (a fresh
    one exports everything). ``progress(done, total)`` is called after each object (``total`` counts the
    depsgraph's objects: an estimate when instancing adds more); it returns False to stop the export
    (:class:`ExportCancelled`)."""
    ids = IdMap() if ids is None else ids
    ids.scene_frame = depsgraph.scene.frame_current
    ids.cancelled = getattr(progress, "cancelled", None)
    view_camera = view.camera(depsgraph)
    render_settings = view.settings(depsgraph.scene)
    materials = material.MaterialTable(ids.material)
    warnings: list[str] = []
    instances, lights = object.export_instances(depsgraph, ids.geometry, materials, progress, warnings)
    glowing = sorted(
        {m.name for m in materials.materials if m.emission_strength > 0 and any(m.emission_color)}
    )
    if glowing:
        names = ", ".join(repr(n) for n in glowing[:5]) + (" …" if len(glowing) > 5 else "")
        warnings.append(f"emissive materials ({names}) glow but do not light other surfaces")
    warnings.extend(dict.fromkeys(m.warning for m in materials.materials if m.warning))  # once per material
    meshes = {inst.mesh for inst in instances}
    world_data = world.export_world(depsgraph.scene_eval, ids.texture)
    if world_data.warning:
        warnings.append(world_data.warning)
    if not view.viewport:
        warnings.extend(_unrendered_camera_effects(depsgraph.scene_eval, view.camera_object))
    return SceneDescription(
        meshes={k: m for k, m in sorted(ids.meshes_used().items()) if k in meshes and m is not None},
        instances=instances,
        materials=materials.materials,
        lights=lights,
        world=world_data,
        camera=view_camera,
        volumes=probe.export_irradiance_volumes(depsgraph),
        warnings=warnings,
        settings=render_settings,
        settings_key=settings.settings_key(render_settings),
    )


def _unrendered_camera_effects(scene: Any, camera_object: Any) -> list[str]:
    """What a final render's camera and settings ask for that Celbound does not render (docs/guide.md):
    motion blur, and the camera's depth of field."""
    notes = []
    if getattr(scene.render, "use_motion_blur", False):
        notes.append("motion blur is not rendered (every object is drawn at the frame's instant)")
    dof = getattr(getattr(camera_object, "data", None), "dof", None)
    if getattr(camera_object, "type", "") == "CAMERA" and getattr(dof, "use_dof", False):
        notes.append(
            f"camera {camera_object.name!r}: depth of field is not rendered (everything is in focus)"
        )
    return notes


__all__ = [
    "ExportCancelled",
    "ExportError",
    "SceneDescription",
    "camera",
    "export_depsgraph",
    "light",
    "mesh",
]
