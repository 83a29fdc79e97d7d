"""Image sequences (an Image whose Source is Image Sequence: flipbooks of mouths, eyes, effects): which file a
node's Image User shows at a scene frame, and its pixels. Blender's ``Image.pixels`` holds no pixels for a
sequence (it reads no frame without an image user), so each frame's file is loaded as a temporary image,
read and removed. Loading adds to ``bpy.data``, which only the main thread may change: a render on another
thread (F12 from the window) queues the load for the main thread's timer (:func:`register`) and waits."""

from __future__ import annotations

import os
import queue
import re
import threading
from typing import Any, Callable

# How long a render thread waits for the main thread to load a frame (it runs between the window's
# events: a busy or locked interface can hold it up); past it the frame counts as missing.
MAIN_THREAD_WAIT = 10.0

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
    """The absolute path of the sequence's file for ``frame``, by Blender's rule (BLI_path_sequence_decode):
    the last number in the file name before its extension replaced by the frame, padded to the number's
    width; a name without a number names the same file at every frame."""
    import bpy

    path = bpy.path.abspath(image.filepath, library=image.library)
    folder, name = os.path.split(path)
    stem, extension = os.path.splitext(name)
    match = _DIGITS.search(stem)
    if match is None:
        return path
    digits = match.group(1)
    number = f"{frame:0{len(digits)}d}"  # as printf's %0*d: a minus sign counts in the width
    return os.path.join(folder, stem[: match.start(1)] + number + stem[match.end(1) :] + extension)


def frame_pixels(
    image: Any, frame: int, read: Callable[[Any], Any], cancelled: Callable[[], bool] | None = None
) -> Any:
    """``read`` (an image's pixels, as material.image_pixels reads them) of the sequence's file for
    ``frame``, loaded with the sequence's colour space and alpha mode; None when it cannot be read, or when
    ``cancelled`` says so while a render thread waits for the main thread."""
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
    return _on_main_thread(load, cancelled)


# Work for the main thread, from render threads: a render thread may not register timers itself (Blender's
# timer list has no lock), so one timer, registered on the main thread with the add-on, runs what they queue.
_requests: queue.Queue = queue.Queue()
DRAIN_INTERVAL = 0.05  # s between the main thread's looks at the queue


def _drain() -> float:
    while True:
        try:
            work, box, done = _requests.get_nowait()
        except queue.Empty:
            return DRAIN_INTERVAL
        try:
            box[0] = work()
        except Exception:  # the render thread sees no pixels, and reports the image as unread
            box[0] = None
        finally:
            done.set()


def register() -> None:
    """On the main thread (the add-on's register): starts the queue's timer, where renders can run on other
    threads: with a window (in the background, and in Blender as a Python module, they run on the main
    thread, and a timer left registered there keeps the bpy module's process from exiting)."""
    import bpy

    if not bpy.app.background and not bpy.app.timers.is_registered(_drain):
        bpy.app.timers.register(_drain, first_interval=DRAIN_INTERVAL, persistent=True)


def unregister() -> None:
    import bpy

    if bpy.app.timers.is_registered(_drain):
        bpy.app.timers.unregister(_drain)


def _on_main_thread(work: Callable[[], Any], cancelled: Callable[[], bool] | None) -> Any:
    """``work()`` run by the main thread's timer, waited for; None past MAIN_THREAD_WAIT or once
    ``cancelled()`` (Esc, or Blender quitting: its main thread then waits for the render thread, not for
    this)."""
    done = threading.Event()
    box: list[Any] = [None]
    _requests.put((work, box, done))
    waited = 0.0
    while not done.wait(0.1):
        waited += 0.1
        if waited >= MAIN_THREAD_WAIT or (cancelled is not None and cancelled()):
            return None  # the timer may still run it later: it removes its image all the same
    return box[0]
