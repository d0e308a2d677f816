"""The photo viewer is no dead end (issue 26): the walk's next and previous photos by key
and button, Space steps photos (never the replay behind), the file name whole."""
import os

from PySide6.QtCore import Qt


def _open(win, qtbot, k=3):
    pairs = sorted((int(r), p) for r, p in win.doc.match.pairs)
    d = win.window.composite.open_photo(pairs[k][0])
    qtbot.waitExposed(d)
    qtbot.waitUntil(lambda: d.full_size is not None, timeout=10000)
    return d, pairs


def test_keys_step_through_the_walks_photos_in_order(win, qtbot):
    d, pairs = _open(win, qtbot)
    try:
        assert d.position.text() == f"photo 4 of {len(pairs)}"
        for key, want in ((Qt.Key.Key_Right, 4), (Qt.Key.Key_PageDown, 5),
                          (Qt.Key.Key_Space, 6), (Qt.Key.Key_Left, 5),
                          (Qt.Key.Key_PageUp, 4), (Qt.Key.Key_Backspace, 3)):
            qtbot.keyClick(d, key)
            assert d.record == pairs[want][0], key
            assert d.windowTitle() == f"SIMS — {pairs[want][1].name}"
            assert d.readings["Record"] == str(pairs[want][0])
        qtbot.waitUntil(lambda: d.full_size is not None, timeout=10000)
        assert d.photo.name == pairs[3][1].name
        qtbot.keyClick(d, Qt.Key.Key_End)
        assert d.record == pairs[-1][0] and not d.buttons["next"].isEnabled()
        qtbot.keyClick(d, Qt.Key.Key_Right)                    # the last stays the last
        assert d.record == pairs[-1][0]
        qtbot.keyClick(d, Qt.Key.Key_Home)
        assert d.record == pairs[0][0] and not d.buttons["previous"].isEnabled()
        qtbot.mouseClick(d.buttons["next"], Qt.MouseButton.LeftButton)
        assert d.record == pairs[1][0]
    finally:
        d.close()


def test_space_in_the_viewer_never_reaches_the_replay(win, qtbot):
    d, _pairs = _open(win, qtbot)
    try:
        win.window.replay.setFocus()           # the replay had the focus before
        d.activateWindow()
        qtbot.keyClick(d, Qt.Key.Key_Space)
        assert not win.window.replay._timer.isActive() and win.doc.replay_t is None
        assert d.index == 4
    finally:
        d.close()


def test_the_file_is_named_whole(win, qtbot):
    d, pairs = _open(win, qtbot)
    try:
        table = d.table
        rows = {table.item(i, 0).text(): table.item(i, 1) for i in range(table.rowCount())}
        assert rows["File"].text() == pairs[3][1].name          # the name, not a cut path
        assert rows["Folder"].text() == pairs[3][1].path.rsplit("/", 1)[0]
        assert rows["Folder"].toolTip() == rows["Folder"].text()
        assert d.readings["File"] == pairs[3][1].path
    finally:
        d.close()


def test_a_problems_row_goes_where_it_is_put_right(win, qtbot):
    """Double-click (Enter) on an unmatched photo opens the clock dialog at that photo; the
    summary counts in words ("1 item to check")."""
    panel = win.window.problems
    assert panel.summary.text() == "1 item to check"
    rows = [r[0] for r in panel.rows()]
    k = rows.index("unmatched photo")
    item = panel.tree.topLevelItem(k)
    panel.tree.itemActivated.emit(item, 0)
    dlg = win.window.clock_dialog
    try:
        assert dlg.isVisible() and dlg.current_photo().name == "SAM_0001.JPG"
    finally:
        dlg.reject()


def test_arrow_keys_on_the_route_step_through_the_viewpoints(win, qtbot):
    plot = win.window.route.plot
    plot.setFocus()
    qtbot.waitUntil(plot.hasFocus, timeout=30000)
    assert plot.accessibleName() == "Route"
    qtbot.keyClick(plot, Qt.Key.Key_Home)
    assert win.doc.selected == 0
    qtbot.keyClick(plot, Qt.Key.Key_Right)
    qtbot.keyClick(plot, Qt.Key.Key_Down)
    assert win.doc.selected == 2
    qtbot.keyClick(plot, Qt.Key.Key_Left)
    assert win.doc.selected == 1
    qtbot.keyClick(plot, Qt.Key.Key_End)
    assert win.doc.selected == len(win.markers()) - 1
    for c in win.doc.categories:                             # only those shown
        win.set_category_visible(c, c != 1)
    shown = [m["viewpoint"] for m in win.markers() if m["visible"]]
    assert 0 < len(shown) < len(win.markers())
    qtbot.keyClick(plot, Qt.Key.Key_Home)
    assert win.doc.selected == shown[0]
    qtbot.keyClick(plot, Qt.Key.Key_Right)
    assert win.doc.selected == shown[1]


def test_reset_layout_puts_every_panel_back(win, qtbot):
    w = win.window
    w.docks["problems"].hide()
    w.docks["record"].setFloating(True)
    w.a_reset_layout.trigger()
    assert w.docks["problems"].isVisible() and not w.docks["record"].isFloating()
    assert "resetLayout" in [a.objectName() for a in next(
        a.menu() for a in w.menuBar().actions() if a.text() == "&View").actions()]


def test_the_toolbars_undo_keeps_its_width(win, qtbot):
    """Undo and Redo on the toolbar keep their words (the toolbar does not jump); what they
    would undo is in the tooltip."""
    from PySide6.QtWidgets import QToolBar
    tb = win.window.findChild(QToolBar, "mainToolbar")
    button = tb.widgetForAction(win.window.tb_undo)
    w0 = button.width()
    win.set_record("site", "A very long site name that would widen a button a lot")
    win.wait()
    assert button.text() == "Undo" and button.width() == w0
    assert "site" in win.window.tb_undo.toolTip() and button.isEnabled()
    win.window.tb_undo.trigger()
    assert win.record()["site"] == "" and win.window.tb_redo.isEnabled()


def test_the_handbook_opens_inside_the_app_with_its_pictures(win, qtbot):
    w = win.window
    hb = w.show_handbook()
    qtbot.waitExposed(hb)
    doc = hb.view.document()
    text = doc.toPlainText()
    assert "A tour of the window" in text and "Import a USB drive" in text
    assert "For developers" not in text                # the user's part
    # its screenshots are the shipped files, and they load
    import re
    shots = re.findall(r"\]\((file://[^)]+\.png)\)", hb.md)
    assert len(shots) >= 10
    from PySide6.QtCore import QUrl
    for url in shots:
        path = QUrl(url).toLocalFile()
        assert os.path.isfile(path) and "/screenshots/" in path
    img = doc.resource(doc.ResourceType.ImageResource.value, QUrl(shots[0]))
    assert img is not None and not img.isNull()
    # contents go to a section; search finds text
    k = [t for _l, t in hb.sections].index("Save the session")
    hb.contents.setCurrentRow(k)
    assert hb.view.textCursor().selectedText() == "Save the session"
    hb.search.setText("Locate")
    assert hb.find_next() and hb.view.textCursor().selectedText() == "Locate"
    # a link to one of the project's documents opens it in the handbook; Back returns
    docs = re.findall(r"\]\((file://[^)]+/docs/[^)]+\.md)\)", hb.md)
    assert docs and all(os.path.isfile(QUrl(u).toLocalFile()) for u in docs)
    assert "](docs/" not in hb.md                      # no link left that leads nowhere
    hb.view.setSource(QUrl(docs[0]))
    assert "Correcting the route" in hb.view.document().toPlainText()
    assert hb.back.isEnabled()
    hb.back.click()
    assert "A tour of the window" in hb.view.document().toPlainText()
    hb.close()


def test_the_handbook_of_an_installed_sims_names_the_documents_it_does_not_ship(
        monkeypatch, tmp_path):
    from app import handbook
    monkeypatch.setattr(handbook, "DOCS", str(tmp_path))      # no docs/ beside the package
    md = handbook.guide_markdown()
    assert "](docs/" not in md and "/docs/" not in md
    assert "docs/route-correction.md in SIMS's source" in md or \
        "(in SIMS's source)" in md
