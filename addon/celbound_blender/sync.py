"""One Blender sync for F12 and the viewport, as Cycles' ``BlenderSync``: the depsgraph → a scene description
(camera and settings included), through one cache keyed by datablock (:class:`.export.ids.IdMap`), and the
edit that brings the core scene from the last description to the new one (:class:`SceneEdit`).

- :meth:`BlenderSync.sync_recalc` (viewport: ``view_update``): tags what the depsgraph updates say changed
  and returns whether to export again (:data:`EXPORT`) or not (:data:`NONE`).
- :meth:`BlenderSync.export` (main thread, reads bpy): the description; untagged datablocks come from the
  cache (the viewport's ``tracked`` map does not even read them).
- :meth:`BlenderSync.edit` → :class:`SceneEdit`: rebuild the core scene (materials, volumes or the instance
  list changed), or only move instances (``Scene.set_instance_transform``), give edited objects their new
  mesh (``Scene.set_instance_mesh``) and set the lights and world again (``Scene.clear_lights``), or
  nothing but the camera. ``export.build.apply_edit`` applies it: on the main thread for F12, on the viewport's
  worker there.

:attr:`BlenderSync.report` says what the last sync exported and what the core scene needed (and
:meth:`BlenderSync.log_line` in one line). This module imports neither bpy nor the core at the top.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Iterable

import numpy as np

NONE, RENDER, EXPORT = 0, 1, 2

# Data whose change never alters the picture (the view's own matrices are compared separately, so camera
# objects and their data are here too: the camera is exported with every sync).
_IGNORED_ID_TYPES = {"SCREEN", "WINDOWMANAGER", "WORKSPACE", "CAMERA", "BRUSH", "PALETTE", "TEXT"}


def _id_type(update: Any) -> str:
    return getattr(update.id, "id_type", type(update.id).__name__.upper())


def update_level(updates: Iterable[Any]) -> int:
    """NONE or EXPORT (:data:`RENDER`, the kept scene rendered again, is the viewport's after an export).

    An object counts only if its geometry, transform or shading changed (selection alone does not), and a
    camera object never does; any other changed datablock (mesh, material, light, world, image, node tree,
    collection) needs an export, and so does the scene itself: an update of the Scene ID alone comes with
    edits that change what is drawn (an object hidden with the eye icon, a collection excluded or made
    Holdout or Indirect Only, the view layer's Material Override, Film › Transparent, the frame), as with
    its render settings. Untagged objects keep their meshes (the tracked map): such an export reads no mesh
    or material, and an edit that changes nothing renders the kept scene again."""
    for update in updates:
        id_type = _id_type(update)
        if id_type in _IGNORED_ID_TYPES:
            continue
        if id_type == "OBJECT":
            if getattr(update.id, "type", "") == "CAMERA":
                continue
            if update.is_updated_geometry or update.is_updated_transform or update.is_updated_shading:
                return EXPORT
            continue
        return EXPORT
    return NONE


@dataclass
class SceneEdit:
    """What a core scene needs to show ``desc``: ``rebuild`` it, or move the instances in ``moves``
    (description index → world matrix) and give those in ``remeshed`` their new mesh (description index →
    mesh key); with none of these, only the camera (set with every edit)."""

    desc: Any
    rebuild: bool
    moves: dict[int, np.ndarray] = field(default_factory=dict)
    remeshed: dict[int, str] = field(default_factory=dict)
    relight: bool = False  # the lights or the world changed: set them again in the kept scene

    def after(self, older: "SceneEdit | None") -> "SceneEdit":
        """This edit applied to a scene that has not had ``older`` yet (the viewport's worker skips jobs)."""
        if older is None:
            return self
        if self.rebuild or older.rebuild:
            return SceneEdit(self.desc, True)
        return SceneEdit(
            self.desc,
            False,
            {**older.moves, **self.moves},
            {**older.remeshed, **self.remeshed},
            self.relight or older.relight,
        )

    @property
    def changes(self) -> bool:
        return self.rebuild or bool(self.moves) or bool(self.remeshed) or self.relight

    @property
    def summary(self) -> str:
        if self.rebuild:
            return "rebuilt"
        parts = [f"{len(self.moves)} moved"] if self.moves else []
        parts += [f"{len(self.remeshed)} remeshed"] if self.remeshed else []
        parts += ["relit"] if self.relight else []
        return ", ".join(parts) or "kept"


def _light_look(li: Any) -> tuple:
    return (li.type, li.energy, li.color, sorted(li.params.items()), li.cast_shadows, li.transform.tobytes())


def _shared_look(desc: Any) -> tuple:
    """What every instance shares and only a rebuild changes: materials (by look; a texture by its key)
    and irradiance volumes."""
    return ([m.look() for m in desc.materials], [(v.lo, v.hi, v.resolution) for v in desc.volumes])


def _lighting_look(desc: Any) -> tuple:
    """What a kept scene takes again in place (``export.build.set_lighting``): the lights and the world."""
    return (
        [_light_look(li) for li in desc.lights],
        (desc.world.color, desc.world.strength, desc.world.transparent),
    )


def scene_edit(old: Any, new: Any) -> SceneEdit:
    """The edit from the scene of description ``old`` (None: none yet) to ``new``; the camera and the
    settings are not part of it (the core keeps what it can across settings: its prune signature)."""
    if old is None or len(old.instances) != len(new.instances) or _shared_look(old) != _shared_look(new):
        return SceneEdit(new, True)
    moves: dict[int, np.ndarray] = {}
    remeshed: dict[int, str] = {}
    for i, (a, b) in enumerate(zip(old.instances, new.instances)):
        if (a.name, a.materials, a.options()) != (b.name, b.materials, b.options()):
            return SceneEdit(new, True)
        if a.mesh != b.mesh:
            remeshed[i] = b.mesh
        if not np.array_equal(a.transform, b.transform):
            moves[i] = b.transform
    return SceneEdit(new, False, moves, remeshed, _lighting_look(old) != _lighting_look(new))


class BlenderSync:
    """One per F12 job (``session.job_sync``) or viewport session. ``tracked``: the caller reports every
    depsgraph update through :meth:`sync_recalc` (the viewport), so untagged datablocks are trusted."""

    def __init__(self, tracked: bool = False) -> None:
        from .export.ids import IdMap

        self.ids = IdMap(tracked)
        self.desc: Any = None  # the last description an edit was made for
        self.settings_key = ""
        self.syncs = 0
        self.report: dict[str, Any] = {}

    def sync_recalc(self, updates: Iterable[Any]) -> int:
        """Tags the datablocks the depsgraph updates name; returns :func:`update_level` of them."""
        from .export.ids import id_key

        updates = list(updates)
        for update in updates:
            id_type = _id_type(update)
            if id_type == "OBJECT" and update.is_updated_geometry:
                self.ids.tag_object(id_key(update.id))
            elif id_type == "MESH" and update.is_updated_geometry:  # not a shading-only update
                self.ids.tag_mesh(id_key(update.id))
            elif id_type == "MATERIAL":
                self.ids.tag_material(getattr(update.id, "name_full", getattr(update.id, "name", "")))
            elif id_type == "NODETREE" and getattr(update.id, "is_embedded_data", False):
                continue  # a material's own tree: the material's update comes with it
            elif id_type in ("IMAGE", "NODETREE", "TEXTURE"):  # images and node groups: any material
                self.ids.tag_materials(images=id_type == "IMAGE")
        return update_level(updates)

    def export(self, depsgraph: Any, view: Any, progress: Any = None) -> Any:
        """The depsgraph seen through ``view`` (:class:`.export.camera.View`) as a description; ``progress``
        as :func:`.export.export_depsgraph`'s."""
        from .export import export_depsgraph

        t0 = time.perf_counter()
        self.ids.begin()
        try:
            desc = export_depsgraph(depsgraph, view, self.ids, progress)
        except BaseException:
            self.ids.tag_all()  # a half-done export leaves the map as it was, trusting nothing
            raise
        self.ids.end()
        counts = self.ids.counts
        self.report = {
            "time": time.perf_counter() - t0,
            "objects": len(desc.instances),
            "meshes_read": counts["meshes_read"],
            "meshes_exported": counts["meshes_exported"],
            "meshes_kept": counts["meshes_kept"],
            "materials_exported": counts["materials_exported"],
            "textures_read": counts["textures_read"],
            "settings_changed": desc.settings_key != self.settings_key,
        }
        self.settings_key = desc.settings_key
        self.syncs += 1
        return desc

    def edit(self, desc: Any) -> SceneEdit:
        """The edit from the last description to ``desc`` (which becomes the last)."""
        edit = scene_edit(self.desc, desc)
        self.desc = desc
        self.report.update(
            scene_changed=edit.changes,
            core=edit.summary,
            instances_moved=sorted(desc.instances[i].name for i in edit.moves),
            instances_remeshed=sorted(desc.instances[i].name for i in edit.remeshed),
        )
        return edit

    def log_line(self) -> str:
        r = self.report
        moved = r.get("instances_moved", [])
        return (
            f"Celbound sync: {r.get('time', 0.0) * 1000:.1f} ms, {r.get('objects', 0)} objects: "
            f"{r.get('meshes_read', 0)} meshes read ({r.get('meshes_exported', 0)} new), "
            f"{r.get('meshes_kept', 0)} kept unread, {r.get('materials_exported', 0)} materials exported; "
            f"core scene {r.get('core', '?')}" + (f" ({', '.join(moved[:5])})" if moved else "")
        )
