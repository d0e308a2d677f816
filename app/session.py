"""Saved sessions: a walk with its photo folder, settings, clock offset, categories (names,
colours, visibility), floor plan and its alignment, the route's constraints (pins, closed,
same place), as one JSON file with a format version.

Written atomically through the core's `Outputs` (never over the log, never into the photo
folder, never half a file). Reading checks everything before anything is changed, and a
damaged file, a file of another kind or one saved by a newer SIMS gives one line naming it.
"""
from __future__ import annotations

import json
import os

from sims_core import __version__
from sims_core.errors import SimsError
from sims_core.settings import Settings

FORMAT_VERSION = 1
KEY = "sims_session"
ENDING = ".sims.json"


def _paths(path: str, session_dir: str) -> dict:
    if path is None:
        return {"path": None, "relative": None}
    a = os.path.abspath(path)
    try:
        rel = os.path.relpath(a, session_dir)
    except ValueError:     # another drive (Windows)
        rel = None
    return {"path": a, "relative": rel}


def log_identity(path: str) -> dict:
    """{"size", "sha256"} of a walk log (a folder: its walk.dat), what a session checks the
    log it finds against."""
    from sims_core.library import file_sha256
    p = os.path.join(path, "walk.dat") if os.path.isdir(path) else path
    size, digest = file_sha256(p, hint="")
    return {"size": size, "sha256": digest}


def check_log(s: "Session", log: str) -> None:
    """SimsError unless `log` is the walk log the session `s` was saved with (sessions that
    recorded it; older ones are taken as they are)."""
    want = s.log_identity
    if not want:
        return
    got = log_identity(log)
    if got != want:
        what = (f"{got['size']:,} bytes, the session's {want['size']:,}"
                if got["size"] != want["size"] else "the same size, other bytes")
        raise SimsError(f"{s.path}: saved for another walk log than {log} ({what}): its clock "
                        f"offset, photos and pins belong to that walk; open the log itself "
                        f"instead")


def to_dict(doc, session_path: str) -> dict:
    if doc.walk is None:
        raise SimsError("no walk is open: nothing to save")
    here = os.path.dirname(os.path.abspath(session_path))
    plan = None
    if doc.plan is not None:
        plan = {**doc.plan.to_json(), "image": _paths(doc.plan.path, here)}
    return {
        KEY: FORMAT_VERSION, "saved_by": f"sims {__version__}",
        "walk": {"log": {**_paths(doc.log_path, here), **log_identity(doc.log_path)},
                 "photos": _paths(doc.photos_dir, here)},
        "settings": doc.settings.to_dict(),
        "clock_offset_s": None if doc.match is None else doc.match.offset_s,
        "categories": [{"number": c.number, "name": c.name, "colour": c.colour,
                        "visible": c.visible} for c in doc.categories.values()],
        "floor_plan": plan,
        "constraints": doc.constraints.to_json() if doc.constraints else None,
        "record": {**doc.record,
                   "viewpoint_notes": {str(i): t for i, t in
                                       sorted(doc.viewpoint_notes.items())}},
        "view": {"selected_viewpoint": doc.selected, "border": doc.border,
                 "highlight": doc.highlight},
    }


def save(doc, path: str) -> str:
    path = os.fspath(path)
    data = to_dict(doc, path)
    out = doc.outputs(for_session=True)       # never over a file the walk is made of
    out.write_text(path, json.dumps(data, indent=1) + "\n")
    doc.session_path = path
    doc.mark_saved()
    return path


class Session:
    """A session file read and checked (nothing opened yet). An estimated clock offset it
    was saved with is pinned in its settings."""

    def __init__(self, path, log, photos, settings, clock_offset_s, categories, plan, view,
                 constraints=None, log_identity=None, notes=(), record=None):
        from sims_core.processing.correction import Constraints
        self.path, self.log, self.photos, self.settings = path, log, photos, settings
        self.clock_offset_s, self.categories, self.plan, self.view = (
            clock_offset_s, categories, plan, view)
        self.constraints = constraints if constraints is not None else Constraints()
        self.log_identity = log_identity       # {"size", "sha256"} saved, or None
        self.notes = list(notes)               # which copy of a file it found, and why
        self.offset_pinned = False             # its offset an estimate kept (not given)
        # the inspection record: {"site", "inspector", "notes", "viewpoint_notes": {i: text}}
        self.record = record or {"viewpoint_notes": {}}


class MissingFile(SimsError):
    """A file the session names is not where it was saved, nor beside the session: the
    window offers Locate… (`what`: "walk log", "photo folder" or "floor plan")."""

    def __init__(self, message: str, what: str, path: str):
        super().__init__(message)
        self.what, self.path = what, path


def _find(entry, here, what, name, notes=None, located=None) -> str | None:
    if entry is None:
        return None
    if located and located.get(what):
        if notes is not None:
            notes.append(f"{what}: located by hand at {located[what]}")
        return os.path.abspath(located[what])
    if isinstance(entry, str):
        entry = {"path": entry, "relative": None}
    if not isinstance(entry, dict):
        raise SimsError(f"{name}: damaged session ({what} is not a path)")
    tried = []
    # beside the session first: a session copied (or moved) with its walk opens the copy,
    # not the originals it was saved beside
    for p in (entry.get("relative"), entry.get("path")):
        if not p:
            continue
        if not isinstance(p, str):
            raise SimsError(f"{name}: damaged session ({what} is not a path)")
        full = p if os.path.isabs(p) else os.path.normpath(os.path.join(here, p))
        if os.path.exists(full):
            if notes is not None and tried == [] and p == entry.get("relative") and \
                    isinstance(entry.get("path"), str) and os.path.exists(entry["path"]) \
                    and os.path.abspath(full) != os.path.abspath(entry["path"]):
                notes.append(f"{what}: the copy beside the session, {full}, not the one it "
                             f"was saved with, {entry['path']}")
            return full
        tried.append(full)
    if not tried:
        return None
    raise MissingFile(f"{name}: its {what} {tried[-1]} is missing (moved, or on a drive "
                      f"that is not plugged in?)", what, tried[-1])


def read(path: str, located: dict | None = None) -> Session:
    """The session at `path`, checked. `located` gives files the user located by hand
    ({"walk log": path, "photo folder": path}): a located log must be the one saved (its
    size and checksum), and the photos are then looked for beside it."""
    name = os.fspath(path)
    try:
        with open(name, "rb") as f:
            raw = f.read()
    except OSError as e:
        raise SimsError(f"{name}: cannot read: {e.strerror or e}") from None
    if not raw.lstrip().startswith(b"{"):
        raise SimsError(f"{name}: not a SIMS session (a session is a JSON object)")
    try:
        data = json.loads(raw.decode("utf-8"))
    except UnicodeDecodeError:
        raise SimsError(f"{name}: not a SIMS session (not text)") from None
    except ValueError as e:
        raise SimsError(f"{name}: damaged session file (not valid JSON: {e})") from None
    except RecursionError:
        raise SimsError(f"{name}: damaged session file (nested too deeply to be a "
                        f"session)") from None
    if not isinstance(data, dict) or KEY not in data:
        raise SimsError(f"{name}: not a SIMS session (no {KEY!r} version)")
    version = data[KEY]
    if not isinstance(version, int) or isinstance(version, bool) or version < 1:
        raise SimsError(f"{name}: damaged session file (format version {version!r})")
    if version > FORMAT_VERSION:
        raise SimsError(f"{name}: saved by a newer SIMS ({data.get('saved_by', '?')}, session "
                        f"format {version}); this SIMS {__version__} reads format "
                        f"{FORMAT_VERSION}: update SIMS to open it")
    here = os.path.dirname(os.path.abspath(name))
    walk = data.get("walk")
    if not isinstance(walk, dict) or walk.get("log") is None:
        raise SimsError(f"{name}: damaged session file (no walk log)")
    notes = []
    log = _find(walk.get("log"), here, "walk log", name, notes, located)
    if log is None:
        raise SimsError(f"{name}: damaged session file (no walk log path)")
    try:
        photos = _find(walk.get("photos"), here, "photo folder", name, notes, located)
    except MissingFile:
        if not (located and located.get("walk log")):
            raise
        from sims_core.discover import photos_beside      # moved with the log
        photos = photos_beside(log)
        if photos is None:
            raise
        notes.append(f"photo folder: found beside the located log, {photos}")
    ident = walk.get("log") if isinstance(walk.get("log"), dict) else {}
    identity = None
    if "sha256" in ident or "size" in ident:
        size, digest = ident.get("size"), ident.get("sha256")
        if isinstance(size, bool) or not isinstance(size, int) or size < 0 or \
                not isinstance(digest, str) or len(digest) != 64:
            raise SimsError(f"{name}: damaged session file (the walk log's size or checksum)")
        identity = {"size": size, "sha256": digest}
    raw_settings = data.get("settings") or {}
    if not isinstance(raw_settings, dict):
        raise SimsError(f"{name}: damaged session file (settings is not an object)")
    try:
        settings = Settings.from_dict(raw_settings)
    except SimsError as e:
        raise SimsError(f"{name}: {e}") from None
    cats = []
    entries = data.get("categories") or []
    if not isinstance(entries, list):
        raise SimsError(f"{name}: damaged session file (categories is not a list)")
    for c in entries:
        try:
            number = c["number"]
            if isinstance(number, bool) or not isinstance(number, (int, float)) \
                    or number != int(number) or not 0 <= number <= 255:
                raise ValueError(number)
            if not isinstance(c["name"], str) or not isinstance(c["colour"], str):
                raise TypeError(c)
            cats.append({"number": int(number), "name": c["name"][:200],
                         "colour": c["colour"][:64], "visible": bool(c["visible"])})
        except (KeyError, TypeError, ValueError, OverflowError):
            raise SimsError(f"{name}: damaged session file (a category entry)") from None
    plan = data.get("floor_plan")
    if plan is not None:
        if not isinstance(plan, dict):
            raise SimsError(f"{name}: damaged session file (floor_plan)")
        plan = dict(plan)
        plan["image"] = _find(plan.get("image"), here, "floor plan", name,
                               located=located)
    offset = data.get("clock_offset_s")
    if offset is not None:
        try:
            ok = not isinstance(offset, bool) and isinstance(offset, (int, float)) \
                and abs(float(offset)) < 1e13        # seconds: 300,000 years either way
        except OverflowError:
            ok = False
        if not ok:
            raise SimsError(f"{name}: damaged session file (clock_offset_s {str(offset)[:40]}"
                            f"{'…' if len(str(offset)) > 40 else ''} is no clock offset)")
        offset = float(offset)
    pinned = offset is not None and settings.photo_offset_s == "auto"
    if pinned:
        # reopened as saved: the offset estimated then, not a new estimate (more photos in
        # the folder, or a better estimator, would move photos between snapshots); the
        # clock-offset setting shows it, and "auto" estimates again
        try:
            settings = settings.replace(photo_offset_s=float(offset))
        except SimsError as e:
            raise SimsError(f"{name}: damaged session file (clock_offset_s: {e})") from None
    view = data.get("view") if isinstance(data.get("view"), dict) else {}
    from sims_core.processing.correction import Constraints
    constraints = Constraints.from_json(data.get("constraints"),
                                        f"{name}: damaged session file (constraints)")
    record = _record(data.get("record"), name)
    out = Session(name, log, photos, settings, offset, cats, plan, view, constraints,
                  identity, notes, record)
    out.offset_pinned = pinned      # an estimate kept, not an offset the user gave
    check_log(out, log)
    return out


def _record(entry, name: str) -> dict:
    """The session's inspection record, checked: text fields, notes by viewpoint index."""
    from .document.model import RECORD_FIELDS, RECORD_MAX
    out = {"viewpoint_notes": {}}
    if entry is None:
        return out
    bad = f"{name}: damaged session file (the record"
    if not isinstance(entry, dict):
        raise SimsError(f"{bad} is not an object)")
    for f in RECORD_FIELDS:
        v = entry.get(f, "")
        if not isinstance(v, str) or len(v) > RECORD_MAX:
            raise SimsError(f"{bad}'s {f} is not text of at most {RECORD_MAX:,} characters)")
        out[f] = v
    notes = entry.get("viewpoint_notes") or {}
    if not isinstance(notes, dict):
        raise SimsError(f"{bad}'s viewpoint notes are not an object)")
    for k, v in notes.items():
        if not (isinstance(k, str) and k.isdigit() and len(k) < 10) or \
                not isinstance(v, str) or len(v) > RECORD_MAX:
            raise SimsError(f"{bad}: the note of viewpoint {str(k)[:20]!r})")
        out["viewpoint_notes"][int(k)] = v
    return out


def restore(doc, s: Session) -> None:
    """Apply what the walk itself does not carry, once the walk is loaded (doc.open's
    `after`)."""
    from .document.categories import valid_colour
    for c in s.categories:
        cat = doc.categories.get(c["number"])
        if cat is None:
            continue
        cat.name = c["name"]
        try:
            cat.colour = valid_colour(c["colour"])
        except SimsError:
            pass
        cat.visible = c["visible"]
    doc.border = bool(s.view.get("border", False))
    h = s.view.get("highlight")
    doc.highlight = h if h in (1, 2, 3, 4) else None
    doc.session_path = s.path
    doc.session_offset = s.clock_offset_s if s.offset_pinned else None
    doc._problems()                 # the clock's line says where its offset came from
    from .document.model import RECORD_FIELDS
    doc.record = {f: s.record.get(f, "") for f in RECORD_FIELDS}
    n = len(doc.processed.route.viewpoints) if doc.processed is not None else 0
    doc.viewpoint_notes = {i: t for i, t in s.record["viewpoint_notes"].items()
                           if i < n and t}
    lost = sorted(i for i in s.record["viewpoint_notes"] if i >= n)
    if lost:
        s.notes.append(f"notes of viewpoint(s) {', '.join(str(i + 1) for i in lost)} are "
                       f"left out: this walk has {n} viewpoints")
    doc.recordChanged.emit()
    if s.constraints:       # as saved, not an undoable change; one that no longer applies
        doc.constraints = s.constraints          # (another walk log?) is a problem listed
        doc._set_constraints(s.constraints)
    if s.plan is not None and s.plan.get("image"):
        doc.load_plan(s.plan["image"], s.plan)
    doc.mark_saved()                        # as saved: nothing to keep yet
