"""Photos ▸ Clock offset (issue 25): "this photo was taken at …" with a preview of which
photos then match, applied as one undoable step."""
import pytest
from PySide6.QtWidgets import QDialog


@pytest.fixture
def dlg(win):
    d = win.window.ask_offset()
    yield d
    if d.isVisible():
        d.reject()


def test_it_starts_at_the_photo_that_matched_nothing(win, dlg):
    assert dlg.current_photo().name == "SAM_0001.JPG"          # taken with the rig off
    assert "rig clock not set; times from the camera" in dlg.findChild(
        type(dlg.preview), "clockNow").text()
    assert not dlg.at_time.isEnabled()           # no wall-clock time for an unset rig clock


def test_the_preview_says_what_then_matches_and_ok_is_undoable(win, dlg):
    m = win.doc.match
    r, photo = m.pairs[4]
    dlg.photo.setCurrentIndex([p.name for p in dlg.photos].index(photo.name))
    dlg.snapshot.setCurrentIndex(dlg.snaps.index(int(r)))
    off = dlg.offset()
    # the snapshot it matched: the offset within the pair's residual of the estimate
    assert off == pytest.approx(m.offset_s, abs=1.0)      # EXIF times are whole seconds
    assert "30 of 31 photos" in dlg.preview.text() and "SAM_0001.JPG" in dlg.preview.text()
    # what the offset means first (the walk's date), its raw value only in the details
    main, _, details = dlg.preview.text().partition("Details:")
    assert "the walk then runs 2011-08-14 22:4" in main and "camera − rig" not in main
    assert details.strip().startswith("camera − rig = ")
    # a wrong snapshot: the preview says how few then match
    dlg.snapshot.setCurrentIndex((dlg.snaps.index(int(r)) + 7) % len(dlg.snaps))
    wrong = int(dlg.preview.text().split("<b>")[1].split(" of")[0])
    assert wrong < 30
    dlg.snapshot.setCurrentIndex(dlg.snaps.index(int(r)))
    dlg.accept()
    win.wait()
    assert win.settings()["photo_offset_s"] == pytest.approx(off)
    assert win.doc.match.method == "manual" and win.doc.match.matched == 30
    win.undo()
    assert win.settings()["photo_offset_s"] == "auto"


def test_typed_seconds_and_estimate_again(win, dlg):
    dlg.seconds.setText("12.5")
    dlg.seconds.textEdited.emit("12.5")
    assert dlg.offset() == 12.5 and "0 of 31 photos" in dlg.preview.text()
    dlg.seconds.setText("x")
    dlg.seconds.textEdited.emit("x")
    assert dlg.offset() is None and not dlg.ok.isEnabled()
    dlg.auto.click()
    win.wait()
    assert dlg.result() == QDialog.DialogCode.Accepted and win.settings()["photo_offset_s"] == "auto"


def test_with_the_rig_clock_set_a_photo_is_given_its_time(qtbot, tmp_path):
    """The rig's clock set, the camera's two minutes fast: "this photo was taken at" its
    snapshot's wall-clock time gives the offset, and every photo then matches."""
    from app.automation import open_window
    from sims_core.cli.main import main
    from sims_core.photos.photowalk import rig_datetime
    out = tmp_path / "walk"
    assert main(["simulate", str(out), "--seed", "5", "--laps", "1", "--rig-start",
                 "2026-03-02T09:00:00", "--camera-offset", "120", "--photo-size",
                 "160x120"]) == 0
    w = open_window(out)
    try:
        w.set_setting("photo_offset_s", 0)            # the camera's clock taken as right
        assert w.doc.match.matched == 0
        dlg = w.window.ask_offset()
        assert dlg.at_time.isEnabled()
        r, photo = next((int(r), p) for r, p in zip(w.doc.walk.snapshot_idx, dlg.photos[1:]))
        dlg.photo.setCurrentIndex(dlg.photos.index(photo))
        dlg.at_time.setChecked(True)
        t = rig_datetime(int(w.doc.walk.records["timestamp"][r]))
        from PySide6.QtCore import QDateTime
        dlg.when.setDateTime(QDateTime(t.year, t.month, t.day, t.hour, t.minute, t.second))
        assert dlg.offset() == pytest.approx(120, abs=1.5)
        n = len(dlg.photos)
        assert f"of {n} photos" in dlg.preview.text()
        dlg.accept()
        w.wait()
        assert w.doc.match.matched >= n - 1
    finally:
        w.close()


def test_a_sessions_offset_is_said_to_be_the_sessions_not_one_given(win, tmp_path):
    """An estimated offset a session pinned reads as the session's when it opens again,
    not as one set by hand; one set by hand reads as such, once."""
    from app.automation import open_window
    path = str(tmp_path / "s.sims.json")
    win.save_session(path)
    again = open_window(path)
    try:
        row = [r for r in again.window.problems.rows() if r[0] == "clock"][0]
        assert row[2].endswith("the offset is the one the session was saved with")
        assert "by hand" not in row[2] and row[2].count("offset") == 1
        assert again.window.problems.summary.text().startswith("1 item")   # SAM_0001 only
        again.set_setting("photo_offset_s", again.doc.match.offset_s + 0.25)
        row = [r for r in again.window.problems.rows() if r[0] == "clock"][0]
        assert row[2].endswith("the offset was set by hand (Photos ▸ Clock offset)")
    finally:
        again.close()
