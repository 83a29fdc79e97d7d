"""Area lights against Cycles 4.5: the core's exact polygon term (light_term_value) on a white diffuse plane,
at the point under the light's centre and 1 m off it, for each shape, within 1%.

The references are Cycles 4.5.3 (the bpy wheel, CPU, 4096 samples, direct light on a Diffuse BSDF), the mean
of a 3x3-pixel patch (0.05 m pixels) at each point, measured by

    CELBOUND_MEASURE_CYCLES=1 .venv/bin/python -m pytest tests/blender/test_area_lights.py -s

which renders Cycles again and prints the values (the test then compares against those fresh renders)."""

from __future__ import annotations

import os

import pytest

from .conftest import needs_bpy, run_bpy

pytestmark = needs_bpy

# shape: (light settings, height of the light, rotation about Z)
SHAPES = {
    "SQUARE": ("light.shape = 'SQUARE'; light.size = 1.0", 2.0, 0.0),
    "RECTANGLE": ("light.shape = 'RECTANGLE'; light.size = 1.5; light.size_y = 0.5", 1.0, 0.5),
    "DISK": ("light.shape = 'DISK'; light.size = 1.2", 1.0, 0.0),
    "ELLIPSE": ("light.shape = 'ELLIPSE'; light.size = 1.6; light.size_y = 0.6", 1.0, 0.5),
}

# L (irradiance / π) at (0, 0) and (1, 0) for 100 W; measured with the command above.
CYCLES_REFERENCE = {
    "SQUARE": (2.33502, 1.57531),  # core 2.33554, 1.57540 (the point approximation gave 2.533, 1.624)
    "RECTANGLE": (7.29125, 2.98672),  # core 7.29455, 2.98649
    "DISK": (7.41825, 2.71757),  # core 7.42328, 2.71705
    "ELLIPSE": (7.54182, 2.92268),  # core 7.54821, 2.92222
}

MEASURE = os.environ.get("CELBOUND_MEASURE_CYCLES") == "1"


@pytest.mark.parametrize("shape", sorted(SHAPES))
def test_area_light_matches_cycles(tmp_path, shape):
    settings, height, rot_z = SHAPES[shape]
    out = run_bpy(
        f"""
scene = new_scene(81, 81)
add_camera(scene, location=(0, 0, 10), target=(0, 0, 0), ortho_scale=81 * 0.05)
bpy.ops.mesh.primitive_plane_add(size=12.0)
bpy.context.object.data.materials.append(diffuse_material())
light = bpy.data.lights.new("L", "AREA")
ob = bpy.data.objects.new("L", light)
scene.collection.objects.link(ob)
light.energy = 100.0
{settings}
ob.location = (0.0, 0.0, {height}); ob.rotation_euler = (0.0, 0.0, {rot_z})
cb = scene.celbound
cb.quantizer = "TAU"; cb.tau = 2.0 ** -16; cb.shadows = False; cb.bounces = 0; cb.outline = False
cb.pruning = "OFF"
result, desc = core_render(scene)
L = result.passes["band"].astype(np.float64) * cb.tau
def patch(img, col):
    return float(img[39:42, col - 1:col + 2].mean())
out["core"] = [patch(L, 40), patch(L, 60)]
if {MEASURE!r}:
    scene.render.engine = "CYCLES"
    c = scene.cycles
    c.device = "CPU"; c.samples = 4096; c.use_denoising = False; c.use_adaptive_sampling = False
    c.max_bounces = 0; c.diffuse_bounces = 0; c.glossy_bounces = 0; c.transmission_bounces = 0
    c.transparent_max_bounces = 0; c.volume_bounces = 0; c.light_sampling_threshold = 0.0
    c.filter_width = 0.01; c.pixel_filter_type = "BOX"
    render_exr(scene, "cycles.exr")
    cy = read_image("cycles.exr")[..., 0].astype(np.float64)
    out["cycles"] = [patch(cy, 40), patch(cy, 60)]
""",
        tmp_path,
        timeout=900,
    )
    reference = out.get("cycles", CYCLES_REFERENCE[shape])
    print(shape, "core", out["core"], "cycles", reference)
    for core, cycles in zip(out["core"], reference):
        assert abs(core / cycles - 1.0) < 0.01, (shape, out["core"], reference)
