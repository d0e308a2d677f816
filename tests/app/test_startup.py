"""What the window does once shown (app.main.start): the walk given at start-up loads after
the window has painted itself, the kernels load after that walk is drawn, and background
jobs that import hold the collector paused together."""
import gc
import threading

import pytest
from PySide6.QtCore import QEvent, QObject

from app import main, qapp
from tests.app.conftest import PHOTOS
from tests.conftest import SAMPLE


class _Paints(QObject):
    def __init__(self, widget):
        super().__init__(widget)
        self.count = 0
        widget.installEventFilter(self)

    def eventFilter(self, obj, event):
        if event.type() == QEvent.Type.Paint:
            self.count += 1
        return False


@pytest.fixture(autouse=True)
def _no_jobs_left():
    """The collector is the process's: an earlier test's job still loading holds it."""
    from PySide6.QtCore import QThreadPool
    QThreadPool.globalInstance().waitForDone(30000)
    yield


@pytest.fixture
def window(qtbot, monkeypatch, tmp_path):
    monkeypatch.setenv("SIMS_PREFS", str(tmp_path / "prefs.ini"))
    qapp.application()
    from app.window import MainWindow
    w = MainWindow(quiet=True)
    qtbot.addWidget(w)
    yield w
    w.doc.cancel_open()
    from PySide6.QtCore import QThreadPool
    QThreadPool.globalInstance().waitForDone(30000)   # its jobs hold the collector paused


def test_the_walk_given_at_start_up_loads_once_the_window_has_painted(window, qtbot,
                                                                       monkeypatch):
    """A worker importing and decoding while the window paints itself for the first time
    took the interpreter lock from it at each call into Qt: 100-140 ms stalls."""
    paints = _Paints(window)
    events, warmed = [], []
    real_open = window.open_path
    monkeypatch.setattr(window, "open_path",
                        lambda *a: (events.append(("open", paints.count)), real_open(*a))[1])
    monkeypatch.setattr(window.doc, "warm_up",
                        lambda: warmed.append((window.doc.busy, window.doc.processed)))
    monkeypatch.setattr(main, "WARM_AFTER_MS", 50)
    window.show()
    main.start(window, SAMPLE, PHOTOS)
    assert events == []                         # not in the same turn as the show
    qtbot.waitUntil(lambda: bool(events), timeout=30000)
    assert events[0][1] >= 1                    # the window had painted before
    qtbot.waitUntil(lambda: bool(warmed), timeout=20000)
    busy, processed = warmed[0]
    assert not busy and processed is not None   # after the walk is in and drawn
    assert len(warmed) == 1


def test_a_hidden_window_still_opens_its_walk(window, qtbot, monkeypatch):
    """Never painted (minimised, or a platform that does not expose it): the walk opens
    after FIRST_PAINT_WAIT_MS anyway."""
    monkeypatch.setattr(window.doc, "warm_up", lambda: None)
    main.start(window, SAMPLE, PHOTOS)
    qtbot.waitUntil(lambda: window.doc.processed is not None,
                    timeout=main.FIRST_PAINT_WAIT_MS + 20000)


def test_a_start_up_path_that_cannot_open_still_warms_the_kernels(window, qtbot,
                                                                   monkeypatch, tmp_path):
    warmed = []
    monkeypatch.setattr(window.doc, "warm_up", lambda: warmed.append(1))
    monkeypatch.setattr(main, "WARM_AFTER_MS", 20)
    window.show()
    main.start(window, str(tmp_path / "no-such.dat"))
    qtbot.waitUntil(lambda: bool(warmed), timeout=30000)
    assert any("no such file" in m for m in window.messages)


def test_without_a_path_the_kernels_load_soon_after_the_window_shows(window, qtbot,
                                                                      monkeypatch):
    warmed = []
    monkeypatch.setattr(window.doc, "warm_up", lambda: warmed.append(1))
    window.show()
    main.start(window)
    qtbot.waitUntil(lambda: bool(warmed), timeout=30000)


def test_overlapping_jobs_hold_the_collector_paused_until_the_last_ends():
    """The load and the kernels' warm-up can overlap: the first to end must not switch the
    collector back on under the other; what they made is frozen out of full passes."""
    from app.document.jobs import collector_paused
    assert gc.isenabled()
    first_in, second_in, first_out = threading.Event(), threading.Event(), threading.Event()
    seen, made = [], []

    def second():
        with collector_paused():
            second_in.set()
            first_out.wait(5)
            seen.append(gc.isenabled())         # the first job has ended meanwhile
            made.append([object()])
    with collector_paused():
        first_in.set()
        t = threading.Thread(target=second)
        t.start()
        second_in.wait(5)
    first_out.set()
    t.join(5)
    assert seen == [False]
    assert gc.isenabled()
    assert gc.is_tracked(made[0]) and not any(o is made[0] for o in gc.get_objects())


def test_a_failing_job_gives_the_collector_back():
    from app.document.jobs import collector_paused
    with pytest.raises(RuntimeError):
        with collector_paused():
            raise RuntimeError("damaged")
    assert gc.isenabled()


def test_the_load_job_runs_with_the_collector_paused(monkeypatch):
    from app.document import jobs
    seen = []
    monkeypatch.setattr(jobs, "load", lambda *a: seen.append(gc.isenabled()) or "in")
    assert jobs.load_job(None, "walk.dat", None, None) == "in"
    assert seen == [False] and gc.isenabled()


def test_the_demos_first_viewpoint_is_for_its_own_walk_only(window, qtbot, monkeypatch,
                                                            tmp_path):
    """`sims demo` shows its walk's first viewpoint; if that walk is refused or fails to
    load, the next walk the user opens is not jumped to its first viewpoint."""
    from app.automation import Window
    monkeypatch.setattr(window.doc, "warm_up", lambda: None)
    bad = tmp_path / "damaged.dat"
    bad.write_bytes(b"\x00" * 10)
    window.show()
    for path in (str(tmp_path / "no-such.dat"), str(bad)):
        main.start(window, path, first_viewpoint=True)
        qtbot.waitUntil(lambda: not window.doc.busy and bool(window.messages), timeout=30000)
        window.messages.clear()
        qtbot.wait(main.SETTLED_MS * 2)
    w = Window(window, 30)
    w.open(SAMPLE, PHOTOS)
    assert window.doc.processed is not None and window.doc.selected == -1
    main.start(window, SAMPLE, first_viewpoint=True)       # and its own walk, it does
    qtbot.waitUntil(lambda: window.doc.selected == 0, timeout=20000)
