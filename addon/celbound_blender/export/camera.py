"""Camera: Blender's own projection (``calc_matrix_camera``: lens, sensor fit, shift, orthographic, clip and
pixel aspect) and the inverse world matrix, for the core's ``set_camera_matrices``."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .description import CameraData, ExportError


def export_camera(
    depsgraph: Any,
    camera_object: Any,
    width: int,
    height: int,
    model: Any = None,
    shift_x: float | None = None,
) -> CameraData:
    """``camera_object`` seen at the frame's size. ``model`` and ``shift_x`` (a stereo or multi-view eye,
    :func:`view_of_engine`): its world matrix and lens shift X in place of the object's own."""
    if camera_object is None:
        raise ExportError("the scene has no camera")
    cam = camera_object.evaluated_get(depsgraph)
    # Any object can be the scene's camera: Blender (and Cycles) look through a light with a lens from its
    # spot size and through other objects with a 35 mm lens, which calc_matrix_camera gives.
    if cam.type == "CAMERA" and cam.data.type == "PANO":
        raise ExportError(f"camera {cam.name!r}: panoramic cameras are not supported")
    render = depsgraph.scene_eval.render
    projection = np.array(
        cam.calc_matrix_camera(
            depsgraph, x=width, y=height, scale_x=render.pixel_aspect_x, scale_y=render.pixel_aspect_y
        ),
        dtype=np.float64,
    )
    if shift_x is not None and cam.type == "CAMERA" and shift_x != float(cam.data.shift_x):
        projection = shifted_projection(projection, cam.data, shift_x - float(cam.data.shift_x))
    if not np.all(np.isfinite(projection)):  # a NaN lens, sensor, shift or clip (a driver's, a script's)
        raise ExportError(f"camera {cam.name!r}: its lens, sensor, shift or clip range is not finite")
    return CameraData(view=camera_view(cam, model), projection=projection)


def shifted_projection(projection: np.ndarray, camera_data: Any, delta: float) -> np.ndarray:
    """``projection`` (``calc_matrix_camera``'s) with the lens shift X moved by ``delta``, as Blender's view
    plane moves it (``BKE_camera_params_compute_viewplane``: by ``shift · viewfac`` pixels, ``viewfac`` the
    side the sensor fits). In clip space that offset is ``2 · shift · viewfac / width``, and
    ``projection[0, 0]`` is ``2 · viewfac / width`` times lens / sensor size (perspective) or 1 / ortho scale
    (orthographic), whichever side fits: so the x offset moves by ``delta · projection[0, 0] · sensor / lens``
    (``[0, 2]``) or ``-delta · projection[0, 0] · ortho scale`` (``[0, 3]``)."""
    out = np.array(projection, dtype=np.float64)
    if camera_data.type == "ORTHO":
        out[0, 3] -= delta * out[0, 0] * float(camera_data.ortho_scale)
    else:
        vertical = camera_data.sensor_fit == "VERTICAL"
        sensor = float(camera_data.sensor_height if vertical else camera_data.sensor_width)
        out[0, 2] += delta * out[0, 0] * sensor / float(camera_data.lens)
    return out


def camera_view(cam: Any, model: Any = None) -> np.ndarray:
    """World → camera: the inverse of the camera's world matrix (``model`` where given: a stereo eye's) with
    its axes made unit length, as Blender renders it (a camera's scale changes nothing in its image)."""
    model = np.array(cam.matrix_world if model is None else model, dtype=np.float64)
    lengths = np.linalg.norm(model[:3, :3], axis=0)
    if not np.all(lengths > 0.0) or not np.all(np.isfinite(model)):
        raise ExportError(f"camera {cam.name!r}: its transform is scaled to zero or not finite")
    model[:3, :3] /= lengths
    try:
        return np.linalg.inv(model)
    except np.linalg.LinAlgError:
        raise ExportError(f"camera {cam.name!r}: its transform cannot be inverted") from None


def view_of_engine(engine: Any, depsgraph: Any, camera_object: Any, width: int, height: int) -> CameraData:
    """The camera of the render's active view (``RenderEngine.active_view_set``; ``camera_object``:
    ``engine.camera_override``, which is that view's camera in Multi-View's suffix set-up), as Cycles syncs
    each view: ``RenderEngine.camera_model_matrix`` (a Stereo 3D eye: moved by the interocular distance,
    turned for toe-in) and ``camera_shift_x`` (off-axis convergence). Blender reads a camera's stereo
    settings in both (undefined for other objects), so any other object the scene looks through keeps its
    own matrix in every view."""
    if camera_object is None or camera_object.type != "CAMERA":
        return export_camera(depsgraph, camera_object, width, height)
    model = engine.camera_model_matrix(camera_object, use_spherical_stereo=False)
    shift_x = float(engine.camera_shift_x(camera_object, use_spherical_stereo=False))
    return export_camera(depsgraph, camera_object, width, height, model=model, shift_x=shift_x)


def view_camera(region_data: Any, depsgraph: Any = None) -> CameraData:
    """The 3D viewport's view (viewport rendered mode). Looking through a panoramic camera is refused, as
    F12 refuses it (the viewport's matrices would be a perspective stand-in)."""
    if depsgraph is not None and getattr(region_data, "view_perspective", "") == "CAMERA":
        cam = depsgraph.scene.camera
        if cam is not None and cam.type == "CAMERA" and cam.data.type == "PANO":
            raise ExportError(f"camera {cam.name!r}: panoramic cameras are not supported")
    return CameraData(
        view=np.array(region_data.view_matrix, dtype=np.float64),
        projection=np.array(region_data.window_matrix, dtype=np.float64),
    )


@dataclass
class View:
    """What a sync's description is seen through, with the render settings for it: F12's camera object
    at the frame (:meth:`final`), or the 3D view's region (:meth:`region`)."""

    frame: Any  # export.settings.Frame
    camera_object: Any = None
    region_data: Any = None
    lighting_pass: bool = False
    viewport: bool = False
    preview: bool = False  # a material preview (the F12 job lights it, see session.light_preview)

    @staticmethod
    def final(camera_object: Any, frame: Any, lighting_pass: bool = False, preview: bool = False) -> "View":
        return View(frame, camera_object=camera_object, lighting_pass=lighting_pass, preview=preview)

    @staticmethod
    def region(region_data: Any, width: int = 1, height: int = 1) -> "View":
        from .settings import Frame

        return View(Frame(width, height, 0, 0, width, height), region_data=region_data, viewport=True)

    def camera(self, depsgraph: Any) -> CameraData:
        if not self.viewport:
            return export_camera(depsgraph, self.camera_object, self.frame.width, self.frame.height)
        if self.region_data is None:  # no region yet: the worker sets each job's own view anyway
            return CameraData(view=np.eye(4), projection=np.eye(4))
        return view_camera(self.region_data, depsgraph)

    def settings(self, scene: Any) -> Any:
        from .settings import render_settings

        settings = render_settings(scene, self.frame, self.lighting_pass)
        if self.viewport and settings.threads == 0:  # automatic: leave a core to Blender's UI
            settings.threads = viewport_threads()
        return settings


def viewport_threads() -> int:
    """The viewport's render threads when the settings say automatic: all cores but one, which Blender's
    main thread (drawing, events) needs to stay responsive while the worker renders."""
    import os

    return max(1, (os.cpu_count() or 2) - 1)
