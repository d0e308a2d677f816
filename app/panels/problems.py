"""The problems panel: everything about single files that did not stop the walk opening —
damaged bytes skipped, photos that are not JPEGs or lack EXIF, unmatched photos and
snapshots, the clock offset between camera and rig."""
from __future__ import annotations

from PySide6.QtCore import Signal
from PySide6.QtWidgets import (QHBoxLayout, QLabel, QPushButton, QTreeWidget,
                               QTreeWidgetItem, QVBoxLayout, QWidget)


class ProblemsPanel(QWidget):
    offsetRequested = Signal()
    problemActivated = Signal(object)    # a row double-clicked (or Enter): its Problem

    def __init__(self, doc, parent=None):
        super().__init__(parent)
        self.doc = doc
        self.setObjectName("problemsPanel")
        self.tree = QTreeWidget()
        self.tree.setObjectName("problemsTree")
        self.tree.setHeaderLabels(["kind", "file", "what"])
        self.tree.setRootIsDecorated(False)
        self.tree.setAlternatingRowColors(True)
        self.tree.setWordWrap(True)
        self.tree.setAccessibleName("Problems")
        self.tree.setToolTip("Double-click a row (or press Enter) to go where it is put right")
        self.tree.itemActivated.connect(self._activated)
        self.summary = QLabel("")
        self.offset = QPushButton("Clock offset…")
        self.offset.setToolTip("Correct the camera clock: this photo was taken at … "
                               "(photo_offset_s)")
        self.offset.clicked.connect(self.offsetRequested)
        top = QHBoxLayout()
        top.addWidget(self.summary, 1)
        top.addWidget(self.offset)
        lay = QVBoxLayout(self)
        lay.setContentsMargins(4, 4, 4, 4)
        lay.addLayout(top)
        lay.addWidget(self.tree)
        doc.problemsChanged.connect(self._refresh)

    def _refresh(self):
        self.tree.clear()
        for p in self.doc.problems:
            it = QTreeWidgetItem([p.kind, p.subject, p.text])
            it.setToolTip(2, p.text + (f"\n\nDetails: {p.details}" if p.details else ""))
            self.tree.addTopLevelItem(it)
        for col in (0, 1):
            self.tree.resizeColumnToContents(col)
        # the clock's own line is information; an offset not found, ambiguous or weak is
        # something to check
        files = sum(1 for p in self.doc.problems if not p.info)
        self.summary.setText(f"{files} {'item' if files == 1 else 'items'} to check" if files
                             else "No problems with the files")

    def _activated(self, item, _column=0):
        k = self.tree.indexOfTopLevelItem(item)
        if 0 <= k < len(self.doc.problems):
            self.problemActivated.emit(self.doc.problems[k])

    def rows(self) -> list:
        return [(self.tree.topLevelItem(i).text(0), self.tree.topLevelItem(i).text(1),
                 self.tree.topLevelItem(i).text(2)) for i in range(self.tree.topLevelItemCount())]
