"""The run / cancel / progress controls a lab panel shows for its background work (the
sweeps panel's sweep, the reference panel's method comparison): one place that says which
button is live and what the bar shows before, during and after a run."""
from __future__ import annotations


class RunControls:
    def __init__(self, run_btn, cancel_btn, bar):
        self.run_btn, self.cancel_btn, self.bar = run_btn, cancel_btn, bar
        self.finished()

    def started(self, n: int) -> None:
        self.run_btn.setEnabled(False)
        self.cancel_btn.setEnabled(True)
        self.bar.setVisible(True)
        self.bar.setRange(0, max(n, 1))
        self.bar.setValue(0)

    def progress(self, i: int, n: int, text: str) -> None:
        self.bar.setRange(0, max(n, 1))
        self.bar.setValue(i)
        self.bar.setFormat(text)

    def finished(self) -> None:
        self.run_btn.setEnabled(True)
        self.cancel_btn.setEnabled(False)
        self.bar.setVisible(False)
