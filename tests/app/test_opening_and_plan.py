"""Opening walks as users have them (USB drives, several logs, damaged files, drag and drop,
recent files, cancel), the problems panel, and the floor plan aligned with the mouse."""
import os
import shutil

import pytest
from PySide6.QtCore import QEvent, QMimeData, QPoint, QPointF, Qt, QUrl
from PySide6.QtGui import QDropEvent, QMouseEvent
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QApplication

from tests.app.conftest import PHOTOS
from tests.conftest import ROOT, SAMPLE


@pytest.fixture
def usb(tmp_path):
    """A USB drive as the rig and the camera leave it."""
    d = tmp_path / "usb"
    (d / "DCIM" / "100SSCAM").mkdir(parents=True)
    (d / "DCIM" / "101EMPTY").mkdir()
    for n in os.listdir(PHOTOS):
        shutil.copy(os.path.join(PHOTOS, n), d / "DCIM" / "100SSCAM" / n)
    shutil.copy(os.path.join(SAMPLE, "walk.dat"), d / "walk.dat")
    (d / "readme.txt").write_text("rig drive")
    return d


def test_a_usb_drive_opens_with_its_photos(usb):
    from app.automation import open_window
    w = open_window(usb)
    try:
        assert w.doc.log_path == str(usb / "walk.dat")
        assert w.doc.photos_dir == str(usb / "DCIM" / "100SSCAM")
        assert w.process_json()["photo_match"]["matched"] == 30
        assert w.window.windowTitle() == "SIMS — usb"
    finally:
        w.close()


def test_several_logs_let_the_user_choose(usb):
    from app.automation import open_window
    logs = usb / "LOGS"
    logs.mkdir()
    os.rename(usb / "walk.dat", logs / "monday.dat")
    shutil.copy(logs / "monday.dat", logs / "tuesday.dat")
    w = open_window(None)
    try:
        offered = []

        def choose(found, folder):
            offered.extend(found)
            return found[1]
        w._call(w.window.open_path, str(usb), None, choose)
        assert sorted(offered) == [str(logs / "monday.dat"), str(logs / "tuesday.dat")]
        assert w.doc.log_path == offered[1]
        assert w.window.windowTitle() == f"SIMS — {os.path.basename(offered[1])}"
        assert w.doc.photos_dir == str(usb / "DCIM" / "100SSCAM")
    finally:
        w.close()


def test_a_folder_of_two_walks_gives_the_chosen_log_its_own_photos(tmp_path):
    """A/{walk.dat, photos}, B/{walk.dat, photos}: the log chosen opens with the photos
    beside it, not the other walk's (which has more JPEGs)."""
    from app.automation import open_window
    root = tmp_path / "walks"
    for name, n in (("A", 12), ("B", 31)):
        (root / name / "photos").mkdir(parents=True)
        shutil.copy(os.path.join(SAMPLE, "walk.dat"), root / name / "walk.dat")
        for f in sorted(os.listdir(PHOTOS))[:n]:
            shutil.copy(os.path.join(PHOTOS, f), root / name / "photos" / f)
    w = open_window(None)
    try:
        for pick in (0, 1):
            w._call(w.window.open_path, str(root), None, lambda found, folder: sorted(found)[pick])
            chosen = sorted(os.listdir(root))[pick]
            assert w.doc.log_path == str(root / chosen / "walk.dat")
            assert w.doc.photos_dir == str(root / chosen / "photos")
    finally:
        w.close()


def test_a_folder_without_a_log_says_so(tmp_path):
    from app.automation import open_window
    from sims_core.errors import SimsError
    (tmp_path / "empty").mkdir()
    with pytest.raises(SimsError, match="no walk log"):
        open_window(tmp_path / "empty")


def test_problems_with_single_files_are_listed_while_the_rest_opens(sample_copy):
    from app.automation import open_window
    log = sample_copy / "walk.dat"
    data = bytearray(log.read_bytes())
    data[100_000:100_050] = b"\xff" * 50          # damaged bytes mid-log (NaN floats)
    log.write_bytes(bytes(data))
    photos = sample_copy / "photos"
    (photos / "notes.txt").write_text("not a photo")
    (photos / "SAM_9999.JPG").write_bytes(b"\xff\xd8\xff\xe0 truncated")
    w = open_window(sample_copy)
    try:
        rows = w.window.problems.rows()
        kinds = {r[0] for r in rows}
        assert {"damaged bytes", "photo file", "unmatched photo", "clock"} <= kinds
        # the clock in words; its raw offset only in the details (the row's tooltip)
        row = [r for r in rows if r[0] == "clock"][0]
        assert row[2].startswith("rig clock not set; times from the camera")
        assert "camera − rig" not in row[2] and "s (" not in row[2]
        tree = w.window.problems.tree
        item = next(tree.topLevelItem(i) for i in range(tree.topLevelItemCount())
                    if tree.topLevelItem(i).text(0) == "clock")
        assert "Details: camera − rig = " in item.toolTip(2)
        damaged = [r for r in rows if r[0] == "damaged bytes"][0]
        assert damaged[1] == "walk.dat" and "damaged bytes" in damaged[2]
        files = {r[1] for r in rows if r[0] == "photo file"}
        assert {"notes.txt", "SAM_9999.JPG"} <= files
        assert any(r[0] == "unmatched photo" and r[1] == "SAM_0001.JPG" for r in rows)
        assert len(w.markers()) >= 19 and w.doc.match.matched >= 29
    finally:
        w.close()


def test_snapshot_csv_and_csv_export_open(tmp_path):
    from app.automation import open_window
    w = open_window(os.path.join(ROOT, "tests", "data", "appendix_a.csv"))
    try:
        assert w.doc.walk.kind == "snapshots" and w.window.windowTitle() == "SIMS — appendix_a.csv"
        out = tmp_path / "walk.csv"
        w.open(SAMPLE, PHOTOS)
        n = len(w.markers())
        w.export("csv", out)
        w.open(out, PHOTOS)
        assert w.doc.walk.kind == "csv" and len(w.markers()) == n
    finally:
        w.close()


def test_drag_and_drop_and_recent_files(win, usb):
    mime = QMimeData()
    mime.setUrls([QUrl.fromLocalFile(str(usb))])
    ev = QDropEvent(QPointF(200, 200), Qt.DropAction.CopyAction, mime,
                    Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier)
    win.window.dropEvent(ev)
    win.wait()
    assert win.doc.log_path == str(usb / "walk.dat")
    recent = [a.text() for a in win.window.recent_menu.actions()]
    assert recent[0] == str(usb) and SAMPLE in recent
    sample_action = [a for a in win.window.recent_menu.actions() if a.text() == SAMPLE][0]
    sample_action.trigger()
    win.wait()
    assert win.doc.log_path == os.path.join(SAMPLE, "walk.dat")


def test_a_long_import_shows_progress_and_can_be_cancelled(win, tmp_path):
    from sims_core.formats.walklog import encode_records
    from sims_core.sim.synthetic import random_records
    big = tmp_path / "big.dat"
    big.write_bytes(encode_records(random_records(400_000, seed=3)))
    win.window.quiet = False
    task = win.doc.open(str(big))
    assert win.doc.busy
    win.window._progress(0, 3, "Reading big.dat")      # as the task's first report does
    dialog = win.window.progress
    assert dialog is not None and dialog.objectName() == "importProgress"
    from PySide6.QtWidgets import QPushButton
    button = dialog.findChild(QPushButton)
    assert button.text() == "Cancel"
    button.click()
    win.window.quiet = True
    win.wait()
    assert task.is_cancelled
    assert win.doc.name == "sample_walk" and len(win.markers()) == 20   # the walk before it
    assert "cancelled" in win.window.statusBar().currentMessage()


def _drag(widget, a: QPoint, b: QPoint, steps=8):
    QTest.mousePress(widget, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier, a)
    for k in range(1, steps + 1):
        p = QPointF(a + (b - a) * (k / steps))
        ev = QMouseEvent(QEvent.Type.MouseMove, p, widget.mapToGlobal(p),
                         Qt.MouseButton.NoButton, Qt.MouseButton.LeftButton,
                         Qt.KeyboardModifier.NoModifier)
        QApplication.sendEvent(widget, ev)
    QTest.mouseRelease(widget, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier, b)


def test_the_floor_plan_is_aligned_by_the_start_and_a_dragged_point(thesis_win, qtbot,
                                                                   tmp_path):
    # (the points below are in the unit strides' route, a lap about 14 × 25 steps)
    win = thesis_win
    from PIL import Image
    from app.automation import open_window
    plan_file = tmp_path / "plan.png"
    Image.new("RGB", (600, 400), (230, 235, 240)).save(plan_file)
    win.load_plan(plan_file)
    route = win.window.route
    assert route.plan_item.isVisible()
    plan = win.doc.plan
    vp = route.plot.viewport()
    # step 1: click the plan where the walk started
    win.window.a_align.trigger()
    assert route.aligning == "start"
    click = route.data_to_widget(3.0, 4.0).toPoint()
    start_pixel = plan.to_pixel(*_view_pt(route, click))
    qtbot.mouseClick(vp, Qt.MouseButton.LeftButton, pos=click)
    plan = win.doc.plan
    assert plan.to_route(*start_pixel) == pytest.approx((0.0, 0.0), abs=1e-6)
    assert route.aligning == "drag"
    # step 2: drag another plan point to where it belongs: scale and rotation follow
    a = route.data_to_widget(8.0, 4.0).toPoint()
    b = route.data_to_widget(0.0, 12.0).toPoint()
    grabbed = plan.to_pixel(*_view_pt(route, a))
    _drag(vp, a, b)
    win.wait()
    plan = win.doc.plan
    assert route.aligning is None
    assert plan.to_route(*start_pixel) == pytest.approx((0.0, 0.0), abs=1e-6)
    assert plan.to_route(*grabbed) == pytest.approx(_view_pt(route, b), abs=0.05)
    # the plan turned by the angle between the grabbed point and where it was dropped, as
    # seen from the start (the start itself lies at the origin)
    import math
    pa, pb = _view_pt(route, a), _view_pt(route, b)
    turn = math.degrees(math.atan2(pb[1], pb[0]) - math.atan2(pa[1], pa[0]))
    assert plan.rotation_deg() == pytest.approx(turn, abs=0.5) and abs(turn) > 45
    # the image item is drawn with the same placement
    mapped = route.plan_item.mapToView(QPointF(*grabbed))
    assert (mapped.x(), mapped.y()) == pytest.approx(_view_pt(route, b), abs=0.05)
    # saved in the session, used by exports
    path = tmp_path / "s.sims.json"
    win.save_session(path)
    again = open_window(path)
    try:
        p2 = again.doc.plan
        assert p2 is not None and p2.path == str(plan_file)
        assert p2.to_route(*grabbed) == pytest.approx(plan.to_route(*grabbed), abs=1e-9)
        out = tmp_path / "route.png"
        again.export("route_png", out)
        with Image.open(out) as im:
            colours = {im.getpixel((x, y)) for x in range(0, im.width, 9)
                       for y in range(0, im.height, 9)}
        assert any(abs(c[0] - 230) < 16 and abs(c[2] - 240) < 16 and c != (251, 251, 248)
                   for c in colours)
    finally:
        again.close()


def _view_pt(route, widget_point):
    scene = route.plot.mapToScene(widget_point)
    p = route.vb.mapSceneToView(scene)
    return (p.x(), p.y())


def test_dark_palette_and_about(win, qtbot, monkeypatch):
    from PySide6.QtWidgets import QMessageBox
    win.window.a_dark.trigger()
    assert win.window.a_dark.isChecked()
    assert win.window.route.plot.backgroundBrush().color().name() == "#1d1f21"
    assert QApplication.instance().palette().window().color().lightness() < 80
    win.window.a_dark.trigger()
    assert QApplication.instance().palette().window().color().lightness() > 180
    seen = []
    monkeypatch.setattr(QMessageBox, "about", staticmethod(lambda *a: seen.append(a[2])))
    win.window.a_about.trigger()
    from sims_core import __version__
    assert __version__ in seen[0]


def test_the_dock_layout_is_restored(win, tmp_path):
    from app.automation import open_window
    win.window.docks["problems"].hide()
    win.window.save_layout()
    again = open_window(None, show=True)
    try:
        assert again.window.docks["problems"].isHidden()
        assert not again.window.docks["composite"].isHidden()
    finally:
        again.close()


def _stray_tab_bars(mw) -> list:
    """Visible dock tab bars lying over the status bar or the route (the central widget)."""
    from PySide6.QtWidgets import QTabBar
    covered = (mw.statusBar().geometry(), mw.centralWidget().geometry())
    return [[bar.tabText(i) for i in range(bar.count())] for bar in mw.findChildren(QTabBar)
            if bar.parent() is mw and bar.isVisible()
            and any(bar.geometry().intersects(g) for g in covered)]


def test_no_dock_tab_bar_is_left_over_the_window(win):
    """Tabifying the docks one by one left Qt's first tab bar of a group on screen, at the
    place it had then: one lay over the status bar, another behind the route."""
    from app.automation import open_window
    assert _stray_tab_bars(win.window) == []
    win.window.docks["signals"].raise_()
    win.window.docks["headings"].raise_()
    win.window.save_layout()
    again = open_window(None, show=True)          # a saved layout, and the welcome page
    try:
        again.window.resize(1500, 900)
        again.wait()
        assert _stray_tab_bars(again.window) == []
        again.window.welcome.buttons["live"].click()
        again.wait()
        assert _stray_tab_bars(again.window) == []
    finally:
        again.close()


def test_docks_moved_by_hand_leave_no_tab_bar_over_the_window(win):
    """The stale bars come from the tabifying while the window is built; moving docks to
    another side, into another group, floating and back, leaves none over the window."""
    from PySide6.QtCore import Qt
    mw, d = win.window, win.window.docks
    mw.resize(1500, 900)
    win.wait()
    mw.removeDockWidget(d["problems"])
    d["problems"].show()
    mw.addDockWidget(Qt.DockWidgetArea.RightDockWidgetArea, d["problems"])
    win.wait()
    assert _stray_tab_bars(mw) == []
    mw.tabifyDockWidget(d["composite"], d["problems"])
    mw.removeDockWidget(d["signals"])
    d["signals"].show()
    mw.addDockWidget(Qt.DockWidgetArea.LeftDockWidgetArea, d["signals"])
    mw.tabifyDockWidget(d["signals"], d["headings"])
    win.wait()
    assert _stray_tab_bars(mw) == []
    d["headings"].setFloating(True)
    win.wait()
    d["headings"].setFloating(False)
    win.wait()
    assert _stray_tab_bars(mw) == []
    assert d["problems"].isVisible() and d["signals"].isVisible()


@pytest.mark.parametrize("kept", [(2,), (2, 16), (1, 10, 19, 28)])
def test_a_few_photos_that_could_line_up_by_chance_are_flagged(sample_copy, kept):
    """One photo left of the sample's 31 is too few; two pair as well at another offset
    against its 30 snapshots (refused, and the Problems panel says why); four are matched,
    with a warning that three of them would pair at another offset."""
    from app.automation import open_window
    photos = sorted((sample_copy / "photos").iterdir())
    for k, p in enumerate(photos):
        if k not in kept:
            p.unlink()
    w = open_window(sample_copy)
    try:
        every = w.window.problems.rows()
        rows = [r[2] for r in every if r[0] == "clock offset"]
        assert not any("(offset_s)" in r for r in rows), rows     # the window's names
        if len(kept) < 4:
            # the reason first, and the 30 snapshots in one row (not "deleted?" each)
            assert every[0][0] == "clock offset", every
            assert [r[1:] for r in every if r[0] == "unmatched snapshot"] == [
                ("30 record(s)", "no photo matched to the walk's 30 snapshot(s): no clock "
                                 "offset")]
            # a missing offset counts among the items to check
            assert w.window.problems.summary.text() == f"{len(every)} items to check"
        if len(kept) == 1:
            assert w.doc.match.offset_s is None
            assert rows == ["not found: no clock offset matches enough photos to snapshots "
                            "(best: 1 of 1 photos and 30 snapshots; at least 2 needed): the "
                            "photos are probably from another walk or day; give the offset "
                            "(Photos ▸ Clock offset)"], rows
        elif len(kept) == 2:
            assert w.doc.match.offset_s is None and w.doc.match.matched == 0
            assert any(r.startswith("not found: ambiguous: clock offsets") and
                       "give the offset" in r for r in rows), rows
        else:
            assert w.doc.match.matched == len(kept)
            assert any(r.startswith("nearly ambiguous") for r in rows), rows
    finally:
        w.close()


def test_progress_whose_dialog_goes_while_it_updates_is_no_error(win):
    """A window-modal progress dialog's setValue processes events, in which the opening may
    end and take the dialog away: the rest of that update must not use it (it raised
    AttributeError on None, printed in the middle of a user's session)."""
    w = win.window
    w.quiet = False
    w._progress(0, 3, "Reading walk.dat")
    dialog = w.progress
    real = dialog.setValue

    def value_then_gone(v):
        real(v)
        w.progress = None               # as the opening's end does, inside setValue
    dialog.setValue = value_then_gone
    w._progress(1, 3, "Decoding")       # no AttributeError
    assert dialog.labelText() == "Decoding"
    dialog.close()


@pytest.mark.parametrize("field, value", [
    ("p0", [1]), ("q0", "ab"), ("p1", [float("nan"), 2]), ("q1", [1e400, 0]),
    ("p0", [[1, 2], 3]), ("opacity", 5), ("opacity", -3), ("opacity", float("nan")),
    ("opacity", "x"), ("p1", None)])
def test_a_saved_plan_alignment_that_is_malformed_is_placed_anew_and_said(win, tmp_path,
                                                                          field, value):
    """The plan stays, placed as a new plan is, with a message; nothing non-standard is
    written back into a session."""
    import json
    from PIL import Image
    from sims_core.errors import SimsError
    plan_file = tmp_path / "plan.png"
    Image.new("RGB", (60, 40), (230, 235, 240)).save(plan_file)
    good = {"p0": [0, 0], "q0": [0, 0], "p1": [30, 0], "q1": [3, 0], "opacity": 0.5}
    bad = dict(good, **{field: value})
    with pytest.raises(SimsError, match="saved alignment is unusable"):
        win.load_plan(plan_file, bad)
    plan = win.doc.plan
    assert plan is not None and plan.path == str(plan_file) and 0 <= plan.opacity <= 1
    s = win.save_session(tmp_path / "s.sims.json")
    json.loads(open(s).read(), parse_constant=lambda c: pytest.fail(f"wrote {c}"))
    with pytest.raises(SimsError, match="opacity"):
        win.doc.set_plan_opacity(float("nan"))


def test_pipes_in_a_drive_and_as_a_plan_never_hang_the_window(usb, tmp_path):
    """A named pipe called *.csv on the drive is no walk (opening it waited for a writer,
    on the window's thread); one given as the floor plan is refused by name."""
    from app.automation import open_window
    from sims_core.errors import SimsError
    os.mkfifo(usb / "export.csv")
    os.mkfifo(tmp_path / "plan.png")
    w = open_window(usb)
    try:
        assert w.doc.log_path == str(usb / "walk.dat")
        with pytest.raises(SimsError, match="plan.png: a named pipe, not a floor plan"):
            w.load_plan(tmp_path / "plan.png")
    finally:
        w.close()


def test_looking_through_a_large_drive_is_background_work_with_progress(tmp_path, qtbot,
                                                                       monkeypatch):
    """Thousands of folders: the window stays free (the look is a task with progress),
    and Cancel stops it."""
    from app.automation import open_window
    from sims_core import discover
    big = tmp_path / "big"
    for i in range(600):
        (big / f"d{i // 30}" / f"e{i}").mkdir(parents=True)
    shutil.copy(os.path.join(SAMPLE, "walk.dat"), big / "walk.dat")
    seen = []
    found = discover.discover(str(big), progress=lambda i, n, t: seen.append(t))
    assert found.logs == [str(big / "walk.dat")] and any("folders looked at" in t for t in seen)
    w = open_window(None)
    try:
        import app.window as window_mod
        monkeypatch.setattr(window_mod, "DISCOVER_INLINE_S", 0.0)   # "large" here
        task = w.window.open_path(str(big))
        assert task is not None and w.doc.busy        # returned at once, working behind
        w.window._cancel_open()
        w.wait()
        assert w.doc.walk is None or w.doc.log_path == str(big / "walk.dat")
        w.open(big)
        assert w.doc.log_path == str(big / "walk.dat")
    finally:
        w.close()


def test_a_refused_session_never_enters_open_recent(tmp_path, qtbot):
    from app import prefs
    from app.automation import open_window
    from sims_core.errors import SimsError
    bad = tmp_path / "bad.sims.json"
    bad.write_text('{"sims_session": 1, "walk": {"log": "/nonexistent/walk.dat"}}')
    w = open_window(SAMPLE)
    try:
        with pytest.raises(SimsError, match="is missing"):
            w.open(bad)
        w.doc.open(SAMPLE + "/walk.dat")            # a walk opened another way
        w.wait()
        w.doc.wait_idle(30)
        qtbot.wait(120)
        assert str(bad) not in prefs.recent()
        assert prefs.recent()[0] in (SAMPLE, SAMPLE + "/walk.dat")
    finally:
        w.close()
