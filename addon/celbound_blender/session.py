"""One render job across frames: the exported meshes and, when only the camera moved, the core scene itself.

Blender makes a new RenderEngine for every frame of ``-a`` (unless persistent data is on), so the state of a
job lives here, keyed by scene and view layer, and is dropped when the job ends (render_complete/cancel)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import celbound

from .export import camera, export_depsgraph
from .export.build import build_scene, set_camera
from .export.description import SceneDescription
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
    state: JobState, depsgraph: Any, camera_object: Any, width: int, height: int, settings_key: str = ""
) -> tuple[SceneDescription, celbound.Scene, bool]:
    """Exports the frame and returns (description, core scene, whether the core scene was kept: only when
    nothing but the camera changed, geometry, materials, lights, world and ``settings_key`` alike)."""
    state.meshes.begin_frame()
    desc = export_depsgraph(
        depsgraph, state.meshes, camera.export_camera(depsgraph, camera_object, width, height)
    )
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
