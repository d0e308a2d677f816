"""The library: walks kept on the inspector's machine, imported from the rig's drive.

An inspector comes back with the rig's USB drive (and the camera's card, often the same
drive). *Import* copies each walk log found there, with the photos that belong to it (by
the clock match), into a folder of its own in the library, every file verified by its
SHA-256 against the drive's, and never writes to the drive. Sessions then refer to the
library's copy, so a walk opens with the drive unplugged.

    <library>/<YYYY-MM-DD_HHMM>-<sha8>/walk.dat       the log, byte for byte
                                       photos/…       the walk's photos, byte for byte
                                       walk.json      the manifest: what came from where,
                                                      every file's size and SHA-256, the
                                                      walk's date, duration, steps, photos
                                       thumbnail.jpg  a small picture for the list

A walk is in the library once its folder has its manifest. Until then it is copied into
`.partial-<id>` beside, which the listing never shows; an import cut short (the drive
pulled out, a full disk, Cancel) leaves it there, and the next import of the same drive
resumes it (files already copied and verified are kept), then renames it into place in one
step. Importing a drive twice recognises the walks already in (by the log's checksum) and
copies nothing again.

`survey(drive)` finds the walks on a drive with what a chooser shows (date, duration,
photos); `import_walks(candidates, root)` copies them; `walks(root)` lists the library.
The default library folder is the platform's data folder (`default_root`); `SIMS_LIBRARY`
replaces it (tests, scripts).
"""
from __future__ import annotations

import datetime as _dt
import errno
import hashlib
import json
import os
import shutil
import sys
from dataclasses import dataclass, field

from .errors import SimsError

FORMAT_VERSION = 1
KEY = "sims_library_walk"
MANIFEST = "walk.json"
THUMBNAIL = "thumbnail.jpg"
PARTIAL = ".partial-"
CHUNK = 1 << 20
#: space kept free on the library's disk beyond what an import needs
MARGIN_BYTES = 16 << 20


def default_root() -> str:
    """The library folder: `SIMS_LIBRARY`, else the platform's data folder's `SIMS/library`
    (XDG_DATA_HOME on Linux, %LOCALAPPDATA% on Windows, Application Support on macOS)."""
    env = os.environ.get("SIMS_LIBRARY")
    if env:
        return os.path.abspath(env)
    if sys.platform.startswith("win"):
        base = os.environ.get("LOCALAPPDATA") or os.path.expanduser(r"~\AppData\Local")
        return os.path.join(base, "SIMS", "library")
    if sys.platform == "darwin":
        return os.path.expanduser("~/Library/Application Support/SIMS/library")
    base = os.environ.get("XDG_DATA_HOME") or os.path.expanduser("~/.local/share")
    return os.path.join(base, "sims", "library")


@dataclass
class Candidate:
    """A walk found on a drive, with what the chooser shows and the files it would copy."""
    log: str
    sha256: str
    size: int
    date: str | None                 # "2011-08-14 22:43" (wall clock), None: unknown
    clock: str | None                # "rig" | "camera" | None
    duration_s: float
    records: int
    snapshots: int
    photos: list = field(default_factory=list)      # paths on the drive
    unassigned: int = 0              # of those, photos that matched no walk of the drive
    extra: list = field(default_factory=list)       # files beside the log (reference…)
    existing: str | None = None      # the library folder it is already in
    matched: list = field(default_factory=list)     # of `photos`, those its snapshots pair
    start: _dt.datetime | None = None

    @property
    def walk_id(self) -> str:
        stamp = self.start.strftime("%Y-%m-%d_%H%M") if self.start else "undated"
        return f"{stamp}-{self.sha256[:8]}"

    def describe(self) -> str:
        """'2011-08-14 22:43 · 4 min 57 s · 30 photos · walk.dat'."""
        when = self.date or "date unknown"
        return (f"{when} · {_duration(self.duration_s)} · {len(self.photos)} photo"
                f"{'' if len(self.photos) == 1 else 's'} · {os.path.basename(self.log)}"
                + (" · already in the library" if self.existing else ""))


def _duration(s: float) -> str:
    s = max(0.0, float(s))
    if s < 60:
        return f"{s:.0f} s"
    if s < 3600:
        return f"{int(s // 60)} min {int(s % 60):02d} s"
    return f"{int(s // 3600)} h {int(s % 3600 // 60):02d} min"


DRIVE_HINT = " (was the drive removed?)"


def file_sha256(path: str, check=None, hint: str = DRIVE_HINT) -> tuple:
    """(size, hex SHA-256) of a file, read in chunks; SimsError naming it (and `hint`)
    when unreadable."""
    h = hashlib.sha256()
    size = 0
    try:
        with open(path, "rb") as f:
            while True:
                if check is not None:
                    check()
                b = f.read(CHUNK)
                if not b:
                    break
                size += len(b)
                h.update(b)
    except OSError as e:
        raise SimsError(f"{path}: cannot read: {e.strerror or e}{hint}") from None
    return size, h.hexdigest()


# --- finding the walks on a drive ------------------------------------------------------------
def survey(drive: str, root: str | None = None, progress=None, check=None) -> list:
    """The walks on `drive` (a folder: a USB drive, a card, a walk folder), each a
    `Candidate` with the photos that belong to it: those the clock match pairs with its
    snapshots; a photo that matches no walk goes with every walk of the drive when there
    are several (nothing on the drive is left behind), all photos when there is one."""
    from . import discover
    from .photos.exif import PhotoOptions, scan_folder
    from .photos.matching import match_photos
    from .photos import clock
    from .processing.walk import Walk
    drive = os.path.abspath(os.fspath(drive))
    if not os.path.isdir(drive):
        raise SimsError(f"{drive}: no such folder (a drive or a walk folder is imported)")
    found = discover.discover(drive, progress=progress, check=check)
    logs = [p for p in found.logs if p.lower().endswith(".dat")]
    if not logs:
        raise SimsError(f"{drive}: no walk log (.dat) on it: nothing to import")
    jpegs, infos = [], []
    for d, _n in found.photo_dirs:
        for name in sorted(os.listdir(d)):
            p = os.path.join(d, name)
            if name.lower().endswith(discover.JPEG_ENDINGS) and os.path.isfile(p):
                jpegs.append(p)
        photos, _problems = scan_folder(d, PhotoOptions())
        infos.extend(photos)
    known = _known(root) if root else {}
    out = []
    owner: dict = {}                 # photo path -> (|residual|, candidate index)
    for k, log in enumerate(logs):
        if check is not None:
            check()
        if progress is not None:
            progress(k, len(logs), f"reading {os.path.relpath(log, drive)}")
        size, sha = file_sha256(log, check)
        try:
            walk = Walk.load(log)
        except SimsError as e:
            raise SimsError(f"{log}: {e}") from None
        match = match_photos(walk, infos) if len(walk.snapshot_idx) and infos else None
        a, _b, which = clock.walk_span(walk, match) if len(walk) else (None, None, None)
        c = Candidate(log, sha, size, a.strftime("%Y-%m-%d %H:%M") if a else None, which,
                      float(walk.duration_s), len(walk), int(len(walk.snapshot_idx)),
                      start=a)
        folder = os.path.dirname(log)
        c.extra = [os.path.join(folder, n) for n in ("reference.txt", "mag_calibration.dat",
                                                     "distance.txt")
                   if os.path.isfile(os.path.join(folder, n))]
        c.existing = known.get(sha)
        if match is not None and match.offset_s is not None:
            for r, e in zip(match.pairs, match.residuals or [0.0] * len(match.pairs)):
                path = os.path.abspath(r[1].path)
                if path not in owner or abs(e) < owner[path][0]:
                    owner[path] = (abs(e), k)
        out.append(c)
    for p in jpegs:
        got = owner.get(os.path.abspath(p))
        for k, c in enumerate(out):
            if got is None or got[1] == k:
                c.photos.append(p)
                if got is not None:
                    c.matched.append(os.path.abspath(p))
                if got is None and len(out) > 1:
                    c.unassigned += 1
    return out


def _known(root: str) -> dict:
    """{log sha256: library folder} of the walks in the library at `root`."""
    return {w["sha256"]: w["path"] for w in walks(root) if w.get("sha256")}


# --- copying --------------------------------------------------------------------------------
def _check_root(root: str) -> None:
    try:
        os.makedirs(root, exist_ok=True)
    except OSError as e:
        raise SimsError(f"library folder {root}: cannot make it: {e.strerror or e}") from None
    probe = os.path.join(root, f".probe-{os.getpid()}")
    try:
        with open(probe, "wb"):
            pass
        os.remove(probe)
    except OSError as e:
        what = "read-only" if e.errno in (errno.EROFS, errno.EACCES, errno.EPERM) else \
            (e.strerror or str(e))
        raise SimsError(f"library folder {root}: cannot write there ({what}): choose "
                        f"another library folder (File ▸ Library folder…)") from None


def _copy(src: str, dst: str, check=None, done_bytes=None) -> tuple:
    """Copy `src` to `dst` (through `dst`.part, renamed once whole), hashing what is read;
    then read the copy back and compare: (size, sha256). Nothing half written stays."""
    tmp = dst + ".part"
    h = hashlib.sha256()
    size = 0
    try:
        fin = open(src, "rb")
    except OSError as e:
        raise SimsError(f"{src}: cannot read: {e.strerror or e} (was the drive "
                        f"removed?)") from None
    try:
        with fin, open(tmp, "wb") as fout:
            while True:
                if check is not None:
                    check()
                try:
                    b = fin.read(CHUNK)
                except OSError as e:
                    raise SimsError(f"{src}: cannot read: {e.strerror or e} (was the drive "
                                    f"removed?)") from None
                if not b:
                    break
                fout.write(b)
                size += len(b)
                h.update(b)
                if done_bytes is not None:
                    done_bytes(len(b))
            fout.flush()
            os.fsync(fout.fileno())
    except OSError as e:
        _remove(tmp)
        if e.errno == errno.ENOSPC:
            raise SimsError(f"{os.path.dirname(dst)}: the disk is full: free some space and "
                            f"import again (what is copied is kept and the import "
                            f"resumes)") from None
        raise SimsError(f"{dst}: cannot write: {e.strerror or e}") from None
    except BaseException:
        _remove(tmp)
        raise
    back = file_sha256(tmp)
    if back != (size, h.hexdigest()):
        _remove(tmp)
        raise SimsError(f"{dst}: the copy does not read back as {src} did (checksum "
                        f"differs): the disk may be failing; import again")
    os.replace(tmp, dst)
    return size, h.hexdigest()


def _remove(path: str) -> None:
    try:
        os.remove(path)
    except OSError:
        pass


def _atomic_json(path: str, data: dict) -> None:
    tmp = path + ".part"
    try:
        with open(tmp, "w", encoding="utf-8") as f:
            json.dump(data, f, indent=1)
            f.write("\n")
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as e:
        _remove(tmp)
        if e.errno == errno.ENOSPC:
            raise SimsError(f"{os.path.dirname(path)}: the disk is full: free some space "
                            f"and import again") from None
        raise SimsError(f"{path}: cannot write: {e.strerror or e}") from None


def _photo_names(paths: list) -> list:
    """A name in photos/ for each photo: its file name, or with its camera folder's name
    before it where two folders hold the same name (DCIM/100A/X.JPG and DCIM/101A/X.JPG)."""
    seen: dict = {}
    for p in paths:
        seen.setdefault(os.path.basename(p).lower(), []).append(p)
    out = []
    for p in paths:
        base = os.path.basename(p)
        if len(seen[base.lower()]) > 1:
            base = f"{os.path.basename(os.path.dirname(p))}_{base}"
        out.append(base)
    return out


@dataclass
class Imported:
    path: str                        # the walk's library folder
    new: bool                        # False: it was in the library already
    copied_bytes: int = 0
    resumed_files: int = 0           # files a cut-short import had copied and verified


def import_walks(candidates: list, root: str, drive: str = "", progress=None,
                 check=None) -> list:
    """Copy each `Candidate` into the library at `root` (see the module): a list of
    `Imported`, in the candidates' order."""
    root = os.path.abspath(os.fspath(root))
    _check_root(root)
    todo = [c for c in candidates if not c.existing]
    need = 0
    for c in todo:
        need += c.size + sum(_size(p) for p in c.photos + c.extra)
    free = shutil.disk_usage(root).free
    if need + MARGIN_BYTES > free:
        raise SimsError(f"library folder {root}: {need / 1e6:,.1f} MB to import and "
                        f"{free / 1e6:,.1f} MB free: free some space, or choose another "
                        f"library folder (File ▸ Library folder…); nothing was copied")
    total = max(need, 1)
    copied = [0]

    def tick(n):
        copied[0] += n
        if progress is not None:
            progress(int(copied[0] * 1000 // total), 1000,
                     f"copying {copied[0] / 1e6:,.1f} of {need / 1e6:,.1f} MB")
    out = []
    for c in candidates:
        if c.existing:
            out.append(Imported(c.existing, False))
            continue
        out.append(_import_one(c, root, drive, tick, check))
    return out


def _size(p: str) -> int:
    try:
        return os.path.getsize(p)
    except OSError:
        return 0


def _import_one(c: Candidate, root: str, drive: str, tick, check) -> Imported:
    final = os.path.join(root, c.walk_id)
    if os.path.exists(os.path.join(final, MANIFEST)):
        return Imported(final, False)
    part = os.path.join(root, PARTIAL + c.walk_id)
    try:
        os.makedirs(os.path.join(part, "photos"), exist_ok=True)
    except OSError as e:
        raise SimsError(f"library folder {root}: cannot write: {e.strerror or e}") from None
    # what an import cut short had copied and verified (its own record of each file)
    ledger_path = os.path.join(part, "copied.json")
    try:
        with open(ledger_path, encoding="utf-8") as f:
            ledger = json.load(f)
        if not isinstance(ledger, dict):
            ledger = {}
    except (OSError, ValueError):
        ledger = {}
    files = [(c.log, "walk.dat")] + [(p, os.path.basename(p)) for p in c.extra] + \
        list(zip(c.photos, (os.path.join("photos", n) for n in _photo_names(c.photos))))
    entries = []
    resumed = 0
    copied = 0
    for src, rel in files:
        dst = os.path.join(part, rel)
        have = ledger.get(rel)
        size = _size(src)
        if have and have.get("size") == size and os.path.isfile(dst) and \
                file_sha256(dst, check) == (have["size"], have["sha256"]):
            # copied and verified before; the drive's file must still be that one
            if file_sha256(src, check)[1] == have["sha256"]:
                resumed += 1
                tick(size)
                entries.append({"name": rel, "source": src, **have})
                continue
        size, sha = _copy(src, dst, check, tick)
        copied += size
        if rel == "walk.dat" and sha != c.sha256:
            raise SimsError(f"{src}: changed while it was imported (its checksum differs "
                            f"from when the drive was read): import again")
        ledger[rel] = {"size": size, "sha256": sha}
        _atomic_json(ledger_path, ledger)
        entries.append({"name": rel, "source": src, "size": size, "sha256": sha})
    summary = _summary(os.path.join(part, "walk.dat"), os.path.join(part, "photos"))
    # the thumbnail is one of the walk's own photos (a photo that matched no walk of the
    # drive, such as an ID sheet, goes with every walk, and would stand for all of them)
    mine = set(c.matched)
    _thumbnail(part, sorted((e for e in entries if e["name"].startswith("photos" + os.sep)),
                            key=lambda e: os.path.abspath(e["source"]) not in mine))
    manifest = {
        KEY: FORMAT_VERSION,
        "imported": _dt.datetime.now().isoformat(timespec="seconds"),
        "drive": drive, "log": {"source": c.log, "size": c.size, "sha256": c.sha256},
        "date": c.date, "clock": c.clock, "duration_s": c.duration_s, "records": c.records,
        "snapshots": c.snapshots, "photos": len(c.photos),
        "photos_unassigned": c.unassigned, "site": "", **summary,
        "files": entries}
    _atomic_json(os.path.join(part, MANIFEST), manifest)
    _remove(ledger_path)
    try:
        os.replace(part, final)
    except OSError as e:
        raise SimsError(f"{final}: cannot put the imported walk in place: "
                        f"{e.strerror or e}") from None
    return Imported(final, True, copied, resumed)


def _summary(log: str, photos: str) -> dict:
    """Steps and viewpoints at the default settings, for the list (the walk opens at its own)."""
    from .processing.pipeline import process
    from .processing.walk import Walk
    from .settings import Settings
    try:
        p = process(Walk.load(log), Settings())
        return {"steps": len(p.route.steps), "viewpoints": len(p.route.viewpoints)}
    except SimsError:
        return {"steps": None, "viewpoints": None}


THUMB_PX = 160


def _thumbnail(folder: str, photos: list) -> None:
    """A small JPEG of the walk's first readable photo (none without photos)."""
    from PIL import Image, ImageOps
    for e in photos:
        try:
            with Image.open(os.path.join(folder, e["name"])) as im:
                im = ImageOps.exif_transpose(im)
                im.thumbnail((THUMB_PX, THUMB_PX))
                im.convert("RGB").save(os.path.join(folder, THUMBNAIL), "JPEG", quality=80)
            return
        except Exception:       # a damaged photo: the next one
            continue


# --- the library's list ---------------------------------------------------------------------
def read_manifest(folder: str) -> dict | None:
    """A library walk's manifest, or None when `folder` holds none (or a damaged one)."""
    try:
        with open(os.path.join(folder, MANIFEST), encoding="utf-8") as f:
            data = json.load(f)
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and data.get(KEY) else None


def walks(root: str | None = None) -> list:
    """The library's walks, newest first: [{"path", "date", "site", "duration_s",
    "photos", "steps", "viewpoints", "thumbnail", "log", "sha256", "imported"}]."""
    root = os.path.abspath(root or default_root())
    try:
        names = sorted(os.listdir(root))
    except OSError:
        return []
    out = []
    for n in names:
        if n.startswith("."):
            continue
        folder = os.path.join(root, n)
        m = read_manifest(folder)
        if m is None:
            continue
        thumb = os.path.join(folder, THUMBNAIL)
        out.append({"path": folder, "date": m.get("date"), "site": m.get("site") or "",
                    "duration_s": m.get("duration_s"), "photos": m.get("photos"),
                    "steps": m.get("steps"), "viewpoints": m.get("viewpoints"),
                    "thumbnail": thumb if os.path.isfile(thumb) else None,
                    "log": os.path.join(folder, "walk.dat"),
                    "sha256": (m.get("log") or {}).get("sha256"),
                    "imported": m.get("imported")})
    out.sort(key=lambda w: (w["date"] or "", w["imported"] or ""), reverse=True)
    return out


def walk_folder_of(path: str, root: str | None = None) -> str | None:
    """The library walk folder `path` (its log, or the folder) is in, or None."""
    if not path:
        return None
    p = os.path.abspath(path)
    folder = p if os.path.isdir(p) else os.path.dirname(p)
    return folder if read_manifest(folder) is not None else None


def set_site(folder: str, site: str) -> None:
    """Record a library walk's site in its manifest (the list shows it)."""
    m = read_manifest(folder)
    if m is None or m.get("site", "") == site:
        return
    m["site"] = site
    _atomic_json(os.path.join(folder, MANIFEST), m)


def matches(w: dict, query: str) -> bool:
    """Whether a library walk matches a search: every word in its date, site or folder's
    name (not the library's own path: a library in /tmp/pytest-1121/ matched every walk
    for "11")."""
    hay = " ".join((str(w.get("date") or ""), str(w.get("site") or ""),
                    os.path.basename(str(w.get("path") or "")))).lower()
    return all(word in hay for word in query.lower().split())
