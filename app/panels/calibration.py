"""The calibration panels: step detection and heading (thesis §4.8, §7.4–7.5).

Every widget is made from the metadata of a `Settings` field (doc, unit, lo, hi, lo_open,
choices, auto, keyword, ref), so a setting added to `sims_core.settings` appears in its panel
without new widget code; `GROUPS` says which panel a field belongs to. A widget is bound to
its field by name: a change goes to `Document.set_setting` (the undo stack), and every change
of the settings, wherever it came from (another widget, the automation surface, undo/redo,
a session), is shown back with the widget's signals blocked, so nothing echoes.
"""
from __future__ import annotations

import dataclasses
import math

from PySide6.QtCore import Qt
from PySide6.QtWidgets import (QAbstractSpinBox, QCheckBox, QDoubleSpinBox,
                               QFormLayout, QHBoxLayout, QLabel, QLineEdit, QPushButton,
                               QScrollArea, QVBoxLayout, QWidget)

from sims_core.errors import SimsError

from .. import theme

#: which panel a field belongs to: by explicit name or by name prefix (a field's metadata may
#: also say `panel="steps"` or `panel="heading"`); fields of neither (photos) have no panel
GROUPS = {
    "steps": ("step_", "leg_", "accnorm_", "accz_", "zc_", "min_step_", "stride_"),
    "heading": ("method", "gyro_bias", "still_", "declination", "mag_", "comp_", "kalman_",
                "toggle_", "adaptive_"),
}
TITLES = {"steps": "Step detection", "heading": "Heading"}

DECIMALS = 8     # shown without trailing zeros: 1e-05 reads "0.00001", not "0"
BIG = 1e12          # a spin box's stand-in for an unbounded end


def panel_of(f: dataclasses.Field) -> str | None:
    """The panel of a Settings field (None: not a calibration setting)."""
    if f.metadata.get("panel"):
        return f.metadata["panel"]
    for panel, keys in GROUPS.items():
        if any(f.name == k or (k.endswith("_") and f.name.startswith(k)) for k in keys):
            return panel
    return None


def fields_of(settings, panel: str) -> list:
    """The fields of `panel`, in the Settings' own order (read from the object's class, so a
    field added to it appears)."""
    return [f for f in dataclasses.fields(type(settings)) if panel_of(f) == panel]


def tooltip(f: dataclasses.Field) -> str:
    md = f.metadata
    parts = [f"<b>{f.name}</b>: {md.get('doc', '')}"]
    if "choices" in md:
        if md["choices"]:
            parts.append("one of " + ", ".join(md["choices"]))
    else:
        rng = f"{'(' if md.get('lo_open') else '['}{md['lo']:g}, {md['hi']:g}]"
        if md.get("unit"):
            rng += f" {md['unit']}"
        if md.get("auto"):
            rng += " or auto"
        if md.get("keyword"):
            rng += f" or {md['keyword']}"
        parts.append(f"range {rng}")
    from sims_core.settings import THESIS

    def shown(v):
        return f"{v:g}" if isinstance(v, (int, float)) else f"{v or '(none)'}"
    default = f.default
    if f.name in THESIS:     # SIMS's own default where it measured better than the thesis's
        parts.append(f"default: {shown(default)} (thesis: {shown(THESIS[f.name])})")
    else:
        # SIMS's own defaults (the adaptive method's, the leg length of Eq. 6.38) say so
        whose = "thesis default" if md.get("ref") and not md.get("own") else "default"
        parts.append(f"{whose}: {shown(default)}")
    if md.get("ref"):
        parts.append(f"thesis {md['ref']}")
    return "<br>".join(parts)


class _Spin(QDoubleSpinBox):
    """A spin box that shows 80 as "80" and 0.489 as "0.489" (no trailing zeros), and that a
    mouse wheel scrolling the panel past it does not turn unless it has been clicked."""

    def __init__(self):
        super().__init__()
        self.setFocusPolicy(Qt.FocusPolicy.StrongFocus)

    def textFromValue(self, v):
        text = f"{v:.{self.decimals()}f}"
        return text.rstrip("0").rstrip(".") if "." in text else text

    def wheelEvent(self, ev):
        if self.hasFocus():
            super().wheelEvent(ev)
        else:
            ev.ignore()         # the scroll area scrolls instead


from ..choice_box import ChoiceBox  # noqa: E402


class _Combo(ChoiceBox):
    def __init__(self):
        super().__init__()
        self.setFocusPolicy(Qt.FocusPolicy.StrongFocus)

    def wheelEvent(self, ev):
        if self.hasFocus():
            super().wheelEvent(ev)
        else:
            ev.ignore()


class _Binding:
    """One field's widgets: `show(value)` (signals blocked) and the change → document."""

    def __init__(self, panel: "CalibrationPanel", f: dataclasses.Field):
        self.panel, self.f, self.name = panel, f, f.name
        md = f.metadata
        self.spin = self.combo = self.line = self.special = None
        self.widget = QWidget()
        row = QHBoxLayout(self.widget)
        row.setContentsMargins(0, 0, 0, 0)
        tip = tooltip(f)
        if "choices" in md and md["choices"]:
            self.combo = _Combo()
            from sims_core.settings import METHOD_WORDS
            self.combo.set_choices(list(md["choices"]),
                                   METHOD_WORDS if f.name == "method" else None)
            self.combo.setObjectName(f"setting_{f.name}")
            self.combo.setToolTip(tip)
            self.combo.currentTextChanged.connect(self._changed)
            row.addWidget(self.combo, 1)
        elif "choices" in md:
            self.line = QLineEdit()
            self.line.setObjectName(f"setting_{f.name}")
            self.line.setToolTip(tip)
            self.line.setClearButtonEnabled(True)
            self.line.editingFinished.connect(self._changed)
            row.addWidget(self.line, 1)
        else:
            self.spin = _Spin()
            self.spin.setObjectName(f"setting_{f.name}")
            self.spin.setToolTip(tip)
            self.spin.setDecimals(DECIMALS)
            lo, hi = md["lo"], md["hi"]
            lo = -BIG if not math.isfinite(lo) else lo
            hi = BIG if not math.isfinite(hi) else hi
            if md.get("lo_open"):
                lo += 10 ** -DECIMALS
            self.spin.setRange(lo, hi)
            self.spin.setStepType(QAbstractSpinBox.StepType.AdaptiveDecimalStepType)
            self.spin.setKeyboardTracking(False)      # a value when typed, not per key
            self.spin.setAccelerated(True)
            if md.get("unit"):
                self.spin.setSuffix(f" {md['unit']}")
            self.spin.valueChanged.connect(self._changed)
            row.addWidget(self.spin, 1)
            word = "auto" if md.get("auto") else md.get("keyword")
            if word:
                self.special = QCheckBox(word)
                self.special.setObjectName(f"setting_{f.name}_{word}")
                self.special.setToolTip(tip)
                self.special.toggled.connect(self._changed)
                row.addWidget(self.special)
        self.label = QLabel(f.name)
        self.label.setToolTip(tip)
        # a screen reader says the setting's name, then what it does
        for w in (self.spin, self.combo, self.line, self.special):
            if w is not None:
                w.setAccessibleName(f.name.replace("_", " ") if w is not self.special
                                    else f"{f.name.replace('_', ' ')}: {w.text()}")
                w.setAccessibleDescription(md.get("doc", "") or tip)
        self.note = None
        if md.get("auto") or f.name == "step_calibration":
            self.note = QLabel("")
            self.note.setWordWrap(True)
            self.note.setObjectName(f"setting_{f.name}_estimate")
            theme.tone(self.note, "muted")

    # --- the document → the widget --------------------------------------------------------
    def value_shown(self):
        if self.combo is not None:
            return self.combo.currentText()
        if self.line is not None:
            return self.line.text().strip()
        if self.special is not None and self.special.isChecked():
            return self.special.text()
        return float(self.spin.value())

    def show(self, value) -> None:
        for w in (self.combo, self.line, self.spin, self.special):
            if w is not None:
                w.blockSignals(True)
        try:
            if self.combo is not None:
                self.combo.setCurrentText(str(value))
            elif self.line is not None:
                self.line.setText(str(value))
            else:
                word = isinstance(value, str)
                if self.special is not None:
                    self.special.setChecked(word)
                self.spin.setEnabled(not word)
                if not word:
                    self.spin.setValue(float(value))
                elif self.name.endswith("_rearm"):
                    # 'threshold': show the level in force
                    sensor = self.name[:-len("_rearm")]
                    thr = getattr(self.panel.doc.settings, f"{sensor}_threshold", None)
                    if isinstance(thr, (int, float)):
                        self.spin.setValue(float(thr))
        finally:
            for w in (self.combo, self.line, self.spin, self.special):
                if w is not None:
                    w.blockSignals(False)

    # --- the widget → the document --------------------------------------------------------
    def _changed(self, *_):
        self.panel.request(self.name, self._given(self.value_shown()))

    def _given(self, v):
        """A number typed or stepped, given to the setting's own step (119 ADC counts,
        not 118.567), as a dragged one is; a value far below the step (1e-05 where the
        default is 10 s) keeps its own three significant digits instead of becoming 0."""
        if not isinstance(v, float) or v == 0.0 or not math.isfinite(v):
            return v
        from sims_core.settings import round_to_step
        r = round_to_step(self.name, v)
        lo, hi = self.spin.minimum(), self.spin.maximum()
        if r == 0.0 or not lo <= r <= hi:
            r = float(f"{v:.3g}")
        if r != v:                  # the box shows what is used
            self.spin.blockSignals(True)
            self.spin.setValue(r)
            self.spin.blockSignals(False)
        return r


def found_words(cal) -> str:
    """What step_calibration=auto found, for the panel: the levels in use per signal."""
    unit = "counts" if cal.sensor == "legs" else "g"
    names = {0: "left", 1: "right", -1: cal.sensor}
    parts = [f"{names[c.leg]} {c.rest + c.threshold:.3g} (re-arm {c.rest + c.rearm:.3g}), "
             f"hold-off {c.hold_off_s:.2f} s" for c in cal.signals]
    small = ""
    if cal.confirms:
        weak = min(c.rest + c.weak for c in cal.signals)
        small = (f". Smaller swings from {weak:.3g} {unit} count as steps where the trunk "
                 f"moves (|a| off its rest by {cal.moving_g:.2f} g): a bout's first and last "
                 f"steps, steps turning on the spot; a foot shuffled standing still does not")
    return (f"in use, found from the walk ({unit}): " + "; ".join(parts) + small
            + ". The thresholds, re-arm levels and min_step_interval_s below are not used; "
            "drag the step signal's line to fix them.")


class CalibrationPanel(QWidget):
    """One panel (`"steps"` or `"heading"`): its settings in groups, those the chosen method
    and detector use (the others on request), with a search, a mark and a reset on each
    value changed from the preset in force, and a reset of the whole panel."""

    def __init__(self, doc, panel: str, parent=None):
        super().__init__(parent)
        from PySide6.QtWidgets import QGroupBox, QToolButton
        from sims_core.settings import SETTING_GROUPS, group_of
        self.doc, self.panel = doc, panel
        self.setObjectName(f"calibration_{panel}")
        self.bindings: dict[str, _Binding] = {}
        self.search = QLineEdit()
        self.search.setObjectName(f"calibration_{panel}_search")
        self.search.setPlaceholderText("Search the settings…")
        self.search.setAccessibleName(f"Search the {TITLES.get(panel, panel).lower()} "
                                      f"settings")
        self.search.setClearButtonEnabled(True)
        self.search.textChanged.connect(lambda _t: self._filter())
        self.show_all = QCheckBox("Show the settings not in use")
        self.show_all.setObjectName(f"calibration_{panel}_all")
        self.show_all.setToolTip("Also the constants of the other methods and detectors "
                                 "(they wait, unchanged, until one is chosen)")
        self.show_all.toggled.connect(lambda _on: self._filter())
        inner = QWidget()
        column = QVBoxLayout(inner)
        column.setContentsMargins(0, 0, 0, 0)
        self.groups: dict[str, QGroupBox] = {}
        self.forms: dict[str, QFormLayout] = {}
        titles = [t for p, t, _k in SETTING_GROUPS if p == panel]
        fields = fields_of(doc.settings, panel)
        for f in fields:                  # a field of no group: a group of its own name
            g = group_of(f.name)
            if g is None or g not in titles:
                titles.append("Other")
                break
        for t in titles:
            box = QGroupBox(t)
            box.setObjectName(f"group_{panel}_{t}")
            form = QFormLayout(box)
            form.setFieldGrowthPolicy(QFormLayout.FieldGrowthPolicy.AllNonFixedFieldsGrow)
            form.setLabelAlignment(Qt.AlignmentFlag.AlignRight)
            self.groups[t], self.forms[t] = box, form
            column.addWidget(box)
        column.addStretch(1)
        self.form = None                  # (one form per group: `forms`)
        self.resets: dict[str, QToolButton] = {}
        for f in fields:
            b = _Binding(self, f)
            self.bindings[f.name] = b
            g = group_of(f.name)
            form = self.forms.get(g if g in self.forms else "Other")
            r = QToolButton()
            r.setText("↺")
            r.setObjectName(f"reset_{f.name}")
            r.setAccessibleName(f"Reset {f.name.replace('_', ' ')}")
            r.setAutoRaise(True)
            r.clicked.connect(lambda _=False, n=f.name: self.reset_one(n))
            b.widget.layout().addWidget(r)
            self.resets[f.name] = r
            form.addRow(b.label, b.widget)
            if b.note is not None:
                form.addRow("", b.note)
        scroll = QScrollArea()
        scroll.setWidgetResizable(True)
        scroll.setWidget(inner)
        scroll.setFrameShape(QScrollArea.Shape.NoFrame)
        self.message = QLabel("")
        self.message.setObjectName(f"calibration_{panel}_message")
        self.message.setWordWrap(True)
        theme.tone(self.message, "error")
        self.reset = QPushButton("Reset to the defaults")
        self.reset.setObjectName(f"calibration_{panel}_reset")
        self.reset.setToolTip(f"Every {TITLES.get(panel, panel).lower()} setting back to its "
                              "value in the preset in force (the status bar names it; "
                              "Settings ▸ Preset to choose another); one undoable step")
        self.reset.clicked.connect(self.reset_defaults)
        lay = QVBoxLayout(self)
        lay.setContentsMargins(4, 4, 4, 4)
        top = QHBoxLayout()
        top.addWidget(self.search, 1)
        top.addWidget(self.show_all)
        lay.addLayout(top)
        lay.addWidget(scroll, 1)
        lay.addWidget(self.message)
        lay.addWidget(self.reset)
        doc.settingsChanged.connect(self.refresh)
        doc.loaded.connect(self.refresh)
        doc.routeChanged.connect(self._estimates)
        self.refresh()

    # --- what is shown ---------------------------------------------------------------------
    def shown_names(self) -> list:
        """The settings whose rows show now (in use, or all; matching the search)."""
        return [n for n, b in self.bindings.items() if b.widget.isVisibleTo(self)]

    def _filter(self) -> None:
        from sims_core.settings import used
        s = self.doc.settings
        words = self.search.text().lower().split()
        for name, b in self.bindings.items():
            hay = f"{name} {name.replace('_', ' ')} {b.f.metadata.get('doc', '')}".lower()
            on = (self.show_all.isChecked() or bool(words) or used(name, s)) and \
                all(w in hay for w in words)
            for form in self.forms.values():
                row = form.getWidgetPosition(b.widget)[0]
                if row >= 0:
                    form.setRowVisible(row, on)
                    if b.note is not None:
                        form.setRowVisible(row + 1, on and bool(b.note.text()))
        for t, box in self.groups.items():
            form = self.forms[t]
            box.setVisible(any(form.isRowVisible(k) for k in range(form.rowCount())))

    def _marks(self) -> None:
        """A value changed from the preset in force: its name bold with a dot, and its own
        reset."""
        from sims_core.settings import nearest_preset, preset
        s = self.doc.settings
        name_of = nearest_preset(s)
        base = preset(name_of)
        for name, b in self.bindings.items():
            default = getattr(base, name)
            changed = getattr(s, name) != default
            b.label.setText(f"● {name}" if changed else name)
            f = b.label.font()
            f.setBold(changed)
            b.label.setFont(f)
            r = self.resets[name]
            r.setVisible(changed)
            r.setToolTip(f"Back to the {name_of} preset's {default!r}")
            b.label.setAccessibleName(f"{name} (changed from the {name_of} preset's "
                                      f"{default!r})" if changed else name)

    def reset_one(self, name: str) -> None:
        """One setting back to the preset in force (one undoable step)."""
        from sims_core.settings import nearest_preset, preset
        self.request(name, getattr(preset(nearest_preset(self.doc.settings)), name))

    def widget(self, name: str):
        """The main widget of a setting (spin box, combo box or line edit)."""
        b = self.bindings[name]
        return b.spin or b.combo or b.line

    def refresh(self) -> None:
        s = self.doc.settings
        for name, b in self.bindings.items():
            b.show(getattr(s, name))
        self._estimates()
        self._marks()
        self._filter()

    def _estimates(self):
        p = self.doc.processed
        for name, b in self.bindings.items():
            if b.note is None:
                continue
            if name == "gyro_bias" and p is not None and self.doc.settings.gyro_bias == "auto":
                b.note.setText(f"estimate in use: {p.gyro_bias:+.3f} {b.f.metadata['unit']}")
            elif name == "step_calibration" and p is not None and p.steps.calibration:
                b.note.setText(found_words(p.steps.calibration))
            else:
                b.note.setText("")

    def request(self, name: str, value) -> None:
        """A widget's change: to the document's one settings path (undoable)."""
        self.message.setText("")
        try:
            self.doc.set_setting(name, value)
        except SimsError as e:
            self.message.setText(str(e))
            self.bindings[name].show(getattr(self.doc.settings, name))   # back to the truth

    def reset_defaults(self) -> None:
        """The panel's settings back to the preset in force (the one they differ least
        from: the status bar names it), one undoable step."""
        from sims_core.settings import nearest_preset, preset
        s = self.doc.settings
        base = preset(nearest_preset(s))
        defaults = {f.name: getattr(base, f.name) for f in fields_of(s, self.panel)}
        self.message.setText("")
        try:
            self.doc.replace_settings(s.replace(**defaults),
                                      f"reset {TITLES.get(self.panel, self.panel).lower()}")
        except SimsError as e:
            self.message.setText(str(e))
