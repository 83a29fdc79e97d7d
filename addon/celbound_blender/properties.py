"""Celbound's settings on Blender data: ``scene.celbound`` (the render) and ``material.celbound`` (toon look)."""

from __future__ import annotations

import math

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


class CelboundRenderSettings(bpy.types.PropertyGroup):
    bands: IntProperty(
        name="Bands", description="Number of shading bands (uniform quantizer)", default=3, min=1, max=256
    )
    quantizer: EnumProperty(
        name="Quantizer",
        items=[
            ("UNIFORM", "Uniform", "Bands of equal width in [0, 1]"),
            ("TAU", "Tau", "Bands of width tau (just-noticeable difference)"),
        ],
        default="UNIFORM",
    )
    tau: FloatProperty(
        name="Tau",
        description="Band width of the tau quantizer and of paper pruning",
        default=0.05,
        min=1e-6,
        soft_max=1.0,
        precision=4,
    )
    use_auto_tau: BoolProperty(
        name="Auto Tau", description="Tau = 0.04 x mean lighting (Weber's law)", default=False
    )
    pruning: EnumProperty(
        name="Pruning",
        items=[
            ("OFF", "Off", "Plain renderer"),
            ("EXACT", "Exact", "Branch-and-bound pruning, bit-identical to Off"),
            ("PAPER", "Paper", "The paper's approximate rule (shadows and bounces vanish where pruned)"),
        ],
        default="EXACT",
    )
    paper_verify: BoolProperty(
        name="Measure Differences",
        default=False,
        description="Also shade paper-pruned pixels exactly and count differences",
    )
    hierarchy: EnumProperty(
        name="Hierarchy", items=[("BVH", "BVH", ""), ("OCTREE", "Octree", "")], default="BVH"
    )
    prune_order: EnumProperty(
        name="Prune Order",
        items=[("DEPTH_FIRST", "Depth First", ""), ("BEST_FIRST", "Best First", "Narrowest interval first")],
        default="DEPTH_FIRST",
    )
    bvh_cone_split: BoolProperty(name="Cone-Aware Splits", default=False)
    octree_max_depth: IntProperty(name="Octree Depth", default=10, min=1, max=20)
    octree_min_primitives: IntProperty(name="Octree Leaf Size", default=8, min=1, max=1024)
    shadows: BoolProperty(name="Shadows", default=True)
    bounces: IntProperty(name="Bounces", description="Diffuse bounces (0 or 1)", default=1, min=0, max=1)
    bounce_samples: IntProperty(name="Bounce Samples", default=8, min=1, max=1024)
    seed: IntProperty(name="Seed", default=0, min=0)
    outline: BoolProperty(name="Outlines", default=True)
    outline_width: FloatProperty(
        name="Width",
        default=1.0,
        min=0.0,
        soft_max=20.0,
        precision=4,
        description="Pixels, or a fraction of the image height when relative",
    )
    outline_width_relative: BoolProperty(
        name="Relative Width", default=False, description="Width is a fraction of the image height"
    )
    outline_color: FloatVectorProperty(
        name="Color", subtype="COLOR", size=3, default=(0.0, 0.0, 0.0), min=0.0, soft_max=1.0
    )
    outline_depth: BoolProperty(name="Depth", default=True)
    outline_depth_threshold: FloatProperty(name="Depth Threshold", default=0.05, min=0.0, soft_max=1.0)
    outline_normal: BoolProperty(name="Normal", default=True)
    outline_angle: FloatProperty(
        name="Angle", subtype="ANGLE", default=math.radians(60.0), min=0.0, max=math.pi
    )
    outline_object: BoolProperty(name="Object", default=True)
    outline_material: BoolProperty(name="Material", default=True)
    threads: IntProperty(
        name="Threads", description="0: Blender's render threads setting", default=0, min=0, max=1024
    )
    tile_size: IntProperty(name="Tile Size", default=32, min=8, max=1024)


class CelboundMaterialSettings(bpy.types.PropertyGroup):
    use_custom_lit_color: BoolProperty(
        name="Custom Lit Color",
        default=False,
        description="Off: the lit colour is the Principled/Diffuse BSDF base colour (and its image texture)",
    )
    lit_color: FloatVectorProperty(
        name="Lit Color", subtype="COLOR", size=3, default=(0.8, 0.8, 0.8), min=0.0, soft_max=1.0
    )
    use_texture: BoolProperty(
        name="Use Texture",
        default=True,
        description="Multiply by the image texture linked to the base colour",
    )
    use_custom_shade_color: BoolProperty(
        name="Custom Shade Color", default=False, description="Off: a darker tint of the lit colour"
    )
    shade_color: FloatVectorProperty(
        name="Shade Color", subtype="COLOR", size=3, default=(0.2, 0.2, 0.25), min=0.0, soft_max=1.0
    )
    band_mode: EnumProperty(
        name="Bands",
        items=[
            ("SCENE", "Scene", "The scene's band settings"),
            ("COUNT", "Count", "This many uniform bands"),
            ("THRESHOLDS", "Thresholds", "Explicit lighting thresholds"),
        ],
        default="SCENE",
    )
    bands: IntProperty(name="Band Count", default=3, min=1, max=256)
    thresholds: StringProperty(
        name="Thresholds", default="0.3, 0.7", description="Ascending lighting values, comma separated"
    )
    outline: BoolProperty(name="Outline", default=True)
    outline_width: FloatProperty(
        name="Outline Width",
        default=0.0,
        min=0.0,
        soft_max=20.0,
        precision=4,
        description="In the scene's unit (pixels or a fraction of the height); 0: the scene's width",
    )
    use_outline_color: BoolProperty(name="Custom Outline Color", default=False)
    outline_color: FloatVectorProperty(
        name="Outline Color", subtype="COLOR", size=3, default=(0.0, 0.0, 0.0), min=0.0, soft_max=1.0
    )


_CLASSES = (CelboundRenderSettings, CelboundMaterialSettings)


def register() -> None:
    for cls in _CLASSES:
        bpy.utils.register_class(cls)
    bpy.types.Scene.celbound = PointerProperty(type=CelboundRenderSettings)
    bpy.types.Material.celbound = PointerProperty(type=CelboundMaterialSettings)


def unregister() -> None:
    del bpy.types.Material.celbound
    del bpy.types.Scene.celbound
    for cls in reversed(_CLASSES):
        bpy.utils.unregister_class(cls)
