"""What a USB drive (or any folder) holds: the rig's logs and the camera's photos.

The rig writes `walk.dat` (or several `.dat` logs) to its drive; a walk may also come as a
CSV export or a snapshot CSV. The camera leaves its JPEGs in `DCIM/1xxNAME/`; a walk copied
by hand often has them in `photos/` beside the log. `discover(folder)` finds both, without
reading more than the first bytes of each candidate, so it is quick on a large drive.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field

#: how deep below the chosen folder logs and photo folders are looked for
MAX_DEPTH = 3
JPEG_ENDINGS = (".jpg", ".jpeg")
SESSION_ENDING = ".sims.json"


@dataclass
class Found:
    folder: str
    logs: list = field(default_factory=list)          # paths, the likeliest first
    photo_dirs: list = field(default_factory=list)    # (path, number of JPEGs), most first

    @property
    def photos(self) -> str | None:
        return self.photo_dirs[0][0] if self.photo_dirs else None


def is_session(path: str) -> bool:
    """A saved session: a JSON file that says it is one (the name alone is not trusted)."""
    if not os.path.isfile(path):
        return False
    try:
        with open(path, "rb") as f:
            head = f.read(256)
    except OSError:
        return False
    return head.lstrip().startswith(b"{") and b'"sims_session"' in head


def _is_walk_csv(path: str) -> bool:
    from sims_core.formats import csvexport, snapshot_csv
    if not os.path.isfile(path):        # a pipe named *.csv would hang the look
        return False
    try:
        with open(path, "rb") as f:
            head = f.read(64)
    except OSError:
        return False
    col = csvexport.COLUMNS[0].encode()
    if head.startswith(col) or head.startswith(b"\xef\xbb\xbf" + col):
        return True
    try:
        return bool(snapshot_csv.is_snapshot_csv(path))
    except Exception:   # an unreadable CSV is simply not a walk
        return False


def _walk(folder: str):
    base = folder.rstrip(os.sep).count(os.sep)
    for root, dirs, names in os.walk(folder):
        depth = root.rstrip(os.sep).count(os.sep) - base
        dirs[:] = sorted(d for d in dirs if not d.startswith(".")
                         and d not in ("System Volume Information", "$RECYCLE.BIN"))
        if depth >= MAX_DEPTH:
            dirs[:] = []
        yield root, depth, sorted(n for n in names if not n.startswith("."))


def discover(folder: str, progress=None, check=None) -> Found:
    """The logs and photo folders under `folder` (see the module). `progress(i, 0, text)`
    every so many folders looked at; `check()` may raise to cancel."""
    folder = os.path.abspath(os.fspath(folder))
    found = Found(folder)
    logs = []
    for k, (root, depth, names) in enumerate(_walk(folder)):
        if check is not None:
            check()
        if progress is not None and k % 200 == 0:
            progress(k, 0, f"{k:,} folders looked at")
        jpegs = sum(1 for n in names if n.lower().endswith(JPEG_ENDINGS))
        if jpegs:
            found.photo_dirs.append((root, jpegs))
        for n in names:
            p = os.path.join(root, n)
            low = n.lower()
            if low.endswith(".dat") and os.path.isfile(p):
                logs.append((depth, low != "walk.dat", -os.path.getsize(p), p))
            elif low.endswith(".csv") and _is_walk_csv(p):
                logs.append((depth, True, -os.path.getsize(p), p))
    found.logs = [p for *_, p in sorted(logs)]
    # a folder named photos or under DCIM first, then the one with the most JPEGs
    def rank(item):
        path, n = item
        rel = os.path.relpath(path, folder).lower().split(os.sep)
        return (not ("photos" in rel or "dcim" in rel), -n, path)
    found.photo_dirs.sort(key=rank)
    return found


def photos_beside(log: str) -> str | None:
    """The photo folder that goes with a single log: `photos/` beside it, or the camera's
    `DCIM/<folder>` with the most JPEGs (only those names are looked at)."""
    d = os.path.dirname(os.path.abspath(log))
    best = None
    try:
        entries = sorted(os.listdir(d))
    except OSError:
        return None
    for name in entries:
        full = os.path.join(d, name)
        if not os.path.isdir(full):
            continue
        if name.lower() == "photos":
            cands = [full]
        elif name.lower() == "dcim":
            cands = [os.path.join(full, s) for s in sorted(os.listdir(full))
                     if os.path.isdir(os.path.join(full, s))] + [full]
        else:
            continue
        for c in cands:
            try:
                n = sum(1 for f in os.listdir(c) if f.lower().endswith(JPEG_ENDINGS))
            except OSError:
                continue
            if n and (best is None or n > best[1]):
                best = (c, n)
    return best[0] if best else None


def discover_job(job, folder):
    """`discover` as background work of the window (progress, cancel)."""
    return discover(folder, progress=job.progress, check=job.check)
