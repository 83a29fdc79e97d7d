"""The exports kept across syncs, keyed by Blender datablock (Cycles' ``id_map``): each object's geometry,
the mesh exports by content, materials and image textures. :class:`..sync.BlenderSync` owns one and tags
what the depsgraph updates say changed (``sync_recalc``); the export modules ask it for every datablock.

``tracked`` (the viewport): an entry that is not tagged is trusted, so an unchanged object's mesh is not even
read. Untracked (F12 and ``-a``, where a new frame comes without a list of updates): every mesh is read again
to find its content key, and only a new key is exported; materials are exported again (cheap), their textures
kept by image. Entries no export used are dropped at :meth:`IdMap.end`."""

from __future__ import annotations

from collections import Counter
from typing import TYPE_CHECKING, Any

from .description import ExportError, MaterialData, MeshData

if TYPE_CHECKING:
    from .mesh import CornerLayers

# The export modules (they import bpy through compat) are imported where they are used, so that the sync's
# update logic loads without Blender (tests/blender/test_viewport_logic.py).

# An ID's key (:func:`id_key`): its original's session_uid, or before Blender exposes one its name_full.
IdKey = int | str

# (object key, corner layers the materials read) -> the content key of its evaluated mesh
GeometryKey = tuple[IdKey, "CornerLayers"]


def id_key(id_data: Any) -> IdKey:
    """A key unique to a datablock in this Blender session, the same for its evaluated copy and across
    renames: its original's ``session_uid`` (in Python from 4.x; an evaluated copy's is another, so the
    original's), else (3.x) its ``name_full`` — not ``name``: a local "Cube" and one linked from a library
    share that. (The version difference lives here, not in compat.py: this module and sync.py load without
    bpy, tests/blender/test_viewport_logic.py.)"""
    original = getattr(id_data, "original", None) or id_data
    uid = getattr(original, "session_uid", None)
    if uid:
        return int(uid)
    return str(getattr(original, "name_full", None) or getattr(original, "name", ""))


class IdMap:
    def __init__(self, tracked: bool = False) -> None:
        self.tracked = tracked
        self._geometry: dict[GeometryKey, str] = {}
        self._object_data: dict[IdKey, IdKey] = {}  # object -> its original data's (id_key)
        self._meshes: dict[str, MeshData | None] = {}  # content key -> export (None: no triangles)
        self._mesh_floats: dict[str, tuple] = {}  # content key -> the float arrays it was exported from
        self._near: dict[str, str] = {}  # key on the grid (mesh.MeshContent) -> the content key kept for it
        self._materials: dict[Any, MaterialData] = {}  # material name_full (, ObjectInfo) -> export
        self._textures: dict[tuple, tuple[Any, str]] = {}  # image key -> (pixels, digest)
        self._tagged_objects: set[IdKey] = set()
        self._tagged_meshes: set[IdKey] = set()
        self._tagged_materials: set[str] = set()
        self._all_tagged = True  # nothing exported yet
        self._materials_tagged = self._images_tagged = False
        # This sync's: evaluated datablocks (instances share one), what was used.
        self._pointers: dict[tuple[int, str | None], str] = {}
        self._used: dict[str, set] = {
            "meshes": set(),
            "materials": set(),
            "textures": set(),
            "geometry": set(),
        }
        self.counts: Counter[str] = Counter()
        # The scene frame of this sync (image sequences show a frame of it), and per material export that
        # read a sequence's frame, the scene frame it was read at (kept only while that frame stays).
        self.scene_frame: int | None = None
        self._sequence_read = False
        self._sequence_frames: dict[Any, int | None] = {}
        self._sequence_this_sync = self._sequence_last_sync = False  # any texture read one (the world's too)
        self.cancelled: Any = None  # () -> bool: stop waiting for a sequence's frame (the export's Esc)

    # ------------------------------------------------------------------------------------ sync_recalc
    def tag_object(self, key: IdKey) -> None:
        """The object (its :func:`id_key`)'s evaluated geometry changed (``is_updated_geometry``)."""
        self._tagged_objects.add(key)

    def tag_mesh(self, key: IdKey) -> None:
        """A mesh datablock (its :func:`id_key`) changed: the objects using it are read again."""
        self._tagged_meshes.add(key)

    def tag_material(self, name: str) -> None:
        self._tagged_materials.add(name)

    def tag_materials(self, images: bool = False) -> None:
        """A node group, texture or (``images``) an image changed: every material is exported again."""
        self._materials_tagged = True
        self._images_tagged = self._images_tagged or images

    def tag_all(self) -> None:
        """Something the map cannot attribute (an image, a node group): export every entry again."""
        self._all_tagged = True

    # ------------------------------------------------------------------------------------ one sync
    def begin(self) -> None:
        self._pointers.clear()
        self._sequence_this_sync = False
        for used in self._used.values():
            used.clear()
        self.counts = Counter()
        if self._all_tagged:
            self._geometry.clear()
        if self._all_tagged or self._materials_tagged:
            self._materials.clear()
        if self._all_tagged or self._images_tagged:
            self._textures.clear()

    def end(self) -> None:
        """Drops what this sync did not use and the tags it has acted on."""
        used = self._used
        self._meshes = {k: v for k, v in self._meshes.items() if k in used["meshes"]}
        self._mesh_floats = {k: v for k, v in self._mesh_floats.items() if k in self._meshes}
        self._near = {g: k for g, k in self._near.items() if k in self._meshes}
        self._geometry = {k: v for k, v in self._geometry.items() if k in used["geometry"]}
        self._materials = {k: v for k, v in self._materials.items() if k in used["materials"]}
        self._sequence_frames = {k: v for k, v in self._sequence_frames.items() if k in self._materials}
        self._sequence_last_sync = self._sequence_this_sync
        self._textures = {k: v for k, v in self._textures.items() if k in used["textures"]}
        self._tagged_objects.clear()
        self._tagged_meshes.clear()
        self._tagged_materials.clear()
        self._all_tagged = self._materials_tagged = self._images_tagged = False

    def _trusted(self, owner: IdKey, data: IdKey | None) -> bool:
        return (
            self.tracked
            and not self._all_tagged
            and owner not in self._tagged_objects
            and data is not None
            and data not in self._tagged_meshes
        )

    def geometry(self, ob: Any, inst: Any, layer: CornerLayers) -> MeshData | None:
        """The export of an object's evaluated geometry (None: no triangles). Raises ExportError for geometry
        the core cannot take (the object is skipped)."""
        if ob.type != "MESH":
            temp = ob.to_mesh()  # a temporary mesh: its address is reused, so it is known by content only
            try:
                return self._mesh(temp, None, layer) if temp is not None else None
            finally:
                ob.to_mesh_clear()
        mesh = ob.data
        pointer = (mesh.as_pointer(), layer)
        key = self._pointers.get(pointer)
        ob_key = id_key(ob)
        owner = (ob_key, layer) if not inst.is_instance else None
        if key is None and owner is not None and self._trusted(ob_key, self._object_data.get(ob_key)):
            key = self._geometry.get(owner)
            if key is not None and key in self._meshes:
                self.counts["meshes_kept"] += 1
                self._pointers[pointer] = key
            else:
                key = None
        if key is None:
            return self._mesh(mesh, pointer, layer, owner, _data_key(ob))
        if owner is not None:
            self._used["geometry"].add(owner)
            self._geometry[owner] = key
            self._object_data[ob_key] = _data_key(ob)
        self._used["meshes"].add(key)
        return self._meshes[key]

    def _mesh(
        self,
        mesh: Any,
        pointer: Any,
        layer: CornerLayers,
        owner: GeometryKey | None = None,
        data: IdKey | None = None,
    ) -> MeshData | None:
        from . import mesh as mesh_export

        # The key names one content for as long as the core scene may hold it (build.py keeps core meshes by
        # key): the exact one, or that of a kept export a few ulp away.
        content = mesh_export.mesh_content(mesh, layer)
        key = self._near.get(content.grid_key)
        if key is None or not content.same_as(self._mesh_floats[key]):
            key = content.exact_key()
        self.counts["meshes_read"] += 1
        if key in self._meshes:
            self.counts["meshes_kept"] += 1
        else:
            self._meshes[key] = mesh_export.export_mesh(mesh, key, layer)  # ExportError: nothing is kept
            self._mesh_floats[key] = content.floats
            self._near[content.grid_key] = key
            self.counts["meshes_exported"] += 1
        if pointer is not None:
            self._pointers[pointer] = key
        if owner is not None:
            self._geometry[owner] = key
            self._object_data[owner[0]] = data
            self._used["geometry"].add(owner)
        self._used["meshes"].add(key)
        return self._meshes[key]

    def meshes_used(self) -> dict[str, MeshData | None]:
        """This sync's mesh exports by content key."""
        return {k: self._meshes[k] for k in self._used["meshes"] if k in self._meshes}

    def material(self, material: Any, info: Any = None) -> MaterialData:
        """A material's export; ``info``: for one object (a material that reads Object Info, exported per
        object: :class:`.material.MaterialTable`)."""
        name = material.name_full
        key = name if info is None else (name, info)
        self._used["materials"].add(key)
        kept = self._materials.get(key)
        same_frame = self._sequence_frames.get(key, self.scene_frame) == self.scene_frame
        if kept is not None and self.tracked and name not in self._tagged_materials and same_frame:
            return kept
        from . import material as material_export

        self._sequence_read = False
        data = material_export.export_material(material, info, self.texture)
        if self._sequence_read:
            self._sequence_frames[key] = self.scene_frame
        else:
            self._sequence_frames.pop(key, None)
        self._materials[key] = data
        self.counts["materials_exported"] += 1
        return data

    @property
    def reads_sequences(self) -> bool:
        """Some kept material, or the world, shows a frame of an image sequence (a new scene frame can
        change it)."""
        return bool(self._sequence_frames) or self._sequence_last_sync

    def texture(self, image: Any, user: Any = None) -> tuple[Any, str] | None:
        """(pixels, digest) of an image, read again only when its key (name, size, file, colour space, ...)
        changes or it has unsaved edits; of an image sequence, the frame that ``user`` (the node's
        ImageUser) shows at this sync's scene frame."""
        from . import image_sequence
        from . import material as material_export

        key = material_export.image_key(image)
        if image_sequence.is_sequence(image) and user is not None and self.scene_frame is not None:
            key += (image_sequence.sequence_frame(user, self.scene_frame),)
            self._sequence_read = self._sequence_this_sync = True
        self._used["textures"].add(key)
        if not image.is_dirty and key in self._textures:
            return self._textures[key]
        found = material_export.image_pixels(image, user, self.scene_frame, self.cancelled)
        self.counts["textures_read"] += 1
        if found is not None:
            self._textures[key] = found
        return found


def _data_key(ob: Any) -> IdKey:
    """The :func:`id_key` of an evaluated object's original data (its evaluated mesh, after modifiers, is
    another datablock, whose ``original`` is itself), which a mesh's updates name."""
    original = getattr(ob, "original", None) or ob
    return id_key(getattr(original, "data", None) or ob.data)


__all__ = ["ExportError", "IdMap", "id_key"]
