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
        "softness": mat.softness,
        "specular_size": mat.specular_size,
        "specular_threshold": mat.specular_threshold,
        "specular_color": mat.specular_color,
        "rim_width": mat.rim_width,
        "rim_color": mat.rim_color,
        "rim_facing_light": mat.rim_facing_light,
        "emission_color": mat.emission_color,
        "emission_strength": mat.emission_strength,
        "receives_shadows": mat.receives_shadows,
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
                casts_shadows=inst.casts_shadows,
                outline=inst.outline,
                outline_width=inst.outline_width,
                outline_color=inst.outline_color,
            )
    for li in desc.lights:
        scene.add_light(
            li.type,
            transform=li.transform,
            energy=li.energy,
            color=li.color,
            cast_shadows=li.cast_shadows,
            **li.params,
        )
    scene.set_world(color=desc.world.color, strength=desc.world.strength, transparent=desc.world.transparent)
    set_camera(scene, desc)
    return scene


def set_camera(scene: celbound.Scene, desc: SceneDescription) -> None:
    scene.set_camera_matrices(desc.camera.view, desc.camera.projection)
