"""The route view (thesis §6.4.1, §6.4.2.1, §6.4.2.4): the route figure on screen, kept in
step with the document, with what only a screen has: the replay's walker and trail, the
signal plots' time cursor, tooltips and selection by mouse, and the floor plan's alignment
by click and drag. What it draws is `route_figure.RouteFigure`.
"""
from __future__ import annotations

import math

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QPointF, Qt, Signal
from PySide6.QtGui import QBrush, QColor
from PySide6.QtWidgets import QToolTip, QVBoxLayout, QWidget

from .route_figure import CURSOR, MARKER_RADIUS, WALKER, Arrow, Drawn, RouteFigure


class RouteViewBox(pg.ViewBox):
    """A ViewBox that lets the route view handle clicks and drags first."""

    def __init__(self, *a, **k):
        super().__init__(*a, **k)
        self.click_handler = None
        self.drag_handler = None
        self.click_modifiers = Qt.KeyboardModifier.NoModifier

    def mouseClickEvent(self, ev):
        self.click_modifiers = ev.modifiers()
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

    _STEP_KEYS = {Qt.Key.Key_Right: 1, Qt.Key.Key_Down: 1, Qt.Key.Key_Left: -1,
                  Qt.Key.Key_Up: -1}

    def eventFilter(self, obj, ev):
        from PySide6.QtCore import QEvent
        if obj is self.plot and ev.type() == QEvent.Type.KeyPress and \
                ev.modifiers() in (Qt.KeyboardModifier.NoModifier,
                                   Qt.KeyboardModifier.KeypadModifier):
            k = ev.key()
            if k in self._STEP_KEYS:
                self.doc.step_viewpoint(self._STEP_KEYS[k])
                return True
            if k in (Qt.Key.Key_Home, Qt.Key.Key_End):
                self._to_end(first=k == Qt.Key.Key_Home)
                return True
        return super().eventFilter(obj, ev)

    def _to_end(self, first: bool) -> None:
        """The first (or last) viewpoint shown selected."""
        vis = [i for i in range(len(self.doc.marker_cats)) if self.doc.marker_visible(i)]
        if vis:
            self.doc.select_viewpoint(vis[0] if first else vis[-1])

    status = Signal(str)          # a hint for the status bar (alignment steps)
    partner = Signal(int, int)    # Ctrl+click on a second marker: (selected, clicked)

    def __init__(self, doc, parent=None):
        super().__init__(parent)
        self.doc = doc
        self.vb = RouteViewBox()
        self.figure = f = RouteFigure(self.vb)
        self.plot = f.plot
        self.plot.setObjectName("routePlot")
        lay = QVBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.addWidget(self.plot)
        self.north = f.north
        self.north.setObjectName("northIndicator")
        # the keyboard on the route itself: arrows step through the viewpoints shown
        self.plot.setAccessibleName("Route")
        self.plot.setAccessibleDescription(
            "The walk's route, north up, with a marker per viewpoint; arrow keys step "
            "through the viewpoints, Home and End go to the first and the last")
        self.plot.setFocusPolicy(Qt.FocusPolicy.StrongFocus)
        # (keys the route takes while it has the focus, not shortcuts: Home on the replay's
        # slider stays the slider's)
        self.plot.installEventFilter(self)
        # the figure's items, by the names the window and the tests know them
        self.plan_item, self.path, self.dots, self.gap, self.ends = (
            f.plan_item, f.path, f.dots, f.gap, f.ends)
        self.start_label, self.end_label, self.markers, self.arrow = (
            f.start_label, f.end_label, f.markers, f.arrow)
        # the replay: the route walked so far over the path, the walker facing its heading
        self.trail = pg.PlotCurveItem(pen=pg.mkPen(WALKER, width=3), skipFiniteCheck=True)
        self.trail.setVisible(False)
        self.walker = Arrow(length_px=34, start_px=0)
        self.walker.pen.setColor(QColor(WALKER))
        self.walker_dot = Drawn(pxMode=True, size=12, symbol="o",
                                             brush=pg.mkBrush(WALKER),
                                             pen=pg.mkPen("#ffffff", width=2))
        # the time cursor of the signal plots: where the walker was at the hovered time
        self.cursor_dot = Drawn(pxMode=True, size=14, symbol="o",
                                             brush=pg.mkBrush(0, 0, 0, 0),
                                             pen=pg.mkPen(CURSOR, width=3))
        for z, item in ((4, self.trail), (7, self.walker), (8, self.walker_dot),
                        (9, self.cursor_dot)):
            item.setZValue(z)
            self.vb.addItem(item)
        self._mx = np.zeros(0)       # the viewpoints drawn (for the mouse)
        self._my = np.zeros(0)
        self._load_pending = False
        self._live_drawn = None     # what a stream last drew (see _route)
        self._align = None          # None | "start" | "drag"
        self._drag_pixel = None
        self._pin_drag = -1         # the marker being dragged to pin it (-1: none)
        self._point_drag = -1       # the route's point dragged with Shift to pin it
        self.show_walked = True     # a corrected route shows the route as walked beneath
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
        doc.constraintsChanged.connect(self._correction)
        doc.routeChanged.connect(lambda: self._cursor(doc.cursor_t))

    # --- look -----------------------------------------------------------------------------
    @property
    def colours(self) -> dict:
        return self.figure.colours

    def set_dark(self, dark: bool):
        self.figure.set_dark(dark)

    def brush(self, colour: str) -> QBrush:
        return self.figure.brush(colour)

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
        vps = doc.processed.route.viewpoints
        # the whole route was in view: a change that takes it (or a marker) out refits,
        # where a view zoomed in on a part stays as the user left it
        # (not while a marker is dragged: the view must stay put under the mouse)
        whole = doc.live is None and getattr(doc, "_drag_from", None) is None and \
            self._in_view(self._bounds())
        self._mx = np.array([vp.x for vp in vps], float)
        self._my = np.array([vp.y for vp in vps], float)
        unit = doc.processed.units
        if self.figure.set_route(xs, ys, self._mx, self._my, doc.marker_cats,
                                 doc.markers_visible(), self._category_brushes(),
                                 doc.selected, unit):
            self.fit()          # steps and metres: the range shown before means nothing
        elif whole and not self._in_view(self._bounds()):
            self.fit()
        self._correction()
        self._arrow()

    def _bounds(self):
        """(x0, x1, y0, y1) of the route drawn and its markers (None: nothing drawn)."""
        x, y = self.path.getData() if self.path.getData()[0] is not None else ([], [])
        mx, my = getattr(self, "_mx", ()), getattr(self, "_my", ())
        ax = np.concatenate((np.asarray(x, float), np.asarray(mx, float)))
        ay = np.concatenate((np.asarray(y, float), np.asarray(my, float)))
        if not len(ax):
            return None
        return float(ax.min()), float(ax.max()), float(ay.min()), float(ay.max())

    def _in_view(self, b) -> bool:
        if b is None:
            return False
        (vx0, vx1), (vy0, vy1) = self.vb.viewRange()
        x0, x1, y0, y1 = b
        return vx0 <= x0 and x1 <= vx1 and vy0 <= y0 and y1 <= vy1

    def _correction(self):
        """A corrected route: the route as walked beneath it (when asked for) and the
        pinned markers ringed."""
        doc = self.doc
        p = doc.processed
        walked = doc.route_xy(walked=True) if (p is not None and p.uncorrected is not None
                                               and self.show_walked) else None
        self.figure.set_correction(walked, doc.pinned_positions())

    def set_show_walked(self, on: bool):
        self.show_walked = bool(on)
        if self.doc.processed is not None:
            self._correction()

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
        self.figure.set_ends(float(xs[-1]), float(ys[-1]))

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
        self.figure.set_plan(self.doc.plan)

    # --- view actions ---------------------------------------------------------------------
    def fit(self):
        if self.doc.processed is not None:
            self.figure.fit()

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
        pinned = " (pinned)" if doc.constraints.pinned(i) is not None and \
            doc.processed.correction is not None else ""
        return (f"<b>Viewpoint {i + 1}</b>{pinned} at ({vp.x:.1f}, {vp.y:.1f}), {vp.t_s:.1f} s"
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
            sel = self.doc.selected
            if self.vb.click_modifiers & Qt.KeyboardModifier.ControlModifier and 0 <= sel != i:
                self.partner.emit(sel, i)       # a second viewpoint: the same place?
                self.status.emit(f"Viewpoints {sel + 1} and {i + 1}: Same place as (Route "
                                 f"constraints) says they are one spot")
                return True
            self.doc.select_viewpoint(i)
            heap = next((g for g in self.markers.last_clusters if i in g), None)
            if heap is not None and self.zoom_to_heap(heap):
                self.status.emit(f"{len(heap)} viewpoints lie on that spot: zoomed in so that "
                                 f"each can be clicked")
            return True
        return False

    def zoom_to_heap(self, heap) -> bool:
        """Zoom in on a heap of markers (viewpoint indices) until its markers stand apart
        (digiKam's map does so with a cluster clicked); False when they cannot, being on one
        spot to the centimetre (the click then selects the top one)."""
        x, y = self._mx[list(heap)], self._my[list(heap)]
        px = self.vb.viewPixelSize()
        d = np.hypot((x[:, None] - x[None, :]) / px[0], (y[:, None] - y[None, :]) / px[1])
        # pairs within a centimetre stay one spot however close one looks
        d[np.hypot(x[:, None] - x[None, :], y[:, None] - y[None, :]) < 0.01] = np.inf
        apart = float(d.min())                      # the nearest two apart, in pixels
        if not np.isfinite(apart):
            return False
        k = (2.5 * MARKER_RADIUS) / max(apart, 1e-9)   # how much closer to look
        if k <= 1.0:
            return False
        (x0, x1), (y0, y1) = self.vb.viewRange()
        cx, cy = float(np.mean(x)), float(np.mean(y))
        hw, hh = (x1 - x0) / (2 * k), (y1 - y0) / (2 * k)
        self.vb.setRange(xRange=(cx - hw, cx + hw), yRange=(cy - hh, cy + hh), padding=0)
        return True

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
        if self._align is None:
            return self._drag_marker(ev, pt)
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
            self.doc.set_plan_alignment(plan.p0, plan.q0, self._drag_pixel, (pt.x(), pt.y()),
                                        dragging=True)
        if ev.isFinish():
            self.doc.end_plan_drag()            # the whole drag: one step of Undo
            self._align = None
            self._drag_pixel = None
            self.plot.viewport().unsetCursor()
            p = self.doc.plan
            self.status.emit(f"Plan aligned: {p.scale():.4g} route units per plan pixel, "
                             f"turned {p.rotation_deg():.1f}°")
        return True

    def node_at(self, view_pt, radius_px: float = 8.0) -> int:
        """The route's point (0: the start, k: after step k) under a view point, or -1."""
        if self.doc.processed is None or self._load_pending:
            return -1
        xs, ys = self.doc.route_xy()
        px = self.vb.viewPixelSize()
        d = np.hypot((xs - view_pt.x()) / px[0], (ys - view_pt.y()) / px[1])
        k = int(np.argmin(d)) if len(d) else -1
        return k if k >= 0 and d[k] <= radius_px else -1

    def _drag_marker(self, ev, pt) -> bool:
        """A drag that starts on a marker pins it where it is let go (the route follows
        while it moves); with Shift, a drag that starts on the route pins that point of it;
        a drag anywhere else pans as before."""
        from sims_core.errors import SimsError
        if ev.isStart():
            at = self.vb.mapSceneToView(ev.buttonDownScenePos())
            self._pin_drag, self._point_drag = -1, -1
            if ev.modifiers() & Qt.KeyboardModifier.ShiftModifier:
                self._point_drag = self.node_at(at)
            else:
                self._pin_drag = self.marker_at(at)
            if self._pin_drag >= 0:
                self.status.emit(f"Pinning viewpoint {self._pin_drag + 1}: let go where it "
                                 f"really is (Ctrl+Z undoes)")
            elif self._point_drag >= 0:
                self.status.emit("Pinning this point of the route: let go where it really "
                                 "is (Ctrl+Z undoes)")
        i, k = self._pin_drag, self._point_drag
        if i < 0 and k < 0:
            return False
        try:
            if i >= 0:
                self.doc.drag_pin(i, pt.x(), pt.y(), finished=ev.isFinish())
            else:
                self.doc.drag_point(k, pt.x(), pt.y(), finished=ev.isFinish())
        except SimsError as e:
            self._pin_drag = self._point_drag = -1
            self.status.emit(str(e))
            return True
        if ev.isFinish():
            self._pin_drag = self._point_drag = -1
            what = f"Viewpoint {i + 1}" if i >= 0 else \
                ("The start" if k == 0 else f"The route after step {k}")
            self.status.emit(f"{what} pinned at ({pt.x():.2f}, {pt.y():.2f}); the route is "
                             f"solved again to meet it")
        return True

    def cancel_alignment(self):
        self._align = None
        self.plot.viewport().unsetCursor()

    @property
    def aligning(self):
        return self._align
