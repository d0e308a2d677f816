"""The welcome page: what the window offers when it opens with no walk (`sims gui`).

Three ways in, each a button with one sentence under it: the rig's USB drive (or any walk
folder), the bundled sample walk, and a live rig over serial. The page lies over the empty
route view, in the middle of the window where the route will be; it is not a dialog, so
menus, docks and scripts driving the window (`app.automation`) work while it shows. It goes
away once a walk is in (a walk opened, or the first records of a live stream) and comes back
only when the window is left with no walk after an opening that failed.

The choices call the window's own actions (File ▸ Open folder, the Live dock); nothing here
opens a file by another path.
"""
from __future__ import annotations

import os

from PySide6.QtCore import QEvent, QObject, Qt, QTimer
from PySide6.QtWidgets import (QCommandLinkButton, QFrame, QLabel, QSizePolicy, QVBoxLayout,
                               QWidget)

CHOICES = (
    ("usb", "Import the rig's USB drive…",
     "Choose the rig's drive (or a copy of it): SIMS copies its walks and their photos into "
     "the library on this machine, checked file by file, then opens them."),
    ("sample", "Open the sample walk",
     "A ten-lap walk around a table with its photos, shipped with SIMS, to try every view "
     "before your own."),
    ("live", "Connect a live rig…",
     "Stream from the rig over its serial cable and watch the route and the photos' spots "
     "grow as you walk."),
)


class _Choice(QCommandLinkButton):
    """A choice whose sentence wraps in a narrow window instead of being cut off: a child
    layout does not ask a command link for its height at its width, so it says so itself."""

    def resizeEvent(self, ev):
        super().resizeEvent(ev)
        h = self.heightForWidth(self.width())
        if h > 0 and h != self.minimumHeight():
            self.setMinimumHeight(h)


class WelcomePage(QFrame):
    """The page over the route view of `window` (a MainWindow) while no walk is open."""

    def __init__(self, window):
        super().__init__(window.route)
        self.window = window
        self.doc = window.doc
        self.setObjectName("welcomePage")
        self.setAutoFillBackground(True)
        self.setFrameShape(QFrame.Shape.NoFrame)
        outer = QVBoxLayout(self)
        outer.addStretch(2)
        card = self.card = QWidget(self)
        card.setObjectName("welcomeCard")
        card.setMaximumWidth(620)
        card.setSizePolicy(QSizePolicy.Policy.Preferred, QSizePolicy.Policy.Maximum)
        lay = QVBoxLayout(card)
        lay.setSpacing(10)
        title = QLabel("<h2>Welcome to SIMS</h2>")
        title.setObjectName("welcomeTitle")
        lay.addWidget(title)
        intro = QLabel("SIMS maps where each photo of an inspection was taken, and which way "
                       "it looked, from the walk the sensor rig logged. Open a walk to begin:")
        intro.setWordWrap(True)
        lay.addWidget(intro)
        self.buttons: dict[str, QCommandLinkButton] = {}
        for key, text, sentence in CHOICES:
            b = _Choice(text, sentence, card)
            b.setObjectName(f"welcome_{key}")
            b.setToolTip(sentence)
            lay.addWidget(b)
            self.buttons[key] = b
        self.buttons["usb"].clicked.connect(self.open_usb)
        self.buttons["sample"].clicked.connect(self.open_sample)
        self.buttons["live"].clicked.connect(self.connect_live)
        more = QLabel("Also: <b>File ▸ Library</b> (Ctrl+Shift+L) for walks imported before, "
                      "<b>File ▸ Open…</b> (Ctrl+O) or <b>Open folder…</b> for a log, a folder "
                      "or a saved session where it is, <b>File ▸ Open recent</b>, or drop a "
                      "drive or folder on the window.")
        more.setWordWrap(True)
        more.setObjectName("welcomeMore")
        lay.addWidget(more)
        row = QVBoxLayout()
        row.addWidget(card, 0, Qt.AlignmentFlag.AlignHCenter)
        outer.addLayout(row)
        outer.addStretch(3)
        self._follow = _Follow(self, window.route)
        window.route.installEventFilter(self._follow)
        self.doc.loaded.connect(self.hide)
        # an opening that failed (the walk before, if any, stays): back to the page
        self.doc.busyChanged.connect(lambda busy: busy or self._recheck())
        self.hide()
        # shown once the window has started: by then `sims gui PATH` (or a script) has begun
        # opening its walk, and a window that is opening something does not need the page
        QTimer.singleShot(0, self._recheck)

    # --- the three choices ----------------------------------------------------------------
    def open_usb(self) -> None:
        """File ▸ Import drive: the folder dialog, then the walks on the drive imported."""
        self.window.importer.ask()

    def open_sample(self) -> None:
        """The bundled sample walk with its photos, as `sims demo` opens it."""
        from sims_core.resources import resource
        sample = resource("sample_walk")
        self.window.open_path(sample, os.path.join(sample, "photos"))

    def connect_live(self) -> None:
        """The Live dock shown and brought forward, its port list refreshed and focused."""
        dock = self.window.docks["live"]
        dock.show()
        dock.raise_()
        panel = self.window.live_panel
        panel.refresh_ports()
        panel.port.setFocus(Qt.FocusReason.OtherFocusReason)
        self.window.statusBar().showMessage(
            "Live: choose the rig's port, then Connect; the route grows here as records "
            "arrive", 15000)

    # --- when it shows --------------------------------------------------------------------
    def wanted(self) -> bool:
        """No walk is open, none is opening, and the rig is not streaming."""
        return self.doc.walk is None and self.doc.live is None and not self.doc.busy

    def _recheck(self):
        if self.wanted():
            self.show_page()

    def resizeEvent(self, ev):
        """The card as wide as the route view allows, up to 560 px: its sentences wrap
        instead of piling onto one another in a narrow column."""
        super().resizeEvent(ev)
        self.card.setFixedWidth(max(240, min(560, self.width() - 40)))

    def show_page(self) -> None:
        self.setGeometry(self.parentWidget().rect())
        self.show()
        self.raise_()


class _Follow(QObject):
    """Keeps the page the size of the route view it lies over."""

    def __init__(self, page, view):
        super().__init__(page)
        self.page = page
        self.view = view

    def eventFilter(self, obj, ev):
        if obj is self.view and ev.type() == QEvent.Type.Resize:
            self.page.setGeometry(self.view.rect())
        return False


def install(window) -> WelcomePage:
    """The welcome page of `window`, shown while it has no walk."""
    return WelcomePage(window)
