"""The photo viewer is no dead end (issue 26): the walk's next and previous photos by key
and button, Space steps photos (never the replay behind), the file name whole."""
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
