"""F12 jobs across frames: one :class:`.sync.BlenderSync` per render job, and its core scene.

Blender makes a new RenderEngine for every frame of ``-a`` (unless persistent data is on), so the sync of a
job lives here, keyed by scene and view layer, and is dropped when the job ends (render_complete/cancel).
A frame goes through the sync as the viewport's exports do; the edit (rebuild, move instances, or only the
camera) is applied here, on the main thread."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import celbound
import numpy as np

from .export.build import apply_edit
from .export.description import LightData, SceneDescription
from .sync import BlenderSync, SceneEdit


@dataclass
class JobState:
    sync: BlenderSync = field(default_factory=BlenderSync)  # untracked: F12 frames come without updates
    scene: celbound.Scene | None = None
    frames: int = 0
    scenes_built: int = 0


_jobs: dict[str, JobState] = {}


def job_state(key: str) -> JobState:
    if key not in _jobs:
        _jobs[key] = JobState()
    return _jobs[key]


def end_jobs(*_args: Any) -> None:
    """Frees every job's sync and core scene: after a render completes or is cancelled, and when a file is
    loaded (registered persistent: Blender drops other handlers when it loads a file)."""
    _jobs.clear()


end_jobs._bpy_persistent = True  # what bpy.app.handlers.persistent sets (this module imports no bpy)


def prepare_frame(
    state: JobState, depsgraph: Any, view: Any, progress: Any = None
) -> tuple[SceneDescription, celbound.Scene, SceneEdit]:
    """Exports the frame through the job's sync (``view``: :meth:`.export.camera.View.final`) and applies
    the edit to the job's core scene; returns (description, core scene, edit). ``progress``:
    :func:`.export.export_depsgraph`'s (per object; False cancels)."""
    desc = state.sync.export(depsgraph, view, progress)
    if view.preview:
        light_preview(desc)
    edit = state.sync.edit(desc)
    if edit.rebuild:
        state.scene = None  # free the old one before building the next
        state.scenes_built += 1
    try:
        state.scene = apply_edit(edit, state.scene)
    except BaseException:
        state.scene = None  # half edited: the next frame builds it from its (whole) description
        raise
    state.frames += 1
    return desc, state.scene, edit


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
        LightData(
            type="sun",
            transform=transform,
            energy=PREVIEW_SUN_STRENGTH,
            color=(1.0, 1.0, 1.0),
            params={"angle": 0.05},
        )  # fmt: skip
    )
