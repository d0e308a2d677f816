"""Live mode: the rig streaming into the open document (SPEC §1.2).

A `LiveSession` owns the core's `LiveReader` (a thread that keeps every byte in the
capture file and feeds the incremental processor) and a timer that, at most ten times a
second and only when records arrived, takes the route so far and hands it to the document,
which announces it as any recomputed route: the views redraw as the walk grows. When the
session stops, the capture opens as an ordinary walk (so it equals `sims process` on the
file), and a photo folder can be added to it.
"""
from __future__ import annotations

from PySide6.QtCore import QObject, QTimer, Signal

from sims_core.errors import SimsError

#: redraws a second at most while streaming (the views batch, never per record)
REDRAW_HZ = 10


class LiveSession(QObject):
    statsChanged = Signal(dict)
    message = Signal(str)           # one line: connected, disconnected, reconnected, paused
    stopped = Signal(str)           # the capture file, once closed

    def __init__(self, doc, port: str, capture: str, baud: int = 115200):
        super().__init__(doc)
        from sims_core.live.reader import LiveReader
        self.doc = doc
        self.capture = capture
        # the viewpoints' categories are worked out on the reader's thread with each route,
        # not on the window's at every redraw
        self.reader = LiveReader(port, capture, baud, settings=doc.settings,
                                 outputs=doc_outputs(doc, capture), prepare=_prepare)
        self._timer = QTimer(self)
        self._timer.setInterval(int(1000 / REDRAW_HZ))
        self._timer.timeout.connect(self._tick)
        self._shown_records = -1

    def start(self) -> None:
        """Open the port and start reading (SimsError: the port or the capture is refused)."""
        self.reader.start()
        self._timer.start()
        self._tick()

    def stop(self) -> str:
        """Stop reading, close the capture; returns its path."""
        self._timer.stop()
        self.reader.stop()
        self._tick(final=True)
        self.stopped.emit(self.capture)
        return self.capture

    def set_settings(self, settings) -> None:
        """New settings mid-stream: the reader works the route out again with them, and
        the next redraw shows it even when no record came meanwhile."""
        self.reader.set_settings(settings)
        self._shown_records = -1

    @property
    def running(self) -> bool:
        return self.reader.running

    def stats(self) -> dict:
        return self.reader.stats()

    def _tick(self, final: bool = False) -> None:
        for _, msg in self.reader.events():
            self.message.emit(msg)
        st = self.reader.stats()
        self.statsChanged.emit(st)
        # the reader's thread rebuilds the route; the window only takes the latest one
        p = self.reader.processed(final=True) if final else self.reader.latest()
        # the walk shown stays until the stream brings a record (a wrong port brings none)
        if p is None or not len(p.walk) or (len(p.walk) == self._shown_records and not final):
            return
        self._shown_records = len(p.walk)
        self.doc.live_update(p, self.capture)


def _prepare(processed) -> None:
    """On the reader's thread, with each route: the viewpoints' categories, and (once) the
    reference's reader, which the window's first batch would otherwise import on its own
    thread (20-30 ms) to look for a reference beside the capture."""
    from .document.categories import marker_categories
    try:
        import sims_core.analysis.evaluation  # noqa: F401
    except Exception:     # the window imports it itself then; the categories still come
        pass
    marker_categories(processed)


def doc_outputs(doc, capture):
    """The capture's guard: never over the open walk's files nor into its photo folder."""
    from sims_core.output import Outputs
    inputs = [p for p in (doc.log_path, doc.session_path) if p]
    folders = [doc.photos_dir] if doc.photos_dir else []
    out = Outputs(inputs=inputs, folders=folders)
    out.check(capture)
    return out


def start(doc, port: str, capture: str, baud: int = 115200) -> LiveSession:
    """A running live session on the document; SimsError with a message otherwise."""
    if not capture:
        raise SimsError("live mode needs a capture file to write (every byte is kept)")
    session = LiveSession(doc, port, capture, baud)
    session.start()
    return session
