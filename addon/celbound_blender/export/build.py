"""A :class:`SceneDescription` → a ``celbound.Scene`` (the only place that calls the core's scene API)."""

from __future__ import annotations

import celbound

from .description import MaterialData, SceneDescription


def _material_kwargs(mat: MaterialData) -> dict[str, object]:
    return {
        "base_color": mat.base_color,
        "shade_color": mat.shade_color,
        "bands": mat.bands,
        "thresholds": mat.thresholds,
        "texture": mat.texture,
        "outline": mat.outline,
        "outline_width": mat.outline_width,
        "outline_color": mat.outline_color,
    }


def build_scene(desc: SceneDescription) -> celbound.Scene:
    scene = celbound.Scene()
    mesh_ids = {}
    for key, m in desc.meshes.items():
        mesh_ids[key] = scene.add_mesh(
            m.positions, m.triangles, normals=m.normals, uvs=m.uvs, material_indices=m.material_indices
        )
    material_ids = [scene.add_material(**_material_kwargs(mat)) for mat in desc.materials]
    for inst in desc.instances:
        if inst.mesh in mesh_ids:
            scene.add_instance(
                mesh_ids[inst.mesh],
                transform=inst.transform,
                materials=[material_ids[i] for i in inst.materials],
            )
    for li in desc.lights:
        scene.add_light(li.type, transform=li.transform, energy=li.energy, color=li.color, **li.params)
    scene.set_world(color=desc.world.color, strength=desc.world.strength, transparent=desc.world.transparent)
    set_camera(scene, desc)
    return scene


def set_camera(scene: celbound.Scene, desc: SceneDescription) -> None:
    scene.set_camera_matrices(desc.camera.view, desc.camera.projection)
