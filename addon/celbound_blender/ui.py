"""Panels: Celbound's Render, View Layer, Material, Object and Light properties, and Blender's own panels that
apply to Celbound."""

from __future__ import annotations

from typing import Any

import bpy

from . import compat, result
from .export.object import GEOMETRY_TYPES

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


def draw_line_options(layout: Any, cb: Any, heading: str, color_heading: str) -> None:
    """A material's or an object's lines: on or off, then their width and optional colour."""
    col = layout.column(heading=heading)
    col.prop(cb, "outline", text="")
    sub = col.column()
    sub.active = cb.outline
    sub.prop(cb, "outline_width")
    row = sub.row(heading=color_heading)
    row.prop(cb, "use_outline_color", text="")
    row.prop(cb, "outline_color", text="")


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
        # tau: the tau quantizer's and paper pruning's band width
        uses_tau = cb.quantizer != "UNIFORM" or cb.pruning == "PAPER"
        row = layout.row(heading="Tau")
        row.active = uses_tau
        row.prop(cb, "use_auto_tau", text="Auto")
        sub = row.row()
        sub.active = uses_tau and not cb.use_auto_tau
        sub.prop(cb, "tau", text="")
        layout.prop(cb, "per_light_bands")  # with either quantizer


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
        col.prop(cb, "indirect")
        cache = col.column()
        cache.active = cb.indirect == "CACHE"
        cache.prop(cb, "indirect_resolution")
        cache.prop(cb, "indirect_rays")
        path = col.column()
        path.active = cb.indirect == "PATH"
        path.prop(cb, "bounce_samples")
        path.prop(cb, "seed")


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
        layout.prop(cb, "outline_width_unit")
        sub = layout.column()
        sub.active = cb.outline_width_unit == "REFERENCE"
        sub.prop(cb, "outline_reference_height")
        layout.prop(cb, "outline_color")
        col = layout.column(heading="Edges From")
        col.prop(cb, "outline_silhouette")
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


class RENDER_PT_celbound_outline_falloff(CelboundPanel, bpy.types.Panel):
    bl_label = "Depth Falloff"
    bl_context = "render"
    bl_parent_id = "RENDER_PT_celbound_outline"
    bl_options = {"DEFAULT_CLOSED"}

    def draw_header(self, context: Any) -> None:
        self.layout.prop(context.scene.celbound, "use_outline_falloff", text="")

    def draw(self, context: Any) -> None:
        cb = context.scene.celbound
        layout = self.layout
        layout.use_property_split = True
        layout.active = cb.outline and cb.use_outline_falloff
        col = layout.column(align=True)
        col.prop(cb, "outline_falloff_start")
        col.prop(cb, "outline_falloff_end")
        layout.prop(cb, "outline_falloff_min")


class RENDER_PT_celbound_hull(CelboundPanel, bpy.types.Panel):
    bl_label = "Inverted Hulls"
    bl_context = "render"
    bl_parent_id = "RENDER_PT_celbound_outline"

    def draw_header(self, context: Any) -> None:
        self.layout.prop(context.scene.celbound, "hull", text="")

    def draw(self, context: Any) -> None:
        col = self.layout.column(align=True)
        col.label(text="Width and colour:")
        col.label(text="Material > Celbound > Inverted Hull")


class RENDER_PT_celbound_threads(CelboundPanel, bpy.types.Panel):
    """Blender's render threads (what the Threads setting's 0 follows), as Cycles' Performance > Threads."""

    bl_label = "Threads"
    bl_context = "render"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context: Any) -> None:
        rd = context.scene.render
        layout = self.layout
        layout.use_property_split = True
        layout.prop(rd, "threads_mode")
        sub = layout.column()
        sub.enabled = rd.threads_mode == "FIXED"
        sub.prop(rd, "threads")
        layout.prop(context.scene.celbound, "threads", text="Celbound Threads")


class RENDER_PT_celbound_antialias(CelboundPanel, bpy.types.Panel):
    bl_label = "Anti-Aliasing"
    bl_context = "render"

    def draw(self, context: Any) -> None:
        layout = self.layout
        layout.use_property_split = True
        layout.prop(context.scene.celbound, "antialias")


class RENDER_PT_celbound_pruning(CelboundPanel, bpy.types.Panel):
    bl_label = "Spatial Pruning"
    bl_context = "render"

    def draw(self, context: Any) -> None:
        cb = context.scene.celbound
        layout = self.layout
        layout.use_property_split = True
        layout.prop(cb, "pruning")
        suspended_by = result.pruning_suspended_reason(
            context.scene, result.lighting_pass_enabled(context.view_layer)
        )
        if suspended_by:
            layout.label(text="Suspended by " + suspended_by, icon="INFO")
        col = layout.column()
        col.active = cb.pruning != "OFF" and not suspended_by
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


class VIEWLAYER_PT_celbound_passes(CelboundPanel, bpy.types.Panel):
    bl_label = "Celbound Passes"
    bl_context = "view_layer"

    def draw(self, context: Any) -> None:
        layout = self.layout
        layout.use_property_split = True
        col = layout.column(heading="Include")
        col.prop(context.view_layer.celbound, "use_pass_lighting", text="Lighting")


class CelboundMaterialPanel(CelboundPanel):
    bl_context = "material"

    @classmethod
    def poll(cls, context: Any) -> bool:
        return super().poll(context) and context.material is not None


class MATERIAL_PT_celbound(CelboundMaterialPanel, bpy.types.Panel):
    bl_label = "Celbound"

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
        layout.prop(cb, "softness")
        layout.prop(cb, "receives_shadows")
        draw_line_options(layout, cb, "Outline", "Color")


class CelboundMaterialSubPanel(CelboundMaterialPanel):
    """A sub-panel of Material > Celbound: its `toggle` (if any) in the header turns the `props` below on."""

    bl_parent_id = "MATERIAL_PT_celbound"
    toggle = ""
    props = ()  # names of material.celbound settings, drawn in order

    def draw_header(self, context: Any) -> None:
        if self.toggle:
            self.layout.prop(context.material.celbound, self.toggle, text="")

    def draw(self, context: Any) -> None:
        cb = context.material.celbound
        layout = self.layout
        layout.use_property_split = True
        if self.toggle:
            layout.active = getattr(cb, self.toggle)
        for name in self.props:
            layout.prop(cb, name)


class MATERIAL_PT_celbound_specular(CelboundMaterialSubPanel, bpy.types.Panel):
    bl_label = "Specular"
    toggle = "use_specular"
    props = ("specular_size", "specular_threshold", "specular_color")


class MATERIAL_PT_celbound_rim(CelboundMaterialSubPanel, bpy.types.Panel):
    bl_label = "Rim"
    toggle = "use_rim"
    props = ("rim_width", "rim_color", "rim_facing_light")


class MATERIAL_PT_celbound_hull(CelboundMaterialSubPanel, bpy.types.Panel):
    bl_label = "Inverted Hull"
    toggle = "hull"
    props = ("hull_width_unit", "hull_width", "hull_color")


class MATERIAL_PT_celbound_emission(CelboundMaterialSubPanel, bpy.types.Panel):
    bl_label = "Emission"
    props = ("emission_color", "emission_strength")


class OBJECT_PT_celbound(CelboundPanel, bpy.types.Panel):
    bl_label = "Celbound"
    bl_context = "object"

    @classmethod
    def poll(cls, context: Any) -> bool:
        ob = context.object
        return super().poll(context) and ob is not None and ob.type in GEOMETRY_TYPES

    def draw(self, context: Any) -> None:
        ob = context.object
        cb = ob.celbound
        layout = self.layout
        layout.use_property_split = True
        col = layout.column(heading="Visible To")
        col.prop(ob, "visible_camera", text="Camera")
        col.prop(ob, "visible_shadow", text="Casts Shadows")
        draw_line_options(layout, cb, "Lines", "Line Color")


class DATA_PT_celbound_light(CelboundPanel, bpy.types.Panel):
    """What Celbound reads from a light (Blender's own Light panel shows only the type to other engines)."""

    bl_label = "Celbound"
    bl_context = "data"

    @classmethod
    def poll(cls, context: Any) -> bool:
        return super().poll(context) and getattr(context, "light", None) is not None

    def draw(self, context: Any) -> None:
        light = context.light
        layout = self.layout
        layout.use_property_split = True
        col = layout.column()
        col.prop(light, "color")
        col.prop(light, "energy")
        if compat.LIGHT_HAS_EXPOSURE:
            col.prop(light, "exposure")
        col = layout.column()
        if light.type in {"POINT", "SPOT"}:
            col.prop(light, "shadow_soft_size", text="Radius")
        elif light.type == "SUN":
            col.prop(light, "angle")
        elif light.type == "AREA" and not compat.BLENDER_SHOWS_AREA_SHAPE:
            col.prop(light, "shape")
            sub = col.column(align=True)
            if light.shape in {"SQUARE", "DISK"}:
                sub.prop(light, "size")
            else:
                sub.prop(light, "size", text="Size X")
                sub.prop(light, "size_y", text="Y")
        layout.prop(light, "use_shadow", text="Cast Shadow")


_CLASSES = (
    RENDER_PT_celbound_shading,
    RENDER_PT_celbound_light,
    RENDER_PT_celbound_outline,
    RENDER_PT_celbound_outline_falloff,
    RENDER_PT_celbound_hull,
    RENDER_PT_celbound_antialias,
    RENDER_PT_celbound_pruning,
    RENDER_PT_celbound_threads,
    RENDER_PT_celbound_performance,
    VIEWLAYER_PT_celbound_passes,
    MATERIAL_PT_celbound,
    MATERIAL_PT_celbound_specular,
    MATERIAL_PT_celbound_rim,
    MATERIAL_PT_celbound_hull,
    MATERIAL_PT_celbound_emission,
    OBJECT_PT_celbound,
    DATA_PT_celbound_light,
)
_added_to: list[type] = []


def register() -> None:
    for cls in _CLASSES:
        bpy.utils.register_class(cls)
    for panel in builtin_panels() + compat.extra_panels():
        if ENGINE not in panel.COMPAT_ENGINES:
            panel.COMPAT_ENGINES.add(ENGINE)
            _added_to.append(panel)


def unregister() -> None:
    for panel in _added_to:
        panel.COMPAT_ENGINES.discard(ENGINE)
    _added_to.clear()
    for cls in reversed(_CLASSES):
        bpy.utils.unregister_class(cls)
