"""Viewport rendered mode: what a depsgraph update or a view change asks for, and drawing the core's image.

Limits: each redraw that needs a new image renders synchronously at the region's size on Blender's UI
thread (no progressive or background rendering), so large viewports are slow; the view is the 3D view's own
(camera view included) and the border of the viewport is ignored. This cannot run under ``blender -b``; the
update logic (:func:`classify_updates`, :class:`ViewKey`) is tested without a window.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Iterable

NONE, RENDER, REBUILD = 0, 1, 2

# Data whose change never alters the picture in the viewport (the 3D view's own matrices are compared
# separately, so camera objects and their data are here too).
_IGNORED_ID_TYPES = {"SCREEN", "WINDOWMANAGER", "WORKSPACE", "CAMERA", "BRUSH", "PALETTE", "TEXT"}


def classify_updates(updates: Iterable[Any]) -> int:
    """NONE, RENDER (settings changed: render the kept scene again) or REBUILD (export again).

    An object counts only if its geometry, transform or shading changed (selection alone does not), and a
    camera object never does; any other changed datablock (mesh, material, light, world, image, node tree,
    collection) needs a new export; the scene itself (render settings, frame) needs a new render."""
    level = NONE
    for update in updates:
        id_type = getattr(update.id, "id_type", type(update.id).__name__.upper())
        if id_type in _IGNORED_ID_TYPES:
            continue
        if id_type == "OBJECT":
            if getattr(update.id, "type", "") == "CAMERA":
                continue
            if update.is_updated_geometry or update.is_updated_transform or update.is_updated_shading:
                return REBUILD
            continue
        if id_type == "SCENE":
            level = max(level, RENDER)
            continue
        return REBUILD
    return level


@dataclass(frozen=True)
class ViewKey:
    """What the image depends on besides the scene: region size and the view and projection matrices."""

    width: int
    height: int
    view: tuple[float, ...]
    projection: tuple[float, ...]

    @staticmethod
    def of(region: Any, region_data: Any) -> "ViewKey":
        flat = lambda m: tuple(round(float(v), 7) for row in m for v in row)  # noqa: E731
        return ViewKey(
            region.width, region.height, flat(region_data.view_matrix), flat(region_data.window_matrix)
        )


class ViewportSession:
    """The viewport's kept export and core scene; re-exports or re-renders only when needed."""

    def __init__(self) -> None:
        self.meshes: Any = None
        self.scene: Any = None
        self.desc: Any = None
        self.view: ViewKey | None = None
        self.pending = REBUILD
        self.image: Any = None
        self.texture: Any = None
        self.error = ""
        self.settings_key = ""
        self.renders = 0

    def update(self, depsgraph: Any) -> None:
        self.pending = max(self.pending, classify_updates(depsgraph.updates))

    def needs_render(self, key: ViewKey, settings_key: str = "") -> bool:
        """Render settings are compared too: editing them redraws the viewport but does not always send a
        depsgraph update."""
        return (
            self.pending != NONE
            or key != self.view
            or self.image is None
            or settings_key != self.settings_key
        )

    def draw(self, engine: Any, context: Any, depsgraph: Any) -> None:
        from .export.settings import Frame, render_settings

        key = ViewKey.of(context.region, context.region_data)
        settings = render_settings(depsgraph.scene, Frame(key.width, key.height, 0, 0, key.width, key.height))
        settings_key = repr(sorted(settings.to_dict().items()))
        if self.needs_render(key, settings_key):
            self._render(depsgraph, context, key, settings)
            self.settings_key = settings_key
        self._draw_image(engine, depsgraph.scene)

    def _render(self, depsgraph: Any, context: Any, key: ViewKey, settings: Any) -> None:
        import celbound

        from .export import camera, export_depsgraph
        from .export.build import build_scene
        from .export.mesh import MeshCache

        view = camera.view_camera(context.region_data)
        if self.pending == REBUILD or self.scene is None:
            if self.meshes is None:
                self.meshes = MeshCache()
            self.meshes.begin_frame()
            self.desc = export_depsgraph(depsgraph, self.meshes, view)
            self.scene = build_scene(self.desc)
        else:
            self.scene.set_camera_matrices(view.view, view.projection)
        out = celbound.render(self.scene, settings)
        self.image = out.image[::-1].copy()  # bottom row first, as textures are
        self.texture = None
        self.view = key
        self.pending = NONE
        self.renders += 1

    def _draw_image(self, engine: Any, scene: Any) -> None:
        import gpu
        from gpu_extras.presets import draw_texture_2d

        h, w = self.image.shape[:2]
        if self.texture is None:
            buffer = gpu.types.Buffer("FLOAT", w * h * 4, self.image.ravel().tolist())
            self.texture = gpu.types.GPUTexture((w, h), format="RGBA16F", data=buffer)
        gpu.state.blend_set("ALPHA_PREMULT")
        engine.bind_display_space_shader(scene)
        draw_texture_2d(self.texture, (0, 0), w, h)
        engine.unbind_display_space_shader()
        gpu.state.blend_set("NONE")
