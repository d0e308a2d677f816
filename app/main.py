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


def application(argv=None):
    """The QApplication (made once), with the look the window expects."""
    from PySide6.QtCore import Qt
    from PySide6.QtGui import QGuiApplication
    from PySide6.QtWidgets import QApplication
    app = QApplication.instance()
    if app is None:
        QGuiApplication.setHighDpiScaleFactorRoundingPolicy(
            Qt.HighDpiScaleFactorRoundingPolicy.PassThrough)
        app = QApplication(list(argv or ["sims"]))
        app.setApplicationName("SIMS")
        app.setOrganizationName("SIMS")
        from sims_core import __version__
        app.setApplicationVersion(__version__)
        from .window import apply_palette
        apply_palette(app, False)
    import pyqtgraph as pg
    pg.setConfigOptions(antialias=True, background="#fbfbf8", foreground="#404040")
    return app


def run(path=None, photos=None, first_viewpoint=False) -> int:
    """Open the window (on `path` if given) and run until it is closed; with
    `first_viewpoint` (the demo) the first viewpoint's composite is shown at once."""
    app = application(sys.argv[:1])
    from .window import MainWindow
    win = MainWindow()
    win.show()
    # load the compiled kernels in the background once the window is up, so a long walk
    # opened next does not stall the window while they load
    from PySide6.QtCore import QTimer
    QTimer.singleShot(150, win.doc.warm_up)
    if path:
        if first_viewpoint:
            def first():
                win.doc.loaded.disconnect(first)
                if win.doc.marker_cats:
                    win.doc.select_viewpoint(0)
            win.doc.loaded.connect(first)
        win.open_path(path, photos)
    return app.exec()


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
