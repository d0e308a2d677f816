"""The report stands as the record (issue 25): site, inspector, date and notes, a note per
viewpoint, numbered markers, category swatches, the problems and the settings changed in
appendices, Print with a preview, a suggested site-date.pdf; kept in the session."""
import json
import os
import subprocess
import sys

import pytest
from PySide6.QtGui import QImage

from sims_core.errors import SimsError
from tests.app.conftest import PHOTOS
from tests.conftest import SAMPLE


def _text(pdf) -> str:
    """The PDF's text, its ligatures (ﬂ, ﬁ) spelled out."""
    import unicodedata
    return unicodedata.normalize("NFKC", subprocess.run(
        ["pdftotext", str(pdf), "-"], capture_output=True, text=True, check=True).stdout)


def _pages(pdf) -> int:
    info = subprocess.run(["pdfinfo", str(pdf)], capture_output=True, text=True, check=True)
    return int([ln for ln in info.stdout.splitlines() if ln.startswith("Pages:")][0].split()[1])


def test_the_record_is_printed_and_kept_in_the_session(win, tmp_path):
    from app.automation import open_window
    win.set_record("site", "Block C, 2nd floor")
    win.set_record("inspector", "A. Inspector")
    win.set_record("notes", "Water damage near the stairwell.")
    win.set_viewpoint_note(6, "Ceiling stain above the door")
    assert win.modified()
    out = tmp_path / "record.pdf"
    win.export_report(out)
    text = _text(out)
    flat = " ".join(text.split())
    assert "SIMS inspection record — Block C, 2nd floor" in flat
    assert "A. Inspector" in flat and "Water damage near the stairwell." in flat
    assert "2011-08-14 22:43" in flat                      # the walk's date, camera clock
    # the viewpoint's page carries its number, its wall-clock time and its note
    at = flat.index("Viewpoint 7 — 2011-08-14")
    assert "Ceiling stain above the door" in flat[at:at + 200]
    # the categories print as names with swatches, never as hex codes
    assert "Category 1" in flat and "#" not in flat.split("Appendix A")[0].split("Made")[0]
    for c in win.doc.categories.values():
        assert c.colour not in flat
    # the appendix names the photo that matched nothing: none is silently missing
    appendix = flat[flat.index("Appendix A"):]
    assert "SAM_0001.JPG" in appendix and "no snapshot of the walk at its time" in appendix
    assert "Appendix B — settings that differ from the default preset" in appendix
    # kept in the session and restored with it, as saved (nothing to save yet)
    s = win.save_session(tmp_path / "w.sims.json")
    saved = json.loads(open(s).read())["record"]
    assert saved["site"] == "Block C, 2nd floor" and saved["viewpoint_notes"] == {
        "6": "Ceiling stain above the door"}
    w2 = open_window(s)
    try:
        assert w2.record() == win.record() and not w2.modified()
        assert w2.window.record.site.text() == "Block C, 2nd floor"
        w2.select_viewpoint(6)
        assert w2.window.record.vp_note.toPlainText() == "Ceiling stain above the door"
    finally:
        w2.close()


def test_typing_in_a_field_is_one_undo_step(win, qtbot):
    panel = win.window.record
    panel.site.setFocus()
    qtbot.keyClicks(panel.site, "Hall")
    assert win.record()["site"] == "Hall"
    before = win.doc.undo_stack.count()
    qtbot.keyClicks(panel.inspector, "Jo")
    assert win.doc.undo_stack.count() == before + 1
    win.undo()
    assert win.record()["inspector"] == "" and panel.inspector.text() == ""
    win.undo()
    assert win.record()["site"] == "" and panel.site.text() == ""
    win.redo()
    assert panel.site.text() == "Hall"
    # a viewpoint's note goes with the viewpoint selected
    assert not panel.vp_note.isEnabled()
    win.select_viewpoint(3)
    assert panel.vp_note.isEnabled() and "viewpoint 4" in panel.vp_label.text()
    qtbot.keyClicks(panel.vp_note, "crack")
    assert win.record()["viewpoint_notes"] == {3: "crack"}
    win.select_viewpoint(4)
    assert panel.vp_note.toPlainText() == ""


def test_a_record_that_cannot_be_is_refused(win):
    with pytest.raises(SimsError, match="not a field of the record"):
        win.set_record("colour", "red")
    with pytest.raises(SimsError, match="viewpoint 99 is not in this walk"):
        win.set_viewpoint_note(99, "x")
    with pytest.raises(SimsError, match="at most"):
        win.set_record("notes", "x" * 20001)
    assert win.record()["notes"] == "" and not win.modified()


def test_a_damaged_record_in_a_session_is_named(win, tmp_path):
    from app import session
    s = win.save_session(tmp_path / "w.sims.json")
    data = json.loads(open(s).read())
    data["record"] = {"site": 5}
    bad = tmp_path / "bad.sims.json"
    bad.write_text(json.dumps(data))
    with pytest.raises(SimsError, match=r"bad.sims.json: damaged session file \(the record's "
                                        r"site"):
        session.read(str(bad))
    data["record"] = {"viewpoint_notes": {"x": "y"}}
    bad.write_text(json.dumps(data))
    with pytest.raises(SimsError, match="the note of viewpoint 'x'"):
        session.read(str(bad))


def test_settings_changed_and_every_setting_on_request(win, tmp_path):
    win.set_setting("leg_threshold", 123)
    out = tmp_path / "a.pdf"
    win.export_report(out)
    appendix = " ".join(_text(out).split())
    appendix = appendix[appendix.index("Appendix B"):]
    assert "leg_threshold" in appendix and "123" in appendix and "110" in appendix
    assert "mag_" not in appendix
    win.window.a_report_full.setChecked(True)
    win.export_report(out)
    full = " ".join(_text(out).split())
    assert "Appendix B — every setting" in full and "leg_threshold" in full \
        and "adaptive_tau_s" in full


def test_the_selected_arrow_is_printed_only_when_asked(win, monkeypatch):
    """(The numbers aside: their glyphs' antialiasing shifts with what the font engine drew
    before, the composite's text among it.)"""
    from app import report
    from app.views import route_figure
    monkeypatch.setattr(route_figure.Markers, "_draw_numbers", lambda *a: None)
    plain = report.route_image(win.doc)
    win.select_viewpoint(2)
    assert report.route_image(win.doc, options=report.Options(arrow=False)) == plain
    assert report.route_image(win.doc, options=report.Options(arrow=True)) != plain


def test_the_routes_markers_carry_their_numbers(win, monkeypatch):
    """The record's route numbers its markers: without the numbers it is another image."""
    from app import report
    from app.views import route_figure
    numbered = report.route_image(win.doc, width=900)
    monkeypatch.setattr(route_figure.Markers, "_draw_numbers", lambda *a: None)
    plain = report.route_image(win.doc, width=900)
    assert numbered.size() == plain.size()
    diff = sum(1 for x in range(0, plain.width(), 2) for y in range(0, plain.height(), 2)
               if numbered.pixel(x, y) != plain.pixel(x, y))
    assert diff > 100


def test_export_suggests_site_and_date_among_the_documents(win, monkeypatch, tmp_path):
    from app import report
    assert report.record_name(win.doc) == "sample_walk-2011-08-14.pdf"    # no site yet
    win.set_record("site", "Block C / 2nd floor")
    assert report.record_name(win.doc) == "Block-C-2nd-floor-2011-08-14.pdf"
    docs = tmp_path / "Documents"
    docs.mkdir()
    monkeypatch.setattr(report, "documents_dir", lambda: str(docs))
    asked = {}

    def save_name(parent, title, path, filt):
        asked["path"] = path
        return "", ""
    from PySide6.QtWidgets import QFileDialog
    monkeypatch.setattr(QFileDialog, "getSaveFileName", staticmethod(save_name))
    win.window.ask_export("report")
    assert asked["path"] == str(docs / "Block-C-2nd-floor-2011-08-14.pdf")


def test_print_opens_a_preview_of_every_page(win, qtbot, tmp_path):
    from PySide6.QtPrintSupport import QPrintPreviewWidget
    out = tmp_path / "r.pdf"
    win.export_report(out)
    win.window.ask_print()
    win.wait()
    dlg = win.window.print_preview
    qtbot.waitUntil(lambda: dlg.findChild(QPrintPreviewWidget).pageCount() > 0, timeout=20000)
    assert dlg.findChild(QPrintPreviewWidget).pageCount() == _pages(out)
    dlg.reject()


@pytest.mark.parametrize("dark", [False, True])
def test_the_print_preview_takes_the_theme(win, qtbot, dark):
    """The desk around the pages in the theme's background (the dark theme's, not Qt's
    light grey); the pages stay paper."""
    from PySide6.QtPrintSupport import QPrintPreviewWidget
    from PySide6.QtWidgets import QGraphicsView
    from app import theme
    win.window.set_dark(dark)
    win.window.ask_print()
    win.wait()
    dlg = win.window.print_preview
    qtbot.waitUntil(lambda: dlg.findChild(QPrintPreviewWidget).pageCount() > 0, timeout=20000)
    desk = dlg.findChild(QGraphicsView).backgroundBrush().color().name()
    page = theme.PLOT[True]["background"]
    assert (desk == page) == dark
    if dark:
        assert theme.contrast(desk, "#ffffff") > 10          # white paper on a dark desk
    dlg.reject()
    win.window.set_dark(False)


def test_sims_report_takes_the_record(tmp_path):
    out = tmp_path / "r.pdf"
    r = subprocess.run([sys.executable, "-m", "sims_core.cli.main", "report", SAMPLE,
                        "--photos", PHOTOS, "-o", str(out), "--site", "Depot 4",
                        "--inspector", "K. Lee", "--notes", "Roof inspected from inside."],
                       capture_output=True, text=True, env={**os.environ,
                                                            "QT_QPA_PLATFORM": "offscreen"})
    assert r.returncode == 0, r.stderr
    flat = " ".join(_text(out).split())
    assert "SIMS inspection record — Depot 4" in flat and "K. Lee" in flat \
        and "Roof inspected from inside." in flat
    page = tmp_path / "p"
    subprocess.run(["pdftoppm", "-f", "1", "-l", "1", "-r", "30", "-png", str(out), str(page)],
                   check=True)
    assert QImage(str(tmp_path / "p-01.png") if (tmp_path / "p-01.png").exists()
                  else str(tmp_path / "p-1.png")).width() > 0


def test_the_record_is_one_shortcut_away_and_shows_the_walks_date(win, qtbot):
    """Edit ▸ Inspection record (Ctrl+E) brings the Record panel forward with the site to
    type, wherever its tab had gone; the panel shows the walk's date from its clocks."""
    from PySide6.QtCore import Qt
    from PySide6.QtWidgets import QApplication
    mw = win.window
    mw.docks["categories"].raise_()
    win.wait()
    assert mw.a_record.shortcut().toString() == "Ctrl+E"
    assert mw.a_record in mw.menuBar().actions()[1].menu().actions()        # Edit
    mw.route.setFocus()
    qtbot.keyClick(mw.route, Qt.Key.Key_E, Qt.KeyboardModifier.ControlModifier)
    win.wait()
    panel = mw.record
    from PySide6.QtWidgets import QTabBar
    bar = next(b for b in mw.findChildren(QTabBar)
               if "Record" in [b.tabText(i) for i in range(b.count())])
    assert panel.isVisible() and bar.tabText(bar.currentIndex()) == "Record"
    assert QApplication.focusWidget() is panel.site
    assert panel.date.text().startswith("2011-08-14 22:4") and "camera clock" in panel.date.text()


def test_a_number_is_placed_where_it_reads_as_its_own_markers(qtbot):
    """Markers that overlap (a spot photographed on two laps) and one beside the "start"
    and "end" words: each number lies off every other marker and off the words, nearer
    its own marker than any other, and the record leaves none out."""
    import numpy as np
    from PySide6.QtCore import QPointF, Qt
    from app.views.route_figure import RouteFigure
    fig = RouteFigure()
    fig.plot.setAttribute(Qt.WidgetAttribute.WA_DontShowOnScreen)
    fig.plot.resize(640, 480)
    fig.plot.show()
    try:
        xs = np.array([0.0, 3.0, 3.0, 0.0, 0.02])
        ys = np.array([0.0, 0.0, 3.0, 3.0, 0.01])
        # 0, 1, 4 overlap; 3 and 5 lie on the start and end; 7 stands up and to the right
        # of 6, where 6's number would go first (and read as 7's)
        mx = np.array([2.9, 2.93, 1.5, 0.12, 2.95, 0.1, 1.0, 1.195])
        my = np.array([1.5, 1.45, 3.0, 0.05, 1.55, 0.09, 1.0, 1.094])
        cats = [(1,), (2,), (1,), (1,), (1, 2), (1,), (2,), (2,)]
        brushes = {c: fig.brush(col) for c, col in ((1, "#d55e00"), (2, "#0072b2"))}
        fig.markers.numbered = True
        fig.set_route(xs, ys, mx, my, cats, np.ones(8, bool), brushes, -1, "m")
        fig.fit()
        assert fig.image(1800) is not None
        m = fig.markers
        X, Y, rr, words = m.number_scene
        assert sorted(m.number_boxes) == list(range(8))          # none left out
        assert len(words) == 2
        for i, box in m.number_boxes.items():
            c = box.center()
            d = np.hypot(X - c.x(), Y - c.y())
            assert np.argmin(d) == i, (i, d)
            for j in range(8):
                if j != i:
                    nx = min(max(X[j], box.left()), box.right())
                    ny = min(max(Y[j], box.top()), box.bottom())
                    assert np.hypot(X[j] - nx, Y[j] - ny) >= rr, (i, j)
            assert not any(box.intersects(w) for w in words), i
            assert not any(box.intersects(b) for j, b in m.number_boxes.items() if j != i)
    finally:
        fig.plot.close()
