"""Starting the window: `sims gui [PATH]`, `sims demo`, `make run`."""
from __future__ import annotations

import os
import sys


def display_problem() -> str | None:
    """Why a window cannot open here (no display on Linux), or None. Checked before Qt
    starts, so the user gets one line instead of Qt's abort."""
    if not sys.platform.startswith("linux"):
        return None
    if os.environ.get("QT_QPA_PLATFORM") or os.environ.get("DISPLAY") \
            or os.environ.get("WAYLAND_DISPLAY"):
        return None
    return ("no display to open the window on (DISPLAY and WAYLAND_DISPLAY are not set); "
            "run it on a desktop, or without a screen with QT_QPA_PLATFORM=offscreen")


def run(path=None, photos=None, first_viewpoint=False) -> int:
    """Open the window (on `path` if given) and run until it is closed; with
    `first_viewpoint` (the demo) the first viewpoint's composite is shown at once."""
    from .qapp import application
    app = application(sys.argv[:1])
    from .window import MainWindow
    win = MainWindow()
    win.show()
    start(win, path, photos, first_viewpoint)
    return app.exec()


#: how long the window waits for its first update request before opening the walk anyway,
#: and how long at most for it to paint and be still
FIRST_PAINT_WAIT_MS = 500
SETTLE_CAP_MS = 3000
#: how long the window must go without an update request to count as painted and still
SETTLED_MS = 50
#: after a walk opened at start-up is drawn, how long before the rest of the kernels load
WARM_AFTER_MS = 1000


def start(win, path=None, photos=None, first_viewpoint=False) -> None:
    """What the window does once it is shown: open `path`, and load the compiled kernels
    in the background so that a long walk opened later does not wait for them.

    Python work on a worker thread (imports, loading cached kernels, plain-Python
    decoding) takes the interpreter lock from the window at every one of its calls into
    Qt, so it is kept apart from the window's own bursts of work: the walk given at
    start-up begins loading once the window has painted itself (with both at once the
    window stalled 100-140 ms, even for the sample walk), and the kernels it did not need
    load after it is drawn, not beside it (`benchmarks/window.py`)."""
    from PySide6.QtCore import QTimer
    if not path:
        QTimer.singleShot(150, win.doc.warm_up)
        return
    hooked = []

    def unhook(*_):
        while hooked:
            sig, slot = hooked.pop()
            sig.disconnect(slot)
    if first_viewpoint:       # the demo: its first viewpoint shown, once (a walk refused or
        def first():          # failed leaves the next walk the user opens alone)
            unhook()
            if win.doc.marker_cats:
                win.doc.select_viewpoint(0)
        for sig, slot in ((win.doc.loaded, first), (win.doc.failed, unhook)):
            sig.connect(slot)
            hooked.append((sig, slot))

    def open_now():
        if win.open_path(path, photos) is None:     # refused (its message is shown)
            unhook()
        warm_when_idle(win.doc)     # once it is in (or refused), drawn, and the window idle
    after_first_paint(win, open_now)


def warm_when_idle(doc) -> None:
    """Load the kernels once the document has not been busy for `WARM_AFTER_MS`."""
    from PySide6.QtCore import QTimer

    def check():
        if doc.busy:
            doc.busyChanged.connect(idle)
        else:
            doc.warm_up()

    def idle(busy):
        if not busy:
            doc.busyChanged.disconnect(idle)
            QTimer.singleShot(WARM_AFTER_MS, doc, check)
    QTimer.singleShot(WARM_AFTER_MS, doc, check)


def after_first_paint(widget, fn) -> None:
    """Call fn once `widget` has painted itself and then gone `SETTLED_MS` without another
    update request (its first paint is followed by a few more as its plots size
    themselves); after `FIRST_PAINT_WAIT_MS` if it has not asked to paint by then (hidden),
    and after `SETTLE_CAP_MS` whatever happens (never still)."""
    from PySide6.QtCore import QEvent, QObject, QTimer
    state = {"done": False, "asked": False}
    quiet = QTimer(widget)
    quiet.setSingleShot(True)
    quiet.setInterval(SETTLED_MS)

    def go():
        if not state["done"]:
            state["done"] = True
            quiet.stop()
            widget.removeEventFilter(watcher)
            fn()
    quiet.timeout.connect(go)

    class Watcher(QObject):
        def eventFilter(self, obj, event):
            if obj is widget and event.type() == QEvent.Type.UpdateRequest:
                state["asked"] = True
                quiet.start()       # restarted by each request until the window is still
            return False
    watcher = Watcher(widget)
    widget.installEventFilter(watcher)
    QTimer.singleShot(FIRST_PAINT_WAIT_MS, widget, lambda: None if state["asked"] else go())
    QTimer.singleShot(SETTLE_CAP_MS, widget, go)


def quiet_platform_noise() -> None:
    """Drop the offscreen platform's notice that it cannot pass size hints to a window
    manager (it has none) so a command's stderr holds only what concerns the user; every
    other Qt message still goes to stderr."""
    from PySide6.QtCore import qInstallMessageHandler

    def handler(mode, context, message):
        if "propagateSizeHints" in message:
            return
        sys.stderr.write(message + "\n")
    qInstallMessageHandler(handler)
