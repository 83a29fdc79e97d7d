"""Image sequences (an Image whose Source is Image Sequence: flipbooks of mouths, eyes, effects): which file a
node's Image User shows at a scene frame, and its pixels. Blender's ``Image.pixels`` holds no pixels for a
sequence (it reads no frame without an image user), so each frame's file is loaded as a temporary image,
read and removed. Loading adds to ``bpy.data``, which only the main thread may change: a render on another
thread (F12 from the window) has the main thread load it and waits."""

from __future__ import annotations

import os
import re
import threading
from typing import Any, Callable

# How long a render thread waits for the main thread to load a frame (it runs between the window's
# events: a busy or locked interface can hold it up); past it the frame counts as missing.
MAIN_THREAD_WAIT = 30.0

_DIGITS = re.compile(r"(\d+)(?!.*\d)")  # the file name's last run of digits


def is_sequence(image: Any) -> bool:
    return getattr(image, "source", "FILE") == "SEQUENCE"


def sequence_frame(user: Any, scene_frame: int) -> int:
    """The frame of the sequence that ``user`` (a node's ImageUser) shows at ``scene_frame``, as Blender
    computes it for renders (BKE_image_user_frame_get): counted from the user's Start Frame, looped over
    its Frames when Cyclic, else held at the ends, then moved by its Offset."""
    length = int(user.frame_duration)
    if length <= 0:
        return 0
    frame = int(scene_frame) - int(user.frame_start) + 1
    cyclic = bool(user.use_cyclic)
    if cyclic:
        frame %= length
        if frame == 0:
            frame = length
    frame = min(max(frame, 0), length)
    return frame + int(user.frame_offset)


def frame_path(image: Any, frame: int) -> str | None:
    """The absolute path of the sequence's file for ``frame``: the last number in the image's file name
    replaced by the frame, padded to its width (Blender's rule); None when the name has no number."""
    import bpy

    path = bpy.path.abspath(image.filepath, library=image.library)
    folder, name = os.path.split(path)
    match = _DIGITS.search(name)
    if match is None:
        return None
    digits = match.group(1)
    number = f"{frame:0{len(digits)}d}" if frame >= 0 else f"-{-frame:0{len(digits)}d}"
    return os.path.join(folder, name[: match.start(1)] + number + name[match.end(1) :])


def frame_pixels(image: Any, frame: int, read: Callable[[Any], Any]) -> Any:
    """``read`` (an image's pixels, as material.image_pixels reads them) of the sequence's file for
    ``frame``, loaded with the sequence's colour space and alpha mode; None when it cannot be read."""
    path = frame_path(image, frame)
    if path is None or not os.path.isfile(path):
        return None

    def load() -> Any:
        import bpy

        try:
            frame_image = bpy.data.images.load(path, check_existing=False)
        except RuntimeError:  # not an image Blender can read
            return None
        try:
            frame_image.colorspace_settings.name = image.colorspace_settings.name
            frame_image.alpha_mode = image.alpha_mode
            return read(frame_image)
        finally:
            bpy.data.images.remove(frame_image)

    if threading.current_thread() is threading.main_thread():
        return load()
    return _on_main_thread(load)


def _on_main_thread(work: Callable[[], Any]) -> Any:
    """``work()`` run by the main thread (a one-shot timer), waited for; None past MAIN_THREAD_WAIT."""
    import bpy

    done = threading.Event()
    result: list[Any] = [None]

    def run() -> None:
        try:
            result[0] = work()
        finally:
            done.set()
        return None  # a one-shot timer

    bpy.app.timers.register(run, first_interval=0.0)
    if not done.wait(MAIN_THREAD_WAIT):
        if bpy.app.timers.is_registered(run):
            bpy.app.timers.unregister(run)
        return None
    return result[0]
