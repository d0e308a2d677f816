"""A combo box of choices that each carry a one-line description: the list shows
"kalman — a Kalman filter of compass and gyro …", the closed box the choice alone
("kalman"), and `currentText` / `setCurrentText` speak of the choice, as a plain combo box
of the names would."""
from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtWidgets import QComboBox, QStyle, QStyleOptionComboBox, QStylePainter


class ChoiceBox(QComboBox):
    def set_choices(self, choices, words: dict | None = None) -> None:
        words = words or {}
        self.blockSignals(True)
        try:
            self.clear()
            for c in choices:
                w = words.get(c, "")
                self.addItem(f"{c} — {w}" if w else c, c)
                if w:
                    self.setItemData(self.count() - 1, w, Qt.ItemDataRole.ToolTipRole)
        finally:
            self.blockSignals(False)
        self.setSizeAdjustPolicy(QComboBox.SizeAdjustPolicy.AdjustToMinimumContentsLengthWithIcon)
        self.setMinimumContentsLength(max([len(c) for c in choices] + [6]) + 1)
        view = self.view()
        view.setTextElideMode(Qt.TextElideMode.ElideNone)
        width = max([view.fontMetrics().horizontalAdvance(self.itemText(i))
                     for i in range(self.count())] + [0]) + 40
        view.setMinimumWidth(width)

    def currentText(self) -> str:          # noqa: N802 (Qt's name)
        d = self.currentData()
        return d if isinstance(d, str) else super().currentText()

    def findText(self, text: str, *args) -> int:    # noqa: N802
        """The index of the choice `text` (or of an item so labelled)."""
        k = self.findData(text)
        return k if k >= 0 else super().findText(text, *args)

    def setCurrentText(self, text: str) -> None:    # noqa: N802
        k = self.findData(text)
        if k >= 0:
            self.setCurrentIndex(k)
        else:
            super().setCurrentText(text)

    def paintEvent(self, _ev):
        p = QStylePainter(self)
        opt = QStyleOptionComboBox()
        self.initStyleOption(opt)
        opt.currentText = self.currentText()        # the choice, not its description
        p.drawComplexControl(QStyle.ComplexControl.CC_ComboBox, opt)
        p.drawControl(QStyle.ControlElement.CE_ComboBoxLabel, opt)
