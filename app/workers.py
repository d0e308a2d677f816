"""Background work for the window: thread-pool tasks with progress and cancel.

A `Task` runs a plain function on Qt's global thread pool (`shared_pool`); the function
gets a `Job` to report progress (`job.progress(i, n, text)`) and to ask whether it was
cancelled (`job.cancelled()`). Results, failures and progress come back to the GUI thread
through Qt signals (queued connections), so no widget is ever touched from a worker.

A SimsError is a user's problem (bad input): its one-line message is delivered through
`failed`. Anything else is a bug: its traceback is printed and a one-line summary is
delivered through `failed` too, so the window never dies of it.
"""
from __future__ import annotations

import threading
import traceback

from PySide6.QtCore import QObject, QRunnable, QThreadPool, Signal

from sims_core.errors import SimsError
from sims_core.photos.composite import CompositeCancelled


def shared_pool() -> QThreadPool:
    """Qt's global pool, with its threads kept once started. By default a thread idle for
    30 s ends and the next task starts a new one, and `start()` then waits while the new
    thread and the busy ones (the live reader) hand the interpreter lock back and forth:
    5-20 ms measured with one busy Python thread, up to 86 ms in a stream into the window.
    The pool has at most one thread per core, so keeping them costs nothing."""
    pool = QThreadPool.globalInstance()
    if pool.expiryTimeout() >= 0:
        pool.setExpiryTimeout(-1)
    return pool


class Cancelled(Exception):
    """Raised inside a task function to stop it (`Job.check()` does)."""


class Job:
    """What a task function sees: progress reporting and the cancel flag."""

    def __init__(self, signals: "TaskSignals"):
        self._signals = signals
        self._cancel = threading.Event()

    def progress(self, i: int, n: int, text: str = "") -> None:
        self._signals.progress.emit(int(i), int(n), str(text))

    def cancelled(self) -> bool:
        return self._cancel.is_set()

    def check(self) -> None:
        if self._cancel.is_set():
            raise Cancelled()


class TaskSignals(QObject):
    progress = Signal(int, int, str)
    done = Signal(object)
    failed = Signal(str)
    cancelled = Signal()
    finished = Signal()          # after done, failed or cancelled


class Task(QRunnable):
    """`fn(job, *args)` on the thread pool. Connect to `signals` before `start()`."""

    def __init__(self, fn, *args, name: str = ""):
        super().__init__()
        self.setAutoDelete(False)
        self.fn, self.args, self.name = fn, args, name or getattr(fn, "__name__", "task")
        self.signals = TaskSignals()
        self.job = Job(self.signals)
        self.running = False

    def cancel(self) -> None:
        self.job._cancel.set()

    @property
    def is_cancelled(self) -> bool:
        return self.job.cancelled()

    def start(self, pool: QThreadPool | None = None) -> "Task":
        self.running = True
        _LIVE.add(self)
        (pool or shared_pool()).start(self)
        return self

    def run(self) -> None:  # on a worker thread
        s = self.signals
        try:
            result = self.fn(self.job, *self.args)
            if self.job.cancelled():
                s.cancelled.emit()
            else:
                s.done.emit(result)
        except (Cancelled, CompositeCancelled):
            s.cancelled.emit()
        except SimsError as e:
            s.failed.emit(str(e))
        except MemoryError:
            s.failed.emit(f"{self.name}: not enough memory")
        except Exception as e:  # a bug: keep the window alive, say what happened
            traceback.print_exc()
            first = (str(e).splitlines() or [""])[0][:200]
            s.failed.emit(f"{self.name} failed: {type(e).__name__}: {first}")
        finally:
            self.running = False
            try:
                s.finished.emit()
            except RuntimeError:  # the application is closing and took the signals with it
                pass
            _LIVE.discard(self)


#: tasks that are queued or running (kept alive until they finish)
_LIVE: set = set()


def busy() -> bool:
    """True while any task is queued or running."""
    return bool(_LIVE)
