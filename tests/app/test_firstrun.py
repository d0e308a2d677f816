"""The window with no walk: the welcome page's three ways in (pytest-qt, real clicks)."""
from __future__ import annotations

import os
import subprocess
import time

import pytest
from PySide6.QtCore import Qt

from tests.conftest import SAMPLE, SIMS


@pytest.fixture
def blank(qtbot):
    """The window as `sims gui` opens it with no path, shown (offscreen)."""
    from app.automation import open_window
    w = open_window(None, show=True)
    qtbot.waitExposed(w.window)
    w.wait()
    yield w
    w.close()


def page(w):
    return w.window.welcome


def click(qtbot, w, key):
    b = page(w).buttons[key]
    assert b.isVisible()
    qtbot.mouseClick(b, Qt.MouseButton.LeftButton)
    w.wait()


def test_with_no_walk_the_page_offers_three_choices_each_explained(blank):
    p = page(blank)
    assert p.isVisible() and blank.doc.walk is None
    assert set(p.buttons) == {"usb", "sample", "live"}
    for b in p.buttons.values():
        assert b.isVisible() and b.text() and b.description().endswith(".")
        assert b.description().count(". ") == 0        # one sentence each
    # it covers the empty route view, not the docks
    assert p.parentWidget() is blank.window.route
    assert p.geometry() == blank.window.route.rect()


def test_the_sample_choice_opens_the_sample_walk_with_its_photos_and_the_page_goes(qtbot,
                                                                                 blank):
    click(qtbot, blank, "sample")
    assert blank.doc.log_path == os.path.join(SAMPLE, "walk.dat")
    assert blank.doc.photos_dir == os.path.join(SAMPLE, "photos")
    assert blank.doc.match is not None and len(blank.markers()) > 0
    assert not page(blank).isVisible()
    assert blank.window.windowTitle() == "SIMS — sample_walk"


def test_the_usb_choice_imports_the_drive_into_the_library_and_opens_it(qtbot, blank,
                                                                      monkeypatch,
                                                                      sample_copy):
    from PySide6.QtWidgets import QFileDialog
    asked = []
    drive = sample_copy.parent / "USBDRIVE"
    os.makedirs(drive / "SIMS")
    os.rename(sample_copy, drive / "SIMS" / "walk1")

    def fake(parent, caption, start):
        asked.append(caption)
        return str(drive)
    monkeypatch.setattr(QFileDialog, "getExistingDirectory", staticmethod(fake))
    click(qtbot, blank, "usb")
    assert asked == ["Import the rig's drive (or a walk folder) into the library"]
    (entry,) = blank.library()
    assert blank.doc.log_path == os.path.join(entry["path"], "walk.dat")
    assert blank.doc.photos_dir == os.path.join(entry["path"], "photos")
    assert open(blank.doc.log_path, "rb").read() == \
        open(drive / "SIMS" / "walk1" / "walk.dat", "rb").read()
    assert not page(blank).isVisible()


def test_cancelling_the_folder_dialog_keeps_the_page(qtbot, blank, monkeypatch):
    from PySide6.QtWidgets import QFileDialog
    monkeypatch.setattr(QFileDialog, "getExistingDirectory",
                        staticmethod(lambda *a: ""))
    click(qtbot, blank, "usb")
    assert blank.doc.walk is None and page(blank).isVisible()


def test_the_live_choice_brings_the_connect_panel_forward(qtbot, blank):
    dock = blank.window.docks["live"]
    assert dock.visibleRegion().isEmpty()     # a tab behind Categories at first
    click(qtbot, blank, "live")
    assert dock.isVisible() and not dock.visibleRegion().isEmpty()
    assert blank.window.live_panel.connect_btn.isVisible()
    assert blank.window.docks["categories"].visibleRegion().isEmpty()
    assert "Connect" in blank.window.statusBar().currentMessage()
    assert page(blank).isVisible()           # until the stream's first records arrive


def test_a_window_opened_on_a_walk_never_shows_the_page(qtbot):
    """As `sims gui PATH` (app.main.run) does it: the walk starts opening before the first
    event is handled, and the page stays away while it opens."""
    from PySide6.QtWidgets import QApplication
    from app.window import MainWindow
    mw = MainWindow(quiet=True)
    qtbot.addWidget(mw)
    mw.show()
    mw.open_path(SAMPLE)
    QApplication.processEvents()             # the page's first look at the window
    # still opening, or (a small walk on a quick machine) already open: never the page
    assert (mw.doc.busy or mw.doc.walk is not None) and not mw.welcome.isVisible()
    qtbot.waitUntil(lambda: mw.doc.walk is not None and not mw.doc.busy, timeout=60000)
    assert not mw.welcome.isVisible()


def test_the_page_goes_when_a_walk_opens_and_comes_back_after_an_opening_that_failed(
        qtbot, blank, tmp_path):
    from sims_core.errors import SimsError
    bad = tmp_path / "walk.dat"
    bad.write_bytes(b"\0" * 4000)
    with pytest.raises(SimsError):
        blank.open(bad)
    assert blank.doc.walk is None and page(blank).isVisible()
    blank.open(SAMPLE)
    assert not page(blank).isVisible()
    with pytest.raises(SimsError):           # a failed opening keeps the walk before
        blank.open(bad)
    assert blank.doc.walk is not None and not page(blank).isVisible()


@pytest.mark.skipif(not hasattr(os, "openpty"), reason="needs pseudo-terminals")
def test_streaming_from_a_rig_goes_through_the_page_and_it_goes_with_the_first_records(
        qtbot, blank, tmp_path):
    from PySide6.QtWidgets import QApplication
    rig = subprocess.Popen([SIMS, "rig", "--pty", os.path.join(SAMPLE, "walk.dat"),
                            "--speed", "25"], stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, text=True)
    try:
        port = rig.stdout.readline().strip()
        assert page(blank).isVisible()
        blank.start_live(port, capture=str(tmp_path / "live.dat"))
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline and blank.doc.processed is None:
            QApplication.processEvents()
            time.sleep(0.02)
        assert blank.doc.processed is not None and not page(blank).isVisible()
        blank.stop_live()
        assert not page(blank).isVisible()
    finally:
        if rig.poll() is None:
            rig.terminate()
        rig.wait(10)
