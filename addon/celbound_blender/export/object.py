"""Objects: ``depsgraph.object_instances`` → mesh instances (world matrices copied, with Blender's shadow
visibility and ``object.celbound``'s line options) and lights."""

from __future__ import annotations

from typing import Any, Callable

import numpy as np

from .. import compat
from . import light as light_export
from .description import ExportCancelled, ExportError, InstanceData, LightData
from .color_nodes import ObjectInfo
from .material import MaterialTable
from .mesh import CornerLayers
from .node_tree import volume_only

# Object types whose evaluated geometry becomes triangles (non-mesh ones through ``to_mesh``).
GEOMETRY_TYPES = {"MESH", "CURVE", "SURFACE", "FONT", "META"}
CONVERTED_TYPES = GEOMETRY_TYPES - {"MESH"}
# Object types that Cycles draws and Celbound does not: named in the report (as hair is).
NOT_DRAWN = {"POINTCLOUD": "point clouds", "VOLUME": "volumes"}
# A light object whose Ray Visibility › Diffuse is off lights no diffuse surface (Cycles): Celbound, whose
# bands are diffuse light, leaves it out; where it still lights glossy surfaces the report says so.
GLOSSY_ONLY = (
    "its Diffuse ray visibility is off, so it lights nothing here (its glossy light is not rendered)"
)

# progress(objects done, objects in the depsgraph) -> False to stop the export
Progress = Callable[[int, int], bool]
# geometry(evaluated object, its instance, the colour layer its materials read) -> the mesh export or None
# (the sync's IdMap.geometry); raises ExportError for geometry the core cannot take
Geometry = Callable[[Any, Any, "str | None"], Any]


def matrix(m: Any) -> np.ndarray:
    """A 4 × 4 mathutils Matrix as float64 (its rows unpacked: numpy's sequence protocol over a Matrix
    costs five times as much, per instance of a scatter of thousands). Its last row is taken as
    (0, 0, 0, 1), as Cycles takes an object's transform (3 × 4): a script can set any 4 × 4, and the core
    refuses a projective one."""
    return np.array([*m[0], *m[1], *m[2], 0.0, 0.0, 0.0, 1.0], dtype=np.float64).reshape(4, 4)


def export_instances(
    depsgraph: Any,
    geometry: Geometry,
    materials: MaterialTable,
    progress: Progress | None = None,
    warnings: list[str] | None = None,
) -> tuple[list[InstanceData], list[LightData]]:
    """Instances and lights sorted by name and transform, so that the same scene always gives the same
    description (``object_instances`` does not promise an order), and materials numbered in that order.
    ``progress`` (see :func:`.export_depsgraph`) runs after every instance; False raises ExportCancelled.

    An object whose geometry cannot be exported (NaN or infinite vertices) is skipped with a warning naming
    it, as Cycles renders past broken geometry; hair (particle Path hair, Curves objects) is not drawn, with
    one warning."""
    warnings = [] if warnings is None else warnings
    found: list[tuple[str, bytes, str, np.ndarray, list[Any], dict[str, Any]]] = []
    lights: list[LightData] = []
    skipped: dict[str, str] = {}
    skipped_lights: dict[str, str] = {}
    layer_problems: dict[str, str] = {}
    hair: set[str] = set()
    catchers: set[str] = set()  # Cycles' shadow catchers: drawn as the objects they are
    no_diffuse: set[str] = set()  # Ray Visibility › Diffuse off: still seen by the bounce
    not_drawn: dict[str, set[str]] = {}
    total = len(depsgraph.objects) if progress is not None else 0
    known_options: dict[int, dict[str, Any]] = {}  # object_options of the instanced objects, by original
    override = getattr(depsgraph.view_layer, "material_override", None)
    light_notes: dict[str, list[str]] = {}
    # (holdout, indirect only, the instancer's (camera, shadow) ray visibility) by object and instancer
    layer_flags: dict[tuple[int, int], tuple[bool, bool, tuple[bool, bool]]] = {}
    converted: set[tuple[int, bytes, str]] = set()  # curves, texts, ... exported (_converted_key)
    fogs: dict[int, bool] = {}  # _volume_only by material
    for done, inst in enumerate(depsgraph.object_instances):
        if progress is not None and not progress(done, max(total, done + 1)):
            raise ExportCancelled("render cancelled during the export")
        ob = inst.object
        if ob.type == "LIGHT":
            if not getattr(ob, "visible_diffuse", True):  # Ray Visibility › Diffuse off: no diffuse light
                if getattr(ob, "visible_glossy", False):
                    light_notes.setdefault(ob.name, [GLOSSY_ONLY])
                continue
            if compat.light_is_portal(ob.data):  # a Cycles portal emits nothing (the world is uniform here)
                continue
            transform = matrix(inst.matrix_world)
            try:
                lights.append(light_export.export_light(ob.data, transform))
            except ExportError as exc:
                skipped_lights.setdefault(ob.name, str(exc))
                continue
            notes = light_export.unfollowed(ob, transform)
            if notes:
                light_notes.setdefault(ob.name, notes)
            continue
        if (ob.type == "CURVES" and _has_curves(ob)) or (not inst.is_instance and _has_path_hair(ob)):
            hair.add(ob.name)
        if ob.type in NOT_DRAWN:
            owner = _owner(inst)
            not_drawn.setdefault(NOT_DRAWN[ob.type], set()).add(owner.name)
        if ob.type not in GEOMETRY_TYPES or not _shows_self(inst):
            continue
        if getattr(ob, "is_shadow_catcher", False):
            catchers.add(ob.name)
        if not getattr(ob, "visible_diffuse", True):
            no_diffuse.add(ob.name)
        elif (
            inst.is_instance and inst.parent is not None and not getattr(inst.parent, "visible_diffuse", True)
        ):
            no_diffuse.add(inst.parent.name)  # an instancer's Diffuse off, as Cycles follows it
        transform = matrix(inst.matrix_world)
        if ob.type in CONVERTED_TYPES:
            converted.add(_converted_key(ob, transform))
        elif _own_converted_geometry(inst, transform, converted):  # exported with its object, through to_mesh
            continue
        slots = [slot.material for slot in ob.material_slots]
        if not slots and ob.type == "MESH":
            slots = list(ob.data.materials)
        if override is not None:  # the view layer's Material Override replaces every slot (Cycles)
            slots = [override] * max(1, len(slots))
        if slots and all(_volume_only(m, fogs) for m in slots):  # a fog box: no surface (Cycles), no volume
            owner = _owner(inst)
            not_drawn.setdefault(FOG, set()).add(owner.name)
            continue
        # Read only where a material reads it (a scatter's thousands of instances mostly need none).
        info = ObjectInfo.of(inst) if any(materials.object_fields(m) for m in slots) else None
        layer, problem = _corner_layers(slots, materials, ob, info)
        if problem is not None:
            layer_problems.setdefault(ob.name, problem)
        try:
            data = geometry(ob, inst, layer)
        except ExportError as exc:
            skipped.setdefault(ob.name, str(exc))
            continue
        if data is None:
            continue
        for note in data.notes:
            _add_problem(layer_problems, ob.name, note)
        name = ob.name if not inst.is_instance else f"{inst.parent.name}/{ob.name}"
        # Read now: an instance's object (geometry nodes instances) may not outlive the iteration.
        options = dict(object_options(ob, inst.is_instance, known_options))
        parent = inst.parent if inst.is_instance else None
        # By original object and instancer (the evaluated ones of instances are temporary).
        flags_key = (ob.original.as_pointer(), 0 if parent is None else parent.original.as_pointer())
        if flags_key not in layer_flags:
            layer_flags[flags_key] = (
                is_holdout(inst, depsgraph.view_layer),
                is_indirect_only(inst, depsgraph.view_layer),
                instancer_visibility(parent),
            )
        options["holdout"], indirect_only, (seen, shadows) = layer_flags[flags_key]
        options["camera_visible"] = options["camera_visible"] and seen
        options["casts_shadows"] = options["casts_shadows"] and shadows
        held = [m for m in slots if m is not None and materials.data(m, info).holdout]
        if held and len(held) == len(slots):  # every slot a Holdout shader: a holdout object, as in Cycles
            options["holdout"] = True
        elif held:
            names = {m.name for m in held}
            partial = (
                f"its Holdout material{'s' if len(names) > 1 else ''} ({_listed(names)}) cannot hold out "
                "part of an object in Celbound (only whole objects): those faces are drawn black"
            )
            _add_problem(layer_problems, ob.name, partial)
        if options["holdout"]:  # a hole, as in Cycles: no lines around it on the film (or on what it hides)
            options["outline"] = False
        if options["camera_visible"] and indirect_only:
            options["camera_visible"] = False
        found.append((name, transform.tobytes(), data.key, transform, slots, options, info))
    found.sort(key=lambda f: (f[0], f[1], f[2]))
    instances = [
        InstanceData(
            mesh=key,
            transform=transform,
            name=name,
            materials=[materials.index(m, info) for m in slots] or [materials.index(None)],
            **options,
        )
        for name, _, key, transform, slots, options, info in found
    ]
    lights.sort(key=lambda li: (li.type, li.transform.tobytes(), li.energy))
    for name in sorted(skipped):
        warnings.append(f"object {name!r} skipped: {skipped[name]}")
    for name in sorted(skipped_lights):
        warnings.append(f"light {name!r} skipped: {skipped_lights[name]}")
    for name in sorted(light_notes):
        warnings.append(f"light {name!r}: " + "; ".join(light_notes[name]))
    for name in sorted(layer_problems):
        warnings.append(f"object {name!r}: {layer_problems[name]}")
    for what, names in [("hair", hair), *sorted(not_drawn.items())]:
        if names:
            warnings.append(f"{what} {'is' if what == 'hair' else 'are'} not drawn ({_listed(names)})")
    if catchers:
        warnings.append(
            f"shadow catchers are drawn as ordinary objects ({_listed(catchers)}): Celbound has no shadow catcher"
        )
    if no_diffuse:
        warnings.append(
            f"Ray Visibility › Diffuse off is not followed ({_listed(no_diffuse)}): "
            "they still reflect light onto other objects"
        )
    return instances, lights


# What the report calls objects whose every material has only a Volume shader.
FOG = "objects whose materials have only a Volume shader (Celbound renders no volumes; Cycles, no surface)"


def _volume_only(material: Any, known: dict[int, bool]) -> bool:
    """Whether a slot's material has only a Volume shader (:func:`.node_tree.volume_only`), by material."""
    if material is None:
        return False
    key = material.as_pointer()
    if key not in known:
        tree = compat.material_node_tree(material)
        known[key] = tree is not None and volume_only(tree)
    return known[key]


def _owner(inst: Any) -> Any:
    """The object a report names for a depsgraph instance: its instancer where it is an instance."""
    return inst.parent if inst.is_instance and inst.parent is not None else inst.object


def _listed(names: set[str]) -> str:
    """The first five names, sorted and quoted, and an ellipsis for the rest."""
    return ", ".join(repr(n) for n in sorted(names)[:5]) + (" …" if len(names) > 5 else "")


def _corner_layers(
    slots: list[Any], materials: MaterialTable, ob: Any, info: ObjectInfo | None = None
) -> tuple[CornerLayers, str | None]:
    """The colour attribute each material slot reads into Base Color and the UV map the object's textures
    read (the first textured material's: a UV Map node's, else the render UV map; one per mesh in the
    core), and what the mesh cannot give: textured materials on different UV maps, a UV map or a colour
    attribute the mesh does not have (the render UV map is used; the missing colours are black)."""
    exports = [materials.data(m, info) for m in slots]
    colors = tuple(d.vertex_color for d in exports)
    chains = tuple(d.vertex_color_chain for d in exports)
    if not any(c is not None for c in colors):
        colors = chains = ()
    elif not any(c is not None for c in chains):
        chains = ()
    textured = [
        d for d in exports if any(x is not None for x in (d.texture, d.emission_texture, d.normal_texture))
    ]
    maps = [d.uv_map for d in textured]
    uv = maps[0] if maps else None
    problems = []
    if len(set(maps)) > 1:
        names = ", ".join(sorted(repr(m or "(render UV map)") for m in set(maps)))
        problems.append(
            f"its materials' textures read different UV maps ({names}); one mesh has one: {uv or '(render UV map)'!r} is used"
        )
    data = getattr(ob, "data", None)
    uv_layers = getattr(data, "uv_layers", None)
    if uv is not None and uv_layers is not None and uv_layers.get(uv) is None:
        problems.append(f"it has no UV map {uv!r}, which a UV Map node names (its render UV map is used)")
    if ob.type == "MESH" and data is not None:
        missing = sorted({c for c in colors if c is not None and compat.color_attribute(data, c) is None})
        if missing:
            names = ", ".join(repr(c) if c else "(a render colour)" for c in missing)
            problems.append(
                f"it has no colour attribute {names}, which its materials read: black, as in Cycles"
            )
    tangents = any(d.normal_texture is not None for d in exports)
    if tangents and ob.type == "MESH" and uv_layers is not None and len(uv_layers) == 0:
        problems.append("it has no UV map, so its materials' normal maps have no tangents: not rendered")
    return CornerLayers(colors, uv, chains, tangents), "; ".join(problems) or None


def object_options(
    ob: Any, instance: bool = False, known: dict[int, dict[str, Any]] | None = None
) -> dict[str, Any]:
    """What an object adds to its instances (:class:`InstanceData`'s fields): Blender's camera and shadow ray
    visibility (``visible_camera``, ``visible_shadow``, from 3.0 on) and ``object.celbound``'s lines. An
    instance's (``instance``) are its original object's, read once per original into ``known``: reading the
    Celbound properties of the temporary object Blender makes for each geometry-nodes or particle instance
    leaks two memory blocks an instance (Blender 3.4 and 4.5), every render and viewport sync."""
    if instance:
        original = getattr(ob, "original", ob)
        key = original.as_pointer()
        if known is not None and key in known:
            return known[key]
        options = object_options(original)
        if known is not None:
            known[key] = options
        return options
    lines = ob.celbound
    return {
        "casts_shadows": bool(getattr(ob, "visible_shadow", True)),
        "camera_visible": bool(getattr(ob, "visible_camera", True)),
        "outline": bool(lines.outline),
        "outline_width": float(lines.outline_width),
        "outline_color": tuple(lines.outline_color) if lines.use_outline_color else None,
    }


def instancer_visibility(parent: Any) -> tuple[bool, bool]:
    """(camera, shadow) ray visibility of an instance's instancer (``None``: not an instance). Cycles shows
    an instance only to the rays that both its object and its instancer (a collection instance, a particle
    emitter, a geometry-nodes object) are visible to."""
    if parent is None:
        return True, True
    return bool(getattr(parent, "visible_camera", True)), bool(getattr(parent, "visible_shadow", True))


def is_holdout(inst: Any, view_layer: Any) -> bool:
    """A holdout object (``Object.is_holdout``, 3.0+) or one in a holdout collection of the view layer
    (``Object.holdout_get``); an instance is one where its instancer is (Cycles: ``b_parent.holdout_get``):
    a scatter source kept in a holdout collection, or holding out itself, does not hold out its instances."""
    return _layer_flag(inst, view_layer, "is_holdout", "holdout_get")


def is_indirect_only(inst: Any, view_layer: Any) -> bool:
    """An object in an Indirect Only collection of the view layer (``Object.indirect_only_get``): Cycles
    hides it from the camera and keeps its shadows and bounce light, as ``visible_camera`` off does. An
    instance follows its instancer only, as for holdouts."""
    return _layer_flag(inst, view_layer, None, "indirect_only_get")


def _layer_flag(inst: Any, view_layer: Any, own: str | None, getter: str) -> bool:
    """Whether the instance's object, or for an instance its instancer, has the flag ``own`` or the view
    layer's collection flag that the Object method ``getter`` reports."""
    ob = inst.parent if inst.is_instance and inst.parent is not None else inst.object
    if own is not None and getattr(ob, own, False):
        return True
    try:  # the original object: the evaluated one does not know its collections' layer flags
        return bool(getattr(getattr(ob, "original", ob), getter)(view_layer=view_layer))
    except (AttributeError, TypeError, RuntimeError):
        return False


def _has_curves(ob: Any) -> bool:
    """Whether an evaluated Curves (hair) object still has curves: geometry nodes may have turned them all
    into a mesh (Curve to Mesh: toon hair tubes or cards), which is drawn as the object's mesh instance."""
    return len(getattr(getattr(ob, "data", None), "curves", ())) > 0


def _has_path_hair(ob: Any) -> bool:
    """Whether an object has a particle hair system that renders as strands (Render As: Path)."""
    for system in getattr(ob, "particle_systems", ()):
        settings = system.settings
        if settings.type == "HAIR" and settings.render_type == "PATH":
            return True
    return False


def _converted_key(ob: Any, transform: np.ndarray) -> tuple[int, bytes, str]:
    """What a curve's, text's or surface's own mesh shares with the object: its original, its world matrix
    and the name of its data (Blender names the evaluated mesh after the curve's data). A metaball's mesh
    is named otherwise, but a metaball has no geometry nodes: its original and matrix tell its mesh."""
    data = getattr(ob, "data", None)
    name = "" if data is None or ob.original.type == "META" else data.name
    return (ob.original.as_pointer(), transform.tobytes(), name)


def _own_converted_geometry(inst: Any, transform: np.ndarray, converted: set[tuple[int, bytes, str]]) -> bool:
    """The mesh instance that carries a curve's, text's, surface's or metaball's own evaluated geometry:
    Blender (3.0+) yields it after the object itself (in a collection instance, after the object's instance
    there), which is exported already, through ``to_mesh``. Geometry-nodes instances on a curve are
    instances of the curve too, but each of its own mesh (and mostly elsewhere): they are drawn."""
    if not inst.is_instance or inst.object.type != "MESH":
        return False
    original = inst.object.original
    if original is None or original.type not in CONVERTED_TYPES:
        return False
    return _converted_key(inst.object, transform) in converted


def _shows_self(inst: Any) -> bool:
    """False for a particle emitter whose Show Emitter is off for renders (``show_instancer_for_render``);
    the depsgraph's ``show_self`` says it for instancers, the object's flag for emitters of particles."""
    if not getattr(inst, "show_self", True):
        return False
    ob = inst.object
    if not inst.is_instance and len(getattr(ob, "particle_systems", ())):
        return bool(getattr(ob, "show_instancer_for_render", True))
    return True


def _add_problem(problems: dict[str, str], name: str, problem: str) -> None:
    """Adds ``problem`` to the object's warning (said once however many of its instances have it)."""
    known = problems.get(name)
    if known is None or problem not in known:
        problems[name] = problem if known is None else f"{known}; {problem}"
