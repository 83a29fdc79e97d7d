"""The scene as Python sees it: the core's Scene with Blender-style light and camera parameters."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from . import _core

Vec3 = Sequence[float]


def _matrix(value: object, name: str) -> np.ndarray:
    m = np.asarray(value, dtype=np.float64)
    if m.shape != (4, 4):
        raise ValueError(f"{name}: expected a 4x4 matrix, got shape {m.shape}")
    if not np.all(np.isfinite(m)):
        raise ValueError(f"{name}: must be finite")
    return m


class Scene(_core.Scene):
    """Meshes, instances, materials, lights, world and camera. See docs/python-api.md."""

    def add_light(
        self,
        type: str,
        *,
        energy: float = 10.0,
        color: Vec3 = (1.0, 1.0, 1.0),
        position: Vec3 | None = None,
        direction: Vec3 | None = None,
        transform: object = None,
        angle: float = 0.0,
        radius: float = 0.0,
        spot_size: float = math.radians(45.0),
        spot_blend: float = 0.15,
        shape: str = "square",
        size: float = 1.0,
        size_y: float | None = None,
        axis_x: Vec3 | None = None,
        spot_scale: Vec3 = (1.0, 1.0, 1.0),
        cast_shadows: bool = True,
    ) -> int:
        """Adds a light. ``transform`` (a light object's ``matrix_world``) gives position, direction (its
        -Z axis) and ``axis_x`` (its local X: an area light's along ``size``, a spot's frame) unless they
        are given explicitly. ``spot_scale``: the spot object's scale along its local X, Y, Z, which its
        cone follows as in Cycles (an elliptical cone when not uniform); it is not read from ``transform``."""
        if transform is not None:
            m = _matrix(transform, "transform")
            if position is None:
                position = m[:3, 3]
            if direction is None:
                direction = -m[:3, 2]
            if axis_x is None:
                axis_x = m[:3, 0]
        return self._add_light(
            type,
            color=color,
            energy=energy,
            position=(0.0, 0.0, 0.0) if position is None else position,
            direction=(0.0, 0.0, -1.0) if direction is None else direction,
            angle=angle,
            radius=radius,
            spot_size=spot_size,
            spot_blend=spot_blend,
            shape=shape,
            size=size,
            size_y=size if size_y is None else size_y,
            axis_x=(1.0, 0.0, 0.0) if axis_x is None else axis_x,
            spot_scale=spot_scale,
            cast_shadows=cast_shadows,
        )

    def set_camera(
        self,
        transform: object = None,
        *,
        type: str = "perspective",
        lens: float = 50.0,
        fov: float | None = None,
        sensor_width: float = 36.0,
        sensor_height: float = 24.0,
        sensor_fit: str = "auto",
        shift_x: float = 0.0,
        shift_y: float = 0.0,
        ortho_scale: float = 6.0,
        clip_start: float = 0.1,
        clip_end: float = 1000.0,
        pixel_aspect: float = 1.0,
    ) -> None:
        """Sets a Blender camera: ``transform`` is its camera-to-world matrix (it looks down -Z).
        ``fov`` (radians, along the fitted sensor dimension) overrides ``lens``."""
        if fov is not None:
            if not (0.0 < fov < math.pi):
                raise ValueError("fov: must lie in (0, pi) radians")
            sensor = sensor_height if sensor_fit.lower() == "vertical" else sensor_width
            lens = sensor / (2.0 * math.tan(0.5 * fov))
        try:
            self._set_camera(
                type=type,
                transform=None if transform is None else _matrix(transform, "transform"),
                lens=lens,
                sensor_width=sensor_width,
                sensor_height=sensor_height,
                sensor_fit=sensor_fit,
                shift_x=shift_x,
                shift_y=shift_y,
                ortho_scale=ortho_scale,
                clip_start=clip_start,
                clip_end=clip_end,
                pixel_aspect=pixel_aspect,
            )
        except ValueError as error:
            if fov is None or "lens" not in str(error):
                raise
            raise ValueError(
                f"fov: {fov!r} radians on a {sensor:g} mm sensor gives a lens of {lens:.4g} mm, "
                f"outside the camera's range ({error})"
            ) from None
