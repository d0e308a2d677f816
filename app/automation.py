"""The automation surface of SPEC §3.1: the real window, driven through one object.

    from app.automation import open_window
    win = open_window("resources/sample_walk", show=False)
    win.select_viewpoint(0); win.hover_composite(100, 50); win.arrow_bearing()

Every call goes through the same document and widgets as the mouse (the categories panel's
checkboxes, a mouse-move event on the composite view, the window's export and session
code) and returns only when the work it started has finished and the view has redrawn.
Bad input raises SimsError with the one-line message the window would have shown.
Set QT_QPA_PLATFORM=offscreen to run it without a screen.
"""
from __future__ import annotations

import os

from sims_core.errors import SimsError

TIMEOUT_S = 300


def _app():
    from .qapp import application
    return application()


class Window:
    """One open window (see the module). `window` is the QMainWindow itself."""

    def __init__(self, window, timeout=TIMEOUT_S):
        self.window = window
        self.doc = window.doc
        self.timeout = timeout

    # --- waiting --------------------------------------------------------------------------
    def wait(self):
        """Return when no background work is left and the events it caused are handled."""
        app = _app()
        self.doc.wait_idle(self.timeout)
        if self.window.isVisible():
            self.window.route.plot.viewport().repaint()
            self.window.composite.view.viewport().repaint()
            app.processEvents()

    def _call(self, fn, *args):
        """Run fn, wait, and raise the first message it caused as a SimsError."""
        before = len(self.window.messages)
        try:
            result = fn(*args)
        except SimsError:
            self.wait()
            raise
        self.wait()
        new = self.window.messages[before:]
        if new:
            raise SimsError(new[0])
        return result

    # --- SPEC §3.1 ------------------------------------------------------------------------
    def process_json(self) -> dict:
        return self.doc.process_json()

    def markers(self) -> list:
        return self.doc.markers()

    def set_category_visible(self, cat: int, on: bool) -> None:
        row = self.window.categories.rows.get(int(cat))
        if row is None:
            self.doc._category(cat)     # raises the message naming the categories
        self._call(row.check.setChecked, bool(on))

    def set_category_colour(self, cat: int, colour: str) -> None:
        self._call(self.doc.set_category_colour, cat, colour)

    def select_viewpoint(self, i: int) -> None:
        self._call(self.doc.select_viewpoint, int(i))

    def composite_placements(self) -> dict | None:
        s = self.doc.shown
        return None if s is None else s.placements_json()

    def hover_composite(self, x: float, y: float) -> None:
        """A mouse move over the composite view at canvas pixel (x, y)."""
        from PySide6.QtCore import QEvent, QPointF, Qt
        from PySide6.QtGui import QMouseEvent
        from PySide6.QtWidgets import QApplication
        view = self.window.composite.view
        if view.layout_ is None:
            raise SimsError("no composite is shown: select a viewpoint first")
        pt = QPointF(view.mapFromScene(QPointF(float(x), float(y))))
        ev = QMouseEvent(QEvent.Type.MouseMove, pt, view.viewport().mapToGlobal(pt),
                         Qt.MouseButton.NoButton, Qt.MouseButton.NoButton,
                         Qt.KeyboardModifier.NoModifier)
        QApplication.sendEvent(view.viewport(), ev)
        self.wait()

    def leave_composite(self) -> None:
        from PySide6.QtCore import QEvent
        from PySide6.QtWidgets import QApplication
        QApplication.sendEvent(self.window.composite.view, QEvent(QEvent.Type.Leave))
        self.wait()

    def arrow_bearing(self) -> float | None:
        a = self.window.route.arrow
        if a.origin is None or a.bearing is None:
            return None
        return float(a.bearing) % 360.0

    def pin_viewpoint(self, i: int, x: float, y: float) -> None:
        """Viewpoint i (0-based) is really at (x, y) metres: the route is solved again."""
        self._call(self.doc.pin_viewpoint, int(i), float(x), float(y))

    def unpin(self, i: int) -> None:
        self._call(self.doc.unpin, int(i))

    def set_closed(self, on: bool) -> None:
        """The walk ends where it began (the constraints panel's check box)."""
        self._call(self.window.constraints.closed.setChecked, bool(on))

    def same_place(self, i: int, j: int) -> None:
        self._call(self.doc.same_place, int(i), int(j))

    def suggest_revisits(self) -> list:
        """The panel's Suggest revisits: the pairs it lists, as dicts (`Revisit.to_json`)."""
        self._call(self.window.constraints.suggest.click)
        return self.window.constraints.suggested()

    def constraints(self) -> list:
        """The constraints panel's rows: [{kind, text, residual, units}]."""
        return [{k: r[k] for k in ("kind", "text", "residual", "units")}
                for r in self.doc.constraint_rows()]

    def modified(self) -> bool:
        """Whether there is unsaved work (the title's mark; Save changes? would ask)."""
        return bool(self.doc.modified)

    def set_record(self, field: str, value: str) -> None:
        """The inspection record's `site`, `inspector` or `notes` (the Record panel)."""
        self._call(self.doc.set_record, field, value)
        if self.window._site_timer.isActive():      # a library walk's list entry, now
            self.window._site_timer.stop()
            self.window._library_site()

    def set_viewpoint_note(self, i: int, text: str) -> None:
        """Viewpoint i's note (0-based), printed on its page of the report."""
        self._call(self.doc.set_viewpoint_note, i, text)

    def import_drive(self, path) -> list:
        """Copy the walks on a drive or folder into the library (all of them, not opened);
        the library folders of the walks (those already in it included)."""
        got = []
        self._call(self.window.importer.start, os.fspath(path), None, False, got.extend)
        return got

    def library(self) -> list:
        """The library's walks, newest first: [{"path", "date", "site", "duration_s",
        "photos"}] (and "steps", "viewpoints", "thumbnail")."""
        from sims_core import library as lib
        from .library import root
        return [{k: w[k] for k in ("path", "date", "site", "duration_s", "photos", "steps",
                                   "viewpoints", "thumbnail")} for w in lib.walks(root())]

    def record(self) -> dict:
        """{"site", "inspector", "notes", "viewpoint_notes": {i: text}}."""
        return {**self.doc.record, "viewpoint_notes": dict(self.doc.viewpoint_notes)}

    def settings(self) -> dict:
        return self.doc.settings.to_dict()

    def set_setting(self, name: str, value) -> None:
        self._call(self.doc.set_setting, name, value)

    def undo(self) -> None:
        self._call(self.doc.undo_stack.undo)

    def redo(self) -> None:
        self._call(self.doc.undo_stack.redo)

    def save_session(self, path) -> str:
        return self._call(self.window.save_session, os.fspath(path))

    def export_report(self, path) -> str:
        self.export("report", path)
        return os.fspath(path)

    def export(self, kind: str, path) -> str:
        """Any export of the File ▸ Export menu (`app.exports.KINDS`)."""
        self._call(self.window.export, kind, os.fspath(path))
        return os.fspath(path)

    def grab(self, path) -> str:
        from .exports import _save_qimage
        self.wait()
        image = self.window.grab().toImage()
        out = self.doc.outputs() if self.doc.walk is not None else None
        if out is None:
            from sims_core.output import Outputs
            out = Outputs()
        return _save_qimage(image, out, os.fspath(path))

    def close(self) -> None:
        from PySide6.QtCore import QCoreApplication, QEvent
        if getattr(self, "_closed", False):     # closed already (a test, then its fixture)
            return
        self._closed = True
        self.wait()
        self.window.close()
        self.window.deleteLater()
        _app().processEvents()
        # processEvents leaves deferred deletes for the event loop, which a script never
        # returns to: closed windows (their timers, views and documents) lingered
        QCoreApplication.sendPostedEvents(None, QEvent.Type.DeferredDelete)

    # --- beyond SPEC §3.1 -----------------------------------------------------------------
    def open(self, path, photos=None) -> None:
        """What File ▸ Open does with a path (a folder, a log, a CSV, a session)."""
        self._call(self.window.open_path, os.fspath(path),
                   None if photos is None else os.fspath(photos), lambda logs, folder: logs[0])

    def load_plan(self, path, alignment: dict | None = None) -> None:
        self._call(self.doc.load_plan, os.fspath(path), alignment)

    def problems(self) -> list:
        return [{"kind": p.kind, "file": p.subject, "text": p.text} for p in self.doc.problems]

    def summary(self) -> str:
        return self.doc.summary()

    # --- the lab's panels -------------------------------------------------------------------
    def run_sweep(self, walk_dirs, setting, start, stop, step, metric="step_error"):
        """The sweeps panel on `walk_dirs`: the dict `sims calibrate --json` writes for the
        same arguments (the settings of the window as the base)."""
        panel = self.window.sweeps
        self.doc.set_lab_walks([os.fspath(w) for w in walk_dirs])
        panel.set_form(setting, start, stop, step, metric)
        panel.result = None
        self._call(panel.run)
        if panel.last_error:
            raise SimsError(panel.last_error)
        if panel.result is None:
            raise SimsError(self.window.messages[-1] if self.window.messages
                            else "the sweep did not run")
        return panel.result

    def replay_to(self, t_s):
        """The replay slider at `t_s` seconds of the recording."""
        self._call(self.doc.set_replay, float(t_s))

    def replay_position(self):
        """{"t_s", "x", "y", "heading"} of the walker the replay shows."""
        if self.doc.replay_t is None:
            raise SimsError("no replay: call replay_to(t_s) first")
        w = self.doc.walker_at(self.doc.replay_t)
        return {k: w[k] for k in ("t_s", "x", "y", "heading")}

    def start_live(self, port, baud=115200, capture=None):
        """The connect panel's Connect: stream from `port` into the window, keeping every
        byte in `capture` (which must not exist)."""
        before = len(self.window.messages)
        was = self.doc.live
        self.window.live_panel.connect_to(port, baud, capture)
        self.wait()
        new = self.window.messages[before:]
        if self.doc.live is None or self.doc.live is was or new:
            raise SimsError(new[0] if new else f"{port}: the live stream did not start")

    def live_stats(self):
        """{"connected", "bytes", "records", "skipped_bytes"} of the stream (and more)."""
        if self.doc.live is None:
            return {"connected": False, "bytes": 0, "records": 0, "skipped_bytes": 0}
        return self.doc.live.stats()

    def stop_live(self):
        """Disconnect; the capture then opens as an ordinary walk (returned: its path)."""
        path = self.window.live_panel.disconnect()
        self.wait()
        return path


def open_window(path=None, photos=None, show=False, timeout=TIMEOUT_S) -> Window:
    """The real window on `path` (a walk folder, .dat, CSV, session, or None), with the
    photos of `photos` (default: found beside the walk), shown on screen if `show`."""
    _app()
    from .window import MainWindow
    mw = MainWindow(quiet=True)
    w = Window(mw, timeout)
    if show:
        mw.show()
    try:
        if path is not None:
            w.open(path, photos)
    except BaseException:
        w.close()
        raise
    return w
