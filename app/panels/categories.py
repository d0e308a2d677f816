"""The categories panel (thesis §6.4.2.3, Figures 59-61): per category present in the walk
a checkbox (a marker shows when at least one of its categories is ticked), an editable name
and a colour button that opens a QColorDialog."""
from __future__ import annotations

from PySide6.QtGui import QColor
from PySide6.QtWidgets import (QCheckBox, QColorDialog, QGridLayout, QLabel, QLineEdit,
                               QPushButton, QVBoxLayout, QWidget)


class CategoryRow:
    def __init__(self, panel, cat):
        self.number = cat.number
        self.check = QCheckBox()
        self.check.setObjectName(f"categoryCheck{cat.number}")
        self.check.setToolTip(f"Show markers with photos of category {cat.number}")
        self.check.setAccessibleName(f"Show category {cat.number}")
        self.name = QLineEdit(cat.name)
        self.name.setMinimumWidth(130)
        self.name.setObjectName(f"categoryName{cat.number}")
        self.name.setToolTip(f"The name of category {cat.number} (pad button "
                             f"{cat.number}); remembered for later walks")
        self.name.setAccessibleName(f"Name of category {cat.number}")
        self.colour = QPushButton()
        self.colour.setObjectName(f"categoryColour{cat.number}")
        self.colour.setFixedWidth(44)
        self.colour.setToolTip("Choose the category's colour")
        self.colour.setAccessibleName(f"Colour of category {cat.number}")
        self.count = QLabel()


class CategoriesPanel(QWidget):
    def __init__(self, doc, parent=None):
        super().__init__(parent)
        self.doc = doc
        self.setObjectName("categoriesPanel")
        self.setMinimumWidth(300)
        self.rows: dict[int, CategoryRow] = {}
        self.grid = QGridLayout()
        self.grid.setColumnStretch(1, 1)
        self.hint = QLabel("Open a walk to see its categories")
        self.hint.setWordWrap(True)
        lay = QVBoxLayout(self)
        lay.addWidget(self.hint)
        lay.addLayout(self.grid)
        lay.addStretch(1)
        doc.loaded.connect(self._rebuild)
        doc.routeChanged.connect(self._counts)
        doc.categoriesChanged.connect(self._refresh)

    def _rebuild(self):
        while self.grid.count():
            w = self.grid.takeAt(0).widget()
            if w is not None:
                w.deleteLater()
        self.rows = {}
        cats = sorted(self.doc.categories.values(), key=lambda c: c.number)
        self.hint.setText("Markers show when one of their categories is ticked"
                          if cats else "This walk has no photos")
        for r, cat in enumerate(cats):
            row = CategoryRow(self, cat)
            self.rows[cat.number] = row
            self.grid.addWidget(row.check, r, 0)
            self.grid.addWidget(row.name, r, 1)
            self.grid.addWidget(row.colour, r, 2)
            self.grid.addWidget(row.count, r, 3)
            row.check.toggled.connect(lambda on, c=cat.number: self.doc.set_category_visible(c, on))
            row.name.editingFinished.connect(
                lambda c=cat.number, w=row.name: self.doc.set_category_name(c, w.text()))
            row.colour.clicked.connect(lambda _=False, c=cat.number: self.pick_colour(c))
        self._refresh()
        self._counts()

    def _refresh(self):
        if set(self.rows) != set(self.doc.categories):  # a live walk met a new category
            self._rebuild()
            return
        for c, row in self.rows.items():
            cat = self.doc.categories.get(c)
            if cat is None:
                continue
            row.check.blockSignals(True)
            row.check.setChecked(cat.visible)
            row.check.blockSignals(False)
            if row.name.text() != cat.name and not row.name.hasFocus():
                row.name.setText(cat.name)
            row.colour.setStyleSheet(f"background-color: {cat.colour}; "
                                     f"border: 1px solid #444; min-height: 18px;")
            row.colour.setText("")

    def _counts(self):
        n = {c: 0 for c in self.rows}
        for cats in self.doc.marker_cats:
            for c in cats:
                if c in n:
                    n[c] += 1
        for c, row in self.rows.items():
            row.count.setText(f"{n[c]} viewpoint{'s' if n[c] != 1 else ''}")

    def pick_colour(self, c: int):
        cat = self.doc.categories[c]
        colour = QColorDialog.getColor(QColor(cat.colour), self,
                                       f"Colour of {cat.name}")
        if colour.isValid():
            self.doc.set_category_colour(c, colour.name())
