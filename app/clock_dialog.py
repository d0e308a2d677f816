"""Photos ▸ Clock offset: correcting the camera's clock against the rig's the way photo
managers do it ("this photo was taken at …"), with a preview of what then matches.

The inspector picks a photo and the snapshot it was taken at (a viewpoint, by its number
and time), or, with the rig's clock set, the wall-clock time it was taken. The offset that
makes it so (camera − rig) is shown with what it does to the whole walk: how many photos
then match a snapshot, and which do not. OK applies it as the `photo_offset_s` setting,
one undoable step; "Estimate again" goes back to the estimate from all photo times.
"""
from __future__ import annotations

import datetime as _dt

from PySide6.QtCore import QDateTime, Qt
from PySide6.QtWidgets import (QComboBox, QDateTimeEdit, QDialog, QDialogButtonBox,
                               QFormLayout, QLabel, QLineEdit, QRadioButton, QVBoxLayout)

from sims_core.errors import SimsError
from sims_core.formats.records import TICKS_PER_SECOND
from sims_core.photos import clock
from sims_core.photos.photowalk import rig_datetime


class ClockDialog(QDialog):
    def __init__(self, doc, parent=None):
        super().__init__(parent)
        self.doc = doc
        self.setObjectName("clockDialog")
        self.setWindowTitle("SIMS — clock offset")
        m = doc.match
        self.photos = [p for p in (m.photos if m is not None else []) if p.camera_ticks]
        walk = doc.walk
        self.snaps = [int(r) for r in walk.snapshot_idx]
        vp_of = {}
        for i, vp in enumerate(doc.processed.route.viewpoints):
            for r in vp.records:
                vp_of[int(r)] = i
        paired = {p.name: int(r) for r, p in (m.pairs if m is not None else [])}

        lay = QVBoxLayout(self)
        now = QLabel("Now: " + clock.describe(walk, m, doc.offset_origin()))
        now.setWordWrap(True)
        now.setObjectName("clockNow")
        lay.addWidget(now)
        form = QFormLayout()
        self.photo = QComboBox()
        self.photo.setObjectName("clockPhoto")
        self.photo.setAccessibleName("Photo")
        for p in self.photos:
            cam = rig_datetime(p.camera_ticks).strftime("%Y-%m-%d %H:%M:%S")
            self.photo.addItem(f"{p.name} — camera clock {cam}")
        form.addRow("This &photo", self.photo)
        self.at_snapshot = QRadioButton("was taken at the &snapshot")
        self.snapshot = QComboBox()
        self.snapshot.setObjectName("clockSnapshot")
        self.snapshot.setAccessibleName("Snapshot")
        for r in self.snaps:
            i = vp_of.get(r)
            where = f"viewpoint {i + 1}" if i is not None else "snapshot"
            self.snapshot.addItem(f"{where} — {walk.t_s[r]:.1f} s into the walk, camera "
                                  f"facing {float(walk.records['camera_yaw'][r]):.0f}°")
        form.addRow(self.at_snapshot, self.snapshot)
        self.at_time = QRadioButton("was taken at the &time")
        self.when = QDateTimeEdit()
        self.when.setObjectName("clockTime")
        self.when.setDisplayFormat("yyyy-MM-dd HH:mm:ss")
        self.when.setCalendarPopup(True)
        form.addRow(self.at_time, self.when)
        self.rig_set = clock.rig_clock_set(walk)
        if not self.rig_set:
            self.at_time.setEnabled(False)
            self.when.setEnabled(False)
            self.at_time.setToolTip("The rig's clock was not set: a wall-clock time cannot be "
                                    "tied to its records; choose the snapshot instead")
        self.at_snapshot.setChecked(True)
        self.seconds = QLineEdit()
        self.seconds.setObjectName("clockSeconds")
        self.seconds.setPlaceholderText("or the offset itself, camera − rig, in seconds")
        form.addRow("Offset (details)", self.seconds)
        lay.addLayout(form)
        self.preview = QLabel()
        self.preview.setObjectName("clockPreview")
        self.preview.setWordWrap(True)
        self.preview.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        lay.addWidget(self.preview)
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Cancel)
        self.ok = buttons.addButton("Use this offset", QDialogButtonBox.ButtonRole.AcceptRole)
        self.auto = buttons.addButton("Estimate again", QDialogButtonBox.ButtonRole.ResetRole)
        buttons.accepted.connect(self.accept)
        buttons.rejected.connect(self.reject)
        self.auto.clicked.connect(self._auto)
        lay.addWidget(buttons)
        self.chosen: float | str | None = None
        # start from the photo shown first: the first unmatched one (what needs fixing),
        # at the snapshot it is paired with when it is
        first = next((k for k, p in enumerate(self.photos) if p.name not in paired), 0)
        if self.photos:
            self.photo.setCurrentIndex(first)
            r = paired.get(self.photos[first].name)
            if r in self.snaps:
                self.snapshot.setCurrentIndex(self.snaps.index(r))
            self._time_of_photo()
        for w in (self.photo, self.snapshot):
            w.currentIndexChanged.connect(self._update)
        self.photo.currentIndexChanged.connect(self._time_of_photo)
        self.when.dateTimeChanged.connect(self._update)
        for b in (self.at_snapshot, self.at_time):
            b.toggled.connect(self._update)
        self.seconds.textEdited.connect(self._update)
        self.resize(640, 0)
        self._update()
        from . import a11y
        a11y.fill(self)

    def _time_of_photo(self):
        """The time field starts at the photo's own camera time (the one to correct)."""
        p = self.current_photo()
        if p is not None:
            t = rig_datetime(p.camera_ticks)
            self.when.setDateTime(QDateTime(t.year, t.month, t.day, t.hour, t.minute,
                                            t.second))

    def current_photo(self):
        k = self.photo.currentIndex()
        return self.photos[k] if 0 <= k < len(self.photos) else None

    def offset(self) -> float | None:
        """camera − rig, s, that the choices make (None: nothing to say it). A photo's time
        is whole seconds (EXIF), so one photo fixes the offset only to within a second: of
        the offsets that keep the chosen photo at the chosen snapshot, the one that pairs
        the most photos, nearest the middle of its second."""
        text = self.seconds.text().strip()
        if text:
            try:
                return float(text)
            except ValueError:
                return None
        raw = self._raw_offset()
        if raw is None:
            return None
        key = (raw, self.photo.currentIndex(), self.snapshot.currentIndex(),
               self.at_time.isChecked())
        if getattr(self, "_refined", (None,))[0] != key:
            self._refined = (key, self._refine(raw))
        return self._refined[1]

    def _refine(self, raw: float) -> float:
        import numpy as np
        from sims_core.photos.matching import match_photos
        from sims_core.photos.photowalk import photo_options
        p = self.current_photo()
        tol = float(self.doc.settings.photo_tolerance_s)
        res = float(p.time_resolution_s or 0.0)
        mid = raw + res / 2                 # the photo was taken within its second
        if self.at_time.isChecked() or res <= 0:
            return mid
        k = self.snapshot.currentIndex()
        record = self.snaps[k]
        best = (-1, 0.0, mid)
        for off in np.arange(mid - res / 2 - tol, mid + res / 2 + tol + 1e-9, 0.1):
            try:
                m = match_photos(self.doc.walk, self.photos,
                                 photo_options(self.doc.settings.replace(
                                     photo_offset_s=float(off))))
            except SimsError:
                continue
            held = m.photo_for(record)
            if held is None or held.name != p.name:
                continue
            score = (m.matched, -abs(off - mid))
            if score > best[:2]:
                best = (*score, float(off))
        return round(best[2], 3)

    def _raw_offset(self) -> float | None:
        """The offset the photo's recorded second and the chosen snapshot (or time) give."""
        p = self.current_photo()
        if p is None:
            return None
        if self.at_time.isChecked() and self.rig_set:
            q = self.when.dateTime()
            d, t = q.date(), q.time()
            when = _dt.datetime(d.year(), d.month(), d.day(), t.hour(), t.minute(), t.second())
            rig_ticks = _ticks(when)
        else:
            k = self.snapshot.currentIndex()
            if not 0 <= k < len(self.snaps):
                return None
            rig_ticks = int(self.doc.walk.records["timestamp"][self.snaps[k]])
        return (p.camera_ticks - rig_ticks) / TICKS_PER_SECOND

    def _update(self, *_):
        from sims_core.photos.matching import match_photos
        from sims_core.photos.photowalk import photo_options
        off = self.offset()
        self.ok.setEnabled(off is not None)
        if off is None:
            self.preview.setText("Choose a photo and the snapshot it was taken at (or type "
                                 "the offset in seconds)." if self.photos else
                                 "No photo of this walk has a camera time to go by.")
            return
        try:
            opts = photo_options(self.doc.settings.replace(photo_offset_s=off))
        except SimsError as e:
            self.ok.setEnabled(False)
            self.preview.setText(str(e))
            return
        m = match_photos(self.doc.walk, self.photos, opts)
        n = len(self.photos)
        before = self.doc.match.matched if self.doc.match is not None else 0
        un = list(m.unmatched_photos)
        shown = ", ".join(un[:8]) + (f" and {len(un) - 8} more" if len(un) > 8 else "")
        from sims_core.photos import clock
        self.preview.setText(
            f"With this offset: <b>{m.matched} of {n} photos</b> match a snapshot (now "
            f"{before})" + (f"; not matched: {shown}" if un else "") + ".<br>"
            + clock.describe(self.doc.walk, m, "given").split(";")[0].capitalize()
            + (f": the walk then runs {clock.date_words(self.doc.walk, m)}"
               if m.offset_s is not None else "")
            + f".<br><small>Details: {_offset_words(off)}</small>")

    def _auto(self):
        self.chosen = "auto"
        self.accept()

    def accept(self):
        if self.chosen is None:
            self.chosen = self.offset()
        super().accept()


def _ticks(t: _dt.datetime) -> int:
    """.NET ticks of a naive datetime (the rig's clock)."""
    base = rig_datetime(0)
    return int(round((t - base).total_seconds() * TICKS_PER_SECOND))


def _offset_words(off: float) -> str:
    from .document.problems import offset_words
    return f"camera − rig = {off:.3f} s, {offset_words(off)}"
