"""The inspection record: the site, the inspector and notes of the walk, and a note on the
selected viewpoint. The report prints them as the record's head and on each viewpoint's
page; the session keeps them. Typing is undoable, a field's run of typing one step."""
from __future__ import annotations

from PySide6.QtWidgets import (QFormLayout, QLabel, QLineEdit, QPlainTextEdit, QVBoxLayout,
                               QWidget)

from sims_core.errors import SimsError


class RecordPanel(QWidget):
    def __init__(self, doc, window=None):
        super().__init__()
        self.doc, self.window_ = doc, window
        self.site = QLineEdit()
        self.site.setObjectName("recordSite")
        self.site.setPlaceholderText("e.g. Block C, 2nd floor")
        self.inspector = QLineEdit()
        self.inspector.setObjectName("recordInspector")
        self.inspector.setPlaceholderText("name")
        self.notes = QPlainTextEdit()
        self.notes.setObjectName("recordNotes")
        self.notes.setPlaceholderText("notes on the inspection (printed under the date)")
        self.notes.setTabChangesFocus(True)
        self.vp_label = QLabel("Select a viewpoint to write its note.")
        self.vp_note = QPlainTextEdit()
        self.vp_note.setObjectName("viewpointNote")
        self.vp_note.setPlaceholderText("what this viewpoint shows (printed on its page)")
        self.vp_note.setTabChangesFocus(True)
        for w, name in ((self.site, "Site"), (self.inspector, "Inspector"),
                        (self.notes, "Notes"), (self.vp_note, "Viewpoint note")):
            w.setAccessibleName(name)
        # the walk's date, from its clocks (not typed: the record's date is the walk's)
        self.date = QLabel("")
        self.date.setObjectName("recordDate")
        self.date.setWordWrap(True)
        self.date.setAccessibleName("Date of the walk")
        form = QFormLayout()
        form.addRow("Date", self.date)
        form.addRow("&Site", self.site)
        form.addRow("&Inspector", self.inspector)
        form.addRow("N&otes", self.notes)
        box = QVBoxLayout(self)
        box.addLayout(form)
        box.addWidget(self.vp_label)
        box.addWidget(self.vp_note)
        self.site.textEdited.connect(lambda t: self._set("site", t))
        self.inspector.textEdited.connect(lambda t: self._set("inspector", t))
        self.notes.textChanged.connect(lambda: self._set("notes", self.notes.toPlainText()))
        self.vp_note.textChanged.connect(self._set_note)
        self._showing = False
        doc.recordChanged.connect(self.refresh)
        doc.loaded.connect(self.refresh)
        doc.selectionChanged.connect(lambda _i: self.refresh())
        self.refresh()

    def edit(self) -> None:
        """Edit ▸ Inspection record: the panel brought forward, the site to type."""
        if self.window_ is not None:
            dock = self.window_.docks["record"]
            dock.show()
            dock.raise_()
        self.site.setFocus()
        self.site.selectAll()

    def _set(self, field, text):
        if self._showing:
            return
        try:
            self.doc.set_record(field, text)
        except SimsError as e:
            if self.window_ is not None:
                self.window_.show_error(str(e))

    def _set_note(self):
        if self._showing or self.doc.selected < 0:
            return
        try:
            self.doc.set_viewpoint_note(self.doc.selected, self.vp_note.toPlainText())
        except SimsError as e:
            if self.window_ is not None:
                self.window_.show_error(str(e))

    def refresh(self):
        """Show the document's record (an undo, a session, another walk) without moving the
        cursor of a field that already holds it."""
        doc = self.doc
        self._showing = True
        try:
            has = doc.walk is not None
            if has:
                from sims_core.photos import clock
                self.date.setText(clock.date_words(doc.walk, doc.match))
            else:
                self.date.setText("no walk open")
            for w in (self.site, self.inspector, self.notes):
                w.setEnabled(has)
            for w, f in ((self.site, "site"), (self.inspector, "inspector")):
                if w.text().strip() != doc.record[f]:
                    w.setText(doc.record[f])
            if self.notes.toPlainText().strip() != doc.record["notes"]:
                self.notes.setPlainText(doc.record["notes"])
            i = doc.selected
            self.vp_note.setEnabled(has and i >= 0)
            self.vp_label.setText(f"Note of viewpoint {i + 1}:" if i >= 0 else
                                  "Select a viewpoint to write its note.")
            note = doc.viewpoint_notes.get(i, "") if i >= 0 else ""
            if self.vp_note.toPlainText().strip() != note:
                self.vp_note.setPlainText(note)
        finally:
            self._showing = False
