"""The Live panel's help for a serial port that will not open (the dialout group)."""
from __future__ import annotations

import sys

import pytest
from PySide6.QtCore import QPoint, Qt


@pytest.fixture
def blank(qtbot):
    from app.automation import open_window
    w = open_window(None, show=True)
    qtbot.waitExposed(w.window)
    w.wait()
    yield w
    w.close()


def test_the_live_panel_links_to_the_port_help_with_the_exact_command(qtbot, blank):
    from PySide6.QtWidgets import QApplication, QDialog, QLabel
    link = blank.window.live_panel.port_help_link
    blank.window.docks["live"].raise_()
    blank.wait()
    assert link.isVisible() and "Why can't I open the port?" in link.text()
    qtbot.mouseClick(link, Qt.MouseButton.LeftButton, pos=QPoint(8, link.height() // 2))
    qtbot.waitUntil(lambda: blank.window.findChild(QDialog, "portHelp") is not None
                    and blank.window.findChild(QDialog, "portHelp").isVisible(), timeout=30000)
    box = blank.window.findChild(QDialog, "portHelp")
    text = box.findChild(QLabel, "portHelpText").text()
    if sys.platform.startswith("linux"):
        assert "sudo usermod -aG dialout $USER" in text and "log out and back in" in text
        copy = box.findChild(type(blank.window.live_panel.connect_btn), "copyCommand")
        qtbot.mouseClick(copy, Qt.MouseButton.LeftButton)
        assert QApplication.clipboard().text() == "sudo usermod -aG dialout $USER"
        assert box.isVisible()                  # copying keeps the help open
    assert "COM3" in text and "/dev/cu.usbserial-" in text
    assert not box.isModal()


def test_the_help_says_where_this_login_stands_with_the_group():
    from app.panels.port_help import help_html, status_line
    base = {"group": "dialout", "user": "ann"}
    assert "not in the dialout group yet" in status_line(dict(base, member=False,
                                                             active=False))
    assert "log out and back in" in status_line(dict(base, member=True, active=False))
    assert "already has the dialout group" in status_line(dict(base, member=True,
                                                               active=True))
    assert "root" in status_line(dict(base, member=True, active=True, root=True))
    assert status_line(None) == ""
    assert "usermod" not in help_html(None, "win32") and "COM3" in help_html(None, "win32")
