"""The live coverage guide (thesis §5.6, Figure 46): the current viewpoint in yaw/pitch
degrees, a rectangle per snapshot taken there so far in its category's colour, and a bold
one where the camera points now; gaps and overlaps show before the walker moves on."""
from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QTimer
from PySide6.QtGui import QColor
from PySide6.QtWidgets import QLabel, QVBoxLayout, QWidget


#: how long after the route the guide redraws while streaming (half of a 10 Hz batch)
OFFSET_MS = 50
#: the guide's window, degrees of yaw and pitch (a spot's photos fit in it)
SPAN_YAW, SPAN_PITCH = 240.0, 150.0


class CompassAxis(pg.AxisItem):
    """Yaw ticks as compass bearings: 370 reads 10 (a set around north stays together)."""

    def tickStrings(self, values, scale, spacing):
        return [f"{v % 360:g}" for v in values]


class CoverageView(QWidget):
    def __init__(self, doc):
        super().__init__()
        self.doc = doc
        lay = QVBoxLayout(self)
        self.caption = QLabel("Streams from the rig show here: the photos taken at the "
                              "current spot, and where the camera points now.")
        self.caption.setWordWrap(True)
        lay.addWidget(self.caption)
        self.plot = pg.PlotWidget(axisItems={"bottom": CompassAxis("bottom")})
        self.plot.setAspectLocked(True)
        self.plot.setLabel("bottom", "yaw (°, clockwise from north)")
        self.plot.setLabel("left", "pitch (°)")
        self.plot.showGrid(x=True, y=True, alpha=0.25)
        self.plot.setMinimumHeight(160)
        # a fixed window around the spot, moved only when the photos or the camera leave it:
        # the frames change ten times a second, the axes need not
        self.plot.disableAutoRange()
        self.plot.setRange(xRange=(-SPAN_YAW / 2, SPAN_YAW / 2),
                           yRange=(-SPAN_PITCH / 2, SPAN_PITCH / 2), padding=0.0)
        self._centre = None
        lay.addWidget(self.plot, 1)
        self._shots: list = []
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
        cov = coverage(doc.walk.records, doc.processed.route.steps.idx)
        self.coverage = cov
        while len(self._shots) < len(cov.shots):      # items made once, reused
            item = pg.PlotCurveItem()
            self.plot.addItem(item)
            self._shots.append(item)
        for item, f in zip(self._shots, cov.shots):
            colour = QColor(doc.categories[f.category].colour) if f.category in \
                doc.categories else QColor("#777777")
            fill = QColor(colour)
            fill.setAlpha(70)
            c = np.vstack((f.corners, f.corners[:1]))
            item.setData(c[:, 0], c[:, 1], pen=pg.mkPen(colour, width=2),
                         brush=fill, fillOutline=True)
            item.setVisible(True)
        for item in self._shots[len(cov.shots):]:
            item.setVisible(False)
        if cov.now is not None:
            c = np.vstack((cov.now.corners, cov.now.corners[:1]))
            self.now.setData(c[:, 0], c[:, 1])
        self._keep_in_view(cov)
        self.caption.setText(f"{len(cov.shots)} photo(s) at this spot, around "
                             f"{cov.centre_yaw:.0f}°; the bold frame is the camera now. "
                             f"A step starts the next spot.")

    def _keep_in_view(self, cov) -> None:
        """Recentre on the spot's photos (or the camera) when they leave the window."""
        corners = [f.corners for f in cov.shots]
        if cov.now is not None:
            corners.append(cov.now.corners)
        if not corners:
            return
        pts = np.vstack(corners)
        (x0, x1), (y0, y1) = self.plot.getPlotItem().vb.viewRange()
        if pts[:, 0].min() >= x0 and pts[:, 0].max() <= x1 and pts[:, 1].min() >= y0 \
                and pts[:, 1].max() <= y1:
            return
        cx = float(cov.centre_yaw) if cov.centre_yaw is not None else float(pts[:, 0].mean())
        w = max(SPAN_YAW, float(np.ptp(pts[:, 0])) * 1.2)
        h = max(SPAN_PITCH, float(np.ptp(pts[:, 1])) * 1.2)
        cy = float(pts[:, 1].mean())
        self.plot.setRange(xRange=(cx - w / 2, cx + w / 2), yRange=(cy - h / 2, cy + h / 2),
                           padding=0.0)
