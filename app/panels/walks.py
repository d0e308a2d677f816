"""The lab's set of walk folders, shared by the sweeps panel and the method comparison.

A walk folder holds `walk.dat` and, for the metrics against a reference, `reference.txt`
(the rig and the simulator leave them so). The list lives in the document
(`Document.lab_walks`), is remembered across sessions of the app (QSettings), and is shown
by a `WalkList` wherever it is needed; every list shows the same folders.
"""
from __future__ import annotations

import os

from PySide6.QtWidgets import (QFileDialog, QHBoxLayout, QListWidget, QPushButton,
                               QVBoxLayout, QWidget)

from .. import prefs


def is_walk_folder(path: str) -> bool:
    return os.path.isfile(os.path.join(path, "walk.dat"))


def walk_folders_under(path: str, limit: int = 500) -> list:
    """`path` itself when it is a walk folder, else the walk folders directly inside it
    (a folder of recorded walks), sorted."""
    if is_walk_folder(path):
        return [path]
    try:
        names = sorted(os.listdir(path))
    except OSError:
        return []
    return [os.path.join(path, n) for n in names
            if is_walk_folder(os.path.join(path, n))][:limit]


class WalkList(QWidget):
    def __init__(self, doc, parent=None):
        super().__init__(parent)
        self.doc = doc
        self.list = QListWidget()
        self.list.setObjectName("labWalks")
        self.list.setSelectionMode(QListWidget.SelectionMode.ExtendedSelection)
        self.list.setToolTip("Walk folders (walk.dat, and reference.txt for the metrics "
                             "against a reference)")
        self.list.setMaximumHeight(72)
        add = QPushButton("Add folders…")
        add.setToolTip("A walk folder, or a folder of walk folders")
        add.clicked.connect(self._browse)
        this = QPushButton("Add this walk")
        this.setToolTip("The folder of the walk that is open")
        this.clicked.connect(self._add_open)
        rm = QPushButton("Remove")
        rm.clicked.connect(self._remove)
        row = QHBoxLayout()
        row.setContentsMargins(0, 0, 0, 0)
        for b in (add, this, rm):
            row.addWidget(b)
        row.addStretch(1)
        lay = QVBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.addWidget(self.list)
        lay.addLayout(row)
        doc.labWalksChanged.connect(self._show)
        self._show()

    def _show(self) -> None:
        self.list.clear()
        for w in self.doc.lab_walks:
            self.list.addItem(w)
            self.list.item(self.list.count() - 1).setToolTip(w)

    def _browse(self) -> None:
        start = prefs.get("lab_walks_dir", os.path.expanduser("~"))
        path = QFileDialog.getExistingDirectory(self, "Walk folder (or a folder of walks)",
                                                start)
        if not path:
            return
        prefs.put("lab_walks_dir", os.path.dirname(path))
        found = walk_folders_under(path)
        if not found:
            self.window().show_error(f"{path}: no walk.dat in it or in the folders inside it")
            return
        self.doc.add_lab_walks(found)

    def _add_open(self) -> None:
        if self.doc.log_path is None:
            self.window().show_error("No walk is open.")
            return
        folder = os.path.dirname(os.path.abspath(self.doc.log_path))
        if not is_walk_folder(folder):
            self.window().show_error(f"{folder}: the open log is not a walk folder's walk.dat")
            return
        self.doc.add_lab_walks([folder])

    def _remove(self) -> None:
        gone = {i.text() for i in self.list.selectedItems()}
        self.doc.set_lab_walks([w for w in self.doc.lab_walks if w not in gone])
