"""The native code's layout (docs/architecture.md, "The parts"): no part includes a header of a part above
it, and no file is longer than ~400 lines unless its first lines say why."""

from __future__ import annotations

import re
from pathlib import Path

NATIVE = Path(__file__).resolve().parents[2] / "native"

# The parts from the bottom up; a file may include headers of its own part and of the parts below.
PARTS = [
    "base",
    "geometry",
    "accel",
    "scene",
    "bounds",
    "lighting",
    "indirect",
    "shade",
    "prune",
    "lines",
    "raster",
    "render",
]

# The public headers (native/include/celbound) and the part each belongs to.
PUBLIC = {
    "errors.hpp": "base",
    "poll.hpp": "base",
    "pixel_buffer.hpp": "base",
    "geometry.hpp": "geometry",
    "cone.hpp": "geometry",
    "hit_order.hpp": "geometry",
    "settings.hpp": "geometry",
    "bvh.hpp": "accel",
    "wide_bvh.hpp": "accel",
    "camera.hpp": "scene",
    "light.hpp": "scene",
    "material.hpp": "scene",
    "mesh.hpp": "scene",
    "scene.hpp": "scene",
    "texture.hpp": "scene",
    "frame_caches.hpp": "render",
    "spare_buffers.hpp": "render",
    "render.hpp": "render",
    "tile_progress.hpp": "render",
}

MAX_LINES = 420
INCLUDE = re.compile(r'^#include "([^"]+)"', re.M)


def part_of_header(name: str) -> str | None:
    if name.startswith("celbound/"):
        return PUBLIC[name.removeprefix("celbound/")]
    head = name.split("/", 1)[0]
    return head if head in PARTS else None


def library_files() -> list[Path]:
    return sorted(p for p in (NATIVE / "src").rglob("*") if p.suffix in (".cpp", ".hpp", ".inl")) + sorted(
        (NATIVE / "include" / "celbound").glob("*.hpp")
    )


def part_of_file(path: Path) -> str:
    if path.parent.name == "celbound":
        return PUBLIC[path.name]
    return path.relative_to(NATIVE / "src").parts[0]


def test_every_public_header_and_source_folder_is_a_known_part() -> None:
    assert sorted(p.name for p in (NATIVE / "include" / "celbound").glob("*.hpp")) == sorted(PUBLIC)
    assert sorted(d.name for d in (NATIVE / "src").iterdir() if d.is_dir()) == sorted(PARTS)
    assert not [p.name for p in (NATIVE / "src").iterdir() if p.is_file()], (
        "every source lives in a part's folder"
    )


def test_no_part_includes_a_part_above_it() -> None:
    upward = []
    for path in library_files():
        mine = PARTS.index(part_of_file(path))
        for name in INCLUDE.findall(path.read_text()):
            theirs = part_of_header(name)
            assert theirs is not None, f"{path.relative_to(NATIVE)} includes {name}, which is in no part"
            if PARTS.index(theirs) > mine:
                upward.append(f"{path.relative_to(NATIVE)} ({PARTS[mine]}) includes {name} ({theirs})")
    assert not upward, "\n".join(upward)


def test_long_files_say_why() -> None:
    files = [p for p in NATIVE.rglob("*") if p.suffix in (".cpp", ".hpp", ".inl") and "corpus" not in p.parts]
    unexplained = []
    for path in files:
        text = path.read_text()
        if text.count("\n") > MAX_LINES and "Longer than 400 lines" not in "\n".join(text.splitlines()[:12]):
            unexplained.append(f"{path.relative_to(NATIVE)}: {text.count(chr(10))} lines")
    assert not unexplained, (
        "files over ~400 lines without 'Longer than 400 lines: <why>' at the top:\n" + "\n".join(unexplained)
    )
