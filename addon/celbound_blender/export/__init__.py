"""Blender data → a :class:`~.description.SceneDescription` (numpy arrays, no core objects), one module per
datatype like Cycles' ``blender/`` sync code; :mod:`.build` turns a description into a ``celbound.Scene``."""

from __future__ import annotations

from typing import Any

from . import camera, light, material, mesh, object, probe, world
from .description import CameraData, ExportCancelled, ExportError, SceneDescription


def export_depsgraph(
    depsgraph: Any, meshes: mesh.MeshCache, view: CameraData, progress: object.Progress | None = None
) -> SceneDescription:
    """Everything Celbound renders from the evaluated depsgraph, seen through ``view``
    (:func:`.camera.export_camera` or, in the viewport, :func:`.camera.view_camera`). ``progress(done,
    total)`` is called after each object (``total`` counts the depsgraph's objects: an estimate when
    instancing adds more); it returns False to stop the export (:class:`ExportCancelled`)."""
    materials = material.MaterialTable()
    warnings: list[str] = []
    instances, lights = object.export_instances(depsgraph, meshes, materials, progress, warnings)
    glowing = sorted({m.name for m in materials.materials if m.emission_strength > 0 and any(m.emission_color)})
    if glowing:
        names = ", ".join(repr(n) for n in glowing[:5]) + (" …" if len(glowing) > 5 else "")
        warnings.append(f"emissive materials ({names}) glow but do not light other surfaces")
    warnings.extend(m.warning for m in materials.materials if m.warning)
    return SceneDescription(
        meshes=meshes.used(),
        instances=instances,
        materials=materials.materials,
        lights=lights,
        world=world.export_world(depsgraph.scene_eval),
        camera=view,
        volumes=probe.export_irradiance_volumes(depsgraph),
        warnings=warnings,
    )


__all__ = [
    "ExportCancelled",
    "ExportError",
    "SceneDescription",
    "camera",
    "export_depsgraph",
    "light",
    "mesh",
]
