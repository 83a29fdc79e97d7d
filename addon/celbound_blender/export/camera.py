"""Camera: Blender's own projection (``calc_matrix_camera``: lens, sensor fit, shift, orthographic, clip and
pixel aspect) and the inverse world matrix, for the core's ``set_camera_matrices``."""

from __future__ import annotations

from typing import Any

import numpy as np

from .description import CameraData, ExportError


def export_camera(depsgraph: Any, camera_object: Any, width: int, height: int) -> CameraData:
    if camera_object is None:
        raise ExportError("the scene has no camera")
    cam = camera_object.evaluated_get(depsgraph)
    if cam.type != "CAMERA":
        raise ExportError(f"{cam.name!r} is not a camera")
    if cam.data.type == "PANO":
        raise ExportError(f"camera {cam.name!r}: panoramic cameras are not supported")
    render = depsgraph.scene_eval.render
    projection = cam.calc_matrix_camera(
        depsgraph, x=width, y=height, scale_x=render.pixel_aspect_x, scale_y=render.pixel_aspect_y
    )
    view = np.linalg.inv(np.array(cam.matrix_world, dtype=np.float64))
    return CameraData(view=view, projection=np.array(projection, dtype=np.float64))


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
