"""The QApplication (made once) and the look every window of SIMS takes: the window, the
report made from the command line, the tests."""
from __future__ import annotations

from PySide6.QtGui import QColor, QPalette
from PySide6.QtWidgets import QApplication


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
        apply_palette(app, False)
    import pyqtgraph as pg
    pg.setConfigOptions(antialias=True, background="#fbfbf8", foreground="#404040")
    return app


def apply_palette(app: QApplication, dark: bool) -> None:
    """Fusion with a light or a dark palette (the same look on every platform)."""
    app.setStyle("Fusion")
    from . import theme
    if not dark:
        p = app.style().standardPalette()
        # hints in empty fields at 4.5:1 too (Fusion's own are lighter)
        p.setColor(QPalette.ColorRole.PlaceholderText, QColor(theme.TONES["muted"][False]))
        app.setPalette(p)
        theme.retone(False)
        return
    p = QPalette()
    base, window, text = QColor("#232629"), QColor("#2d3034"), QColor("#e8e8e8")
    p.setColor(QPalette.ColorRole.Window, window)
    p.setColor(QPalette.ColorRole.WindowText, text)
    p.setColor(QPalette.ColorRole.Base, base)
    p.setColor(QPalette.ColorRole.AlternateBase, window)
    p.setColor(QPalette.ColorRole.ToolTipBase, QColor("#3a3d41"))
    p.setColor(QPalette.ColorRole.ToolTipText, text)
    p.setColor(QPalette.ColorRole.Text, text)
    p.setColor(QPalette.ColorRole.Button, window)
    p.setColor(QPalette.ColorRole.ButtonText, text)
    p.setColor(QPalette.ColorRole.BrightText, QColor("#ff6f6f"))
    p.setColor(QPalette.ColorRole.Highlight, QColor("#3d8ee6"))
    p.setColor(QPalette.ColorRole.HighlightedText, QColor("#ffffff"))
    p.setColor(QPalette.ColorRole.Link, QColor("#6fb3ff"))
    for role in (QPalette.ColorRole.Text, QPalette.ColorRole.ButtonText,
                 QPalette.ColorRole.WindowText):
        p.setColor(QPalette.ColorGroup.Disabled, role, QColor("#7f7f7f"))
    p.setColor(QPalette.ColorRole.PlaceholderText, QColor(theme.TONES["muted"][True]))
    app.setPalette(p)
    theme.retone(True)
