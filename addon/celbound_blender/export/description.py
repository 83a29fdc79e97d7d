"""What the export produces: plain values and numpy arrays that :mod:`.build` hands to the core."""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field, fields

import numpy as np


class ExportError(Exception):
    """A scene Celbound cannot render; the message is shown to the user."""


class ExportCancelled(Exception):
    """The user cancelled the render (Esc) while the scene was being exported."""


@dataclass
class MeshData:
    """Triangles over per-corner vertices (a vertex per face corner, so split/custom normals survive)."""

    key: str  # a digest of the content: equal keys mean equal arrays
    positions: np.ndarray  # (N, 3) float32
    triangles: np.ndarray  # (M, 3) int32
    normals: np.ndarray  # (N, 3) float32
    uvs: np.ndarray | None  # (N, 2) float32
    material_indices: np.ndarray  # (M,) int32, material slots
    colors: np.ndarray | None = None  # (N, 3) float32 linear vertex colours, per corner


@dataclass
class InstanceData:
    mesh: str  # MeshData.key
    transform: np.ndarray  # (4, 4) float64, row-major like matrix_world
    materials: list[int]  # slot -> index into SceneDescription.materials
    name: str
    casts_shadows: bool = True
    outline: bool = True
    outline_width: float = 0.0  # 0: the settings' width
    outline_color: tuple[float, float, float] | None = None  # None: the settings' colour
    holdout: bool = False  # a holdout object or in a holdout collection: alpha 0 where it is seen

    def options(self) -> tuple[object, ...]:
        return (self.casts_shadows, self.outline, self.outline_width, self.outline_color, self.holdout)


@dataclass
class MaterialData:
    name: str
    base_color: tuple[float, float, float]
    shade_color: tuple[float, float, float] | None
    bands: int = 0
    thresholds: list[float] | None = None
    texture: np.ndarray | None = None  # (H, W, 4) float32 linear, top row first
    texture_key: str = ""
    texture_interpolation: str = "linear"  # the Image Texture node's: "linear" or "closest"
    texture_extension: str = "repeat"  # "repeat", "extend" or "clip"
    outline: bool = True
    outline_width: float = 0.0
    outline_color: tuple[float, float, float] | None = None
    softness: float = 0.0
    specular_size: float = 0.0  # radians; 0: no specular band
    specular_threshold: float = 0.0
    specular_color: tuple[float, float, float] = (1.0, 1.0, 1.0)
    rim_width: float = 0.0  # 0: no rim band
    rim_color: tuple[float, float, float] = (1.0, 1.0, 1.0)
    rim_facing_light: bool = False
    emission_color: tuple[float, float, float] = (0.0, 0.0, 0.0)
    emission_strength: float = 0.0
    receives_shadows: bool = True
    hull: bool = False
    hull_width: float = 0.02  # world units, or pixels with hull_width_pixels
    hull_width_pixels: bool = False
    hull_color: tuple[float, float, float] = (0.0, 0.0, 0.0)
    # Transparency (the Principled BSDF's Alpha times the texture's alpha): "opaque", "clip", "hashed" or
    # "blend", and the clip threshold (also Blend's shadows').
    alpha: float = 1.0
    alpha_mode: str = "opaque"
    alpha_threshold: float = 0.5
    # What the export had to change (an alpha out of range, a second image on Alpha), for the render's report.
    # Not a core argument.
    warning: str | None = None
    # The colour attribute Base Color reads (a Color Attribute / Attribute node; "" the mesh's render colour),
    # or None. Not a core argument: the mesh carries the colours.
    vertex_color: str | None = None

    def core_kwargs(self) -> dict[str, object]:
        """The keyword arguments of the core's ``Scene.add_material``: every field but the name and key."""
        return {f.name: getattr(self, f.name) for f in fields(self) if f.name not in ("name", "texture_key", "vertex_color", "warning")}

    def look(self) -> tuple[object, ...]:
        """Everything but the name and the texture's pixels (its key stands for them)."""
        return tuple(getattr(self, f.name) for f in fields(self) if f.name not in ("name", "texture"))


@dataclass
class LightData:
    type: str  # "sun", "point", "spot", "area"
    transform: np.ndarray
    energy: float
    color: tuple[float, float, float]
    params: dict[str, object] = field(default_factory=dict)
    cast_shadows: bool = True


@dataclass
class WorldData:
    color: tuple[float, float, float] = (0.05, 0.05, 0.05)
    strength: float = 1.0
    transparent: bool = False


@dataclass
class VolumeData:
    """An Irradiance Volume: a world box and its probe counts (the indirect cache's grid there)."""

    lo: tuple[float, float, float]
    hi: tuple[float, float, float]
    resolution: tuple[int, int, int]


@dataclass
class CameraData:
    view: np.ndarray  # world -> camera (4, 4)
    projection: np.ndarray  # camera -> clip (4, 4), OpenGL style, from calc_matrix_camera


@dataclass
class SceneDescription:
    meshes: dict[str, MeshData]
    instances: list[InstanceData]
    materials: list[MaterialData]
    lights: list[LightData]
    world: WorldData
    camera: CameraData
    volumes: list[VolumeData] = field(default_factory=list)
    # Said once per render in Blender's report (engine.report WARNING): skipped objects, what is not drawn.
    warnings: list[str] = field(default_factory=list)

    def content_digest(self) -> str:
        """A digest of everything but the camera: equal digests mean a core scene can be kept and only its
        camera moved (the core then reuses its per-node lighting)."""
        h = hashlib.blake2b(digest_size=16)
        for inst in self.instances:
            h.update(inst.mesh.encode())
            h.update(np.ascontiguousarray(inst.transform, dtype=np.float64).tobytes())
            h.update(repr((inst.materials, inst.options())).encode())
        for mat in self.materials:
            h.update(repr(mat.look()).encode())
        for li in self.lights:
            h.update(
                repr((li.type, li.energy, li.color, sorted(li.params.items()), li.cast_shadows)).encode()
            )
            h.update(np.ascontiguousarray(li.transform, dtype=np.float64).tobytes())
        h.update(repr((self.world.color, self.world.strength, self.world.transparent)).encode())
        h.update(repr([(v.lo, v.hi, v.resolution) for v in self.volumes]).encode())
        return h.hexdigest()
