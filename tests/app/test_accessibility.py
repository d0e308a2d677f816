"""Keyboard and screen readers (issue 26): every interactive control has an accessible
name, in every dock and dialog; Tab reaches only what is on the screen."""
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QApplication

from app import a11y


def _unnamed(root):
    return [a11y.describe(w) for w in a11y.unnamed(root)]


def test_every_control_of_every_dock_has_a_name(win):
    win.select_viewpoint(2)
    w = win.window
    for key, dock in w.docks.items():
        dock.show()
        dock.raise_()
        win.wait()
        assert _unnamed(w) == [], key
    # the names say what the control is for
    names = {x.accessibleName() for x in w.findChildren(type(w.route.plot))}
    assert "Route" in names
    cat = w.categories.rows[1]
    assert (cat.check.accessibleName(), cat.name.accessibleName(),
            cat.colour.accessibleName()) == ("Show category 1", "Name of category 1",
                                             "Colour of category 1")
    spin = w.calibration["steps"].widget("leg_threshold")
    assert spin.accessibleName() == "leg threshold" and "rest" in spin.accessibleDescription()


def test_the_dialogs_name_their_controls_too(win, qtbot):
    w = win.window
    for open_it in (w.show_library, w.ask_offset,
                    lambda: w.composite.open_photo(int(win.doc.match.pairs[0][0]))):
        dlg = open_it()
        try:
            assert _unnamed(dlg) == [], type(dlg).__name__
        finally:
            dlg.reject()


def test_tab_reaches_only_what_is_on_the_screen(win, qtbot):
    w = win.window
    w.route.plot.setFocus()
    qtbot.waitUntil(w.route.plot.hasFocus, timeout=30000)
    seen = []
    for _ in range(80):
        qtbot.keyClick(QApplication.focusWidget() or w, Qt.Key.Key_Tab)
        f = QApplication.focusWidget()
        assert f is not None and f.isVisible() and not w._behind_a_tab(f), a11y.describe(f)
        seen.append(f)
    assert len(set(seen)) > 10                 # it goes round more than a handful
    live = w.live_panel
    assert not any(live.isAncestorOf(f) for f in seen)     # the Live tab is behind


def test_the_dock_tabs_say_their_whole_names(win):
    from PySide6.QtWidgets import QTabBar
    w = win.window
    w.docks["coverage"].show()               # the tab that squeezed the others
    win.wait()
    QApplication.processEvents()
    bars = [b for b in w.findChildren(QTabBar) if b.isVisible()]
    assert bars and all(b.elideMode() == Qt.TextElideMode.ElideNone for b in bars)
    assert all(b.usesScrollButtons() for b in bars)


def test_the_focused_view_is_framed(win, qtbot):
    """The route with the keyboard's focus shows a frame in the highlight colour."""
    w = win.window
    plot = w.route.plot
    w.composite.view.setFocus()
    qtbot.waitUntil(w.composite.view.hasFocus, timeout=30000)
    off = plot.grab().toImage()
    plot.setFocus()
    qtbot.waitUntil(plot.hasFocus, timeout=30000)
    plot.repaint()
    on = plot.grab().toImage()
    hl = plot.palette().highlight().color()
    edge = on.pixelColor(0, on.height() // 2)
    assert off != on and abs(edge.red() - hl.red()) + abs(edge.green() - hl.green()) \
        + abs(edge.blue() - hl.blue()) < 60
