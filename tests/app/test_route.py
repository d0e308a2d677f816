"""The route view and the categories panel, driven with the mouse and the keyboard."""
import json
import math
import os
import subprocess

import numpy as np
import pytest
from PySide6.QtCore import QPoint, QPointF, Qt
from PySide6.QtGui import QColor
from PySide6.QtWidgets import QColorDialog

from tests.app.conftest import PHOTOS
from tests.conftest import ROOT, SAMPLE, SIMS


def _expected_cats():
    """Each viewpoint's categories, from `sims process --json` (the core, not the window)."""
    out = subprocess.run([SIMS, "process", SAMPLE, "--photos", PHOTOS], capture_output=True,
                         text=True, check=True)
    d = json.loads(out.stdout)
    return d, [sorted({p["category"] for p in vp["photos"]}) for vp in d["viewpoints"]]


def _marker_pos(w, i):
    m = w.markers()[i]
    return w.window.route.data_to_widget(m["x"], m["y"]).toPoint()


def _pixel(w, pos):
    plot = w.window.route.plot
    img = plot.viewport().grab().toImage()
    dpr = img.devicePixelRatio()
    return QColor(img.pixel(int(pos.x() * dpr), int(pos.y() * dpr)))


def _close(c: QColor, hexcolour: str, tol=12):
    e = QColor(hexcolour)
    return max(abs(c.red() - e.red()), abs(c.green() - e.green()), abs(c.blue() - e.blue())) <= tol


def test_opens_the_sample_with_a_marker_per_viewpoint(win):
    d, cats = _expected_cats()
    assert win.window.windowTitle() == "SIMS — sample_walk"
    markers = win.markers()
    assert len(markers) == len(d["viewpoints"]) == 20
    assert [m["categories"] for m in markers] == cats
    for m, vp in zip(markers, d["viewpoints"]):
        assert m["x"] == pytest.approx(vp["x"], abs=1e-3)
        assert m["y"] == pytest.approx(vp["y"], abs=1e-3)
    assert "20 viewpoints" in win.window.summary.text()
    assert "30 photos matched" in win.window.summary.text()
    # the path: start plus one vertex per step; dots one per step
    xs, ys = win.window.route.path.getData()
    assert len(xs) == d["step_count"] + 1 and (xs[0], ys[0]) == (0, 0)
    assert len(win.window.route.dots._x) == d["step_count"]
    # the loop-closure gap runs from the final viewpoint to the start
    gx, gy = win.window.route.gap.getData()
    assert (gx[0], gy[0]) == pytest.approx((d["viewpoints"][-1]["x"], d["viewpoints"][-1]["y"]),
                                           abs=1e-3)
    assert (gx[1], gy[1]) == (0, 0)
    # equal aspect: one data unit is as many pixels across as up
    px = win.window.route.vb.viewPixelSize()
    assert px[0] == pytest.approx(px[1], rel=1e-6)


def test_unticking_a_category_hides_its_markers(win, qtbot):
    _, cats = _expected_cats()
    check = win.window.categories.rows[2].check
    assert check.isChecked()
    qtbot.mouseClick(check, Qt.MouseButton.LeftButton)
    assert not check.isChecked()
    expect = [any(c != 2 for c in cs) for cs in cats]       # shown if another is ticked
    assert [m["visible"] for m in win.markers()] == expect
    assert sum(expect) == 11 and len(expect) == 20
    assert list(win.window.route.markers.visible) == expect
    # a hidden marker is not drawn: its centre shows the background, a shown one its colour
    hidden = expect.index(False)
    shown = expect.index(True)
    assert not _close(_pixel(win, _marker_pos(win, hidden)), win.doc.colour_of(2))
    assert _close(_pixel(win, _marker_pos(win, shown)), win.doc.colour_of(cats[shown][0]))
    # and cannot be clicked
    qtbot.mouseClick(win.window.route.plot.viewport(), Qt.MouseButton.LeftButton,
                     pos=_marker_pos(win, hidden))
    win.wait()
    assert win.doc.selected != hidden
    qtbot.mouseClick(check, Qt.MouseButton.LeftButton)
    assert all(m["visible"] for m in win.markers())


def test_picking_a_colour_repaints_the_markers(win, qtbot, monkeypatch):
    asked = []

    def fake(initial, parent=None, title=""):
        asked.append(initial.name())
        return QColor("#123456")
    monkeypatch.setattr(QColorDialog, "getColor", staticmethod(fake))
    before = win.doc.colour_of(1)
    qtbot.mouseClick(win.window.categories.rows[1].colour, Qt.MouseButton.LeftButton)
    assert asked == [before]
    one = [m for m in win.markers() if m["categories"] == [1]][0]
    assert one["colours"] == ["#123456"]
    i = one["viewpoint"]
    assert win.window.route.markers.brush_of(i, 0).color().name() == "#123456"
    assert _close(_pixel(win, _marker_pos(win, i)), "#123456")
    # remembered for the next walk (QSettings)
    from app import prefs
    assert prefs.category_colour(1, "#000000") == "#123456"


def test_a_two_category_marker_is_split_into_sectors(thesis_win):
    # (on the thesis's drifting route the laps' markers at a spot lie apart; on SIMS's
    # own they lie on one another, as the photos were taken from one spot)
    win = thesis_win
    m = [m for m in win.markers() if len(m["categories"]) == 2][0]
    assert m["categories"] == [2, 3]
    # the laps' markers at one spot overlap: show only this marker's categories, so that no
    # other marker covers it
    for cat in {c for o in win.markers() for c in o["categories"]} - set(m["categories"]):
        win.set_category_visible(cat, False)
    win.wait()
    c = _marker_pos(win, m["viewpoint"])
    others = [_marker_pos(win, o["viewpoint"]) for o in win.markers()
              if o["visible"] and o["viewpoint"] != m["viewpoint"]]
    assert all((o - c).manhattanLength() > 30 for o in others), "the marker is covered"
    # sectors run clockwise from north: the first category on the right half, the second
    # on the left
    right = _pixel(win, c + QPoint(5, 0))
    left = _pixel(win, c - QPoint(5, 0))
    assert _close(right, m["colours"][0]) and _close(left, m["colours"][1])


def test_clicking_a_marker_shows_its_composite(win, qtbot):
    d, _ = _expected_cats()
    i = 4
    qtbot.mouseClick(win.window.route.plot.viewport(), Qt.MouseButton.LeftButton,
                     pos=_marker_pos(win, i))
    win.wait()
    assert win.doc.selected == i
    pl = win.composite_placements()
    files = sorted(p["file"] for p in d["viewpoints"][i]["photos"] if p["file"])
    assert sorted(im["file"] for im in pl["images"]) == files
    view = win.window.composite.view
    pm = view.pixmap.pixmap()
    assert (pm.width(), pm.height()) == (pl["canvas"]["width"], pl["canvas"]["height"])
    assert win.window.composite.strip.count() == len(d["viewpoints"][i]["photos"])
    assert f"Viewpoint {i + 1}" in win.window.composite.title.text()
    # the arrow starts at the marker and points to the composite's horizontal middle
    arrow = win.window.route.arrow
    assert arrow.origin == pytest.approx((d["viewpoints"][i]["x"], d["viewpoints"][i]["y"]),
                                         abs=1e-3)
    mid = ((pl["canvas"]["yaw_min"] + pl["canvas"]["yaw_max"]) / 2) % 360
    assert win.arrow_bearing() == pytest.approx(mid, abs=1e-6)


def test_hovering_and_clicking_empty_space(win, qtbot):
    route = win.window.route
    i = 2
    text = route.tooltip(i)
    for _, ph in win.doc.viewpoint_photos(i):
        assert ph.name in text
    # a click away from every marker selects nothing
    far = route.data_to_widget(-50, -50).toPoint()
    qtbot.mouseClick(route.plot.viewport(), Qt.MouseButton.LeftButton, pos=far)
    win.wait()
    assert win.doc.selected == -1 and win.arrow_bearing() is None


def test_the_method_chooser_recomputes_the_route(thesis_win, qtbot):
    win = thesis_win
    before = win.window.route.path.getData()[0].copy()
    combo = win.window.method
    combo.setFocus()
    combo.setCurrentIndex(combo.findText("compass"))
    win.wait()
    assert win.settings()["method"] == "compass"
    after = win.window.route.path.getData()[0]
    assert not np.allclose(before, after)
    assert "compass" in win.window.summary.text()
    # undo (Ctrl+Z) puts the kalman route back, redo takes it again
    qtbot.keyClick(win.window.route.plot, Qt.Key.Key_Z, Qt.KeyboardModifier.ControlModifier)
    win.wait()
    assert win.settings()["method"] == "kalman" and combo.currentText() == "kalman"
    assert np.allclose(win.window.route.path.getData()[0], before)
    qtbot.keyClick(win.window.route.plot, Qt.Key.Key_Z,
                   Qt.KeyboardModifier.ControlModifier | Qt.KeyboardModifier.ShiftModifier)
    win.wait()
    assert win.settings()["method"] == "compass"


def test_settings_undo_and_redo_drive_one_settings_object(thesis_win):
    win = thesis_win
    from sims_core.errors import SimsError
    win.set_setting("leg_threshold", 150)
    win.set_setting("method", "gyro")
    assert win.settings()["leg_threshold"] == 150 and win.settings()["method"] == "gyro"
    assert win.doc.processed.settings is win.doc.settings
    win.undo()
    assert win.settings()["method"] == "kalman" and win.settings()["leg_threshold"] == 150
    win.undo()
    assert win.settings()["leg_threshold"] == 110
    win.redo()
    assert win.settings()["leg_threshold"] == 150
    with pytest.raises(SimsError, match="leg_threshold"):
        win.set_setting("leg_threshold", -3)
    with pytest.raises(SimsError, match="unknown setting"):
        win.set_setting("leg_treshold", 3)
    assert win.settings()["leg_threshold"] == 150


def test_next_and_previous_viewpoint_keys(win, qtbot):
    qtbot.keyClick(win.window.route.plot, Qt.Key.Key_N)
    win.wait()
    assert win.doc.selected == 0
    qtbot.keyClick(win.window.route.plot, Qt.Key.Key_N)
    win.wait()
    assert win.doc.selected == 1
    qtbot.keyClick(win.window.route.plot, Qt.Key.Key_P)
    qtbot.keyClick(win.window.route.plot, Qt.Key.Key_P)
    win.wait()
    assert win.doc.selected == 19          # wraps
    win.set_category_visible(1, False)     # odd viewpoints hold only category 1
    qtbot.keyClick(win.window.route.plot, Qt.Key.Key_N)
    win.wait()
    assert win.doc.selected == 0


def test_fit_shows_the_whole_route(win, qtbot):
    route = win.window.route
    route.zoom(8)
    qtbot.keyClick(route.plot, Qt.Key.Key_F)
    (x0, x1), (y0, y1) = route.vb.viewRange()
    xs, ys = route.path.getData()
    assert x0 <= xs.min() and xs.max() <= x1 and y0 <= ys.min() and ys.max() <= y1


def test_angles_are_compass_bearings(win):
    """The arrow's drawn direction: bearing b is (sin b, cos b) in route coordinates, i.e.
    up on screen for north and right for east."""
    win.select_viewpoint(0)
    a = win.window.route.arrow
    tr = win.window.route.vb.childGroup.sceneTransform()
    for b, (sx, sy) in ((0, (0, -1)), (90, (1, 0)), (180, (0, 1)), (270, (-1, 0))):
        a.set_arrow(a.origin, b)
        x0, y0, x1, y1 = a.device_segment(tr)
        n = math.hypot(x1 - x0, y1 - y0)
        assert ((x1 - x0) / n, (y1 - y0) / n) == pytest.approx((sx, sy), abs=1e-9)


def test_the_clock_offset_reads_as_years_and_days():
    from app.document.problems import offset_words
    assert offset_words(51583556546.089) == "+1634 y 225 d 15:49:38.1"
    assert offset_words(-123.5) == "−2 min 03.5 s"
    assert offset_words(90000) == "+1 d 01:00:00.0"
    assert offset_words(3.25) == "+3.2 s"


def test_a_layout_saved_with_other_docks_is_not_restored(qtbot):
    """A layout from a window with another set of docks would leave the new ones stacked
    (seen on a real screen): it is ignored; a layout of the same docks comes back."""
    from app import prefs
    from app.window import MainWindow
    w = MainWindow(quiet=True)
    qtbot.addWidget(w)
    w.docks["problems"].hide()
    del w.docks["coverage"]               # saved by a window that had no coverage dock
    w.save_layout()
    w2 = MainWindow(quiet=True)
    qtbot.addWidget(w2)
    assert not w2.docks["problems"].isHidden()        # not applied: the defaults hold
    w2.docks["problems"].hide()
    w2.save_layout()                                   # the same docks: it comes back
    w3 = MainWindow(quiet=True)
    qtbot.addWidget(w3)
    assert w3.docks["problems"].isHidden()


@pytest.mark.parametrize("top", [1, 2])
def test_crowded_markers_on_one_pixel_show_the_last_drawn_on_top(win, top):
    """Thousands of markers on the same pixels are drawn once per kind, the last of each:
    what is on top is what drawing them all in order would leave there."""
    from PySide6.QtGui import QBrush
    from app.views.route_figure import LONG_DOTS
    route = win.window.route
    n = LONG_DOTS + 50
    m = win.markers()[0]
    x, y = np.full(n, m["x"]), np.full(n, m["y"])
    other = 3 - top
    cats = [(other,)] * n
    cats[0] = (top,)                      # first of its kind: under all the others
    cats[-1] = (top,)                     # and the last one drawn: on top of them
    brushes = {1: QBrush(QColor("#ff0000")), 2: QBrush(QColor("#0000ff"))}
    route.markers.set_selected(-1)
    route.markers.set_markers(x, y, cats, np.ones(n, bool), brushes)
    c = _pixel(win, _marker_pos(win, 0))
    red, blue = (c.red(), c.blue()) if top == 1 else (c.blue(), c.red())
    assert red > 200 and blue < 40, c.name()


def test_all_markers_visibility_equals_each_markers(win):
    doc = win.doc
    each = lambda: [doc.marker_visible(i) for i in range(len(doc.marker_cats))]  # noqa: E731
    assert doc.markers_visible().tolist() == each()
    win.set_category_visible(sorted(doc.categories)[0], False)
    assert doc.markers_visible().tolist() == each() and not all(each())
    t = doc.processed.route.viewpoints[len(doc.marker_cats) // 2].t_s
    doc.set_replay(t)
    assert doc.markers_visible().tolist() == each()
    doc.set_replay(None)


def test_an_opened_walk_is_out_of_the_collectors_full_passes(win):
    """A full pass over a 10-hour walk's objects paused every thread for 150 ms: a walk
    that has arrived is frozen with what the window froze at start-up."""
    import gc
    processed = win.doc.processed
    assert gc.is_tracked(processed)
    assert not any(o is processed for o in gc.get_objects())


_HIGH_DPI = r"""
import json, os, sys
from app.automation import open_window
from app.views.route import MARKER_RADIUS
from PySide6.QtGui import QColor
w = open_window(sys.argv[1], photos=sys.argv[2], show=True)
w.wait()
# the offscreen screen is 400 x 300 at this scale, and the window fits it; markers are
# looked at in a route of a usual size
w.window.resize(1400, 900)
w.window.route.fit()
w.wait()
img = w.window.route.plot.viewport().grab().toImage()
dpr = img.devicePixelRatio()
sprites = w.window.route.markers._per_marker
out = {"dpr": dpr, "sprite_dpr": [p.devicePixelRatio() for p in sprites[1][:3]], "markers": []}
heaped = {i for g in w.window.route.markers.last_clusters for i in g}
for m in w.markers():
    if len(m["colours"]) != 1 or m["viewpoint"] in heaped:   # a heap: a count over it
        continue
    p = w.window.route.data_to_widget(m["x"], m["y"])
    at = lambda dx: QColor(img.pixel(int(round((p.x() + dx) * dpr)),
                                     int(round(p.y() * dpr)))).name()
    out["markers"].append({"colour": m["colours"][0], "centre": at(0),
                           "inner": [at(-(MARKER_RADIUS - 3)), at(MARKER_RADIUS - 3)]})
print(json.dumps(out))
w.close()
"""


def test_markers_are_drawn_at_their_size_and_place_on_a_high_dpi_screen():
    """At a device pixel ratio of 2 the sprites are made at 2× (sharp, not a 1× image
    scaled up) and land where the markers are: each single-category marker's colour fills
    it to near its rim."""
    import sys
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen", QT_SCALE_FACTOR="2")
    out = subprocess.run([sys.executable, "-c", _HIGH_DPI, SAMPLE, PHOTOS], env=env,
                         capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    d = json.loads(out.stdout.strip().splitlines()[-1])
    assert d["dpr"] == 2.0 and d["sprite_dpr"] == [2.0] * 3    # drawn sharp, not scaled up
    good = [m for m in d["markers"] if _close(QColor(m["centre"]), m["colour"])
            and all(_close(QColor(c), m["colour"]) for c in m["inner"])]
    # a marker may sit under another one or the path's dots: most show plainly
    assert len(good) >= 0.7 * len(d["markers"]) > 0


def test_a_click_while_a_new_walk_waits_for_its_first_drawing_selects_nothing(win,
                                                                             tmp_path):
    """The route of a walk just opened draws a turn later; until then the markers on
    screen are the last walk's, and a click on one must not select a viewpoint of the
    new walk (or one it does not have)."""
    from sims_core.formats.walklog import decode_file, encode_records
    rec = decode_file(os.path.join(SAMPLE, "walk.dat")).records
    short = tmp_path / "short.dat"
    short.write_bytes(encode_records(rec[: len(rec) // 3]))
    route = win.window.route
    old = win.markers()[-1]
    pt = QPointF(old["x"], old["y"])
    assert route.marker_at(pt) == len(win.markers()) - 1
    seen = []
    win.doc.loaded.connect(lambda: seen.append((route._load_pending, route.marker_at(pt),
                                                route._clicked(pt))))
    win.open(str(short))
    assert seen and seen[0][0] and seen[0][1] == -1 and win.doc.selected == -1
    assert len(win.markers()) < old["viewpoint"] + 1          # the new walk is shorter


def test_the_kernels_load_with_the_collector_paused_and_numba_is_frozen_after(qtbot):
    """numba's modules are imported after the window froze its own objects; full passes
    over them while a walk streamed in cost up to 35 ms each."""
    import gc
    from PySide6.QtCore import QThreadPool
    from app.document.jobs import warm_job
    QThreadPool.globalInstance().waitForDone(30000)   # no earlier job holds the collector
    seen = []

    def warm_up():                      # what the job runs, watched
        import numba
        seen.append(gc.isenabled())
        return numba.njit
    assert gc.isenabled()
    njit = warm_job(None, warm_up)
    assert seen == [False] and gc.isenabled()
    assert gc.is_tracked(njit) and not any(o is njit for o in gc.get_objects())


def test_the_mouse_over_a_marker_shows_its_tooltip_and_leaving_hides_it(win, qtbot,
                                                                         monkeypatch):
    """A real mouse move over a marker (through the scene's own hover handling), not a
    call of the tooltip function. The tooltip calls are recorded: whether the offscreen
    platform then shows a tooltip window depends on which window it thinks is active."""
    import app.views.route as route_module
    shown = []

    class Tip:
        @staticmethod
        def showText(pos, text, widget=None):
            shown.append(text)

        @staticmethod
        def hideText():
            shown.append(None)
    monkeypatch.setattr(route_module, "QToolTip", Tip)
    route = win.window.route
    i = 2
    pos = _marker_pos(win, i)
    vp = route.plot.viewport()
    # mouse moves sent to the viewport itself: through the platform, offscreen, they go
    # to whichever top-level window an earlier test left at that place

    def move(to):
        from PySide6.QtCore import QEvent, QPointF
        from PySide6.QtGui import QMouseEvent
        from PySide6.QtWidgets import QApplication
        ev = QMouseEvent(QEvent.Type.MouseMove, QPointF(to), QPointF(vp.mapToGlobal(to)),
                         Qt.MouseButton.NoButton, Qt.MouseButton.NoButton,
                         Qt.KeyboardModifier.NoModifier)
        QApplication.sendEvent(vp, ev)
        qtbot.wait(10)
    move(pos + QPoint(2, 2))
    move(pos)
    assert shown and shown[-1] is not None
    text = shown[-1]
    assert text == route.tooltip(i)
    for _, ph in win.doc.viewpoint_photos(i):
        assert ph.name in text
    assert vp.testAttribute(Qt.WidgetAttribute.WA_SetCursor)     # the pointing hand
    assert vp.cursor().shape() == Qt.CursorShape.PointingHandCursor
    empty = QPoint(vp.width() - 6, vp.height() - 6)       # inside the plot, no marker there
    assert route.marker_at(route.vb.mapSceneToView(route.plot.mapToScene(empty))) == -1
    move(empty)
    assert shown[-1] is None
    assert not vp.testAttribute(Qt.WidgetAttribute.WA_SetCursor)  # the hand is gone


def test_a_marker_on_the_start_square_can_be_clicked(win, qtbot):
    """A photo where the walk began puts its marker on the start square: the square is
    drawn, the marker takes the click."""
    win.set_closed(False)
    win.pin_viewpoint(0, 0.0, 0.0)
    win.pin_viewpoint(5, *(lambda m: (m["x"], m["y"]))(win.markers()[5]))
    m0 = win.markers()[0]
    assert abs(m0["x"]) < 0.05 and abs(m0["y"]) < 0.05          # on the start
    win.select_viewpoint(3)
    qtbot.mouseClick(win.window.route.plot.viewport(), Qt.MouseButton.LeftButton,
                     pos=_marker_pos(win, 0))
    win.wait()
    assert win.doc.selected == 0


def test_a_change_that_takes_the_route_out_of_view_refits_it(win):
    """The whole route in view, a change of stride that grows it past the view refits
    (the markers stay in sight); a view zoomed in on a part stays as it was."""
    view = win.window.route
    view.fit()
    win.wait()
    win.set_setting("stride_m", 2.0)
    win.set_setting("stride_mode", "metres")
    (x0, x1), (y0, y1) = view.vb.viewRange()
    for m in win.markers():
        assert x0 <= m["x"] <= x1 and y0 <= m["y"] <= y1
    view.zoom(4)
    zoomed = view.vb.viewRange()
    win.set_setting("stride_m", 1.0)
    assert view.vb.viewRange() == zoomed


def test_markers_on_one_spot_show_a_count_and_markers_apart_their_numbers(win, qtbot):
    """Viewpoints taken on one spot heap up: the heap carries how many it holds. Zoomed in
    until few markers are in sight, each marker carries its viewpoint's number."""
    view = win.window.route
    view.fit()
    win.wait()
    view.plot.viewport().repaint()
    heaps = view.markers.last_clusters
    assert heaps and all(len(g) > 1 for g in heaps)
    # the count is drawn: the heap's top marker's corner differs with and without it
    before = view.plot.viewport().grab().toImage()
    orig = type(view.markers)._draw_clusters
    try:
        type(view.markers)._draw_clusters = lambda self, p, X, Y, order, r: ([
            g[0] for g in self.clusters(X, Y, order, r) if len(g) == 1], [])
        view.plot.viewport().repaint()
        bare = view.plot.viewport().grab().toImage()
    finally:
        type(view.markers)._draw_clusters = orig
    assert before != bare
    # each count is clear of "start" and "end" and of the other counts (on the sample a
    # "2" lay on "end")
    words = view.markers._word_boxes(view.markers._paint_tr, 1.0)
    badges = view.markers.badge_boxes
    assert len(badges) == len(heaps) and len(words) == 2
    for k, b in enumerate(badges):
        assert not any(b.intersects(w) for w in words), k
        assert not any(b.intersects(o) for j, o in enumerate(badges) if j != k), k
    # zoomed in on one marker far from the others: its number is drawn beside it
    m = win.markers()[16]
    view.vb.setRange(xRange=(m["x"] - 0.15, m["x"] + 0.15),
                     yRange=(m["y"] - 0.15, m["y"] + 0.15), padding=0)
    win.wait()
    view.plot.viewport().repaint()
    with_numbers = view.plot.viewport().grab().toImage()
    from app.views import route_figure
    saved = route_figure.NUMBERED_IN_VIEW
    route_figure.NUMBERED_IN_VIEW = 0
    try:
        view.plot.viewport().repaint()
        without = view.plot.viewport().grab().toImage()
    finally:
        route_figure.NUMBERED_IN_VIEW = saved
    assert with_numbers != without


def test_a_click_on_a_heap_zooms_in_until_its_markers_stand_apart(win, qtbot):
    """A heap of markers cannot be clicked one by one: a click on it selects the marker
    under it and zooms in (digiKam's map does so with a cluster), and then each marker is
    its own."""
    from PySide6.QtCore import QPointF
    view = win.window.route
    view.fit()
    win.wait()
    view.plot.viewport().repaint()
    heap = max(view.markers.last_clusters, key=len)
    top = heap[-1]
    before = view.vb.viewRange()
    pt = QPointF(float(view._mx[top]), float(view._my[top]))
    assert view._clicked(pt)
    after = view.vb.viewRange()
    assert after[0][1] - after[0][0] < 0.9 * (before[0][1] - before[0][0])
    assert win.doc.selected == view.marker_at(pt) == top   # selected, and zoomed
    view.plot.viewport().repaint()
    still = [g for g in view.markers.last_clusters if set(g) & set(heap)]
    assert sum(len(g) for g in still) < len(heap)       # some stand apart now
    # one that stands apart is selected by a click
    alone = next(i for i in heap if not any(i in g for g in view.markers.last_clusters))
    assert view._clicked(QPointF(float(view._mx[alone]), float(view._my[alone])))
    assert win.doc.selected == alone
