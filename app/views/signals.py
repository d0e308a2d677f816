"""The step signal plot (thesis §4.8.1): the chosen step sensor's signal over time, the
threshold as a line to drag, and the detected steps as marks.

Dragging the line sets the sensor's threshold setting through the document's one settings
path (`Document.set_setting`, the undo stack) at most MAX_RATE_HZ times a second while it
moves and once when it is let go; a whole drag is one undo step. A numeric re-arm level is
a dashed line dragged the same way. The route recomputes through the document as for any
other setting. Items are created once and updated with `setData`; a long walk's steps are
drawn as two paths of ticks (one per leg) rather than a mark each.
"""
from __future__ import annotations

import dataclasses
import time

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QTimer, Qt
from PySide6.QtWidgets import QVBoxLayout, QWidget

from sims_core.errors import SimsError

from .steady import SteadyText
from .throttle import Throttle, ZoomDownsampling, live_time_end, on_screen

#: the setting the threshold line drives, per step sensor
THRESHOLD_SETTING = {"legs": "leg_threshold", "accnorm": "accnorm_threshold",
                     "accz": "accz_threshold"}
#: what the plotted signal is, per step sensor
SIGNAL_LABEL = {"legs": ("gyro − rest", "counts"),
                "accnorm": ("|a|", "g"), "accz": ("acc z", "g")}
MAX_RATE_HZ = 30            # threshold updates a second while the line is dragged
LEG_COLOURS = ("#0072B2", "#D55E00")     # left, right (Okabe & Ito)
TORSO_COLOUR = "#009E73"
THRESHOLD_COLOUR = "#b00020"
REFERENCE_COLOUR = "#7f3fbf"
#: the re-arm setting the dashed line drives, per step sensor
REARM_SETTING = {"legs": "leg_rearm", "accnorm": "accnorm_rearm", "accz": "accz_rearm"}



#: steps above which the marks share one brush
MANY_MARKS = 1_000

class _LegendText:
    """The signal plot's legend as the line of text above it (what pyqtgraph's legend was
    asked to show: a curve and its name)."""

    def __init__(self, view):
        self.view = view

    def clear(self):
        self.view._legend_rows = []
        self.view.legend.setText("")

    def addItem(self, curve, name):               # noqa: N802 (pyqtgraph's name)
        rows = getattr(self.view, "_legend_rows", [])
        colour = curve.opts["pen"].color().name() if hasattr(curve.opts.get("pen"), "color") \
            else "#808080"
        rows.append(f"<span style='color:{colour}'>▬▬</span> {name}")
        self.view._legend_rows = rows
        self.view.legend.setText(" &nbsp; ".join(rows + ["<span style='color:#b00020'>━"
                                                         "</span> threshold (drag it)"]))


class SignalsView(QWidget):
    def set_dark(self, dark: bool) -> None:
        """The plot in the dark (or light) theme; the steps' marks outlined to match."""
        from .. import theme
        theme.style_plot(self.plot, dark)
        self.mark_pen.setColor(pg.mkColor("#e8e8e8" if dark else "#202020"))
        self.marks.setPen(self.mark_pen)

    def __init__(self, doc, parent=None):
        super().__init__(parent)
        self.doc = doc
        self.setObjectName("signalsView")
        self.plot = pg.PlotWidget(background="#fbfbf8")
        self.plot.setObjectName("signalsPlot")
        self.plot.showGrid(x=True, y=True, alpha=0.2)
        self.plot.setLabel("bottom", "time", units="s")
        self.plot.setMouseEnabled(x=True, y=False)
        self.plot.getAxis("left").enableAutoSIPrefix(False)
        # (no legend on the plot, where it covered the peaks: a line of text above it)
        self.plot.setMinimumHeight(180)     # its axis label whole (the dock scrolls below)
        self.pens = {c: pg.mkPen(c, width=1) for c in (*LEG_COLOURS, TORSO_COLOUR)}
        self.curves = []
        for name, colour in (("left leg", LEG_COLOURS[0]), ("right leg", LEG_COLOURS[1])):
            c = pg.PlotDataItem(pen=self.pens[colour], name=name)
            c.setClipToView(True)
            self.plot.addItem(c)
            self.curves.append(c)
        self._zoom_ds = ZoomDownsampling(self.plot.getPlotItem().vb, lambda: self.curves, doc,
                                         "peak")
        self.mark_brushes = [pg.mkBrush(LEG_COLOURS[0]), pg.mkBrush(LEG_COLOURS[1]),
                             pg.mkBrush(TORSO_COLOUR)]
        self.mark_pen = pg.mkPen("#202020", width=0.8)
        self.marks = pg.ScatterPlotItem(size=7, symbol="t1", pen=self.mark_pen,
                                        brush=self.mark_brushes[2], name="steps")
        self.plot.addItem(self.marks)
        self.line = pg.InfiniteLine(angle=0, movable=True,
                                    pen=pg.mkPen(THRESHOLD_COLOUR, width=2),
                                    hoverPen=pg.mkPen(THRESHOLD_COLOUR, width=4),
                                    label="threshold {value:.3g}",
                                    labelOpts=dict(position=0.02, color=THRESHOLD_COLOUR,
                                                   fill=pg.mkBrush(255, 255, 255, 210),
                                                   anchors=[(0, 1), (0, 1)]))
        self.line.setZValue(10)
        self.plot.addItem(self.line)
        # the re-arm level, when it is a number of its own (dashed, dragged as the threshold)
        self.rearm_line = pg.InfiniteLine(angle=0, movable=True,
                                          pen=pg.mkPen(THRESHOLD_COLOUR, width=1.5,
                                                       style=Qt.PenStyle.DashLine),
                                          hoverPen=pg.mkPen(THRESHOLD_COLOUR, width=3),
                                          label="re-arm {value:.3g}",
                                          labelOpts=dict(position=0.12, color=THRESHOLD_COLOUR,
                                                         fill=pg.mkBrush(255, 255, 255, 210),
                                                         anchors=[(0, 0), (0, 0)]))
        self.rearm_line.setZValue(9)
        self.rearm_line.setVisible(False)
        self.plot.addItem(self.rearm_line)
        for ln in (self.line, self.rearm_line):
            ln.sigPositionChanged.connect(lambda *_, ln=ln: self._moved(ln))
            ln.sigPositionChangeFinished.connect(lambda *_, ln=ln: self._let_go(ln))
        # many detected steps as one path of ticks (a mark per step costs pyqtgraph a
        # Python loop per paint); the reference's steps as ticks along the top. One-pixel
        # pens: Qt strokes wider lines through its general filler, and a 10-hour walk's
        # 30,000 ticks made the plot's paint 1.3 s
        self.ticks = pg.PlotCurveItem(pen=pg.mkPen(TORSO_COLOUR, width=1), connect="pairs",
                                      skipFiniteCheck=True)
        self.ticks_r = pg.PlotCurveItem(pen=pg.mkPen(LEG_COLOURS[1], width=1),
                                        connect="pairs", skipFiniteCheck=True)
        self.plot.addItem(self.ticks)
        self.plot.addItem(self.ticks_r)
        self.ref_ticks = pg.PlotCurveItem(pen=pg.mkPen(REFERENCE_COLOUR, width=1),
                                          connect="pairs", skipFiniteCheck=True,
                                          name="reference steps")
        self.plot.addItem(self.ref_ticks)
        self.cursor_line = pg.InfiniteLine(angle=90, movable=False,
                                           pen=pg.mkPen("#CC79A7", width=1.5))
        self.replay_line = pg.InfiniteLine(angle=90, movable=False,
                                           pen=pg.mkPen("#0072B2", width=2))
        for ln in (self.cursor_line, self.replay_line):
            ln.setVisible(False)
            ln.setZValue(20)
            self.plot.addItem(ln, ignoreBounds=True)
        self.plot.scene().sigMouseMoved.connect(self._mouse)
        self.info = SteadyText(sample="legs: 120,000 steps · reference 120,000 (error +0) · "
                                      "leg_threshold = 110 ADC counts")
        self.info.setObjectName("signalsInfo")
        lay = QVBoxLayout(self)
        lay.setContentsMargins(2, 2, 2, 2)
        lay.addWidget(self.info)
        from PySide6.QtWidgets import QLabel
        self.legend = QLabel()
        self.legend.setObjectName("signalsLegend")
        lay.addWidget(self.legend)
        lay.addWidget(self.plot, 1)

        self._key = None            # what the curves show: (walk, sensor, rest)
        self._signals = []
        self._dragging = False
        self._showing = False       # the line is being set from the settings (no echo)
        self._last_sent = 0.0
        self._timer = QTimer(self)
        self._timer.setSingleShot(True)
        self._timer.timeout.connect(self._send)
        self.sent = 0               # threshold settings sent by drags (benchmarks, tests)
        self._stale = False
        doc.loaded.connect(self._when_shown(self.refresh))
        doc.settingsChanged.connect(self._when_shown(self._settings_changed))
        # while streaming, the whole signal is redrawn at most LIVE_PLOT_HZ a second
        self._live_steps = Throttle(self, self._when_shown(self._steps),
                                    lambda: doc.live is not None)
        doc.routeChanged.connect(self._live_steps)
        doc.referenceChanged.connect(self._when_shown(self._reference))
        doc.cursorChanged.connect(lambda t: self._vline(self.cursor_line, t))
        doc.replayChanged.connect(lambda: self._vline(self.replay_line, doc.replay_t))
        self.refresh()

    def _when_shown(self, fn):
        """A hidden plot does no work (a long walk's signal is a million samples): it
        catches up when it is shown."""
        def run():
            if on_screen(self):
                fn()
            else:
                self._stale = True
        return run

    def showEvent(self, ev):
        super().showEvent(ev)
        self.catch_up()

    def catch_up(self) -> None:
        """On screen again (shown, or its tab brought up): redraw what was skipped."""
        # (the dock said its tab came up: its region may not be laid out yet)
        if self._stale and self.isVisible():
            self._stale = False
            self.refresh()

    # --- the document → the plot ----------------------------------------------------------
    @property
    def setting(self) -> str:
        return THRESHOLD_SETTING[self.doc.settings.step_sensor]

    @property
    def rearm_setting(self) -> str:
        return REARM_SETTING[self.doc.settings.step_sensor]

    def setting_of(self, line) -> str:
        return self.setting if line is self.line else self.rearm_setting

    def refresh(self) -> None:
        self._settings_changed()
        self._steps()
        self._reference()

    def _settings_changed(self) -> None:
        """The lines and the signal at new settings (the steps follow with the route)."""
        s = self.doc.settings
        self._curves()
        threshold = s.step_method == "threshold"
        self.line.setVisible(threshold)
        rearm = getattr(s, self.rearm_setting)
        self.rearm_line.setVisible(threshold and rearm != "threshold")
        found = self.found_levels()
        if found is not None:           # the levels found from the walk (both lines shown)
            self.rearm_line.setVisible(threshold)
        if threshold and not self._dragging:
            # not blockSignals: the line's own label follows sigPositionChanged
            self._showing = True
            try:
                if found is not None:
                    self.line.setValue(found[0])
                    self.rearm_line.setValue(found[1])
                else:
                    self.line.setValue(float(getattr(s, self.setting)))
                    if rearm != "threshold":
                        self.rearm_line.setValue(float(rearm))
            finally:
                self._showing = False
        self.line.setToolTip(f"Drag to set {self.setting} (the route recomputes)")
        falls = s.step_sensor == "accz" and s.accz_edge == "fall"
        self.rearm_line.setToolTip(f"Drag to set {self.rearm_setting}: the detector re-arms "
                                   f"when the signal {'rises above' if falls else 'falls below'}"
                                   f" it")
        self._info()

    def found_levels(self):
        """With step_calibration=auto, the (threshold, re-arm, hold-off) the detector found
        from the walk, in the plotted signal's level (the mean over both legs); else None."""
        p = self.doc.processed
        cal = None if p is None else p.steps.calibration
        if cal is None or self.doc.settings.step_calibration != "auto" or not cal.signals:
            return None
        sig = cal.signals          # levels in the signal as logged (acc_z's fall: sign -1)
        return (float(np.mean([c.sign * (c.rest + c.threshold) for c in sig])),
                float(np.mean([c.sign * (c.rest + c.rearm) for c in sig])),
                float(np.mean([c.hold_off_s for c in sig])))

    def _curves(self) -> None:
        """The signal again if the walk (a new one, or a live one grown), the sensor or the
        rest level changed."""
        s, walk = self.doc.settings, self.doc.walk
        key = (s.step_sensor, s.leg_rest)
        if self._key is None or self._key[0] is not walk or self._key[1:] != key:
            self._key = (walk, *key)
            self._signals = self.doc.step_signals()
            self._height_for = None
            t = self._zoom_ds.times()
            legs = s.step_sensor == "legs"
            legend = _LegendText(self)
            # the legend only when the sensor changes: a live walk grows ten times a second
            relabel = getattr(self, "_legend_for", None) != (s.step_sensor, len(self._signals))
            if relabel:
                legend.clear()
                self._legend_for = (s.step_sensor, len(self._signals))
            # the range the walk will be shown at, first: the curves are downsampled once,
            # for it (the automatic mode waits for a view range, so a long walk's first
            # paint would draw every sample)
            rng = None
            if len(t) and self.doc.live is not None:
                # a growing walk: the time axis extends in growing steps, not every redraw
                # (each new range redraws the axes and every curve)
                lo, hi = self.plot.getPlotItem().vb.viewRange()[0]
                if float(t[-1]) > hi or getattr(self, "_live_t0", None) != float(t[0]):
                    self._live_t0 = float(t[0])
                    rng = (float(t[0]), live_time_end(float(t[0]), float(t[-1])), 0.0)
            elif len(t):
                rng = (float(t[0]), float(t[-1]), 0.01)
            if rng is None:
                lo, hi = self.plot.getPlotItem().vb.viewRange()[0]
            else:                               # pyqtgraph pads each side by a share
                pad = rng[2] * (rng[1] - rng[0])
                lo, hi = rng[0] - pad, rng[1] + pad
            ds = self._zoom_ds.step(lo, hi)
            for j, c in enumerate(self.curves):
                if j < len(self._signals):
                    c.setDownsampling(ds=ds, auto=False, method="peak")
                    c.setData(t, self._signals[j][1])
                    c.setPen(self.pens[LEG_COLOURS[j] if legs else TORSO_COLOUR])
                    c.show()
                    if relabel:
                        legend.addItem(c, ("left leg", "right leg")[j] if legs
                                       else s.step_sensor)
                else:
                    c.setData([], [])
                    c.hide()
            what, unit = SIGNAL_LABEL[s.step_sensor]
            self.plot.setLabel("left", what, units=unit)
            if rng is not None:
                self.plot.setXRange(rng[0], rng[1], padding=rng[2])
            self._zoom_ds.apply()     # to what the view shows now
            self.plot.enableAutoRange(axis="y")

    def _steps(self) -> None:
        self._curves()
        p = self.doc.processed
        if p is None or not self._signals or self.doc.walk is None:
            self.marks.setData([], [])
            self._info()
            return
        if self.doc.settings.step_calibration == "auto" and not self._dragging:
            self._settings_changed()        # the levels found with this route
        st = p.steps
        idx, leg = st.idx, st.leg
        t = self.doc.walk.t_s[idx]
        y = np.empty(len(idx))
        torso = self._signals[0][0] == -1
        if torso:
            y[:] = self._signals[0][1][idx]
        else:
            for j, (legno, x) in enumerate(self._signals):
                on = leg == legno
                y[on] = x[idx[on]]
        if len(idx) <= MANY_MARKS:
            brushes = self.mark_brushes[2] if torso else [
                self.mark_brushes[int(k) if k in (0, 1) else 2] for k in leg.tolist()]
            self.marks.setData(x=t, y=y, brush=brushes)
            self.ticks.setData([], [])
            self.ticks_r.setData([], [])
        else:
            # a long walk: the marks as two paths of ticks (one per leg), drawn in one go
            self.marks.setData([], [])
            h = self._tick_height()
            right = np.zeros(len(idx), bool) if torso else leg == 1
            for item, on, colour in ((self.ticks, ~right, TORSO_COLOUR if torso
                                      else LEG_COLOURS[0]), (self.ticks_r, right, None)):
                if colour is not None:
                    item.setPen(pg.mkPen(colour, width=1))
                item.setData(np.repeat(t[on], 2), np.column_stack((y[on], y[on] + h)).ravel())
        self._info()

    def _tick_height(self) -> float:
        """A tick's height in data units: a twentieth of the signal's range (per signal)."""
        key = True
        if getattr(self, "_height_for", None) is None:
            lo = min((float(np.nanmin(x)) for _, x in self._signals if len(x)), default=0.0)
            hi = max((float(np.nanmax(x)) for _, x in self._signals if len(x)), default=1.0)
            self._height_for, self._height = key, ((hi - lo) / 20.0 or 1.0,
                                                   hi)
        return self._height[0]

    def _reference(self) -> None:
        """The reference annotation's steps (begin times) as ticks along the top."""
        ann, walk = self.doc.reference, self.doc.walk
        tier = ann.tier("Steps") if ann is not None and walk is not None else None
        if tier is None or not len(tier) or not self._signals:
            self.ref_ticks.setData([], [])
            return
        h = self._tick_height()
        hi = self._height[1]
        t = np.asarray(tier.begin_s, dtype=np.float64)
        self.ref_ticks.setData(np.repeat(t, 2), np.tile([hi + h * 0.5, hi + h * 1.5], len(t)))

    # --- the time cursor and the replay ---------------------------------------------------
    def _vline(self, line, t) -> None:
        line.setVisible(t is not None)
        if t is not None:
            line.setValue(float(t))

    def _mouse(self, pos) -> None:
        vb = self.plot.getPlotItem().vb
        if vb.sceneBoundingRect().contains(pos):
            self.doc.set_cursor(vb.mapSceneToView(pos).x())
        else:
            self.doc.set_cursor(None)

    def leaveEvent(self, ev):
        super().leaveEvent(ev)
        self.doc.set_cursor(None)

    def _info(self):
        s, p = self.doc.settings, self.doc.processed
        if p is None:
            self.info.setText("No walk open")
            return
        found = self.found_levels()
        if found is not None:
            unit = self._meta().get("unit", "")
            how = (f"levels found from the walk: threshold {found[0]:.3g}, re-arm "
                   f"{found[1]:.3g} {unit}, hold-off {found[2]:.2f} s (drag a line to fix them)")
        elif s.step_method == "threshold":
            unit = self._meta().get("unit", "")
            how = f"{self.setting} = {getattr(s, self.setting):g} {unit}"
            if s.step_sensor == "accz":
                how += f" ({s.accz_edge})"
            rearm = getattr(s, self.rearm_setting)
            if rearm != "threshold":
                how += f", re-arm {rearm:g} {unit}"
        else:
            how = f"zero crossing over {s.zc_window_s:g} s (no threshold to drag)"
        ev = self.doc.evaluation
        ref = ""
        if ev and ev.get("reference_steps") is not None:
            ref = f" · reference {ev['reference_steps']} (error {ev['step_error']:+d})"
        self.info.setText(f"{s.step_sensor}: {len(p.steps)} steps{ref} · {how}")

    def _meta(self, name: str | None = None) -> dict:
        """A setting's metadata (unit, range) from the settings object itself (default:
        the threshold's)."""
        name = name or self.setting
        return next(f.metadata for f in dataclasses.fields(type(self.doc.settings))
                    if f.name == name)

    # --- the lines → the document ---------------------------------------------------------
    def _moved(self, line):
        if self._showing:
            return
        if not self._dragging:
            self._dragging = True
            self._drag_line = line
            self.doc.undo_stack.beginMacro(f"drag {self.setting_of(line)}")
        wait = 1.0 / MAX_RATE_HZ - (time.monotonic() - self._last_sent)
        if wait <= 0:
            self._send()
        elif not self._timer.isActive():
            self._timer.start(max(1, int(wait * 1000)))

    def _let_go(self, line):
        if self._showing:
            return
        self._timer.stop()
        self._send()
        if self._dragging:
            self._dragging = False
            self.doc.undo_stack.endMacro()
            self.refresh()

    def _send(self):
        line = getattr(self, "_drag_line", self.line)
        name = self.setting_of(line)
        md = self._meta(name)
        from sims_core.settings import round_to_step
        v = round_to_step(name, float(line.value()))     # 119 ADC counts, not 118.567
        lo = md["lo"] + (10 ** -4 if md.get("lo_open") else 0.0)
        v = min(max(v, lo), md["hi"])
        self._last_sent = time.monotonic()
        try:
            found = self.found_levels()
            if found is not None:
                # an override of the levels found: fixed from now on, starting from them
                st = self.doc.settings
                fixed = {self.setting: round(found[0], 4), self.rearm_setting: round(found[1], 4),
                         "min_step_interval_s": round(found[2], 3)}
                fixed[name] = v
                self.doc.replace_settings(st.replace(step_calibration="fixed", **fixed),
                                          f"{name} = {v:g} (fixed)")
            else:
                self.doc.set_setting(name, v)
            self.sent += 1
        except SimsError as e:
            self.info.setText(str(e))
