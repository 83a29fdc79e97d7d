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
