"""The document's work on the thread pool, as plain functions of the core's objects:
opening a walk, recomputing its route at new settings, loading the compiled kernels."""
from __future__ import annotations

import contextlib
import dataclasses
import os
import threading

from . import categories
from .changes import setting_kind


_gc_lock = threading.Lock()
_gc_pauses = [0, False]      # jobs holding the collector paused; whether it was enabled


@contextlib.contextmanager
def collector_paused():
    """The cyclic collector paused while a job imports modules and loads kernels (shared by
    jobs that overlap), what they made frozen out of its full passes after. Imports make
    tens of thousands of objects: a full pass they set off while a walk loaded held every
    thread, the window's too, for 60-80 ms; numba's modules (some 80,000 objects) cost
    17-35 ms a pass later, in the same turn as a streamed batch's update. The price: the
    reference cycles a job leaves as garbage are frozen too and never freed (on the
    10-hour walk's load, 772 objects; collecting them first cost 54 ms with every thread
    held)."""
    import gc
    with _gc_lock:
        if _gc_pauses[0] == 0:
            _gc_pauses[1] = gc.isenabled()
            gc.disable()
        _gc_pauses[0] += 1
    try:
        yield
    finally:
        with _gc_lock:
            _gc_pauses[0] -= 1
            if _gc_pauses[0] == 0:
                gc.freeze()
                if _gc_pauses[1]:
                    gc.enable()


def load_job(job, log, photos, settings):
    with collector_paused():
        return load(job, log, photos, settings)


def load(job, log, photos, settings):
    """The walk at `log` read and processed, and its photos matched: (walk, processed, match)."""
    from sims_core.processing.pipeline import process
    from sims_core.processing.walk import Walk
    job.progress(0, 3, f"Reading {os.path.basename(log) or log}")
    walk = Walk.load(log)
    job.check()
    job.progress(1, 3, f"Processing {len(walk):,} records")
    processed = process(walk, settings)
    job.check()
    match = None
    if photos:
        job.progress(2, 3, f"Reading the photos in {os.path.basename(photos.rstrip(os.sep))}")
        from sims_core.photos import photowalk
        match = photowalk.match_folder(walk, photos, settings)
    categories.marker_categories(processed)
    # the reference's reader is imported here, so the window never pays for it when the
    # walk arrives (the folder's reference.txt is looked for then)
    import sims_core.analysis.evaluation  # noqa: F401
    job.progress(3, 3, "Drawing")
    return walk, processed, match


def recompute_job(job, walk, photos, settings, rematch, old=None, changed=()):
    """The route at new settings, recomputing only what the changed settings affect: a
    heading constant keeps the detected steps, a step constant keeps the heading, a photo
    setting keeps the route (`old` is the processed walk before the change)."""
    from sims_core.processing.pipeline import process
    kinds = {setting_kind(k) for k in changed}
    if old is not None and kinds <= {"photos"}:
        processed = dataclasses.replace(old, settings=settings)
    elif old is not None and kinds <= {"heading"}:
        processed = process(walk, settings, steps=old.steps)
    elif old is not None and kinds <= {"steps"} and old.method == settings.method:
        from sims_core.processing.route import build_route
        from sims_core.processing.steps import detect_steps
        from sims_core.processing.pipeline import step_notes
        steps = detect_steps(walk, settings)
        stale = set(step_notes(old.steps))
        notes = [n for n in old.notes if "no steps detected" not in n and n not in stale]
        notes.extend(step_notes(steps))
        if len(walk) and len(steps) == 0 and walk.kind != "snapshots":
            notes.append(f"{walk.source}: no steps detected with {settings.step_sensor} "
                         f"{settings.step_method}; the route stays at the start")
        processed = dataclasses.replace(old, settings=settings,
                                        route=build_route(walk, steps, old.heading),
                                        notes=notes)
    else:
        processed = process(walk, settings)
    categories.marker_categories(processed)
    match = None
    if rematch and photos:
        job.check()
        from sims_core.photos import photowalk
        match = photowalk.match_folder(walk, photos, settings)
    return processed, match, rematch


def warm_job(job, warm_up):
    """The kernels loaded with the collector paused (see `collector_paused`)."""
    with collector_paused():
        return warm_up()
