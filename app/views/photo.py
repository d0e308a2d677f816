"""One photo at full size with its readings (double-click in the composite or the strip).

The photo is shown upright (its EXIF orientation applied), fitted to the window (a photo
smaller than the window at 1:1); an
inspector checking a detail zooms with the wheel about the mouse, or to 1:1 (one photo
pixel to one screen pixel), and pans by dragging. It first arrives decoded at the screen's
size; zooming past that decodes it again at full resolution in the background. Scene
coordinates are the photo's own (upright) pixels whichever decode is shown.
"""
from __future__ import annotations

from PySide6.QtCore import QPointF, Qt, Signal
from PySide6.QtGui import QColor, QKeySequence, QPainter, QPixmap, QShortcut, QTransform
from PySide6.QtWidgets import (QDialog, QDialogButtonBox, QGraphicsPixmapItem, QGraphicsScene,
                               QGraphicsView, QHBoxLayout, QHeaderView, QLabel, QSplitter,
                               QTableWidget, QTableWidgetItem, QToolButton, QVBoxLayout,
                               QWidget)

#: one wheel notch or key press zooms by this factor
ZOOM_STEP = 1.25
#: the closest zoom: this many screen pixels to a photo pixel
MAX_ZOOM = 16.0


class PhotoView(QGraphicsView):
    """The photo in scene coordinates of its upright full-size pixels."""

    zoomChanged = Signal()
    wantsFullResolution = Signal()

    def __init__(self, parent=None):
        super().__init__(parent)
        self.setObjectName("photoView")
        self.scene_ = QGraphicsScene(self)
        self.setScene(self.scene_)
        self.item = QGraphicsPixmapItem()
        self.item.setTransformationMode(Qt.TransformationMode.SmoothTransformation)
        self.scene_.addItem(self.item)
        self.setRenderHint(QPainter.RenderHint.SmoothPixmapTransform)
        self.setBackgroundBrush(QColor("#2b2b2b"))
        self.setDragMode(QGraphicsView.DragMode.ScrollHandDrag)
        self.setTransformationAnchor(QGraphicsView.ViewportAnchor.AnchorUnderMouse)
        self.setResizeAnchor(QGraphicsView.ViewportAnchor.AnchorViewCenter)
        self.fitting = True
        self.full_size = None           # (w, h) upright photo pixels
        self.setMinimumSize(320, 240)
        self.setToolTip("Wheel: zoom about the mouse · drag: pan · double-click: 1:1 or fit")

    # --- the image ------------------------------------------------------------------------
    def set_image(self, image, full_size) -> None:
        """Show `image` (a QImage, any decode of the photo) as the photo of `full_size`."""
        pm = QPixmap.fromImage(image)
        self.full_size = (int(full_size[0]), int(full_size[1]))
        self.item.setPixmap(pm)
        self.item.setScale(self.full_size[0] / max(1, pm.width()))
        self.scene_.setSceneRect(0, 0, *self.full_size)
        if self.fitting:
            self.fit()
        else:
            self.zoomChanged.emit()

    def pixmap(self) -> QPixmap:
        return self.item.pixmap()

    def has_full_resolution(self) -> bool:
        return self.full_size is not None and self.pixmap().width() >= self.full_size[0]

    # --- zoom -----------------------------------------------------------------------------
    def zoom(self) -> float:
        """Screen (device) pixels per photo pixel."""
        return self.transform().m11() * self.devicePixelRatioF()

    def fit_zoom(self) -> float:
        """The zoom that shows all of the photo, never above 1:1 (a small photo is not
        blown up)."""
        if not self.full_size:
            return 1.0
        vp = self.viewport().rect()
        return min(1.0, min(vp.width() / self.full_size[0],
                            vp.height() / self.full_size[1]) * self.devicePixelRatioF())

    def fit(self) -> None:
        self.fitting = True
        if self.full_size:
            k = self.fit_zoom() / self.devicePixelRatioF()
            self.setTransform(QTransform.fromScale(k, k))
            self.centerOn(self.full_size[0] / 2, self.full_size[1] / 2)
        self._zoomed()

    def set_zoom(self, z: float, at: QPointF | None = None) -> None:
        """Zoom to `z` screen pixels per photo pixel, keeping the photo point under the
        viewport position `at` (default: the middle) where it is."""
        if not self.full_size:
            return
        z = min(MAX_ZOOM, max(self.fit_zoom() / 2, z))
        anchor = at if at is not None else QPointF(self.viewport().rect().center())
        scene_pt = self.mapToScene(anchor.toPoint())
        self.fitting = False
        k = z / self.devicePixelRatioF()
        self.setTransformationAnchor(QGraphicsView.ViewportAnchor.NoAnchor)
        self.setTransform(QTransform.fromScale(k, k))
        # put scene_pt back under `anchor`
        now = self.mapToScene(anchor.toPoint())
        d = (now - scene_pt) * k
        h, v = self.horizontalScrollBar(), self.verticalScrollBar()
        h.setValue(h.value() - round(d.x()))
        v.setValue(v.value() - round(d.y()))
        self.setTransformationAnchor(QGraphicsView.ViewportAnchor.AnchorUnderMouse)
        self._zoomed()

    def actual_pixels(self, at: QPointF | None = None) -> None:
        self.set_zoom(1.0, at)

    def zoom_by(self, steps: float, at: QPointF | None = None) -> None:
        self.set_zoom(self.zoom() * ZOOM_STEP ** steps, at)

    def _zoomed(self) -> None:
        pm = self.pixmap()
        if self.full_size and not pm.isNull() and not self.has_full_resolution() and \
                self.zoom() * self.full_size[0] > pm.width() * 1.01:
            self.wantsFullResolution.emit()    # more screen pixels than the decode has
        self.zoomChanged.emit()

    # --- the mouse ------------------------------------------------------------------------
    def wheelEvent(self, ev):
        steps = ev.angleDelta().y() / 120
        if not steps:                     # a sideways scroll (a trackpad): pan
            return super().wheelEvent(ev)
        self.zoom_by(steps, ev.position())
        ev.accept()

    def mouseDoubleClickEvent(self, ev):
        """Fitted: 1:1 about the point clicked; zoomed: back to fitted."""
        if self.fitting:
            self.actual_pixels(ev.position())
        else:
            self.fit()
        ev.accept()

    def resizeEvent(self, ev):
        super().resizeEvent(ev)
        if self.fitting:
            self.fit()


class PhotoDialog(QDialog):
    """One photo at full size (fitted to the window, zoomable to 1:1) with its readings;
    the walk's other photos a key away (→ ← PageDown PageUp Space Backspace Home End)."""

    def __init__(self, doc, record: int, parent=None):
        super().__init__(parent)
        self.doc = doc
        self.setObjectName("photoDialog")
        self.view = PhotoView()
        self.status = QLabel("Loading…")
        self.status.setObjectName("photoZoom")
        self.position = QLabel()
        self.position.setObjectName("photoPosition")
        bar = QHBoxLayout()
        self.buttons = {}
        for key, text, tip, keys, slot in (
                ("previous", "◀", "The walk's previous photo (←, PageUp, Backspace; Home: "
                 "the first)", ("Left", "PgUp", "Backspace"), lambda: self.step(-1)),
                ("next", "▶", "The walk's next photo (→, PageDown, Space; End: the last)",
                 ("Right", "PgDown", "Space"), lambda: self.step(1)),
                ("fit", "Fit", "Fit the photo to the window (F, Ctrl+0)", ("F", "Ctrl+0"),
                 self.view.fit),
                ("actual", "1:1", "One photo pixel to one screen pixel (1, Ctrl+1)",
                 ("1", "Ctrl+1"), self.view.actual_pixels),
                ("out", "−", "Zoom out (-, Ctrl+-; or the wheel)", ("-", "Ctrl+-"),
                 lambda: self.view.zoom_by(-1)),
                ("in", "+", "Zoom in (+, Ctrl++; or the wheel)", ("+", "=", "Ctrl++", "Ctrl+="),
                 lambda: self.view.zoom_by(1))):
            b = QToolButton()
            b.setText(text)
            b.setToolTip(tip)
            b.setAccessibleName(tip.split(" (")[0])
            b.setObjectName(f"photo_{key}")
            b.setFocusPolicy(Qt.FocusPolicy.TabFocus)   # Space steps, never clicks a button
            b.clicked.connect(lambda _=False, s=slot: s())
            bar.addWidget(b)
            self.buttons[key] = b
            for k in keys:
                QShortcut(QKeySequence(k), self, activated=slot)
            if key == "next":
                bar.addWidget(self.position)
        QShortcut(QKeySequence("Home"), self, activated=lambda: self.go(0))
        QShortcut(QKeySequence("End"), self, activated=lambda: self.go(len(self.records) - 1))
        bar.addWidget(self.status, 1)
        left = QWidget()
        lay_left = QVBoxLayout(left)
        lay_left.setContentsMargins(0, 0, 0, 0)
        lay_left.addLayout(bar)
        lay_left.addWidget(self.view, 1)
        self.table = QTableWidget(0, 2)
        self.table.setObjectName("readings")
        self.table.setAccessibleName("The photo's readings")
        self.table.horizontalHeader().setVisible(False)
        self.table.verticalHeader().setVisible(False)
        self.table.horizontalHeader().setSectionResizeMode(1, QHeaderView.ResizeMode.Stretch)
        self.table.setEditTriggers(QTableWidget.EditTrigger.NoEditTriggers)
        self.table.setWordWrap(True)
        self.table.setTextElideMode(Qt.TextElideMode.ElideLeft)
        self.table.setMaximumWidth(460)
        self.table.setFocusPolicy(Qt.FocusPolicy.ClickFocus)
        close = QDialogButtonBox(QDialogButtonBox.StandardButton.Close)
        close.rejected.connect(self.reject)
        split = QSplitter()
        split.addWidget(left)
        split.addWidget(self.table)
        split.setStretchFactor(0, 3)
        lay = QVBoxLayout(self)
        lay.addWidget(split)
        lay.addWidget(close)
        self.resize(1100, 700)
        self.view.zoomChanged.connect(self._status)
        self.view.wantsFullResolution.connect(self._ask_full)
        self.view.setFocusPolicy(Qt.FocusPolicy.StrongFocus)
        self._tasks = []            # its decodes, cancelled when it closes or moves on
        # the walk's photos in the order they were taken (their snapshots' order); a
        # snapshot with no photo is shown alone
        pairs = sorted((int(r), p) for r, p in doc.match.pairs) if doc.match else []
        self.records = [r for r, _p in pairs]
        if int(record) not in self.records:
            self.records = [int(record)]
        self.go(self.records.index(int(record)))
        from .. import a11y
        a11y.fill(self)

    def step(self, delta: int) -> None:
        self.go(self.index + delta)

    def go(self, k: int) -> None:
        """Show the walk's k-th photo (clamped to the first and the last)."""
        k = max(0, min(int(k), len(self.records) - 1))
        if getattr(self, "index", None) == k and getattr(self, "record", None) is not None:
            return
        self.index = k
        self.show_record(self.records[k])

    def show_record(self, record: int) -> None:
        doc = self.doc
        for t in self._tasks:
            if t.running:
                t.cancel()
        self._tasks = []
        self.record = int(record)
        ph = doc.match.photo_for(record) if doc.match is not None else None
        self.photo = ph
        self.full_size = None
        self._full_asked = False
        self._full_failed = None
        rd = doc.reading(record)
        self.setWindowTitle(f"SIMS — {ph.name if ph else 'record ' + str(record)}")
        n = len(self.records)
        self.position.setText(f"photo {self.index + 1} of {n}" if n > 1 else "")
        self.buttons["previous"].setEnabled(self.index > 0)
        self.buttons["next"].setEnabled(self.index < n - 1)
        cat = doc.categories.get(rd["category"])
        import os
        rows = [("File", os.path.basename(ph.path) if ph else "(no photo)"),
                ("Folder", os.path.dirname(ph.path) if ph else ""),
                ("Record", str(rd["record"])),
                (f"Time ({rd['clock']} clock)" if rd["time"] else "Time", rd["time"] or
                 "— (the rig clock is not set and no photo matched)"),
                ("Rig clock reads", rd["rig_time"]),
                ("Time into walk", f"{rd['t_s']:.2f} s"),
                ("Camera time", "" if ph is None or ph.camera_time is None
                 else ph.camera_time.isoformat(sep=" ")),
                ("Yaw (heading)", f"{rd['yaw']:.1f}° (magnetic)"),
                ("Pitch", f"{rd['pitch']:+.1f}°"),
                ("Roll", f"{rd['roll']:+.1f}°"),
                ("Range", f"{rd['range_in']} in ({rd['range_in'] * 0.0254:.2f} m)"),
                ("Category", f"{rd['category']} — {cat.name}" if cat else str(rd["category"])),
                ("Focal length", "unknown" if ph is None or ph.focal_mm is None
                 else f"{ph.focal_mm:g} mm"),
                ("Angle of view", "unknown" if ph is None or ph.hfov is None
                 else f"{ph.hfov:.2f}° × {ph.vfov:.2f}°"),
                ("Size", "" if ph is None else f"{ph.width} × {ph.height} px")]
        self.table.setRowCount(len(rows))
        for i, (k, v) in enumerate(rows):
            self.table.setItem(i, 0, QTableWidgetItem(k))
            item = QTableWidgetItem(v)
            item.setToolTip(v)
            self.table.setItem(i, 1, item)
        self.table.resizeColumnToContents(0)
        self.table.resizeRowsToContents()
        self.readings = dict(rows)
        if ph is not None:                 # "File" keeps the whole path for a script
            self.readings["File"] = ph.path
        for key in ("fit", "actual", "out", "in"):
            self.buttons[key].setEnabled(False)
        if ph is not None:
            self.status.setText("Loading…")
            screen = self.screen()
            side = 1600
            if screen is not None:
                g = screen.availableGeometry()
                side = round(max(g.width(), g.height()) * screen.devicePixelRatio())
            self._tasks.append(doc.photo_image(ph.path, side, self._shown,
                                               failed=lambda m, p=ph.path: self._not_shown(m)
                                               if self.photo and self.photo.path == p
                                               else None))
        else:
            self.status.setText("No photo matched this snapshot")

    def done(self, result):
        """Closed: a decode still running is cancelled (a 50 MP one holds a worker and
        keeps the window busy for a second or more, for a dialog no one sees)."""
        for t in self._tasks:
            if t.running:
                t.cancel()
        self._tasks = []
        super().done(result)

    def _shown(self, result):
        if not self.isVisible():
            return
        path, (w, h), img = result
        if self.photo is None or path != self.photo.path:
            return                  # a photo stepped past already
        self.full_size = (w, h)
        self.view.set_image(img, (w, h))
        for key in ("fit", "actual", "out", "in"):
            self.buttons[key].setEnabled(True)
        self._status()

    def _not_shown(self, message: str):
        if self.full_size is None:          # not even the screen-size decode
            self.status.setText(message)
            return
        self._full_failed = message         # the screen-size one stays
        self._status()

    def _ask_full(self):
        if self._full_asked or self.photo is None or not self.isVisible():
            return
        self._full_asked = True
        self._status()
        self._tasks.append(self.doc.photo_image(self.photo.path, 0, self._shown,
                                                failed=self._not_shown))

    def _status(self):
        if self.full_size is None:
            return
        z = self.view.zoom()
        text = f"{self.full_size[0]} × {self.full_size[1]} px · {z * 100:.0f} %"
        if self.view.fitting:
            text += " (fitted)"
        elif abs(z - 1) < 1e-6:
            text += " (1:1)"
        if self._full_failed:
            text += f" · no full resolution: {self._full_failed}"
        elif self._full_asked and not self.view.has_full_resolution():
            text += " · loading full resolution…"
        self.status.setText(text)
