"""At most so many redraws a second while the rig streams.

A live walk grows ten times a second; the route follows every time, but a plot of the whole
signal (tens of thousands of samples, re-ranged axes) need not, and its time axis extends in
growing steps (`live_time_end`): `Throttle(fn, hz)` calls
`fn` at once when it last ran long enough ago, otherwise once when that time has come —
never more often, and never loses the last call. Outside live mode it calls through.

`ZoomDownsampling` keeps a whole-walk plot's curves at a few thousand samples across what
is visible: the whole walk cheap to draw, a zoom into seconds of it at every sample.
"""
from __future__ import annotations

import time

import numpy as np
from PySide6.QtCore import QTimer

#: redraws a second of a whole-walk plot while streaming
LIVE_PLOT_HZ = 2.0


class Throttle:
    def __init__(self, parent, fn, live, hz: float = LIVE_PLOT_HZ):
        self.fn, self.live, self.period = fn, live, 1.0 / hz
        self.last = 0.0
        self.timer = QTimer(parent)
        self.timer.setSingleShot(True)
        self.timer.timeout.connect(self._run)

    def __call__(self, *args) -> None:
        if not self.live():
            self.timer.stop()
            self._run()
            return
        wait = self.period - (time.monotonic() - self.last)
        if wait <= 0:
            self.timer.stop()
            self._run()
        elif not self.timer.isActive():
            self.timer.start(max(1, int(wait * 1000)))

    def _run(self) -> None:
        self.last = time.monotonic()
        self.fn()


#: a growing walk's time axis ends at the next of these lengths (minutes), then at whole
#: hours: each new range redraws the axes and every curve of the whole-walk plots (about
#: 100 ms with the step signal and heading plots on screen), so it moves nine times in the
#: first hour, not sixty
LIVE_SPANS_MIN = (1, 2, 5, 10, 15, 20, 30, 45, 60)


def live_time_end(t0: float, t1: float) -> float:
    """Where the time axis of a walk streamed since t0 and now at t1 ends (s)."""
    elapsed = t1 - t0
    for minutes in LIVE_SPANS_MIN:
        if elapsed < 60.0 * minutes:
            return t0 + 60.0 * minutes
    return t0 + 3600.0 * (elapsed // 3600.0 + 1)


def on_screen(widget) -> bool:
    """Shown and not covered: a dock behind another tab counts as hidden (`isVisible` alone
    says True for it). Docks call `catch_up()` of their widget when their tab comes up."""
    return widget.isVisible() and not widget.visibleRegion().isEmpty()


#: at most this many samples of a curve drawn across the visible time (a plot is at most a
#: few thousand pixels wide; peak downsampling keeps each bin's highest and lowest) …
VISIBLE_SAMPLES = 4_000
#: … and at most this many per pixel of the plot's width: a noisy heading zigzagging over
#: the whole height cost 60-80 ms a paint at 4,000 samples across a 600 px dock
SAMPLES_PER_PX = 3


def visible_step(t, lo: float, hi: float, cap: int | None = None) -> int:
    """The downsampling factor that leaves about `cap` of the samples at times `t` (sorted)
    inside [lo, hi]: a whole long walk is drawn from a few thousand, a zoom into seconds of
    it from every sample."""
    if not len(t):
        return 1
    n = int(np.searchsorted(t, hi, "right") - np.searchsorted(t, lo, "left"))
    return max(1, n // (cap or VISIBLE_SAMPLES))


class ZoomDownsampling:
    """Keeps the curves of a plot downsampled to what its visible time range shows: set
    again when the range changes, so a zoom brings back the detail the whole walk left
    out (pyqtgraph's automatic mode does the same but only once the view has a range,
    which made a long walk's first paint draw every sample)."""

    def __init__(self, viewbox, curves, doc, method: str):
        """curves() gives the curves, drawn over the open walk's times (`doc.walk.t_s`)."""
        self.vb, self.curves, self.doc, self.method = viewbox, curves, doc, method
        viewbox.sigXRangeChanged.connect(lambda *_: self.apply())

    def times(self):
        return self.doc.walk.t_s if self.doc.walk is not None else np.zeros(0)

    def step(self, lo: float | None = None, hi: float | None = None) -> int:
        """The factor for the visible time range (or for [lo, hi], a range about to be
        shown)."""
        if lo is None or hi is None:
            lo, hi = self.vb.viewRange()[0]
        width = self.vb.width()
        cap = min(VISIBLE_SAMPLES, max(300, int(SAMPLES_PER_PX * width))) if width > 0 \
            else VISIBLE_SAMPLES
        return visible_step(self.times(), lo, hi, cap)

    def apply(self) -> int:
        """Each curve to the factor of the visible range (only those it changes)."""
        ds = self.step()
        for c in self.curves():
            o = c.opts
            if o["downsample"] != ds or o["autoDownsample"] or o["downsampleMethod"] != \
                    self.method:
                c.setDownsampling(ds=ds, auto=False, method=self.method)
        return ds
