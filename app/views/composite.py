"""The composite viewer (thesis §6.4.2.2, §6.4.2.4): the selected viewpoint's composite
and its photo strip (the photo dialog they open is in `app.views.photo`).

While the mouse moves over the composite, the canvas x under it is sent to the document,
which turns it into the yaw there (wrapping at north) for the route's arrow; when the mouse
leaves, the arrow goes back to the composite's horizontal middle.
"""
from __future__ import annotations

from PySide6.QtCore import QPointF, QRectF, QSize, Qt, Signal
from PySide6.QtGui import QColor, QIcon, QPainter, QPen, QPixmap
from PySide6.QtWidgets import (QCheckBox, QComboBox, QGraphicsLineItem, QGraphicsPixmapItem,
                               QGraphicsScene, QGraphicsSimpleTextItem, QGraphicsView,
                               QHBoxLayout, QLabel, QListWidget, QListWidgetItem, QToolButton,
                               QVBoxLayout, QWidget)

from sims_core.words import plural
from app.document.images import THUMB_SIZE
from app.views.photo import PhotoDialog

THUMB = QSize(*THUMB_SIZE)


class CompositeView(QGraphicsView):
    """The composite at canvas pixels (scene coordinates = canvas pixels)."""

    hovered = Signal(float)        # canvas x under the mouse
    left = Signal()
    photoActivated = Signal(int)   # record of the photo double-clicked

    def __init__(self, parent=None):
        super().__init__(parent)
        self.setObjectName("compositeView")
        self.scene_ = QGraphicsScene(self)
        self.setScene(self.scene_)
        self.pixmap = QGraphicsPixmapItem()
        self.pixmap.setTransformationMode(Qt.TransformationMode.SmoothTransformation)
        self.scene_.addItem(self.pixmap)
        pen = QPen(QColor("#ffffff"), 0)
        pen.setCosmetic(True)
        pen.setWidthF(1.5)
        self.cursor_line = QGraphicsLineItem()
        self.cursor_line.setPen(pen)
        self.cursor_line.setZValue(5)
        self.cursor_line.setVisible(False)
        self.scene_.addItem(self.cursor_line)
        self.cursor_text = QGraphicsSimpleTextItem()
        self.cursor_text.setBrush(QColor("#ffffff"))
        self.cursor_text.setFlag(self.cursor_text.GraphicsItemFlag.ItemIgnoresTransformations)
        self.cursor_text.setZValue(6)
        self.cursor_text.setVisible(False)
        self.scene_.addItem(self.cursor_text)
        self.setMouseTracking(True)
        self.viewport().setMouseTracking(True)
        self.setRenderHint(QPainter.RenderHint.SmoothPixmapTransform, True)
        self.setTransformationAnchor(QGraphicsView.ViewportAnchor.AnchorUnderMouse)
        self.setDragMode(QGraphicsView.DragMode.ScrollHandDrag)
        self.setBackgroundBrush(QColor("#101010"))
        self.setMinimumSize(200, 140)
        self.layout_ = None
        self.drawn = []
        self._fitted = True
        self.placeholder = QGraphicsSimpleTextItem("Click a marker on the route\nto see "
                                                   "the composite taken there")
        self.placeholder.setBrush(QColor("#9a9a9a"))
        self.scene_.addItem(self.placeholder)
        self._show_placeholder(True)

    def _show_placeholder(self, on):
        self.placeholder.setVisible(on)
        if on:
            r = self.placeholder.boundingRect()
            self.scene_.setSceneRect(QRectF(-20, -20, r.width() + 40, r.height() + 40))
            self.resetTransform()

    def show_composite(self, image, layout, drawn):
        self.layout_, self.drawn = layout, list(drawn)
        self._show_placeholder(False)
        self.pixmap.setPixmap(QPixmap.fromImage(image))
        self.scene_.setSceneRect(QRectF(0, 0, image.width(), image.height()))
        self.cursor_line.setVisible(False)
        self.cursor_text.setVisible(False)
        self.fit()

    def clear(self):
        self.layout_, self.drawn = None, []
        self.pixmap.setPixmap(QPixmap())
        self.cursor_line.setVisible(False)
        self.cursor_text.setVisible(False)
        self._show_placeholder(True)

    def fit(self):
        if self.layout_ is not None:
            self.resetTransform()
            self.fitInView(self.pixmap, Qt.AspectRatioMode.KeepAspectRatio)
            self._fitted = True

    def resizeEvent(self, ev):
        super().resizeEvent(ev)
        if self._fitted:
            self.fit()

    def wheelEvent(self, ev):
        if self.layout_ is None:
            return
        k = 1.25 if ev.angleDelta().y() > 0 else 0.8
        self.scale(k, k)
        self._fitted = False

    def zoom(self, k):
        self.scale(k, k)
        self._fitted = False

    def canvas_point(self, widget_pos) -> QPointF:
        return self.mapToScene(widget_pos.toPoint() if hasattr(widget_pos, "toPoint")
                               else widget_pos)

    def widget_point(self, x, y):
        """Viewport pixel of canvas pixel (x, y)."""
        return self.mapFromScene(QPointF(x, y))

    def mouseMoveEvent(self, ev):
        super().mouseMoveEvent(ev)
        if self.layout_ is None:
            return
        p = self.mapToScene(ev.position().toPoint())
        w, h = self.layout_.width, self.layout_.height
        if 0 <= p.x() < w and 0 <= p.y() < h:
            self.cursor_line.setLine(p.x(), 0, p.x(), h)
            self.cursor_line.setVisible(True)
            yaw = self.layout_.yaw_at(p.x())
            self.cursor_text.setText(f" {yaw:.1f}° ")
            self.cursor_text.setPos(p.x(), 0)
            self.cursor_text.setVisible(True)
            self.hovered.emit(float(p.x()))
        else:
            self._leave()

    def leaveEvent(self, ev):
        super().leaveEvent(ev)
        self._leave()

    def _leave(self):
        if self.cursor_line.isVisible():
            self.cursor_line.setVisible(False)
            self.cursor_text.setVisible(False)
        self.left.emit()

    def placement_at(self, x, y):
        """The topmost drawn photo covering canvas (x, y), or None."""
        for p in reversed(self.drawn):
            if p.x <= x < p.x + p.width and p.y <= y < p.y + p.height:
                return p
        return None

    def mouseDoubleClickEvent(self, ev):
        if self.layout_ is None:
            return
        p = self.mapToScene(ev.position().toPoint())
        hit = self.placement_at(p.x(), p.y())
        if hit is not None:
            self.photoActivated.emit(int(hit.item.record))


class CompositePanel(QWidget):
    """Side panel: options, the composite, and the strip of the viewpoint's photos."""

    def __init__(self, doc, parent=None):
        super().__init__(parent)
        self.doc = doc
        self.setObjectName("compositePanel")
        self.title = QLabel("Click a marker on the route to see its composite")
        self.title.setObjectName("compositeTitle")
        self.title.setWordWrap(True)
        self.border = QCheckBox("Category borders")
        self.border.setObjectName("borderCheck")
        self.border.setToolTip("A border in each photo's category colour beneath the photos "
                               "(§6.4.2.2)")
        self.highlight = QComboBox()
        self.highlight.setObjectName("highlightCombo")
        self.highlight.setToolTip("Bring the photos of one category forward")
        self.highlight.setSizeAdjustPolicy(QComboBox.SizeAdjustPolicy.AdjustToContents)
        self.highlight.setMinimumContentsLength(12)
        fit = QToolButton(text="Fit")
        fit.setToolTip("Fit the composite to the panel")
        zin, zout = QToolButton(text="+"), QToolButton(text="−")
        fit.clicked.connect(lambda: self.view.fit())
        zin.clicked.connect(lambda: self.view.zoom(1.25))
        zout.clicked.connect(lambda: self.view.zoom(0.8))
        bar = QHBoxLayout()
        bar.addWidget(self.border)
        bar.addWidget(QLabel("Highlight:"))
        bar.addWidget(self.highlight)
        bar.addStretch(1)
        for b in (zout, zin, fit):
            bar.addWidget(b)
        self.view = CompositeView()
        self.view.setAccessibleName("Composite")
        self.view.setAccessibleDescription(
            "The photos of the viewpoint selected, placed by the camera's orientation; "
            "double-click a photo to open it")
        self.message = QLabel("")
        self.message.setObjectName("compositeMessage")
        self.message.setWordWrap(True)
        self._thumbs_wanted = None       # the viewpoint whose strip waits for its composite
        self.strip = QListWidget()
        self.strip.setObjectName("photoStrip")
        self.strip.setViewMode(QListWidget.ViewMode.IconMode)
        self.strip.setFlow(QListWidget.Flow.LeftToRight)
        self.strip.setWrapping(False)
        self.strip.setIconSize(THUMB)
        self.strip.setFixedHeight(THUMB.height() + 44)
        self.strip.setMovement(QListWidget.Movement.Static)
        self.strip.setToolTip("Double-click a photo to see it at full size with its readings")
        lay = QVBoxLayout(self)
        lay.setContentsMargins(4, 4, 4, 4)
        lay.addWidget(self.title)
        lay.addLayout(bar)
        lay.addWidget(self.view, 1)
        lay.addWidget(self.message)
        lay.addWidget(self.strip)
        self.dialogs = []

        self.border.toggled.connect(doc.set_border)
        self.highlight.currentIndexChanged.connect(self._highlight)
        self.view.hovered.connect(doc.set_hover)
        self.view.left.connect(lambda: doc.set_hover(None))
        self.view.photoActivated.connect(self.open_photo)
        self.strip.itemDoubleClicked.connect(
            lambda it: self.open_photo(int(it.data(Qt.ItemDataRole.UserRole))))
        doc.loaded.connect(self._loaded)
        doc.categoriesChanged.connect(self._categories)
        doc.compositeChanged.connect(self._composite)
        doc.selectionChanged.connect(self._selection)

    def _loaded(self):
        self._categories()
        self.view.clear()
        self.strip.clear()
        self.title.setText("Click a marker on the route to see its composite")
        self.message.setText("")

    def _categories(self):
        cur = self.doc.highlight
        self.highlight.blockSignals(True)
        self.highlight.clear()
        self.highlight.addItem("none", 0)
        for c, cat in sorted(self.doc.categories.items()):
            if 1 <= c <= 4:
                pm = QPixmap(12, 12)
                pm.fill(QColor(cat.colour))
                self.highlight.addItem(QIcon(pm), cat.name, c)
        self.highlight.setCurrentIndex(max(0, self.highlight.findData(cur or 0)))
        self.highlight.blockSignals(False)

    def _highlight(self, _):
        self.doc.set_highlight(self.highlight.currentData())

    def _selection(self, i):
        self.strip.clear()
        if i < 0:
            self.view.clear()
            self.title.setText("Click a marker on the route to see its composite")
            return
        self.title.setText(f"Viewpoint {i + 1}: rendering…")
        photos = self.doc.viewpoint_photos(i)
        for r, ph in photos:
            it = QListWidgetItem(ph.name if ph else f"record {r}")
            it.setData(Qt.ItemDataRole.UserRole, r)
            it.setSizeHint(QSize(THUMB.width() + 16, THUMB.height() + 36))
            self.strip.addItem(it)
        # the strip's photos are decoded once the composite is in: on two cores, decoding
        # them beside the composite's own decode made the composite a third slower
        self._thumbs_wanted = i if self.doc.match is not None else None

    def _thumbs(self, i, imgs):
        if i != self.doc.selected or len(imgs) != self.strip.count():
            return
        for k, img in enumerate(imgs):
            if img is not None and not isinstance(img, str):
                self.strip.item(k).setIcon(QIcon(QPixmap.fromImage(img)))

    def _request_thumbs(self):
        i, self._thumbs_wanted = self._thumbs_wanted, None
        if i is None or i != self.doc.selected or self.doc.match is None:
            return
        # the composite decoded its photos already: their thumbnails came with it
        have = self.doc.shown.thumbs if self.doc.shown is not None else {}
        photos = self.doc.viewpoint_photos(i)
        imgs = [have.get(ph.path) if ph is not None else None for _, ph in photos]
        self._thumbs(i, imgs)
        if any(ph is not None and img is None for (_, ph), img in zip(photos, imgs)):
            self.doc.thumbnails(i, (THUMB.width(), THUMB.height()),
                                lambda imgs, i=i: self._thumbs(i, imgs))

    def _composite(self):
        doc = self.doc
        self._request_thumbs()
        s = doc.shown
        if s is None:
            self.view.clear()
            if doc.selected >= 0:
                self.title.setText(f"Viewpoint {doc.selected + 1}")
            self.message.setText(doc.composite_error or "")
            return
        lay = s.layout
        vp = doc.processed.route.viewpoints[s.viewpoint]
        self.view.show_composite(s.image, lay, s.drawn)
        lo, hi = lay.yaw_min % 360, lay.yaw_max % 360
        self.title.setText(f"<b>Viewpoint {s.viewpoint + 1}</b> — {plural(len(s.drawn), 'photo')} at "
                           f"({vp.x:.1f}, {vp.y:.1f}), {vp.t_s:.1f} s; yaw {lo:.0f}° to "
                           f"{hi:.0f}°. Move the mouse over it: the arrow on the route "
                           f"follows.")
        self.message.setText("\n".join(s.notes))

    def open_photo(self, record: int):
        for old in [x for x in self.dialogs if not x.isVisible()]:
            old.deleteLater()
        self.dialogs = [x for x in self.dialogs if x.isVisible()]
        d = PhotoDialog(self.doc, record, self)
        self.dialogs.append(d)
        d.show()
        return d

    def close_dialogs(self):
        for d in self.dialogs:
            d.close()
            d.deleteLater()
        self.dialogs = []
