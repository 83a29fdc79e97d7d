"""A Scene may not be edited while a render of it runs (its progress, cancel or tiles callback, or another
Python thread): the render reads the scene without a lock and its caches are keyed by the scene's content
version. Such an edit used to crash the process or leave caches that made the next exact frame differ from
off; a render of the scene, or its indirect_light, from its own callback waited for itself forever."""

import threading

import celbound
import numpy as np
import pytest

from .scenes import box, lit_scene, translate


def _settings(**kw):
    return celbound.RenderSettings(**{"width": 96, "height": 64, "tile_size": 8, "threads": 2, **kw})


EDITS = {
    "set_instance_transform": lambda s: s.set_instance_transform(1, translate((0.5, 0.0, 1.0))),
    "set_instance_mesh": lambda s: s.set_instance_mesh(1, 0),
    "add_instance": lambda s: s.add_instance(0),
    "add_mesh": lambda s: s.add_mesh(*box()),
    "add_material": lambda s: s.add_material(),
    "add_light": lambda s: s.add_light("point", position=(0.0, 0.0, 3.0)),
    "clear_lights": lambda s: s.clear_lights(),
    "set_world": lambda s: s.set_world(color=(1.0, 1.0, 1.0)),
    "set_camera": lambda s: s.set_camera(np.eye(4)),
    "set_camera_matrices": lambda s: s.set_camera_matrices(np.eye(4), np.eye(4)),
    "add_irradiance_volume": lambda s: s.add_irradiance_volume((0, 0, 0), (1, 1, 1), (2, 2, 2)),
}


@pytest.mark.parametrize("name", sorted(EDITS))
@pytest.mark.parametrize("callback", ["progress", "tiles"])
def test_an_edit_from_a_callback_is_refused_and_the_scene_stays_exact(name, callback):
    scene = lit_scene()
    refused = []

    def edit(*_):
        if not refused:
            with pytest.raises(RuntimeError, match=name.lstrip("_")):
                EDITS[name](scene)
            refused.append(True)

    kwargs = {"progress": edit} if callback == "progress" else {"tiles": edit, "tile_interval": 0.0}
    celbound.render(scene, _settings(), **kwargs)
    assert refused
    EDITS[name](scene)  # after the render: allowed
    exact = celbound.render(scene, _settings())
    off = celbound.render(scene, _settings(pruning="off"))
    np.testing.assert_array_equal(exact.image, off.image)


def test_an_edit_from_another_thread_is_refused_while_a_render_runs():
    scene = lit_scene()
    started, errors = threading.Event(), []

    def progress(_):
        started.set()

    def edit():
        started.wait(30)
        try:
            scene.set_instance_transform(1, translate((0.5, 0.0, 1.0)))
        except RuntimeError as e:
            errors.append(e)

    t = threading.Thread(target=edit)
    t.start()
    celbound.render(scene, _settings(width=320, height=240), progress=lambda f: (progress(f), t.join(0.2)))
    t.join(30)
    assert errors and "being rendered" in str(errors[0])


@pytest.mark.parametrize("call", ["render", "indirect_light"])
def test_a_render_or_look_up_of_the_same_scene_from_its_callback_is_refused_not_a_deadlock(call):
    scene = lit_scene()
    seen = []

    def progress(_):
        if seen:
            return
        with pytest.raises(RuntimeError, match="being rendered on this thread"):
            if call == "render":
                celbound.render(scene, _settings(width=8, height=8))
            else:
                scene.indirect_light(np.zeros((1, 3)), np.array([[0.0, 0.0, 1.0]]))
        seen.append(True)

    celbound.render(scene, _settings(), progress=progress)
    assert seen
    celbound.render(scene, _settings(width=8, height=8))  # the scene renders again afterwards


_LOOK_UP_WHILE_RENDERING = """
import threading, time
import celbound, numpy as np
from tests.core.scenes import lit_scene
scene = lit_scene()
settings = celbound.RenderSettings(width=160, height=120, threads=1, tile_size=8, bounces=1, indirect="cache")
started, done = threading.Event(), threading.Event()
def progress(_):
    started.set()
    time.sleep(0.002)  # the render (and the cache's lock) goes on while the other thread asks
def look_up():
    started.wait(30)
    while not done.is_set():
        scene.indirect_light(np.zeros((1, 3)), np.array([[0.0, 0.0, 1.0]]))
t = threading.Thread(target=look_up)
t.start()
celbound.render(scene, settings, progress=progress)
done.set()
t.join()
print("finished")
"""


def test_a_look_up_from_another_thread_waits_for_the_render_not_a_deadlock():
    """Scene.indirect_light from another thread while a render with a callback runs: the look-up took the
    cache's lock with the GIL held while the render held the lock and its callback waited for the GIL. It
    now waits for the render without the GIL. In a child process: a deadlock would hold the GIL, past any
    timeout of this one."""
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    done = subprocess.run(
        [sys.executable, "-c", _LOOK_UP_WHILE_RENDERING],
        cwd=root,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0 and "finished" in done.stdout, done.stderr


def test_settings_changed_during_a_render_apply_to_the_next_one():
    """The render takes the settings as they are when it is called: changing the RenderSettings object from
    its callback (or another thread) used to reach the frame halfway, mixing the old and the new."""
    scene = lit_scene()
    before = celbound.render(scene, _settings(threads=1))
    after = celbound.render(scene, _settings(threads=1, shadows=False, outline_width=5.0))
    assert not np.array_equal(before.image, after.image), "test set-up: the change shows"
    settings = _settings(threads=1)

    def change(_):
        settings.shadows = False
        settings.outline_width = 5.0

    changed = celbound.render(scene, settings, progress=change)
    np.testing.assert_array_equal(changed.image, before.image)
    np.testing.assert_array_equal(celbound.render(scene, settings).image, after.image)
