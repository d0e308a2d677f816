"""What a change of settings recomputes, and the undo stack's command for one change."""
from __future__ import annotations

import functools

from PySide6.QtGui import QUndoCommand

from sims_core.settings import Settings

#: settings that change how photos are matched (the others only change the route)
PHOTO_SETTINGS = ("photo_offset_s", "photo_tolerance_s", "sensor_width_mm", "sensor_height_mm")


#: what each group of settings changes (the rest of the route is kept when only one does)
HEADING_PREFIXES = ("method", "gyro_bias", "still_", "declination", "mag_", "comp_",
                    "kalman_", "toggle_", "adaptive_")


STEP_PREFIXES = ("step_", "leg_", "accnorm_", "accz_", "zc_", "min_step_", "stride_")


@functools.lru_cache(maxsize=None)
def setting_kind(name: str) -> str:
    """"photos", "heading", "steps" or "all": what a change of the setting `name`
    recomputes. A setting of no known group recomputes everything."""
    def of(prefixes):
        return any(name == p or (p.endswith("_") and name.startswith(p)) for p in prefixes)
    if name in PHOTO_SETTINGS:
        return "photos"
    if of(HEADING_PREFIXES):
        return "heading"
    if of(STEP_PREFIXES):
        return "steps"
    return "all"


class SettingsCommand(QUndoCommand):
    """One change of the settings (undo puts the previous object back)."""

    def __init__(self, doc, old: Settings, new: Settings, text: str):
        super().__init__(text)
        self.doc, self.old, self.new = doc, old, new

    def redo(self):
        self.doc._apply_settings(self.new)

    def undo(self):
        self.doc._apply_settings(self.old)


class ConstraintsCommand(QUndoCommand):
    """One change of the route's constraints (a pin, the closed walk, a same-place pair)."""

    def __init__(self, doc, old, new, text: str):
        super().__init__(text)
        self.doc, self.old, self.new = doc, old, new

    def redo(self):
        self.doc._set_constraints(self.new)

    def undo(self):
        self.doc._set_constraints(self.old)


class CategoryCommand(QUndoCommand):
    """One change of a category's name, colour or tick."""

    def __init__(self, doc, cat: int, what: str, old, new, text: str):
        super().__init__(text)
        self.doc, self.cat, self.what, self.old, self.new = doc, cat, what, old, new

    def redo(self):
        self.doc._set_category(self.cat, self.what, self.new)

    def undo(self):
        self.doc._set_category(self.cat, self.what, self.old)


class PlanCommand(QUndoCommand):
    """One alignment of the floor plan (a whole drag is one)."""

    def __init__(self, doc, old, new, text: str = "align the floor plan"):
        super().__init__(text)
        self.doc, self.old, self.new = doc, old, new

    def redo(self):
        self.doc._set_plan(self.new)

    def undo(self):
        self.doc._set_plan(self.old)


class RecordCommand(QUndoCommand):
    """One change of the inspection record: a field (`site`, `inspector`, `notes`) or a
    viewpoint's note (`field` the viewpoint's index). Typing on in the same field merges
    into one step."""

    ID = 2501

    def __init__(self, doc, field, old: str, new: str, text: str):
        super().__init__(text)
        self.doc, self.field, self.old, self.new = doc, field, old, new

    def id(self):
        return self.ID

    def mergeWith(self, other):
        if not isinstance(other, RecordCommand) or other.field != self.field:
            return False
        self.new = other.new
        return True

    def redo(self):
        self.doc._set_record(self.field, self.new)

    def undo(self):
        self.doc._set_record(self.field, self.old)
