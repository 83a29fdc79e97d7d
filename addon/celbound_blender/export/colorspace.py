"""Byte images' colour spaces to scene linear (Linear Rec.709), as Blender's OpenColorIO config converts them
for Cycles: the matrices are the config's (datafiles/colormanagement/config.ocio of 4.5 and 5.0: its XYZ D65
to Rec.709, P3-D65 and Rec.2020 matrices, xyz_E_to_D65.spimtx, the E-Gamut matrix) and OCIO's builtin
ACES AP0/AP1 to XYZ D65 (the ACES white, Bradford-adapted to D65), so a texture in Display P3, ACEScg,
Linear CIE-XYZ E, ... reads as in Cycles. The spaces made of a tone-mapping LUT (Filmic, AgX, Khronos PBR
Neutral, False Color, the log encodings) are not converted: :func:`byte_to_linear` reads them by their
display's encoding (sRGB unless the name says P3, Rec.1886 or Rec.2020) and says so. A float image's
pixels are scene linear already (Blender converts its buffer on load)."""

from __future__ import annotations

import numpy as np

from .. import compat

# XYZ (D65) -> Linear Rec.709, Linear DCI-P3 D65 and Linear Rec.2020 (config.ocio's MatrixTransforms).
_XYZ_TO_709 = np.array(
    [
        [3.2404373564920070, -1.5371305409000549, -0.4985288240756933],
        [-0.9692674982687597, 1.8760136862977035, 0.0415560804587997],
        [0.0556434463874256, -0.2040259700872272, 1.0572254813610864],
    ]
)
_XYZ_TO_P3 = np.array(
    [
        [2.4935091239346101, -0.9313881794047790, -0.4027127567416516],
        [-0.8294732139295544, 1.7626305796003032, 0.0236242371055886],
        [0.0358512644339181, -0.0761839369220759, 0.9570295866943110],
    ]
)
_XYZ_TO_2020 = np.array(
    [
        [1.7166634277958805, -0.3556733197301399, -0.2533680878902478],
        [-0.6666738361988869, 1.6164557398246981, 0.0157682970961337],
        [0.0176424817849772, -0.0427769763827532, 0.9422432810184308],
    ]
)
# XYZ (illuminant E) -> XYZ (D65): luts/xyz_E_to_D65.spimtx.
_E_TO_D65 = np.array(
    [
        [0.95318743, -0.02659057, 0.02387315],
        [-0.03824666, 1.02884062, 0.00940604],
        [0.00260677, -0.00303325, 1.08925647],
    ]
)
# Linear FilmLight E-Gamut -> XYZ D65 (the config's matrix, applied inverse from XYZ).
_EGAMUT_TO_XYZ = np.array(
    [
        [0.7053968501, 0.1640413283, 0.08101774865],
        [0.2801307241, 0.8202066415, -0.1003373656],
        [-0.1037815116, -0.07290725703, 1.265746519],
    ]
)

_BRADFORD = np.array([[0.8951, 0.2664, -0.1614], [-0.7502, 1.7135, 0.0367], [0.0389, -0.0685, 1.0296]])
_ACES_WHITE = (0.32168, 0.33767)
_D65 = (0.3127, 0.3290)


def _xyz(xy: tuple[float, float]) -> np.ndarray:
    x, y = xy
    return np.array([x / y, 1.0, (1.0 - x - y) / y])


def _rgb_to_xyz(primaries: tuple[tuple[float, float], ...], white: tuple[float, float]) -> np.ndarray:
    """The RGB -> XYZ matrix of primaries and white chromaticities (Y of white 1)."""
    p = np.stack([_xyz(c) for c in primaries], axis=1)
    return p * np.linalg.solve(p, _xyz(white))


def _bradford(src: tuple[float, float], dst: tuple[float, float]) -> np.ndarray:
    cone_src, cone_dst = _BRADFORD @ _xyz(src), _BRADFORD @ _xyz(dst)
    return np.linalg.inv(_BRADFORD) @ np.diag(cone_dst / cone_src) @ _BRADFORD


def _aces_to_xyz_d65(primaries: tuple[tuple[float, float], ...]) -> np.ndarray:
    """OCIO's builtin "UTILITY - ACES-AP?_to_CIE-XYZ-D65_BFD": to XYZ at the ACES white, then Bradford."""
    return _bradford(_ACES_WHITE, _D65) @ _rgb_to_xyz(primaries, _ACES_WHITE)


_AP0 = ((0.7347, 0.2653), (0.0, 1.0), (0.0001, -0.0770))
_AP1 = ((0.713, 0.293), (0.165, 0.830), (0.128, 0.044))

# Colour space (4.x names; compat.colorspace_name maps 3.x's) -> (matrix to Linear Rec.709 or None, the
# transfer function decoded first: "srgb" (the piecewise sRGB curve), "gamma24" (a pure 2.4 exponent) or None).
_LINEAR_709: dict[str, tuple[np.ndarray | None, str | None]] = {
    "Linear Rec.709": (None, None),
    "Non-Color": (None, None),
    "sRGB": (None, "srgb"),
    "Display P3": (_XYZ_TO_709 @ np.linalg.inv(_XYZ_TO_P3), "srgb"),
    "Rec.1886": (None, "gamma24"),
    "Rec.2020": (_XYZ_TO_709 @ np.linalg.inv(_XYZ_TO_2020), "gamma24"),
    "Linear DCI-P3 D65": (_XYZ_TO_709 @ np.linalg.inv(_XYZ_TO_P3), None),
    "Linear Rec.2020": (_XYZ_TO_709 @ np.linalg.inv(_XYZ_TO_2020), None),
    "Linear CIE-XYZ D65": (_XYZ_TO_709, None),
    "Linear CIE-XYZ E": (_XYZ_TO_709 @ _E_TO_D65, None),
    "ACEScg": (_XYZ_TO_709 @ _aces_to_xyz_d65(_AP1), None),
    "ACES2065-1": (_XYZ_TO_709 @ _aces_to_xyz_d65(_AP0), None),
    "Linear FilmLight E-Gamut": (_XYZ_TO_709 @ _EGAMUT_TO_XYZ, None),
}


def srgb_to_linear(x: np.ndarray) -> np.ndarray:
    return np.where(x <= 0.04045, x / 12.92, ((x + 0.055) / 1.055) ** 2.4).astype(np.float32)


def _fallback(name: str) -> str:
    """The space whose encoding a tone-mapped or unknown space is read by: its display's."""
    if "P3" in name:
        return "Display P3"
    if "2020" in name:
        return "Rec.2020"
    if "1886" in name or "Rec.709" in name:
        return "Rec.1886"
    return "sRGB"  # Blender's default for byte images


def converted(name: str) -> bool:
    """Whether a byte image in colour space ``name`` is converted to scene linear as Cycles does."""
    return compat.colorspace_name(name) in _LINEAR_709


def note(name: str) -> str | None:
    """What the report says of a byte image in colour space ``name``: None where it is converted exactly."""
    if converted(name):
        return None
    return f"its colour space {name!r} is not converted as Cycles does (read as {_fallback(name)})"


def byte_to_linear(rgb: np.ndarray, name: str) -> np.ndarray:
    """(..., 3) float32 values of a byte image (0..1) in colour space ``name`` to scene linear."""
    space = compat.colorspace_name(name)
    matrix, transfer = _LINEAR_709.get(space) or _LINEAR_709[_fallback(space)]
    if transfer == "srgb":
        rgb = srgb_to_linear(rgb)
    elif transfer == "gamma24":
        rgb = np.power(np.maximum(rgb, 0.0), 2.4)
    if matrix is not None:
        rgb = rgb @ matrix.T.astype(np.float32)
    return np.asarray(rgb, dtype=np.float32)


def _linear_to_srgb(x: np.ndarray) -> np.ndarray:
    x = np.maximum(x, 0.0)
    return np.where(x <= 0.0031308, x * 12.92, 1.055 * np.power(x, 1.0 / 2.4) - 0.055).astype(np.float32)


def byte_associated(rgb: np.ndarray, alpha: np.ndarray, name: str) -> np.ndarray:
    """The scene-linear colour (..., 3) of a byte image of straight alpha in colour space ``name`` times its
    alpha (..., 1) as Cycles associates it on loading: the encoded values times alpha, then to scene linear
    (:func:`byte_to_linear` undone, multiplied, done again)."""
    space = compat.colorspace_name(name)
    matrix, transfer = _LINEAR_709.get(space) or _LINEAR_709[_fallback(space)]
    encoded = rgb if matrix is None else rgb @ np.linalg.inv(matrix).T.astype(np.float32)
    if transfer == "srgb":
        encoded = _linear_to_srgb(encoded)
    elif transfer == "gamma24":
        encoded = np.power(np.maximum(encoded, 0.0), 1.0 / 2.4)
    return byte_to_linear(np.asarray(encoded * alpha, dtype=np.float32), name)
