"""The Live panel: connect to the rig over serial, watch the statistics, stop.

Port list with descriptions (and any path typed in: a pseudo-terminal of the emulator,
`loop://`), baud rate, the capture file every byte goes to, Connect / Disconnect, and the
stream's statistics and messages. While connected the route grows in the route view; on
Disconnect the capture opens as an ordinary walk.
"""
from __future__ import annotations

import os
import time

from PySide6.QtCore import Qt
from PySide6.QtWidgets import (QComboBox, QFileDialog, QFormLayout, QHBoxLayout,
                               QLineEdit, QListView, QListWidget, QPushButton, QVBoxLayout,
                               QWidget)

from sims_core.errors import SimsError

from ..views.steady import SteadyText

NOT_CONNECTED = "Not connected."
#: after this long connected with no record, the panel says why that may be (s)
SILENT_S = 3.0
BAUDS = (9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600)


#: where captures go by default: a folder of the user's documents
CAPTURES = "SIMS captures"


def captures_folder() -> str:
    """The documents folder's `SIMS captures` (made when first used), else home."""
    from ..report import documents_dir
    docs = documents_dir()
    return docs if docs == os.path.expanduser("~") else os.path.join(docs, CAPTURES)


def default_capture(folder: str | None = None) -> str:
    """A new capture name that does not exist yet: walk-live-YYYYmmdd-HHMMSS.dat, in the
    documents' `SIMS captures` unless `folder` is given."""
    folder = folder or captures_folder()
    base = time.strftime("walk-live-%Y%m%d-%H%M%S")
    name, k = os.path.join(folder, base + ".dat"), 1
    while os.path.exists(name):
        k += 1
        name = os.path.join(folder, f"{base}-{k}.dat")
    return name


class LivePanel(QWidget):
    def __init__(self, window):
        super().__init__(window)
        self.window = window
        self.doc = window.doc
        lay = QVBoxLayout(self)
        form = QFormLayout()
        row = QHBoxLayout()
        self.port = QComboBox()
        self.port.setEditable(True)
        self.port.setToolTip("The rig's serial port; type a path for a pseudo-terminal "
                             "(the emulator: sims rig --pty LOG.dat)")
        self.refresh_btn = QPushButton("Refresh")
        self.refresh_btn.clicked.connect(self.refresh_ports)
        row.addWidget(self.port, 1)
        row.addWidget(self.refresh_btn)
        form.addRow("Port", row)
        self.baud = QComboBox()
        self.baud.setAccessibleName("Baud rate")
        for b in BAUDS:
            self.baud.addItem(str(b), b)
        self.baud.setCurrentText("115200")
        form.addRow("Baud", self.baud)
        crow = QHBoxLayout()
        self.capture = QLineEdit(default_capture())
        self.capture.setToolTip("Every byte received is kept here, unmodified; an existing "
                                "file is never overwritten")
        self.capture.textChanged.connect(self._capture_shown)
        self._capture_shown(self.capture.text())
        browse = QPushButton("…")
        browse.setAccessibleName("Choose the capture file")
        browse.setToolTip("Choose the capture file")
        browse.clicked.connect(self._browse)
        crow.addWidget(self.capture, 1)
        crow.addWidget(browse)
        form.addRow("Capture", crow)
        lay.addLayout(form)
        brow = QHBoxLayout()
        self.connect_btn = QPushButton("Connect")
        self.connect_btn.clicked.connect(lambda: self.connect_to(
            self.chosen_port(), int(self.baud.currentData()), self.capture.text().strip()))
        self.disconnect_btn = QPushButton("Disconnect")
        self.disconnect_btn.setEnabled(False)
        self.disconnect_btn.clicked.connect(self.disconnect)
        brow.addWidget(self.connect_btn)
        brow.addWidget(self.disconnect_btn)
        lay.addLayout(brow)
        # a capture closed: its photos are on the camera's card, which only the user can
        # point at; chosen once, they come back with the capture (prefs.photos_for)
        self.photos_btn = QPushButton("Add the capture's photos…")
        self.photos_btn.setToolTip("Choose the camera's photo folder for the capture just "
                                   "closed; SIMS remembers it for this capture")
        self.photos_btn.setVisible(False)
        self.photos_btn.clicked.connect(self._add_photos)
        lay.addWidget(self.photos_btn)
        self.stats = SteadyText(NOT_CONNECTED, lines=5)   # 4 facts; a long capture path
        lay.addWidget(self.stats)
        from .port_help import help_link
        self.port_help_link = help_link(self)   # permissions (dialout) and port names
        lay.addWidget(self.port_help_link)
        self.log = QListWidget()
        self.log.setAccessibleName("Live messages")
        # whole messages, wrapped to the panel's width (not cut at its edge)
        self.log.setWordWrap(True)
        self.log.setResizeMode(QListView.ResizeMode.Adjust)
        self.log.setHorizontalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
        lay.addWidget(self.log, 1)
        self.refresh_ports()

    # --- actions --------------------------------------------------------------------------
    def chosen_port(self) -> str:
        """The port to connect to: the listed port chosen, or the path typed in (the
        emulator's pseudo-terminal) — typing keeps the list's last choice as the current
        item, so its device must not win over the text."""
        text = self.port.currentText().strip()
        k = self.port.findText(text)
        if k >= 0:
            return self.port.itemData(k) or text
        return text

    def refresh_ports(self, ports=None) -> None:
        """The ports with their USB descriptions, USB ones (the rig's adapter) first; the
        one plugged in chosen when nothing was typed. `ports`: list_ports()'s, for a test."""
        from sims_core.live.ports import list_ports
        typed = self.port.currentText().strip()
        listed = {self.port.itemText(k) for k in range(self.port.count())}
        ports = list_ports() if ports is None else ports
        ports = sorted(ports, key=lambda p: (p.get("vid") is None, p["device"]))
        self.port.blockSignals(True)
        self.port.clear()
        for p in ports:
            desc = p.get("description") or ""
            label = p["device"] + (f" — {desc}" if desc and desc != "n/a" else "")
            self.port.addItem(label, p["device"])
        usb = [k for k, p in enumerate(ports) if p.get("vid") is not None]
        if typed and typed not in listed:
            self.port.setEditText(typed)             # a path typed in stays
        elif usb:
            self.port.setCurrentIndex(usb[0])        # the device plugged in
        else:
            self.port.setEditText("")
        self.port.blockSignals(False)
        self.port.lineEdit().setPlaceholderText(
            "plug the rig in (its USB serial adapter), or type a port" if not usb
            else "")

    def _capture_shown(self, text: str) -> None:
        """The capture's file name in sight (a long path shows its end), the whole path in
        the tooltip."""
        self.capture.setToolTip(f"{text}\nEvery byte received is kept here, unmodified; an "
                                f"existing file is never overwritten")
        if not self.capture.hasFocus():
            self.capture.setCursorPosition(len(text))

    def _browse(self) -> None:
        path, _ = QFileDialog.getSaveFileName(self, "Capture file", self.capture.text(),
                                              "Walk logs (*.dat)")
        if path:
            self.capture.setText(path)

    def connect_to(self, port: str, baud: int = 115200, capture: str | None = None) -> None:
        capture = capture or default_capture()
        if not port:
            self.window.show_error("Choose the rig's serial port first.")
            return
        if self.doc.live is None and not self.window.maybe_save("going live"):
            return
        from sims_core.processing import pipeline
        if not pipeline.warmed():
            # the compiled decoder and filters load before the port opens (a serial line's
            # buffer holds well under a second), in the background: the window stays live
            self.connect_btn.setEnabled(False)
            self._message("loading the decoder and filters before connecting (a few "
                          "seconds the first time SIMS runs)…")

            def ready(_):
                self.connect_btn.setEnabled(True)
                self._connect_now(port, baud, capture)
            self.doc.run(lambda job: pipeline.warm_up(), done=ready,
                         name="loading the decoder and filters")
            return
        self._connect_now(port, baud, capture)

    def _connect_now(self, port: str, baud: int, capture: str) -> None:
        folder = os.path.dirname(os.path.abspath(capture))
        if os.path.basename(folder) == CAPTURES and not os.path.isdir(folder):
            try:
                os.makedirs(folder, exist_ok=True)      # the default captures folder
            except OSError as e:
                self.window.show_error(f"{folder}: cannot make the captures folder: "
                                       f"{e.strerror or e}")
                return
        try:
            session = self.doc.start_live(port, capture, baud)
        except SimsError as e:
            self.window.show_error(str(e))
            return
        session.statsChanged.connect(self._stats)
        session.message.connect(self._message)
        self.port.setEditText(port)
        self.capture.setText(capture)
        cov = self.window.docks.get("coverage")
        if cov is not None:      # the photographer's guide while the rig streams
            cov.show()
            cov.raise_()
        self.connect_btn.setEnabled(False)
        self.disconnect_btn.setEnabled(True)
        self.photos_btn.setVisible(False)
        self.window.statusBar().clearMessage()   # the hint to connect; the walk's line shows

    def disconnect(self) -> str | None:
        live = self.doc.live
        path = self.doc.stop_live()
        self.connect_btn.setEnabled(True)
        self.disconnect_btn.setEnabled(False)
        if live is None:
            return path
        st = live.stats()               # with the records of the stream's end
        port = st.get("port", "the port")
        self.photos_btn.setVisible(bool(path and st["records"]))
        if path and st["records"]:
            self._message(f"capture closed: {path}; it opens as a walk (Add the capture's "
                          f"photos… once the camera's card is in)")
            self.stats.setText(f"Not connected. Last capture: {st['records']:,} records "
                               f"from {port}\n{path}")
        elif path:
            self._message(f"no record in the {st['bytes']:,} bytes from {port} (the wrong "
                          f"port or baud rate?): they are kept in {path}, which is not "
                          f"opened; the walk shown stays")
            self.stats.setText(f"Not connected. {st['bytes']:,} bytes from {port}, no "
                               f"record.\n{path}")
        else:
            self._message(f"nothing came from {port} (the wrong port, or the rig is "
                          f"off?): no capture is kept; the walk shown stays")
            self.stats.setText(f"Not connected. Nothing came from {port}.")
        if path:
            self.capture.setText(default_capture(os.path.dirname(path)))
            if st["records"]:                       # a walk now: File ▸ Open recent
                from .. import prefs
                prefs.add_recent(path)
                self.window._recent()
        return path

    def _add_photos(self) -> None:
        if self.window.ask_photos():
            self.photos_btn.setVisible(False)

    # --- what the stream says ---------------------------------------------------------------
    def _stats(self, st: dict) -> None:
        if self.doc.live is None:       # a last report after Disconnect: the panel says so
            return
        state = "connected" if st["connected"] else "disconnected — waiting for the device"
        since = st.get("since_last_record_s")
        waited = float(st.get("seconds") or 0.0)
        if st["connected"] and not st["records"]:
            # nothing yet: say how long, and after a few seconds what that may mean
            state = f"connected · waiting for data ({waited:.0f} s)"
            if waited >= SILENT_S and not st["bytes"]:
                state += (f"\nnothing has come from {st.get('port', 'the port')}: is the rig "
                          f"on and logging, and is this its port?")
            elif waited >= SILENT_S:
                state += (f"\n{st['bytes']:,} bytes but no record: the wrong baud rate "
                          f"(the rig sends 115200)?")
        # one fact a line: the panel is narrow, and a wrapped line broke mid-phrase
        self.stats.setText(
            state + (f" · last record {since:.1f} s ago" if since is not None else "")
            + f"\n{st['records']:,} records ({st['records_per_s']:g}/s)\n"
            f"{st['bytes']:,} bytes · {st['skipped_bytes']:,} skipped\n"
            f"capture: {st['capture']}")

    def _message(self, msg: str) -> None:
        self.log.addItem(msg)
        self.log.scrollToBottom()
