"""The benchmark scenes, procedural with fixed seeds: a cinematic pan, a multi-layered composition and a
crowd (the paper's three canonical scenes), built through the core API. Every benchmark and test uses
these builders; the Blender versions are built from the same numbers by bench/blender_scenes.py."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .. import primitives as prim
from ..recorder import SceneRecorder
from ..scene import Scene

PAN_FRAMES = 240
PAN_FPS = 24


@dataclass
class BenchScene:
    name: str
    recording: SceneRecorder  # the scene as calls: replayed into the core here, into Blender by the peers
    description: str
    lights: int
    objects: int
    camera_at: Callable[[int], np.ndarray] | None = None  # the pan's camera-to-world matrix per frame
    lens: float = 50.0
    frames: list[int] = field(default_factory=list)
    scene: Scene = field(init=False)

    def __post_init__(self) -> None:
        self.scene = self.recording.to_core()

    def set_frame(self, frame: int) -> None:
        if self.camera_at is None:
            raise ValueError(f"{self.name}: a still scene has no frames")
        self.scene.set_camera(self.camera_at(frame), lens=self.lens)

    @property
    def triangles(self) -> int:
        return self.scene.triangle_count

    @property
    def instances(self) -> int:
        return self.scene.instance_count


def _palette(scene: SceneRecorder, rng: np.random.Generator, n: int) -> list[int]:
    return [scene.add_material(base_color=tuple(rng.uniform(0.25, 0.95, 3))) for _ in range(n)]


def pan_camera(frame: int) -> np.ndarray:
    """The pan's camera-to-world matrix at a frame (1 to 240, at 24 fps)."""
    t = (frame - 1) / (PAN_FRAMES - 1)
    x = -36.0 + 72.0 * t
    eye = (x, -22.0, 7.0)
    target = (x + 6.0 * math.sin(2.0 * math.pi * t), 10.0, 2.0)
    return prim.look_at(eye, target)


def cinematic_pan(scale: float = 1.0) -> BenchScene:
    """A street of buildings and props with characters, and a camera sweeping along it over 240 frames
    at 24 fps."""
    rng = np.random.default_rng(2024)
    scene = SceneRecorder()
    ground = scene.add_material(base_color=(0.45, 0.55, 0.4))
    walls = _palette(scene, rng, 6)
    bodies = _palette(scene, rng, 5)
    white = scene.add_material(base_color=(0.95, 0.95, 0.92))
    dark = scene.add_material(base_color=(0.08, 0.08, 0.1))
    scene.add_instance(scene.add_mesh(*prim.plane(160.0, 16)[:2]), object_id=0, materials=[ground])
    box = scene.add_mesh(*prim.box()[:2])
    roof = scene.add_mesh(*prim.uv_sphere(1.0, 24, 12))
    prop = scene.add_mesh(*prim.torus(1.0, 0.35, 32, 12))
    figures = prim.FigureMeshes(scene, detail=int(32 * scale) or 8)
    oid = 1
    n_buildings = int(40 * scale) or 4
    for i in range(n_buildings):
        x = -60.0 + 120.0 * (i + rng.uniform(0.2, 0.8)) / n_buildings
        y = rng.uniform(8.0, 30.0)
        w, d, h = rng.uniform(3, 8), rng.uniform(3, 8), rng.uniform(4, 16)
        turn = rng.uniform(-0.3, 0.3)
        mat = walls[i % len(walls)]
        scene.add_instance(
            box, prim.transform((x, y, h / 2), (w, d, h), turn), object_id=oid, materials=[mat]
        )
        scene.add_instance(
            roof,
            prim.transform((x, y, h), (w / 2, d / 2, 1.5), turn),
            object_id=oid,
            materials=[walls[(i + 2) % len(walls)]],
        )
        oid += 1
    for i in range(int(30 * scale) or 3):
        x, y = rng.uniform(-55, 55), rng.uniform(-6, 6)
        s = rng.uniform(0.4, 1.0)
        scene.add_instance(
            prop,
            prim.transform((x, y, s * 0.35), (s, s, s), rng.uniform(0, math.pi)),
            object_id=oid,
            materials=[walls[i % len(walls)]],
        )
        oid += 1
    for i in range(int(24 * scale) or 3):
        x, y = rng.uniform(-50, 50), rng.uniform(-3, 5)
        prim.add_figure(
            scene,
            figures,
            (x, y, 0.0),
            bodies[i % len(bodies)],
            white,
            dark,
            object_id=oid,
            scale=rng.uniform(0.8, 1.1),
            turn=rng.uniform(-0.6, 0.6),
        )
        oid += 1
    scene.add_light("sun", direction=(0.35, 0.55, -0.75), energy=3.2, angle=math.radians(1.0))
    scene.set_world(color=(0.6, 0.7, 0.9), strength=0.22)
    scene.set_camera(pan_camera(1), lens=28.0)
    return BenchScene(
        "pan",
        scene,
        "cinematic pan: street, buildings, props, characters; camera sweep",
        lights=1,
        objects=oid,
        camera_at=pan_camera,
        lens=28.0,
        frames=[1, 60, 120, 180, 240],
    )


def layered(scale: float = 1.0) -> BenchScene:
    """Foreground characters, background props, and thousands of small instanced particles."""
    rng = np.random.default_rng(7)
    scene = SceneRecorder()
    ground = scene.add_material(base_color=(0.5, 0.5, 0.6))
    bodies = _palette(scene, rng, 4)
    props = _palette(scene, rng, 4)
    spark = scene.add_material(base_color=(1.0, 0.85, 0.4))
    white = scene.add_material(base_color=(0.95, 0.95, 0.95))
    dark = scene.add_material(base_color=(0.1, 0.1, 0.12))
    scene.add_instance(scene.add_mesh(*prim.plane(120.0, 8)[:2]), object_id=0, materials=[ground])
    figures = prim.FigureMeshes(scene, detail=int(48 * scale) or 12)
    oid = 1
    for i, x in enumerate(np.linspace(-5.0, 5.0, 4)):
        prim.add_figure(scene, figures, (x, 0.0, 0.0), bodies[i], white, dark, object_id=oid, scale=1.1)
        oid += 1
    box = scene.add_mesh(*prim.box()[:2])
    ring = scene.add_mesh(*prim.torus(1.0, 0.3, 40, 14))
    for i in range(int(40 * scale) or 4):
        x, y = rng.uniform(-30, 30), rng.uniform(12, 40)
        s = rng.uniform(1.0, 4.0)
        mesh = box if i % 2 else ring
        m = prim.transform((x, y, s * 0.5), (s, s, s), rng.uniform(0, math.pi))
        scene.add_instance(mesh, m, object_id=oid, materials=[props[i % len(props)]])
        oid += 1
    particle = scene.add_mesh(*prim.uv_sphere(1.0, 8, 5))
    n_particles = int(3000 * scale) or 100
    centres = rng.uniform((-14, -4, 0.5), (14, 16, 9), size=(n_particles, 3))
    for c in centres:
        r = rng.uniform(0.04, 0.12)
        scene.add_instance(particle, prim.transform(tuple(c), (r, r, r)), object_id=oid, materials=[spark])
    oid += 1
    scene.add_light("sun", direction=(-0.3, 0.6, -0.75), energy=2.6)
    scene.add_light("point", position=(4.0, -6.0, 6.0), energy=1500.0, radius=0.2)
    scene.set_world(color=(0.5, 0.55, 0.8), strength=0.2)
    scene.set_camera(prim.look_at((0.0, -15.0, 4.5), (0.0, 4.0, 2.5)), lens=32.0)
    return BenchScene(
        "layered",
        scene,
        f"multi-layered: 4 foreground characters, 40 background props, {n_particles} instanced particles",
        lights=2,
        objects=oid,
    )


def crowd(count: int = 400, scale: float = 1.0) -> BenchScene:
    """Hundreds of stylized figures (instances of shared meshes) under a single sun."""
    rng = np.random.default_rng(3)
    scene = SceneRecorder()
    ground = scene.add_material(base_color=(0.5, 0.6, 0.45))
    bodies = _palette(scene, rng, 6)
    white = scene.add_material(base_color=(0.95, 0.95, 0.95))
    dark = scene.add_material(base_color=(0.08, 0.08, 0.1))
    scene.add_instance(scene.add_mesh(*prim.plane(200.0, 4)[:2]), object_id=0, materials=[ground])
    figures = prim.FigureMeshes(scene, detail=int(32 * scale) or 8)
    side = int(math.ceil(math.sqrt(count)))
    for i in range(count):
        x = (i % side - side / 2) * 3.0 + rng.uniform(-0.6, 0.6)
        y = (i // side) * 3.0 + rng.uniform(-0.6, 0.6)
        prim.add_figure(
            scene,
            figures,
            (x, y, 0.0),
            bodies[i % len(bodies)],
            white,
            dark,
            object_id=i + 1,
            scale=rng.uniform(0.85, 1.1),
            turn=rng.uniform(-0.5, 0.5),
        )
    scene.add_light("sun", direction=(0.4, 0.6, -0.7), energy=3.0)
    scene.set_world(color=(0.6, 0.7, 0.9), strength=0.2)
    scene.set_camera(prim.look_at((0.0, -16.0, 13.0), (0.0, 22.0, 0.0)), lens=30.0)
    return BenchScene("crowd", scene, f"crowd: {count} figures, one sun", lights=1, objects=count + 1)


def dense_objects(count: int = 100, scale: float = 1.0) -> BenchScene:
    """Many distinct dense meshes (as a Blender file of 100 subdivided objects exports them: one mesh each,
    about 16k triangles, a pixel or two per triangle at 1080p) on a ground, under one sun."""
    rng = np.random.default_rng(5)
    scene = SceneRecorder()
    ground = scene.add_material(base_color=(0.5, 0.5, 0.5))
    scene.add_instance(scene.add_mesh(*prim.plane(60.0, 2)[:2]), object_id=0, materials=[ground])
    side = int(math.ceil(math.sqrt(count)))
    segments = max(8, int(128 * scale))
    for i in range(count):
        positions, triangles = prim.uv_sphere(1.0, segments, segments // 2 - 2)[:2]
        positions = np.asarray(positions, np.float32).copy()
        positions *= 1.0 + 0.15 * np.sin(3.0 * positions[:, :1] + i) * np.cos(4.0 * positions[:, 2:3])
        material = scene.add_material(base_color=tuple(rng.uniform(0.3, 0.9, 3)))
        where = ((i % side - (side - 1) / 2) * 3.0, (i // side) * 3.0, 1.1)
        scene.add_instance(
            scene.add_mesh(positions, triangles),
            transform=prim.transform(where),
            object_id=i + 1,
            materials=[material],
        )
    scene.add_light("sun", direction=(0.4, 0.6, -0.7), energy=3.0)
    scene.set_world(color=(0.6, 0.7, 0.9), strength=0.2)
    scene.set_camera(prim.look_at((0.0, -14.0, 14.0), (0.0, 14.0, 0.0)), lens=30.0)
    return BenchScene(
        "dense", scene, f"dense: {count} distinct dense meshes, one sun", lights=1, objects=count + 1
    )


def lamps(count: int = 200, scale: float = 1.0) -> BenchScene:
    """A square at night: boxes and spheres on a ground under 32 coloured street lamps (point lights) and a
    dim moon, a scene of many lights (the irradiance cache's bounce hits sample them)."""
    rng = np.random.default_rng(9)
    scene = SceneRecorder()
    ground = scene.add_material(base_color=(0.6, 0.6, 0.6))
    scene.add_instance(scene.add_mesh(*prim.plane(40.0, 8)[:2]), object_id=0, materials=[ground])
    colours = _palette(scene, rng, 5)
    sphere = scene.add_mesh(*prim.uv_sphere(0.5, max(8, int(32 * scale)), max(4, int(16 * scale)))[:2])
    box = scene.add_mesh(*prim.box((0.8, 0.8, 1.6))[:2])
    for i in range(max(4, int(count * scale))):
        x, y = rng.uniform(-15.0, 15.0, 2)
        mesh, z = (sphere, 0.5) if i % 2 else (box, 0.8)
        where = prim.transform((x, y, z), rotation_z=float(rng.uniform(0.0, math.pi)))
        scene.add_instance(mesh, transform=where, object_id=i + 1, materials=[colours[i % len(colours)]])
    for _ in range(32):
        x, y = rng.uniform(-15.0, 15.0, 2)
        scene.add_light("point", position=(x, y, 3.0), energy=300.0, color=tuple(rng.uniform(0.6, 1.0, 3)))
    scene.add_light("sun", direction=(0.3, 0.4, -1.0), energy=0.3)
    scene.set_world(color=(0.1, 0.12, 0.2), strength=0.3)
    scene.set_camera(prim.look_at((0.0, -25.0, 14.0), (0.0, 0.0, 0.0)), lens=35.0)
    return BenchScene(
        "lamps", scene, "lamps: 200 objects under 32 point lights and a moon", lights=33, objects=201
    )


BUILDERS: dict[str, Callable[..., BenchScene]] = {
    "pan": cinematic_pan,
    "layered": layered,
    "crowd": crowd,
    "dense": dense_objects,
    "lamps": lamps,
}


def build(name: str, quick: bool = False) -> BenchScene:
    if name not in BUILDERS:
        raise ValueError(f"scene: unknown {name!r} (expected one of {', '.join(BUILDERS)})")
    if quick:
        return crowd(count=40, scale=0.5) if name == "crowd" else BUILDERS[name](scale=0.25)
    return BUILDERS[name]()
