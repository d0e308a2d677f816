"""The document's bookkeeping of its background work: every task it starts on the thread pool
(and every call it defers a turn) counts as pending until it has finished, so `busy` and
`busyChanged` say whether anything is still on its way, `wait_idle` waits for all of it
(the command line, the tests), and a task's failure reaches `failed` as a one-line message
unless its starter handles it."""
from __future__ import annotations

from PySide6.QtCore import QObject, Signal

from ..workers import Task


class TaskHost(QObject):
    busyChanged = Signal(bool)
    failed = Signal(str)            # a one-line message for the user (bad input)

    def __init__(self, parent=None):
        super().__init__(parent)
        self.last_error: str | None = None
        self._pending: set = set()

    @property
    def name(self) -> str:
        return ""

    @property
    def busy(self) -> bool:
        return bool(self._pending)

    def _start(self, task: Task, done, failed=None, progress=None) -> Task:
        was = self.busy
        self._pending.add(task)
        task.signals.done.connect(done)
        task.signals.failed.connect(failed or self._fail)
        if progress is not None:
            task.signals.progress.connect(progress)
        task.signals.finished.connect(lambda t=task: self._finished(t))
        task.start()
        if not was:
            self.busyChanged.emit(True)
        return task

    def _finished(self, task):
        self._pending.discard(task)
        if not self.busy:
            self.busyChanged.emit(False)

    def later(self, fn, delay_ms: int = 1) -> None:
        """Run fn on the GUI thread a turn of the event loop later (the document counts as
        busy until it has run). For views whose update and first paint together would
        hold the window longer than one turn should: the route of a long walk is drawn
        after the panels have had their turn, not in the same one."""
        from PySide6.QtCore import QTimer
        token = object()
        was = self.busy
        self._pending.add(token)

        def run():
            try:
                fn()
            finally:
                self._finished(token)
        QTimer.singleShot(delay_ms, self, run)
        if not was:
            self.busyChanged.emit(True)

    def wait_idle(self, timeout_s: float) -> None:
        """Handle events until no background work of this document is left and the events
        it caused are handled: for the command line (`sims report`) and the automation
        surface; the window itself never waits. TimeoutError after `timeout_s`."""
        import time
        from PySide6.QtCore import QCoreApplication, QEventLoop
        deadline = time.monotonic() + timeout_s
        idle = 0
        while idle < 3:
            QCoreApplication.processEvents(QEventLoop.ProcessEventsFlag.AllEvents, 20)
            if self.busy:
                idle = 0
                time.sleep(0.001)
            else:
                idle += 1
            if time.monotonic() > deadline:
                raise TimeoutError(f"{self.name or 'the document'} was still busy after "
                                   f"{timeout_s} s")

    def _fail(self, message: str):
        self.last_error = message
        self.failed.emit(message)

    def run(self, fn, *args, done, name="", progress=None, failed=None,
            cancelled=None) -> Task:
        """Any other background work of the window (exports, sweeps): fn(job, *args) →
        done(result); `failed(message)` instead of the window's error message, and
        `cancelled()`, when given."""
        task = Task(fn, *args, name=name)
        if cancelled is not None:
            task.signals.cancelled.connect(cancelled)
        return self._start(task, done, failed=failed, progress=progress)
