"""The route as a figure (thesis §6.4.1, §6.4.2.1, §6.4.2.4): pyqtgraph, equal aspect, north up.

The path with a dot per step, the start and end, the loop-closure gap (start to the final
viewpoint), one marker per viewpoint drawn as a filled circle split into equal sectors, one
per category present, in the categories' colours (starting at north, clockwise, in category
order), the direction arrow from the selected marker, and the floor plan beneath.

Items are created once and updated with new data; markers and the arrow are drawn at a
fixed size in pixels whatever the zoom, with brushes shared per colour. `RouteFigure` draws
them from plain values; the window's `RouteView` (in `route`) embeds one.
"""
from __future__ import annotations

import math

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QPointF, QRectF, Qt
from PySide6.QtGui import (QBrush, QColor, QFontMetrics, QImage, QPainterPath, QPen, QPolygonF,
                           QTransform)
from PySide6.QtWidgets import QLabel

MARKER_RADIUS = 9          # px
ARROW_LENGTH = 70          # px
DOT_SIZE = 4               # px
LONG_DOTS = 2000           # step dots above which a paint draws them square and de-duplicated
CLUSTER_FRACTION = 0.8     # markers whose centres are closer than this × radius are a heap
NUMBERED_IN_VIEW = 40      # at most this many markers in sight: each carries its number
WALKER = "#0072B2"         # the replay's walker and trail (Okabe & Ito blue)
CURSOR = "#CC79A7"         # the signal plots' time cursor on the route

LIGHT = dict(background="#fbfbf8", path="#5b5b5b", dots="#3a3a3a", gap="#b00020",
             outline="#202020", arrow="#111111", arrow_halo="#ffffff", text="#202020",
             start="#ffffff", selected="#111111", axis="#404040", walked="#9a9a9a",
             pin="#7a1fa2")
DARK = dict(background="#1d1f21", path="#a8a8a8", dots="#d0d0d0", gap="#ff6f6f",
            outline="#f0f0f0", arrow="#ffffff", arrow_halo="#000000", text="#e8e8e8",
            start="#1d1f21", selected="#ffffff", axis="#c8c8c8", walked="#6a6a6a",
            pin="#e0a0ff")


def _map_points(tr: QTransform, x: np.ndarray, y: np.ndarray):
    """Apply an affine QTransform to arrays of points."""
    return (tr.m11() * x + tr.m21() * y + tr.dx(), tr.m12() * x + tr.m22() * y + tr.dy())


def _export_scale(item) -> float:
    """How much larger than on screen an exporter draws (1 on screen)."""
    opts = getattr(item, "_exportOpts", False)
    return float(opts.get("resolutionScale", 1.0)) if opts else 1.0


def _scaled(font, k: float):
    from PySide6.QtGui import QFont
    f = QFont(font)
    f.setPointSizeF(font.pointSizeF() * k)
    return f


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
        # each marker's viewpoint number beside it (the report: "Viewpoint 7" is found on
        # the map); a number that would overlap one drawn already is left out
        self.numbered = False
        self.words: list = []        # (x, y, text, anchor): words over the route to avoid
        self.last_clusters: list = []     # the heaps the last paint counted
        self.badge_boxes: list = []       # where their counts were drawn (device pixels)
        self.text_colour = QColor(LIGHT["text"])
        self.halo_colour = QColor(LIGHT["background"])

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
        # data → device, for the words' boxes: a copy (the painter's own is reset below)
        self._paint_tr = QTransform(tr)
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
        if self.numbered:
            self._draw_numbers(p, X, Y, order, r, k)
        elif not exporting and order:
            alone, badges = self._draw_clusters(p, X, Y, order, r)
            # zoomed in far enough that few markers are in sight: each says its number
            if len(order) <= NUMBERED_IN_VIEW and alone:
                self._draw_numbers(p, X, Y, alone, r, 1.0, badges)
        p.restore()

    def clusters(self, X, Y, order, r) -> list:
        """Markers drawn on top of one another (centres closer than CLUSTER_FRACTION of a
        marker's radius): lists of their indices, the one drawn on top last."""
        cell = max(r * CLUSTER_FRACTION, 1.0)
        grid: dict = {}
        groups: list = []
        for i in order:
            cx, cy = int(X[i] // cell), int(Y[i] // cell)
            hit = None
            for dx in (-1, 0, 1):
                for dy in (-1, 0, 1):
                    for g in grid.get((cx + dx, cy + dy), ()):
                        j = groups[g][0]
                        if (X[i] - X[j]) ** 2 + (Y[i] - Y[j]) ** 2 < cell * cell:
                            hit = g
                            break
                    if hit is not None:
                        break
                if hit is not None:
                    break
            if hit is None:
                grid.setdefault((cx, cy), []).append(len(groups))
                groups.append([i])
            else:
                groups[hit].append(i)
        return groups

    def _draw_clusters(self, p, X, Y, order, r) -> list:
        """A count on each heap of markers (how many viewpoints lie there, as digiKam's map
        says it); the markers alone are returned (they may carry their numbers)."""
        from PySide6.QtGui import QFont
        groups = self.clusters(X, Y, order, r)
        self.last_clusters = [g for g in groups if len(g) > 1]
        self.badge_boxes = []
        if not self.last_clusters:
            return [g[0] for g in groups], []
        font = QFont()
        font.setPointSizeF(7.0)
        font.setBold(True)
        p.setFont(font)
        fm = p.fontMetrics()
        words = self._word_boxes(self._paint_tr, 1.0)
        for g in self.last_clusters:
            top = g[-1]
            label = str(len(g))
            w = max(fm.horizontalAdvance(label) + 6, fm.height())
            h = fm.height()
            # upper right of the heap, else another side clear of "start", "end" and the
            # badges drawn (a badge on "end" hid both)
            for bx, by in ((X[top] + 0.35 * r, Y[top] - r - h * 0.5),
                           (X[top] + 0.35 * r, Y[top] + r - h * 0.5),
                           (X[top] - 0.35 * r - w, Y[top] - r - h * 0.5),
                           (X[top] - 0.35 * r - w, Y[top] + r - h * 0.5)):
                box = QRectF(bx, by, w, h)
                if not any(box.intersects(o) for o in words + self.badge_boxes):
                    break
            else:
                box = QRectF(X[top] + 0.35 * r, Y[top] - r - h * 0.5, w, h)
            self.badge_boxes.append(box)
            p.setPen(QPen(self.halo_colour, 1.2))
            p.setBrush(QBrush(self.text_colour))
            p.drawRoundedRect(box, box.height() / 2, box.height() / 2)
            p.setPen(QPen(self.halo_colour))
            p.drawText(box, int(Qt.AlignmentFlag.AlignCenter), label)
        p.setBrush(Qt.BrushStyle.NoBrush)
        return [g[0] for g in groups if len(g) == 1], list(self.badge_boxes)

    def _draw_numbers(self, p, X, Y, order, r, k, avoid=()):
        """Viewpoint numbers (1-based) beside the markers in `order`, on a halo of the
        background. In viewpoint order, each takes the first place around its marker
        (upper right first, then the other sides, then further out with a short leader)
        that covers no other marker, no number drawn and neither "start" nor "end": a
        number lying on a neighbour's marker read as that marker's. The record
        (`numbered`) never leaves a number out; the screen leaves out one with no free
        place (zoomed in, each then finds one)."""
        from PySide6.QtGui import QFont
        font = QFont()
        font.setPointSizeF(7.5)
        font.setBold(True)
        p.setFont(font)
        fm = p.fontMetrics()
        s = max(k, 1.0)
        big = font if k <= 1 else _scaled(font, k)
        cell = 40.0 * s
        taken: dict = {}             # grid cell -> the boxes covered (numbers, words)
        discs: dict = {}             # grid cell -> the markers whose disc is there
        for j in order:
            discs.setdefault((int(X[j] // cell), int(Y[j] // cell)), []).append(j)
        for box in self._word_boxes(self._paint_tr, k) + list(avoid):   # and the badges
            taken.setdefault((int(box.left() // cell), int(box.top() // cell)), []).append(box)
        halo = QPen(self.halo_colour, 3 * s)
        lead = QPen(self.text_colour, 0.8 * s)
        rr = r + 1.5 * s             # a disc with its outline
        # where each number went, in device pixels, with the markers' centres and the
        # words' boxes (the tests read what was drawn)
        self.number_boxes: dict = {}
        self.number_scene = (X, Y, rr, self._word_boxes(self._paint_tr, k))

        def clear(i, box):
            cx, cy = int(box.left() // cell), int(box.top() // cell)
            mx, my = box.center().x(), box.center().y()
            own = (mx - X[i]) ** 2 + (my - Y[i]) ** 2
            for dx in (-2, -1, 0, 1, 2):
                for dy in (-2, -1, 0, 1, 2):
                    for b in taken.get((cx + dx, cy + dy), ()):
                        if box.intersects(b):
                            return False
                    for j in discs.get((cx + dx, cy + dy), ()):
                        if j == i:
                            continue
                        nx = min(max(X[j], box.left()), box.right())
                        ny = min(max(Y[j], box.top()), box.bottom())
                        if (X[j] - nx) ** 2 + (Y[j] - ny) ** 2 < rr * rr:
                            return False
                        # nearer its own marker than any other, or it reads as the other's
                        if (mx - X[j]) ** 2 + (my - Y[j]) ** 2 < 1.3 * own:
                            return False
            return True

        for i in sorted(order):
            label = str(i + 1)
            w, h = fm.horizontalAdvance(label) * s, fm.height() * s
            spot = None
            for ring, far in ((0.7, False), (1.6, True), (2.6, True)):
                d = ring * r
                for bx, by in ((X[i] + d, Y[i] - d - h), (X[i] + d, Y[i] + d),
                               (X[i] - d - w, Y[i] - d - h), (X[i] - d - w, Y[i] + d),
                               (X[i] + d + 0.3 * r, Y[i] - h / 2),
                               (X[i] - d - 0.3 * r - w, Y[i] - h / 2),
                               (X[i] - w / 2, Y[i] - d - 0.3 * r - h),
                               (X[i] - w / 2, Y[i] + d + 0.3 * r)):
                    box = QRectF(bx, by, w, h)
                    if clear(i, box):
                        spot = (box, far)
                        break
                if spot is not None:
                    break
            if spot is None:
                if not self.numbered:
                    continue
                spot = (QRectF(X[i] + 0.7 * r, Y[i] - 0.7 * r - h, w, h), False)
            box, far = spot
            self.number_boxes[i] = box
            taken.setdefault((int(box.left() // cell), int(box.top() // cell)),
                             []).append(box.adjusted(-1, -1, 1, 1))
            if far:                  # a leader from the marker's edge to its number
                c = box.center()
                dx, dy = c.x() - X[i], c.y() - Y[i]
                n = max((dx * dx + dy * dy) ** 0.5, 1e-9)
                p.setPen(lead)
                p.drawLine(QPointF(X[i] + dx / n * r, Y[i] + dy / n * r),
                           QPointF(c.x() - dx / n * 0.5 * max(w, h),
                                   c.y() - dy / n * 0.5 * max(w, h)))
            path = QPainterPath()
            path.addText(box.left(), box.bottom() - fm.descent() * s, big, label)
            p.strokePath(path, halo)
            p.fillPath(path, QBrush(self.text_colour))

    def _word_boxes(self, tr, k) -> list:
        """Device boxes of the words drawn over the route ("start", "end"), from
        `words`: (x, y, text, anchor) in data coordinates, as pg.TextItem anchors them."""
        from PySide6.QtGui import QFont, QFontMetricsF
        fm = QFontMetricsF(QFont())
        s = max(k, 1.0)
        out = []
        for x, y, text, (ax, ay) in self.words:
            pt = tr.map(QPointF(float(x), float(y)))
            w, h = (fm.horizontalAdvance(text) + 4) * s, fm.height() * s
            out.append(QRectF(pt.x() - ax * w, pt.y() - ay * h, w, h))
        return out


class Drawn(pg.ScatterPlotItem):
    """Points that are drawn, never clicked (the start and end, the pins' rings, the
    replay's walker): a marker beneath them, a photo where the walk began, takes the
    click."""

    def mouseClickEvent(self, ev):
        ev.ignore()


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


class RouteFigure:
    """The route drawn from plain values, on screen or off it: the path with a dot per step,
    the loop-closure gap, the start and end, the viewpoint markers, the direction arrow and
    the floor plan beneath, in one equal-aspect pyqtgraph plot (`plot`, a widget that need
    never be shown). `RouteView` embeds one and keeps it in step with the document; the
    report makes its own from the document alone, so what it prints never depends on what
    the user's view shows (zoom, theme, selection, replay)."""

    def __init__(self, viewbox: pg.ViewBox | None = None):
        self.colours = dict(LIGHT)
        self.vb = viewbox if viewbox is not None else pg.ViewBox()
        self.plot = pg.PlotWidget(viewBox=self.vb)
        self.plot.setMenuEnabled(False)
        self.vb.setAspectLocked(True, 1.0)
        self.plot.showGrid(x=True, y=True, alpha=0.15)
        self.plot.setLabel("bottom", "east (steps)")
        self.plot.setLabel("left", "north (steps)")
        for ax in ("bottom", "left"):           # metres stay metres zoomed in ("x0.001")
            self.plot.getAxis(ax).enableAutoSIPrefix(False)
        self.unit = "steps"
        # the left axis keeps one width: sized to its tick labels, it grew and shrank with
        # the range, and every change laid the plot out again and moved the locked aspect's
        # range, which repainted a long walk's route three more times after it arrived
        left = self.plot.getAxis("left")
        fm = QFontMetrics(left.style["tickFont"] or left.font())
        self.axis_px = fm.horizontalAdvance("-8888.8") + fm.height() + 12
        left.setWidth(self.axis_px)
        self.north = QLabel("N ▲", self.plot)
        self.north.move(self.axis_px + 12, 10)          # inside the plot, beside its axis
        self.north.setStyleSheet("font-weight: bold; background: transparent;")

        self.plan_item = pg.ImageItem(axisOrder="row-major")
        self.plan_item.setZValue(-100)
        self.plan_item.setVisible(False)
        self.path = RoutePath(pen=pg.mkPen(LIGHT["path"], width=1.5), skipFiniteCheck=True)
        self.dots = StepDots()
        self.gap = pg.PlotCurveItem(pen=pg.mkPen(LIGHT["gap"], width=2,
                                                 style=Qt.PenStyle.DashLine))
        self.ends = Drawn(pxMode=True)
        self.start_label = pg.TextItem("start", anchor=(-0.25, 1.1), color=LIGHT["text"])
        self.end_label = pg.TextItem("end", anchor=(-0.25, -0.1), color=LIGHT["text"])
        self.markers = Markers()
        self.arrow = Arrow()
        # a corrected route (processing.correction): the route as walked, faint beneath it,
        # and a ring round each pinned marker
        self.walked = pg.PlotCurveItem(pen=pg.mkPen(LIGHT["walked"], width=1.2,
                                                    style=Qt.PenStyle.DotLine))
        self.walked.setVisible(False)
        self.pins = Drawn(pxMode=True, symbol="o", size=2 * MARKER_RADIUS + 12,
                                       brush=pg.mkBrush(0, 0, 0, 0),
                                       pen=pg.mkPen(LIGHT["pin"], width=3))
        self._start = (0.0, 0.0)
        # z order: path, dots, gap, ends, (a view's own item at 4), markers, arrow; a view
        # adds its own items above them (`RouteView`: the replay and the time cursor)
        for z, item in ((-1, self.walked), (0, self.path), (1, self.dots), (2, self.gap),
                        (3, self.ends), (5, self.markers), (5.5, self.pins), (6, self.arrow)):
            item.setZValue(z)
            self.vb.addItem(item)
        self.vb.addItem(self.plan_item)
        for t in (self.start_label, self.end_label):
            t.setZValue(6)
            self.vb.addItem(t)
        self._brushes: dict[str, QBrush] = {}
        self._end = None            # the end point drawn (for a change of theme)

    # --- look -----------------------------------------------------------------------------
    def set_dark(self, dark: bool):
        self.dark = bool(dark)
        c = self.colours = dict(DARK if dark else LIGHT)
        self.plot.setBackground(c["background"])
        self.path.setPen(pg.mkPen(c["path"], width=1.5))
        self.dots.set_colour(c["dots"])
        self.gap.setPen(pg.mkPen(c["gap"], width=2, style=Qt.PenStyle.DashLine))
        self.walked.setPen(pg.mkPen(c["walked"], width=1.2, style=Qt.PenStyle.DotLine))
        self.pins.setPen(pg.mkPen(c["pin"], width=3))
        self.markers.outline.setColor(QColor(c["outline"]))
        self.markers.text_colour = QColor(c["text"])
        self.markers.halo_colour = QColor(c["background"])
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
        if self._end is not None:
            self.set_ends(*self._end)
        self.markers.update()
        if getattr(self, "_plan", None) is not None:
            self.set_plan(self._plan)           # the plan's underlay in the theme too

    def brush(self, colour: str) -> QBrush:
        b = self._brushes.get(colour)
        if b is None:
            b = self._brushes[colour] = QBrush(QColor(colour))
        return b

    def set_unit(self, unit: str) -> bool:
        """The axes' unit: "steps" or "m"; whether it changed."""
        if unit == self.unit:
            return False
        self.unit = unit             # a new label lays the axes out again
        self.plot.setLabel("bottom", f"east ({unit})")
        self.plot.setLabel("left", f"north ({unit})")
        return True

    # --- what it draws --------------------------------------------------------------------
    def set_route(self, xs, ys, mx, my, cats, visible, brushes, selected=-1, unit="steps"):
        """The path's vertices (xs, ys: the start, then each step), the viewpoints (mx, my)
        with the categories of each (`cats`), which are `visible`, the brush of each
        category (`brushes`), the selected one (-1: none). Returns whether the unit changed
        (the range shown then means nothing: refit)."""
        # a long walk's path is drawn without antialiasing: tens of thousands of smoothed
        # segments cost a paint more than the 50 ms the window may stall
        self.path.setData(xs, ys, antialias=len(xs) < RoutePath.LONG)
        self.dots.set_points(xs[1:], ys[1:])
        self._start = (float(xs[0]), float(ys[0]))
        end = (mx[-1], my[-1]) if len(mx) else (float(xs[-1]), float(ys[-1]))
        self.gap.setData([end[0], self._start[0]], [end[1], self._start[1]])
        self.set_ends(float(xs[-1]), float(ys[-1]))
        self.markers.set_markers(mx, my, cats, visible, brushes)
        self.markers.set_selected(selected)
        return self.set_unit(unit)

    def set_correction(self, walked=None, pinned=()):
        """The route as walked (its vertices, faint beneath the corrected one; None: not
        drawn) and the pinned viewpoints' positions [(x, y)], ringed."""
        if walked is None:
            self.walked.setVisible(False)
        else:
            self.walked.setData(*walked)
            self.walked.setVisible(True)
        self.pins.setData([p[0] for p in pinned], [p[1] for p in pinned])

    def set_ends(self, x: float, y: float):
        """The start and the end of the path at (x, y)."""
        c = self.colours
        self._end = (x, y)
        self.ends.setData([{"pos": self._start, "symbol": "s", "size": 13,
                            "brush": pg.mkBrush(c["start"]), "pen": pg.mkPen(c["outline"],
                                                                             width=2)},
                           {"pos": (x, y), "symbol": "t1", "size": 13,
                            "brush": pg.mkBrush(c["outline"]), "pen": pg.mkPen(c["outline"])}])
        self.start_label.setPos(*self._start)
        self.end_label.setPos(x, y)
        self.markers.words = [(*self._start, "start", (-0.25, 1.1)),
                              (x, y, "end", (-0.25, -0.1))]

    def set_plan(self, plan):
        """The floor plan beneath (a `FloorPlan`, or None for none). In the dark theme
        its picture is shown with its lightness inverted (a drawing's white paper dark,
        its lines light), so the route's light lines stand out on it as on the dark
        background; the plan's file is never touched."""
        self._plan = plan
        if plan is None:
            self.plan_item.setVisible(False)
            return
        img = plan.image
        if getattr(self, "dark", False):
            key = id(plan.image)
            if getattr(self, "_inverted", (None,))[0] != key:
                inv = plan.image.copy()
                if inv.ndim == 3:
                    inv[..., :3] = 255 - inv[..., :3]       # (the alpha stays)
                else:
                    inv = 255 - inv
                self._inverted = (key, inv)
            img = self._inverted[1]
        if self.plan_item.image is not img:
            self.plan_item.setImage(img, autoLevels=False, levels=(0, 255))
        a, b = plan.coefficients()
        ar, ai, br, bi = a.real, a.imag, b.real, b.imag
        self.plan_item.setTransform(QTransform(ar, ai, ai, -ar, br, bi))
        self.plan_item.setOpacity(plan.opacity)
        self.plan_item.setVisible(True)

    def fit(self):
        """The whole route in view (the plan may reach beyond it)."""
        self.vb.autoRange(items=[self.path, self.markers, self.ends], padding=0.08)

    def image(self, width: int) -> QImage:
        """The figure as it would show it, `width` px wide (the plot's shape; None when it
        has drawn nothing)."""
        import pyqtgraph.exporters as pe
        ex = pe.ImageExporter(self.plot.plotItem)
        ex.parameters()["width"] = int(width)
        return ex.export(toBytes=True)
