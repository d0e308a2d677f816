"""The document: one open walk, the core's objects and every request the views make of them.

It is the only place in `app/` that runs the core's processing (loading, the pipeline, photo
matching, composites): views and panels listen to its signals and send it requests, and never
talk to each other. Work over a few milliseconds runs in a `Task` on the thread pool (the jobs
of `jobs`, `images` and `floorplan`); results come back here (the GUI thread) and are
announced with signals.

Settings changes go through a QUndoStack of whole `Settings` objects, so the calibration
panels, the method chooser, the automation surface and undo/redo all drive the one object.
"""
from __future__ import annotations

import os

import numpy as np
from PySide6.QtCore import Signal
from PySide6.QtGui import QUndoStack

from sims_core.errors import SimsError
from sims_core.settings import Settings
from sims_core.processing import correction
from sims_core.processing.correction import Constraints
from sims_core.processing.steps import route_unit

from .. import prefs
from ..workers import Task
from . import categories, floorplan, images, jobs, problems
from .categories import Category, default_colour, hex_to_rgb, valid_colour
from .changes import (PHOTO_SETTINGS, CategoryCommand, ConstraintsCommand, PlanCommand,
                      RecordCommand, SettingsCommand)
from .floorplan import FloorPlan, initial_placement
from .images import SCREEN_COMPOSITE_WIDTH, THUMB_SIZE, Shown
from .problems import Problem
from .tasks import TaskHost


class Document(TaskHost):
    loaded = Signal()               # a new walk is in (route, photos, categories)
    routeChanged = Signal()         # the route was recomputed (settings)
    photosChanged = Signal()        # photo matching changed
    categoriesChanged = Signal()    # a name, colour or visibility
    selectionChanged = Signal(int)  # the selected viewpoint (-1: none)
    compositeChanged = Signal()     # the composite shown (or none)
    arrowChanged = Signal()         # the direction arrow's bearing
    problemsChanged = Signal()
    settingsChanged = Signal()
    floorPlanChanged = Signal()
    cursorChanged = Signal(object)  # a time (s) hovered in a signal plot, or None
    replayChanged = Signal()        # the replay time (None: the whole walk shown)
    referenceChanged = Signal()     # reference annotations loaded, removed or re-evaluated
    labWalksChanged = Signal()      # the lab's walk folders (sweeps, method comparison)
    constraintsChanged = Signal()   # the route's pins, closed walk or same-place pairs
    modifiedChanged = Signal(bool)  # there is (or no longer is) work a session has not kept
    recordChanged = Signal()        # the inspection record: site, inspector, notes, a note
    progress = Signal(int, int, str)   # the long import: i of n, what it is doing

    def __init__(self, parent=None):
        super().__init__(parent)
        self.settings = Settings()
        self.undo_stack = QUndoStack(self)
        self.log_path: str | None = None
        self._library_date: str | None = None
        self.photos_dir: str | None = None
        self.walk = None
        self.processed = None
        self.match = None
        self.session_offset: float | None = None   # the estimated offset a session pinned
        self.categories: dict[int, Category] = {}
        self.marker_cats: list[tuple] = []
        self.selected = -1
        self.shown: Shown | None = None
        self.composite_error: str | None = None
        self.hover_yaw: float | None = None
        self.plan: FloorPlan | None = None
        self.problems: list[Problem] = []
        self.border = False
        self.highlight: int | None = None
        self.composite_width = SCREEN_COMPOSITE_WIDTH
        self.session_path: str | None = None
        self._load_task: Task | None = None
        self._route_gen = 0
        self._composite_gen = 0
        self._composite_task: Task | None = None
        self._after_load = None
        self.live = None                # a running LiveSession (app.live), or None
        self.cursor_t: float | None = None      # the time cursor shared by plots and route
        self.replay_t: float | None = None      # the replay's time; None: not replaying
        self.reference = None           # the walk's ELAN annotations (sims_core), or None
        self.reference_path: str | None = None
        self.evaluation: dict | None = None     # evaluation.evaluate against the reference
        self.reference_error: str | None = None  # the walk's reference.txt could not be read
        self.routeChanged.connect(self._evaluate)
        self.lab_walks: list[str] = prefs.lab_walks()
        # what the inspector knows of the route (processing.correction): pins, a closed
        # walk, same-place pairs; `processed` carries the route corrected with them
        self.constraints = Constraints()
        self.correction_error: str | None = None
        self._drag_from = None          # the constraints before a marker's drag began
        self.rejected_revisits: set = set()     # suggested revisits the inspector refused
        self._unsaved = False           # unsaved work the undo stack does not hold
        self._plan_before = None        # the plan before a drag's alignment began
        # the inspection record (issue 25): what the report prints as the record's head,
        # and a note per viewpoint (by index); kept in the session
        self.record = dict.fromkeys(RECORD_FIELDS, "")
        self.viewpoint_notes: dict[int, str] = {}
        self.undo_stack.cleanChanged.connect(self._clean_changed)

    # --- naming ---------------------------------------------------------------------------
    @property
    def name(self) -> str:
        if self.log_path is None:
            return ""
        base = os.path.basename(self.log_path)
        if base.lower() == "walk.dat":   # the rig's name for every log: the folder says more
            if self._library_date:              # a library walk: its date says most
                return f"walk of {self._library_date}"
            return os.path.basename(os.path.dirname(os.path.abspath(self.log_path))) or base
        return base

    # --- opening --------------------------------------------------------------------------
    def open(self, log: str, photos: str | None = None, settings: Settings | None = None,
             after=None, then=None) -> Task:
        """Load a walk (and its photos) in the background; `loaded` when it is in.
        Without `settings`, the current ones with the clock offset estimated afresh.
        `after(doc)` runs once it is in, before `loaded` (a session restores the rest then),
        `then(doc)` after it."""
        log = os.fspath(log)
        if photos is not None:
            photos = os.fspath(photos)
            if not os.path.isdir(photos):
                raise SimsError(f"{photos}: no such folder")
        if self._load_task is not None and self._load_task.running:
            self._load_task.cancel()
        if settings is None:
            settings = self.settings
            if settings.photo_offset_s != "auto":
                # a clock offset belongs to one walk's clocks and one camera's: a walk or
                # a photo folder opened anew estimates its own (a session brings its own
                # in its settings, pinned)
                settings = settings.replace(photo_offset_s="auto")
        task = Task(jobs.load_job, log, photos, settings, name=f"opening {log}")
        self._load_task = task

        def done(result, task=task):
            if task is not self._load_task:
                return
            self._load_task = None
            # the walk just made joins what the window froze at start-up, out of the
            # collector's full passes: with a 10-hour walk open (90,000 objects) a full
            # pass paused every thread for 150 ms, 0.5 ms once frozen (what it holds is
            # still freed when the walk closes; only a cycle among it would stay)
            import gc
            gc.freeze()
            self._loaded(log, photos, settings, *result)
            if after is not None:
                after(self)
            self.loaded.emit()
            if then is not None:
                then(self)

        def failed(message, task=task):
            if task is self._load_task:
                self._load_task = None
            self._fail(message)

        task.signals.cancelled.connect(lambda task=task: setattr(self, "_load_task", None)
                                       if task is self._load_task else None)
        return self._start(task, done, failed, self.progress.emit)

    def cancel_open(self):
        """Stop opening: the walk open before stays (a late result is ignored)."""
        if self._load_task is not None:
            self._load_task.cancel()
            self._load_task = None

    def _loaded(self, log, photos, settings, walk, processed, match):
        self.log_path, self.photos_dir = log, photos
        self.walk, self.processed, self.match = walk, processed, match
        self.session_offset = None              # a session restores its own (after)
        # the library walk's date, read once (the name is asked for at every title change)
        from sims_core import library
        folder = library.walk_folder_of(log)
        m = library.read_manifest(folder) if folder else None
        self._library_date = (m or {}).get("date")
        self.settings = settings
        self.undo_stack.clear()
        self._route_gen += 1
        self._composite_gen += 1
        self.selected, self.shown, self.hover_yaw = -1, None, None
        self.composite_error = None
        self.constraints, self.correction_error, self._drag_from = Constraints(), None, None
        self.rejected_revisits = set()
        self._unsaved, self._plan_before = False, None
        self.record, self.viewpoint_notes = dict.fromkeys(RECORD_FIELDS, ""), {}
        self.plan = None
        self.session_path = None
        self.highlight = None
        self.replay_t = self.cursor_t = None
        self._marker_cats()
        self._auto_reference()
        present = sorted({c for cats in self.marker_cats for c in cats}
                         | {int(c) for c in np.unique(walk.records["category"][
                             walk.snapshot_idx])})
        self.categories = {c: Category(c, prefs.category_name(c),
                                       prefs.category_colour(c, default_colour(c)))
                           for c in present}
        self._problems()

    # --- live -------------------------------------------------------------------------------
    def start_live(self, port: str, capture: str, baud: int = 115200):
        """Stream from the rig into this document (SimsError with a message otherwise)."""
        from .. import live
        if self.live is not None:
            raise SimsError("the rig is already streaming: disconnect first")
        self.live = live.start(self, port, capture, baud)
        return self.live

    def stop_live(self) -> str | None:
        """Stop streaming; the capture then opens as an ordinary walk. Returns its path.

        A stream that brought no record (the wrong port or baud rate) does not replace the
        walk shown: the capture is kept if any byte came (every byte is kept), and None is
        returned when nothing came at all and the empty file made for it is removed."""
        session, self.live = self.live, None
        if session is None:
            return None
        path = session.stop()
        st = session.stats()
        if st["records"] == 0:
            if st["bytes"] == 0:
                try:
                    if os.path.getsize(path) == 0:
                        os.remove(path)
                        return None
                except OSError:
                    pass
            return path
        self.open(path, None, self.settings)
        return path

    def end_live(self) -> None:
        """Stop streaming without reopening (the window is closing): the capture is
        fsynced and closed, and no reader thread outlives the window."""
        session, self.live = self.live, None
        if session is not None:
            session.stop()

    def live_update(self, processed, capture: str) -> None:
        """The route so far of a live stream (from LiveSession, at most 10 times a second)."""
        first = self.log_path != capture or self.processed is None
        if first:
            self._loaded(capture, None, self.settings, processed.walk, processed, None)
            self.loaded.emit()
            return
        self.walk, self.processed = processed.walk, self._correct(processed)
        self._route_gen += 1
        self._marker_cats()
        new = sorted({c for cats in self.marker_cats for c in cats} - set(self.categories))
        for c in new:
            self.categories[c] = Category(c, prefs.category_name(c),
                                          prefs.category_colour(c, default_colour(c)))
        self.routeChanged.emit()
        if new:
            self.categoriesChanged.emit()

    def _marker_cats(self):
        self.marker_cats = categories.marker_categories(self.processed)

    def _problems(self):
        out = problems.find(self.walk, self.processed, self.match, self.log_path,
                            self.photos_dir, self.reference_error, self.correction_error,
                            self.offset_origin())
        if out != self.problems:         # a route recomputed while dragging: usually the same
            self.problems = out
            self.problemsChanged.emit()

    # --- settings (undoable) --------------------------------------------------------------
    def set_setting(self, name: str, value) -> None:
        """Change one setting through the undo stack; SimsError for a bad name or value."""
        text = value if isinstance(value, str) else repr(value)
        new = self.settings.with_assignments([f"{name}={text}"])
        if new == self.settings:
            return
        self.undo_stack.push(SettingsCommand(self, self.settings, new, f"{name} = {text}"))

    def apply_preset(self, name: str) -> None:
        """Every processing setting of the preset `name` (`settings.PRESETS`), one undoable
        step; the photo settings stay (the clock offset and sensor belong to the camera)."""
        from sims_core.settings import preset
        keep = {k: getattr(self.settings, k) for k in PHOTO_SETTINGS}
        self.replace_settings(preset(name).replace(**keep), f"preset {name}")

    def replace_settings(self, new: Settings, text: str = "settings") -> None:
        if new != self.settings:
            self.undo_stack.push(SettingsCommand(self, self.settings, new, text))

    def _apply_settings(self, new: Settings):
        old, self.settings = self.settings, new
        self.settingsChanged.emit()
        if self.walk is None:
            return
        if self.live is not None:       # the stream's own processor: the next redraws too
            self.live.set_settings(new)
        rematch = any(getattr(old, k) != getattr(new, k) for k in PHOTO_SETTINGS)
        changed = [k for k in old.to_dict() if getattr(old, k) != getattr(new, k)]
        self._route_gen += 1
        gen = self._route_gen
        task = Task(jobs.recompute_job, self.walk, self.photos_dir, new, rematch,
                    self.processed.as_walked(), changed, name="recomputing the route")

        def done(result, gen=gen):
            if gen != self._route_gen:
                return
            processed, match, rematched = result
            self.processed = self._correct(processed)
            if rematched:
                self.match = match
            self._marker_cats()
            self._problems()
            self.routeChanged.emit()
            if rematched:
                self.photosChanged.emit()
            if self.selected >= len(self.processed.route.viewpoints):
                self.select_viewpoint(-1)
            elif self.selected >= 0:
                self._render_composite()

        def failed(message, gen=gen, new=new, old=old):
            # a setting the walk refuses (a calibration file gone, a value the matcher
            # cannot use) does not stay in force: the change is undone (Redo would try it
            # again) and the message says so
            if gen != self._route_gen:
                return
            top = self.undo_stack.command(self.undo_stack.index() - 1) \
                if self.undo_stack.index() > 0 else None
            if isinstance(top, SettingsCommand) and top.new == new and self.settings == new \
                    and self.undo_stack.index() == self.undo_stack.count():
                self.undo_stack.undo()
                self._fail(f"{message} (the change was taken back)")
            else:
                self._fail(message)
        self._start(task, done, failed=failed)

    # --- the route's constraints (undoable) -------------------------------------------------
    def _correct(self, processed):
        """`processed` corrected with the document's constraints. Constraints that no longer
        apply (a viewpoint gone with new settings) leave the route as walked, and say why
        (`correction_error`, a problem); they are kept, to apply again when they can."""
        self.correction_error = None
        if processed is None or not self.constraints:
            return processed if processed is None else processed.as_walked()
        try:
            return correction.apply(processed, self.constraints)
        except SimsError as e:
            self.correction_error = f"the route is not corrected: {e}"
            return processed.as_walked()

    def _set_constraints(self, new) -> None:
        self.constraints = new
        if self.processed is None:
            return
        self.processed = self._correct(self.processed)
        self._route_gen += 1
        self._problems()
        self.routeChanged.emit()
        self.constraintsChanged.emit()

    def set_constraints(self, new, text: str) -> None:
        """Replace the constraints, one undoable step; SimsError (nothing changed) when they
        cannot apply to this walk (no steps, no such viewpoint)."""
        if new == self.constraints:
            return
        if self.processed is None:
            raise SimsError("open a walk before correcting its route")
        correction.check(self.processed.walked, new)
        self.undo_stack.push(ConstraintsCommand(self, self.constraints, new, text))

    def pin_viewpoint(self, i: int, x: float, y: float) -> None:
        """Viewpoint i is really at (x, y) metres."""
        self.set_constraints(self.constraints.pin(int(i), float(x), float(y)),
                             f"pin viewpoint {int(i) + 1} at ({float(x):.2f}, {float(y):.2f})")

    def unpin(self, i: int) -> None:
        if self.constraints.pinned(int(i)) is None:
            raise SimsError(f"viewpoint {int(i) + 1} is not pinned")
        self.set_constraints(self.constraints.unpin(int(i)), f"unpin viewpoint {int(i) + 1}")

    def set_closed(self, on: bool) -> None:
        self.set_constraints(self.constraints.with_closed(bool(on)),
                             "the walk ends where it began" if on else "the walk is not closed")

    def same_place(self, i: int, j: int) -> None:
        self.set_constraints(self.constraints.same_place(int(i), int(j)),
                             f"viewpoints {int(i) + 1} and {int(j) + 1}: the same place")

    def not_same_place(self, i: int, j: int) -> None:
        self.set_constraints(self.constraints.not_same_place(int(i), int(j)),
                             f"viewpoints {int(i) + 1} and {int(j) + 1}: not the same place")

    def drag_pin(self, i: int, x: float, y: float, finished: bool = False) -> None:
        """A marker dragged to (x, y): the route follows at every move (no undo step);
        when the drag finishes, the whole drag is one undoable pin."""
        i = int(i)
        self._drag(lambda c: c.pin(i, float(x), float(y)), finished,
                   f"pin viewpoint {i + 1} at ({x:.2f}, {y:.2f})")

    def _drag(self, change, finished: bool, text: str) -> None:
        """A drag's constraints: `change(constraints before the drag)` applied at every
        move, and pushed as one undoable step when it finishes."""
        if self.processed is None:
            return
        if self._drag_from is None:
            self._drag_from = self.constraints
            correction.check(self.processed.walked, change(self.constraints))
        new = change(self._drag_from)
        if not finished:
            self._set_constraints(new)
            return
        old, self._drag_from = self._drag_from, None
        self.constraints = old
        if new != old:
            self.undo_stack.push(ConstraintsCommand(self, old, new, text))
        else:
            self._set_constraints(old)

    def suggest_revisits(self, done, progress=None, failed=None):
        """Viewpoint pairs that look like one spot on two passes (sims_core.photos.revisits),
        found in the background from the photos: done([Revisit]) with those not rejected
        before. Nothing is applied: accept one with `same_place`."""
        from sims_core.photos import revisits
        if self.processed is None:
            raise SimsError("open a walk first")
        if self.match is None or not self.match.pairs:
            raise SimsError("revisits are found from the photos: open the walk's photo "
                            "folder first (File ▸ Open photo folder)")
        photos = revisits.viewpoint_photos(self.processed, self.match)
        route, same = self.processed.walked, self.constraints.same
        rejected = set(self.rejected_revisits)

        def finished(found):
            done([r for r in found if (r.i, r.j) not in rejected])
        return self.run(_revisit_job, route, photos, same, done=finished,
                        name="looking for revisits", progress=progress, failed=failed)

    def reject_revisit(self, i: int, j: int) -> None:
        """A suggested revisit the inspector says is not one: not suggested again."""
        self.rejected_revisits.add(tuple(sorted((int(i), int(j)))))

    def constraint_rows(self) -> list:
        """[{kind, what, text, residual, units}] of the constraints, with the residual each
        leaves (None while the route is not corrected)."""
        p = self.processed
        corr = p.correction if p is not None else None
        units = p.units if p is not None else ""
        out = []
        res = list(corr.residuals) if corr is not None else []
        for r in res:
            out.append({"kind": r.kind, "what": r.what, "text": _constraint_words(r),
                        "residual": r.residual, "units": units})
        if corr is None:
            for i, x, y in self.constraints.pins:
                out.append({"kind": "pin", "what": (i,), "residual": None, "units": units,
                            "text": f"viewpoint {i + 1} pinned at ({x:.2f}, {y:.2f}) m"})
            if self.constraints.closed:
                out.append({"kind": "closed", "what": (), "residual": None, "units": units,
                            "text": "the walk ends where it began"})
            for i, j in self.constraints.same:
                out.append({"kind": "same", "what": (i, j), "residual": None,
                            "units": units,
                            "text": f"viewpoints {i + 1} and {j + 1} are the same place"})
            for k, x, y in self.constraints.points:
                out.append({"kind": "point", "what": (k,), "residual": None, "units": units,
                            "text": f"the route after step {k} pinned at ({x:.2f}, {y:.2f}) m"})
        return out

    def pinned_positions(self) -> list:
        """Where the corrected route's pinned viewpoints and points are drawn: [(x, y)]."""
        p = self.processed
        if p is None or p.correction is None:
            return []
        r = p.route
        vps = r.viewpoints
        xs = np.concatenate(([r.start[0]], r.x))
        ys = np.concatenate(([r.start[1]], r.y))
        return ([(float(vps[i].x), float(vps[i].y)) for i, _x, _y in self.constraints.pins
                 if i < len(vps)]
                + [(float(xs[k]), float(ys[k])) for k, _x, _y in self.constraints.points
                   if k < len(xs)])

    def unpin_point(self, node: int) -> None:
        self.set_constraints(self.constraints.unpin_point(int(node)),
                             f"unpin the route after step {int(node)}")

    def drag_point(self, node: int, x: float, y: float, finished: bool = False) -> None:
        """Any point of the route (node: 0 the start, k after step k) dragged to (x, y):
        as `drag_pin`, one undoable step when the drag finishes."""
        node = int(node)
        self._drag(lambda c: c.pin_point(node, float(x), float(y)), finished,
                   f"pin the route after step {node} at ({x:.2f}, {y:.2f})")

    # --- reference annotations (the lab's ground truth) -----------------------------------
    def load_reference(self, path: str) -> None:
        """The ELAN export for this walk; its metrics follow every settings change.
        SimsError (naming the file) when it cannot be read; the previous one stays."""
        from sims_core.analysis.evaluation import load_reference
        if self.walk is None:
            raise SimsError("open a walk before its reference annotations")
        ann = load_reference(os.fspath(path))
        self.reference, self.reference_path = ann, os.fspath(path)
        self._evaluate()

    def remove_reference(self) -> None:
        self.reference = self.reference_path = self.evaluation = None
        self.referenceChanged.emit()

    def _auto_reference(self) -> None:
        """A walk folder holding reference.txt (as the simulator and the lab leave them)
        loads it; one that cannot be read is listed in Problems, nothing else."""
        from sims_core.analysis.evaluation import reference_path
        self.reference = self.reference_path = self.evaluation = None
        self.reference_error = None
        if self.log_path is None or self.live is not None:
            return
        path = reference_path(self.log_path)
        if os.path.isfile(path):
            try:
                self.load_reference(path)
            except SimsError as e:
                self.reference_error = str(e)

    def _evaluate(self) -> None:
        if self.reference is None or self.processed is None:
            return
        from sims_core.analysis.evaluation import evaluate
        try:
            self.evaluation = evaluate(self.processed, self.reference)
        except SimsError as e:
            self.evaluation = {"error": str(e)}
        self.referenceChanged.emit()

    # --- the lab's walk folders ------------------------------------------------------------
    def set_lab_walks(self, folders) -> None:
        folders = list(dict.fromkeys(os.path.abspath(os.fspath(f)) for f in folders))
        if folders != self.lab_walks:
            self.lab_walks = folders
            prefs.set_lab_walks(folders)
            self.labWalksChanged.emit()

    def add_lab_walks(self, folders) -> None:
        self.set_lab_walks(self.lab_walks + [os.fspath(f) for f in folders])

    # --- the time cursor and the replay ---------------------------------------------------
    def set_cursor(self, t_s) -> None:
        """A time hovered in a signal plot (None: the mouse left): the route shows where the
        walker was then."""
        t = None if t_s is None else float(t_s)
        if t != self.cursor_t:
            self.cursor_t = t
            self.cursorChanged.emit(t)

    def walker_at(self, t_s: float) -> dict:
        from sims_core.processing.replay import walker_at
        if self.processed is None:
            raise SimsError("no walk is open")
        return walker_at(self.processed, t_s)

    def set_replay(self, t_s) -> None:
        """Replay the walk up to `t_s` (the route and the viewpoints reached by then);
        None ends the replay and shows the whole walk again."""
        if t_s is not None:
            if self.processed is None:
                raise SimsError("no walk is open")
            from sims_core.processing.replay import time_span
            lo, hi = time_span(self.processed)
            t_s = min(max(float(t_s), lo), hi)
        if t_s != self.replay_t:
            self.replay_t = t_s
            self.replayChanged.emit()
            self.categoriesChanged.emit()      # the markers reached so far

    def reached(self, i: int) -> bool:
        """Viewpoint i has had its first photo by the replay's time (always, not replaying)."""
        if self.replay_t is None or self.processed is None:
            return True
        return self.processed.route.viewpoints[i].t_s <= self.replay_t

    # --- categories -----------------------------------------------------------------------
    def set_category_visible(self, cat: int, on: bool) -> None:
        c = self._category(cat)
        if c.visible != bool(on):
            self.undo_stack.push(CategoryCommand(
                self, cat, "visible", c.visible, bool(on),
                f"{'show' if on else 'hide'} category {cat}"))

    def set_category_colour(self, cat: int, colour: str) -> None:
        c = self._category(cat)
        colour = valid_colour(colour)
        if c.colour != colour:
            self.undo_stack.push(CategoryCommand(self, cat, "colour", c.colour, colour,
                                                 f"category {cat} colour {colour}"))

    def set_category_name(self, cat: int, name: str) -> None:
        c = self._category(cat)
        name = name.strip() or f"Category {cat}"
        if c.name != name:
            self.undo_stack.push(CategoryCommand(self, cat, "name", c.name, name,
                                                 f"category {cat} named {name!r}"))

    def _set_category(self, cat: int, what: str, value) -> None:
        """A category's name, colour or tick as a command sets it (and undoes it)."""
        c = self._category(cat)
        setattr(c, what, value)
        if what == "colour":
            prefs.set_category_colour(cat, value)
        elif what == "name":
            prefs.set_category_name(cat, value)
        self.categoriesChanged.emit()
        if what == "colour" and self.border and self.shown is not None:
            self._render_composite()

    # --- the inspection record ------------------------------------------------------------
    def set_record(self, field: str, value: str) -> None:
        """The record's `site`, `inspector` or `notes` (undoable; typing merges)."""
        if field not in RECORD_FIELDS:
            raise SimsError(f"{field!r} is not a field of the record (it has "
                            f"{', '.join(RECORD_FIELDS)})")
        value = _record_text(value, field)
        if self.record[field] != value:
            self.undo_stack.push(RecordCommand(self, field, self.record[field], value,
                                               f"{field} {value[:30]!r}"))

    def set_viewpoint_note(self, i: int, text: str) -> None:
        """Viewpoint i's note (0-based; undoable), printed on its page of the report."""
        n = 0 if self.processed is None else len(self.processed.route.viewpoints)
        if isinstance(i, bool) or not isinstance(i, (int, np.integer)) or not 0 <= i < n:
            raise SimsError(f"viewpoint {i!r} is not in this walk (it has {n})")
        text = _record_text(text, "a viewpoint's note")
        old = self.viewpoint_notes.get(int(i), "")
        if old != text:
            self.undo_stack.push(RecordCommand(self, int(i), old, text,
                                               f"note of viewpoint {int(i) + 1}"))

    def _set_record(self, field, value: str) -> None:
        if isinstance(field, int):
            if value:
                self.viewpoint_notes[field] = value
            else:
                self.viewpoint_notes.pop(field, None)
        else:
            self.record[field] = value
        self.recordChanged.emit()

    # --- unsaved work ----------------------------------------------------------------------
    @property
    def modified(self) -> bool:
        """Whether there is work a session has not kept: any undoable change since the walk
        opened or the session was saved, or a floor plan loaded, removed or faded since."""
        try:
            return self.walk is not None and (not self.undo_stack.isClean() or self._unsaved)
        except RuntimeError:            # the window is being taken down
            return False

    #: what each kind of undoable change is called when the user is asked to save it
    CHANGE_WORDS = (("SettingsCommand", "settings"), ("CategoryCommand", "categories"),
                    ("PlanCommand", "the floor plan's alignment"),
                    ("ConstraintsCommand", "route constraints"),
                    ("RecordCommand", "the inspection record"))

    def changes(self) -> list:
        """What the unsaved work is, in words, in CHANGE_WORDS order: the kinds of the
        changes done (or undone) since the session was saved, and the floor plan."""
        st = self.undo_stack
        clean, at = st.cleanIndex(), st.index()
        span = range(st.count()) if clean < 0 else range(min(clean, at), max(clean, at))
        kinds = {type(st.command(i)).__name__ for i in span}
        out = [word for name, word in self.CHANGE_WORDS if name in kinds]
        if self._unsaved and "the floor plan's alignment" not in out:
            out.append("the floor plan")
        return out

    def _clean_changed(self, clean: bool) -> None:
        try:
            self.modifiedChanged.emit(not clean or self._unsaved)
        except RuntimeError:            # the document is being taken down
            pass

    def mark_saved(self) -> None:
        self.undo_stack.setClean()
        self._unsaved = False
        self.modifiedChanged.emit(False)

    def _touch(self) -> None:
        if not self._unsaved:
            self._unsaved = True
            self.modifiedChanged.emit(True)

    def _category(self, cat) -> Category:
        try:
            return self.categories[int(cat)]
        except (KeyError, ValueError, TypeError):
            have = ", ".join(str(c) for c in self.categories) or "none"
            raise SimsError(f"category {cat!r} is not in this walk (it has {have})") from None

    def colour_of(self, cat: int) -> str:
        c = self.categories.get(cat)
        return c.colour if c else default_colour(cat)

    def marker_visible(self, i: int) -> bool:
        return self.reached(i) and any(self.categories[c].visible for c in self.marker_cats[i]
                                       if c in self.categories)

    def categories_shown(self) -> np.ndarray:
        """Per viewpoint, whether at least one of its categories is ticked (the replay's
        time aside: what the report covers)."""
        on = {c for c, k in self.categories.items() if k.visible}
        memo: dict = {}
        for cats in set(self.marker_cats):
            memo[cats] = any(c in on for c in cats)
        return np.fromiter((memo[c] for c in self.marker_cats), bool, len(self.marker_cats))

    def markers_visible(self) -> np.ndarray:
        """marker_visible of every viewpoint at once (a long walk has thousands)."""
        vis = self.categories_shown()
        if self.replay_t is not None and self.processed is not None and len(vis):
            t = np.fromiter((vp.t_s for vp in self.processed.route.viewpoints), float,
                            len(vis))
            vis &= t <= self.replay_t
        return vis

    def markers(self) -> list:
        vps = self.processed.route.viewpoints if self.processed else []
        return [{"viewpoint": i, "x": float(vp.x), "y": float(vp.y),
                 "categories": list(self.marker_cats[i]),
                 "colours": [self.colour_of(c) for c in self.marker_cats[i]],
                 "visible": self.marker_visible(i)} for i, vp in enumerate(vps)]

    # --- the composite --------------------------------------------------------------------
    def select_viewpoint(self, i: int) -> None:
        n = len(self.processed.route.viewpoints) if self.processed else 0
        i = int(i)
        if i >= n:
            raise SimsError(f"viewpoint {i} does not exist: the walk has {n}")
        self.selected = i if i >= 0 else -1
        self.hover_yaw = None
        self.selectionChanged.emit(self.selected)
        if self.selected < 0:
            self._composite_gen += 1
            self.shown, self.composite_error = None, None
            self.compositeChanged.emit()
            self.arrowChanged.emit()
        else:
            self._render_composite()

    def step_viewpoint(self, delta: int) -> None:
        """Next (+1) or previous (−1) visible viewpoint, wrapping."""
        n = len(self.marker_cats)
        if not n:
            return
        i = self.selected
        for _ in range(n):
            i = (i + delta) % n if i >= 0 else (0 if delta > 0 else n - 1)
            if self.marker_visible(i):
                self.select_viewpoint(i)
                return

    def composite_options(self, full_resolution=False):
        from sims_core.photos.composite import CompositeOptions
        width = self.composite_width
        return CompositeOptions(
            canvas_width=int(width), highlight_category=self.highlight,
            border_px=max(3, int(width) // 160) if self.border else 0,
            category_colours={c: hex_to_rgb(k.colour) for c, k in self.categories.items()},
            full_resolution=full_resolution)

    def set_border(self, on: bool):
        if self.border != bool(on):
            self.border = bool(on)
            if self.shown is not None or self.selected >= 0:
                self._render_composite()

    def set_highlight(self, cat):
        cat = None if cat in (None, 0, "") else int(cat)
        if cat is not None and cat not in (1, 2, 3, 4):
            raise SimsError(f"highlight: category {cat} (the pad has 1-4)")
        if self.highlight != cat:
            self.highlight = cat
            if self.selected >= 0:
                self._render_composite()

    def _render_composite(self):
        if self.selected < 0 or self.processed is None:
            return
        if self._composite_task is not None and self._composite_task.running:
            self._composite_task.cancel()
        self._composite_gen += 1
        gen, n = self._composite_gen, self.selected
        if self.match is None:
            self.shown = None
            self.composite_error = "no photo folder: open the walk's photos to see composites"
            self.compositeChanged.emit()
            self.arrowChanged.emit()
            return
        task = Task(images.composite_job, self.processed, self.match, n, self.composite_options(),
                    THUMB_SIZE, name=f"composite of viewpoint {n}")
        self._composite_task = task

        def done(result, gen=gen):
            if gen != self._composite_gen:
                return
            self.shown = Shown(*result[:5], notes=result[5], thumbs=result[6])
            self.composite_error = None
            self.hover_yaw = None
            self.compositeChanged.emit()
            self.arrowChanged.emit()

        def failed(message, gen=gen):
            if gen != self._composite_gen:
                return
            self.shown, self.composite_error = None, message
            self.compositeChanged.emit()
            self.arrowChanged.emit()
        self._start(task, done, failed)

    def set_hover(self, canvas_x: float | None) -> None:
        """The mouse over the composite at canvas x (None: it left)."""
        if self.shown is None:
            return
        from sims_core.photos.composite import direction_at
        yaw = None if canvas_x is None else float(direction_at(self.shown.layout, canvas_x))
        if yaw != self.hover_yaw:
            self.hover_yaw = yaw
            self.arrowChanged.emit()

    def arrow_bearing(self) -> float | None:
        if self.shown is None:
            return None
        if self.hover_yaw is not None:
            return float(self.hover_yaw) % 360.0
        from sims_core.photos.composite import centre_yaw
        return float(centre_yaw(self.shown.layout)) % 360.0

    def viewpoint_photos(self, i: int) -> list:
        """[(record, PhotoInfo or None)] of viewpoint i, in shutter order."""
        vp = self.processed.route.viewpoints[i]
        m = self.match
        cached = getattr(self, "_by_record", None)
        if cached is None or cached[0] is not m:   # once per match (None too), not per call
            cached = self._by_record = (m, {int(r): p for r, p in m.pairs} if m else {})
        by = cached[1]
        return [(int(r), by.get(int(r))) for r in vp.records.tolist()]

    def reading(self, record: int) -> dict:
        """What the rig recorded with one snapshot (the photo dialog's table)."""
        from sims_core.photos.photowalk import rig_datetime
        rec = self.walk.records
        r = int(record)
        from sims_core.photos import clock
        when, which = clock.wall_time(self.walk, self.match, r)
        return {"record": r, "t_s": float(self.walk.t_s[r]),
                "rig_time": rig_datetime(int(rec["timestamp"][r])).isoformat(
                    sep=" ", timespec="milliseconds"),
                # local wall-clock time: the rig's when set, else the camera's
                "time": None if when is None else when.isoformat(sep=" ",
                                                                 timespec="milliseconds"),
                "clock": which,
                "yaw": float(rec["camera_yaw"][r]), "pitch": float(rec["camera_pitch"][r]),
                "roll": float(rec["camera_roll"][r]), "range_in": int(rec["sonar_range"][r]),
                "category": int(rec["category"][r])}

    def thumbnails(self, i: int, size, done) -> Task:
        """Small images of viewpoint i's photos (None where it has none): done(list)."""
        paths = [ph.path if ph is not None else None for _, ph in self.viewpoint_photos(i)]
        return self._start(Task(images.thumbnails_job, paths, tuple(size), name="thumbnails"), done)

    def photo_image(self, path: str, max_side: int, done, failed=None) -> Task:
        """One photo upright, decoded to fit max_side px (0: full resolution):
        done((path, its upright (w, h), QImage)), or failed(message) instead of the
        window's error message."""
        return self._start(Task(images.photo_job, path, int(max_side), name=f"showing {path}"),
                           done, failed=failed)

    # --- the step detector's signal (the signal plot) -------------------------------------
    def step_signals(self) -> list:
        """[(leg, signal)] exactly as the step detector sees them with the current settings:
        leg 0 and 1 for the leg gyroscopes (counts above rest), -1 for a torso sensor (g)."""
        if self.walk is None:
            return []
        from sims_core.processing.steps import step_signals
        return step_signals(self.walk.records, self.settings)

    # --- the floor plan -------------------------------------------------------------------
    def load_plan(self, path: str, alignment: dict | None = None) -> Task:
        task = Task(floorplan.plan_job, os.fspath(path), name=f"reading the plan {path}")

        def done(result):
            p, arr = result
            h, w = arr.shape[:2]
            if alignment:
                try:
                    plan = FloorPlan(p, arr, alignment["p0"], alignment["q0"],
                                     alignment["p1"], alignment["q1"],
                                     alignment.get("opacity", 0.6))
                    plan.coefficients()
                except (KeyError, TypeError, ValueError, IndexError, OverflowError,
                        ZeroDivisionError, SimsError) as e:
                    why = str(e) if isinstance(e, SimsError) else f"{type(e).__name__}"
                    self._fail(f"{p}: the saved alignment is unusable ({why}); placed anew")
                    plan = None
            else:
                plan = None
            if plan is None:
                plan = FloorPlan(p, arr, *self._initial_placement(w, h))
            self.plan = plan
            if not alignment or self.session_path is None:
                self._touch()            # a plan the session does not hold yet
            self.floorPlanChanged.emit()
        return self._start(task, done)

    def _initial_placement(self, w, h):
        xs, ys = self.route_xy() if self.processed else (np.zeros(1), np.zeros(1))
        return initial_placement(xs, ys, w, h)

    def set_plan_alignment(self, p0, q0, p1, q1, dragging: bool = False) -> None:
        """Place the plan by two pixel ↔ route correspondences, one undoable step; while
        `dragging`, the plan follows without one, and `end_plan_drag` makes the whole drag
        one step."""
        if self.plan is None:
            raise SimsError("no floor plan is loaded")
        new = FloorPlan(self.plan.path, self.plan.image, tuple(map(float, p0)),
                        tuple(map(float, q0)), tuple(map(float, p1)), tuple(map(float, q1)),
                        self.plan.opacity)
        new.coefficients()
        if dragging:
            if self._plan_before is None:
                self._plan_before = self.plan
            self._set_plan(new)
            return
        old = self._plan_before or self.plan
        self._plan_before = None
        self.undo_stack.push(PlanCommand(self, old, new))

    def end_plan_drag(self) -> None:
        """The alignment dragged since the first `dragging` call: one undoable step."""
        old, self._plan_before = self._plan_before, None
        if old is not None and self.plan is not None and old is not self.plan:
            self.undo_stack.push(PlanCommand(self, old, self.plan))

    def _set_plan(self, plan) -> None:
        self.plan = plan
        self.floorPlanChanged.emit()

    def set_plan_opacity(self, opacity: float):
        if self.plan is not None:
            o = float(opacity)
            if not np.isfinite(o):
                raise SimsError(f"floor plan: opacity must be from 0 to 1 (got {opacity!r})")
            self.plan.opacity = float(min(max(o, 0.0), 1.0))
            self._touch()
            self.floorPlanChanged.emit()

    def remove_plan(self):
        if self.plan is not None:
            self.plan = None
            self._touch()
            self.floorPlanChanged.emit()

    def outputs(self, for_session=False):
        """The core's output guard for this walk: never over any file the walk is made of
        (`sims_core.output.walk_inputs`: the log, the reference and calibration beside it or
        in use, the plan, and for an export the session it came from), never into the
        photo folder."""
        from sims_core.output import Outputs, walk_inputs
        extra = [self.reference_path, self.plan.path if self.plan is not None else None,
                 None if for_session else self.session_path]
        return Outputs(inputs=walk_inputs(self.log_path, self.settings, extra),
                       folders=[self.photos_dir] if self.photos_dir else [])

    def warm_up(self) -> Task:
        """Load the core's compiled kernels in the background (`pipeline.warm_up`)."""
        from sims_core.processing.pipeline import warm_up
        # not a task the window waits for (it is not busy meanwhile); a walk opened now
        # simply shares the load
        self._warm_task = Task(jobs.warm_job, warm_up, name="loading the kernels")
        return self._warm_task.start()

    # --- what the window shows, in the core's terms ---------------------------------------
    def route_xy(self, walked: bool = False):
        """The path's vertices: the start, then the position after each step (`walked`:
        of the route as walked, before any correction)."""
        r = self.processed.walked if walked else self.processed.route
        return np.concatenate(([r.start[0]], r.x)), np.concatenate(([r.start[1]], r.y))

    def process_json(self) -> dict:
        """The `sims process --json` dict for this walk, photos and settings."""
        from sims_core.analysis.walk_json import process_json
        if self.processed is None:
            raise SimsError("no walk is open")
        return process_json(self.processed, None, self.match, self.photos_dir)

    def offset_origin(self) -> str | None:
        """How the clock offset in use came about (`clock.ORIGINS`): estimated from the
        photos, given by hand, or the estimate a session was saved with."""
        m = self.match
        if m is None or m.offset_s is None:
            return None
        if m.method != "manual":
            return "estimated"
        kept = self.session_offset
        return "session" if kept is not None and abs(kept - m.offset_s) < 1e-6 else "given"

    def summary(self) -> str:
        if self.processed is None:
            return "No walk open — File ▸ Open (Ctrl+O), or drop a walk folder here"
        w, r = self.walk, self.processed.walked      # the measurement, before correction
        unit = route_unit(self.settings)
        text = (f"{self.name}: {len(w):,} records, {w.duration_s:.0f} s · {self.processed.method}"
                f" · {len(r.steps)} steps · path {r.path_length:.1f} {unit} · "
                f"{len(r.viewpoints)} viewpoints · loop closure {r.loop_closure_error:.2f} "
                f"{unit} ({r.loop_closure_percent:.1f} %)")
        if self.processed.correction is not None:
            n = len(self.processed.correction.residuals)
            text += f" · corrected with {n} constraint{'s' if n > 1 else ''}"
        elif self.correction_error:
            text += " · not corrected (see Problems)"
        if self.match is not None:
            from sims_core.photos import clock
            from sims_core.words import plural
            text += (f" · {plural(self.match.matched, 'photo')} matched · "
                     f"{clock.date_words(w, self.match)}")
        return text


#: the inspection record's fields, and the longest text one may hold (a page of notes)
RECORD_FIELDS = ("site", "inspector", "notes")
RECORD_MAX = 20000


def _record_text(value, what: str) -> str:
    if not isinstance(value, str):
        raise SimsError(f"{what} must be text, not {type(value).__name__}")
    value = value.replace("\r\n", "\n").strip()
    if len(value) > RECORD_MAX:
        raise SimsError(f"{what} is {len(value):,} characters long; at most {RECORD_MAX:,}")
    return value


def _constraint_words(r) -> str:
    """A constraint (correction.Residual) in the panel's words, viewpoints numbered from 1."""
    if r.kind == "point":
        return r.describe() + " m"
    if r.kind == "pin":
        return f"viewpoint {r.what[0] + 1} pinned at ({r.target[0]:.2f}, {r.target[1]:.2f}) m"
    if r.kind == "closed":
        return "the walk ends where it began"
    return f"viewpoints {r.what[0] + 1} and {r.what[1] + 1} are the same place"


def _revisit_job(job, route, photos, same):
    from sims_core.photos import revisits
    return revisits.suggest(route, photos, same, progress=job.progress, check=job.check)
