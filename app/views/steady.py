"""A line (or a few) of text that changes often without laying the window out again.

`QLabel.setText` tells its parent layout that its size may have changed, and Qt's layouts
pass that on to the top: while the rig streams, the statistics and the plots' captions
changed ten times a second, and each change re-laid out the main window (1,400 times a
minute, 1.6 s of the window's thread). When a caption grew by a digit ("99,999 records" to
"100,000 records") its dock grew too, and the whole window was painted again: 25-50 ms,
the largest stalls of a stream. `SteadyText` keeps one size hint whatever it shows (its
width from a sample text, its height a fixed number of lines) and only repaints itself;
a longer text is elided (one line) or cut at the last line (several), and the tooltip has
it whole.
"""
from __future__ import annotations

from PySide6.QtCore import QEvent, QRect, QSize, Qt
from PySide6.QtGui import QPainter, QPalette
from PySide6.QtWidgets import QSizePolicy, QWidget


class SteadyText(QWidget):
    """Text that repaints itself on change and never asks for another size (unless its
    font changes).

    lines: how many lines it shows (word-wrapped from 2 on); sample: the text whose width
    is its preferred width (a typical value); align: the horizontal alignment."""

    MARGIN = 2      # px on every side

    def __init__(self, text: str = "", *, lines: int = 1, sample: str = "",
                 align: Qt.AlignmentFlag = Qt.AlignmentFlag.AlignLeft, parent=None):
        super().__init__(parent)
        self._text = ""
        self._lines = max(1, int(lines))
        self._sample = sample
        self._align = align
        self.setSizePolicy(QSizePolicy.Policy.Preferred, QSizePolicy.Policy.Fixed)
        self.setText(text)

    # --- QLabel's calls the window uses -------------------------------------------------
    def text(self) -> str:
        return self._text

    def setText(self, text: str) -> None:
        text = str(text)
        if text == self._text:
            return
        self._text = text
        self.setToolTip(text)
        self.setAccessibleName(text)
        self.update()

    # --- size: fixed by construction -----------------------------------------------------
    def sizeHint(self) -> QSize:
        fm = self.fontMetrics()
        w = fm.horizontalAdvance(self._sample) if self._sample else 0
        return QSize(w + 2 * self.MARGIN, self._lines * fm.lineSpacing() + 2 * self.MARGIN)

    def minimumSizeHint(self) -> QSize:
        return QSize(0, self.sizeHint().height())

    def changeEvent(self, ev) -> None:
        super().changeEvent(ev)
        if ev.type() == QEvent.Type.FontChange:     # the one change of size it asks for
            self.updateGeometry()

    # --- paint -------------------------------------------------------------------------
    def paintEvent(self, ev) -> None:
        if not self._text:
            return
        p = QPainter(self)
        p.setPen(self.palette().color(QPalette.ColorRole.WindowText))
        m = self.MARGIN
        r = self.rect().adjusted(m, m, -m, -m)
        fm = self.fontMetrics()
        v = Qt.AlignmentFlag.AlignVCenter if self._lines == 1 else Qt.AlignmentFlag.AlignTop
        if self._lines == 1:
            shown = fm.elidedText(self._text.replace("\n", " "), Qt.TextElideMode.ElideRight,
                                  r.width())
            p.drawText(r, int(self._align | v), shown)
        else:
            # whole lines only: what does not fit below is cut at a line's edge
            h = self._lines * fm.lineSpacing()
            p.setClipRect(QRect(r.left(), r.top(), r.width(), h))
            p.drawText(r, int(self._align | v | Qt.TextFlag.TextWordWrap), self._text)
        p.end()
