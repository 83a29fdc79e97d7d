"""Lights: the four Blender types in Blender's units, placed by their world matrix (they shine down -Z).

Units as Cycles: sun ``energy`` is strength (W/m²) and ``angle`` its angular diameter; point, spot and area
``energy`` is power (W); point/spot ``shadow_soft_size`` is the radius; spot ``spot_size`` is the full cone
angle; area ``size``/``size_y`` are scaled by the object's scale, like Blender does. ``use_shadow`` off:
nothing shadows the light."""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import compat
from .description import ExportError, LightData


def export_light(light: Any, transform: np.ndarray) -> LightData:
    kind = str(light.type)
    data = LightData(
        type=kind.lower(),
        transform=transform,
        energy=compat.light_power(light),
        color=compat.light_color(light),
        cast_shadows=compat.light_casts_shadows(light),
    )
    if kind == "SUN":
        data.params = {"angle": float(light.angle)}
    elif kind == "POINT":
        data.params = {"radius": float(light.shadow_soft_size)}
    elif kind == "SPOT":
        data.params = {
            "radius": float(light.shadow_soft_size),
            "spot_size": float(light.spot_size),
            "spot_blend": float(light.spot_blend),
        }
    elif kind == "AREA":
        sx = float(np.linalg.norm(transform[:3, 0]))
        sy = float(np.linalg.norm(transform[:3, 1]))
        shape = compat.area_shape(light)
        size_y = light.size_y if shape in ("rectangle", "ellipse") else light.size
        data.params = {"shape": shape, "size": float(light.size) * sx, "size_y": float(size_y) * sy}
    else:
        raise ExportError(f"light {light.name!r}: unsupported type {kind}")
    return data
