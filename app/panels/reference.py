"""Reference annotations (thesis §4.8, §7.4–7.6): the walk's ELAN export as ground truth.

The upper part shows, for the open walk, the step count against the reference's steps, the
turn error (corners are 90° unless annotated otherwise), the heading stability along the
straight segments and the loop closure — `sims_core.analysis.evaluation.evaluate`, again
after every settings change, so a threshold dragged in the signal plot shows its step error
at once. A walk folder holding `reference.txt` loads it when the walk opens.

The lower part compares the heading methods across the lab's walk folders: one metric per
method per walk, mean ± sd per method and the paired tests (t and Wilcoxon, Šidák-adjusted)
of `evaluation.compare_methods`, in a background task with progress and cancel.
"""
from __future__ import annotations

import os

from PySide6.QtWidgets import (QComboBox, QFileDialog, QFormLayout, QHBoxLayout, QLabel,
                               QProgressBar, QPushButton, QTableWidget, QTableWidgetItem,
                               QVBoxLayout, QWidget)

from sims_core.errors import SimsError
from sims_core.processing.steps import route_unit

from .. import prefs, theme
from .running import RunControls
from .walks import WalkList

ROWS = (("steps", "Steps detected / reference"), ("step_error", "Step error"),
        ("turn_error_deg", "Turn error"), ("turn_wrong_direction", "Turns the wrong way"),
        ("stability_deg", "Heading stability (sd on straights)"),
        ("straight_heading_error_deg", "Straight heading offset"),
        ("loop_closure_percent", "Loop closure"))


def _fmt(v, unit="", digits=2) -> str:
    if v is None:
        return "—"
    if isinstance(v, int):
        return f"{v}{unit}"
    return f"{v:.{digits}f}{unit}"


def compare_job(job, walks, settings, metric):
    from sims_core.analysis.evaluation import compare_methods

    def progress(i, n, name):
        job.progress(i, n, f"{name} ({i} of {n})")
        job.check()
    return compare_methods(walks, settings, metric, progress=progress)


class ReferencePanel(QWidget):
    def __init__(self, doc, parent=None):
        super().__init__(parent)
        self.doc = doc
        self.setObjectName("referencePanel")
        self.file = QLabel("No reference loaded.")
        self.file.setObjectName("referenceFile")
        self.file.setWordWrap(True)
        load = QPushButton("Load ELAN export…")
        load.setObjectName("referenceLoad")
        load.clicked.connect(self._browse)
        self.remove_btn = QPushButton("Remove")
        self.remove_btn.clicked.connect(doc.remove_reference)
        top = QHBoxLayout()
        top.addWidget(load)
        top.addWidget(self.remove_btn)
        top.addStretch(1)
        form = QFormLayout()
        self.values = {}
        for key, label in ROWS:
            v = QLabel("—")
            v.setObjectName(f"reference_{key}")
            form.addRow(label, v)
            self.values[key] = v
        self.notes = QLabel("")
        self.notes.setWordWrap(True)
        theme.tone(self.notes, "warning")

        # the method comparison across walks
        self.walks = WalkList(doc)
        self.metric_box = QComboBox()
        self.metric_box.setObjectName("compareMetric")
        from sims_core.analysis import metrics
        for m in metrics.METRICS:
            self.metric_box.addItem(m)
        self.metric_box.setCurrentText("loop_closure_percent")
        self.compare_btn = QPushButton("Compare methods")
        self.compare_btn.setObjectName("compareRun")
        self.compare_btn.clicked.connect(self.compare)
        self.cancel_btn = QPushButton("Cancel")
        self.cancel_btn.clicked.connect(self.cancel)
        self.progress = QProgressBar()
        self.controls = RunControls(self.compare_btn, self.cancel_btn, self.progress)
        self.summary_table = QTableWidget(0, 3)
        self.summary_table.setObjectName("compareSummary")
        self.summary_table.setHorizontalHeaderLabels(["n", "mean", "sd"])
        self.pairs_table = QTableWidget(0, 5)
        self.pairs_table.setObjectName("comparePairs")
        self.pairs_table.setHorizontalHeaderLabels(
            ["pair", "mean difference", "p (t, Šidák)", "p (Wilcoxon, Šidák)", "significant"])
        for t in (self.summary_table, self.pairs_table):
            t.setEditTriggers(QTableWidget.EditTrigger.NoEditTriggers)
            t.horizontalHeader().setStretchLastSection(True)
        self.comparison: dict | None = None
        self.task = None
        crow = QHBoxLayout()
        crow.addWidget(QLabel("Metric"))
        crow.addWidget(self.metric_box, 1)
        crow.addWidget(self.compare_btn)
        crow.addWidget(self.cancel_btn)

        lay = QVBoxLayout(self)
        lay.setContentsMargins(4, 4, 4, 4)
        lay.addWidget(self.file)
        lay.addLayout(top)
        lay.addLayout(form)
        lay.addWidget(self.notes)
        lay.addWidget(QLabel("<b>Methods across walks</b>"))
        lay.addWidget(self.walks)
        lay.addLayout(crow)
        lay.addWidget(self.progress)
        lay.addWidget(self.summary_table, 1)
        lay.addWidget(self.pairs_table, 1)
        doc.referenceChanged.connect(self._show)
        doc.loaded.connect(self._show)
        self._show()

    # --- the open walk ----------------------------------------------------------------------
    def _browse(self) -> None:
        start = os.path.dirname(self.doc.log_path) if self.doc.log_path else \
            prefs.get("reference_dir", os.path.expanduser("~"))
        path, _ = QFileDialog.getOpenFileName(self, "ELAN export (tab-delimited text)", start,
                                              "ELAN exports (*.txt *.tsv *.csv);;All files (*)")
        if not path:
            return
        prefs.put("reference_dir", os.path.dirname(path))
        try:
            self.doc.load_reference(path)
        except SimsError as e:
            self.window().show_error(str(e))

    def _show(self) -> None:
        d = self.doc
        ev = d.evaluation
        self.remove_btn.setEnabled(d.reference is not None)
        if d.reference is None or ev is None:
            self.file.setText("No reference loaded: load the walk's ELAN export (steps, "
                              "turns, straights) to see the errors as settings change.")
            for v in self.values.values():
                v.setText("—")
            self.notes.setText("")
            return
        self.file.setText(f"Reference: {d.reference_path}")
        if "error" in ev:
            self.notes.setText(ev["error"])
            return
        unit = route_unit(d.settings)
        ref = ev.get("reference_steps")
        self.values["steps"].setText(f"{ev['step_count']} / {_fmt(ref)}")
        self.values["step_error"].setText(
            "—" if ev["step_error"] is None else
            f"{ev['step_error']:+d} ({ev['step_error_percent']:+.1f} %)"
            if ev["step_error_percent"] is not None else f"{ev['step_error']:+d}")
        self.values["turn_error_deg"].setText(_fmt(ev.get("turn_error_deg"), "°"))
        self.values["turn_wrong_direction"].setText(_fmt(ev.get("turn_wrong_direction")))
        self.values["stability_deg"].setText(_fmt(ev.get("stability_deg"), "°"))
        self.values["straight_heading_error_deg"].setText(
            _fmt(ev.get("straight_heading_error_deg"), "°"))
        lc = ev.get("loop_closure_percent")
        self.values["loop_closure_percent"].setText(
            "—" if lc is None else f"{lc:.2f} % ({ev['loop_closure_error']:.2f} {unit} of "
                                   f"{ev['path_length']:.1f})")
        self.notes.setText("\n".join(ev.get("notes", [])[:4]))

    def shown(self) -> dict:
        """What the panel shows, by row key (tests)."""
        return {k: v.text() for k, v in self.values.items()}

    # --- the comparison ---------------------------------------------------------------------
    def compare(self) -> None:
        if self.task is not None:
            return
        walks = list(self.doc.lab_walks)
        if not walks:
            self.window().show_error("Add walk folders to compare first (Add folders…).")
            return
        self.controls.started(len(walks))
        self.task = self.doc.run(compare_job, walks, self.doc.settings,
                                 self.metric_box.currentText(), done=self._compared,
                                 name="comparing the methods", progress=self._progress,
                                 failed=self._failed, cancelled=self._finish)

    def cancel(self) -> None:
        if self.task is not None:
            self.task.cancel()

    def _progress(self, i, n, text) -> None:
        self.controls.progress(i, n, text)

    def _finish(self) -> None:
        self.task = None
        self.controls.finished()

    def _failed(self, message: str) -> None:
        self._finish()
        self.window().show_error(f"The comparison failed: {message}")

    def _compared(self, result: dict) -> None:
        self._finish()
        self.comparison = result
        methods = result["methods"]
        t = self.summary_table
        t.setRowCount(len(methods))
        t.setVerticalHeaderLabels(methods)
        for i, m in enumerate(methods):
            s = result["summary"][m]
            for j, key in enumerate(("n", "mean", "sd")):
                t.setItem(i, j, QTableWidgetItem(_fmt(s.get(key), digits=3)))
        p = self.pairs_table
        rows = result["pairwise"]
        p.setRowCount(len(rows))
        for i, r in enumerate(rows):
            cells = (f"{r['a']} − {r['b']}", _fmt(r.get("mean_difference"), digits=3),
                     _fmt(r.get("p_t_sidak"), digits=3), _fmt(r.get("p_wilcoxon_sidak"),
                                                              digits=3),
                     "yes" if r.get("significant_t") or r.get("significant_wilcoxon")
                     else "no")
            for j, c in enumerate(cells):
                p.setItem(i, j, QTableWidgetItem(c))
        p.resizeColumnsToContents()
