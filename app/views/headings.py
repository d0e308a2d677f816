"""The heading plots (thesis §6.3, §7.5, Figures 66–75): the heading over time of any chosen
methods together, and beneath it the raw sensors — the tilt-compensated compass, the 2-D
compass of Eq. 4.2 and the integrated gyro — on a time axis linked to the step signal plot.

The series come from `sims_core.processing.heading.heading_series` in a background task (a
long walk's seven methods take a while) and are drawn wrapped to [0, 360) with the wrap
jumps broken, peak-free subsampled and clipped to the view. Moving the mouse over either
plot sets the document's time cursor (the route shows where the walker was); the replay's
time is a line on both.
"""
from __future__ import annotations

import functools

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt
from PySide6.QtGui import QColor
from PySide6.QtWidgets import QCheckBox, QHBoxLayout, QLabel, QVBoxLayout, QWidget

from sims_core.settings import METHODS

from .steady import SteadyText
from .throttle import ZoomDownsampling, live_time_end, on_screen

from .. import theme

#: a colour per method, the same in both plots (the light theme's; `theme` has both)
METHOD_COLOURS = theme.METHOD_COLOURS[False]
#: the heading axis: every quarter labelled with its compass point
HEADING_TICKS = [(0, "0 N"), (90, "90 E"), (180, "180 S"), (270, "270 W"), (360, "360 N")]
#: the lower plot: what the fusion methods start from
RAW = (("compass", "compass (tilt-compensated)"), ("compass2d", "2-D compass (Eq. 4.2)"),
       ("gyro", "integrated gyro"))
CURSOR_PEN = pg.mkPen("#CC79A7", width=1.5)
REPLAY_PEN = pg.mkPen("#0072B2", width=2)


def _swatch(colour: str):
    """A short thick line of `colour`: a check box's legend mark."""
    from PySide6.QtGui import QIcon, QPainter, QPixmap
    pm = QPixmap(18, 10)
    pm.fill(Qt.GlobalColor.transparent)
    q = QPainter(pm)
    q.fillRect(1, 3, 16, 4, QColor(colour))
    q.end()
    return QIcon(pm)


def wrapped_with_breaks(h: np.ndarray, before: float = np.nan) -> np.ndarray:
    """An unwrapped heading as [0, 360) with NaN where it wraps (no line across the plot);
    before: the wrapped heading of the record ahead of h[0], when h continues a series."""
    w = np.mod(h, 360.0)               # a new array: the NaN go into it
    jump = np.abs(np.diff(np.r_[before, w])) > 180.0     # NaN (none before): no jump
    w[jump] = np.nan
    return w


def widened_breaks(w: np.ndarray, ds: int) -> np.ndarray:
    """`w` (wrapped, NaN at its breaks) with each break widened to `ds` samples either
    side (ds ≤ 1: `w` itself)."""
    if ds <= 1:
        return w
    nan = np.isnan(w)
    if not nan.any():
        return w
    # a run of ds NaN before and after each NaN: a sliding maximum of the NaN mask
    k = np.convolve(nan.astype(np.int8), np.ones(2 * ds - 1, np.int8), mode="same") > 0
    out = w.copy()
    out[k] = np.nan
    return out


def _series_job(job, walk, settings, methods, given=None):
    """The heading series of `methods` (and those `given` already), each with its drawn
    form: wrapping a long walk's series takes longer than the window may stall."""
    from sims_core.errors import SimsError
    from sims_core.processing import heading
    out, errors = dict(given or {}), {}
    if methods:
        try:
            bias = heading.effective_gyro_bias(walk, settings).value
            series, errors = heading.heading_series_of(walk, settings, methods, bias=bias,
                                                       check=job.check)
            out.update(series)
        except SimsError as e:          # the inputs themselves (a calibration file)
            errors = {m: str(e) for m in methods}
    drawn = {}
    for m, h in out.items():
        job.check()
        drawn[m] = wrapped_with_breaks(h)
    return out, errors, drawn


class _Continued:
    """One method's heading of a streamed walk so far, and the filter that continues it.

    The methods are causal: a record's heading depends on the records before it alone, so
    while the rig streams each refresh runs the filter over the new records only (the whole
    walk's series, eight methods twice a second, held the interpreter long enough to stall
    the window). Used only from the worker, one task at a time."""

    def __init__(self, session, key, method, settings):
        from sims_core.processing import heading
        from sims_core.processing.pipeline import Growing
        self.session, self.key = session, key
        self.filter = heading.HeadingFilter(method, settings,
                                            bias=float(settings.gyro_bias))
        self._h, self._drawn = Growing(np.float64), Growing(np.float64)
        self.last = np.nan          # the previous record's heading in [0, 360)

    @property
    def n(self) -> int:
        return self._h.n

    @property
    def h(self) -> np.ndarray:
        return self._h.view()

    @property
    def drawn(self) -> np.ndarray:
        return self._drawn.view()

    def extend(self, walk) -> None:
        recs, dt = walk.records[self.n:], walk.dt_s[self.n:]
        if not len(recs):
            return
        out = np.asarray(self.filter.run(recs, dt), dtype=np.float64)
        self._h.append(out)
        self._drawn.append(wrapped_with_breaks(out, self.last))
        self.last = float(np.mod(out[-1], 360.0))


def _live_series_job(job, walk, settings, methods, continued, session, given=None):
    """`_series_job` for a streamed walk: each method continued from where it stopped (one
    that cannot be, the adaptive heading filtered both ways, worked out again)."""
    from sims_core.errors import SimsError
    from sims_core.processing import heading
    out, errors = dict(given or {}), {}
    drawn = {m: wrapped_with_breaks(h) for m, h in out.items()}
    again = [m for m in methods if not heading.continuable(m, settings)]
    if again:
        series, errs = heading.heading_series_of(walk, settings, again, check=job.check)
        errors.update(errs)
        for m, h in series.items():
            out[m], drawn[m] = h, wrapped_with_breaks(h)
            continued.pop(m, None)
    for m in methods:
        if m in again:
            continue
        job.check()
        key = _heading_key(settings, m)
        c = continued.get(m)
        try:
            if c is None or c.session is not session or c.key != key or c.n > len(walk):
                c = _Continued(session, key, m, settings)
            c.extend(walk)
        except SimsError as e:
            errors[m] = str(e)
            continue
        continued[m] = c
        out[m], drawn[m] = c.h, c.drawn
    return out, errors, drawn


#: constants that belong to one method alone: changing them recomputes no other method
OWN = {"kalman": ("kalman_",), "complementary": ("comp_z",),
       "compensating": ("comp_field", "comp_c"), "toggle": ("toggle_",),
       "adaptive": ("adaptive_",)}


def _owned_by(name: str) -> str | None:
    for method, keys in OWN.items():
        if any(name == k or (k.endswith("_") and name.startswith(k)) for k in keys):
            return method
    return None


@functools.lru_cache(maxsize=256)
def _heading_key(settings, method: str) -> tuple:
    """The settings `method`'s series depends on: every heading setting except the
    constants of the other methods (a step threshold changes none of them)."""
    from ..document.changes import setting_kind
    return tuple(sorted((k, v) for k, v in settings.to_dict().items()
                        if setting_kind(k) == "heading" and k != "method"
                        and _owned_by(k) in (None, method)))


class HeadingView(QWidget):
    def __init__(self, doc, link_to=None, parent=None):
        super().__init__(parent)
        self.doc = doc
        self.setObjectName("headingView")
        self.chosen = {doc.settings.method, "compass"}
        # the method the route follows is always among those shown: when a preset or the
        # method chooser picks another, it takes the old one's place (one the user ticked
        # stays)
        self._method = doc.settings.method
        self._follower = self._method      # shown because the route follows it, not ticked
        self.boxes = {}
        row = QHBoxLayout()
        row.setContentsMargins(4, 0, 4, 0)
        row.addWidget(QLabel("Methods:"))
        self.dark = False
        for m in METHODS:
            b = QCheckBox(m)
            b.setObjectName(f"headingMethod_{m}")
            b.setChecked(m in self.chosen)
            # the text in the palette's own colour (contrast), the method's colour in a
            # line beside it: the row is the upper plot's legend
            b.setIcon(_swatch(METHOD_COLOURS.get(m, "#404040")))
            b.setToolTip(f"Show the {m} heading in the upper plot")
            b.toggled.connect(lambda on, m=m: self.set_method_shown(m, on))
            row.addWidget(b)
            self.boxes[m] = b
        row.addStretch(1)
        self.unwrap = QCheckBox("Unwrapped")
        self.unwrap.setObjectName("headingUnwrap")
        self.unwrap.setToolTip("Draw the headings continuous (turns add up past 360°) "
                               "instead of wrapped to 0-360°")
        self.unwrap.toggled.connect(self._unwrap_toggled)
        row.addWidget(self.unwrap)
        # its text changes with every batch of a stream: a label there laid the window out
        self.info = SteadyText(sample="120,000 records · 3600 s",
                               align=Qt.AlignmentFlag.AlignRight)
        self.info.setObjectName("headingInfo")
        row.addWidget(self.info)

        self.glw = pg.GraphicsLayoutWidget()
        self.glw.setAccessibleName("Heading plots")
        self.glw.setAccessibleDescription("Each method's heading over the walk, and their "
                                          "differences")
        self.glw.setBackground(theme.PLOT[False]["background"])
        self.glw.setMinimumHeight(220)      # two plots that read (the dock scrolls below)
        self.upper = self.glw.addPlot(row=0, col=0)
        self.lower = self.glw.addPlot(row=1, col=0)
        self.lower.setXLink(self.upper)
        if link_to is not None:
            # the same time range as the step signal, value for value (pyqtgraph's own link
            # lines views up on screen, which is wrong for plots in different docks)
            self._syncing = False
            other = link_to.getViewBox()

            def follow(src, dst):
                def run(_vb, rng):
                    if self._syncing:
                        return
                    self._syncing = True
                    try:
                        if tuple(dst.viewRange()[0]) != tuple(rng):
                            dst.setXRange(*rng, padding=0.0)
                    finally:
                        self._syncing = False
                return run
            other.sigXRangeChanged.connect(follow(other, self.upper.vb))
            self.upper.vb.sigXRangeChanged.connect(follow(self.upper.vb, other))
        for p, title in ((self.upper, "methods"), (self.lower, "sensors")):
            p.showGrid(x=True, y=True, alpha=0.2)
            p.setMouseEnabled(x=True, y=False)
            p.setLabel("left", title, units="°")
            p.getAxis("left").enableAutoSIPrefix(False)
            p.setYRange(0, 360, padding=0.02)
            p.getAxis("left").setTicks([HEADING_TICKS, []])
            p.getAxis("left").setStyle(hideOverlappingLabels=False)
            # one width for both: the plots are linked in time across the screen, and
            # axes of different widths would shift one's range against the other's
            p.getAxis("left").setWidth(64)
        self.lower.setLabel("bottom", "time", units="s")
        self.curves = {}
        for m in METHODS:
            # one pixel wide: a wider antialiased pen leaves Qt's fast path for hairlines,
            # and 4,000 samples of a noisy heading then cost 600 ms a paint, not 2 ms
            # (measured offscreen, 700 x 220 px)
            # no dynamic range limit: headings lie in 0-360 by construction, and the limit
            # had every new series' bounds found over the whole walk (2 ms a curve at
            # 120,000 records, twice a second while streaming)
            c = pg.PlotDataItem(pen=pg.mkPen(METHOD_COLOURS.get(m, "#404040"), width=1),
                                name=m, connect="finite", dynamicRangeLimit=None)
            c.setClipToView(True)
            c.setVisible(False)
            self.upper.addItem(c)
            self.curves[m] = c
        self.raw = {}
        for m, label in RAW:
            c = pg.PlotDataItem(pen=pg.mkPen(METHOD_COLOURS[m], width=1), name=label,
                                connect="finite", dynamicRangeLimit=None)
            c.setClipToView(True)
            self.lower.addItem(c)
            self.raw[m] = c
        self._zoom_ds = [ZoomDownsampling(self.upper.vb, lambda: self.curves.values(), doc,
                                          "subsample"),
                         ZoomDownsampling(self.lower.vb, lambda: self.raw.values(), doc,
                                          "subsample")]
        # a zoom that changes the subsampling widens the wraps' breaks to match
        for vb in (self.upper.vb, self.lower.vb):
            vb.sigXRangeChanged.connect(lambda *_: self._rebreak())
        self._broken: dict = {}             # curve id → (series, step) its breaks are for
        self.cursor_lines, self.replay_lines = [], []
        for p in (self.upper, self.lower):
            cl = pg.InfiniteLine(angle=90, movable=False, pen=CURSOR_PEN)
            rl = pg.InfiniteLine(angle=90, movable=False, pen=REPLAY_PEN)
            for ln in (cl, rl):
                ln.setVisible(False)
                ln.setZValue(20)
                p.addItem(ln, ignoreBounds=True)
            self.cursor_lines.append(cl)
            self.replay_lines.append(rl)
        # the lower plot's legend, above the plots (a legend on a plot covers its data)
        self.sensors = QLabel()
        self.sensors.setObjectName("headingSensors")
        self._sensor_legend()
        lay = QVBoxLayout(self)
        lay.setContentsMargins(2, 2, 2, 2)
        lay.addLayout(row)
        lay.addWidget(self.sensors)
        lay.addWidget(self.glw, 1)
        self.glw.scene().sigMouseMoved.connect(self._mouse)

        self._series: dict = {}       # method → unwrapped heading drawn (or about to be)
        self._continued: dict = {}    # method → _Continued, while the rig streams
        self._keys: dict = {}         # method → (walk, settings) its series was computed at
        self._wrapped: dict = {}      # method → its series as drawn (wrapped, breaks as NaN)
        self._drawn: dict = {}        # (curve set, method) → the series it was last given
        self._task = None
        self._stale = True
        self.computed = 0             # series computed (tests: a step change computes none)
        doc.loaded.connect(self._changed)
        # while streaming, every method's series is continued over the new records at most
        # LIVE_PLOT_HZ a second (the route follows the records ten times a second)
        from .throttle import Throttle
        self._live_changed = Throttle(self, self._changed, lambda: doc.live is not None)
        doc.routeChanged.connect(self._live_changed)
        doc.cursorChanged.connect(self._cursor)
        doc.replayChanged.connect(self._replay)
        doc.settingsChanged.connect(self._method_follows)
        doc.loaded.connect(self._method_follows)

    # --- choosing ---------------------------------------------------------------------------
    def set_method_shown(self, method: str, on: bool, follow: bool = False) -> None:
        if not follow and method == self._follower:
            self._follower = None               # the user's choice from now on
        if on:
            self.chosen.add(method)
        else:
            self.chosen.discard(method)
        b = self.boxes[method]
        if b.isChecked() != on:
            b.blockSignals(True)
            b.setChecked(on)
            b.blockSignals(False)
        self._changed()

    def _method_follows(self) -> None:
        m = self.doc.settings.method
        if m == self._method:
            return
        self._method = m
        old, self._follower = self._follower, None
        if old is not None and old != "compass":
            self.set_method_shown(old, False, follow=True)
        if m not in self.chosen:
            self._follower = m
            self.set_method_shown(m, True, follow=True)

    def shown_methods(self) -> list:
        return [m for m in METHODS if m in self.chosen]

    # --- the document → the plots ---------------------------------------------------------
    def showEvent(self, ev):
        super().showEvent(ev)
        self.catch_up()

    def catch_up(self) -> None:
        """On screen again (shown, or its tab brought up): draw what was skipped."""
        # (the dock said its tab came up: its region may not be laid out yet)
        if self._stale and self.isVisible():
            self._changed(force=True)

    def _changed(self, force: bool = False) -> None:
        doc = self.doc
        if doc.walk is None or doc.processed is None:
            return
        if not force and not on_screen(self):          # a hidden plot does no work; it catches up on show
            self._stale = True
            return
        self._stale = False
        def key_for(m, settings=doc.settings):
            return (id(doc.walk), len(doc.walk), _heading_key(settings, m))
        # the series shown stay until their successors arrive (no blank plot meanwhile)
        want = [m for m in METHODS if (m in self.chosen or m in dict(RAW))
                and self._keys.get(m) != key_for(m)]
        # the document already has the current method's series
        m = doc.processed.method
        given = {}
        if m in want and key_for(m, doc.processed.settings) == key_for(m):
            given[m] = doc.processed.heading
            want.remove(m)
        if want or given:
            # a streamed walk with a set bias: each method continues from where it stopped
            # (one task at a time: the filters carry on from their state; the throttle
            # calls again within half a second)
            live = doc.live is not None and doc.settings.gyro_bias != "auto"
            if self._task is not None and self._task.running:
                if live:
                    return
                self._task.cancel()
            asked = {m: key_for(m) for m in (*want, *given)}

            def done(result, asked=asked, computed=len(want)):
                series, errors, drawn = result
                now = [m for m in series if asked[m] == key_for(m)]
                self.computed += len([m for m in now if m not in given])
                for m in now:
                    self._series[m] = series[m]
                    self._wrapped[m] = drawn[m]
                    self._keys[m] = asked[m]
                self._draw(errors)
            if live:
                self._task = doc.run(_live_series_job, doc.walk, doc.settings, want,
                                     self._continued, doc.live, given, done=done,
                                     name="computing the heading series")
            else:
                self._continued.clear()
                self._task = doc.run(_series_job, doc.walk, doc.settings, want, given,
                                     done=done, name="computing the heading series")
        self._draw({})

    def _draw(self, errors: dict) -> None:
        t = self.doc.walk.t_s
        self._time_range(t)
        ds = self._zoom_ds[0].step()                # of the range shown
        for curves, shown in ((self.curves, self.chosen), (self.raw, set(dict(RAW)))):
            for m, c in curves.items():
                on = m in shown and m in self._series
                c.setVisible(on)
                h = self._series.get(m)
                # a curve is given data only when its series is new (a step change, a
                # replay, a hover leave them as they are)
                if on and self._drawn.get((id(curves), m)) is not h:
                    c.setDownsampling(ds=ds, auto=False, method="subsample")
                    c.setData(t, self.drawn_series(m))
                    self._drawn[(id(curves), m)] = h
        for z in self._zoom_ds:             # to what the view shows now
            z.apply()
        self._rebreak()
        self._legend()
        msg = "; ".join(f"{m}: {e}" for m, e in errors.items())
        self.info.setText(msg or f"{len(t):,} records · {self.doc.walk.duration_s:.0f} s")

    def _time_range(self, t) -> None:
        """The whole walk on a new walk (the step signal, linked, may not have drawn yet);
        a growing one extends in growing steps (`live_time_end`)."""
        if not len(t):
            return
        t0, t1 = float(t[0]), float(t[-1])
        lo, hi = self.upper.vb.viewRange()[0]
        if self.doc.live is not None:
            if t1 > hi or getattr(self, "_ranged_t0", None) != t0:
                self._ranged_t0 = t0
                self.upper.setXRange(t0, live_time_end(t0, t1), padding=0.0)
        elif getattr(self, "_ranged_for", None) is not self.doc.walk:
            self._ranged_for = self.doc.walk
            self.upper.setXRange(t0, t1, padding=0.01)

    def _legend(self) -> None:
        """(The method check boxes, each with its line's colour, are the upper plot's
        legend; the lower plot's is the line of text above the plots.)"""

    def _sensor_legend(self) -> None:
        cols = theme.METHOD_COLOURS[self.dark]
        self.sensors.setText("Lower plot, the sensors: " + " &nbsp; ".join(
            f"<span style='color:{cols[m]}'>▬▬</span> {label}" for m, label in RAW))

    def set_dark(self, dark: bool) -> None:
        """The plots and the methods' colours in the dark (or light) theme."""
        self.dark = bool(dark)
        cols = theme.METHOD_COLOURS[self.dark]
        theme.style_plot(self.glw, self.dark)
        for m, c in self.curves.items():
            c.setPen(pg.mkPen(cols.get(m, "#808080"), width=1))
        for m, c in self.raw.items():
            c.setPen(pg.mkPen(cols[m], width=1))
        for m, b in self.boxes.items():
            b.setIcon(_swatch(cols.get(m, "#808080")))
        self._sensor_legend()

    def _unwrap_toggled(self, on: bool) -> None:
        """Wrapped to 0-360° with the compass points, or continuous with the view fitted."""
        self._drawn = {}
        for p in (self.upper, self.lower):
            if on:
                p.getAxis("left").setTicks(None)
                p.enableAutoRange(axis="y")
            else:
                p.getAxis("left").setTicks([HEADING_TICKS, []])
                p.setYRange(0, 360, padding=0.02)
        if self.doc.walk is not None and self._series:
            self._draw({})

    def _rebreak(self) -> None:
        """Wrapped curves drawn every `ds`-th sample (pyqtgraph's subsampling) keep their
        breaks at 0/360°: each break is widened to `ds` samples either side, so a sample
        drawn falls in it and no line crosses the plot (a wall) at a wrap."""
        if self.unwrap.isChecked() or self.doc.walk is None:
            return
        t = self.doc.walk.t_s
        for curves in (self.curves, self.raw):
            for m, c in curves.items():
                if not c.isVisible() or m not in self._wrapped or \
                        len(self._wrapped[m]) != len(t):
                    continue            # (a stream's series catching up with its times)
                ds = int(c.opts["downsample"] or 1)
                key = (id(self._wrapped[m]), ds)
                if self._broken.get(id(c)) == key:
                    continue
                self._broken[id(c)] = key
                c.setData(t, widened_breaks(self._wrapped[m], ds))

    def drawn_series(self, m: str):
        """What a curve of method `m` is given: wrapped with breaks, or unwrapped."""
        return self._series[m] if self.unwrap.isChecked() else self._wrapped[m]

    # --- the time cursor and the replay ---------------------------------------------------
    def _mouse(self, pos) -> None:
        for p in (self.upper, self.lower):
            if p.sceneBoundingRect().contains(pos):
                t = p.vb.mapSceneToView(pos).x()
                self.doc.set_cursor(t)
                return
        self.doc.set_cursor(None)

    def leaveEvent(self, ev):
        super().leaveEvent(ev)
        self.doc.set_cursor(None)

    def _cursor(self, t) -> None:
        for ln in self.cursor_lines:
            ln.setVisible(t is not None)
            if t is not None:
                ln.setValue(t)

    def _replay(self) -> None:
        t = self.doc.replay_t
        for ln in self.replay_lines:
            ln.setVisible(t is not None)
            if t is not None:
                ln.setValue(t)

    def series(self, method: str):
        """The unwrapped heading drawn for `method` at the current settings (None: not
        computed yet)."""
        doc = self.doc
        if doc.walk is None or self._keys.get(method) != (
                id(doc.walk), len(doc.walk), _heading_key(doc.settings, method)):
            return None
        return self._series.get(method)

