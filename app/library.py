"""The library in the window: File ▸ Import drive… (also the first-run page, and a drive
dropped on the window) and File ▸ Library…, over `sims_core.library`.

Importing looks through the drive and reads each log in the background (progress, Cancel),
asks which walks to import when there are several (date, duration and photos of each, not
bare file names), copies them in the background, then opens the one imported (or shows the
library when there were several). The library dialog lists the walks, newest first, with a
thumbnail; typing filters them; Enter or a double-click opens one.
"""
from __future__ import annotations

import os

from PySide6.QtCore import QSize, Qt
from PySide6.QtGui import QIcon, QPixmap
from PySide6.QtWidgets import (QAbstractItemView, QDialog, QDialogButtonBox, QHBoxLayout,
                               QHeaderView, QLabel, QLineEdit, QListWidget, QListWidgetItem,
                               QPushButton, QTableWidget, QTableWidgetItem, QVBoxLayout)

from sims_core import library
from sims_core.errors import SimsError

from . import prefs


def root() -> str:
    """The library folder: the one chosen (File ▸ Library folder…), else the default."""
    chosen = prefs.get("library/root", "")
    return str(chosen) if chosen else library.default_root()


def survey_job(job, drive, lib_root):
    return library.survey(drive, lib_root, progress=job.progress, check=job.check)


def import_job(job, candidates, lib_root, drive):
    return library.import_walks(candidates, lib_root, drive, progress=job.progress,
                                check=job.check)


class Chooser(QDialog):
    """Which of the walks on a drive to import: one checkable row each."""

    def __init__(self, candidates, drive, parent=None):
        super().__init__(parent)
        self.setObjectName("importChooser")
        self.setWindowTitle("SIMS — import walks")
        self.candidates = candidates
        lay = QVBoxLayout(self)
        lay.addWidget(QLabel(f"{len(candidates)} walks are on {drive}. Import:"))
        self.list = QListWidget()
        self.list.setAccessibleName("Walks on the drive")
        for c in candidates:
            it = QListWidgetItem(c.describe())
            it.setFlags(it.flags() | Qt.ItemFlag.ItemIsUserCheckable)
            it.setCheckState(Qt.CheckState.Unchecked if c.existing else Qt.CheckState.Checked)
            it.setToolTip(c.log)
            self.list.addItem(it)
        lay.addWidget(self.list)
        b = QDialogButtonBox(QDialogButtonBox.StandardButton.Cancel)
        self.ok = b.addButton("Import", QDialogButtonBox.ButtonRole.AcceptRole)
        b.accepted.connect(self.accept)
        b.rejected.connect(self.reject)
        lay.addWidget(b)
        self.resize(620, 320)
        from . import a11y
        a11y.fill(self)

    def chosen(self) -> list:
        return [c for k, c in enumerate(self.candidates)
                if self.list.item(k).checkState() == Qt.CheckState.Checked]


class Importer:
    """The import's steps for one window (survey, choose, copy, open)."""

    def __init__(self, window):
        self.w = window
        self.last: list | None = None        # the library folders of the last import

    def ask(self):
        from PySide6.QtWidgets import QFileDialog
        path = QFileDialog.getExistingDirectory(self.w, "Import the rig's drive (or a walk "
                                                "folder) into the library", self.w._last_dir())
        if path:
            self.w._remember_dir(path)
            self.start(path)

    def start(self, drive: str, choose=None, open_after: bool = True, done=None):
        """Import the walks on `drive`. `choose(candidates)` picks (default: the chooser
        when there are several; a script's window imports them all); `done(paths)` after."""
        w = self.w
        drive = os.path.abspath(os.fspath(drive))
        lib = root()
        if os.path.commonpath([drive, os.path.abspath(lib)]) == os.path.abspath(lib):
            w.show_error(f"{drive} is inside the library ({lib}): open its walks from "
                         f"File ▸ Library")
            return None
        w._progress_title = "SIMS — importing"
        w._discovering = w.doc.run(
            survey_job, drive, lib, done=lambda cands: self._chosen(cands, drive, lib, choose,
                                                                    open_after, done),
            name=f"looking for walks on {drive}", progress=w._progress,
            cancelled=lambda: setattr(w, "_discovering", None))
        return w._discovering

    def _chosen(self, candidates, drive, lib, choose, open_after, done):
        w = self.w
        w._discovering = None
        w._end_progress()
        if choose is not None:
            picked = choose(candidates)
        elif len(candidates) == 1 or w.quiet:
            picked = candidates
        else:
            dlg = Chooser(candidates, drive, w)
            picked = dlg.chosen() if dlg.exec() == QDialog.DialogCode.Accepted else []
        if not picked:
            w.statusBar().showMessage("Nothing imported", 5000)
            return
        w._progress_title = "SIMS — importing"
        w._discovering = w.doc.run(
            import_job, picked, lib, drive,
            done=lambda res: self._imported(res, lib, open_after, done),
            name=f"importing {drive}", progress=w._progress,
            cancelled=lambda: (setattr(w, "_discovering", None), w.statusBar().showMessage(
                "Import cancelled: import the drive again to resume it", 10000)))

    def _imported(self, results, lib, open_after, done):
        w = self.w
        w._discovering = None
        w._end_progress()
        self.last = [r.path for r in results]
        new = [r for r in results if r.new]
        mb = sum(r.copied_bytes for r in new) / 1e6
        again = len(results) - len(new)
        w.statusBar().showMessage(
            f"Imported {len(new)} walk{'' if len(new) == 1 else 's'} into {lib} "
            f"({mb:,.1f} MB, every file checked)" +
            (f"; {again} already in the library" if again else ""), 15000)
        if w.library_dialog is not None:
            w.library_dialog.refresh()
        if done is not None:
            done(self.last)
        if not open_after:
            return
        if len(results) == 1:
            w.open_path(results[0].path)
        else:
            w.show_library()


def _duration(s) -> str:
    return "" if s is None else library._duration(s)


class LibraryDialog(QDialog):
    """The library's walks: date, site, duration, steps, viewpoints, photos, a thumbnail;
    searchable; opens the walk chosen."""

    COLUMNS = ("Date", "Site", "Duration", "Steps", "Viewpoints", "Photos", "Folder")

    def __init__(self, window):
        super().__init__(window)
        self.w = window
        self.setObjectName("libraryDialog")
        self.setWindowTitle("SIMS — library")
        lay = QVBoxLayout(self)
        self.where = QLabel()
        self.where.setObjectName("libraryFolder")
        self.where.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        lay.addWidget(self.where)
        self.search = QLineEdit()
        self.search.setObjectName("librarySearch")
        self.search.setPlaceholderText("Search by date, site or folder…")
        self.search.setAccessibleName("Search the library")
        self.search.setClearButtonEnabled(True)
        self.search.textChanged.connect(self._filter)
        lay.addWidget(self.search)
        self.table = QTableWidget(0, len(self.COLUMNS))
        self.table.setObjectName("libraryTable")
        self.table.setAccessibleName("Walks in the library")
        self.table.setHorizontalHeaderLabels(self.COLUMNS)
        self.table.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
        self.table.setSelectionMode(QAbstractItemView.SelectionMode.SingleSelection)
        self.table.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
        self.table.setIconSize(QSize(64, 48))
        self.table.verticalHeader().setDefaultSectionSize(52)
        self.table.verticalHeader().hide()
        self.table.horizontalHeader().setSectionResizeMode(1, QHeaderView.ResizeMode.Stretch)
        self.table.doubleClicked.connect(lambda _i: self.open_selected())
        lay.addWidget(self.table)
        row = QHBoxLayout()
        self.b_import = QPushButton("&Import drive…")
        self.b_import.clicked.connect(self.w.importer.ask)
        self.b_open = QPushButton("&Open")
        self.b_open.setDefault(True)
        self.b_open.clicked.connect(self.open_selected)
        self.b_folder = QPushButton("Show &folder")
        self.b_folder.clicked.connect(self._show_folder)
        close = QPushButton("Close")
        close.clicked.connect(self.reject)
        for b in (self.b_import, self.b_open, self.b_folder):
            row.addWidget(b)
        row.addStretch(1)
        row.addWidget(close)
        lay.addLayout(row)
        self.walks: list = []
        self.resize(860, 460)
        self.refresh()
        from . import a11y
        a11y.fill(self)

    def refresh(self):
        lib = root()
        self.walks = library.walks(lib)
        self.where.setText(f"Library folder: {lib} — {len(self.walks)} walk"
                           f"{'' if len(self.walks) == 1 else 's'}")
        t = self.table
        t.setRowCount(len(self.walks))
        for r, wk in enumerate(self.walks):
            cells = (wk["date"] or "date unknown", wk["site"] or "", _duration(wk["duration_s"]),
                     "" if wk["steps"] is None else str(wk["steps"]),
                     "" if wk["viewpoints"] is None else str(wk["viewpoints"]),
                     "" if wk["photos"] is None else str(wk["photos"]),
                     os.path.basename(wk["path"]))
            for c, text in enumerate(cells):
                it = QTableWidgetItem(text)
                if c in (2, 3, 4, 5):
                    it.setTextAlignment(Qt.AlignmentFlag.AlignRight
                                        | Qt.AlignmentFlag.AlignVCenter)
                t.setItem(r, c, it)
            if wk["thumbnail"]:
                t.item(r, 0).setIcon(QIcon(QPixmap(wk["thumbnail"])))
            t.item(r, 0).setToolTip(wk["path"])
        t.resizeColumnsToContents()
        t.horizontalHeader().setSectionResizeMode(1, QHeaderView.ResizeMode.Stretch)
        self._filter(self.search.text())
        if self.walks and not t.selectedItems():
            for r in range(t.rowCount()):
                if not t.isRowHidden(r):
                    t.selectRow(r)
                    break

    def _filter(self, text):
        for r, wk in enumerate(self.walks):
            self.table.setRowHidden(r, not library.matches(wk, text))

    def visible_walks(self) -> list:
        return [wk for r, wk in enumerate(self.walks) if not self.table.isRowHidden(r)]

    def _selected(self):
        rows = [i.row() for i in self.table.selectionModel().selectedRows()]
        rows = [r for r in rows if not self.table.isRowHidden(r)]
        return self.walks[rows[0]] if rows else None

    def open_selected(self):
        wk = self._selected()
        if wk is None:
            return
        self.accept()
        self.w.open_path(wk["path"])

    def _show_folder(self):
        from PySide6.QtCore import QUrl
        from PySide6.QtGui import QDesktopServices
        wk = self._selected()
        QDesktopServices.openUrl(QUrl.fromLocalFile(wk["path"] if wk else root()))

    def keyPressEvent(self, ev):
        if ev.key() in (Qt.Key.Key_Return, Qt.Key.Key_Enter) and self._selected():
            self.open_selected()
            return
        if ev.key() == Qt.Key.Key_Down and self.search.hasFocus():
            self.table.setFocus()
        super().keyPressEvent(ev)


def choose_root(window) -> None:
    """File ▸ Library folder…: where imported walks are kept (checked writable)."""
    from PySide6.QtWidgets import QFileDialog
    path = QFileDialog.getExistingDirectory(window, "Library folder (where imported walks "
                                            "are kept)", root())
    if not path:
        return
    try:
        library._check_root(path)
    except SimsError as e:
        window.show_error(str(e))
        return
    prefs.put("library/root", path)
    window.statusBar().showMessage(f"Library folder: {path}", 8000)
    if window.library_dialog is not None:
        window.library_dialog.refresh()
