"""The live coverage guide (thesis §5.6, Figure 46): the current viewpoint in yaw/pitch
degrees, a rectangle per snapshot taken there so far in its category's colour, and a bold
one where the camera points now; gaps and overlaps show before the walker moves on."""
from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QTimer
from PySide6.QtGui import QColor
from PySide6.QtWidgets import QVBoxLayout, QWidget

from sims_core.words import plural
from .steady import SteadyText


#: how long after the route the guide redraws while streaming (half of a 10 Hz batch)
OFFSET_MS = 50
#: the guide's window: the whole circle of yaw about its centre and half a frame's width
#: more each side (a frame is drawn on the turn nearest the centre, so one facing away
#: from the spot is still whole), and pitch from nadir to zenith: every frame is always
#: in it, and the axes stay put while the camera turns
SPAN_YAW, SPAN_PITCH = 360.0 + 2 * 30.0, 180.0
#: the window's centre moves (on a grid of SNAP degrees) only when the spot's photos are
#: centred further than RECENTRE degrees from it: each new range redraws both axes
SNAP, RECENTRE = 30.0, 60.0


class CompassAxis(pg.AxisItem):
    """Yaw ticks as compass bearings: 370 reads 10 (a set around north stays together)."""

    def tickStrings(self, values, scale, spacing):
        return [f"{v % 360:g}" for v in values]


class PitchAxis(pg.AxisItem):
    """Pitch ticks from the nadir to the zenith only (beyond them is shaded)."""

    def tickValues(self, minVal, maxVal, size):
        return [(spacing, [v for v in values if -90 <= v <= 90])
                for spacing, values in super().tickValues(minVal, maxVal, size)]


class CoverageView(QWidget):
    def set_dark(self, dark: bool) -> None:
        """The plot in the dark (or light) theme."""
        from .. import theme
        theme.style_plot(self.plot, dark)
        self.now.setPen(pg.mkPen("#f0f0f0" if dark else "#111111", width=3))

    def __init__(self, doc):
        super().__init__()
        self.doc = doc
        lay = QVBoxLayout(self)
        self.caption = SteadyText("Streams from the rig show here: the photos taken at the "
                                  "current spot, and where the camera points now.", lines=3)
        lay.addWidget(self.caption)
        self.plot = pg.PlotWidget(axisItems={"bottom": CompassAxis("bottom"),
                                             "left": PitchAxis("left")})
        self.plot.setAspectLocked(True)
        self.plot.setAccessibleName("Coverage")
        self.plot.setAccessibleDescription("Where the camera has looked from this spot (yaw "
                                           "and pitch of each photo) and where it points now")
        self.plot.setLabel("bottom", "yaw (°, clockwise from north)")
        self.plot.setLabel("left", "pitch (°)")
        self.plot.showGrid(x=True, y=True, alpha=0.25)
        # compass-friendly ticks (every 90° with 30° between, pitch every 45°), not the
        # 210, 260, 310 a 50° spacing gives
        self.plot.getAxis("bottom").setTickSpacing(90, 30)
        self.plot.getAxis("left").setTickSpacing(45, 15)
        self.plot.getAxis("left").setStyle(maxTextLevel=0)
        # beyond the zenith and the nadir (shown where the panel is taller than the circle)
        for lo, hi in ((90, 1e4), (-1e4, -90)):
            band = pg.LinearRegionItem((lo, hi), orientation="horizontal", movable=False,
                                       brush=pg.mkBrush(0, 0, 0, 22), pen=pg.mkPen(None))
            band.setZValue(-10)
            self.plot.addItem(band)
        self.plot.setMinimumHeight(160)
        # a fixed window around the spot, moved only when its photos centre far from it
        # (`_keep_in_view`): the frames change ten times a second, the axes need not
        self.plot.disableAutoRange()
        self.plot.setRange(xRange=(-SPAN_YAW / 2, SPAN_YAW / 2),
                           yRange=(-SPAN_PITCH / 2, SPAN_PITCH / 2), padding=0.0)
        self._centre = None
        lay.addWidget(self.plot, 1)
        self._shots: list = []
        self._shot_keys: list = []     # what each shot item shows (None: hidden)
        self.now = pg.PlotCurveItem(pen=pg.mkPen("#111111", width=3))
        self.now.setZValue(10)
        self.plot.addItem(self.now)
        self.coverage = None
        # while streaming, the guide redraws half a batch after the route: its paint and the
        # route's fall in different turns of the event loop, so neither waits for the other
        self._later = QTimer(self)
        self._later.setSingleShot(True)
        self._later.setInterval(OFFSET_MS)
        self._later.timeout.connect(self.refresh)
        doc.routeChanged.connect(self._route_changed)
        doc.loaded.connect(self.refresh)

    def _route_changed(self) -> None:
        if self.doc.live is None:
            self.refresh()
        elif not self._later.isActive():
            self._later.start()

    def refresh(self) -> None:
        doc = self.doc
        if doc.live is None or doc.processed is None:
            return
        from sims_core.live.coverage import coverage
        self.show_coverage(coverage(doc.walk.records, doc.processed.route.steps.idx))

    def show_coverage(self, cov) -> None:
        """Draw `cov` (a `sims_core.live.coverage.Coverage`)."""
        doc = self.doc
        self.coverage = cov
        while len(self._shots) < len(cov.shots):      # items made once, reused
            item = pg.PlotCurveItem()
            self.plot.addItem(item)
            self._shots.append(item)
            self._shot_keys.append(None)
        self._keep_in_view(cov)
        for k, (item, f) in enumerate(zip(self._shots, cov.shots)):
            colour = doc.categories[f.category].colour if f.category in doc.categories \
                else "#777777"
            c = self._in_window(f)
            key = (f.record, colour, c.tobytes())
            if self._shot_keys[k] == key:     # as drawn: a frame only marked changed costs
                continue                      # the scene its bounds and a repaint
            self._shot_keys[k] = key
            fill = QColor(colour)
            fill.setAlpha(70)
            item.setData(c[:, 0], c[:, 1], pen=pg.mkPen(colour, width=2),
                         brush=fill, fillOutline=True)
            item.setVisible(True)
        for k in range(len(cov.shots), len(self._shots)):
            if self._shot_keys[k] is not None:
                self._shot_keys[k] = None
                self._shots[k].setVisible(False)
        if cov.now is not None:
            c = self._in_window(cov.now)
            self.now.setData(c[:, 0], c[:, 1])
        self.caption.setText(f"{plural(len(cov.shots), 'photo')} at this spot, around "
                             f"{cov.centre_yaw:.0f}°; the bold frame is the camera now. "
                             f"A step starts the next spot.")

    def _in_window(self, f) -> np.ndarray:
        """The frame's corners (closed), a whole turn along if that puts it in the window."""
        c = np.vstack((f.corners, f.corners[:1]))           # a new array, shifted in place
        if self._centre is not None:
            c[:, 0] += 360.0 * round((self._centre - f.yaw) / 360.0)
        return c

    def _keep_in_view(self, cov) -> None:
        """Centre the window on the spot's photos when they are far from its centre (a new
        spot, or the photographer turned round); the camera alone never moves it (a noisy
        or swinging camera would have the axes redrawn every batch), it is always in view."""
        if self._centre is not None and (not cov.shots or abs(
                (cov.centre_yaw - self._centre + 180.0) % 360.0 - 180.0) <= RECENTRE):
            return
        if not cov.shots and cov.now is None:
            return
        target = cov.centre_yaw if cov.shots else cov.now.yaw
        c = SNAP * round(target / SNAP)
        if self._centre is not None:       # the same turn as the old centre, near it
            c += 360.0 * round((self._centre - c) / 360.0)
        self._centre = c
        self.plot.setRange(xRange=(c - SPAN_YAW / 2, c + SPAN_YAW / 2),
                           yRange=(-SPAN_PITCH / 2, SPAN_PITCH / 2), padding=0.0)
