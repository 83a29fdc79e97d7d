"""Celbound's settings on Blender data: ``scene.celbound`` (the render), ``material.celbound`` (toon look),
``object.celbound`` (an object's lines) and ``view_layer.celbound`` (Celbound's optional passes).

Whether an object casts shadows and a light casts them are Blender's own ``Object.visible_shadow`` and
``Light.use_shadow``; they have no Celbound property."""

from __future__ import annotations

import math
from typing import Any, Callable

import bpy
from bpy.props import (
    BoolProperty,
    EnumProperty,
    FloatProperty,
    FloatVectorProperty,
    IntProperty,
    PointerProperty,
)
from bpy.props import StringProperty

# The tooltips of the material's look controls say that pruning keeps them exact.
_SAME_PRUNED = "With pruning, the image stays identical to unpruned"


def _color(name: str, default: tuple[float, float, float] = (0.0, 0.0, 0.0), description: str = "") -> Any:
    """A colour setting: RGB, each at least 0 (1 at the slider's end)."""
    return FloatVectorProperty(
        name=name, subtype="COLOR", size=3, default=default, min=0.0, soft_max=1.0, description=description
    )


def _update_render_passes(self: Any, _context: Any) -> None:
    """For settings the set of passes depends on: Blender asks the engine for them again (Render Layers nodes
    in the compositor then show the new set)."""
    for view_layer in getattr(self.id_data, "view_layers", ()):
        view_layer.update_render_passes()


class CelboundRenderSettings(bpy.types.PropertyGroup):
    bands: IntProperty(
        name="Bands",
        description="Number of shading bands of the Uniform quantizer: lighting in [0, 1] is cut into "
        "this many equal steps (count). Pruning stays on",
        default=3,
        min=1,
        max=256,
    )
    quantizer: EnumProperty(
        name="Quantizer",
        items=[
            ("UNIFORM", "Uniform", "Bands of equal width in [0, 1]"),
            ("TAU", "Tau", "Bands of width tau (just-noticeable difference)"),
        ],
        default="UNIFORM",
        description="How lighting values become bands: Uniform (Bands equal steps) or Tau (steps of width "
        "Tau). Pruning stays on",
    )
    tau: FloatProperty(
        name="Tau",
        description="Band width of the Tau quantizer and the tolerance of Paper pruning (lighting units, "
        "1 = a fully lit white surface). Pruning stays on",
        default=0.05,
        min=1e-6,
        soft_max=1.0,
        precision=4,
    )
    use_auto_tau: BoolProperty(
        name="Auto Tau",
        description="Set Tau to 0.04 x the scene's mean lighting (Weber's law) instead of the Tau value "
        "(no unit). Pruning stays on",
        default=False,
    )
    pruning: EnumProperty(
        name="Pruning",
        items=[
            ("OFF", "Off", "Plain renderer"),
            ("EXACT", "Exact", "Branch-and-bound pruning, bit-identical to Off"),
            ("PAPER", "Paper", "The paper's approximate rule (shadows and bounces vanish where pruned)"),
        ],
        default="EXACT",
        description="Branch-and-bound spatial pruning. Suspended (the frame is shaded in full, as Off) while "
        "Per-Light Bands or the view layer's Lighting pass is on",
        update=_update_render_passes,
    )
    paper_verify: BoolProperty(
        name="Measure Differences",
        default=False,
        description="With Paper pruning, also shade the pruned pixels exactly and count the pixels that "
        "differ (a statistic; slower). Pruning stays on",
    )
    hierarchy: EnumProperty(
        name="Hierarchy",
        items=[("BVH", "BVH", ""), ("OCTREE", "Octree", "")],
        default="BVH",
        description="The spatial hierarchy that pruning walks and rays traverse: a BVH or an octree (no "
        "unit). Pruning stays on",
    )
    prune_order: EnumProperty(
        name="Prune Order",
        items=[("DEPTH_FIRST", "Depth First", ""), ("BEST_FIRST", "Best First", "Narrowest interval first")],
        default="DEPTH_FIRST",
        description="The order pruning visits hierarchy nodes: depth first, or best first (narrowest "
        "lighting interval first). Same image either way. Pruning stays on",
    )
    bvh_cone_split: BoolProperty(
        name="Cone-Aware Splits",
        default=False,
        description="Build the BVH with splits that also keep the normal cones of its nodes narrow, so "
        "that pruning proves more nodes (slower build; on/off). Pruning stays on",
    )
    octree_max_depth: IntProperty(
        name="Octree Depth",
        default=10,
        min=1,
        max=20,
        description="The deepest level the octree hierarchy subdivides to (levels). Pruning stays on",
    )
    octree_min_primitives: IntProperty(
        name="Octree Leaf Size",
        default=8,
        min=1,
        max=1024,
        description="An octree node with at most this many triangles is not subdivided (triangles). "
        "Pruning stays on",
    )
    shadows: BoolProperty(
        name="Shadows",
        default=True,
        description="Trace shadow rays to the lights (off: every light reaches every surface; on/off). "
        "Pruning stays on",
    )
    bounces: IntProperty(
        name="Bounces",
        description="Diffuse bounces of indirect light: 0 (direct light and ambient only) or 1 (count). "
        "Pruning stays on",
        default=1,
        min=0,
        max=1,
    )
    indirect: EnumProperty(
        name="Indirect",
        description="How the one-bounce indirect light is estimated. Neither suspends pruning",
        items=[
            (
                "CACHE",
                "Irradiance Cache",
                "Probe grids over the scene (and in Irradiance Volumes), baked once and kept while geometry, "
                "materials and lights stay; smooth, noise-free band edges and no bounce rays per pixel",
            ),
            (
                "PATH",
                "Path (per pixel)",
                "Monte Carlo with Bounce Samples rays per pixel: the reference; noisy band edges at low samples",
            ),
        ],
        default="CACHE",
    )
    indirect_resolution: IntProperty(
        name="Cache Resolution",
        description="Irradiance cache probes along the longest side of the scene (and of the automatic "
        "detail grid around small figures), at most 16384 a grid; Irradiance Volumes use their own "
        "resolution (probes). Pruning "
        "stays on",
        default=64,
        min=2,
        max=128,
    )
    indirect_rays: IntProperty(
        name="Cache Rays",
        description="Rays traced from each irradiance-cache probe (more: less noise in the baked light, "
        "longer bake) (rays per probe). Pruning stays on",
        default=64,
        min=16,
        max=4096,
    )
    bounce_samples: IntProperty(
        name="Bounce Samples",
        description="Path estimator: bounce rays per pixel (more: less noise near band edges, slower) "
        "(rays per pixel). Pruning stays on",
        default=8,
        min=1,
        max=1024,
    )
    per_light_bands: BoolProperty(
        name="Per-Light Bands",
        default=False,
        description="Band each light on its own (with the ambient and bounce light) and add the bands up, so "
        "that bands stack where lights overlap. Suspends spatial pruning: every pixel is shaded in full",
        update=_update_render_passes,
    )
    seed: IntProperty(
        name="Seed",
        default=0,
        min=0,
        description="Path estimator: seed of the bounce rays' random numbers, another seed gives another "
        "noise pattern (the irradiance cache's probes are the same at every seed) (integer, no unit). "
        "Pruning stays on",
    )
    antialias: IntProperty(
        name="Edge Samples",
        default=0,
        min=0,
        max=64,
        description="Extra samples for each pixel that a band, object, material, hull or highlight edge "
        "crosses (0: none), and soft line edges; other pixels keep one sample (samples per edge pixel). "
        + _SAME_PRUNED,
    )
    hull: BoolProperty(
        name="Inverted Hulls",
        default=True,
        description="Draw the inverted hulls of the materials that have one (Material > Celbound; "
        "on/off). Pruning stays on",
    )
    outline: BoolProperty(
        name="Outlines",
        default=True,
        description="Draw edge lines (silhouette, depth, crease, object and material edges; on/off). "
        "Pruning stays on",
    )
    outline_width: FloatProperty(
        name="Width",
        default=1.0,
        min=0.0,
        soft_max=20.0,
        precision=4,
        description="Line width in the Width Unit: pixels, pixels at the reference height, or a fraction "
        "of the image height (Width Unit). Without Edge Samples lines are 1, 3, 5, ... pixels wide (the "
        "odd width up to this one); with them any width shows. Pruning stays on",
    )
    outline_width_unit: EnumProperty(
        name="Width Unit",
        items=[
            ("PIXELS", "Pixels", "Widths are pixels of the rendered image, whatever its size"),
            (
                "REFERENCE",
                "Pixels at Reference Height",
                "Widths are pixels at the Reference Height and scale with the image height, so that a "
                "1080p and a 4K render look alike",
            ),
            (
                "FRACTION",
                "Fraction of Height",
                "Widths are fractions of the image height (0.002: 2 px at 1000 px)",
            ),
        ],
        default="PIXELS",
        description="The unit of every line width: this one, the materials' and the objects'. Pruning "
        "stays on",
    )
    outline_reference_height: IntProperty(
        name="Reference Height",
        default=1080,
        min=1,
        max=65536,
        subtype="PIXEL",
        description="The image height at which widths are pixels (Width Unit: Pixels at Reference Height) "
        "(pixels). Pruning stays on",
    )
    outline_color: _color(
        "Color",
        description="The colour of the lines (linear RGB, 0-1), unless a material or object sets its own. "
        "Pruning stays on",
    )
    outline_silhouette: BoolProperty(
        name="Silhouette",
        default=True,
        description="A line where a surface meets the background (on/off). Pruning stays on",
    )
    outline_depth: BoolProperty(
        name="Depth",
        default=True,
        description="A line where the relative depth between neighbouring pixels jumps by more than Depth "
        "Threshold, not where a surface only slopes away, as a floor towards the horizon (on/off). "
        "Pruning stays on",
    )
    outline_depth_threshold: FloatProperty(
        name="Depth Threshold",
        default=0.05,
        min=0.0,
        soft_max=1.0,
        description="The relative depth jump (fraction of the nearer depth, e.g. 0.05 = 5%) above which a "
        "depth line is drawn. Pruning stays on",
    )
    outline_normal: BoolProperty(
        name="Crease",
        default=True,
        description="A line where the surface normal turns by more than Angle between neighbouring pixels "
        "(on/off). Pruning stays on",
    )
    outline_angle: FloatProperty(
        name="Angle",
        subtype="ANGLE",
        default=math.radians(60.0),
        min=0.0,
        max=math.pi,
        description="The normal turn above which a crease line is drawn (angle, degrees in the UI). "
        "Pruning stays on",
    )
    outline_object: BoolProperty(
        name="Object",
        default=True,
        description="A line where the object changes between neighbouring pixels (on/off). Pruning stays on",
    )
    outline_material: BoolProperty(
        name="Material",
        default=True,
        description="A line where the material changes between neighbouring pixels (on/off). Pruning "
        "stays on",
    )
    use_outline_falloff: BoolProperty(
        name="Depth Falloff",
        default=False,
        description="Lines get thinner with their distance from the camera (view depth) (on/off). Pruning "
        "stays on",
    )
    outline_falloff_start: FloatProperty(
        name="Start",
        default=10.0,
        min=0.0,
        soft_max=1000.0,
        subtype="DISTANCE",
        description="View depth up to which lines have their full width (scene units). Pruning stays on",
    )
    outline_falloff_end: FloatProperty(
        name="End",
        default=50.0,
        min=0.0,
        soft_max=1000.0,
        subtype="DISTANCE",
        description="View depth from which lines have the minimum width (linear between Start and End; no "
        "falloff while End is not beyond Start) (scene units). Pruning stays on",
    )
    outline_falloff_min: FloatProperty(
        name="Minimum",
        default=0.25,
        min=0.0,
        max=1.0,
        subtype="FACTOR",
        description="The fraction of its width a line keeps from the End depth on (fraction 0-1). Pruning "
        "stays on",
    )
    threads: IntProperty(
        name="Threads",
        description="Render threads (count); 0: Blender's Render > Threads setting (automatic: all "
        "cores). Pruning stays on",
        default=0,
        min=0,
        max=1024,
    )
    tile_size: IntProperty(
        name="Tile Size",
        default=32,
        min=8,
        max=1024,
        description="Side of the square image tiles the render is split into and scheduled by (pixels). "
        "Pruning stays on",
    )


class CelboundMaterialSettings(bpy.types.PropertyGroup):
    use_custom_lit_color: BoolProperty(
        name="Custom Lit Color",
        default=False,
        description="Use Lit Color instead of the Principled/Diffuse BSDF base colour (and its image "
        "texture; on/off). Pruning stays on",
    )
    lit_color: _color(
        "Lit Color",
        (0.8, 0.8, 0.8),
        description="The colour of this material's brightest band (linear RGB, 0-1), when Custom Lit "
        "Color is on. Pruning stays on",
    )
    use_texture: BoolProperty(
        name="Use Texture",
        default=True,
        description="Multiply the lit colour by the image texture linked to the base colour (on/off; off, "
        "colour nodes after the image see white). Pruning stays on",
    )
    use_custom_shade_color: BoolProperty(
        name="Custom Shade Color",
        default=False,
        description="Use Shade Color for the darkest band; off: a darker tint of the lit colour (on/off). "
        "Pruning stays on",
    )
    shade_color: _color(
        "Shade Color",
        (0.2, 0.2, 0.25),
        description="The colour of this material's darkest band (linear RGB, 0-1), when Custom Shade "
        "Color is on. Pruning stays on",
    )
    band_mode: EnumProperty(
        name="Bands",
        items=[
            ("SCENE", "Scene", "The scene's band settings"),
            ("COUNT", "Count", "This many uniform bands"),
            ("THRESHOLDS", "Thresholds", "Explicit lighting thresholds"),
        ],
        default="SCENE",
        description="Where this material's bands come from: the scene's settings, its own Band Count, or "
        "explicit Thresholds. Pruning stays on",
    )
    bands: IntProperty(
        name="Band Count",
        default=3,
        min=1,
        max=256,
        description="Number of uniform bands of this material when Bands is Count (count). Pruning stays on",
    )
    thresholds: StringProperty(
        name="Thresholds",
        default="0.3, 0.7",
        description="Ascending lighting values, comma separated, at which this material's bands change "
        "when Bands is Thresholds (lighting units). Pruning stays on",
    )
    outline: BoolProperty(
        name="Outline",
        default=True,
        description="This material draws edge lines (on/off). Pruning stays on",
    )
    outline_width: FloatProperty(
        name="Outline Width",
        default=0.0,
        min=0.0,
        soft_max=20.0,
        precision=4,
        description="This material's line width in the scene's Width Unit (pixels or a fraction of the "
        "image height); 0: the scene's width. Pruning stays on",
    )
    use_outline_color: BoolProperty(
        name="Custom Outline Color",
        default=False,
        description="Draw this material's lines in Outline Color instead of the scene's line colour "
        "(on/off). Pruning stays on",
    )
    outline_color: _color(
        "Outline Color",
        description="This material's line colour (linear RGB, 0-1), when Custom Outline Color is on. "
        "Pruning stays on",
    )
    softness: FloatProperty(
        name="Softness",
        default=0.0,
        min=0.0,
        soft_max=0.5,
        precision=3,
        step=1,
        description="Width, in lighting units, of a smooth ramp centred on each band edge (0: hard edges) "
        "(lighting units). " + _SAME_PRUNED,
    )
    use_specular: BoolProperty(
        name="Specular",
        default=False,
        description="A flat specular band where the half-vector between light and eye is near the normal. "
        + _SAME_PRUNED,
    )
    specular_size: FloatProperty(
        name="Size",
        subtype="ANGLE",
        default=math.radians(15.0),
        min=0.0,
        max=math.pi / 2.0,
        description="Angular radius of the specular band: where the normal is within this angle of the "
        "half-vector, a light lights the point unshadowed and its direct light reaches the threshold "
        "(angle, degrees in the UI). " + _SAME_PRUNED,
    )
    specular_threshold: FloatProperty(
        name="Threshold",
        default=0.0,
        min=0.0,
        soft_max=1.0,
        precision=3,
        description="The least direct light (lighting units) of the light that makes the specular band "
        "(lighting units). " + _SAME_PRUNED,
    )
    specular_color: _color(
        "Color",
        (1.0, 1.0, 1.0),
        description="The specular band's colour: it replaces the band colour (linear RGB, 0-1). "
        + _SAME_PRUNED,
    )
    use_rim: BoolProperty(
        name="Rim",
        default=False,
        description="A flat rim band along the silhouette, where the surface turns away from the eye. "
        + _SAME_PRUNED,
    )
    rim_width: FloatProperty(
        name="Width",
        default=0.3,
        min=0.0,
        max=1.0,
        subtype="FACTOR",
        description="The rim band covers the surface where n·v (normal towards eye) is at most this (n·v, "
        "0-1). " + _SAME_PRUNED,
    )
    rim_color: _color(
        "Color",
        (1.0, 1.0, 1.0),
        description="The rim band's colour: it replaces the band colour (a specular band wins over it) "
        "(linear RGB, 0-1). " + _SAME_PRUNED,
    )
    rim_facing_light: BoolProperty(
        name="Facing Light",
        default=False,
        description="The rim band only where some light faces the point. " + _SAME_PRUNED,
    )
    emission_color: _color(
        "Color",
        (1.0, 1.0, 1.0),
        description="Emission colour: colour times strength is added to the pixel; it does not light "
        "other surfaces (linear RGB, 0-1). " + _SAME_PRUNED,
    )
    emission_strength: FloatProperty(
        name="Strength",
        default=0.0,
        min=0.0,
        soft_max=10.0,
        precision=3,
        description="Emission strength (0: none) (multiplier of the colour). " + _SAME_PRUNED,
    )
    receives_shadows: BoolProperty(
        name="Receives Shadows",
        default=True,
        description="Off: no shadows fall on this material (no shadow rays from it). " + _SAME_PRUNED,
    )
    hull: BoolProperty(
        name="Inverted Hull",
        default=False,
        description="A shell around this material's faces, pushed out along smoothed normals and seen "
        "only from inside: a line around silhouettes that hard edges do not break. Seen by camera rays "
        "only (it casts no shadows and lights nothing). Works with the edge lines. " + _SAME_PRUNED,
    )
    hull_width_unit: EnumProperty(
        name="Width Unit",
        items=[
            ("WORLD", "World", "Hull width in scene units: thinner with distance, like real geometry"),
            ("PIXELS", "Pixels", "Hull width in pixels on screen (the render's line width unit)"),
        ],
        default="PIXELS",
        description="The unit of the hull width: scene units (thinner with distance, like real geometry) "
        "or pixels on screen. Pruning stays on",
    )
    hull_width: FloatProperty(
        name="Width",
        default=2.0,
        min=0.0,
        soft_max=20.0,
        precision=3,
        description="How far the shell stands out: pixels on screen, or scene units (pixels or scene "
        "units, see Width Unit). Pruning stays on",
    )
    hull_color: _color("Color", description="The hull's colour (linear RGB, 0-1). Pruning stays on")


class CelboundObjectSettings(bpy.types.PropertyGroup):
    outline: BoolProperty(
        name="Lines",
        default=True,
        description="Off: this object draws no lines (on/off). Pruning stays on",
    )
    outline_width: FloatProperty(
        name="Line Width",
        default=0.0,
        min=0.0,
        soft_max=20.0,
        precision=4,
        description="This object's line width in the scene's Width Unit; 0: the scene's width. A "
        "material's own width wins over it (Width Unit). Pruning stays on",
    )
    use_outline_color: BoolProperty(
        name="Custom Line Color",
        default=False,
        description="Draw this object's lines in its own colour; a material's own line colour wins over "
        "it (on/off). Pruning stays on",
    )
    outline_color: _color(
        "Line Color",
        description="This object's line colour (linear RGB, 0-1), when Custom Line Color is on; a "
        "material's own line colour wins over it. Pruning stays on",
    )


class CelboundViewLayerSettings(bpy.types.PropertyGroup):
    use_pass_lighting: BoolProperty(
        name="Lighting",
        default=False,
        description="The CelLighting pass: each pixel's lighting value before banding (0 on the background). "
        "Suspends spatial pruning: every pixel is shaded in full",
        update=_update_render_passes,
    )


def _tag_material(self: Any, _context: Any) -> None:
    self.id_data.update_tag()  # (a shading update: the viewport exports the material again)


def _tag_object(self: Any, _context: Any) -> None:
    self.id_data.update_tag(refresh={"OBJECT"})  # (its transform: no modifier runs again)


def _tagging(cls: type, tag: Callable[[Any, Any], None]) -> type:
    """Gives each setting of ``cls`` that has no update function one that tags its datablock: Blender tags
    no datablock when a script's property changes (from Python, at least), so the evaluated copies, and the
    viewport that exports them, kept the old value until something else changed the datablock."""
    for name, prop in cls.__annotations__.items():
        if isinstance(prop, str):  # (postponed: what register_class would evaluate, here)
            prop = eval(prop, globals())  # noqa: S307 - this module's own annotation
        if "update" not in prop.keywords and prop.function is not PointerProperty:
            prop = prop.function(**prop.keywords, update=tag)
        cls.__annotations__[name] = prop
    return cls


_tagging(CelboundMaterialSettings, _tag_material)
_tagging(CelboundObjectSettings, _tag_object)

_CLASSES = (
    CelboundRenderSettings,
    CelboundMaterialSettings,
    CelboundObjectSettings,
    CelboundViewLayerSettings,
)


def register() -> None:
    for cls in _CLASSES:
        bpy.utils.register_class(cls)
    bpy.types.Scene.celbound = PointerProperty(type=CelboundRenderSettings)
    bpy.types.Material.celbound = PointerProperty(type=CelboundMaterialSettings)
    bpy.types.Object.celbound = PointerProperty(type=CelboundObjectSettings)
    bpy.types.ViewLayer.celbound = PointerProperty(type=CelboundViewLayerSettings)


def unregister() -> None:
    del bpy.types.ViewLayer.celbound
    del bpy.types.Object.celbound
    del bpy.types.Material.celbound
    del bpy.types.Scene.celbound
    for cls in reversed(_CLASSES):
        bpy.utils.unregister_class(cls)
