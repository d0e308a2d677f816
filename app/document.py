"""One open walk: the core's objects and every request the views make of them.

The document is the only place in `app/` that runs the core's processing (loading, the
pipeline, photo matching, composites): views and panels listen to its signals and send it
requests, and never talk to each other. Work over a few milliseconds runs in a `Task` on the
thread pool; results come back here (the GUI thread) and are announced with signals.

Settings changes go through a QUndoStack of whole `Settings` objects, so the calibration
panels, the method chooser, the automation surface and undo/redo all drive the one object.
"""
from __future__ import annotations

import contextlib
import dataclasses
import functools
import os
import threading
from dataclasses import dataclass, field

import numpy as np
from PySide6.QtCore import QObject, Signal
from PySide6.QtGui import QImage, QUndoCommand, QUndoStack

from sims_core.errors import SimsError
from sims_core.settings import Settings

from . import prefs
from .workers import Task

#: Okabe & Ito's colour-blind-safe palette, in the order categories 1, 2, 3, 4, ... take it
OKABE_ITO = ["#D55E00", "#0072B2", "#009E73", "#E69F00", "#CC79A7", "#56B4E9", "#F0E442",
             "#000000"]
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


#: the composite's width on screen, px (photos are decoded at this scale)
SCREEN_COMPOSITE_WIDTH = 1600
THUMB_SIZE = (120, 90)              # the photo strip's thumbnails


def default_colour(cat: int) -> str:
    return OKABE_ITO[(int(cat) - 1) % len(OKABE_ITO)] if cat >= 1 else "#999999"


def hex_to_rgb(colour: str) -> tuple:
    c = colour.lstrip("#")
    return tuple(int(c[i:i + 2], 16) for i in (0, 2, 4))


def valid_colour(colour) -> str:
    if not (isinstance(colour, str) and len(colour) == 7 and colour[0] == "#"):
        raise SimsError(f"colour {colour!r}: expected #rrggbb")
    try:
        hex_to_rgb(colour)
    except ValueError:
        raise SimsError(f"colour {colour!r}: expected #rrggbb") from None
    return colour.lower()


@dataclass
class Category:
    number: int
    name: str
    colour: str                 # #rrggbb
    visible: bool = True


@dataclass
class Problem:
    kind: str                   # damaged bytes | photo file | unmatched photo | ...
    subject: str                # the file (or record) it is about
    text: str


@dataclass
class Shown:
    """The composite in the side panel."""
    viewpoint: int
    layout: object              # sims_core.photos.composite.Layout
    image: QImage
    drawn: list                 # Placements that made it onto the canvas
    items: list                 # CompositeItems of the viewpoint
    notes: list = field(default_factory=list)
    thumbs: dict = field(default_factory=dict)   # photo path → QImage for the strip

    def placements_json(self) -> dict:
        from sims_core.photos.composite import centre_yaw
        images = [{**p.to_json(), "z": z} for z, p in enumerate(self.drawn)]
        return {"canvas": self.layout.canvas_json(), "images": images,
                "notes": list(self.notes), "centre_yaw": centre_yaw(self.layout)}


@dataclass
class FloorPlan:
    """A plan image under the route, placed by two pixel ↔ route correspondences.

    Pixel (u, v) has v growing downwards; the route has y north (up). The map is the
    similarity w = a·z + b with z = u − i·v and w = x + i·y (complex numbers), so a plan can
    be turned, scaled and moved but never sheared.
    """
    path: str
    image: np.ndarray           # (h, w, 3 or 4) uint8
    p0: tuple                   # plan pixel ...
    q0: tuple                   # ... at this route point
    p1: tuple
    q1: tuple
    opacity: float = 0.6

    @property
    def size(self) -> tuple:
        return int(self.image.shape[1]), int(self.image.shape[0])

    def coefficients(self) -> tuple:
        z0, z1 = complex(self.p0[0], -self.p0[1]), complex(self.p1[0], -self.p1[1])
        w0, w1 = complex(*self.q0), complex(*self.q1)
        if z1 == z0:
            raise SimsError("floor plan: the two alignment points are the same pixel")
        a = (w1 - w0) / (z1 - z0)
        return a, w0 - a * z0

    def to_route(self, u, v) -> tuple:
        a, b = self.coefficients()
        w = a * complex(u, -v) + b
        return w.real, w.imag

    def to_pixel(self, x, y) -> tuple:
        a, b = self.coefficients()
        z = (complex(x, y) - b) / a
        return z.real, -z.imag

    def scale(self) -> float:
        """Route units per plan pixel."""
        return abs(self.coefficients()[0])

    def rotation_deg(self) -> float:
        return float(np.degrees(np.angle(self.coefficients()[0])))

    def to_json(self) -> dict:
        return {"image": self.path, "p0": list(self.p0), "q0": list(self.q0),
                "p1": list(self.p1), "q1": list(self.q1), "opacity": self.opacity}


def _pil_to_qimage(img) -> QImage:
    img = img.convert("RGB") if img.mode != "RGB" else img
    data = img.tobytes()
    q = QImage(data, img.width, img.height, 3 * img.width, QImage.Format.Format_RGB888)
    return q.copy()          # own the pixels (data is freed with this frame)


# --- the work done on the thread pool (plain functions of core objects) -------------------

def offset_words(seconds: float) -> str:
    """A clock offset a person can read: '+1634 y 183 d 05:29:06.1', '−2 min 03.5 s'."""
    sign = "−" if seconds < 0 else "+"
    s = abs(float(seconds))
    years, s = divmod(s, 365.2425 * 86400)
    days, s = divmod(s, 86400)
    h, s = divmod(s, 3600)
    mnt, s = divmod(s, 60)
    if years or days:
        return (f"{sign}{int(years)} y " if years else sign) + f"{int(days)} d " \
            f"{int(h):02d}:{int(mnt):02d}:{s:04.1f}"
    if h:
        return f"{sign}{int(h)} h {int(mnt):02d} min {s:04.1f} s"
    if mnt:
        return f"{sign}{int(mnt)} min {s:04.1f} s"
    return f"{sign}{s:.1f} s"


def marker_categories(processed) -> list:
    """The categories present at each viewpoint, as tuples: computed once per route (in
    the worker that made it, when it can) and kept with it."""
    cached = getattr(processed, "_sims_marker_cats", None)
    if cached is not None:
        return cached
    vps = processed.route.viewpoints
    if not vps:
        out = []
    else:   # vectorised: a long walk has thousands of viewpoints
        cat = processed.walk.records["category"]
        lengths = np.array([len(vp.records) for vp in vps])
        recs = np.concatenate([vp.records for vp in vps])
        owner = np.repeat(np.arange(len(vps)), lengths)
        pairs = np.unique(owner.astype(np.int64) * 256 + cat[recs].astype(np.int64))
        by_vp = np.split(pairs % 256, np.searchsorted(pairs // 256, np.arange(1, len(vps))))
        out = [tuple(a.tolist()) for a in by_vp]
    processed._sims_marker_cats = out
    return out


_gc_lock = threading.Lock()
_gc_pauses = [0, False]      # jobs holding the collector paused; whether it was enabled


@contextlib.contextmanager
def _collector_paused():
    """The cyclic collector paused while a job imports modules and loads kernels (shared by
    jobs that overlap), what they made frozen out of its full passes after. Imports make
    tens of thousands of objects: a full pass they set off while a walk loaded held every
    thread, the window's too, for 60-80 ms; numba's modules (some 80,000 objects) cost
    17-35 ms a pass later, in the same turn as a streamed batch's update. The price: the
    reference cycles a job leaves as garbage are frozen too and never freed (on the
    10-hour walk's load, 772 objects; collecting them first cost 54 ms with every thread
    held)."""
    import gc
    with _gc_lock:
        if _gc_pauses[0] == 0:
            _gc_pauses[1] = gc.isenabled()
            gc.disable()
        _gc_pauses[0] += 1
    try:
        yield
    finally:
        with _gc_lock:
            _gc_pauses[0] -= 1
            if _gc_pauses[0] == 0:
                gc.freeze()
                if _gc_pauses[1]:
                    gc.enable()


def _load_job(job, log, photos, settings):
    with _collector_paused():
        return _load(job, log, photos, settings)


def _load(job, log, photos, settings):
    from sims_core.processing.pipeline import process
    from sims_core.processing.walk import Walk
    job.progress(0, 3, f"Reading {os.path.basename(log) or log}")
    walk = Walk.load(log)
    job.check()
    job.progress(1, 3, f"Processing {len(walk):,} records")
    processed = process(walk, settings)
    job.check()
    match = None
    if photos:
        job.progress(2, 3, f"Reading the photos in {os.path.basename(photos.rstrip(os.sep))}")
        from sims_core.photos import photowalk
        match = photowalk.match_folder(walk, photos, settings)
    marker_categories(processed)
    # the reference's reader is imported here, so the window never pays for it when the
    # walk arrives (the folder's reference.txt is looked for then)
    import sims_core.analysis.evaluation  # noqa: F401
    job.progress(3, 3, "Drawing")
    return walk, processed, match


def _recompute_job(job, walk, photos, settings, rematch, old=None, changed=()):
    """The route at new settings, recomputing only what the changed settings affect: a
    heading constant keeps the detected steps, a step constant keeps the heading, a photo
    setting keeps the route (`old` is the processed walk before the change)."""
    from sims_core.processing.pipeline import process
    kinds = {setting_kind(k) for k in changed}
    if old is not None and kinds <= {"photos"}:
        processed = dataclasses.replace(old, settings=settings)
    elif old is not None and kinds <= {"heading"}:
        processed = process(walk, settings, steps=old.steps)
    elif old is not None and kinds <= {"steps"} and old.method == settings.method:
        from sims_core.processing.route import build_route
        from sims_core.processing.steps import detect_steps
        steps = detect_steps(walk, settings)
        notes = [n for n in old.notes if "no steps detected" not in n]
        if len(walk) and len(steps) == 0 and walk.kind != "snapshots":
            notes.append(f"{walk.source}: no steps detected with {settings.step_sensor} "
                         f"{settings.step_method}; the route stays at the start")
        processed = dataclasses.replace(old, settings=settings,
                                        route=build_route(walk, steps, old.heading),
                                        notes=notes)
    else:
        processed = process(walk, settings)
    marker_categories(processed)
    match = None
    if rematch and photos:
        job.check()
        from sims_core.photos import photowalk
        match = photowalk.match_folder(walk, photos, settings)
    return processed, match, rematch


#: EXIF Orientation → the turn that shows the stored pixels upright (as exif_transpose)
_UPRIGHT = {2: "FLIP_LEFT_RIGHT", 3: "ROTATE_180", 4: "FLIP_TOP_BOTTOM", 5: "TRANSPOSE",
            6: "ROTATE_270", 7: "TRANSVERSE", 8: "ROTATE_90"}
#: the orientations whose upright picture is the stored one turned a quarter
_TURNED = (5, 6, 7, 8)


def _exif_orientation(im) -> int:
    """An open image's EXIF Orientation (1 when it has none)."""
    return int(im.getexif().get(0x0112, 1) or 1)


def _upright(img, orientation: int):
    """The stored pixels `img` turned as the EXIF `orientation` says."""
    from PIL import Image
    if orientation in _UPRIGHT:
        return img.transpose(getattr(Image.Transpose, _UPRIGHT[orientation]))
    return img


def _thumbnail(img, size, aspect=None, orientation: int = 1) -> QImage:
    """A thumbnail fitted into `size`, upright as the camera's EXIF `orientation` says.
    `img` holds the photo's stored pixels, perhaps resized out of their shape (the
    composite's decode is at its angles of view): `aspect` (w/h of the stored pixels,
    default img's) gives them their shape back."""
    from PIL import Image
    aspect = aspect or img.width / img.height
    turned = orientation in _TURNED
    bw, bh = (size[1], size[0]) if turned else size      # the box, in stored pixels
    w, h = (bw, bw / aspect) if aspect >= bw / bh else (bh * aspect, bh)
    small = img.resize((max(1, round(w)), max(1, round(h))), Image.Resampling.BILINEAR,
                       reducing_gap=2.0)
    return _pil_to_qimage(_upright(small, orientation))


def _composite_job(job, processed, match, n, options, thumb_size):
    from sims_core.photos import photowalk
    from sims_core.photos.composite import layout, render_report
    items = photowalk.viewpoint_items(processed, match, n)
    lay = layout(items, options)
    job.check()
    thumbs = {}
    # PhotoInfo's sizes are as displayed: the stored pixels' shape is theirs turned back
    shape = {ph.path: ((ph.height / ph.width) if ph.orientation in _TURNED
                       else (ph.width / ph.height), ph.orientation)
             for _, ph in match.pairs if ph.height and ph.width}

    def decoded(p, img):   # the strip's thumbnails from the composite's own decode
        if img.width >= thumb_size[0] or img.height >= thumb_size[1]:
            aspect, orientation = shape.get(p.item.path, (None, 1))
            try:
                thumbs[p.item.path] = _thumbnail(img, thumb_size, aspect, orientation)
            except (OSError, ValueError):   # the strip then decodes that photo itself
                pass
    img, drawn, notes = render_report(lay, options, progress=job.progress,
                                      cancel=job.cancelled, decoded=decoded)
    if not drawn:
        raise SimsError(f"viewpoint {n}: none of its photos could be read ({notes[0]})")
    return n, lay, _pil_to_qimage(img), drawn, items, lay.notes + notes, thumbs


def _warm_job(job, warm_up):
    """The kernels loaded with the collector paused (see `_collector_paused`)."""
    with _collector_paused():
        return warm_up()


def _thumbnails_job(job, paths, size):
    from PIL import Image
    out = []
    for k, path in enumerate(paths):
        job.check()
        if path is None:
            out.append(None)
            continue
        try:
            with Image.open(path) as im:
                aspect = im.width / im.height
                orientation = _exif_orientation(im)
                im.draft("RGB", size)
                out.append(_thumbnail(im if im.mode == "RGB" else im.convert("RGB"), size,
                                      aspect, orientation))
        except (OSError, ValueError, SyntaxError, EOFError) as e:
            out.append(str(e)[:120])
    return out


def _photo_job(job, path, max_side):
    """One photo, upright as its EXIF orientation says, decoded to fit `max_side` px (0: at
    full resolution): (path, its upright full size, QImage)."""
    from PIL import Image
    from sims_core.photos.composite import decode_scaled
    try:
        with Image.open(path) as im:
            w, h = im.size
            orientation = _exif_orientation(im)
        k = 1.0 if max_side <= 0 else min(1.0, max_side / max(w, h))
        img, _ = decode_scaled(path, (max(1, round(w * k)), max(1, round(h * k))),
                               full_resolution=max_side <= 0)
        job.check()
        img = _upright(img, orientation)
        if orientation in _TURNED:
            w, h = h, w
    except (OSError, ValueError, SyntaxError, EOFError, Image.DecompressionBombError) as e:
        raise SimsError(f"{path}: cannot show it ({str(e)[:120]})") from None
    return path, (w, h), _pil_to_qimage(img)


def _plan_job(job, path):
    from PIL import Image
    try:
        with Image.open(path) as im:
            im.load()
            mode = "RGBA" if im.mode in ("RGBA", "LA", "P") else "RGB"
            arr = np.asarray(im.convert(mode)).copy()
    except (OSError, ValueError, SyntaxError, Image.DecompressionBombError) as e:
        raise SimsError(f"{path}: not an image SIMS can read ({str(e)[:120]})") from None
    return path, arr


class SettingsCommand(QUndoCommand):
    """One change of the settings (undo puts the previous object back)."""

    def __init__(self, doc: "Document", old: Settings, new: Settings, text: str):
        super().__init__(text)
        self.doc, self.old, self.new = doc, old, new

    def redo(self):
        self.doc._apply_settings(self.new)

    def undo(self):
        self.doc._apply_settings(self.old)


class Document(QObject):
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
    busyChanged = Signal(bool)
    cursorChanged = Signal(object)  # a time (s) hovered in a signal plot, or None
    replayChanged = Signal()        # the replay time (None: the whole walk shown)
    referenceChanged = Signal()     # reference annotations loaded, removed or re-evaluated
    labWalksChanged = Signal()      # the lab's walk folders (sweeps, method comparison)
    progress = Signal(int, int, str)   # the long import: i of n, what it is doing
    failed = Signal(str)            # a one-line message for the user (bad input)

    def __init__(self, parent=None):
        super().__init__(parent)
        self.settings = Settings()
        self.undo_stack = QUndoStack(self)
        self.log_path: str | None = None
        self.photos_dir: str | None = None
        self.walk = None
        self.processed = None
        self.match = None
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
        self.last_error: str | None = None
        self._pending: set = set()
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

    # --- bookkeeping ----------------------------------------------------------------------
    @property
    def busy(self) -> bool:
        return bool(self._pending)

    @property
    def name(self) -> str:
        if self.log_path is None:
            return ""
        base = os.path.basename(self.log_path)
        if base.lower() == "walk.dat":   # the rig's name for every log: the folder says more
            return os.path.basename(os.path.dirname(os.path.abspath(self.log_path))) or base
        return base

    def _start(self, task: Task, done, failed=None, progress=None) -> Task:
        was = self.busy
        self._pending.add(task)
        task.signals.done.connect(done)
        task.signals.failed.connect(failed or self._fail)
        if progress is not None:
            task.signals.progress.connect(progress)
        task.signals.finished.connect(lambda t=task: self._finished(t))
        task.start()
        if not was:
            self.busyChanged.emit(True)
        return task

    def _finished(self, task):
        self._pending.discard(task)
        if not self.busy:
            self.busyChanged.emit(False)

    def later(self, fn, delay_ms: int = 1) -> None:
        """Run fn on the GUI thread a turn of the event loop later (the document counts as
        busy until it has run). For views whose update and first paint together would
        hold the window longer than one turn should: the route of a long walk is drawn
        after the panels have had their turn, not in the same one."""
        from PySide6.QtCore import QTimer
        token = object()
        was = self.busy
        self._pending.add(token)

        def run():
            try:
                fn()
            finally:
                self._finished(token)
        QTimer.singleShot(delay_ms, self, run)
        if not was:
            self.busyChanged.emit(True)

    def _fail(self, message: str):
        self.last_error = message
        self.failed.emit(message)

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
        task = Task(_load_job, log, photos, settings, name=f"opening {log}")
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
        self.settings = settings
        self.undo_stack.clear()
        self._route_gen += 1
        self._composite_gen += 1
        self.selected, self.shown, self.hover_yaw = -1, None, None
        self.composite_error = None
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
        from . import live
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
        self.walk, self.processed = processed.walk, processed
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
        self.marker_cats = marker_categories(self.processed)

    def _problems(self):
        out = []
        walk, m = self.walk, self.match
        for note in walk.notes:
            kind = "damaged bytes" if "damaged" in note or "incomplete" in note else "log"
            out.append(Problem(kind, os.path.basename(walk.source), note))
        for note in self.processed.notes:
            if note not in walk.notes:
                out.append(Problem("processing", os.path.basename(walk.source), note))
        if self.reference_error:
            subject, _, text = self.reference_error.partition(": ")
            out.append(Problem("reference", os.path.basename(subject), text or subject))
        if self.log_path is not None and self.photos_dir is None and len(walk.snapshot_idx):
            out.append(Problem("photos", "", f"no photo folder: the {len(walk.snapshot_idx)} "
                               f"snapshot(s) show no photos (File ▸ Open photo folder)"))
        if m is not None:
            found = m.offset_s is not None
            if not found:
                # first, why the photos' times settle no offset (too few pairs, chance, a
                # tie): every photo and snapshot is unmatched for that one reason
                out.append(Problem("clock offset", "", "not found: " + (
                    m.refused or "no photo matches a snapshot")
                    + "; give the offset (Photos ▸ Clock offset)"))
            for p in m.problems:
                subject, _, text = p.partition(": ")
                out.append(Problem("photo file", os.path.basename(subject), text or p))
            for name in m.unmatched_photos:
                out.append(Problem("unmatched photo", name,
                                   "no snapshot of the walk at its time (taken with the rig "
                                   "off, or from another walk)" if found
                                   else "not matched: no clock offset"))
            if found:
                for r in m.unmatched_snapshots:
                    out.append(Problem("unmatched snapshot", f"record {int(r)}",
                                       f"no photo at {walk.t_s[int(r)]:.1f} s (deleted from "
                                       f"the camera?)"))
                how = "given" if m.method == "manual" else "estimated"
                resid = "" if m.residual_s is None else f", median residual {m.residual_s:.3f} s"
                out.append(Problem("clock offset", "", f"{how}: camera − rig = "
                                   f"{m.offset_s:.3f} s ({offset_words(m.offset_s)}); "
                                   f"{m.matched} photo(s) matched{resid}"))
            elif m.unmatched_snapshots:
                n = len(m.unmatched_snapshots)
                out.append(Problem("unmatched snapshot", f"{n} record(s)",
                                   f"no photo matched to the walk's {n} snapshot(s): no "
                                   f"clock offset"))
            for note in m.notes:
                if note.startswith(("nearly ambiguous", "weak match")):
                    out.append(Problem("clock offset", "", note.replace(
                        "(offset_s)", "(Photos ▸ Clock offset)")))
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

    def replace_settings(self, new: Settings, text: str = "settings") -> None:
        if new != self.settings:
            self.undo_stack.push(SettingsCommand(self, self.settings, new, text))

    def _apply_settings(self, new: Settings):
        old, self.settings = self.settings, new
        self.settingsChanged.emit()
        if self.walk is None:
            return
        rematch = any(getattr(old, k) != getattr(new, k) for k in PHOTO_SETTINGS)
        changed = [k for k in old.to_dict() if getattr(old, k) != getattr(new, k)]
        self._route_gen += 1
        gen = self._route_gen
        task = Task(_recompute_job, self.walk, self.photos_dir, new, rematch,
                    self.processed, changed, name="recomputing the route")

        def done(result, gen=gen):
            if gen != self._route_gen:
                return
            processed, match, rematched = result
            self.processed = processed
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
        self._start(task, done)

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
            c.visible = bool(on)
            self.categoriesChanged.emit()

    def set_category_colour(self, cat: int, colour: str) -> None:
        c = self._category(cat)
        colour = valid_colour(colour)
        if c.colour != colour:
            c.colour = colour
            prefs.set_category_colour(cat, colour)
            self.categoriesChanged.emit()
            if self.border and self.shown is not None:
                self._render_composite()

    def set_category_name(self, cat: int, name: str) -> None:
        c = self._category(cat)
        name = name.strip() or f"Category {cat}"
        if c.name != name:
            c.name = name
            prefs.set_category_name(cat, name)
            self.categoriesChanged.emit()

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
        task = Task(_composite_job, self.processed, self.match, n, self.composite_options(),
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
        return {"record": r, "t_s": float(self.walk.t_s[r]),
                "rig_time": rig_datetime(int(rec["timestamp"][r])).isoformat(
                    sep=" ", timespec="milliseconds"),
                "yaw": float(rec["camera_yaw"][r]), "pitch": float(rec["camera_pitch"][r]),
                "roll": float(rec["camera_roll"][r]), "range_in": int(rec["sonar_range"][r]),
                "category": int(rec["category"][r])}

    def thumbnails(self, i: int, size, done) -> Task:
        """Small images of viewpoint i's photos (None where it has none): done(list)."""
        paths = [ph.path if ph is not None else None for _, ph in self.viewpoint_photos(i)]
        return self._start(Task(_thumbnails_job, paths, tuple(size), name="thumbnails"), done)

    def photo_image(self, path: str, max_side: int, done, failed=None) -> Task:
        """One photo upright, decoded to fit max_side px (0: full resolution):
        done((path, its upright (w, h), QImage)), or failed(message) instead of the
        window's error message."""
        return self._start(Task(_photo_job, path, int(max_side), name=f"showing {path}"), done,
                           failed=failed)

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
        task = Task(_plan_job, os.fspath(path), name=f"reading the plan {path}")

        def done(result):
            p, arr = result
            h, w = arr.shape[:2]
            if alignment:
                try:
                    plan = FloorPlan(p, arr, tuple(alignment["p0"]), tuple(alignment["q0"]),
                                     tuple(alignment["p1"]), tuple(alignment["q1"]),
                                     float(alignment.get("opacity", 0.6)))
                    plan.coefficients()
                except (KeyError, TypeError, ValueError, SimsError) as e:
                    self._fail(f"{p}: the saved alignment is unusable ({e}); placed anew")
                    plan = None
            else:
                plan = None
            if plan is None:
                plan = FloorPlan(p, arr, *self._initial_placement(w, h))
            self.plan = plan
            self.floorPlanChanged.emit()
        return self._start(task, done)

    def _initial_placement(self, w, h):
        """The plan over the route's extent, unturned (a start for the alignment)."""
        xs, ys = self.route_xy() if self.processed else (np.zeros(1), np.zeros(1))
        cx, cy = (xs.min() + xs.max()) / 2, (ys.min() + ys.max()) / 2
        extent = max(xs.max() - xs.min(), ys.max() - ys.min(), 1.0) * 1.2
        s = extent / max(w, h)
        return (w / 2, h / 2), (cx, cy), (w / 2 + w / 4, h / 2), (cx + s * w / 4, cy)

    def set_plan_alignment(self, p0, q0, p1, q1) -> None:
        if self.plan is None:
            raise SimsError("no floor plan is loaded")
        new = FloorPlan(self.plan.path, self.plan.image, tuple(map(float, p0)),
                        tuple(map(float, q0)), tuple(map(float, p1)), tuple(map(float, q1)),
                        self.plan.opacity)
        new.coefficients()
        self.plan = new
        self.floorPlanChanged.emit()

    def set_plan_opacity(self, opacity: float):
        if self.plan is not None:
            self.plan.opacity = float(min(max(opacity, 0.0), 1.0))
            self.floorPlanChanged.emit()

    def remove_plan(self):
        if self.plan is not None:
            self.plan = None
            self.floorPlanChanged.emit()

    def outputs(self, for_session=False):
        """The core's output guard for this walk: never over the log, the plan or (for an
        export) the session it came from, never into the photo folder."""
        from sims_core.output import Outputs
        inputs = [self.log_path]
        if self.plan is not None:
            inputs.append(self.plan.path)
        if self.session_path and not for_session:
            inputs.append(self.session_path)
        return Outputs(inputs=inputs, folders=[self.photos_dir] if self.photos_dir else [])

    def warm_up(self) -> Task:
        """Load the core's compiled kernels in the background (`pipeline.warm_up`)."""
        from sims_core.processing.pipeline import warm_up
        # not a task the window waits for (it is not busy meanwhile); a walk opened now
        # simply shares the load
        self._warm_task = Task(_warm_job, warm_up, name="loading the kernels")
        return self._warm_task.start()

    def run(self, fn, *args, done, name="", progress=None, failed=None,
            cancelled=None) -> Task:
        """Any other background work of the window (exports, sweeps): fn(job, *args) →
        done(result); `failed(message)` instead of the window's error message, and
        `cancelled()`, when given."""
        task = Task(fn, *args, name=name)
        if cancelled is not None:
            task.signals.cancelled.connect(cancelled)
        return self._start(task, done, failed=failed, progress=progress)

    # --- what the window shows, in the core's terms ---------------------------------------
    def route_xy(self):
        """The path's vertices: the start, then the position after each step."""
        r = self.processed.route
        return np.concatenate(([0.0], r.x)), np.concatenate(([0.0], r.y))

    def process_json(self) -> dict:
        """The `sims process --json` dict for this walk, photos and settings."""
        from sims_core.analysis.walk_json import process_json
        if self.processed is None:
            raise SimsError("no walk is open")
        return process_json(self.processed, None, self.match, self.photos_dir)

    def summary(self) -> str:
        if self.processed is None:
            return "No walk open — File ▸ Open (Ctrl+O), or drop a walk folder here"
        w, r = self.walk, self.processed.route
        unit = "m" if self.settings.stride_mode != "unit" else "steps"
        text = (f"{self.name}: {len(w):,} records, {w.duration_s:.0f} s · {self.processed.method}"
                f" · {len(r.steps)} steps · path {r.path_length:.1f} {unit} · "
                f"{len(r.viewpoints)} viewpoints · loop closure {r.loop_closure_error:.2f} "
                f"{unit} ({r.loop_closure_percent:.1f} %)")
        if self.match is not None:
            off = "unknown" if self.match.offset_s is None else offset_words(self.match.offset_s)
            text += f" · {self.match.matched} photos matched, clock offset {off}"
        return text
