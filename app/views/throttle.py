"""At most so many redraws a second while the rig streams.

A live walk grows ten times a second; the route follows every time, but a plot of the whole
signal (tens of thousands of samples, re-ranged axes) need not: `Throttle(fn, hz)` calls
`fn` at once when it last ran long enough ago, otherwise once when that time has come —
never more often, and never loses the last call. Outside live mode it calls through.
"""
from __future__ import annotations

import time

from PySide6.QtCore import QTimer

#: redraws a second of a whole-walk plot while streaming
LIVE_PLOT_HZ = 2.0


class Throttle:
    def __init__(self, parent, fn, live, hz: float = LIVE_PLOT_HZ):
        self.fn, self.live, self.period = fn, live, 1.0 / hz
        self.last = 0.0
        self.timer = QTimer(parent)
        self.timer.setSingleShot(True)
        self.timer.timeout.connect(self._run)

    def __call__(self, *args) -> None:
        if not self.live():
            self.timer.stop()
            self._run()
            return
        wait = self.period - (time.monotonic() - self.last)
        if wait <= 0:
            self.timer.stop()
            self._run()
        elif not self.timer.isActive():
            self.timer.start(max(1, int(wait * 1000)))

    def _run(self) -> None:
        self.last = time.monotonic()
        self.fn()


def on_screen(widget) -> bool:
    """Shown and not covered: a dock behind another tab counts as hidden (`isVisible` alone
    says True for it). Docks call `catch_up()` of their widget when their tab comes up."""
    return widget.isVisible() and not widget.visibleRegion().isEmpty()
