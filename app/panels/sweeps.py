"""The sweeps panel (thesis §4.8, §7.4–7.5, Figures 7–12 and 66–75): one setting over a
range of values on a set of walks, the metric's mean ± one standard deviation per value as
error bars, the best value marked, "apply best" to take it.

The sweep is `sims_core.analysis.walk_sweep.sweep_walks`, the very call behind `sims calibrate`,
so the panel's result is the dict `sims calibrate --json` writes for the same arguments. It
runs on the thread pool with progress per walk and a cancel that stops it after the walk in
hand; the window stays live meanwhile. Results export as CSV (value, mean, sd, n, then one
column per walk) and PNG through the document's output guard, which refuses a file of any
walk being swept.
"""
from __future__ import annotations

import csv
import dataclasses
import io
import math
import os

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt
from PySide6.QtWidgets import (QComboBox, QDoubleSpinBox, QFileDialog, QFormLayout,
                               QHBoxLayout, QLabel, QProgressBar, QPushButton, QVBoxLayout,
                               QWidget)

from sims_core.errors import SimsError
from sims_core.settings import METHODS, Settings, numeric_names

from sims_core.words import plural
from .. import prefs
from .running import RunControls
from .walks import WalkList

BIG = 1e9


def sweep_job(job, walks, setting, values, metric, settings, method):
    """The sweep, stopping after the current walk when cancelled."""
    from sims_core.analysis.walk_sweep import sweep_walks
    job.progress(0, len(walks), f"sweeping {setting} over {len(values)} values")

    def progress(i, n, name):
        job.progress(i, n, f"{name} ({i} of {n})")
        job.check()
    return sweep_walks(walks, setting, values, metric, settings, method, progress=progress)


def sweep_csv(result: dict) -> str:
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    walks = list(result["per_walk"])
    w.writerow([result["setting"], f"mean {result['metric']}", "sd", "n", *walks])
    for j, v in enumerate(result["values"]):
        w.writerow([v, _cell(result["mean"][j]), _cell(result["sd"][j]), result["n"][j],
                    *(_cell(result["per_walk"][k][j]) for k in walks)])
    return out.getvalue()


def _cell(v):
    return "" if v is None or (isinstance(v, float) and not math.isfinite(v)) else v


def _meta(name: str) -> dict:
    return next(f.metadata for f in dataclasses.fields(Settings) if f.name == name)


class SweepsPanel(QWidget):
    def set_dark(self, dark: bool) -> None:
        """The plot in the dark (or light) theme."""
        from .. import theme
        theme.style_plot(self.plot, dark)

    def __init__(self, doc, parent=None):
        super().__init__(parent)
        self.doc = doc
        self.setObjectName("sweepsPanel")
        self.result: dict | None = None
        self.last_error: str | None = None
        self.task = None
        self.walks = WalkList(doc)

        self.setting = QComboBox()
        self.setting.setObjectName("sweepSetting")
        for name in numeric_names():
            if name not in ("photo_offset_s",):
                self.setting.addItem(name)
        self.start, self.stop, self.step = (self._spin(n) for n in ("start", "stop", "step"))
        self.metric_box = QComboBox()
        self.metric_box.setObjectName("sweepMetric")
        from sims_core.analysis import metrics
        self.metric_box.addItem("default for the setting", None)
        for m in metrics.METRICS:
            self.metric_box.addItem(m, m)
        self.method = QComboBox()
        self.method.setObjectName("sweepMethod")
        self.method.addItem("the one the setting tunes", None)
        for m in METHODS:
            self.method.addItem(m, m)
        self.setting.currentTextChanged.connect(self._setting_chosen)

        self.run_btn = QPushButton("Run sweep")
        self.run_btn.setObjectName("sweepRun")
        self.run_btn.clicked.connect(self.run)
        self.cancel_btn = QPushButton("Cancel")
        self.cancel_btn.clicked.connect(self.cancel)
        self.progress = QProgressBar()
        self.controls = RunControls(self.run_btn, self.cancel_btn, self.progress)
        self.apply_btn = QPushButton("Apply best")
        self.apply_btn.setObjectName("sweepApplyBest")
        self.apply_btn.setToolTip("Set the setting to the best value (undoable)")
        self.apply_btn.clicked.connect(self.apply_best)
        self.csv_btn = QPushButton("Export CSV…")
        self.csv_btn.clicked.connect(lambda: self._export("csv"))
        self.png_btn = QPushButton("Export PNG…")
        self.png_btn.clicked.connect(lambda: self._export("png"))
        for b in (self.apply_btn, self.csv_btn, self.png_btn):
            b.setEnabled(False)

        self.plot = pg.PlotWidget(background="#fbfbf8")
        self.plot.setObjectName("sweepPlot")
        self.plot.showGrid(x=True, y=True, alpha=0.2)
        self.plot.getAxis("left").enableAutoSIPrefix(False)
        self.plot.getAxis("bottom").enableAutoSIPrefix(False)
        self.bars = pg.ErrorBarItem(pen=pg.mkPen("#0072B2", width=1.2), beam=0.0)
        self.mean = pg.PlotDataItem(pen=pg.mkPen("#0072B2", width=1.5), symbol="o",
                                    symbolSize=5, symbolBrush="#0072B2", symbolPen=None)
        self.best = pg.ScatterPlotItem(size=16, symbol="star", brush=pg.mkBrush("#D55E00"),
                                       pen=pg.mkPen("#202020"))
        self.current = pg.InfiniteLine(angle=90, pen=pg.mkPen("#7f7f7f", width=1,
                                                              style=Qt.PenStyle.DashLine),
                                       label="now", labelOpts=dict(position=0.95,
                                                                   color="#606060"))
        for item in (self.bars, self.mean, self.best, self.current):
            self.plot.addItem(item)
        self.current.setVisible(False)
        self.summary = QLabel("Choose walks, a setting and a range, then Run sweep.")
        self.summary.setObjectName("sweepSummary")
        self.summary.setWordWrap(True)

        form = QFormLayout()
        form.addRow("Setting", self.setting)
        form.addRow("From", self.start)
        form.addRow("To", self.stop)
        form.addRow("Step", self.step)
        form.addRow("Metric", self.metric_box)
        form.addRow("Method", self.method)
        buttons = QHBoxLayout()
        for b in (self.run_btn, self.cancel_btn, self.apply_btn):
            buttons.addWidget(b)
        buttons.addStretch(1)
        exports = QHBoxLayout()
        for b in (self.csv_btn, self.png_btn):
            exports.addWidget(b)
        exports.addStretch(1)
        lay = QVBoxLayout(self)
        lay.setContentsMargins(4, 4, 4, 4)
        lay.addWidget(QLabel("Walks"))
        lay.addWidget(self.walks)
        lay.addLayout(form)
        lay.addLayout(buttons)
        lay.addLayout(exports)
        lay.addWidget(self.progress)
        lay.addWidget(self.summary)
        self.plot.setMinimumHeight(150)
        lay.addWidget(self.plot, 1)
        doc.settingsChanged.connect(self._show_current)
        last = prefs.get("sweep/setting", "leg_threshold")
        self.setting.setCurrentText(last if last in numeric_names() else "leg_threshold")
        self._setting_chosen(self.setting.currentText())

    def _spin(self, name) -> QDoubleSpinBox:
        s = QDoubleSpinBox()
        s.setObjectName(f"sweep_{name}")
        s.setDecimals(4)
        s.setRange(-BIG, BIG)
        s.setMinimumWidth(120)
        s.setKeyboardTracking(False)
        return s

    # --- the form -------------------------------------------------------------------------
    def _setting_chosen(self, name: str) -> None:
        """A range around the current value, inside the setting's own limits."""
        if not name:
            return
        md = _meta(name)
        cur = getattr(self.doc.settings, name)
        cur = float(cur) if isinstance(cur, (int, float)) else float(
            getattr(self.doc.settings, name.replace("_rearm", "_threshold"), 0.0)
            if name.endswith("_rearm") else 0.0)
        lo, hi = md.get("lo", -BIG), md.get("hi", BIG)
        span = abs(cur) * 0.5 or 1.0
        a = max(cur - span, lo if math.isfinite(lo) else -BIG)
        b = min(cur + span, hi if math.isfinite(hi) else BIG)
        if md.get("lo_open") and a <= lo:
            a = lo + span / 20
        unit = md.get("unit", "")
        for w in (self.start, self.stop, self.step):
            w.setSuffix(f" {unit}" if unit and w is not self.step else "")
            w.setToolTip(md.get("doc", ""))
        self.start.setValue(round(a, 4))
        self.stop.setValue(round(b, 4))
        self.step.setRange(1e-4, BIG)
        self.step.setValue(round((b - a) / 20, 4) or 1.0)
        self.setting.setToolTip(md.get("doc", ""))
        self._show_current()

    def set_form(self, setting, start, stop, step, metric=None, method=None) -> None:
        self.setting.setCurrentText(setting)
        if self.setting.currentText() != setting:
            raise SimsError(f"{setting}: not a setting a sweep can vary")
        self.start.setValue(float(start))
        self.stop.setValue(float(stop))
        self.step.setValue(float(step))
        self.metric_box.setCurrentIndex(max(0, self.metric_box.findData(metric)))
        self.method.setCurrentIndex(max(0, self.method.findData(method)))

    def values(self):
        from sims_core.analysis.walk_sweep import parse_range
        return parse_range(f"{self.start.value():.12g}:{self.stop.value():.12g}:"
                           f"{self.step.value():.12g}")

    # --- running ----------------------------------------------------------------------------
    def run(self) -> None:
        if self.task is not None:
            return
        walks = list(self.doc.lab_walks)
        if not walks:
            self.window().show_error("Add walk folders to sweep first (Add folders…).")
            return
        try:
            values = self.values()
            from sims_core.analysis import sweep as sw
            sw.plan_sweep(self.setting.currentText(), values, self.metric_box.currentData(),
                          self.doc.settings, self.method.currentData())
        except SimsError as e:
            self.window().show_error(str(e))
            return
        prefs.put("sweep/setting", self.setting.currentText())
        self.last_error = None
        self.controls.started(len(walks))
        self.summary.setText(f"Sweeping {self.setting.currentText()} over {len(values)} "
                             f"values on {plural(len(walks), 'walk')}…")
        self._swept = walks
        self.task = self.doc.run(sweep_job, walks, self.setting.currentText(), values,
                                 self.metric_box.currentData(), self.doc.settings,
                                 self.method.currentData(), done=self._done,
                                 name="the sweep", progress=self._progress,
                                 failed=self._failed, cancelled=self._cancelled)

    def cancel(self) -> None:
        if self.task is not None:
            self.task.cancel()
            self.summary.setText("Cancelling after the walk in hand…")

    def _progress(self, i, n, text) -> None:
        self.controls.progress(i, n, text)

    def _finish(self) -> None:
        self.task = None
        self.controls.finished()

    def _cancelled(self) -> None:
        self._finish()
        self.summary.setText("Sweep cancelled; the previous result (if any) is kept.")

    def _failed(self, message: str) -> None:
        self._finish()
        self.summary.setText(f"Sweep failed: {message}")
        self.last_error = message
        self.window().show_error(f"The sweep failed: {message}")

    def _done(self, result: dict) -> None:
        self._finish()
        self.result = result
        self._draw()

    # --- the result -------------------------------------------------------------------------
    def _draw(self) -> None:
        r = self.result
        x = np.asarray(r["values"], dtype=float)
        mean = np.array([np.nan if v is None else v for v in r["mean"]], dtype=float)
        sd = np.array([np.nan if v is None else v for v in r["sd"]], dtype=float)
        ok = np.isfinite(mean)
        sd_ok = np.where(np.isfinite(sd), sd, 0.0)
        self.bars.setData(x=x[ok], y=mean[ok], height=2 * sd_ok[ok])
        self.mean.setData(x[ok], mean[ok])
        b = r["best"]
        self.best.setData([b["value"]], [b["mean"]]) if b["value"] is not None else \
            self.best.setData([], [])
        unit = _meta(r["setting"]).get("unit", "")
        self.plot.setLabel("bottom", r["setting"] + (f" ({unit})" if unit else ""))
        self.plot.setLabel("left", f"{r['metric']} (mean ± sd)")
        self.plot.autoRange()
        skipped = f"; {plural(len(r['skipped']), 'walk')} skipped" if r.get("skipped") else ""
        self.summary.setText(
            f"{r['setting']} on {plural(len(r['walks']), 'walk')}, {r['method']}, {r['metric']}: "
            f"best {b['value']:g} (mean {b['mean']:.4g} ± {b['sd']:.3g}){skipped} · "
            f"{r['elapsed_s']:.1f} s")
        for w in (self.apply_btn, self.csv_btn, self.png_btn):
            w.setEnabled(True)
        self._show_current()

    def _show_current(self) -> None:
        name = self.result["setting"] if self.result else self.setting.currentText()
        v = getattr(self.doc.settings, name, None) if name else None
        on = isinstance(v, (int, float)) and self.result is not None
        self.current.setVisible(on)
        if on:
            self.current.setValue(float(v))

    def apply_best(self) -> None:
        if not self.result or self.result["best"]["value"] is None:
            return
        try:
            self.doc.set_setting(self.result["setting"], self.result["best"]["value"])
        except SimsError as e:
            self.window().show_error(str(e))

    def outputs(self):
        """The document's output guard, refusing the swept walks' files as well."""
        out = self.doc.outputs()
        for w in getattr(self, "_swept", None) or self.doc.lab_walks:
            for name in ("", "walk.dat", "reference.txt"):
                out.add_input(os.path.join(w, name) if name else w)
        return out

    def export_csv(self, path: str) -> str:
        if not self.result:
            raise SimsError("no sweep to export: run one first")
        return self.outputs().write_text(path, sweep_csv(self.result))

    def export_png(self, path: str) -> str:
        if not self.result:
            raise SimsError("no sweep to export: run one first")
        import pyqtgraph.exporters as pe
        from ..exports import _save_qimage
        ex = pe.ImageExporter(self.plot.plotItem)
        ex.parameters()["width"] = max(1200, 2 * self.plot.width())
        img = ex.export(toBytes=True)
        out = self.outputs()
        out.check(path)
        return _save_qimage(img, out, path)

    def _export(self, kind: str) -> None:
        name = f"sweep-{self.result['setting']}.{kind}" if self.result else f"sweep.{kind}"
        start = os.path.join(prefs.get("sweep/export_dir", os.path.expanduser("~")), name)
        path, _ = QFileDialog.getSaveFileName(self, f"Export the sweep as {kind.upper()}",
                                              start, f"{kind.upper()} (*.{kind})")
        if not path:
            return
        prefs.put("sweep/export_dir", os.path.dirname(path))
        try:
            (self.export_csv if kind == "csv" else self.export_png)(path)
            self.window().statusBar().showMessage(f"Sweep saved to {path}", 8000)
        except SimsError as e:
            self.window().show_error(str(e))
