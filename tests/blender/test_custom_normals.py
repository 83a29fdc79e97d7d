"""Custom split normals that lie in or behind a face's plane (bpy wheel, Blender 4.5): a cube whose normals
all point up (``normals_split_custom_set``, the "shade it like the ground" trick for foliage and grass
cards). The sun lights its top and its front alike through those normals (N·L the same), as Cycles shades
them; Blender's stored normals carry some 5e-5 of noise, so on the sides they fall a hair behind the face,
where the core used to turn them over to the face's side: the front came out in the dark band, its Normal
pass pointing down."""

from __future__ import annotations

import numpy as np

from .conftest import needs_bpy, run_bpy


@needs_bpy
def test_custom_normals_in_a_face_plane_shade_as_given(tmp_path):
    out = run_bpy(
        """
scene = new_scene(100, 75)
set_world_color(scene, (0.05, 0.05, 0.05))
add_camera(scene, location=(0.0, -5.0, 3.0), target=(0.0, 0.0, 0.0))
light = bpy.data.lights.new("Sun", "SUN"); light.energy = 3.0
sun = bpy.data.objects.new("Sun", light); scene.collection.objects.link(sun); sun.rotation_euler = (0.6, 0.2, 0.5)
bpy.ops.mesh.primitive_cube_add(size=1.5); cube = bpy.context.object
cube.data.materials.append(principled_material("Grey", (0.7, 0.7, 0.6)))
cube.data.normals_split_custom_set([(0, 0, 1)] * len(cube.data.loops))
res, desc = core_render(scene)
out["top"] = res.image[20, 50, :3].tolist()
out["front"] = res.image[55, 50, :3].tolist()
out["normal_front"] = res.passes["normal"][55, 50].tolist()
out["band"] = [int(res.passes["band"][20, 50]), int(res.passes["band"][55, 50])]
""",
        tmp_path,
    )
    assert out["band"][0] == out["band"][1], out
    assert np.allclose(out["top"], out["front"], atol=0.02), out
    assert out["normal_front"][2] > 0.99, out["normal_front"]
