"""The shared public models (../shared/assets) as an artist brings them into Blender: through Blender's own
glTF and OBJ importers, with the materials, textures, skinning and animation those importers make. Each
render is compared with what Blender draws of the same scene (Workbench, flat light, texture colours)."""

from __future__ import annotations

import pytest

from .conftest import ROOT, needs_bpy, run_bpy

ASSETS = ROOT.parent / "shared" / "assets"

# Frames the imported meshes, adds a sun, and compares Celbound with Workbench at the scene's frame: the
# silhouettes' IoU, and the colours' chromaticity (r, g, b) / (r + g + b) on the pixels both cover and that
# Celbound lights. Toon bands under a white sun and a black world scale a texel's brightness, not its hue,
# so a texture that is lost (or read with the wrong UVs) shows as a chromaticity far from Workbench's.
COMPARE = """
from mathutils import Vector

def import_model(path):
    if path.endswith(".obj"):
        if hasattr(bpy.ops.wm, "obj_import"):
            bpy.ops.wm.obj_import(filepath=path)
        else:  # Blender 3.4's Python importer
            bpy.ops.import_scene.obj(filepath=path)
    else:
        bpy.ops.import_scene.gltf(filepath=path)
    scene = bpy.context.scene  # the importers may set another engine (3.4's glTF importer: EEVEE)
    scene.render.engine = "CELBOUND"
    return scene

def frame_meshes(scene):
    bpy.context.view_layer.update()
    points = [o.matrix_world @ Vector(c) for o in scene.objects if o.type == "MESH" for c in o.bound_box]
    lo = Vector([min(p[i] for p in points) for i in range(3)])
    hi = Vector([max(p[i] for p in points) for i in range(3)])
    centre, radius = (lo + hi) / 2, (hi - lo).length / 2
    eye = centre + Vector((0.6, -1.0, 0.45)).normalized() * radius * 3.0
    camera = add_camera(scene, location=tuple(eye), target=tuple(centre))
    camera.data.clip_start, camera.data.clip_end = radius * 0.01, radius * 100
    bpy.ops.object.light_add(type="SUN")
    bpy.context.object.rotation_euler = (0.7, 0.2, 0.5)

def workbench(scene):
    engine = scene.render.engine
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.display.shading.light = "FLAT"
    scene.display.shading.color_type = "TEXTURE"
    scene.render.film_transparent = True
    render_exr(scene, "wb.exr")
    scene.render.engine = engine
    scene.render.film_transparent = False
    return read_image("wb.exr")

def compare(scene):  # (the figures, Celbound's object mask)
    result, desc = core_render(scene)
    reference = workbench(scene)
    covered, drawn = result.passes["object"] >= 0, reference[..., 3] > 0.5
    both = covered & drawn
    lit = both & (result.image[..., :3].sum(-1) > 0.05)
    def chroma(image):
        rgb = image[..., :3][lit]
        return rgb / np.maximum(rgb.sum(-1, keepdims=True), 1e-6)
    return {
        "iou": float((covered & drawn).sum() / max(1, (covered | drawn).sum())),
        "pixels": int(covered.sum()),
        "lit": int(lit.sum()),
        "chroma": float(np.abs(chroma(result.image) - chroma(reference)).mean()),
        "reference_chroma": chroma(reference).mean(0),
        "warnings": list(desc.warnings),
    }, covered
"""


def _imported(name: str) -> str:
    """The script that imports the model ``name`` into a 320 × 240 scene and frames it (COMPARE's functions
    defined); skips the test where ../shared/assets does not hold it."""
    path = ASSETS / name
    if not path.exists():
        pytest.skip(f"{path} is not there (../shared/assets)")
    return COMPARE + (f"new_scene(320, 240)\nscene = import_model({str(path)!r})\nframe_meshes(scene)\n")


# (file, the least silhouette IoU, the most chromaticity difference). The IoU bounds are under 1 by what
# pixel-centre coverage and Workbench's anti-aliased silhouette part by along the outline (a few percent
# of a small figure's pixels); the chromaticity bound is what texture filtering leaves (Workbench samples
# mipmaps on the GPU, Celbound the texels at the hit): CesiumMan's detailed texture on a small figure.
MODELS = [
    ("Duck.glb", 0.98, 0.01),
    ("CesiumMan.glb", 0.95, 0.04),
    ("Suzanne.glb", 0.98, 0.01),
    ("cryptovoxels.vrm", 0.93, 0.01),
    ("spot_triangulated.obj", 0.98, 0.01),
    ("CornellBox-Original.obj", 0.98, 0.01),
]


@needs_bpy
@pytest.mark.parametrize("name, least_iou, most_chroma", MODELS, ids=[m[0] for m in MODELS])
def test_imported_models_render_as_blender_draws_them(tmp_path, name, least_iou, most_chroma):
    """Each model, imported by Blender, renders without an error, covers what Workbench draws, and shows
    its texture or material colours (the Duck is yellow, the Cornell box's walls red and green)."""
    out = run_bpy(_imported(name) + "out.update(compare(scene)[0])\n", tmp_path)
    assert out["pixels"] > 1500, out
    assert out["iou"] >= least_iou, out
    assert out["lit"] > 0.5 * out["pixels"], out
    assert out["chroma"] <= most_chroma, out
    if name == "Duck.glb":  # its texture: yellow (red and green, no blue), not a grey default
        r, g, b = out["reference_chroma"]
        assert r > 0.5 and b < 0.05, out


@needs_bpy
def test_an_imported_skinned_animation_follows_its_frames(tmp_path):
    """CesiumMan walks (glTF skinning: an armature deforms the mesh). Two frames of the walk give two
    silhouettes, each what Workbench draws at that frame: the armature's pose reaches the render."""
    out = run_bpy(
        _imported("CesiumMan.glb")
        + """
masks = []
for frame in (1, 12):
    scene.frame_set(frame)
    out[f"frame {frame}"], covered = compare(scene)
    masks.append(covered)
out["moved"] = int((masks[0] != masks[1]).sum())
""",
        tmp_path,
    )
    for frame in (1, 12):
        assert out[f"frame {frame}"]["iou"] >= 0.95, out
    assert out["moved"] > 100, out  # the legs moved between the frames
