"""The library in the window (issue 25): Import drive… (menu, first-run page, a drive
dropped), the chooser of several walks, the library's list with search, sessions that
refer to the library's copy, and Locate… for a session whose files moved."""
import os
import shutil

import pytest
from PySide6.QtCore import QMimeData, QPointF, Qt, QUrl
from PySide6.QtGui import QDropEvent

from sims_core.errors import SimsError


from tests.core.test_library import drive  # noqa: E402,F401  (the rig's drive, as it comes)


def _blank(qtbot):
    from app.automation import open_window
    w = open_window(None, show=True)
    qtbot.waitExposed(w.window)
    return w


def test_import_then_open_from_the_library_with_the_drive_gone(qtbot, drive, tmp_path):
    w = _blank(qtbot)
    try:
        paths = w.import_drive(drive)
        assert len(paths) == 1 and paths[0].startswith(os.environ["SIMS_LIBRARY"])
        (entry,) = w.library()
        assert entry["path"] == paths[0] and entry["date"] == "2011-08-14 22:43"
        assert entry["photos"] == 31 and entry["duration_s"] == pytest.approx(296.9, abs=0.1)
        assert w.import_drive(drive) == paths and len(w.library()) == 1     # recognised
        dlg = w.window.show_library()
        assert dlg.table.rowCount() == 1 and dlg.table.item(0, 0).text() == "2011-08-14 22:43"
        assert not dlg.table.item(0, 0).icon().isNull()                      # thumbnail
        dlg.search.setText("2019")
        assert dlg.visible_walks() == []
        dlg.search.setText("08-14")
        assert len(dlg.visible_walks()) == 1
        dlg.table.selectRow(0)
        qtbot.keyClick(dlg.table, Qt.Key.Key_Return)
        w.wait()
        assert w.doc.log_path == os.path.join(paths[0], "walk.dat")
        assert w.doc.photos_dir == os.path.join(paths[0], "photos") and w.doc.match.matched == 30
        assert w.window.windowTitle() == "SIMS — walk of 2011-08-14 22:43"   # not the folder
        from app import report
        assert report.record_name(w.doc) == "walk-2011-08-14.pdf"
        w.set_record("site", "Depot 4")
        assert w.library()[0]["site"] == "Depot 4"
        s = w.save_session(tmp_path / "depot.sims.json")
    finally:
        w.close()
    shutil.rmtree(drive)                            # the drive unplugged
    from app.automation import open_window
    w2 = open_window(s)
    try:
        assert w2.doc.log_path == os.path.join(paths[0], "walk.dat") and w2.doc.match.matched == 30
        assert w2.record()["site"] == "Depot 4"
    finally:
        w2.close()


def test_several_walks_on_a_drive_are_chosen_by_date_duration_and_photos(qtbot, tmp_path):
    from sims_core.cli.main import main
    d = tmp_path / "drive"
    for k, hour in enumerate((9, 11)):
        out = tmp_path / f"sim{k}"
        assert main(["simulate", str(out), "--seed", str(3 + k), "--laps", "1", "--rig-start",
                     f"2026-03-02T{hour:02d}:00:00", "--photo-size", "160x120"]) == 0
        os.makedirs(d / "DCIM", exist_ok=True)
        shutil.copy(out / "walk.dat", d / f"walk_{hour:02d}00.dat")
        shutil.copytree(out / "photos", d / "DCIM" / f"10{k}CAM")
    w = _blank(qtbot)
    try:
        shown = []

        def choose(cands):
            shown.extend(c.describe() for c in cands)
            return [c for c in cands if "walk_1100" in c.log]
        got = []
        w._call(w.window.importer.start, str(d), choose, False, got.extend)
        assert len(shown) == 2 and all(" · " in t and "photos" in t for t in shown)
        assert any(t.startswith("2026-03-02 09:00") for t in shown)
        assert len(got) == 1 and [e["date"][:13] for e in w.library()] == ["2026-03-02 11"]
        # the real chooser lists the same rows, all ticked
        from app.library import Chooser
        from sims_core import library
        dlg = Chooser(library.survey(str(d)), str(d), w.window)
        assert dlg.list.count() == 2 and len(dlg.chosen()) == 2
        dlg.list.item(0).setCheckState(Qt.CheckState.Unchecked)
        assert len(dlg.chosen()) == 1
    finally:
        w.close()


def test_a_drive_dropped_on_the_window_is_imported(qtbot, drive, monkeypatch):
    w = _blank(qtbot)
    try:
        real = os.path.ismount
        monkeypatch.setattr(os.path, "ismount", lambda p: os.path.abspath(p) == str(drive)
                            or real(p))
        mime = QMimeData()
        mime.setUrls([QUrl.fromLocalFile(str(drive))])
        ev = QDropEvent(QPointF(200, 200), Qt.DropAction.CopyAction, mime,
                        Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier)
        w.window.dropEvent(ev)
        w.wait()
        (entry,) = w.library()
        assert w.doc.log_path == os.path.join(entry["path"], "walk.dat")    # and opened
    finally:
        w.close()


def test_a_session_whose_walk_moved_offers_locate(qtbot, drive, tmp_path):
    from app.automation import open_window
    w = open_window(drive)
    try:
        os.makedirs(tmp_path / "sessions")
        s = w.save_session(tmp_path / "sessions" / "s.sims.json")
    finally:
        w.close()
    moved = tmp_path / "moved"
    shutil.move(str(drive), str(moved))
    w = _blank(qtbot)
    try:
        asked = []

        def locate(what, path):
            asked.append((what, path))
            return str(moved / "walk.dat")
        w._call(w.window.open_session, s, None, locate)
        assert asked == [("walk log", str(drive / "walk.dat"))]
        assert w.doc.log_path == str(moved / "walk.dat")
        assert w.doc.photos_dir == str(moved / "DCIM" / "100SAMSG") and w.doc.match.matched == 30
        # another log than the one saved is refused, by its checksum
        other = tmp_path / "other.dat"
        data = bytearray(open(moved / "walk.dat", "rb").read())
        other.write_bytes(bytes(data[:-34 * 10]))
        shutil.move(str(moved), str(tmp_path / "gone"))
        with pytest.raises(SimsError, match="saved for another walk log"):
            w._call(w.window.open_session, s, None, lambda what, p: str(other))
        # Cancel: the message names the missing file
        with pytest.raises(SimsError, match="walk log .* is missing"):
            w._call(w.window.open_session, s, None, lambda what, p: None)
    finally:
        w.close()


def test_a_read_only_library_is_a_message_in_the_window(qtbot, drive, tmp_path, monkeypatch):
    import subprocess
    ro = tmp_path / "ro"
    ro.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "ro,size=1m", "tmpfs", str(ro)],
                      capture_output=True).returncode:
        pytest.skip("cannot mount a read-only filesystem here (not root)")
    try:
        monkeypatch.setenv("SIMS_LIBRARY", str(ro))
        w = _blank(qtbot)
        try:
            with pytest.raises(SimsError, match="cannot write there \\(read-only\\)"):
                w.import_drive(drive)
            assert w.library() == []
        finally:
            w.close()
    finally:
        subprocess.run(["umount", str(ro)])


def test_cancel_mid_import_keeps_no_half_walk_and_the_next_import_resumes(qtbot, drive,
                                                                         monkeypatch):
    """Cancel in the import's progress dialog, with some of the drive's files copied: the
    library lists nothing, what was copied waits in its partial folder, the status bar says
    how to resume, and importing the drive again finishes the walk without copying those
    files a second time."""
    import threading
    from sims_core import library as core
    real = core._copy
    copied, gate, reached = [], threading.Event(), threading.Event()

    def held(src, dst, check=None, done_bytes=None):
        if len(copied) == 4:                  # four files in: wait for the user's Cancel
            reached.set()
            gate.wait(30)
        out = real(src, dst, check, done_bytes)
        copied.append(os.path.basename(dst))
        return out
    monkeypatch.setattr(core, "_copy", held)
    w = _blank(qtbot)
    try:
        mw = w.window
        mw.quiet = False
        mw.importer.start(drive, open_after=False)
        qtbot.waitUntil(reached.is_set, timeout=30_000)
        qtbot.waitUntil(lambda: mw.progress is not None, timeout=30_000)
        assert mw.progress.windowTitle() == "SIMS — importing"
        from PySide6.QtWidgets import QPushButton
        mw.progress.findChild(QPushButton).click()    # the dialog's Cancel button
        gate.set()
        qtbot.waitUntil(lambda: "Import cancelled" in mw.statusBar().currentMessage(),
                        timeout=30_000)
        mw.quiet = True
        w.wait()
        assert w.library() == []
        lib = os.environ["SIMS_LIBRARY"]
        partial = [n for n in os.listdir(lib) if n.startswith(".partial-")]
        assert len(partial) == 1
        first = list(copied)
        assert len(first) >= 4
        del copied[:]
        paths = w.import_drive(drive)
        assert len(paths) == 1 and len(w.library()) == 1
        assert not [n for n in os.listdir(lib) if n.startswith(".partial-")]
        assert not set(first) & set(copied)               # resumed, not copied again
    finally:
        w.close()
