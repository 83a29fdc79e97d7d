"""One render job across frames: the exported meshes and, when only the camera moved, the core scene itself.

Blender makes a new RenderEngine for every frame of ``-a`` (unless persistent data is on), so the state of a
job lives here, keyed by scene and view layer, and is dropped when the job ends (render_complete/cancel)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import celbound
import numpy as np

from .export import camera, export_depsgraph
from .export.build import build_scene, set_camera
from .export.description import LightData, SceneDescription
from .export.mesh import MeshCache


@dataclass
class JobState:
    meshes: MeshCache = field(default_factory=MeshCache)
    scene: celbound.Scene | None = None
    digest: str = ""
    frames: int = 0
    scenes_built: int = 0
    build_warnings: list[str] = field(default_factory=list)  # build_scene's, said again while it is kept


_jobs: dict[str, JobState] = {}


def job_state(key: str) -> JobState:
    if key not in _jobs:
        _jobs[key] = JobState()
    return _jobs[key]


def end_jobs(*_args: Any) -> None:
    _jobs.clear()


def prepare_frame(
    state: JobState,
    depsgraph: Any,
    camera_object: Any,
    width: int,
    height: int,
    settings_key: str = "",
    progress: Any = None,
    preview: bool = False,
) -> tuple[SceneDescription, celbound.Scene, bool]:
    """Exports the frame and returns (description, core scene, whether the core scene was kept: only when
    nothing but the camera changed, geometry, materials, lights, world and ``settings_key`` alike).
    ``progress``: :func:`.export.export_depsgraph`'s (per object; False cancels). ``preview``: a material
    preview (:func:`light_preview`)."""
    state.meshes.begin_frame()
    desc = export_depsgraph(
        depsgraph, state.meshes, camera.export_camera(depsgraph, camera_object, width, height), progress
    )
    if preview:
        light_preview(desc)
    digest = desc.content_digest() + settings_key
    kept = state.scene is not None and digest == state.digest
    if kept:
        set_camera(state.scene, desc)
        desc.warnings.extend(state.build_warnings)
    else:
        state.scene = None  # free the old one before building the next
        before = len(desc.warnings)
        state.scene = build_scene(desc)
        state.build_warnings = desc.warnings[before:]
        state.digest = digest
        state.scenes_built += 1
    state.frames += 1
    return desc, state.scene, kept


# The material preview's key light: a sun from the camera's upper left (its travel direction in camera
# space, x right, y up, looking along -z).
PREVIEW_SUN_DIRECTION = (0.45, -0.55, -0.7)
PREVIEW_SUN_STRENGTH = 3.0


def light_preview(desc: SceneDescription) -> None:
    """In Blender's preview scene (the sphere, cube, ... of Material > Preview) the lit side of the sphere
    came out as the background's grey (issue #18). The preview gets a key sun light from the camera's upper
    left on top of whatever lights it has (the world, background and ambient, stays the preview's)."""
    view = np.asarray(desc.camera.view, dtype=np.float64)
    to_world = np.linalg.inv(view)[:3, :3] if abs(np.linalg.det(view[:3, :3])) > 1e-12 else np.eye(3)
    travel = to_world @ np.asarray(PREVIEW_SUN_DIRECTION, dtype=np.float64)
    z = -travel / np.linalg.norm(travel)  # a sun shines along its -Z
    x = np.cross((0.0, 0.0, 1.0) if abs(z[2]) < 0.99 else (1.0, 0.0, 0.0), z)
    x /= np.linalg.norm(x)
    transform = np.eye(4)
    transform[:3, 0], transform[:3, 1], transform[:3, 2] = x, np.cross(z, x), z
    desc.lights.append(
        LightData(type="sun", transform=transform, energy=PREVIEW_SUN_STRENGTH, color=(1.0, 1.0, 1.0),
                  params={"angle": 0.05})  # fmt: skip
    )
