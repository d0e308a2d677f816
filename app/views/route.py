"""The route view (thesis §6.4.1, §6.4.2.1, §6.4.2.4): pyqtgraph, equal aspect, north up.

The path with a dot per step, the start and end, the loop-closure gap (start to the final
viewpoint), one marker per viewpoint drawn as a filled circle split into equal sectors, one
per category present, in the categories' colours (starting at north, clockwise, in category
order), the direction arrow from the selected marker, and the floor plan beneath.

Items are created once and updated with new data; markers and the arrow are drawn at a
fixed size in pixels whatever the zoom, with brushes shared per colour.
"""
from __future__ import annotations

import math

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QPointF, QRectF, Qt, Signal
from PySide6.QtGui import (QBrush, QColor, QFontMetrics, QPainterPath, QPen, QPolygonF,
                           QTransform)
from PySide6.QtWidgets import QLabel, QToolTip, QVBoxLayout, QWidget

MARKER_RADIUS = 9          # px
ARROW_LENGTH = 70          # px
DOT_SIZE = 4               # px
LONG_DOTS = 2000           # step dots above which a paint draws them square and de-duplicated
WALKER = "#0072B2"         # the replay's walker and trail (Okabe & Ito blue)
CURSOR = "#CC79A7"         # the signal plots' time cursor on the route

LIGHT = dict(background="#fbfbf8", path="#5b5b5b", dots="#3a3a3a", gap="#b00020",
             outline="#202020", arrow="#111111", arrow_halo="#ffffff", text="#202020",
             start="#ffffff", selected="#111111", axis="#404040")
DARK = dict(background="#1d1f21", path="#a8a8a8", dots="#d0d0d0", gap="#ff6f6f",
            outline="#f0f0f0", arrow="#ffffff", arrow_halo="#000000", text="#e8e8e8",
            start="#1d1f21", selected="#ffffff", axis="#c8c8c8")


def _map_points(tr: QTransform, x: np.ndarray, y: np.ndarray):
    """Apply an affine QTransform to arrays of points."""
    return (tr.m11() * x + tr.m21() * y + tr.dx(), tr.m12() * x + tr.m22() * y + tr.dy())


def _export_scale(item) -> float:
    """How much larger than on screen an exporter draws (1 on screen)."""
    opts = getattr(item, "_exportOpts", False)
    return float(opts.get("resolutionScale", 1.0)) if opts else 1.0


def _polygon(x: np.ndarray, y: np.ndarray) -> QPolygonF:
    if len(x) == 0:
        return QPolygonF()
    poly = pg.functions.create_qpolygonf(len(x))
    arr = pg.functions.ndarray_from_qpolygonf(poly)
    arr[:, 0], arr[:, 1] = x, y
    return poly


class RoutePath(pg.PlotCurveItem):
    """The walked path. A long one is drawn on screen from the points that move at least
    half a pixel, as a one-pixel line without antialiasing: the same picture from a few
    thousand segments instead of tens of thousands, so a paint stays well inside the 50 ms
    the window may stall. Exports (SVG, print) draw every point."""

    LONG = 2000

    def setData(self, *args, **kargs):
        super().setData(*args, **kargs)
        x, y = self.xData, self.yData      # bounds once, not on every change of the view
        self._range = ((float(np.min(x)), float(np.max(x)), float(np.min(y)),
                        float(np.max(y))) if x is not None and len(x) else None)

    def dataBounds(self, ax, frac=1.0, orthoRange=None):
        r = getattr(self, "_range", None)
        if r is None or frac != 1.0 or orthoRange is not None:
            return super().dataBounds(ax, frac, orthoRange)
        return (r[0], r[1]) if ax == 0 else (r[2], r[3])

    def paint(self, p, opt, widget):
        x, y = self.xData, self.yData
        if x is None or len(x) < self.LONG or getattr(self, "_exportOpts", False):
            return super().paint(p, opt, widget)
        X, Y = _map_points(p.transform(), np.asarray(x, float), np.asarray(y, float))
        qx, qy = np.round(X * 2), np.round(Y * 2)
        keep = np.ones(len(X), bool)
        keep[1:] = (qx[1:] != qx[:-1]) | (qy[1:] != qy[:-1])
        p.save()
        p.resetTransform()
        p.setRenderHint(p.RenderHint.Antialiasing, False)
        # a hairline: Qt strokes wider lines through its general path filler, 33 ms for a
        # 30,000-point path against 1 ms at one pixel (offscreen, 900 x 600 px)
        pen = QPen(self.opts["pen"])
        pen.setWidth(1)
        pen.setCosmetic(True)
        p.setPen(pen)
        p.drawPolyline(_polygon(X[keep], Y[keep]))
        p.restore()


class _PixelSized(pg.GraphicsObject):
    """An item whose data are points and whose drawing has a size in pixels."""

    pad_px = 0

    def __init__(self):
        super().__init__()
        self._x = np.zeros(0)
        self._y = np.zeros(0)
        self._bounds = QRectF()

    def set_points(self, x, y):
        self.prepareGeometryChange()
        self._x, self._y = np.asarray(x, float), np.asarray(y, float)
        if len(self._x):
            x0, x1, y0, y1 = self._x.min(), self._x.max(), self._y.min(), self._y.max()
            self._bounds = QRectF(x0, y0, max(x1 - x0, 1e-9), max(y1 - y0, 1e-9))
        else:
            self._bounds = QRectF()
        self.informViewBoundsChanged()
        self.update()

    def dataBounds(self, ax, frac=1.0, orthoRange=None):
        if not len(self._x):
            return None, None
        d = self._x if ax == 0 else self._y
        return float(d.min()), float(d.max())

    def pixelPadding(self):
        return self.pad_px

    def boundingRect(self):
        if self._bounds.isNull():
            return QRectF()
        px = self.pixelVectors()
        if px is None or px[0] is None:
            return self._bounds
        w = abs(px[0].x()) + abs(px[1].x())
        h = abs(px[0].y()) + abs(px[1].y())
        p = self.pad_px + 2
        return self._bounds.adjusted(-p * w, -p * h, p * w, p * h)

    def viewTransformChanged(self):
        self.prepareGeometryChange()


class StepDots(_PixelSized):
    """A dot per step (drawn as one polygon of points: fast for a long walk)."""

    pad_px = DOT_SIZE

    def __init__(self):
        super().__init__()
        self.pen = QPen(QColor(LIGHT["dots"]), DOT_SIZE)
        self.pen.setCosmetic(True)
        self.pen.setCapStyle(Qt.PenCapStyle.RoundCap)
        self._poly = QPolygonF()

    def set_points(self, x, y):
        self._poly = _polygon(np.asarray(x, float), np.asarray(y, float))
        super().set_points(x, y)

    def set_colour(self, colour):
        self.pen.setColor(QColor(colour))
        self.update()

    def paint(self, p, *args):
        if self._poly.isEmpty():
            return
        many = self._poly.size() > LONG_DOTS and not getattr(self, "_exportOpts", False)
        # thousands of dots: square and unsmoothed (they are 4 px: it looks the same)
        p.setRenderHint(p.RenderHint.Antialiasing, not many)
        self.pen.setCapStyle(Qt.PenCapStyle.SquareCap if many else Qt.PenCapStyle.RoundCap)
        self.pen.setWidthF((DOT_SIZE - (1 if many else 0)) * _export_scale(self))
        p.setPen(self.pen)
        if not many:
            p.drawPoints(self._poly)
            return
        # on screen, dots that would land on the same few pixels are drawn once: a long
        # walk's tens of thousands of steps become the few thousand that can be told apart
        X, Y = _map_points(p.transform(), self._x, self._y)
        cell = max(DOT_SIZE - 2, 1)
        keys = np.unique(np.round(X / cell).astype(np.int64) * 1_000_003
                         + np.round(Y / cell).astype(np.int64), return_index=True)[1]
        p.save()
        p.resetTransform()
        p.drawPoints(_polygon(X[keys], Y[keys]))
        p.restore()


class Markers(_PixelSized):
    """The viewpoint markers: pie sectors per category present (§6.4.2.1)."""

    pad_px = MARKER_RADIUS + 4

    def __init__(self):
        super().__init__()
        self.cats: list[tuple] = []
        self.visible = np.zeros(0, bool)
        self.selected = -1
        self.brushes: dict[int, QBrush] = {}
        self.outline = QPen(QColor(LIGHT["outline"]), 1.2)
        self.outline.setCosmetic(True)
        self.sel_pen = QPen(QColor(LIGHT["selected"]), 3)
        self.sel_pen.setCosmetic(True)
        self._sprites = {}
        self._per_marker = None       # (dpr, [sprite of each marker]) until something changes

    def set_markers(self, x, y, cats, visible, brushes):
        self.cats, self.visible, self.brushes = list(cats), np.asarray(visible, bool), brushes
        kinds: dict = {}
        self._kind = np.fromiter((kinds.setdefault(c, len(kinds)) for c in self.cats),
                                 np.int64, len(self.cats))
        self._per_marker = None
        self.set_points(x, y)

    def set_visible_mask(self, visible, brushes):
        self.visible, self.brushes = np.asarray(visible, bool), brushes
        self._per_marker = None
        self.update()

    def set_selected(self, i):
        self.selected = i
        self._per_marker = None
        self.update()

    def _marker_sprites(self, dpr) -> list:
        """Each marker's sprite, worked out once per change rather than once per paint (a
        long walk has thousands of markers, and every paint must stay well under 50 ms)."""
        if self._per_marker is None or self._per_marker[0] != dpr:
            plain = {c: self._sprite(c, False, dpr) for c in set(self.cats)}
            sprites = [plain[c] for c in self.cats]
            if 0 <= self.selected < len(sprites):
                sprites[self.selected] = self._sprite(self.cats[self.selected], True, dpr)
            self._per_marker = (dpr, sprites)
        return self._per_marker[1]

    def brush_of(self, i: int, k: int) -> QBrush:
        """The brush of sector k of marker i (the k-th category present)."""
        return self.brushes[self.cats[i][k]]

    def _draw_marker(self, p, cx, cy, r, cats, selected):
        rect = QRectF(cx - r, cy - r, 2 * r, 2 * r)
        n = len(cats)
        p.setPen(Qt.PenStyle.NoPen)
        if n == 1:
            p.setBrush(self.brushes[cats[0]])
            p.drawEllipse(rect)
        else:
            span = 360.0 / n
            for k, c in enumerate(cats):
                p.setBrush(self.brushes[c])
                # Qt: 0° at three o'clock, anticlockwise; sectors go clockwise from north
                p.drawPie(rect, int(round((90 - k * span) * 16)), int(round(-span * 16)))
        p.setBrush(Qt.BrushStyle.NoBrush)
        if selected:
            p.setPen(self.sel_pen)
            g = self.sel_pen.widthF()
            p.drawEllipse(rect.adjusted(-g, -g, g, g))
        else:
            p.setPen(self.outline)
            p.drawEllipse(rect)

    def _sprite(self, cats, selected, dpr):
        """A marker drawn once into a pixmap (the screen draws thousands of these)."""
        key = (cats, tuple(self.brushes[c].color().rgb() for c in cats), selected, dpr,
               self.outline.color().rgb(), self.sel_pen.color().rgb())
        pm = self._sprites.get(key)
        if pm is None:
            from PySide6.QtGui import QPainter, QPixmap
            half = MARKER_RADIUS + 5
            pm = QPixmap(int(2 * half * dpr), int(2 * half * dpr))
            pm.setDevicePixelRatio(dpr)
            pm.fill(Qt.GlobalColor.transparent)
            q = QPainter(pm)
            q.setRenderHint(QPainter.RenderHint.Antialiasing, True)
            self.outline.setWidthF(1.2)
            self.sel_pen.setWidthF(3)
            self._draw_marker(q, half, half, MARKER_RADIUS, cats, selected)
            q.end()
            self._sprites[key] = pm
        return pm

    def paint(self, p, *args):
        if not len(self._x):
            return
        tr = p.transform()
        X, Y = _map_points(tr, self._x, self._y)
        p.save()
        p.resetTransform()
        p.setRenderHint(p.RenderHint.Antialiasing, True)
        k = _export_scale(self)
        exporting = bool(getattr(self, "_exportOpts", False))
        r = MARKER_RADIUS * k
        # only the markers inside the painted area
        dev = p.device()
        w, h = (dev.width(), dev.height()) if dev is not None else (1e9, 1e9)
        inside = self.visible & (X > -2 * r) & (Y > -2 * r) & (X < w + 2 * r) & (Y < h + 2 * r)
        if 0 <= self.selected < len(X):
            inside[self.selected] = False
        idx = np.flatnonzero(inside)
        if not exporting and len(idx) > LONG_DOTS:
            # markers of one kind on the same pixel are drawn once, the last of them (it
            # is the one on top): a walk that comes back to its spots has many such
            key = ((np.round(X[idx]).astype(np.int64) + 2 ** 20) * 2 ** 21
                   + np.round(Y[idx]).astype(np.int64) + 2 ** 20) * 64 + self._kind[idx] % 64
            last = len(idx) - 1 - np.unique(key[::-1], return_index=True)[1]
            idx = idx[np.sort(last)]
        order = idx.tolist()
        if 0 <= self.selected < len(X) and self.visible[self.selected]:
            order.append(self.selected)       # the selected one on top
        if exporting:                          # vectors for SVG and print
            self.outline.setWidthF(1.2 * k)
            self.sel_pen.setWidthF(3 * k)
            for i in order:
                self._draw_marker(p, X[i], Y[i], r, self.cats[i], i == self.selected)
        else:
            dpr = dev.devicePixelRatioF() if dev is not None else 1.0
            half = MARKER_RADIUS + 5
            sprites = self._marker_sprites(dpr)
            xs, ys = (X - half).tolist(), (Y - half).tolist()
            draw = p.drawPixmap
            for i in order:
                draw(QPointF(xs[i], ys[i]), sprites[i])
        p.restore()


class Arrow(pg.GraphicsObject):
    """The direction arrow from the selected viewpoint (§6.4.2.4): a fixed length in
    pixels, pointing along a compass bearing (degrees clockwise from north)."""

    def __init__(self, length_px: float = ARROW_LENGTH, start_px: float = MARKER_RADIUS + 3):
        super().__init__()
        self.origin = None
        self.bearing = None
        self.length_px, self.start_px = length_px, start_px
        self.pen = QPen(QColor(LIGHT["arrow"]), 3)
        self.pen.setCosmetic(True)
        self.pen.setCapStyle(Qt.PenCapStyle.RoundCap)
        self.halo = QPen(QColor(LIGHT["arrow_halo"]), 6)
        self.halo.setCosmetic(True)
        self.halo.setCapStyle(Qt.PenCapStyle.RoundCap)

    def set_arrow(self, origin, bearing):
        self.prepareGeometryChange()
        self.origin, self.bearing = origin, bearing
        self.update()

    def direction(self):
        """The unit vector of the bearing in route coordinates (x east, y north)."""
        b = math.radians(self.bearing)
        return math.sin(b), math.cos(b)

    def boundingRect(self):
        if self.origin is None or self.bearing is None:
            return QRectF()
        px = self.pixelVectors()
        s = 1.0
        if px is not None and px[0] is not None:
            s = max(abs(px[0].x()) + abs(px[1].x()), abs(px[0].y()) + abs(px[1].y()))
        L = (self.length_px + 12) * s
        return QRectF(self.origin[0] - L, self.origin[1] - L, 2 * L, 2 * L)

    def viewTransformChanged(self):
        self.prepareGeometryChange()

    def device_segment(self, tr: QTransform, k: float = 1.0):
        """(x0, y0, x1, y1) of the shaft in device pixels under the item transform tr
        (k: the exporter's scale)."""
        ox, oy = self.origin
        dx, dy = self.direction()
        X0, Y0 = _map_points(tr, np.array([ox, ox + dx]), np.array([oy, oy + dy]))
        vx, vy = X0[1] - X0[0], Y0[1] - Y0[0]
        n = math.hypot(vx, vy) or 1.0
        ux, uy = vx / n, vy / n
        start = self.start_px * k
        return (X0[0] + ux * start, Y0[0] + uy * start,
                X0[0] + ux * self.length_px * k, Y0[0] + uy * self.length_px * k)

    def paint(self, p, *args):
        if self.origin is None or self.bearing is None:
            return
        k = _export_scale(self)
        x0, y0, x1, y1 = self.device_segment(p.transform(), k)
        ux, uy = (x1 - x0), (y1 - y0)
        n = math.hypot(ux, uy) or 1.0
        ux, uy = ux / n, uy / n
        head = QPainterPath()
        hl, hw = 14 * k, 7 * k
        self.pen.setWidthF(3 * k)
        self.halo.setWidthF(6 * k)
        bx, by = x1 - ux * hl, y1 - uy * hl
        head.moveTo(x1 + ux * 2 * k, y1 + uy * 2 * k)
        head.lineTo(bx - uy * hw, by + ux * hw)
        head.lineTo(bx + uy * hw, by - ux * hw)
        head.closeSubpath()
        p.save()
        p.resetTransform()
        p.setRenderHint(p.RenderHint.Antialiasing, True)
        for pen in (self.halo, self.pen):
            p.setPen(pen)
            p.setBrush(QBrush(pen.color()))
            p.drawLine(QPointF(x0, y0), QPointF(bx, by))
            p.drawPath(head)
        p.restore()


class RouteViewBox(pg.ViewBox):
    """A ViewBox that lets the route view handle clicks and drags first."""

    def __init__(self, *a, **k):
        super().__init__(*a, **k)
        self.click_handler = None
        self.drag_handler = None

    def mouseClickEvent(self, ev):
        if ev.button() == Qt.MouseButton.LeftButton and self.click_handler is not None:
            if self.click_handler(self.mapSceneToView(ev.scenePos())):
                ev.accept()
                return
        super().mouseClickEvent(ev)

    def mouseDragEvent(self, ev, axis=None):
        if ev.button() == Qt.MouseButton.LeftButton and self.drag_handler is not None:
            if self.drag_handler(ev, self.mapSceneToView(ev.scenePos())):
                ev.accept()
                return
        super().mouseDragEvent(ev, axis)


class RouteView(QWidget):
    """The central view. Listens to the document; sends it selections."""

    status = Signal(str)          # a hint for the status bar (alignment steps)

    def __init__(self, doc, parent=None):
        super().__init__(parent)
        self.doc = doc
        self.colours = dict(LIGHT)
        self.vb = RouteViewBox()
        self.plot = pg.PlotWidget(viewBox=self.vb)
        self.plot.setObjectName("routePlot")
        self.plot.setMenuEnabled(False)
        self.vb.setAspectLocked(True, 1.0)
        self.plot.showGrid(x=True, y=True, alpha=0.15)
        self.plot.setLabel("bottom", "east (steps)")
        self.plot.setLabel("left", "north (steps)")
        self._unit = "steps"
        # the left axis keeps one width: sized to its tick labels, it grew and shrank with
        # the range, and every change laid the plot out again and moved the locked aspect's
        # range, which repainted a long walk's route three more times after it arrived
        left = self.plot.getAxis("left")
        fm = QFontMetrics(left.style["tickFont"] or left.font())
        axis_px = fm.horizontalAdvance("-8888.8") + fm.height() + 12
        left.setWidth(axis_px)
        lay = QVBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.addWidget(self.plot)
        self.north = QLabel("N ▲", self.plot)
        self.north.move(axis_px + 12, 10)          # inside the plot, beside its axis
        self.north.setObjectName("northIndicator")
        self.north.setStyleSheet("font-weight: bold; background: transparent;")

        self.plan_item = pg.ImageItem(axisOrder="row-major")
        self.plan_item.setZValue(-100)
        self.plan_item.setVisible(False)
        self.path = RoutePath(pen=pg.mkPen(LIGHT["path"], width=1.5), skipFiniteCheck=True)
        self.dots = StepDots()
        self.gap = pg.PlotCurveItem(pen=pg.mkPen(LIGHT["gap"], width=2,
                                                 style=Qt.PenStyle.DashLine))
        self.ends = pg.ScatterPlotItem(pxMode=True)
        self.start_label = pg.TextItem("start", anchor=(-0.25, 1.1), color=LIGHT["text"])
        self.end_label = pg.TextItem("end", anchor=(-0.25, -0.1), color=LIGHT["text"])
        self.markers = Markers()
        self.arrow = Arrow()
        # the replay: the route walked so far over the path, the walker facing its heading
        self.trail = pg.PlotCurveItem(pen=pg.mkPen(WALKER, width=3), skipFiniteCheck=True)
        self.trail.setVisible(False)
        self.walker = Arrow(length_px=34, start_px=0)
        self.walker.pen.setColor(QColor(WALKER))
        self.walker_dot = pg.ScatterPlotItem(pxMode=True, size=12, symbol="o",
                                             brush=pg.mkBrush(WALKER),
                                             pen=pg.mkPen("#ffffff", width=2))
        # the time cursor of the signal plots: where the walker was at the hovered time
        self.cursor_dot = pg.ScatterPlotItem(pxMode=True, size=14, symbol="o",
                                             brush=pg.mkBrush(0, 0, 0, 0),
                                             pen=pg.mkPen(CURSOR, width=3))
        for z, item in enumerate((self.path, self.dots, self.gap, self.ends, self.trail,
                                  self.markers, self.arrow, self.walker, self.walker_dot,
                                  self.cursor_dot)):
            item.setZValue(z)
            self.vb.addItem(item)
        self.vb.addItem(self.plan_item)
        for t in (self.start_label, self.end_label):
            t.setZValue(6)
            self.vb.addItem(t)
        self._brushes: dict[str, QBrush] = {}
        self._mx = np.zeros(0)
        self._my = np.zeros(0)
        self._load_pending = False
        self._live_drawn = None     # what a stream last drew (see _route)
        self._align = None          # None | "start" | "drag"
        self._drag_pixel = None
        self.vb.click_handler = self._clicked
        self.vb.drag_handler = self._dragged
        self.plot.scene().sigMouseMoved.connect(self._moved)

        doc.loaded.connect(self._loaded)
        doc.routeChanged.connect(self._route)
        doc.routeChanged.connect(self._follow_live)
        doc.categoriesChanged.connect(self._categories)
        doc.selectionChanged.connect(self._selection)
        doc.arrowChanged.connect(self._arrow)
        doc.floorPlanChanged.connect(self._plan)
        doc.replayChanged.connect(self._replay)
        doc.routeChanged.connect(self._replay)
        doc.cursorChanged.connect(self._cursor)
        doc.routeChanged.connect(lambda: self._cursor(doc.cursor_t))

    # --- look -----------------------------------------------------------------------------
    def set_dark(self, dark: bool):
        c = self.colours = dict(DARK if dark else LIGHT)
        self.plot.setBackground(c["background"])
        self.path.setPen(pg.mkPen(c["path"], width=1.5))
        self.dots.set_colour(c["dots"])
        self.gap.setPen(pg.mkPen(c["gap"], width=2, style=Qt.PenStyle.DashLine))
        self.markers.outline.setColor(QColor(c["outline"]))
        self.markers.sel_pen.setColor(QColor(c["selected"]))
        self.arrow.pen.setColor(QColor(c["arrow"]))
        self.arrow.halo.setColor(QColor(c["arrow_halo"]))
        for t in (self.start_label, self.end_label):
            t.setColor(c["text"])
        for ax in ("left", "bottom"):
            self.plot.getAxis(ax).setPen(c["axis"])
            self.plot.getAxis(ax).setTextPen(c["axis"])
        self.north.setStyleSheet(f"font-weight: bold; color: {c['text']}; "
                                 f"background: transparent;")
        self._ends()
        self.markers.update()

    def brush(self, colour: str) -> QBrush:
        b = self._brushes.get(colour)
        if b is None:
            b = self._brushes[colour] = QBrush(QColor(colour))
        return b

    def _category_brushes(self):
        return {c: self.brush(k.colour) for c, k in self.doc.categories.items()}

    # --- document → view ------------------------------------------------------------------
    def _route(self):
        doc = self.doc
        if self._load_pending:      # the walk's first drawing, on its way, draws it all
            return
        xs, ys = doc.route_xy()
        if doc.live is not None:
            # most of a stream's batches bring no step (ten a second, a step or two): the
            # path, its ends and the markers are then as drawn, and redrawing them cost a
            # batch's turn 4 ms and a paint. A step placed anywhere moves the end; a
            # snapshot at the current spot changes its categories.
            vps = doc.processed.route.viewpoints
            sig = (len(xs), float(xs[-1]), float(ys[-1]), len(vps),
                   doc.marker_cats[-1] if len(doc.marker_cats) else None)
            if sig == self._live_drawn:
                return
            self._live_drawn = sig
        else:
            self._live_drawn = None
        # a long walk's path is drawn without antialiasing: tens of thousands of smoothed
        # segments cost a paint more than the 50 ms the window may stall
        self.path.setData(xs, ys, antialias=len(xs) < RoutePath.LONG)
        self.dots.set_points(xs[1:], ys[1:])
        vps = doc.processed.route.viewpoints
        self._mx = np.array([vp.x for vp in vps], float)
        self._my = np.array([vp.y for vp in vps], float)
        end = (vps[-1].x, vps[-1].y) if vps else (float(xs[-1]), float(ys[-1]))
        self.gap.setData([end[0], 0.0], [end[1], 0.0])
        self._ends()
        self.markers.set_markers(self._mx, self._my, doc.marker_cats,
                                 doc.markers_visible(),
                                 self._category_brushes())
        self.markers.set_selected(doc.selected)
        unit = "m" if doc.settings.stride_mode != "unit" else "steps"
        if unit != self._unit:       # a new label lays the axes out again
            self._unit = unit
            self.plot.setLabel("bottom", f"east ({unit})")
            self.plot.setLabel("left", f"north ({unit})")
        self._arrow()

    def _replay(self):
        """The replay's walker and the route walked so far (hidden when not replaying)."""
        doc = self.doc
        on = doc.replay_t is not None and doc.processed is not None
        self.trail.setVisible(on)
        if not on:
            self.walker.set_arrow(None, None)
            self.walker_dot.setData([], [])
            return
        w = doc.walker_at(doc.replay_t)
        xs, ys = doc.route_xy()
        k = w["steps"]
        self.trail.setData(xs[:k + 1], ys[:k + 1])
        self.walker_dot.setData([w["x"]], [w["y"]])
        self.walker.set_arrow((w["x"], w["y"]), w["heading"])

    def _cursor(self, t):
        if t is None or self.doc.processed is None:
            self.cursor_dot.setData([], [])
            return
        w = self.doc.walker_at(t)
        self.cursor_dot.setData([w["x"]], [w["y"]])

    def _ends(self):
        if self.doc.processed is None:
            return
        xs, ys = self.doc.route_xy()
        c = self.colours
        self.ends.setData([{"pos": (0.0, 0.0), "symbol": "s", "size": 13,
                            "brush": pg.mkBrush(c["start"]), "pen": pg.mkPen(c["outline"],
                                                                             width=2)},
                           {"pos": (float(xs[-1]), float(ys[-1])), "symbol": "t1", "size": 13,
                            "brush": pg.mkBrush(c["outline"]), "pen": pg.mkPen(c["outline"])}])
        self.start_label.setPos(0.0, 0.0)
        self.end_label.setPos(float(xs[-1]), float(ys[-1]))

    def _loaded(self):
        # a turn later: the panels' update and the route's first paint of a long walk
        # (tens of thousands of steps, thousands of markers) do not add up in one turn
        if not self._load_pending:
            self._load_pending = True
            self.doc.later(self._load_now)

    def _load_now(self):
        self._load_pending = False
        if self.doc.processed is None:
            return
        self._route()
        self._plan()
        self.fit()

    def _follow_live(self):
        """While streaming, keep the growing route in view (a zoom inside it stays)."""
        if self.doc.live is None or not len(self._mx) and self.doc.processed is None:
            return
        xs, ys = self.doc.route_xy()
        if not len(xs):
            return
        r = self.vb.viewRect()
        if xs.min() < r.left() or xs.max() > r.right() or ys.min() < r.top() \
                or ys.max() > r.bottom():
            # room to grow into: a new range (which redraws the axes and the whole path)
            # only every so often, not with every step
            x0, x1, y0, y1 = float(xs.min()), float(xs.max()), float(ys.min()), float(ys.max())
            grow = max(x1 - x0, y1 - y0, 10.0) * 0.4
            self.vb.setRange(xRange=(x0 - grow, x1 + grow), yRange=(y0 - grow, y1 + grow),
                             padding=0.0)

    def _categories(self):
        doc = self.doc
        if self._load_pending:
            return
        self.markers.set_visible_mask(doc.markers_visible(), self._category_brushes())

    def _selection(self, i):
        if self._load_pending:
            return
        self.markers.set_selected(i)
        self._arrow()

    def _arrow(self):
        doc = self.doc
        b = doc.arrow_bearing()
        if b is None or doc.selected < 0 or doc.selected >= len(self._mx):
            self.arrow.set_arrow(None, None)
        else:
            self.arrow.set_arrow((float(self._mx[doc.selected]), float(self._my[doc.selected])),
                                 b)

    def _plan(self):
        plan = self.doc.plan
        if plan is None:
            self.plan_item.setVisible(False)
            return
        if self.plan_item.image is not plan.image:
            self.plan_item.setImage(plan.image, autoLevels=False, levels=(0, 255))
        a, b = plan.coefficients()
        ar, ai, br, bi = a.real, a.imag, b.real, b.imag
        self.plan_item.setTransform(QTransform(ar, ai, ai, -ar, br, bi))
        self.plan_item.setOpacity(plan.opacity)
        self.plan_item.setVisible(True)

    # --- view actions ---------------------------------------------------------------------
    def fit(self):
        items = [self.path, self.markers, self.ends]
        if self.doc.processed is not None:
            self.vb.autoRange(items=items, padding=0.08)

    def zoom(self, factor: float):
        self.vb.scaleBy((1 / factor, 1 / factor))

    # --- geometry for the mouse (and the tests) -------------------------------------------
    def data_to_widget(self, x, y) -> QPointF:
        """Viewport pixel of a route point."""
        scene = self.vb.mapViewToScene(QPointF(float(x), float(y)))
        return QPointF(self.plot.mapFromScene(scene))

    def marker_at(self, view_pt, radius_px: float = MARKER_RADIUS + 2) -> int:
        """The visible marker under a view (route) point, the nearest; -1 for none (also
        while a walk just opened waits for its first drawing: the markers shown are the
        last walk's)."""
        if not len(self._mx) or self._load_pending:
            return -1
        px = self.vb.viewPixelSize()
        dx = (self._mx - view_pt.x()) / px[0]
        dy = (self._my - view_pt.y()) / px[1]
        d = np.hypot(dx, dy)
        d[~self.markers.visible] = np.inf
        i = int(np.argmin(d))
        return i if d[i] <= radius_px else -1

    def tooltip(self, i: int) -> str:
        doc = self.doc
        vp = doc.processed.route.viewpoints[i]
        rows = []
        for r, ph in doc.viewpoint_photos(i):
            rd = doc.reading(r)
            name = ph.name if ph is not None else "(no photo)"
            cat = doc.categories.get(rd["category"])
            rows.append(f"<tr><td>{name}</td><td>{rd['t_s']:.1f} s</td>"
                        f"<td>{rd['yaw']:.1f}°</td><td>{rd['pitch']:+.1f}°</td>"
                        f"<td>{cat.name if cat else rd['category']}</td></tr>")
        return (f"<b>Viewpoint {i + 1}</b> at ({vp.x:.1f}, {vp.y:.1f}), {vp.t_s:.1f} s"
                f"<table cellspacing=4><tr><th align=left>photo</th><th>time</th>"
                f"<th>heading</th><th>pitch</th><th>category</th></tr>{''.join(rows)}</table>")

    def _moved(self, scene_pos):
        if self.doc.processed is None or self._load_pending:
            return
        if self._align == "start":
            return
        pt = self.vb.mapSceneToView(scene_pos)
        i = self.marker_at(pt)
        if i >= 0:
            gp = self.plot.mapToGlobal(self.plot.mapFromScene(scene_pos))
            QToolTip.showText(gp, self.tooltip(i), self.plot)
            self.plot.viewport().setCursor(Qt.CursorShape.PointingHandCursor)
        else:
            QToolTip.hideText()
            self.plot.viewport().unsetCursor()

    def _clicked(self, pt) -> bool:
        if self._align == "start":
            self._place_start(pt)
            return True
        i = self.marker_at(pt)
        if i >= 0:
            self.doc.select_viewpoint(i)
            return True
        return False

    # --- floor plan alignment -------------------------------------------------------------
    def begin_alignment(self):
        """Step 1: click where the walk started on the plan; step 2: drag a second point
        of the plan to where it belongs (scale and rotation about the start)."""
        if self.doc.plan is None:
            return
        self._align = "start"
        self.plot.viewport().setCursor(Qt.CursorShape.CrossCursor)
        self.status.emit("Align the plan: click the spot on the plan where the walk started")

    def _place_start(self, pt):
        plan = self.doc.plan
        a, _ = plan.coefficients()
        u, v = plan.to_pixel(pt.x(), pt.y())
        w = plan.size[0]
        p1 = (u + w / 4, v)
        z0, z1 = complex(u, -v), complex(p1[0], -p1[1])
        q1 = a * (z1 - z0)                       # the start goes to the route's origin
        self.doc.set_plan_alignment((u, v), (0.0, 0.0), p1, (q1.real, q1.imag))
        self._align = "drag"
        self.status.emit("Now drag a second point of the plan (a corner the walk passed) "
                         "to where it lies on the route: this sets scale and rotation")

    def _dragged(self, ev, pt) -> bool:
        if self._align != "drag":
            return False
        plan = self.doc.plan
        if ev.isStart():
            start_pt = self.vb.mapSceneToView(ev.buttonDownScenePos())
            self._drag_pixel = plan.to_pixel(start_pt.x(), start_pt.y())
        if self._drag_pixel is None:
            return True
        if math.hypot(pt.x(), pt.y()) > 1e-9 and \
                math.hypot(self._drag_pixel[0] - plan.p0[0], self._drag_pixel[1] - plan.p0[1]) > 1:
            self.doc.set_plan_alignment(plan.p0, plan.q0, self._drag_pixel, (pt.x(), pt.y()))
        if ev.isFinish():
            self._align = None
            self._drag_pixel = None
            self.plot.viewport().unsetCursor()
            p = self.doc.plan
            self.status.emit(f"Plan aligned: {p.scale():.4g} route units per plan pixel, "
                             f"turned {p.rotation_deg():.1f}°")
        return True

    def cancel_alignment(self):
        self._align = None
        self.plot.viewport().unsetCursor()

    @property
    def aligning(self):
        return self._align
