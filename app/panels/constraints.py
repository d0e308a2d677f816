"""The route's constraints (sims_core/processing/correction.py): what the inspector knows of
the route, each with the residual it leaves. Pin the selected viewpoint by typed metres
(or drag its marker on the route), mark the walk closed, mark two viewpoints as the same
place; remove any. Every change is one undoable step and the route is solved again."""
from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtWidgets import (QAbstractItemView, QCheckBox, QDialog, QDialogButtonBox,
                               QDoubleSpinBox, QFormLayout, QHBoxLayout, QHeaderView, QLabel,
                               QPushButton, QSpinBox, QTreeWidget, QTreeWidgetItem,
                               QVBoxLayout, QWidget)

from sims_core.errors import SimsError
from sims_core.words import plural


class PinDialog(QDialog):
    """Where a viewpoint really is, in metres (x east, y north of the route's frame)."""

    def __init__(self, i: int, x: float, y: float, parent=None):
        super().__init__(parent)
        self.setWindowTitle(f"Pin viewpoint {i + 1}")
        self.x, self.y = (QDoubleSpinBox() for _ in range(2))
        for box, v in ((self.x, x), (self.y, y)):
            box.setRange(-1e6, 1e6)
            box.setDecimals(2)
            box.setSuffix(" m")
            box.setValue(v)
        form = QFormLayout(self)
        form.addRow(QLabel(f"Where viewpoint {i + 1} really is, in metres on the route's "
                           f"axes (the floor plan's, once it is aligned):"))
        form.addRow("east (x)", self.x)
        form.addRow("north (y)", self.y)
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Ok
                                   | QDialogButtonBox.StandardButton.Cancel)
        buttons.accepted.connect(self.accept)
        buttons.rejected.connect(self.reject)
        form.addRow(buttons)


class ConstraintsPanel(QWidget):
    def __init__(self, doc, window=None, parent=None):
        super().__init__(parent)
        self.doc, self.window = doc, window
        self.setObjectName("constraintsPanel")
        self.closed = QCheckBox("The walk ends where it began")
        self.closed.setObjectName("closedWalk")
        self.closed.setToolTip("The route is solved again so that its end meets its start")
        self.closed.toggled.connect(self._closed)
        self.pin = QPushButton("Pin selected…")
        self.pin.setObjectName("pinViewpoint")
        self.pin.setToolTip("Type where the selected viewpoint really is (or drag its marker "
                            "on the route)")
        self.pin.clicked.connect(self._pin)
        self.other = QSpinBox()
        self.other.setObjectName("samePlaceOther")
        self.other.setPrefix("viewpoint ")
        self.other.setMinimum(1)
        self.same = QPushButton("Same place as")
        self.same.setObjectName("samePlace")
        self.same.setToolTip("The selected viewpoint and the one beside are the same spot "
                             "(two passes)")
        self.same.clicked.connect(self._same)
        self.remove = QPushButton("Remove")
        self.remove.setObjectName("removeConstraint")
        self.remove.clicked.connect(self._remove)
        self.show_walked = QCheckBox("Show the route as walked")
        self.show_walked.setChecked(True)
        self.show_walked.setToolTip("The uncorrected route, faint and dotted beneath")
        self.tree = QTreeWidget()
        self.tree.setObjectName("constraintsTree")
        self.tree.setHeaderLabels(["constraint", "residual"])
        self.tree.setRootIsDecorated(False)
        self.tree.setSelectionMode(QAbstractItemView.SelectionMode.SingleSelection)
        self.tree.itemSelectionChanged.connect(self._enable)
        head = self.tree.header()
        head.setStretchLastSection(False)
        head.setSectionResizeMode(0, QHeaderView.ResizeMode.Stretch)
        head.setSectionResizeMode(1, QHeaderView.ResizeMode.ResizeToContents)
        self.info = QLabel("")
        self.info.setWordWrap(True)
        # suggested revisits: found from the photos, each accepted or rejected by the user
        self.suggest = QPushButton("Suggest revisits")
        self.suggest.setObjectName("suggestRevisits")
        self.suggest.setToolTip("Look for viewpoints that are one spot on two passes: close "
                                "as walked, with photos that face the same way and look "
                                "alike. Nothing is applied until you accept it")
        self.suggest.clicked.connect(self._suggest)
        self.suggestions = QTreeWidget()
        self.suggestions.setObjectName("revisitsTree")
        self.suggestions.setHeaderLabels(["suggested revisit (as walked)", "alike"])
        self.suggestions.setRootIsDecorated(False)
        self.suggestions.setWordWrap(True)
        self.suggestions.itemSelectionChanged.connect(self._enable)
        for tree in (self.suggestions,):
            h = tree.header()
            h.setStretchLastSection(False)
            h.setSectionResizeMode(0, QHeaderView.ResizeMode.Stretch)
            h.setSectionResizeMode(1, QHeaderView.ResizeMode.ResizeToContents)
        self.accept = QPushButton("Accept")
        self.accept.setObjectName("acceptRevisit")
        self.accept.clicked.connect(self._accept)
        self.reject = QPushButton("Reject")
        self.reject.setObjectName("rejectRevisit")
        self.reject.clicked.connect(self._reject)
        self._found = []
        self._looking = False
        row1 = QHBoxLayout()
        row1.addWidget(self.pin)
        row1.addWidget(self.same)
        row1.addWidget(self.other)
        row1.addStretch(1)
        row2 = QHBoxLayout()
        row2.addWidget(self.show_walked, 1)
        row2.addWidget(self.remove)
        lay = QVBoxLayout(self)
        lay.setContentsMargins(4, 4, 4, 4)
        lay.addWidget(self.closed)
        lay.addLayout(row1)
        lay.addWidget(self.tree, 1)
        lay.addLayout(row2)
        lay.addWidget(self.info)
        row3 = QHBoxLayout()
        row3.addWidget(self.suggest)
        row3.addStretch(1)
        row3.addWidget(self.accept)
        row3.addWidget(self.reject)
        lay.addLayout(row3)
        lay.addWidget(self.suggestions, 1)
        doc.loaded.connect(self._clear_suggestions)
        for sig in (doc.constraintsChanged, doc.routeChanged, doc.loaded,
                    doc.selectionChanged):
            sig.connect(self._refresh)
        self._refresh()

    def _say(self, text: str):
        if self.window is not None:
            self.window.show_error(text)
        else:
            self.info.setText(text)

    def _closed(self, on):
        if on == self.doc.constraints.closed:
            return
        try:
            self.doc.set_closed(on)
        except SimsError as e:
            self.closed.blockSignals(True)
            self.closed.setChecked(self.doc.constraints.closed)
            self.closed.blockSignals(False)
            self._say(str(e))

    def _pin(self):
        d = self.doc
        i = d.selected
        if i < 0:
            return
        vp = d.processed.route.viewpoints[i]
        at = d.constraints.pinned(i) or (vp.x, vp.y)
        dlg = PinDialog(i, at[0], at[1], self)
        if dlg.exec() == QDialog.DialogCode.Accepted:
            try:
                d.pin_viewpoint(i, dlg.x.value(), dlg.y.value())
            except SimsError as e:
                self._say(str(e))

    def _same(self):
        d = self.doc
        try:
            d.same_place(d.selected, self.other.value() - 1)
        except SimsError as e:
            self._say(str(e))

    def _remove(self):
        items = self.tree.selectedItems()
        if not items:
            return
        kind, what = items[0].data(0, Qt.ItemDataRole.UserRole)
        d = self.doc
        try:
            if kind == "pin":
                d.unpin(what[0])
            elif kind == "point":
                d.unpin_point(what[0])
            elif kind == "closed":
                d.set_closed(False)
            else:
                d.not_same_place(*what)
        except SimsError as e:
            self._say(str(e))

    # --- suggested revisits --------------------------------------------------------------
    def _suggest(self):
        self._looking = True
        self._enable()
        try:
            self.doc.suggest_revisits(self._suggested, failed=self._not_found)
        except SimsError as e:
            self._not_found(str(e))

    def _not_found(self, message):
        self._looking = False
        self._enable()
        self._say(message)

    def _suggested(self, found):
        self._looking = False
        self._found = list(found)
        self._show_suggestions()
        self.info.setText(f"{plural(len(found), 'revisit')} suggested: select one, Accept makes it "
                          f"a same-place constraint, Reject drops it" if found else
                          "No revisit suggested: no two viewpoints close as walked have "
                          "photos that face the same way and look alike")
        self._enable()

    def _show_suggestions(self):
        from sims_core.processing.steps import route_unit
        units = route_unit(self.doc.settings)        # as walked
        self.suggestions.clear()
        for r in self._found:
            it = QTreeWidgetItem([f"viewpoints {r.i + 1} and {r.j + 1}, {r.apart:.1f} {units} "
                                  f"apart", f"{r.likeness:.0%}"])
            it.setToolTip(0, r.describe(units))
            it.setData(0, Qt.ItemDataRole.UserRole, (r.i, r.j))
            self.suggestions.addTopLevelItem(it)

    def _picked(self):
        items = self.suggestions.selectedItems()
        return items[0].data(0, Qt.ItemDataRole.UserRole) if items else None

    def _accept(self):
        pair = self._picked()
        if pair is None:
            return
        try:
            self.doc.same_place(*pair)
        except SimsError as e:
            self._say(str(e))
            return
        self._found = [r for r in self._found if (r.i, r.j) != tuple(pair)]
        self._show_suggestions()
        self._enable()

    def _reject(self):
        pair = self._picked()
        if pair is None:
            return
        self.doc.reject_revisit(*pair)
        self._found = [r for r in self._found if (r.i, r.j) != tuple(pair)]
        self._show_suggestions()
        self._enable()

    def _clear_suggestions(self):
        self._found = []
        self.suggestions.clear()

    def suggested(self) -> list:
        return [r.to_json() for r in self._found]

    def _enable(self):
        d = self.doc
        has_route = d.processed is not None and len(d.processed.route.steps) > 0
        n = len(d.processed.route.viewpoints) if d.processed is not None else 0
        self.closed.setEnabled(has_route)
        self.pin.setEnabled(has_route and d.selected >= 0)
        self.same.setEnabled(has_route and d.selected >= 0 and n > 1)
        self.other.setEnabled(has_route and n > 1)
        self.remove.setEnabled(bool(self.tree.selectedItems()))
        self.suggest.setEnabled(has_route and n > 1 and not self._looking)
        picked = bool(self.suggestions.selectedItems())
        self.accept.setEnabled(picked)
        self.reject.setEnabled(picked)

    def _refresh(self, *_):
        d = self.doc
        n = len(d.processed.route.viewpoints) if d.processed is not None else 0
        self.other.setMaximum(max(1, n))
        self.closed.blockSignals(True)
        self.closed.setChecked(d.constraints.closed)
        self.closed.blockSignals(False)
        self.tree.clear()
        for r in d.constraint_rows():
            res = "—" if r["residual"] is None else f"{r['residual']:.2f} {r['units']}"
            it = QTreeWidgetItem([r["text"], res])
            it.setData(0, Qt.ItemDataRole.UserRole, (r["kind"], tuple(r["what"])))
            it.setToolTip(0, r["text"])
            self.tree.addTopLevelItem(it)
        p = d.processed
        if p is None:
            self.info.setText("")
        elif d.correction_error:
            self.info.setText(d.correction_error)
        elif p.correction is not None:
            c = p.correction
            words = (f"Corrected route in {p.units}"
                     + (f": scale {c.scale:.3f}, turned {c.rotation_deg:.1f}°"
                        if (c.scale, c.rotation_deg) != (1.0, 0.0) else "")
                     + f"; the most one step moved: {c.step_misfit:.2f} {p.units}.")
            self.info.setText(words + ("\n" + "\n".join(c.problems) if c.problems else ""))
        elif len(p.route.steps) == 0:
            self.info.setText("This walk has no steps: there is no route to correct.")
        else:
            self.info.setText("Drag a viewpoint's marker to where it really is to pin it, "
                              "or select one and use the buttons.")
        self._enable()

    def rows(self) -> list:
        return [(self.tree.topLevelItem(k).text(0), self.tree.topLevelItem(k).text(1))
                for k in range(self.tree.topLevelItemCount())]
