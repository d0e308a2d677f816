"""The live coverage guide (thesis §5.6, Figure 46): the current viewpoint in yaw/pitch
degrees, a rectangle per snapshot taken there so far in its category's colour, and a bold
one where the camera points now; gaps and overlaps show before the walker moves on."""
from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtGui import QColor
from PySide6.QtWidgets import QLabel, QVBoxLayout, QWidget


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
        lay.addWidget(self.plot, 1)
        self._shots: list = []
        self.now = pg.PlotCurveItem(pen=pg.mkPen("#111111", width=3))
        self.now.setZValue(10)
        self.plot.addItem(self.now)
        self.coverage = None
        doc.routeChanged.connect(self.refresh)
        doc.loaded.connect(self.refresh)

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
        self.caption.setText(f"{len(cov.shots)} photo(s) at this spot, around "
                             f"{cov.centre_yaw:.0f}°; the bold frame is the camera now. "
                             f"A step starts the next spot.")
