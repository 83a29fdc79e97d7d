"""Robustness of the core (issue #7): determinism across runs, thread counts and processes; concurrent
renders from Python threads; cancel latency at 4K; MemoryError instead of an abort; no memory growth over
many renders. Cases that could take the process down run in a child process, so a crash fails only them."""

from __future__ import annotations

import os
import threading
import time

import celbound
import numpy as np
import pytest

from .robust_support import (
    FRAMES,
    assert_identical,
    busy_scene,
    busy_settings,
    describe_exit,
    render_frames,
    run_child,
)

# ---------------------------------------------------------------------------------------------- determinism


@pytest.mark.parametrize("pruning", ["exact", "off", "paper"])
def test_identical_output_across_repeated_runs(pruning):
    """The same scene object rendered again, and a freshly built scene, give the same bits."""
    scene = busy_scene()
    settings = busy_settings(pruning=pruning)
    first = celbound.render(scene, settings)
    assert (first.passes["object"] >= 0).mean() > 0.3, "test set-up: the scene should fill the frame"
    for i in range(3):
        assert_identical(first, celbound.render(scene, settings), f"{pruning}: rerun {i} of the same scene")
    assert_identical(first, celbound.render(busy_scene(), settings), f"{pruning}: a fresh scene")


def test_identical_output_across_thread_counts():
    n = os.cpu_count() or 2
    counts = sorted({1, 2, 3, n, 2 * n + 1})
    scene = busy_scene()
    ref = celbound.render(scene, busy_settings(threads=1))
    for threads in counts[1:]:
        res = celbound.render(busy_scene(), busy_settings(threads=threads))
        assert res.stats["threads"] == threads
        assert_identical(ref, res, f"threads={threads} vs threads=1")
    # 0 means one per hardware thread.
    assert_identical(ref, celbound.render(scene, busy_settings(threads=0)), "threads=0 vs threads=1")
    # Tile size changes the split of work, never a pixel.
    for tile in (1, 7, 64):
        assert_identical(
            ref, celbound.render(scene, busy_settings(threads=2, tile_size=tile)), f"tile_size={tile}"
        )


def test_frames_split_across_processes_equal_one_process(tmp_path):
    """Frames 1-10 of an animation (a camera on a path, one Scene kept across frames) rendered in one
    process equal frames 1-5 and 6-10 rendered in two other processes, as a render farm would split them."""
    jobs = {"all": list(FRAMES), "first": list(FRAMES)[:5], "second": list(FRAMES)[5:]}
    for name, frames in jobs.items():
        out = tmp_path / f"{name}.npz"
        proc = run_child(
            f"""
            from core.robust_support import render_frames
            render_frames({frames!r}, {str(out)!r})
            print("FRAMES-DONE")
            """,
            timeout=300,
        )
        assert proc.returncode == 0 and "FRAMES-DONE" in proc.stdout, describe_exit(proc)
    whole = np.load(tmp_path / "all.npz")
    parts = dict(np.load(tmp_path / "first.npz"))
    parts.update(np.load(tmp_path / "second.npz"))
    assert sorted(whole.files) == sorted(parts), "the same frames and passes"
    assert len(whole.files) >= 10 * 6
    images = [whole[f"{f}/image"] for f in FRAMES]
    assert not np.array_equal(images[0], images[-1]), "test set-up: the camera should move"
    for key in whole.files:
        assert whole[key].tobytes() == parts[key].tobytes(), f"{key} differs between one process and two"


def test_frames_in_this_process_equal_child_processes(tmp_path):
    """The in-process renders (this interpreter, after many other tests) equal a fresh process's."""
    out = tmp_path / "child.npz"
    proc = run_child(
        f"""
        from core.robust_support import render_frames
        render_frames([3, 7], {str(out)!r}, threads=2)
        print("FRAMES-DONE")
        """
    )
    assert proc.returncode == 0 and "FRAMES-DONE" in proc.stdout, describe_exit(proc)
    here = tmp_path / "here.npz"
    render_frames([3, 7], str(here), threads=1)
    a, b = np.load(out), np.load(here)
    assert sorted(a.files) == sorted(b.files)
    for key in a.files:
        assert a[key].tobytes() == b[key].tobytes(), key


# ---------------------------------------------------------------------------------------------- threads


def _render_concurrently(jobs):
    """Runs render(scene, settings) for each job on its own Python thread, all released at once; returns
    the results and the (start, end) time of each."""
    barrier = threading.Barrier(len(jobs))
    results = [None] * len(jobs)
    spans = [None] * len(jobs)
    errors = []

    def work(i, scene, settings):
        try:
            barrier.wait()
            t0 = time.perf_counter()
            results[i] = celbound.render(scene, settings)
            spans[i] = (t0, time.perf_counter())
        except BaseException as e:  # noqa: BLE001 -- reported below
            errors.append(e)

    threads = [threading.Thread(target=work, args=(i, *job)) for i, job in enumerate(jobs)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=300)
    assert not errors, errors
    return results, spans


def _overlap(spans):
    (a0, a1), (b0, b1) = spans
    return min(a1, b1) - max(a0, b0)


def test_two_python_threads_render_different_scenes_at_once():
    s1 = busy_settings(480, 360, threads=2, bounce_samples=8)
    s2 = busy_settings(400, 400, threads=2, pruning="off", bounce_samples=6, seed=11)
    serial = [celbound.render(busy_scene(), s1), celbound.render(busy_scene(), s2)]
    overlapped = 0.0
    for round_ in range(3):
        results, spans = _render_concurrently([(busy_scene(), s1), (busy_scene(), s2)])
        overlapped = max(overlapped, _overlap(spans))
        assert_identical(serial[0], results[0], f"round {round_}: thread 1")
        assert_identical(serial[1], results[1], f"round {round_}: thread 2")
    assert overlapped > 0.0, "test set-up: the two renders should have run at the same time"


def test_two_python_threads_render_one_scene_at_once():
    """One Scene shared by two renders at once (the first builds its hierarchies while the other waits
    or builds too): both equal serial renders."""
    s1 = busy_settings(480, 360, threads=2, bounce_samples=8)
    s2 = busy_settings(360, 270, threads=2, hierarchy="octree", prune_order="best_first")
    serial = [celbound.render(busy_scene(), s1), celbound.render(busy_scene(), s2)]
    for round_ in range(3):
        scene = busy_scene()  # fresh: nothing built yet, so both renders race to build
        results, _ = _render_concurrently([(scene, s1), (scene, s2)])
        assert_identical(serial[0], results[0], f"round {round_}: thread 1")
        assert_identical(serial[1], results[1], f"round {round_}: thread 2")


# ---------------------------------------------------------------------------------------------- cancel


CANCEL_LIMIT_S = 0.2


@pytest.mark.parametrize(
    "trigger",
    [("time", 0.0), ("time", 0.15), ("progress", 0.1), ("progress", 0.5), ("progress", 0.9)],
    ids=lambda t: f"{t[0]}-{t[1]}",
)
def test_cancel_returns_within_200ms_at_4k(trigger):
    """Latency measured from the first time cancel() returns True to the CancelledError reaching Python."""
    kind, at = trigger
    scene = busy_scene()
    settings = busy_settings(3840, 2160, bounce_samples=8, outline_width=2.0)
    start = time.perf_counter()
    fraction = [0.0]
    first_true = []

    def progress(f):
        fraction[0] = f

    def cancel():
        due = (time.perf_counter() - start >= at) if kind == "time" else fraction[0] >= at
        if due and not first_true:
            first_true.append(time.perf_counter())
        return due

    with pytest.raises(celbound.CancelledError):
        celbound.render(scene, settings, progress=progress, cancel=cancel)
    latency = time.perf_counter() - first_true[0]
    assert latency < CANCEL_LIMIT_S, f"cancel took {latency * 1000:.0f} ms to return (trigger {kind} {at})"


# ---------------------------------------------------------------------------------------------- memory


def test_too_big_image_fails_with_memory_error_not_an_abort():
    proc = run_child(
        """
        import time, celbound
        from core.robust_support import busy_scene
        scene = busy_scene()
        t0 = time.perf_counter()
        try:
            celbound.render(scene, celbound.RenderSettings(width=65536, height=65536))
        except MemoryError as e:
            print("MEMORYERROR", f"{time.perf_counter() - t0:.3f}", e)
        # The process and the scene are fine afterwards.
        res = celbound.render(scene, celbound.RenderSettings(width=32, height=24))
        assert res.image.shape == (24, 32, 4)
        print("AFTER-OK")
        """
    )
    assert proc.returncode == 0, describe_exit(proc)
    assert "MEMORYERROR" in proc.stdout, proc.stdout + proc.stderr
    assert "AFTER-OK" in proc.stdout
    line = next(l for l in proc.stdout.splitlines() if l.startswith("MEMORYERROR"))
    assert float(line.split()[1]) < 5.0, f"refusing should be quick: {line}"
    assert "MiB" in line, f"the message should say how much memory was asked for: {line}"


def test_memory_limit_during_render_gives_memory_error_not_an_abort():
    """Under an address-space limit (RLIMIT_AS) that leaves less than the render needs, though the machine
    has enough: allocation fails inside the core. That must surface as MemoryError, and the process must
    go on working."""
    proc = run_child(
        """
        import resource, celbound
        from core.robust_support import busy_scene, busy_settings, rss_bytes
        scene = busy_scene()
        small = busy_settings(64, 48, threads=2)
        ref = celbound.render(scene, small)
        with open("/proc/self/statm") as f:
            vm = int(f.read().split()[0]) * resource.getpagesize()
        resource.setrlimit(resource.RLIMIT_AS, (vm + (1 << 30), resource.RLIM_INFINITY))  # 1 GiB more
        try:
            celbound.render(scene, busy_settings(6000, 4000, threads=2))  # ~3 GiB of buffers
        except MemoryError as e:
            print("MEMORYERROR", e)
        else:
            print("RENDERED")
        res = celbound.render(scene, small)
        assert (res.image == ref.image).all()
        print("AFTER-OK")
        """
    )
    assert proc.returncode == 0, describe_exit(proc)
    assert "MEMORYERROR" in proc.stdout, proc.stdout + proc.stderr
    assert "AFTER-OK" in proc.stdout


def test_rss_grows_less_than_5_percent_over_100_renders():
    """200 consecutive renders in one process (fresh scenes, a kept scene with a moving camera, cancelled
    renders, refused settings): resident memory after the first 100 and after the next 100 is, at the
    lower of the two, within 5% of what it was after warming up (each the median over the last ten renders
    of its run). A leak grows steadily, lifting both; the allocator's arenas now and then hold a few MiB
    more for a while (an 8.9% reading once at a2296f7 as well), lifting one."""
    proc = run_child(
        """
        import gc, celbound
        from core.robust_support import animated_camera, busy_scene, busy_settings, rss_bytes

        kept = busy_scene()
        settings = busy_settings(128, 96, threads=2)

        def one(i):
            if i % 4 == 0:
                celbound.render(busy_scene(), settings)
            elif i % 4 == 1:
                kept.set_camera(transform=animated_camera(i % 10 + 1), type="perspective", lens=35.0)
                celbound.render(kept, settings)
            elif i % 4 == 2:
                try:
                    celbound.render(kept, settings, cancel=lambda: True)
                except celbound.CancelledError:
                    pass
            else:
                try:
                    celbound.render(kept, celbound.RenderSettings(width=0))
                except ValueError:
                    pass
                celbound.render(kept, busy_settings(128, 96, pruning="paper", hierarchy="octree"))

        # Resident memory wanders by a few MiB from render to render as the allocator's arenas grow and
        # shrink; a leak grows steadily. So each end is the median of ten samples, one after each render.
        def sampled(renders):
            samples = []
            for i in range(renders):
                one(i)
                if i >= renders - 10:
                    gc.collect()
                    samples.append(rss_bytes())
            return sorted(samples)[len(samples) // 2]

        base = sampled(20)
        end = min(sampled(100), sampled(100))
        print("RSS", base, end, f"{100.0 * (end - base) / base:.2f}")
        """,
        timeout=600,
    )
    assert proc.returncode == 0, describe_exit(proc)
    _, base, end, percent = next(l for l in proc.stdout.splitlines() if l.startswith("RSS")).split()
    assert float(percent) < 5.0, f"RSS grew from {int(base) >> 20} MiB to {int(end) >> 20} MiB ({percent}%)"
