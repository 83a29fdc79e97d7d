"""Panels: Celbound's Render and Material properties, and Blender's own panels that apply to Celbound."""

from __future__ import annotations

from typing import Any

import bpy

from . import compat

ENGINE = "CELBOUND"

# Blender's panels (by class-name prefix) that stay visible for Celbound: light and camera data, output,
# format, frame range, colour management, material preview and context, world context and viewport display.
BUILTIN_PANEL_PREFIXES = (
    "DATA_PT_context_",
    "DATA_PT_light",
    "DATA_PT_spot",
    "DATA_PT_area",
    "DATA_PT_sunlight",
    "DATA_PT_camera",
    "DATA_PT_lens",
    "DATA_PT_camera_dof",
    "DATA_PT_custom_props",
    "RENDER_PT_format",
    "RENDER_PT_frame_range",
    "RENDER_PT_time_stretching",
    "RENDER_PT_output",
    "RENDER_PT_encoding",
    "RENDER_PT_stamp",
    "RENDER_PT_post_processing",
    "RENDER_PT_stereoscopy",
    "RENDER_PT_color_management",
    "RENDER_PT_dimensions",
    "RENDER_PT_views",
    "MATERIAL_PT_preview",
    "MATERIAL_PT_context_material",
    "MATERIAL_PT_viewport",
    "WORLD_PT_context_world",
    "WORLD_PT_viewport_display",
    "VIEWLAYER_PT_layer",
)


def builtin_panels() -> list[type]:
    panels = []
    for name in dir(bpy.types):
        if not name.startswith(BUILTIN_PANEL_PREFIXES) or "lightprobe" in name or "EEVEE" in name:
            continue
        panel = getattr(bpy.types, name, None)
        engines = getattr(panel, "COMPAT_ENGINES", None)
        if isinstance(engines, set) and any(e in engines for e in compat.BUILTIN_ENGINES):
            panels.append(panel)
    return panels


class CelboundPanel:
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    COMPAT_ENGINES = {ENGINE}

    @classmethod
    def poll(cls, context: Any) -> bool:
        return context.engine in cls.COMPAT_ENGINES


class RENDER_PT_celbound_shading(CelboundPanel, bpy.types.Panel):
    bl_label = "Toon Shading"
    bl_context = "render"

    def draw(self, context: Any) -> None:
        cb = context.scene.celbound
        layout = self.layout
        layout.use_property_split = True
        layout.prop(cb, "quantizer")
        if cb.quantizer == "UNIFORM":
            layout.prop(cb, "bands")
        row = layout.row(heading="Tau")
        row.prop(cb, "use_auto_tau", text="Auto")
        sub = row.row()
        sub.active = not cb.use_auto_tau
        sub.prop(cb, "tau", text="")


class RENDER_PT_celbound_light(CelboundPanel, bpy.types.Panel):
    bl_label = "Light Paths"
    bl_context = "render"

    def draw(self, context: Any) -> None:
        cb = context.scene.celbound
        layout = self.layout
        layout.use_property_split = True
        layout.prop(cb, "shadows")
        layout.prop(cb, "bounces")
        col = layout.column()
        col.active = cb.bounces > 0
        col.prop(cb, "bounce_samples")
        layout.prop(cb, "seed")


class RENDER_PT_celbound_outline(CelboundPanel, bpy.types.Panel):
    bl_label = "Outlines"
    bl_context = "render"

    def draw_header(self, context: Any) -> None:
        self.layout.prop(context.scene.celbound, "outline", text="")

    def draw(self, context: Any) -> None:
        cb = context.scene.celbound
        layout = self.layout
        layout.use_property_split = True
        layout.active = cb.outline
        layout.prop(cb, "outline_width")
        layout.prop(cb, "outline_width_relative")
        layout.prop(cb, "outline_color")
        col = layout.column(heading="Edges From")
        col.prop(cb, "outline_object")
        col.prop(cb, "outline_material")
        col.prop(cb, "outline_depth")
        sub = col.column()
        sub.active = cb.outline_depth
        sub.prop(cb, "outline_depth_threshold")
        col.prop(cb, "outline_normal")
        sub = col.column()
        sub.active = cb.outline_normal
        sub.prop(cb, "outline_angle")


class RENDER_PT_celbound_pruning(CelboundPanel, bpy.types.Panel):
    bl_label = "Spatial Pruning"
    bl_context = "render"

    def draw(self, context: Any) -> None:
        cb = context.scene.celbound
        layout = self.layout
        layout.use_property_split = True
        layout.prop(cb, "pruning")
        col = layout.column()
        col.active = cb.pruning != "OFF"
        if cb.pruning == "PAPER":
            col.prop(cb, "paper_verify")
        col.prop(cb, "hierarchy")
        if cb.hierarchy == "BVH":
            col.prop(cb, "bvh_cone_split")
        else:
            col.prop(cb, "octree_max_depth")
            col.prop(cb, "octree_min_primitives")
        col.prop(cb, "prune_order")


class RENDER_PT_celbound_performance(CelboundPanel, bpy.types.Panel):
    bl_label = "Performance"
    bl_context = "render"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context: Any) -> None:
        cb = context.scene.celbound
        layout = self.layout
        layout.use_property_split = True
        layout.prop(cb, "threads")
        layout.prop(cb, "tile_size")


class MATERIAL_PT_celbound(CelboundPanel, bpy.types.Panel):
    bl_label = "Celbound"
    bl_context = "material"

    @classmethod
    def poll(cls, context: Any) -> bool:
        return super().poll(context) and context.material is not None

    def draw(self, context: Any) -> None:
        cb = context.material.celbound
        layout = self.layout
        layout.use_property_split = True
        row = layout.row(heading="Lit Color")
        row.prop(cb, "use_custom_lit_color", text="")
        sub = row.row()
        sub.active = cb.use_custom_lit_color
        sub.prop(cb, "lit_color", text="")
        layout.prop(cb, "use_texture")
        row = layout.row(heading="Shade Color")
        row.prop(cb, "use_custom_shade_color", text="")
        sub = row.row()
        sub.active = cb.use_custom_shade_color
        sub.prop(cb, "shade_color", text="")
        layout.prop(cb, "band_mode")
        if cb.band_mode == "COUNT":
            layout.prop(cb, "bands")
        elif cb.band_mode == "THRESHOLDS":
            layout.prop(cb, "thresholds")
        col = layout.column(heading="Outline")
        col.prop(cb, "outline", text="")
        sub = col.column()
        sub.active = cb.outline
        sub.prop(cb, "outline_width")
        row = sub.row(heading="Color")
        row.prop(cb, "use_outline_color", text="")
        row.prop(cb, "outline_color", text="")


_CLASSES = (
    RENDER_PT_celbound_shading,
    RENDER_PT_celbound_light,
    RENDER_PT_celbound_outline,
    RENDER_PT_celbound_pruning,
    RENDER_PT_celbound_performance,
    MATERIAL_PT_celbound,
)
_added_to: list[type] = []


def register() -> None:
    for cls in _CLASSES:
        bpy.utils.register_class(cls)
    for panel in builtin_panels():
        if ENGINE not in panel.COMPAT_ENGINES:
            panel.COMPAT_ENGINES.add(ENGINE)
            _added_to.append(panel)


def unregister() -> None:
    for panel in _added_to:
        panel.COMPAT_ENGINES.discard(ENGINE)
    _added_to.clear()
    for cls in reversed(_CLASSES):
        bpy.utils.unregister_class(cls)
