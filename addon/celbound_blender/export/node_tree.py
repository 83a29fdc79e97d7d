"""Walking a material's shader nodes: its outputs, the shaders its Surface reaches through Mix and Add
Shaders, and links through Reroute nodes."""

from __future__ import annotations

from typing import Any, Iterator


def material_outputs(tree: Any) -> list[Any]:
    """The tree's Material Output nodes, the active one first."""
    outputs = [n for n in tree.nodes if n.type == "OUTPUT_MATERIAL"]
    outputs.sort(key=lambda n: not getattr(n, "is_active_output", False))
    return outputs


def active_surface(tree: Any) -> Any:
    """The active Material Output's Surface socket where it is linked, else None (other outputs aside)."""
    outputs = material_outputs(tree)
    surface = outputs[0].inputs.get("Surface") if outputs else None
    return surface if surface is not None and surface.is_linked else None


def linked_surfaces(tree: Any) -> Iterator[Any]:
    """The linked Surface sockets of the tree's Material Outputs, the active output's first."""
    for out in material_outputs(tree):
        surface = out.inputs.get("Surface")
        if surface is not None and surface.is_linked:
            yield surface


def linked_volume(tree: Any) -> bool:
    """Whether the tree's active Material Output has something in Volume."""
    outputs = material_outputs(tree)
    volume = outputs[0].inputs.get("Volume") if outputs else None
    return volume is not None and volume.is_linked


def volume_only(tree: Any) -> bool:
    """Whether the tree's Material Outputs have nothing in Surface and something in Volume (a fog box, an
    atmosphere around the scene): Cycles renders no surface there, only the volume inside."""
    return next(linked_surfaces(tree), None) is None and linked_volume(tree)


def surface_shaders(surface: Any) -> Iterator[tuple[Any, float]]:
    """The shader nodes that a linked Surface socket reaches through Mix and Add Shaders, each with its
    weight: a Mix Shader's branches are weighted by its unlinked factor (a linked one counts as 0.5), an Add
    Shader's each get its whole weight; Shader 1's branch comes before Shader 2's. Links are followed through
    Reroutes; a muted link feeds nothing (:func:`feeding_node`). At most 16 deep; branches of no weight are
    left out."""
    stack = [(feeding_node(surface), 1.0, 0)]
    while stack:
        node, weight, depth = stack.pop()
        if node is None or depth > 16 or weight <= 0.0:
            continue
        if node.type == "MIX_SHADER":
            fac = 0.5 if node.inputs[0].is_linked else min(max(float(node.inputs[0].default_value), 0.0), 1.0)
            branches = [(node.inputs[1], 1.0 - fac), (node.inputs[2], fac)]
        elif node.type == "ADD_SHADER":
            branches = [(sock, 1.0) for sock in node.inputs]
        else:
            yield node, weight
            continue
        for sock, w in reversed(branches):  # popped first to last
            if sock.is_linked:
                stack.append((feeding_node(sock), weight * w, depth + 1))


def through_reroutes(link: Any) -> Any:
    """The link that feeds a chain of Reroute nodes (at most 16)."""
    for _ in range(16):
        node = link.from_node
        if node.type != "REROUTE" or not node.inputs[0].is_linked:
            break
        link = node.inputs[0].links[0]
    return link


def live_link(link: Any) -> Any:
    """The link that feeds ``link`` through any Reroutes (at most 64), or None where a link on the way is
    muted or invalid (the socket then takes its own value, as in Cycles). Its node is a Reroute where one is
    fed by nothing, or the chain is longer."""
    for _ in range(64):
        if getattr(link, "is_muted", False) or not getattr(link, "is_valid", True):
            return None
        node = link.from_node
        if node.type != "REROUTE" or not node.inputs[0].is_linked:
            return link
        link = node.inputs[0].links[0]
    return link


def feeding_node(socket: Any) -> Any:
    """The node whose output reaches an input socket through any Reroutes (:func:`live_link`), or None where
    it is unlinked, a link on the way is muted or a Reroute is fed by nothing."""
    link = live_link(socket.links[0]) if socket.is_linked else None
    return None if link is None or link.from_node.type == "REROUTE" else link.from_node


def unrendered_relief(tree: Any, rendered: Any = None) -> list[str]:
    """What gives the surface relief that the toon shading leaves out, each named once: a linked Normal input
    of a shader the active Surface reaches (a Bump or any other node but ``rendered``, the Normal Map that
    the export follows) and a linked Displacement of the active output. Muted links count as unlinked."""
    found: list[str] = []
    surface = active_surface(tree)
    shaders = [node for node, _ in surface_shaders(surface)] if surface is not None else []
    for node in shaders:
        for socket in node.inputs:
            feeding = feeding_node(socket) if socket.name == "Normal" else None
            if feeding is not None and feeding != rendered:
                found.append(f"the Normal of {node.name!r} (from {feeding.name!r})")
    outputs = material_outputs(tree)
    displacement = outputs[0].inputs.get("Displacement") if outputs else None
    if displacement is not None and (feeding := feeding_node(displacement)) is not None:
        found.append(f"the output's Displacement (from {feeding.name!r})")
    return list(dict.fromkeys(found))


def holdout_surface(tree: Any) -> str:
    """How much of the active Material Output's Surface is a Holdout shader (through Mix and Add Shaders,
    :func:`surface_shaders`): "all" where every shader it reaches is one, "some" where one is among others,
    "" where none is (or nothing is linked)."""
    surface = active_surface(tree)
    if surface is None:
        return ""
    kinds = [node.type == "HOLDOUT" for node, _ in surface_shaders(surface)]
    if kinds and all(kinds):
        return "all"
    return "some" if any(kinds) else ""
