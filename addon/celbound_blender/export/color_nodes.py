"""A Base Color's (or an Alpha's, an emission's) node chain evaluated as Cycles evaluates it: a branch of
constants (RGB, Value, Mix, Hue/Saturation/Value, Color Ramp, Math, ...) folds to one colour, and per-texel
operations over one Image Texture are applied to that image's pixels (a baked texture) — or over one colour
attribute, to the mesh's corner colours — so an image darkened, tinted, ramped or mixed with a colour
renders as Blender shows it.

:func:`compile_color` turns the link into an :class:`Expr` (or says which node it cannot follow); :func:`bake`
evaluates it over an image's texels (or over nothing, for a constant). The formulas are Cycles'
(:mod:`.color_math`); Color Ramps and RGB Curves go through 256-entry tables of Blender's own curves, as
Cycles' do. Applying an operation to the texels before the texture is filtered differs from applying it to the
filtered colour only where the operation is not linear and the filter blends two texels (Linear
interpolation, at texel edges)."""

from __future__ import annotations

import dataclasses
import hashlib
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass, field
from typing import Any, Callable, Iterator

import numpy as np

from .. import compat
from .color_math import BLENDS, MATH, OPS, TABLE_SIZE
from .node_tree import live_link

_MAX_DEPTH = 64


@dataclass(frozen=True)
class ObjectInfo:
    """What an Object Info node gives for one object: its colour (Object › Viewport Display, RGBA), Cycles'
    random number (the depsgraph instance's ``random_id`` over 2³² − 1), its pass index and location."""

    color: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0)
    random: float = 0.0
    index: int = 0
    location: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def only(self, fields: tuple[str, ...]) -> "ObjectInfo":
        """This object's values of ``fields``, the defaults for the others: objects that agree on what a
        material reads share its export."""
        return dataclasses.replace(ObjectInfo(), **{f: getattr(self, f) for f in fields})

    @staticmethod
    def of(instance: Any) -> "ObjectInfo":
        """Of a depsgraph object instance (``depsgraph.object_instances``). Cycles' random id: an instance's
        own (``random_id``), else a hash of the object's name."""
        ob = instance.object
        if instance.is_instance:
            random_id = int(instance.random_id) & 0xFFFFFFFF
        else:
            random_id = _lookup3_2(_name_hash(ob.name), 0)
        location = tuple(float(x) for x in instance.matrix_world.translation)
        random = float(np.float32(random_id) * np.float32(1.0 / 0xFFFFFFFF))  # as Cycles, in float
        color = tuple(float(c) for c in ob.color)
        return ObjectInfo(color, random, int(ob.pass_index), location)  # type: ignore[arg-type]


def _name_hash(name: str) -> int:
    """Cycles' string hash of an object's name: h · 37 + each byte of its UTF-8, modulo 2³² (the bytes
    unsigned, as Blender builds it: checked against Cycles on names with non-ASCII letters)."""
    h = 0
    for byte in name.encode("utf-8"):
        h = (h * 37 + byte) & 0xFFFFFFFF
    return h


def _lookup3_2(x: int, y: int) -> int:
    """Bob Jenkins' lookup3 hash of two 32-bit words (its "final" mix), as Cycles' hash_uint2."""

    def rot(v: int, k: int) -> int:
        return ((v << k) | (v >> (32 - k))) & 0xFFFFFFFF

    def step(v: int, w: int, k: int) -> int:  # v ^= w; v -= rot(w, k)
        return ((v ^ w) - rot(w, k)) & 0xFFFFFFFF

    a = b = c = (0xDEADBEEF + (2 << 2) + 13) & 0xFFFFFFFF
    a, b = (a + x) & 0xFFFFFFFF, (b + y) & 0xFFFFFFFF
    c = step(c, b, 14)
    a = step(a, c, 11)
    b = step(b, a, 25)
    c = step(c, b, 16)
    a = step(a, c, 4)
    b = step(b, a, 14)
    return step(c, b, 24)


@dataclass
class _ObjectContext:
    info: ObjectInfo
    read: set[str] = field(default_factory=set)  # the ObjectInfo fields that chains compiled in it read


_OBJECT: ContextVar[_ObjectContext | None] = ContextVar("celbound_object_info", default=None)


@contextmanager
def for_object(info: ObjectInfo | None) -> Iterator[_ObjectContext]:
    """Chains compiled inside read ``info`` through Object Info nodes (the defaults where it is None); the
    context's ``read`` says afterwards which of its fields they read (the material then depends on those)."""
    context = _ObjectContext(info or ObjectInfo())
    token = _OBJECT.set(context)
    try:
        yield context
    finally:
        _OBJECT.reset(token)


class NotFollowed(Exception):
    """The chain holds a node (or a set-up) the evaluation does not follow; the message names it."""


@dataclass(frozen=True, eq=False, repr=False)
class Expr:
    """One operation of a chain: ``op`` (a name of :data:`.color_math.OPS`) over ``args`` with constant
    ``params``. Leaves: ``const`` (params: the value, a float or an RGB triple), ``source_color`` and
    ``source_alpha`` (the chain's one image's texels, or one colour attribute's corner colours). ``kind`` is
    "color" (RGB) or "value" (a float); vectors travel as colours.

    A chain is a graph: one node's output may feed several inputs. So what a walk of the whole tree would
    give is worked out once per operation, from its arguments', when it is made: ``digest`` (equal chains
    have equal digests, which stand for them in keys, equality, hashing and repr) and ``constant``."""

    op: str
    kind: str
    args: tuple["Expr", ...] = ()
    params: tuple = ()
    digest: str = field(init=False)
    constant: bool = field(init=False)  # no source leaf below it

    def __post_init__(self) -> None:
        content = repr((self.op, self.kind, self.params, tuple(a.digest for a in self.args))).encode()
        object.__setattr__(self, "digest", hashlib.blake2b(content, digest_size=16).hexdigest())
        leafless = not self.op.startswith("source") and all(a.constant for a in self.args)
        object.__setattr__(self, "constant", self.op == "const" or leafless)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Expr) and other.digest == self.digest

    def __hash__(self) -> int:
        return hash(self.digest)

    def __repr__(self) -> str:
        return f"Expr({self.op}, {self.digest})"


def const(value: Any, kind: str) -> Expr:
    if kind == "value":
        return Expr("const", "value", params=(float(np.ravel(value)[0]),))
    v = np.ravel(np.asarray(value, dtype=np.float64))
    rgb = (v[0], v[0], v[0]) if v.size == 1 else tuple(v[:3])
    return Expr("const", "color", params=tuple(float(x) for x in rgb))


@dataclass
class ColorChain:
    """A compiled Base Color (or Alpha): the expression, and what its ``source_*`` leaves read: an Image
    Texture node's texels, or a colour attribute's corner colours (``attribute``: its name, "" the render
    colour). Both None for a constant."""

    expr: Expr
    image_node: Any = None
    attribute: str | None = None

    @property
    def source(self) -> tuple | None:
        """What the chain reads: ("image", its key), ("attribute", its name), or None (a constant)."""
        if self.image_node is not None:
            return ("image", image_key(self.image_node))
        return ("attribute", self.attribute) if self.attribute is not None else None

    @property
    def is_plain(self) -> bool:
        """The source's colour (or alpha) as it is (nothing to bake)."""
        return self.expr.op in ("source_color", "source_alpha")

    @staticmethod
    def alpha_of(image_node: Any) -> "ColorChain":
        """An Image Texture's alpha as it is."""
        return ColorChain(Expr("source_alpha", "value"), image_node)

    def key(self) -> str:
        return self.expr.digest


# ------------------------------------------------------------------------------------------- compiling
class _Compiler:
    def __init__(self) -> None:
        self.image_node: Any = None
        self.attribute: str | None = None
        self.source: tuple | None = None  # ("image", image_key) or ("attribute", name): one per chain
        # Each (node, output, group path) compiled once: an output that feeds several inputs downstream
        # (Separate into Combine, one mask into Fac and B) would otherwise be compiled once per path, which
        # grows exponentially with the depth of such sharing.
        self._outputs: dict[tuple, Expr] = {}

    def read(self, source: tuple, socket: Any) -> Expr:
        if self.source is not None and source != self.source:
            raise NotFollowed("two images or colour attributes in one chain")
        self.source = source
        return Expr("source_alpha", "value") if socket.name == "Alpha" else Expr("source_color", "color")

    def output(self, node: Any, socket: Any, groups: tuple, depth: int) -> Expr:
        """The value of ``node``'s output ``socket`` (as its own kind)."""
        key = (_identity(node), socket.identifier, tuple(_identity(g) for g in groups))
        found = self._outputs.get(key)
        if found is None:
            found = self._outputs[key] = self._compile_output(node, socket, groups, depth)
        return found

    def _compile_output(self, node: Any, socket: Any, groups: tuple, depth: int) -> Expr:
        if depth > _MAX_DEPTH:
            raise NotFollowed("a chain of more than 64 nodes")
        kind = _kind(socket)
        if getattr(node, "mute", False):
            for link in getattr(node, "internal_links", ()):
                if link.to_socket.identifier == socket.identifier:
                    return convert(self.input(link.from_socket, groups, depth + 1), kind)
            return const(0.0, kind)
        t = node.type
        handler = _NODES.get(t)
        if handler is not None:
            return handler(self, node, socket, groups, depth + 1)
        if t == "GROUP":
            return self.group_output(node, socket, groups, depth + 1)
        if t == "GROUP_INPUT":
            if not groups:
                raise NotFollowed("a Group Input outside a group")
            inner = _by_identifier(groups[-1].inputs, socket.identifier)
            if inner is None:
                raise NotFollowed(f"the group input {socket.name!r}")
            return convert(self.input(inner, groups[:-1], depth + 1), kind)
        if t == "VERTEX_COLOR" or (
            t == "ATTRIBUTE" and getattr(node, "attribute_type", "GEOMETRY") == "GEOMETRY"
        ):
            if socket.name not in ("Color", "Vector"):
                raise NotFollowed(f"{node.bl_label}'s {socket.name}")
            name = str(getattr(node, "layer_name", "") if t == "VERTEX_COLOR" else node.attribute_name)
            self.attribute = name
            return self.read(("attribute", name), socket)
        raise NotFollowed(node.bl_label or t)

    def input(self, socket: Any, groups: tuple, depth: int) -> Expr:
        """The value an input socket receives: its link's, converted to its kind, else its own value."""
        kind = _kind(socket)
        if socket.is_linked:
            link = live_link(socket.links[0])
            if link is not None:
                if link.from_node.type == "REROUTE":
                    if link.from_node.inputs[0].is_linked:
                        raise NotFollowed("a chain of more than 64 Reroutes")
                    return const(0.0, kind)  # a Reroute fed by nothing
                vector = getattr(link.from_socket, "type", "") == "VECTOR"
                return convert(self.output(link.from_node, link.from_socket, groups, depth), kind, vector)
        if not hasattr(socket, "default_value"):
            raise NotFollowed(f"the unlinked {socket.name!r} input")
        return const(socket.default_value, kind)

    def group_output(self, node: Any, socket: Any, groups: tuple, depth: int) -> Expr:
        tree = node.node_tree
        if tree is None:
            return const(0.0, _kind(socket))
        outputs = [n for n in tree.nodes if n.type == "GROUP_OUTPUT"]
        outputs.sort(key=lambda n: not getattr(n, "is_active_output", False))
        if not outputs:
            return const(0.0, _kind(socket))
        inner = _by_identifier(outputs[0].inputs, socket.identifier)
        if inner is None:
            raise NotFollowed(f"the group output {socket.name!r} of {tree.name!r}")
        return convert(self.input(inner, (*groups, node), depth), _kind(socket))

    def image(self, node: Any, socket: Any, groups: tuple, depth: int) -> Expr:
        if node.image is None:  # Cycles' missing image: magenta, opaque
            return const((1.0, 0.0, 1.0), "color") if socket.name == "Color" else const(1.0, "value")
        expr = self.read(("image", image_key(node)), socket)
        self.image_node = self.image_node or node
        return expr


def _identity(node: Any) -> int:
    """The node itself, whichever Python object bpy hands out for it."""
    return node.as_pointer() if hasattr(node, "as_pointer") else id(node)


def _by_identifier(sockets: Any, identifier: str) -> Any:
    return next((s for s in sockets if s.identifier == identifier), None)


def _kind(socket: Any) -> str:
    return "value" if socket.type in ("VALUE", "INT", "BOOLEAN") else "color"


def convert(e: Expr, kind: str, vector: bool = False) -> Expr:
    """Blender's implicit conversion between sockets: a colour to a value by its luminance, a ``vector`` (a
    vector socket's value, which travels as a colour) by the mean of its components, a value to a grey."""
    if e.kind == kind:
        return e
    if kind == "value":
        op = "average" if vector else "to_value"
        return (
            const(evaluate(Expr(op, "value", (e,)), None), "value")
            if e.op == "const"
            else Expr(op, kind, (e,))
        )
    return const(e.params[0], "color") if e.op == "const" else Expr("to_color", kind, (e,))


def _inputs(c: _Compiler, node: Any, names: tuple[str, ...], groups: tuple, depth: int) -> tuple[Expr, ...]:
    return tuple(c.input(node.inputs[n], groups, depth) for n in names)


def _fold(e: Expr) -> Expr:
    """A constant expression as its value (so equal colours give equal keys)."""
    if e.op == "const" or not e.constant:
        return e
    return const(evaluate(e, None), e.kind)


def _simple(op: str, kind: str, names: tuple[str, ...], params: Any = None):
    def handler(c: _Compiler, node: Any, socket: Any, groups: tuple, depth: int) -> Expr:
        p = params(node) if params is not None else ()
        return _fold(Expr(op, kind, _inputs(c, node, names, groups, depth), p))

    return handler


def _rgb(c: _Compiler, node: Any, socket: Any, groups: tuple, depth: int) -> Expr:
    return const(node.outputs[0].default_value, _kind(node.outputs[0]))


def _object_info(c: _Compiler, node: Any, socket: Any, groups: tuple, depth: int) -> Expr:
    """An Object Info node: a constant for the object being exported (:func:`for_object`)."""
    context = _OBJECT.get()
    info = context.info if context is not None else ObjectInfo()
    values = {
        "Color": ("color", info.color[:3]),
        "Alpha": ("color", info.color[3]),
        "Random": ("random", info.random),
        "Object Index": ("index", float(info.index)),
        "Location": ("location", info.location),
    }
    if socket.name not in values:
        raise NotFollowed(f"Object Info's {socket.name}")
    name, value = values[socket.name]
    if context is not None:
        context.read.add(name)
    return const(value, _kind(socket))


def _mix(c: _Compiler, node: Any, socket: Any, groups: tuple, depth: int) -> Expr:
    mix = compat.mix_sockets(node)
    if mix is None:
        raise NotFollowed(f"a {getattr(node, 'data_type', '')} Mix")
    data, blend, fac, a, b, clamp_factor, clamp_result = mix
    args = (c.input(fac, groups, depth), c.input(a, groups, depth), c.input(b, groups, depth))
    if data == "FLOAT":
        return _fold(Expr("mix_value", "value", args, (clamp_factor,)))
    if blend not in BLENDS:
        raise NotFollowed(f"a Mix in {blend} mode")
    return _fold(Expr("mix", "color", args, (blend, clamp_factor, clamp_result)))


def _ramp(c: _Compiler, node: Any, socket: Any, groups: tuple, depth: int) -> Expr:
    ramp = node.color_ramp
    if ramp.color_mode != "RGB":
        raise NotFollowed(f"a Color Ramp in {ramp.color_mode} mode")
    table = _ramp_table(ramp)
    (fac,) = _inputs(c, node, ("Fac",), groups, depth)
    alpha = socket.name == "Alpha"
    return _fold(
        Expr("ramp", "value" if alpha else "color", (fac,), (ramp.interpolation == "CONSTANT", alpha, table))
    )


# A Color Ramp's stops (or RGB Curves' points) -> its table: every object's export reads it.
_TABLES: dict[tuple, tuple] = {}


def _kept_table(key: tuple, make: Callable[[], tuple]) -> tuple:
    """The table kept for ``key``, made by ``make`` the first time (at most 256 kept)."""
    table = _TABLES.get(key)
    if table is None:
        if len(_TABLES) >= 256:
            _TABLES.clear()
        table = _TABLES[key] = make()
    return table


def _ramp_table(ramp: Any) -> tuple:
    """A Color Ramp's table from Blender's own ``evaluate`` (:func:`_table_points`), kept by what it depends on."""
    stops = tuple((float(e.position), tuple(float(x) for x in e.color)) for e in ramp.elements)
    key = (ramp.interpolation, ramp.color_mode, getattr(ramp, "hue_interpolation", ""), stops)
    return _kept_table(
        key, lambda: tuple(tuple(float(x) for x in ramp.evaluate(x)) for x in _table_points(0.0, 1.0))
    )


def _table_points(lo: float, hi: float) -> list[float]:
    """Where Cycles tabulates a Color Ramp (over [0, 1]) or RGB Curves (over their points' x range): at
    TABLE_SIZE + 1 points, i / TABLE_SIZE of the way (colorramp_to_array, curvemapping_color_to_array)."""
    return [lo + i / TABLE_SIZE * (hi - lo) for i in range(TABLE_SIZE + 1)]


def _curves_table(mapping: Any, lo: float, hi: float) -> tuple:
    """RGB Curves' table over [lo, hi] from Blender's own ``evaluate`` (each channel's curve after the
    combined one), kept by what it depends on: the curves' points and handles, and the clipping."""
    curves = tuple(
        tuple((float(p.location[0]), float(p.location[1]), p.handle_type) for p in curve.points)
        for curve in mapping.curves
    )
    clip = tuple(
        getattr(mapping, a, None)
        for a in ("use_clip", "clip_min_x", "clip_min_y", "clip_max_x", "clip_max_y")
    )
    key = ("curves", lo, hi, getattr(mapping, "extend", ""), clip, curves)
    combined = mapping.curves[3]
    return _kept_table(
        key,
        lambda: tuple(
            tuple(float(mapping.evaluate(mapping.curves[k], mapping.evaluate(combined, x))) for k in range(3))
            for x in _table_points(lo, hi)
        ),
    )


def _curves(c: _Compiler, node: Any, socket: Any, groups: tuple, depth: int) -> Expr:
    """RGB Curves as Cycles bakes them: each channel's curve after the combined one, tabulated over the
    curves' points' x range, extrapolated beyond it where the mapping's extend is Extrapolated."""
    mapping = node.mapping
    mapping.initialize()
    xs = [p.location[0] for curve in mapping.curves for p in (curve.points[0], curve.points[-1])]
    lo, hi = min(xs), max(xs)
    table = _curves_table(mapping, lo, hi)
    fac, color = _inputs(c, node, ("Fac", "Color"), groups, depth)
    extrapolate = getattr(mapping, "extend", "EXTRAPOLATED") == "EXTRAPOLATED"
    return _fold(Expr("curves", "color", (fac, color), (lo, hi, extrapolate, table)))


def _separate(c: _Compiler, node: Any, socket: Any, groups: tuple, depth: int) -> Expr:
    mode = getattr(node, "mode", "HSV" if node.type == "SEPHSV" else "RGB")
    if mode not in ("RGB", "HSV"):
        raise NotFollowed(f"a Separate Color in {mode} mode")
    channel = [s.identifier for s in node.outputs].index(socket.identifier)
    (color,) = _inputs(c, node, (node.inputs[0].identifier,), groups, depth)
    return _fold(Expr("separate", "value", (color,), (mode, channel)))


def _combine(c: _Compiler, node: Any, socket: Any, groups: tuple, depth: int) -> Expr:
    mode = getattr(node, "mode", "HSV" if node.type == "COMBHSV" else "RGB")
    if mode not in ("RGB", "HSV"):
        raise NotFollowed(f"a Combine Color in {mode} mode")
    names = tuple(s.identifier for s in node.inputs)[:3]
    return _fold(Expr("combine", "color", _inputs(c, node, names, groups, depth), (mode,)))


def _math(c: _Compiler, node: Any, socket: Any, groups: tuple, depth: int) -> Expr:
    if node.operation not in MATH:
        raise NotFollowed(f"a Math node's {node.operation}")
    args = tuple(c.input(s, groups, depth) for s in list(node.inputs)[:3])
    return _fold(Expr("math", "value", args, (node.operation, bool(node.use_clamp))))


def _clamp(c: _Compiler, node: Any, socket: Any, groups: tuple, depth: int) -> Expr:
    args = _inputs(c, node, ("Value", "Min", "Max"), groups, depth)
    return _fold(Expr("clamp", "value", args, (node.clamp_type,)))


def _map_range(c: _Compiler, node: Any, socket: Any, groups: tuple, depth: int) -> Expr:
    if node.data_type != "FLOAT" or node.interpolation_type != "LINEAR":
        raise NotFollowed(f"a {node.data_type} {node.interpolation_type} Map Range")
    args = tuple(c.input(node.inputs[i], groups, depth) for i in range(5))
    return _fold(Expr("map_range", "value", args, (bool(node.clamp),)))


def _light_falloff(c: _Compiler, node: Any, socket: Any, groups: tuple, depth: int) -> Expr:
    """A Light Falloff's Quadratic output is its Strength where its Smooth is 0 (Cycles'
    svm_node_light_falloff: the light's own inverse-square falloff, nothing added); Linear and Constant
    scale it by the distance, and Smooth by one depending on it: not followed."""
    if socket.identifier != "Quadratic":
        raise NotFollowed(f"a Light Falloff's {socket.name} output")
    smooth = c.input(node.inputs["Smooth"], groups, depth)
    if not (smooth.constant and float(np.max(evaluate(smooth, None))) <= 0.0):
        raise NotFollowed("a Light Falloff's Smooth")
    return convert(c.input(node.inputs["Strength"], groups, depth), _kind(socket))


_NODES = {
    "LIGHT_FALLOFF": _light_falloff,
    "RGB": _rgb,
    "VALUE": _rgb,
    "OBJECT_INFO": _object_info,
    "TEX_IMAGE": _Compiler.image,
    "MIX": _mix,
    "MIX_RGB": _mix,
    "HUE_SAT": _simple("hsv", "color", ("Hue", "Saturation", "Value", "Fac", "Color")),
    "INVERT": _simple("invert", "color", ("Fac", "Color")),
    "GAMMA": _simple("gamma", "color", ("Color", "Gamma")),
    "BRIGHTCONTRAST": _simple("bright_contrast", "color", ("Color", "Bright", "Contrast")),
    "RGBTOBW": _simple("to_value", "value", ("Color",)),
    "VALTORGB": _ramp,
    "CURVE_RGB": _curves,
    "SEPARATE_COLOR": _separate,
    "SEPRGB": _separate,
    "SEPHSV": _separate,
    "COMBINE_COLOR": _combine,
    "COMBRGB": _combine,
    "COMBHSV": _combine,
    "MATH": _math,
    "CLAMP": _clamp,
    "MAP_RANGE": _map_range,
}


def image_key(node: Any) -> tuple:
    """What an Image Texture node reads: its image, coordinates and sampling (equal keys, equal texels)."""
    from .material import texture_sampling
    from .texture_coordinates import texture_coordinates

    return (node.image.name_full, repr(texture_coordinates(node)[:2]), texture_sampling(node))


def _compile(socket: Any, kind: str) -> ColorChain:
    c = _Compiler()
    expr = convert(c.input(socket, (), 0), kind)
    if expr.constant:
        return ColorChain(expr)
    return ColorChain(expr, c.image_node, c.attribute)


def compile_color(socket: Any) -> ColorChain:
    """The chain that feeds a colour input socket (a BSDF's Base Color). Raises :class:`NotFollowed`."""
    return _compile(socket, "color")


def compile_value(socket: Any) -> ColorChain:
    """The chain that feeds a value input socket (a Mix Shader's factor)."""
    return _compile(socket, "value")


def compile_alpha(socket: Any) -> ColorChain:
    """The chain that feeds a value input socket that makes an alpha (a BSDF's Alpha, a Mix Shader's factor):
    constant, or over one image (the texture carries the alpha; corner colours do not)."""
    chain = _compile(socket, "value")
    if chain.attribute is not None:
        raise NotFollowed("a colour attribute (the mesh's colours carry no alpha)")
    return chain


def constant_of(socket: Any) -> np.ndarray | None:
    """The value an input socket receives where that is one constant (its own value, or a chain of RGB,
    Value, Math, Mix, ... nodes folded): float32, (3,) for colours, () for values; None where the chain
    varies (an image) or holds a node the evaluation does not follow."""
    try:
        chain = _compile(socket, _kind(socket))
    except NotFollowed:
        return None
    return evaluate(chain.expr, None) if chain.expr.constant else None


def socket_value(socket: Any, folded: np.ndarray | None = None) -> np.ndarray:
    """A socket's value, float64 and at least 1-d: its chain's where that folds to a constant
    (:func:`constant_of`; ``folded``, where the caller has it), else its own unlinked value."""
    if folded is None and getattr(socket, "is_linked", False):
        folded = constant_of(socket)
    return np.atleast_1d(np.asarray(socket.default_value if folded is None else folded, dtype=np.float64))


def value_chain(value: float) -> ColorChain:
    return ColorChain(const(value, "value"))


def combine(op: str, chains: list[ColorChain], params: tuple, kind: str = "value") -> ColorChain:
    """An operation (``op`` of :data:`OPS`, giving ``kind``) over chains, which must read one image or
    attribute at most (else :class:`NotFollowed`)."""
    sources = {c.source: c for c in chains if c.source is not None}
    if len(sources) > 1:
        raise NotFollowed("two images or colour attributes in one chain")
    expr = _fold(Expr(op, kind, tuple(c.expr for c in chains), params))
    if expr.constant or not sources:
        return ColorChain(expr)
    read = next(iter(sources.values()))
    return ColorChain(expr, read.image_node, read.attribute)


def weighted_sum(terms: list[tuple[float, ColorChain]], constant: Any) -> ColorChain:
    """constant + Σ weight · chain (colours; raises :class:`NotFollowed` for two images)."""
    total = ColorChain(const(constant, "color"))
    for weight, chain in terms:  # a + w b: an Add mix of factor w, unclamped
        total = combine("mix", [value_chain(weight), total, chain], ("ADD", False, False), "color")
    return total


def mixed(fac: ColorChain, a: ColorChain, b: ColorChain) -> ColorChain:
    """(1 − fac) a + fac b, the factor clamped to [0, 1] (a Mix Shader's weights), of values or colours."""
    if a.expr.kind == "color":
        return combine("mix", [fac, a, b], ("MIX", True, False), "color")
    return combine("mix_value", [fac, a, b], (True,))


def summed(a: ColorChain, b: ColorChain) -> ColorChain:
    """a + b, of values or colours."""
    if a.expr.kind == "color":
        return combine("mix", [value_chain(1.0), a, b], ("ADD", False, False), "color")
    return combine("math", [a, b, value_chain(0.0)], ("ADD", False))


def larger(a: ColorChain, b: ColorChain) -> ColorChain:
    """max(a, b) of values."""
    return combine("math", [a, b, value_chain(0.0)], ("MAXIMUM", False))


def normalized(color: ColorChain, weight: ColorChain) -> ColorChain:
    """color / weight (a colour by a value; the colour where the weight is 0)."""
    as_color = combine("to_color", [weight], (), "color")
    return combine("mix", [value_chain(1.0), color, as_color], ("DIVIDE", False, False), "color")


def product_with_complement(a: ColorChain, share: ColorChain) -> ColorChain:
    """a (1 − min(share, 1)): an alpha times what a transparent share lets stay."""
    capped = combine("math", [share, value_chain(1.0), value_chain(0.0)], ("MINIMUM", False))
    kept = combine("math", [value_chain(1.0), capped, value_chain(0.0)], ("SUBTRACT", False))
    return combine("math", [a, kept, value_chain(0.0)], ("MULTIPLY", False))


# ------------------------------------------------------------------------------------------- evaluating
def bake(chain: ColorChain, texels: np.ndarray | None) -> np.ndarray:
    """The chain's colour: (3,) for a constant, else (H, W, 4) over ``texels`` (the image's (H, W, 4) linear
    pixels), their alpha kept. float32; a negative or non-finite channel (a Subtract mix, an overflow) is 0,
    a surface colour being neither."""
    rgb = evaluate(chain.expr, texels)
    rgb = np.maximum(np.nan_to_num(rgb, nan=0.0, posinf=0.0, neginf=0.0), 0.0)
    if texels is None or chain.expr.constant:
        return np.asarray(rgb, dtype=np.float32).reshape(3)
    out = np.empty(texels.shape, dtype=np.float32)
    out[..., :3] = np.broadcast_to(rgb, texels.shape[:-1] + (3,))
    out[..., 3] = texels[..., 3]
    return out


def bake_colors(expr: Expr, colors: np.ndarray) -> np.ndarray:
    """(N, 3) colours (a mesh's corner colours) put through a chain's expression, as :func:`bake`."""
    texels = np.ones((colors.shape[0], 4), dtype=np.float32)
    texels[:, :3] = colors
    return np.ascontiguousarray(bake(ColorChain(expr), texels)[:, :3])


_BAKED: dict[tuple[str, str], tuple[np.ndarray, str]] = {}
_BAKED_BYTES = 256 << 20  # what the kept baked textures may hold


def baked_texture(chain: ColorChain, texture: tuple[np.ndarray, str]) -> tuple[np.ndarray, str]:
    """(pixels, digest) of an image's texture put through the chain. The most recent ones (up to 256 MiB)
    are kept by (image digest, chain), so that exporting a material again (every F12 frame) does not bake it
    again."""
    key = (texture[1], chain.key())
    found = _BAKED.pop(key, None)
    if found is None:
        found = (bake(chain, texture[0]), f"{texture[1]}:{key[1]}")
    _BAKED[key] = found  # the most recent last
    while len(_BAKED) > 1 and sum(pixels.nbytes for pixels, _ in _BAKED.values()) > _BAKED_BYTES:
        del _BAKED[next(iter(_BAKED))]
    return found


def evaluate(e: Expr, texels: np.ndarray | None, done: dict[str, np.ndarray] | None = None) -> np.ndarray:
    """The expression's value: a float32 array of shape () / (3,) for constants, (H, W) / (H, W, 3) over
    the texels. ``done``: the values of the operations evaluated so far (each shared one is evaluated once)."""
    if e.op == "const":
        return np.asarray(e.params[0] if e.kind == "value" else e.params, dtype=np.float32)
    if e.op == "source_color":
        return texels[..., :3]
    if e.op == "source_alpha":
        return texels[..., 3]
    done = {} if done is None else done
    value = done.get(e.digest)
    if value is None:
        args = [evaluate(a, texels, done) for a in e.args]
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            value = done[e.digest] = np.asarray(OPS[e.op](*args, *e.params), dtype=np.float32)
    return value
