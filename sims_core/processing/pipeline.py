"""The whole processing of a walk: steps, heading, route, viewpoints (SPEC §2.1-2.3).

`process(walk, settings)` is the batch form. `LiveProcessor` takes records as they arrive
(the live mode) and gives, after any prefix of the walk, exactly what `process` gives on
that prefix: steps, heading filters and the route are all carried forward with their state.
(With `gyro_bias=auto` the bias depends on the whole walk so far, so the live form then
recomputes the heading from the start when asked for a result; with `step_calibration=auto`
the step levels do too, and it finds the steps again from the start.)
"""
from __future__ import annotations

import threading
from dataclasses import dataclass, field

import numpy as np

from . import heading as headings
from ..formats import walklog
from .route import Route, build_route
from ..settings import Settings
from .steps import StepDetector, Steps, auto_calibrated, detect_steps, swing_unavailable
from .walk import PAUSE_S, Walk, elapsed_ticks_from, intervals_s


@dataclass
class Processed:
    walk: Walk
    settings: Settings
    method: str
    heading: np.ndarray          # degrees per record, unwrapped
    gyro_bias: float             # the offset actually applied (°/s)
    route: Route
    notes: list = field(default_factory=list)
    # with the inspector's constraints (processing.correction.apply): the route as walked,
    # the correction's solution and the constraints; `route` is then the corrected one
    uncorrected: Route | None = None
    correction: object = None
    constraints: object = None

    @property
    def steps(self) -> Steps:
        return self.route.steps

    def as_walked(self) -> "Processed":
        """This walk processed, without the correction (the route as walked)."""
        if self.uncorrected is None:
            return self
        from .correction import without_correction
        return without_correction(self)

    @property
    def walked(self) -> Route:
        """The route as dead reckoning drew it, before any correction."""
        return self.uncorrected if self.uncorrected is not None else self.route

    @property
    def units(self) -> str:
        """The unit of the route's coordinates: "m", or "steps" for unit strides (metres
        once two pins or more have scaled it)."""
        from .steps import route_unit
        return self.correction.units if self.correction is not None \
            else route_unit(self.settings)


def process(walk: Walk, settings: Settings = None, method: str = None,
            steps: Steps = None) -> Processed:
    """Steps, heading and route of a walk. `steps` may be given when only the heading
    settings changed (the interactive-tuning path)."""
    settings = settings or Settings()
    method = method or settings.method
    notes = list(walk.notes)
    if steps is None:
        steps, why = detect_steps(walk, settings), dead_legs(walk, settings)
        if why is not None:
            torso = settings.replace(step_sensor="accnorm", step_calibration="auto",
                                     stride_mode="unit" if settings.stride_mode == "swing"
                                     else settings.stride_mode)
            steps = detect_steps(walk, torso)
            notes.append(f"{walk.source}: {why}: steps from the torso accelerometer instead "
                         f"(step_sensor=accnorm, levels found from the walk)"
                         + (", one unit a stride" if settings.stride_mode == "swing" else ""))
    notes.extend(step_notes(steps))
    unit_strides = swing_unavailable(settings)
    if unit_strides:
        notes.append(unit_strides)
    bias = headings.effective_gyro_bias(walk, settings)
    notes.extend(bias.notes)
    if method != "gyro":
        problem = headings.compass_problem(walk)
        if problem is not None:
            notes.append(f"{walk.source}: {problem}: the heading is the gyro's alone "
                         f"(instead of {method}), starting at 0° with north unknown")
            method = "gyro"
    h = headings.heading_series(walk, settings, method, bias=bias.value)
    route = build_route(walk, steps, h)
    if len(walk) and len(steps) == 0 and walk.kind != "snapshots":
        notes.append(f"{walk.source}: no steps detected with {settings.step_sensor} "
                     f"{settings.step_method}; the route stays at the start")
    elif 0 < len(steps) < FEW_STEPS and steps.calibration is not None \
            and not steps.calibration.notes:
        notes.append(f"{walk.source}: only {len(steps)} steps: the step levels were found "
                     f"from that few swings; check them on the step signal")
    notes.extend(gap_notes(walk, method))
    return Processed(walk, settings, method, h, bias.value, route, notes)


#: fewer steps than this and the levels found from the walk are worth a look
FEW_STEPS = 10


def gap_notes(walk: Walk, method: str) -> list:
    """What the rig's pauses in logging (gaps over PAUSE_S) do to the route: one line, or
    none."""
    at = walk.pauses
    if walk.kind == "snapshots" or not len(at):
        return []
    t = walk.t_s
    gaps = t[at] - t[at - 1]
    k = int(np.argmax(gaps))
    n = len(at)
    after = ("a turn made there is missing from the route" if method == "gyro" else
             "the heading holds across them until the compass corrects it")
    return [f"{walk.source}: {n} gap{'s' if n > 1 else ''} in the log longer than "
            f"{PAUSE_S:g} s (the longest {gaps[k]:.1f} s, at {t[at[k] - 1]:.1f} s): no "
            f"step or turn is seen there; {after}"]


def dead_legs(walk: Walk, settings: Settings) -> str | None:
    """Why the leg gyroscopes cannot give steps (both read one value throughout: dead or
    absent), when they are the step sensor; else None."""
    r = walk.records
    if settings.step_sensor != "legs" or len(r) < 2:
        return None
    flat = [np.ptp(r[f].astype(np.float64)) == 0 for f in ("left_leg_gyro", "right_leg_gyro")]
    if not all(flat):
        return None
    return (f"the leg gyroscopes read {int(r['left_leg_gyro'][0])} and "
            f"{int(r['right_leg_gyro'][0])} throughout (dead or not fitted)")


def step_notes(steps: Steps) -> list:
    """What went wrong in the step detector's own calibration (none when fixed, or when it
    found every level: what it found is `steps.calibration`, shown by the window's panel
    and the command's summary, not a problem to list)."""
    cal = steps.calibration
    return [] if cal is None else list(cal.notes)


class LiveProcessor:
    """Incremental `process`: `feed(records)` as they arrive, `result()` whenever needed."""

    def __init__(self, settings: Settings = None, method: str = None, source="<live>"):
        self.settings = settings or Settings()
        self.method = method or self.settings.method
        self.source = source
        self._records = Growing(walklog.RECORD_DTYPE)
        self._elapsed = Growing(np.int64)
        self._last_tick = None
        # levels found from the walk so far change as it grows: found again at each result
        self._steps = None if auto_calibrated(self.settings) else StepDetector(self.settings)
        # the bias found from the walk so far, or an adaptive heading filtered both ways,
        # changes as the walk grows: the heading is worked out again at each result
        self._auto = self.settings.gyro_bias == "auto" or not headings.continuable(
            self.method, self.settings)
        self._filter = None if self._auto else headings.HeadingFilter(
            self.method, self.settings, bias=float(self.settings.gyro_bias))
        self._heading = Growing(np.float64)

    def feed(self, records: np.ndarray) -> None:
        if len(records) == 0:
            return
        done = self._elapsed.view()
        prev_e = int(done[-1]) if len(done) else 0
        e = elapsed_ticks_from(records["timestamp"], self._last_tick, prev_e)
        dt = intervals_s(e, prev_e if self._last_tick is not None else None)
        t = e / walklog.TICKS_PER_SECOND
        self._last_tick = int(records["timestamp"][-1])
        self._elapsed.append(e)
        self._records.append(records)
        if self._steps is not None:
            self._steps.feed(records, t, dt)
        if self._filter is not None:
            self._heading.append(self._filter.run(records, dt))

    def walk(self) -> Walk:
        """The walk so far: the records fed, as a read-only view (no copy of the walk)."""
        w = Walk(self._records.view(), self.source, "live")
        # the elapsed ticks were carried forward chunk by chunk, equal to the walk's own
        # (`Walk.elapsed_ticks`): not worked out again over the whole walk at every result
        w.__dict__["elapsed_ticks"] = self._elapsed.view()
        return w

    def result(self, final: bool = False) -> Processed:
        """What `process` gives on the records fed so far (`final`: the walk has ended, so
        the last swing lobe closes)."""
        w = self.walk()
        if self._steps is None or dead_legs(w, self.settings) is not None:
            steps = None                # found again from the walk so far, as `process` does
        else:
            if final:
                self._steps.finish()
            steps = self._steps.steps(w.t_s)
        if steps is None or self._filter is None or (
                self.method != "gyro" and headings.compass_problem(w) is not None):
            return process(w, self.settings, self.method, steps=steps)
        h = self._heading.view()
        route = build_route(w, steps, h)
        return Processed(w, self.settings, self.method, h, float(self.settings.gyro_bias),
                         route, step_notes(steps) + gap_notes(w, self.method))


class Growing:
    """An array that grows at its end (the live walk): an append copies only the new items
    (the capacity doubles), and `view()` is the filled part, read-only — a prefix that
    later appends never change, so a route handed to a view stays as it was. Concatenating
    the chunks at every result copied the whole walk (16 ms at 120,000 records, holding the
    interpreter all along)."""

    def __init__(self, dtype):
        self._a = np.zeros(0, dtype=dtype)
        self.n = 0

    def append(self, x: np.ndarray) -> None:
        need = self.n + len(x)
        if need > len(self._a):
            grown = np.empty(max(need, 2 * len(self._a), 1024), dtype=self._a.dtype)
            grown[:self.n] = self._a[:self.n]
            self._a = grown
        self._a[self.n:need] = x
        self.n = need

    def view(self) -> np.ndarray:
        v = self._a[:self.n]
        v.flags.writeable = False
        return v


_warmed = False
_warm_lock = threading.Lock()


def warmed() -> bool:
    """Whether `warm_up` has run in this process (a call now returns at once)."""
    return _warmed


def warm_up() -> bool:
    """Load the compiled kernels of the decoder, the step detectors and every heading method
    now (about a second), on a tiny walk, so that a long walk opened later does not wait for
    them. For an application to call in the background after it starts; once per process.
    Returns False where numba is not available."""
    with _warm_lock:        # a second caller waits for the first instead of repeating it
        return _warm_up()


def _warm_up() -> bool:
    global _warmed
    from .. import _jit
    if _warmed:
        return True
    if not _jit.active() and _jit.aot_ready():
        _warmed = True          # compiled ahead of time: nothing to compile or load
        return True
    if not _jit.activate():
        return _warmed
    from ..formats.records import encode_records
    from ..formats.walklog_scan import decode_bytes
    from ..formats.walklog_stream import StreamDecoder
    from ..settings import METHODS
    from ..sim.synthetic import random_records
    data = bytearray(encode_records(random_records(400)))
    data[1000:1003] = b"\xab\xab\x00"          # damage: the scanner's resync paths too
    walk = Walk(decode_bytes(bytes(data)).records)
    # a log read from a file or a serial line scans a writable buffer: its own compiled form
    stream = StreamDecoder()
    for i in range(0, len(data), 3000):
        stream.feed(bytes(data[i:i + 3000]))
    stream.finish()
    live = LiveProcessor(Settings(), source="warm-up")
    live.feed(walk.records[:200])
    live.feed(walk.records[200:])
    live.result()
    for m in METHODS:
        process(walk, Settings(method=m))
    for extra in ({"step_method": "zero_crossing"}, {"stride_mode": "swing"},
                  {"step_sensor": "accnorm"}, {"gyro_bias": "auto"}):
        process(walk, Settings(**extra))
    _warmed = True
    return True
