"""Blender's Irradiance Volume light probes → where the core's indirect-light cache places probe grids."""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import compat
from .description import VolumeData

# The probe object's volume is the cube [-1, 1]³ in its local space.
_CORNERS = np.array([[x, y, z, 1.0] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])


def export_irradiance_volumes(depsgraph: Any) -> list[VolumeData]:
    """Each visible Irradiance Volume as an axis-aligned world box (the bounds of its transformed cube: a
    rotated volume covers a little more) with its probe resolution."""
    volumes = []
    for inst in depsgraph.object_instances:
        obj = inst.object
        if not compat.is_irradiance_volume(obj):
            continue
        corners = (_CORNERS @ np.array(inst.matrix_world, dtype=np.float64).T)[:, :3]
        lo, hi = corners.min(axis=0), corners.max(axis=0)
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(hi > lo)):
            continue
        res = tuple(min(64, max(1, r)) for r in compat.volume_resolution(obj.data))
        volumes.append(VolumeData(tuple(lo.tolist()), tuple(hi.tolist()), res))
    return volumes
