"""Sessions, exports, the report and the process JSON, read back and checked."""
import json
import os
import re
import subprocess
import xml.etree.ElementTree as ET

import pytest
from PySide6.QtCore import Qt
from PySide6.QtGui import QImage
from PySide6.QtWidgets import QMessageBox

from sims_core.errors import SimsError
from tests.app.conftest import PHOTOS
from tests.conftest import SAMPLE, SIMS


def test_process_json_equals_sims_process(win, tmp_path):
    out = tmp_path / "p.json"
    subprocess.run([SIMS, "process", SAMPLE, "--photos", PHOTOS, "--json", str(out)],
                   check=True, capture_output=True)
    cli = json.loads(out.read_text())
    assert win.process_json() == cli
    assert cli["photo_match"]["matched"] == 30


def test_process_json_follows_the_settings(win, tmp_path):
    win.set_setting("method", "compass2d")
    win.set_setting("leg_threshold", 140)
    out = tmp_path / "p.json"
    subprocess.run([SIMS, "process", SAMPLE, "--photos", PHOTOS, "--method", "compass2d",
                    "--set", "leg_threshold=140", "--json", str(out)], check=True,
                   capture_output=True)
    assert win.process_json() == json.loads(out.read_text())


def test_a_session_restores_everything(win, tmp_path, qtbot):
    from app.automation import open_window
    win.set_setting("method", "compass")
    win.set_category_colour(1, "#aa0011")
    win.set_category_visible(3, False)
    qtbot.mouseClick(win.window.composite.border, Qt.MouseButton.LeftButton)
    name = win.window.categories.rows[2].name
    name.clear()
    qtbot.keyClicks(name, "Fire extinguishers")
    qtbot.keyClick(name, Qt.Key.Key_Return)
    win.select_viewpoint(5)
    path = tmp_path / "inspection.sims.json"
    win.save_session(path)
    saved = json.loads(path.read_text())
    assert saved["sims_session"] == 1
    expect_json = win.process_json()
    expect_markers = win.markers()
    offset = win.doc.match.offset_s
    win.close()

    again = open_window(path)
    try:
        assert again.settings()["method"] == "compass"
        got = again.process_json()
        # the same walk and photos, with the estimated offset pinned (see the next test)
        assert got["settings"].pop("photo_offset_s") == offset
        assert expect_json["settings"].pop("photo_offset_s") == "auto"
        gm, em = got["photo_match"], expect_json["photo_match"]
        assert (gm.pop("method"), em.pop("method")) == ("manual", "estimated")
        assert any("clock offset given" in n for n in gm.pop("notes"))
        em.pop("notes")
        assert gm.pop("offset_range_s") is None and em.pop("offset_range_s")
        assert gm.pop("chance") is None and em.pop("chance") < 1e-9   # given: no estimate
        gp, ep = gm.pop("pairs"), em.pop("pairs")   # the same pairs; residuals to the 0.1 ms
        assert [(p["record"], p["file"]) for p in gp] == [(p["record"], p["file"]) for p in ep]
        assert [p["residual_s"] for p in gp] == pytest.approx([p["residual_s"] for p in ep],
                                                              abs=1.5e-4)
        assert got == expect_json
        assert again.markers() == expect_markers
        cats = again.doc.categories
        assert cats[1].colour == "#aa0011" and cats[3].visible is False
        assert cats[2].name == "Fire extinguishers"
        assert again.window.categories.rows[2].name.text() == "Fire extinguishers"
        assert not again.window.categories.rows[3].check.isChecked()
        assert again.doc.match.offset_s == offset
        assert again.doc.selected == 5 and again.composite_placements() is not None
        assert again.doc.border and again.window.composite.border.isChecked()
        assert again.window.windowTitle() == "SIMS — sample_walk"
    finally:
        again.close()


def test_a_session_reopens_with_the_clock_offset_it_was_saved_with(tmp_path, qtbot,
                                                                    monkeypatch):
    """The offset estimated when the session was saved is pinned: photos added to the
    folder since, or a changed estimator, do not move photos between snapshots."""
    import shutil
    from app.automation import open_window
    from sims_core.photos import matching
    walk = tmp_path / "walk"
    shutil.copytree(SAMPLE, walk)
    w = open_window(str(walk), photos=str(walk / "photos"))
    assert w.settings()["photo_offset_s"] == "auto"
    offset, pairs = w.doc.match.offset_s, w.doc.match.pairs
    path = tmp_path / "s.sims.json"
    w.save_session(path)
    w.close()

    monkeypatch.setattr(matching, "estimate_offset", lambda *a, **k: None)   # finds none now
    again = open_window(path)
    try:
        assert again.doc.match.offset_s == offset
        assert [(int(r), p.path) for r, p in again.doc.match.pairs] == \
            [(int(r), p.path) for r, p in pairs]
        assert again.settings()["photo_offset_s"] == offset
        monkeypatch.undo()
        again.set_setting("photo_offset_s", "auto")           # and estimated again on asking
        assert again.doc.match.offset_s == pytest.approx(offset, abs=1e-3)
    finally:
        again.close()


@pytest.mark.parametrize("then", ["another walk", "another photo folder"])
def test_a_pinned_or_given_offset_stays_with_its_walk(tmp_path, qtbot, then):
    """An offset pinned by a session (or typed for a walk) belongs to that walk's clocks:
    the next walk or photo folder opened estimates its own instead of matching another
    camera's photos at it without a word."""
    import shutil
    from app.automation import open_window
    walk = tmp_path / "walk"
    shutil.copytree(SAMPLE, walk)
    w = open_window(str(walk), photos=str(walk / "photos"))
    path = tmp_path / "s.sims.json"
    w.save_session(path)
    w.close()
    w = open_window(path)
    try:
        offset = w.settings()["photo_offset_s"]
        assert offset != "auto"
        w.set_setting("photo_offset_s", offset + 3600.0)    # wrong by an hour: no match
        assert w.doc.match.matched == 0
        if then == "another walk":
            w.open(str(walk), str(walk / "photos"))
        else:
            w._call(w.window.open_photos, str(walk / "photos"))
        assert w.settings()["photo_offset_s"] == "auto"
        assert w.doc.match.method == "estimated" and w.doc.match.matched == 30
        assert w.doc.match.offset_s == pytest.approx(offset, abs=1e-3)
    finally:
        w.close()


def test_a_session_written_again_keeps_the_previous_file_whole(win, tmp_path):
    path = tmp_path / "s.sims.json"
    win.save_session(path)
    first = path.read_text()
    win.set_setting("method", "gyro")
    win.save_session(path)
    assert json.loads(path.read_text())["settings"]["method"] == "gyro"
    assert json.loads(first)["settings"]["method"] == "adaptive"
    assert not [p for p in os.listdir(tmp_path) if p.endswith(".part")]


@pytest.mark.parametrize("content, message", [
    (b'{"sims_session": 1, "walk": {"log": ', "damaged session file"),
    (b"\x00\x01\x02garbage", "not a SIMS session"),
    (b'{"something": "else"}', "not a SIMS session"),
    (b'{"sims_session": 7, "saved_by": "sims 9.0", "walk": {}}', "newer SIMS"),
    (b'{"sims_session": 1, "walk": {"log": {"path": "/nowhere/walk.dat"}}}', "missing"),
    (b'{"sims_session": 1, "walk": {"log": {"path": "%s"}}, "settings": {"leg_treshold": 1}}'
     % os.path.join(SAMPLE, "walk.dat").encode(), "unknown setting"),
    (b'{"sims_session": 1, "walk": {"log": {"path": "%s"}}, "clock_offset_s": NaN}'
     % os.path.join(SAMPLE, "walk.dat").encode(), "clock_offset_s"),
    (b'{"sims_session": 1, "walk": {"log": {"path": "%s"}}, "clock_offset_s": true}'
     % os.path.join(SAMPLE, "walk.dat").encode(), "clock_offset_s"),
])
def test_a_bad_session_file_gives_one_line_naming_it(tmp_path, content, message, qtbot):
    from app.automation import open_window
    bad = tmp_path / "bad.sims.json"
    bad.write_bytes(content)
    with pytest.raises(SimsError) as e:
        open_window(bad)
    text = str(e.value)
    assert str(bad) in text and message in text and "\n" not in text


def test_the_window_shows_a_bad_session_in_a_message_box(win, tmp_path, qtbot):
    bad = tmp_path / "newer.sims.json"
    bad.write_text('{"sims_session": 99, "walk": {}}')
    win.window.quiet = False
    win.window.open_path(str(bad))
    box = win.window.findChild(QMessageBox, "errorBox")
    assert box is not None and "newer SIMS" in box.text() and str(bad) in box.text()
    box.close()
    assert win.doc.name == "sample_walk"          # the open walk is untouched


def test_route_png_and_svg(win, tmp_path):
    png, svg = tmp_path / "route.png", tmp_path / "route.svg"
    win.export("route_png", png)
    img = QImage(str(png))
    assert img.width() >= 1600 and img.height() > 100
    colours = {img.pixel(x, y) for x in range(0, img.width(), 7) for y in range(0, img.height(), 7)}
    assert len(colours) > 20
    win.export("route_svg", svg)
    root = ET.parse(svg).getroot()
    assert root.tag.endswith("svg")
    assert len(list(root.iter())) > 50          # the path, dots, markers as drawing elements


def test_composite_png_at_full_resolution(win, tmp_path):
    from PIL import Image
    win.select_viewpoint(0)
    screen = win.composite_placements()["canvas"]
    out = tmp_path / "vp1.png"
    win.export("composite_png", out)
    placements = json.loads((tmp_path / "vp1.json").read_text())
    with Image.open(out) as im:
        assert im.size == (placements["canvas"]["width"], placements["canvas"]["height"])
    # full resolution: the sharpest photo at its native pixels per degree
    photo = win.doc.match.photo_for(placements["images"][0]["record"])
    native = photo.width / photo.hfov
    assert placements["canvas"]["px_per_deg"] >= native * 0.999
    assert placements["canvas"]["px_per_deg"] != pytest.approx(screen["px_per_deg"])


def test_decoded_csv_equals_sims_decode(win, tmp_path):
    ours, theirs = tmp_path / "ours.csv", tmp_path / "theirs.csv"
    win.export("csv", ours)
    subprocess.run([SIMS, "decode", os.path.join(SAMPLE, "walk.dat"), "-o", str(theirs)],
                   check=True, capture_output=True)
    assert ours.read_bytes() == theirs.read_bytes()
    assert ours.read_text().count("\n") == len(win.doc.walk) + 1


def test_tagged_copies(win, tmp_path):
    from sims_core.photos.tagging import read_tags
    out = tmp_path / "tagged"
    win.export("tagged", out)
    names = sorted(os.listdir(out))
    assert len(names) == 30 and "SAM_0001.JPG" not in names       # the unmatched one
    rec = [r for r, p in win.doc.match.pairs if p.name == names[0]][0]
    tags = read_tags(out / names[0])
    assert tags["GPSImgDirectionRef"] == "M"
    assert tags["GPSImgDirection"] == pytest.approx(win.doc.reading(rec)["yaw"] % 360, abs=0.01)


def test_hugin_project_of_the_viewpoint_shown(win, tmp_path):
    from sims_core.photos.pto import read_pto
    win.select_viewpoint(0)
    out = tmp_path / "vp.pto"
    win.export("hugin", out)
    images = read_pto(out)
    files = sorted(os.path.basename(i.path) for i in images)
    assert files == sorted(im["file"] for im in win.composite_placements()["images"])


def test_the_walk_report(win, tmp_path):
    out = tmp_path / "report.pdf"
    win.select_viewpoint(2)
    win.set_setting("leg_threshold", 123)
    win.export_report(out)
    data = out.read_bytes()
    assert data.startswith(b"%PDF")
    info = subprocess.run(["pdfinfo", str(out)], capture_output=True, text=True, check=True)
    pages = int([ln for ln in info.stdout.splitlines() if ln.startswith("Pages:")][0].split()[1])
    assert pages >= 2 + 20 // 2
    text = subprocess.run(["pdftotext", str(out), "-"], capture_output=True, text=True,
                          check=True).stdout
    assert "Viewpoint 20" in text and "SAM_0031.JPG" in text and "leg_threshold" in text
    off = win.doc.match.offset_s
    flat = text.replace("\n", " ")
    assert f"{off:.3f} s" in text          # the clock offset used, in seconds (appendix A)
    # the rig clock was never set: the walk's date and times are the camera's, said so
    assert "rig clock not set; times from the camera" in flat
    assert "2011-08-14" in flat and "(camera clock)" in flat
    assert "0377-" not in flat
    # the route image sits on page 1: rendered, it is not blank
    subprocess.run(["pdftoppm", "-f", "1", "-l", "1", "-r", "40", "-png", str(out),
                    str(tmp_path / "p")], check=True)
    page = QImage(str(tmp_path / "p-01.png") if (tmp_path / "p-01.png").exists()
                  else str(tmp_path / "p-1.png"))
    colours = {page.pixel(x, y) for x in range(0, page.width(), 3) for y in range(0, page.height(), 3)}
    assert len(colours) > 30


def test_the_reports_route_is_the_documents_not_what_the_view_shows(win, monkeypatch):
    """The report draws the route from the document with a figure of its own: a selected
    viewpoint's arrow, the dark theme, a zoom or a replay on screen never reach the
    record, and the user's view is left as it was. (The markers' numbers aside: their
    glyphs' antialiasing shifts with what the font engine drew before.)"""
    from app import report
    from app.views import route_figure
    monkeypatch.setattr(route_figure.Markers, "_draw_numbers", lambda *a: None)
    doc, view = win.doc, win.window.route
    plain = report.route_image(doc)
    win.select_viewpoint(2)
    assert win.arrow_bearing() is not None
    view.set_dark(True)
    view.zoom(4)
    win.replay_to(60.0)
    zoomed = view.vb.viewRange()
    assert report.route_image(doc) == plain
    assert view.vb.viewRange() == zoomed and view.colours["background"] != "#fbfbf8"
    # and what it draws is the document's: a category unticked leaves its markers out
    for c in doc.categories:
        win.set_category_visible(c, c != 1)
    assert report.route_image(doc) != plain


def test_sims_report_makes_no_window(tmp_path, monkeypatch, qapp):
    """`sims report` reports a document of its own: no main window is built for it."""
    from app import report, window

    def refuse(*a, **k):
        raise AssertionError("a window was built for the report")
    monkeypatch.setattr(window, "MainWindow", refuse)
    out = tmp_path / "r.pdf"
    got = report.make_report(SAMPLE, PHOTOS, out)
    assert got["viewpoints"] == 20 and got["photos_matched"] == 30
    assert "Viewpoint 20" in _pdf_text(out)


def _pdf_text(path):
    return subprocess.run(["pdftotext", str(path), "-"], capture_output=True, text=True,
                          check=True).stdout


def test_the_report_covers_the_viewpoints_of_the_ticked_categories(win, tmp_path):
    """'Show me every photo of category 3' as paper: unticked categories' viewpoints are
    left out, and the report says which it covers."""
    for c in win.doc.categories:
        win.set_category_visible(c, c == 3)
    keep = [m["viewpoint"] + 1 for m in win.markers() if 3 in m["categories"]]
    drop = [m["viewpoint"] + 1 for m in win.markers() if 3 not in m["categories"]]
    assert keep and drop
    out = tmp_path / "three.pdf"
    win.export_report(out)
    text = _pdf_text(out)
    got = sorted(int(n) for n in re.findall(r"Viewpoint (\d+) — ", text))
    assert got == keep
    flat = " ".join(text.split())
    assert f"{len(keep)} of {len(win.markers())} viewpoints: those of the categories shown " \
           f"(3 {win.doc.categories[3].name})" in flat
    for c in win.doc.categories:                 # nothing ticked: a report that says so
        win.set_category_visible(c, False)
    win.export_report(tmp_path / "none.pdf")
    flat = " ".join(_pdf_text(tmp_path / "none.pdf").split())
    assert "every category is unticked" in flat and "Viewpoint 1 at" not in flat


def test_a_long_report_is_asked_about_first(win, tmp_path, monkeypatch):
    from PySide6.QtWidgets import QFileDialog, QMessageBox
    from app import report
    asked, saved = [], []

    def exec_(box):
        asked.append(box.text())
        choice = answers.pop(0)
        for b in box.buttons():
            if (choice == "make") == (box.buttonRole(b) == QMessageBox.ButtonRole.AcceptRole):
                b.click()
                return 0
    monkeypatch.setattr(QMessageBox, "exec", exec_)
    monkeypatch.setattr(QFileDialog, "getSaveFileName",
                        lambda *a, **k: (saved.append(1), (str(tmp_path / "r.pdf"), ""))[1])
    monkeypatch.setattr(report, "CONFIRM_VIEWPOINTS", 5)
    win.window.quiet = False
    try:
        answers = ["cancel", "make"]
        win.window.ask_export("report")
        assert len(asked) == 1 and not saved              # cancelled: no file dialog
        assert f"{len(win.markers())} viewpoints" in asked[0] and "untick" in asked[0]
        win.window.ask_export("report")
        win.wait()
        assert len(asked) == 2 and saved and (tmp_path / "r.pdf").exists()
        for c in list(win.doc.categories)[1:]:           # narrowed below the limit: no question
            win.set_category_visible(c, False)
        monkeypatch.setattr(report, "CONFIRM_VIEWPOINTS", int(win.doc.categories_shown().sum()))
        win.window.ask_export("report")
        win.wait()
        assert len(asked) == 2 and len(saved) == 2
    finally:
        win.window.quiet = True


def test_an_export_over_an_input_is_refused(sample_copy, tmp_path, qtbot):
    from app.automation import open_window
    log = sample_copy / "walk.dat"
    before = log.read_bytes()
    w = open_window(sample_copy)
    try:
        w.window.quiet = False
        w.window.export("csv", str(log))
        box = w.window.findChild(QMessageBox, "errorBox")
        assert box is not None and str(log) in box.text() and "input" in box.text()
        box.close()
        w.window.quiet = True
        with pytest.raises(SimsError, match="input itself"):
            w.export("route_png", log)
        with pytest.raises(SimsError, match="photos.*(read|never written)"):
            w.export("report", sample_copy / "photos" / "report.pdf")
        with pytest.raises(SimsError, match="photos.*(read|never written)"):
            w.export("tagged", sample_copy / "photos")
        assert log.read_bytes() == before
        assert sorted(os.listdir(sample_copy / "photos")) == sorted(os.listdir(PHOTOS))
    finally:
        w.close()


def test_the_walks_reference_and_calibration_are_inputs_of_every_export(sample_copy,
                                                                         tmp_path, qtbot):
    """The reference annotations the window loaded by itself and the magnetometer
    calibration in use are the walk's files too: no export, no session lands on them, nor
    the composite's placements beside a PNG named like the calibration."""
    from app.automation import open_window
    from sims_core import sim
    from sims_core.cli.main import main
    spin = tmp_path / "spin"
    sim.simulate(str(spin), sim.SimOptions(seed=3, laps=1, photos=False,
                                           calibration_spin=True))
    cal = tmp_path / "cal3.json"
    assert main(["magcal", str(spin / "mag_calibration.dat"), "-o", str(cal)]) == 0
    ref = sample_copy / "reference.txt"
    keep = {p: p.read_bytes() for p in (ref, cal)}
    w = open_window(sample_copy, photos=str(sample_copy / "photos"))
    try:
        assert w.doc.reference_path == str(ref)
        w.set_setting("mag_calibration", str(cal))
        for kind in ("csv", "route_png", "report"):
            with pytest.raises(SimsError, match="input itself"):
                w.export(kind, ref)
        with pytest.raises(SimsError, match="input itself"):
            w.save_session(ref)
        w.select_viewpoint(0)
        with pytest.raises(SimsError, match="cal3.json"):
            w.export("composite_png", tmp_path / "cal3.png")
        assert not (tmp_path / "cal3.png").exists()
        assert {p: p.read_bytes() for p in keep} == keep
    finally:
        w.close()


def test_grab_writes_a_screenshot(win, tmp_path):
    out = tmp_path / "shot.png"
    win.select_viewpoint(0)
    win.grab(out)
    img = QImage(str(out))
    assert img.width() >= 800 and img.height() >= 500


def test_a_setting_the_walk_refuses_is_taken_back(win, tmp_path):
    """A missing magnetometer calibration: the recompute fails, the message says so, and
    the setting is not left in force (the next walk would fail to open with it)."""
    before = win.doc.settings
    n = win.doc.undo_stack.index()
    with pytest.raises(SimsError, match="taken back"):
        win.set_setting("mag_calibration", str(tmp_path / "gone.json"))
    assert win.doc.settings == before and win.doc.undo_stack.index() == n
    win.open(SAMPLE, PHOTOS)                        # another walk opens as ever
    assert win.process_json()["step_count"] > 0


def test_the_clock_offset_setting_refuses_what_matching_cannot_use():
    from sims_core.settings import Settings
    with pytest.raises(SimsError, match=r"photo_offset_s=5e\+11 s is out of range"):
        Settings().with_assignments(["photo_offset_s=5e11"])
    assert Settings().with_assignments(["photo_offset_s=3e11"]).photo_offset_s == 3e11


def test_many_failed_tagged_copies_are_one_message(win, tmp_path):
    """Twelve copies refused (a file of that name is already there), the others written:
    one message listing them, not one box per photo."""
    out = tmp_path / "tagged"
    out.mkdir()
    taken = sorted(os.listdir(PHOTOS))[2:14]
    for n in taken:
        (out / n).write_bytes(b"an earlier copy")
    before = len(win.window.messages)
    try:
        win.export("tagged", out)
    except SimsError:
        pass
    new = win.window.messages[before:]
    assert len(new) == 1 and new[0].startswith("12 tagged copies failed:")
    assert "… and 2 more" in new[0]
    assert all((out / n).read_bytes() == b"an earlier copy" for n in taken)
