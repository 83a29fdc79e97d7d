"""Cycles' colour and value node maths (``intern/cycles/kernel/svm``: color_util.h, hsv.h, math_util.h,
ramp.h), vectorised over numpy arrays: a value is a float array of any shape, a colour one with a last axis
of 3, and constants broadcast against texels. :mod:`.color_nodes` compiles node chains to these
operations (:data:`OPS`, by name)."""

from __future__ import annotations

import functools

import numpy as np

# Blender's scene-linear luminance (Rec. 709): a colour plugged into a value socket becomes this grey.
REC709_LUMINANCE = (0.2126, 0.7152, 0.0722)
LUMINANCE = np.array(REC709_LUMINANCE, dtype=np.float32)
# Cycles' RAMP_TABLE_SIZE: Color Ramps and RGB Curves are tables of this many steps (257 entries).
TABLE_SIZE = 256


def _c(v: np.ndarray) -> np.ndarray:
    """A value broadcast against colours: (..., 1)."""
    return np.asarray(v)[..., None]


def _lerp(a, b, t):
    return (1.0 - t) * a + t * b


def _hsv(a: np.ndarray) -> np.ndarray:
    r, g, b = a[..., 0], a[..., 1], a[..., 2]
    cmax = np.maximum(r, np.maximum(g, b))
    cmin = np.minimum(r, np.minimum(g, b))
    delta = cmax - cmin
    s = np.where(cmax != 0.0, delta / np.where(cmax != 0.0, cmax, 1.0), 0.0)
    d = np.where(delta != 0.0, delta, 1.0)
    cr, cg, cb = (cmax - r) / d, (cmax - g) / d, (cmax - b) / d
    h = np.where(r == cmax, cb - cg, np.where(g == cmax, 2.0 + cr - cb, 4.0 + cg - cr)) / 6.0
    h = np.where(h < 0.0, h + 1.0, h)
    return np.stack([np.where(s != 0.0, h, 0.0), s, cmax], axis=-1).astype(np.float32)


def _rgb_of_hsv(hsv: np.ndarray) -> np.ndarray:
    h, s, v = hsv[..., 0], hsv[..., 1], hsv[..., 2]
    h = np.where(h == 1.0, 0.0, h) * 6.0
    i = np.floor(h)
    f = h - i
    p, q, t = v * (1.0 - s), v * (1.0 - s * f), v * (1.0 - s * (1.0 - f))
    cases = [i == 0, i == 1, i == 2, i == 3, i == 4]
    r = np.select(cases, [v, q, p, p, t], v)
    g = np.select(cases, [t, v, v, q, p], p)
    b = np.select(cases, [p, p, t, v, v], q)
    rgb = np.stack([r, g, b], axis=-1)
    return np.where(_c(s != 0.0), rgb, _c(v)).astype(np.float32)


def _screen(t, a, b):
    return 1.0 - (1.0 - t + t * (1.0 - b)) * (1.0 - a)


def _overlay(t, a, b):
    return np.where(a < 0.5, a * (1.0 - t + 2.0 * t * b), 1.0 - (1.0 - t + 2.0 * t * (1.0 - b)) * (1.0 - a))


def _divide(t, a, b):
    return np.where(b != 0.0, (1.0 - t) * a + t * a / np.where(b != 0.0, b, 1.0), a)


def _dodge(t, a, b):
    tmp = 1.0 - t * b
    out = np.where(tmp <= 0.0, 1.0, np.minimum(a / np.where(tmp <= 0.0, 1.0, tmp), 1.0))
    return np.where(a != 0.0, out, a)


def _burn(t, a, b):
    tmp = 1.0 - t + t * b
    out = np.clip(1.0 - (1.0 - a) / np.where(tmp <= 0.0, 1.0, tmp), 0.0, 1.0)
    return np.where(tmp <= 0.0, 0.0, out)


def _hue(t, a, b):
    hb = _hsv(b)
    ha = _hsv(a)
    ha[..., 0] = hb[..., 0]
    return np.where(_c(hb[..., 1] != 0.0), _lerp(a, _rgb_of_hsv(ha), t), a)


def _saturation(t, a, b):
    ha = _hsv(a)
    grey = ha[..., 1] == 0.0
    ha[..., 1] = _lerp(ha[..., 1], _hsv(b)[..., 1], t[..., 0])
    return np.where(_c(~grey), _rgb_of_hsv(ha), a)


def _value(t, a, b):
    ha = _hsv(a)
    ha[..., 2] = _lerp(ha[..., 2], _hsv(b)[..., 2], t[..., 0])
    return _rgb_of_hsv(ha)


def _color(t, a, b):
    hb = _hsv(b)
    ha = _hsv(a)
    ha[..., :2] = hb[..., :2]
    return np.where(_c(hb[..., 1] != 0.0), _lerp(a, _rgb_of_hsv(ha), t), a)


def _soft_light(t, a, b):
    scr = 1.0 - (1.0 - b) * (1.0 - a)
    return (1.0 - t) * a + t * ((1.0 - a) * b * a + a * scr)


# Cycles' svm_mix_* (color_util.h): t is the factor as (..., 1), a and b colours.
BLENDS = {
    "MIX": lambda t, a, b: _lerp(a, b, t),
    "ADD": lambda t, a, b: _lerp(a, a + b, t),
    "MULTIPLY": lambda t, a, b: _lerp(a, a * b, t),
    "SCREEN": _screen,
    "OVERLAY": _overlay,
    "SUBTRACT": lambda t, a, b: _lerp(a, a - b, t),
    "DIVIDE": _divide,
    "DIFFERENCE": lambda t, a, b: _lerp(a, np.abs(a - b), t),
    "EXCLUSION": lambda t, a, b: np.maximum(_lerp(a, a + b - 2.0 * a * b, t), 0.0),
    "DARKEN": lambda t, a, b: _lerp(a, np.minimum(a, b), t),
    "LIGHTEN": lambda t, a, b: _lerp(a, np.maximum(a, b), t),
    "DODGE": _dodge,
    "BURN": _burn,
    "HUE": _hue,
    "SATURATION": _saturation,
    "VALUE": _value,
    "COLOR": _color,
    "SOFT_LIGHT": _soft_light,
    "LINEAR_LIGHT": lambda t, a, b: a + t * (2.0 * b - 1.0),
}


def _mix_color(fac, a, b, blend: str, clamp_factor: bool, clamp_result: bool):
    fac = np.clip(fac, 0.0, 1.0) if clamp_factor else fac
    shape = np.broadcast_shapes(np.shape(fac), np.shape(a)[:-1], np.shape(b)[:-1])
    t = np.broadcast_to(_c(fac), shape + (1,))
    a, b = np.broadcast_to(a, shape + (3,)), np.broadcast_to(b, shape + (3,))
    out = BLENDS[blend](t, a.astype(np.float32), b.astype(np.float32))
    return np.clip(out, 0.0, 1.0) if clamp_result else out


def _mix_value(fac, a, b, clamp_factor: bool):
    t = np.clip(fac, 0.0, 1.0) if clamp_factor else fac
    return _lerp(a, b, t)


def _hsv_node(hue, sat, val, fac, color):
    hsv = _hsv(np.asarray(color, dtype=np.float32))
    shape = np.broadcast_shapes(hsv.shape[:-1], np.shape(hue), np.shape(sat), np.shape(val))
    hsv = np.array(np.broadcast_to(hsv, shape + (3,)))
    hsv[..., 0] = np.mod(hsv[..., 0] + hue + 0.5, 1.0)
    hsv[..., 1] = np.clip(hsv[..., 1] * sat, 0.0, 1.0)
    hsv[..., 2] = hsv[..., 2] * val
    return np.maximum(_lerp(color, _rgb_of_hsv(hsv), _c(fac)), 0.0)


def _gamma(color, gamma):
    """svm_math_gamma_color: each channel above 0 to the power gamma; every channel 1 where gamma is 0."""
    g = _c(gamma)
    return np.where(g == 0.0, 1.0, np.where(color > 0.0, np.power(np.maximum(color, 0.0), g), color))


def _bright_contrast(color, bright, contrast):
    a, b = 1.0 + _c(contrast), _c(bright) - _c(contrast) * 0.5
    return np.maximum(a * color + b, 0.0)


def _table_lookup(
    table: np.ndarray, f: np.ndarray, interpolate: bool, extrapolate: bool = False
) -> np.ndarray:
    """Cycles' rgb_ramp_lookup: f in [0, 1] over the table's entries; beyond, its end entries (or, where
    ``extrapolate``, the lines through its last two entries)."""
    size = table.shape[0]
    f = np.nan_to_num(f, nan=0.0)
    x = np.clip(f, 0.0, 1.0) * (size - 1)
    i = np.clip(x.astype(np.int64), 0, size - 1)
    out = table[i]
    if interpolate:
        t = (x - i)[..., None]
        out = np.where(t > 0.0, (1.0 - t) * out + t * table[np.minimum(i + 1, size - 1)], out)
    if extrapolate:
        below = table[0] + (table[0] - table[1]) * (-f[..., None]) * (size - 1)
        above = table[-1] + (table[-1] - table[-2]) * (f[..., None] - 1.0) * (size - 1)
        out = np.where(f[..., None] < 0.0, below, np.where(f[..., None] > 1.0, above, out))
    return out


@functools.lru_cache(maxsize=64)
def _table_array(table: tuple) -> np.ndarray:
    """A Color Ramp's or RGB Curves' table as an array (the same tables come back for every object)."""
    return np.asarray(table, dtype=np.float32)


def _ramp_eval(fac, constant: bool, alpha: bool, table: tuple):
    out = _table_lookup(_table_array(table), np.asarray(fac, dtype=np.float32), not constant)
    return out[..., 3] if alpha else out[..., :3]


def _curves_eval(fac, color, lo: float, hi: float, extrapolate: bool, table: tuple):
    tab = _table_array(table)
    x = (np.asarray(color, dtype=np.float32) - lo) / (hi - lo if hi != lo else 1.0)
    curved = np.stack(
        [_table_lookup(tab[:, k : k + 1], x[..., k], True, extrapolate)[..., 0] for k in range(3)], axis=-1
    )
    return _lerp(color, curved, _c(fac))


def _separate_eval(color, mode: str, channel: int):
    return (_hsv(color) if mode == "HSV" else color)[..., channel]


def _combine_eval(x, y, z, mode: str):
    out = np.stack(np.broadcast_arrays(x, y, z), axis=-1).astype(np.float32)
    return _rgb_of_hsv(out) if mode == "HSV" else out


def _safe_div(a, b):
    return np.where(b != 0.0, a / np.where(b != 0.0, b, 1.0), 0.0)


def _safe_pow(a, b):
    bad = (a < 0.0) & (b != np.floor(b))
    return np.where(bad, 0.0, np.power(np.where(bad, 1.0, a), b))


def _safe_mod(a, b):
    return np.where(b != 0.0, np.fmod(a, np.where(b != 0.0, b, 1.0)), 0.0)


def _safe_log(a, b):
    ok = (a > 0.0) & (b > 0.0)
    return np.where(ok, _safe_div(np.log(np.where(ok, a, 1.0)), np.log(np.where(ok, b, 2.0))), 0.0)


# Cycles' svm_math (math_util.h), the operations a colour chain uses.
MATH = {
    "ADD": lambda a, b, c: a + b,
    "SUBTRACT": lambda a, b, c: a - b,
    "MULTIPLY": lambda a, b, c: a * b,
    "DIVIDE": lambda a, b, c: _safe_div(a, b),
    "MULTIPLY_ADD": lambda a, b, c: a * b + c,
    "POWER": lambda a, b, c: _safe_pow(a, b),
    "LOGARITHM": lambda a, b, c: _safe_log(a, b),
    "SQRT": lambda a, b, c: np.sqrt(np.maximum(a, 0.0)),
    "ABSOLUTE": lambda a, b, c: np.abs(a),
    "EXPONENT": lambda a, b, c: np.exp(a),
    "MINIMUM": lambda a, b, c: np.minimum(a, b),
    "MAXIMUM": lambda a, b, c: np.maximum(a, b),
    "LESS_THAN": lambda a, b, c: (a < b).astype(np.float32),
    "GREATER_THAN": lambda a, b, c: (a > b).astype(np.float32),
    "SIGN": lambda a, b, c: np.sign(a),
    "ROUND": lambda a, b, c: np.floor(a + 0.5),
    "FLOOR": lambda a, b, c: np.floor(a),
    "CEIL": lambda a, b, c: np.ceil(a),
    "TRUNC": lambda a, b, c: np.trunc(a),
    "FRACT": lambda a, b, c: a - np.floor(a),
    "MODULO": lambda a, b, c: _safe_mod(a, b),
    "SINE": lambda a, b, c: np.sin(a),
    "COSINE": lambda a, b, c: np.cos(a),
}


def _math_eval(a, b, c, operation: str, use_clamp: bool):
    out = MATH[operation](a, b, c)
    return np.clip(out, 0.0, 1.0) if use_clamp else out


def _clamp_eval(value, lo, hi, clamp_type: str):
    if clamp_type == "RANGE":
        lo, hi = np.minimum(lo, hi), np.maximum(lo, hi)
    return np.minimum(np.maximum(value, lo), hi)


def _map_range_eval(value, from_min, from_max, to_min, to_max, clamp: bool):
    span = from_max - from_min
    factor = np.where(span != 0.0, (value - from_min) / np.where(span != 0.0, span, 1.0), 0.0)
    out = to_min + factor * (to_max - to_min)
    if clamp:
        out = np.where(to_min > to_max, np.clip(out, to_max, to_min), np.clip(out, to_min, to_max))
    return out


OPS = {
    "to_value": lambda color: np.asarray(color) @ LUMINANCE,
    "average": lambda vector: np.sum(np.asarray(vector, dtype=np.float32), axis=-1) * np.float32(1.0 / 3.0),
    "to_color": lambda value: np.repeat(_c(value), 3, axis=-1),
    "mix": _mix_color,
    "mix_value": _mix_value,
    "hsv": _hsv_node,
    "invert": lambda fac, color: _lerp(color, 1.0 - color, _c(fac)),
    "gamma": _gamma,
    "bright_contrast": _bright_contrast,
    "ramp": _ramp_eval,
    "curves": _curves_eval,
    "separate": _separate_eval,
    "combine": _combine_eval,
    "math": _math_eval,
    "clamp": _clamp_eval,
    "map_range": _map_range_eval,
}
