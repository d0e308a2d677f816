"""The window streaming from the rig emulator over a real pseudo-terminal (pytest-qt)."""
from __future__ import annotations

import json
import os
import subprocess
import threading
import time

import numpy as np
import pytest

from tests.conftest import SAMPLE, SIMS

LOG = os.path.join(SAMPLE, "walk.dat")
pytestmark = pytest.mark.skipif(not hasattr(os, "openpty"), reason="needs pseudo-terminals")


@pytest.fixture
def rig():
    p = subprocess.Popen([SIMS, "rig", "--pty", LOG, "--speed", "25"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    port = p.stdout.readline().strip()
    yield port
    if p.poll() is None:
        p.terminate()
    p.wait(10)


def test_the_route_grows_while_streaming_and_equals_sims_process_at_the_end(qtbot, rig,
                                                                          tmp_path,
                                                                          monkeypatch):
    from app.document import categories
    from app.automation import open_window
    from PySide6.QtWidgets import QApplication
    computed = set()            # the threads that worked out viewpoint categories
    real = categories.marker_categories

    def spy(processed):
        if getattr(processed, "_sims_marker_cats", None) is None:
            computed.add(threading.get_ident())
        return real(processed)
    monkeypatch.setattr(categories, "marker_categories", spy)
    win = open_window(None)
    try:
        win.window.welcome.buttons["live"].click()          # the welcome page's third way in
        assert win.window.statusBar().currentMessage().startswith("Live: choose the rig's port")
        cap = tmp_path / "live.dat"
        batches, drawn = [], []
        win.doc.routeChanged.connect(lambda: batches.append(1))
        real_set = win.window.route.path.setData
        win.window.route.path.setData = lambda *a, **k: (drawn.append(1), real_set(*a, **k))
        win.start_live(rig, capture=str(cap))
        assert win.window.statusBar().currentMessage() == ""   # connected: the hint goes
        seen = []
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            QApplication.processEvents()
            st = win.live_stats()
            steps = len(win.doc.processed.route.steps) if win.doc.processed else 0
            seen.append((st["records"], steps, len(win.markers())))
            if cap.exists() and cap.stat().st_size >= os.path.getsize(LOG):
                break
            time.sleep(0.05)
        assert st["connected"] and st["records"] > 0 and st["skipped_bytes"] == 0
        # the coverage guide shows the snapshots since the last step, and the camera now
        def guide_is_current():     # the guide redraws half a batch after the route
            cov = win.window.coverage.coverage
            rec = win.doc.walk.records
            start = int(win.doc.processed.route.steps.idx[-1]) + 1
            return cov is not None and [f.record for f in cov.shots] == [
                int(i) + start for i in np.flatnonzero(rec["snapshot"][start:].any(axis=1))]
        qtbot.waitUntil(guide_is_current, timeout=30000)
        cov = win.window.coverage.coverage
        assert cov.now is not None and win.window.docks["coverage"].isVisibleTo(win.window)
        # a batch that brings no step leaves the path as drawn (the same route again),
        # and what is drawn is the route so far
        assert drawn and batches
        n = len(drawn)
        win.doc.live_update(win.doc.processed, win.doc.log_path)
        assert len(drawn) == n
        px, py = win.window.route.path.getData()
        xs, ys = win.doc.route_xy()
        assert np.array_equal(px, xs) and np.array_equal(py, ys)
        # the route grew: several distinct sizes were shown, and markers appeared on the way
        assert len({s for _, s, _ in seen}) >= 4
        assert any(m > 0 for _, _, m in seen[: len(seen) // 2 + 1])
        # the viewpoints' categories came with each route from the reader's thread
        assert computed and threading.get_ident() not in computed
        win.stop_live()
        assert win.doc.live is None and win.doc.log_path == str(cap)
        assert cap.read_bytes() == open(LOG, "rb").read()
        out = subprocess.run([SIMS, "process", str(cap)], capture_output=True, text=True,
                             check=True).stdout
        want = json.loads(out)
        got = win.process_json()
        assert got["step_count"] == want["step_count"] and got["records"] == want["records"]
        assert got["steps"] == want["steps"] and got["loop_closure"] == want["loop_closure"]
    finally:
        win.close()


def test_a_wrong_port_or_an_existing_capture_is_a_message_not_a_crash(qtbot, tmp_path):
    from app.automation import open_window
    from sims_core.errors import SimsError
    win = open_window(None)
    try:
        with pytest.raises(SimsError, match="no such port"):
            win.start_live("/dev/does-not-exist", capture=str(tmp_path / "c.dat"))
        assert win.doc.live is None and not (tmp_path / "c.dat").exists()
        old = tmp_path / "old.dat"
        old.write_bytes(b"an earlier walk")
        with pytest.raises(SimsError, match="already exists"):
            win.start_live("loop://", capture=str(old))
        assert old.read_bytes() == b"an earlier walk"
        assert win.live_stats()["connected"] is False
    finally:
        win.close()


def test_closing_the_window_while_streaming_stops_the_reader_and_keeps_the_capture(qtbot, rig,
                                                                                 tmp_path):
    import threading
    from app.automation import open_window
    from PySide6.QtWidgets import QApplication
    win = open_window(None)
    cap = tmp_path / "live.dat"
    win.start_live(rig, capture=str(cap))
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and win.live_stats()["records"] < 200:
        QApplication.processEvents()
        time.sleep(0.05)
    assert win.live_stats()["records"] >= 200
    win.close()
    assert not any(t.name == "sims-live" and t.is_alive() for t in threading.enumerate())
    got = cap.read_bytes()
    assert len(got) > 0 and open(LOG, "rb").read().startswith(got)


def test_the_heading_plots_continue_each_method_while_streaming(qtbot, rig, tmp_path):
    """While the rig streams, each shown method's heading is continued over the new records
    only (the filters are causal), and equals the whole series of the walk so far."""
    from app.automation import open_window
    from PySide6.QtWidgets import QApplication
    from sims_core.processing import heading as core_heading
    from sims_core.processing.walk import Walk
    from sims_core.settings import preset
    win = open_window(None, show=True)
    # a fixed gyro offset: with gyro_bias=auto (the default) the bias depends on the whole
    # walk so far, and every series is recomputed instead of continued
    win.doc.settings = preset("thesis")
    try:
        v = win.window.headings
        win.window.docks["headings"].raise_()
        v.set_method_shown("gyro", True)
        win.start_live(rig, capture=str(tmp_path / "live.dat"))
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and not (
                len(v._continued) >= 3 and min(c.n for c in v._continued.values()) > 1500):
            QApplication.processEvents()
            time.sleep(0.02)
        assert {"compass", "gyro", "compass2d"} <= set(v._continued)
        s = win.doc.settings
        for m, c in list(v._continued.items()):
            n = c.n
            so_far = Walk(win.doc.walk.records[:n].copy())
            np.testing.assert_allclose(c.h[:n], core_heading.heading_series(so_far, s, m),
                                       rtol=0, atol=1e-9, err_msg=m)
            assert len(c.h) == len(c.drawn) == n
        win.stop_live()
        win.wait()
        assert v._continued == {}       # the capture opened as a walk: whole series again
    finally:
        win.close()


def _guide(qtbot):
    from app.document.model import Document
    from app.views.coverage import CoverageView
    view = CoverageView(Document())
    qtbot.addWidget(view)
    view.resize(500, 300)
    view.show()
    return view


def _cov(shot_yaws, now_yaw):
    from sims_core.live.coverage import Coverage, frame
    a = np.radians(shot_yaws if shot_yaws else [now_yaw])
    centre = float(np.degrees(np.arctan2(np.sin(a).sum(), np.cos(a).sum())) % 360)
    shots = [frame(y, 0, 0, centre, 50, 40, k, 1) for k, y in enumerate(shot_yaws)]
    return Coverage(centre, shots, frame(now_yaw, 5, 0, centre, 50, 40))


def test_the_coverage_guide_holds_the_whole_circle_and_a_swinging_camera_does_not_move_it(
        qtbot):
    """The guide's axes are redrawn only when the spot's photos move far from its centre: a
    noisy or swinging camera redrew them every batch (about 10 ms a time, 5 times a
    second in the live benchmark). Every frame stays in view, a turn along if need be."""
    view = _guide(qtbot)
    vb = view.plot.getPlotItem().vb
    view._keep_in_view(_cov([350, 10, 30], 20))
    (x0, x1), (y0, y1) = vb.viewRange()
    assert x1 - x0 >= 360 + 50 and y0 <= -90 and y1 >= 90
    first = vb.viewRange()
    rng = np.random.default_rng(3)
    for yaw in rng.uniform(0, 360, 40):           # the camera all over the place
        cov = _cov([350, 10, 30], float(yaw))
        view._keep_in_view(cov)
        c = view._in_window(cov.now)                # whole, wherever it points
        assert x0 <= c[:, 0].min() and c[:, 0].max() <= x1
    assert vb.viewRange() == first
    for yaw in rng.uniform(0, 360, 40):           # a new spot with no photo yet: still put
        view._keep_in_view(_cov([], float(yaw)))
    assert vb.viewRange() == first
    # the photographer turned round: the spot's photos now centre 180° away
    cov = _cov([170, 190, 200], 185)
    view._keep_in_view(cov)
    (a0, a1), _ = vb.viewRange()
    assert abs(((a0 + a1) / 2 - 180 + 180) % 360 - 180) <= 15
    for f in cov.shots:                           # and they are in it, side by side
        c = view._in_window(f)
        assert a0 <= c[:, 0].min() and c[:, 0].max() <= a1


def test_the_coverage_guide_sets_only_the_frames_that_changed(qtbot):
    """Ten redraws a second: a photo's frame already drawn is left as it is (an item set
    again costs the scene its bounds and a repaint), the camera's frame follows."""
    view = _guide(qtbot)
    view.doc.categories = {}
    cov = _cov([350, 10], 20)
    view.show_coverage(cov)
    calls = []
    for k, item in enumerate(view._shots + [view.now]):
        real = item.setData
        item.setData = lambda *a, k=k, real=real, **kw: (calls.append(k), real(*a, **kw))
    view.show_coverage(_cov([350, 10], 40))          # the camera moved, no new photo
    assert calls == [2]
    calls.clear()
    view.show_coverage(_cov([350, 10, 30], 35))      # a third photo: a new item for it,
    assert calls == [2]                              # the first two as they were
    assert len(view._shots) == 3 and all(s.isVisible() for s in view._shots)
    calls.clear()
    view.show_coverage(_cov([], 35))                 # a step: a new spot, no photo yet
    assert calls == [2] and not any(s.isVisible() for s in view._shots)


def test_a_growing_walks_time_axis_extends_in_growing_steps():
    """Each new range redraws every curve of the whole-walk plots: nine moves in the
    first hour of a stream, then one an hour."""
    from app.views.throttle import live_time_end
    t0 = 1000.0
    ends = [live_time_end(t0, t0 + s) - t0 for s in (0, 59.9, 60, 119, 121, 299, 301, 3599,
                                                     3600, 7300)]
    assert ends == [60, 60, 120, 120, 300, 300, 600, 3600, 7200, 10800]
    moves = {live_time_end(0.0, s) for s in np.arange(0, 3600, 0.1)}
    assert len(moves) == 9


class _LayoutRequests:
    """Counts the LayoutRequest events a widget receives."""

    def __init__(self, widget):
        from PySide6.QtCore import QEvent, QObject

        class F(QObject):
            n = 0

            def eventFilter(self, obj, ev):
                if ev.type() == QEvent.Type.LayoutRequest:
                    F.n += 1
                return False
        self.f = F()
        widget.installEventFilter(self.f)

    @property
    def n(self):
        return self.f.n


def test_text_that_changes_while_streaming_does_not_lay_the_window_out(win, qtbot):
    """The statistics, the status line, its "working…" and the plots' captions change with
    every batch of a stream: a QLabel there re-laid out the whole window each time (1,400 times a minute),
    and one that grew by a digit resized its dock and repainted everything."""
    from PySide6.QtWidgets import QApplication, QLabel
    w = win.window
    texts = [w.summary, w.signals.info, w.headings.info, w.live_panel.stats,
             w.coverage.caption]
    count = _LayoutRequests(w)
    QApplication.processEvents()
    before = count.n
    for k in range(30):
        for t in texts:
            t.setText(f"{10 ** (k % 7):,} records · {k} s ago\ncapture: /tmp/live-{k}.dat")
        w.doc.busyChanged.emit(k % 2 == 0)   # the worker's tasks: "working…" on and off
        QApplication.processEvents()
    assert count.n == before
    assert w.busy_label.text() == ""
    assert w.summary.text() == "10 records · 29 s ago\ncapture: /tmp/live-29.dat"
    assert w.summary.toolTip() == w.summary.text()        # the whole text, if cut short
    # the control: a QLabel in the same place asks for a new layout every time
    label = QLabel("0")
    w.statusBar().addWidget(label)
    QApplication.processEvents()
    before = count.n
    for k in range(30):
        label.setText(f"{10 ** (k % 7):,} records")
        QApplication.processEvents()
    assert count.n - before >= 10


def test_the_window_keeps_its_worker_threads(win, qtbot):
    """Qt ends a pool thread idle for 30 s, and starting the next task's thread waits for
    the interpreter lock while the reader is busy (86 ms once in a stream): the window's
    tasks run on threads that stay."""
    from PySide6.QtCore import QThreadPool
    got = []
    win.doc.run(lambda job: 42, done=got.append, name="a task")
    qtbot.waitUntil(lambda: got == [42], timeout=30000)
    assert QThreadPool.globalInstance().expiryTimeout() == -1


def test_a_typed_port_is_the_one_connected_and_the_panel_says_when_it_stops(win, qtbot, rig,
                                                                           tmp_path):
    """Typing the emulator's path over a listed port and pressing Connect used to connect
    to the listed port (the combo box's current item); after Disconnect the statistics
    still read "connected"."""
    from PySide6.QtCore import Qt
    panel = win.window.live_panel
    panel.port.clear()
    panel.port.addItem("/dev/ttyS0 — a built-in port", "/dev/ttyS0")
    panel.port.setCurrentIndex(0)
    panel.port.lineEdit().selectAll()
    qtbot.keyClicks(panel.port.lineEdit(), rig)          # as a user types it
    panel.capture.setText(str(tmp_path / "typed.dat"))
    qtbot.mouseClick(panel.connect_btn, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: win.doc.live is not None, timeout=20_000)
    assert win.doc.live.stats()["port"] == rig
    qtbot.waitUntil(lambda: win.live_stats()["records"] > 100, timeout=20_000)
    assert panel.stats.text().startswith("connected")
    qtbot.mouseClick(panel.disconnect_btn, Qt.MouseButton.LeftButton)
    win.wait()
    assert panel.stats.text().startswith("Not connected. Last capture:")
    assert win.doc.log_path == str(tmp_path / "typed.dat")
    # the capture is a walk now: in File ▸ Open recent
    assert str(tmp_path / "typed.dat") in [a.text() for a in win.window.recent_menu.actions()]


def test_a_captures_photos_are_chosen_once_and_come_back_with_it(win, qtbot, rig, tmp_path,
                                                                 monkeypatch):
    """After Disconnect the panel offers the capture's photos (the camera's card); chosen
    once, they come back when the capture is opened again from Open recent."""
    from PySide6.QtCore import Qt
    from PySide6.QtWidgets import QFileDialog
    panel = win.window.live_panel
    assert not panel.photos_btn.isVisibleTo(panel)
    cap = str(tmp_path / "cap.dat")
    win.start_live(rig, capture=cap)
    qtbot.waitUntil(lambda: win.live_stats()["records"] > 3000, timeout=30_000)
    assert not panel.photos_btn.isVisibleTo(panel)          # not while streaming
    qtbot.mouseClick(panel.disconnect_btn, Qt.MouseButton.LeftButton)
    win.wait()
    assert win.doc.log_path == cap and win.doc.photos_dir is None
    assert panel.photos_btn.isVisibleTo(panel)
    card = os.path.join(SAMPLE, "photos")
    monkeypatch.setattr(QFileDialog, "getExistingDirectory", lambda *a, **k: card)
    qtbot.mouseClick(panel.photos_btn, Qt.MouseButton.LeftButton)
    win.wait()
    assert win.doc.photos_dir == card
    assert len(win.process_json()["viewpoints"]) > 0
    assert not panel.photos_btn.isVisibleTo(panel)
    # another walk, then the capture again from File ▸ Open recent: its photos with it
    win.window.open_path(LOG)
    win.wait()
    assert win.doc.log_path == LOG
    action = next(a for a in win.window.recent_menu.actions() if a.text() == cap)
    action.trigger()
    win.wait()
    assert win.doc.log_path == cap and win.doc.photos_dir == card
    assert "chosen for this walk before" in win.window.statusBar().currentMessage()


@pytest.mark.parametrize("sent", [b"", b"\x00\x13 not a record \xff" * 50])
def test_a_stream_that_brings_no_record_leaves_the_walk_shown(win, qtbot, tmp_path, sent):
    """The wrong port (nothing comes, or bytes that are no record): Disconnect used to open
    the capture, fail on it ("the file is empty") and leave the window without a walk, and
    an empty capture file behind."""
    import tty
    master, slave = os.openpty()
    tty.setraw(slave)
    port = os.ttyname(slave)
    shown = win.doc.log_path
    cap = tmp_path / "wrong.dat"
    try:
        win.start_live(port, capture=str(cap))
        os.close(slave)
        if sent:
            os.write(master, sent)
            qtbot.waitUntil(lambda: win.live_stats()["bytes"] == len(sent), timeout=10_000)
        path = win.stop_live()
    finally:
        os.close(master)
    assert win.doc.log_path == shown and win.doc.walk is not None
    assert not win.window.messages or "empty" not in win.window.messages[-1]
    log = [win.window.live_panel.log.item(k).text()
           for k in range(win.window.live_panel.log.count())]
    if sent:
        assert path == str(cap) and cap.read_bytes() == sent       # every byte kept
        assert "no record in the" in log[-1] and "not opened" in log[-1]
    else:
        assert path is None and not cap.exists()
        assert "nothing came from" in log[-1]
    assert win.window.live_panel.stats.text().startswith("Not connected.")


def test_connecting_again_while_streaming_is_refused_to_the_caller(qtbot, rig, tmp_path):
    """The window refuses a second stream ("already streaming"): the automation surface
    raised nothing, as if the second had started."""
    from app.automation import open_window
    from sims_core.errors import SimsError
    win = open_window(None)
    try:
        win.start_live(rig, capture=str(tmp_path / "a.dat"))
        first = win.doc.live
        with pytest.raises(SimsError):
            win.start_live(rig, capture=str(tmp_path / "b.dat"))
        assert win.doc.live is first
    finally:
        win.close()


def test_a_setting_changed_mid_stream_reaches_the_live_route(qtbot, rig, tmp_path):
    from app.automation import open_window
    from PySide6.QtWidgets import QApplication
    win = open_window(None)
    try:
        win.start_live(rig, capture=str(tmp_path / "live.dat"))
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline and win.live_stats()["records"] < 300:
            QApplication.processEvents()
            time.sleep(0.05)
        win.set_setting("method", "gyro")
        deadline = time.monotonic() + 3
        while time.monotonic() < deadline:      # a few redraws of the stream later
            QApplication.processEvents()
            time.sleep(0.05)
        assert win.doc.processed.method == "gyro"
        assert win.doc.processed.settings.method == "gyro"
    finally:
        win.close()


def test_opening_a_walk_mid_stream_asks_first(qtbot, rig, tmp_path):
    """It was replaced by the live view within 0.1 s, silently."""
    from app.automation import open_window
    from sims_core.errors import SimsError
    win = open_window(None)
    try:
        win.start_live(rig, capture=str(tmp_path / "live.dat"))
        with pytest.raises(SimsError, match="streaming into this window; disconnect"):
            win.open(SAMPLE)
        assert win.doc.live is not None
        win.stop_live()
        win.open(SAMPLE)
        assert win.doc.name == "sample_walk"
    finally:
        win.close()



def test_the_port_list_puts_the_rig_first_and_picks_it(win):
    panel = win.window.live_panel
    panel.port.setEditText("")
    ports = [{"device": "/dev/ttyS0", "description": "n/a", "vid": None},
             {"device": "/dev/ttyUSB0", "description": "CP2102 USB to UART Bridge",
              "vid": 0x10C4}]
    panel.refresh_ports(ports)
    assert panel.port.itemText(0) == "/dev/ttyUSB0 — CP2102 USB to UART Bridge"
    assert panel.chosen_port() == "/dev/ttyUSB0"
    # nothing plugged in: no port chosen for the user (not a built-in one), and why
    panel.refresh_ports(ports[:1])
    assert panel.chosen_port() == "" and "plug the rig in" in \
        panel.port.lineEdit().placeholderText()
    # a path typed in stays
    panel.port.setEditText("/tmp/pty-of-the-emulator")
    panel.refresh_ports(ports)
    assert panel.chosen_port() == "/tmp/pty-of-the-emulator"


def test_a_silent_port_says_it_is_waiting_and_why(win, qtbot, tmp_path):
    """A port that sends nothing: "waiting for data (N s)", and after a few seconds what
    that may mean, while connected (not only after Disconnect)."""
    import os
    import pty
    master, slave = pty.openpty()
    try:
        port = os.ttyname(slave)
        panel = win.window.live_panel
        panel.connect_to(port, 115200, str(tmp_path / "silent.dat"))
        qtbot.waitUntil(lambda: win.doc.live is not None, timeout=20_000)
        qtbot.waitUntil(lambda: "waiting for data" in panel.stats.text(), timeout=10_000)
        qtbot.waitUntil(lambda: "nothing has come from" in panel.stats.text(), timeout=15_000)
        assert "is the rig on" in panel.stats.text()
        os.write(master, bytes(range(256)) * 4)          # bytes, but never a record
        qtbot.waitUntil(lambda: "but no record: the wrong baud rate" in panel.stats.text(),
                        timeout=15_000)
        panel.disconnect()
        win.wait()
    finally:
        os.close(master)
        os.close(slave)


def test_captures_go_among_the_documents_by_default():
    from app.panels.live import CAPTURES, captures_folder, default_capture
    path = default_capture()
    assert os.path.basename(os.path.dirname(path)) == CAPTURES or \
        captures_folder() == os.path.expanduser("~")
    assert os.path.basename(path).startswith("walk-live-") and path.endswith(".dat")
