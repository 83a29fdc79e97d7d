"""Light units: Celbound's unquantized lighting (quantizer "tau" with a tiny tau: L = band·tau; shadows,
bounces and outlines off; a white Lambertian plane) against Cycles' render of the same scene (direct light,
Diffuse BSDF, no denoising) in the bpy wheel, one light type at a time, within 2%."""

from __future__ import annotations

import pytest

from .conftest import needs_bpy, run_bpy

pytestmark = needs_bpy

LIGHTS = {
    "SUN": "light.energy = 2.0; light.angle = 0.0; ob.rotation_euler = (0.5, 0.2, 0.0)",
    "POINT": "light.energy = 400.0; light.shadow_soft_size = 0.0; ob.location = (0.5, 0.3, 2.0)",
    "SPOT": (
        "light.energy = 600.0; light.shadow_soft_size = 0.0; light.spot_size = 1.2; light.spot_blend = 0.3;"
        " ob.location = (0.2, -0.3, 3.0); ob.rotation_euler = (0.15, 0.0, 0.0)"
    ),
    "AREA": (
        "light.energy = 200.0; light.size = 0.2; light.shape = 'SQUARE'; ob.location = (-0.3, 0.2, 2.5);"
        " ob.rotation_euler = (0.3, 0.0, 0.0)"
    ),
}


# Measured (Blender 4.5.3 Cycles / Celbound core) before the core's area units were fixed: sun 1.000,
# point 1.000, spot 1.000, area 1.273 = 4/pi (the core then used P·cos/(4·d²); Cycles gives P·cos/(pi·d²)).


@pytest.mark.parametrize("kind", sorted(LIGHTS))
def test_light_matches_cycles(tmp_path, kind):
    out = run_bpy(
        f"""
scene = new_scene(48, 48)
add_camera(scene, location=(0, 0, 10), target=(0, 0, 0), ortho_scale=6.0)
bpy.ops.mesh.primitive_plane_add(size=12.0)
bpy.context.object.data.materials.append(diffuse_material())
light = bpy.data.lights.new("L", {kind!r})
ob = bpy.data.objects.new("L", light)
scene.collection.objects.link(ob)
if hasattr(light, "use_soft_falloff"):
    light.use_soft_falloff = False
{LIGHTS[kind]}
cb = scene.celbound
cb.quantizer = "TAU"; cb.tau = 2.0 ** -14; cb.shadows = False; cb.bounces = 0; cb.outline = False
cb.pruning = "OFF"
result, desc = core_render(scene)
celbound_L = result.passes["band"].astype(np.float64) * cb.tau
scene.render.engine = "CYCLES"
c = scene.cycles
c.device = "CPU"; c.samples = 64 if {kind!r} == "AREA" else 8; c.use_denoising = False
c.max_bounces = 1; c.diffuse_bounces = 1; c.glossy_bounces = 0; c.transmission_bounces = 0
c.transparent_max_bounces = 0; c.volume_bounces = 0; c.light_sampling_threshold = 0.0
c.filter_width = 0.01; c.pixel_filter_type = "BOX"
render_exr(scene, "cycles.exr")
cycles_L = read_image("cycles.exr")[..., 0].astype(np.float64)
mask = celbound_L > 0.1 * celbound_L.max()
ratio = cycles_L[mask] / celbound_L[mask]
out["ratio_median"] = float(np.median(ratio))
out["ratio_mean"] = float(cycles_L[mask].mean() / celbound_L[mask].mean())
out["ratio_p05"] = float(np.percentile(ratio, 5)); out["ratio_p95"] = float(np.percentile(ratio, 95))
out["pixels"] = int(mask.sum())
out["peak"] = float(celbound_L.max())
""",
        tmp_path,
        timeout=600,
    )
    print(kind, out)
    assert out["pixels"] > 100
    assert abs(out["ratio_mean"] - 1.0) < 0.02, out
    assert abs(out["ratio_median"] - 1.0) < 0.02, out
