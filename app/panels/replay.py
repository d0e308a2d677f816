"""The replay (thesis §6.4): the walk again in time, 1× to 50×.

A slider over the recording's time with play/pause and a speed; the route view shows the
walker (position after the last step, facing the fused heading, `sims_core.processing.
replay.walker_at`) and the route walked so far, viewpoints appear as their first photo is
taken, and the signal plots' cursor follows. "Show all" ends the replay and shows the whole
walk again. Space plays and pauses while the panel has the focus.
"""
from __future__ import annotations

import time

from PySide6.QtCore import Qt, QTimer
from PySide6.QtGui import QKeySequence, QShortcut
from PySide6.QtWidgets import QComboBox, QHBoxLayout, QLabel, QPushButton, QSlider, QWidget

SPEEDS = (1, 2, 5, 10, 20, 50)
TICK_MS = 40                 # 25 frames a second while playing
SLIDER_STEPS_PER_S = 10      # the slider's resolution: a tenth of a second


def clock(t: float) -> str:
    t = max(0.0, t)
    h, rem = divmod(int(t), 3600)
    m, s = divmod(rem, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class ReplayPanel(QWidget):
    def __init__(self, doc, parent=None):
        super().__init__(parent)
        self.doc = doc
        self.setObjectName("replayPanel")
        self.play_btn = QPushButton("▶ Play")
        self.play_btn.setObjectName("replayPlay")
        self.play_btn.setToolTip("Play or pause the replay (Space)")
        self.play_btn.clicked.connect(self.toggle)
        self.slider = QSlider(Qt.Orientation.Horizontal)
        self.slider.setObjectName("replaySlider")
        self.slider.setToolTip("Drag to a time: the route shows where the walker was then")
        self.slider.valueChanged.connect(self._slid)
        self.speed = QComboBox()
        self.speed.setObjectName("replaySpeed")
        for s in SPEEDS:
            self.speed.addItem(f"{s}×", s)
        self.speed.setCurrentIndex(SPEEDS.index(10))
        self.time = QLabel("—")
        self.time.setObjectName("replayTime")
        self.time.setMinimumWidth(150)
        self.all_btn = QPushButton("Show all")
        self.all_btn.setToolTip("End the replay: the whole walk and every viewpoint")
        self.all_btn.clicked.connect(self.stop)
        lay = QHBoxLayout(self)
        lay.setContentsMargins(6, 2, 6, 2)
        lay.addWidget(self.play_btn)
        lay.addWidget(self.slider, 1)
        lay.addWidget(self.time)
        lay.addWidget(QLabel("speed"))
        lay.addWidget(self.speed)
        lay.addWidget(self.all_btn)
        self._timer = QTimer(self)
        self._timer.setInterval(TICK_MS)
        self._timer.timeout.connect(self._tick)
        self._last = None
        self._setting = False
        QShortcut(QKeySequence(Qt.Key.Key_Space), self, self.toggle,
                  context=Qt.ShortcutContext.WidgetWithChildrenShortcut)
        doc.loaded.connect(self._loaded)
        doc.replayChanged.connect(self._show)
        self._loaded()

    def _span(self):
        from sims_core.processing.replay import time_span
        return time_span(self.doc.processed) if self.doc.processed is not None else (0.0, 0.0)

    def _loaded(self) -> None:
        self.pause()
        lo, hi = self._span()
        self._setting = True
        self.slider.setRange(0, max(0, int(round((hi - lo) * SLIDER_STEPS_PER_S))))
        self.slider.setValue(self.slider.maximum())
        self._setting = False
        on = self.doc.processed is not None and self.doc.live is None
        for w in (self.play_btn, self.slider, self.all_btn, self.speed):
            w.setEnabled(on)
        self._show()

    # --- the controls → the document ------------------------------------------------------
    def _slid(self, v: int) -> None:
        if self._setting or self.doc.processed is None:
            return
        lo, _ = self._span()
        self.doc.set_replay(lo + v / SLIDER_STEPS_PER_S)

    def toggle(self) -> None:
        if self._timer.isActive():
            self.pause()
        else:
            self.play()

    def play(self) -> None:
        if self.doc.processed is None:
            return
        lo, hi = self._span()
        if self.doc.replay_t is None or self.doc.replay_t >= hi:
            self.doc.set_replay(lo)           # from the start when at the end
        self._last = time.monotonic()
        self._timer.start()
        self.play_btn.setText("❚❚ Pause")

    def pause(self) -> None:
        self._timer.stop()
        self.play_btn.setText("▶ Play")

    def stop(self) -> None:
        self.pause()
        self.doc.set_replay(None)

    def _tick(self) -> None:
        now = time.monotonic()
        dt = now - (self._last or now)
        self._last = now
        _, hi = self._span()
        t = (self.doc.replay_t or 0.0) + dt * float(self.speed.currentData())
        if t >= hi:
            t = hi
            self.pause()
        self.doc.set_replay(t)

    # --- the document → the controls ------------------------------------------------------
    def _show(self) -> None:
        t = self.doc.replay_t
        if t is None or self.doc.processed is None:
            self.time.setText("whole walk" if self.doc.processed is not None else "—")
            return
        lo, hi = self._span()
        self._setting = True
        self.slider.setValue(int(round((t - lo) * SLIDER_STEPS_PER_S)))
        self._setting = False
        w = self.doc.walker_at(t)
        from sims_core.processing.replay import viewpoints_reached
        n = viewpoints_reached(self.doc.processed, t)
        heading = "—" if w["heading"] is None else f"{w['heading']:.0f}°"
        self.time.setText(f"{clock(t - lo)} / {clock(hi - lo)} · {w['steps']} steps · "
                          f"{n} viewpoints · {heading}")
