"""A scene as a list of calls: the benchmark scenes are built once into a recorder, then replayed into the
core (:meth:`SceneRecorder.to_core`) or into Blender (bench/blender_scenes.py), so both get the same scene."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .scene import Scene


@dataclass
class SceneRecorder:
    """Takes the calls of :class:`celbound.Scene` that build a scene and keeps them (arrays copied)."""

    meshes: list[dict[str, Any]] = field(default_factory=list)
    instances: list[dict[str, Any]] = field(default_factory=list)
    materials: list[dict[str, Any]] = field(default_factory=list)
    lights: list[tuple[str, dict[str, Any]]] = field(default_factory=list)
    world: dict[str, Any] = field(default_factory=dict)
    camera: dict[str, Any] = field(default_factory=dict)

    def add_mesh(
        self, positions, triangles, normals=None, uvs=None, material_indices=None, colors=None
    ) -> int:
        copy = lambda a: None if a is None else np.array(a)  # noqa: E731
        self.meshes.append(
            dict(
                positions=copy(positions),
                triangles=copy(triangles),
                normals=copy(normals),
                uvs=copy(uvs),
                material_indices=copy(material_indices),
                colors=copy(colors),
            )
        )
        return len(self.meshes) - 1

    def add_instance(self, mesh: int, transform=None, object_id: int = -1, materials=None) -> int:
        self.instances.append(
            dict(
                mesh=mesh,
                transform=None if transform is None else np.array(transform),
                object_id=object_id,
                materials=None if materials is None else list(materials),
            )
        )
        return len(self.instances) - 1

    def add_material(self, **kwargs) -> int:
        self.materials.append(dict(kwargs))
        return len(self.materials) - 1

    def add_light(self, type: str, **kwargs) -> int:
        self.lights.append((type, dict(kwargs)))
        return len(self.lights) - 1

    def set_world(self, **kwargs) -> None:
        self.world = dict(kwargs)

    def set_camera(self, transform=None, **kwargs) -> None:
        self.camera = dict(kwargs, transform=None if transform is None else np.array(transform))

    @property
    def triangle_count(self) -> int:
        return sum(len(m["triangles"]) for m in self.meshes)

    @property
    def instance_count(self) -> int:
        return len(self.instances)

    def to_core(self) -> Scene:
        scene = Scene()
        for m in self.meshes:
            scene.add_mesh(**m)
        for m in self.materials:
            scene.add_material(**m)
        for i in self.instances:
            scene.add_instance(**i)
        for type_, kwargs in self.lights:
            scene.add_light(type_, **kwargs)
        if self.world:
            scene.set_world(**self.world)
        if self.camera:
            scene.set_camera(**self.camera)
        return scene
