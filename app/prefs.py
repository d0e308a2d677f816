"""Preferences remembered across walks (QSettings): category names and colours, recent
files, the window's layout, the palette.

`SIMS_PREFS` (an .ini path) replaces the user's own store; the tests set it so they never
read or write a real user's preferences.
"""
from __future__ import annotations

import os

from PySide6.QtCore import QSettings

MAX_RECENT = 10


def store() -> QSettings:
    path = os.environ.get("SIMS_PREFS")
    if path:
        return QSettings(path, QSettings.Format.IniFormat)
    return QSettings(QSettings.Format.IniFormat, QSettings.Scope.UserScope, "SIMS", "sims")


def get(key: str, default=None):
    v = store().value(key, default)
    return default if v is None else v


def put(key: str, value) -> None:
    s = store()
    s.setValue(key, value)
    s.sync()


def category_name(cat: int) -> str:
    return str(get(f"categories/{cat}/name", f"Category {cat}"))


def category_colour(cat: int, default: str) -> str:
    c = str(get(f"categories/{cat}/colour", default))
    return c.lower() if len(c) == 7 and c.startswith("#") else default.lower()


def set_category_name(cat: int, name: str) -> None:
    put(f"categories/{cat}/name", name)


def set_category_colour(cat: int, colour: str) -> None:
    put(f"categories/{cat}/colour", colour)


def recent() -> list:
    v = get("recent", [])
    if isinstance(v, str):
        v = [v]
    return [p for p in (v or []) if isinstance(p, str)]


def add_recent(path: str) -> list:
    path = os.path.abspath(path)
    items = [path] + [p for p in recent() if p != path]
    put("recent", items[:MAX_RECENT])
    return items[:MAX_RECENT]


def _log_key(log: str) -> str:
    """A log path as a QSettings key (its slashes would nest groups)."""
    import hashlib
    return "photos/" + hashlib.sha1(os.path.abspath(log).encode()).hexdigest()


def photos_for(log: str) -> str | None:
    """The photo folder the user chose for this walk log before (Photos ▸ Open photo
    folder), if it is still there: a capture's photos, or a walk whose photos are not
    beside it, come back with it from Open recent instead of being added again."""
    v = get(_log_key(log))
    return v if isinstance(v, str) and os.path.isdir(v) else None


def set_photos_for(log: str, folder: str) -> None:
    put(_log_key(log), os.path.abspath(folder))


def dark() -> bool:
    return str(get("view/dark", "false")).lower() == "true"


def lab_walks() -> list:
    """The lab's walk folders (sweeps, method comparison) that still exist."""
    v = get("lab/walks", [])
    if isinstance(v, str):
        v = [v]
    return [p for p in (v or []) if isinstance(p, str) and os.path.isdir(p)]


def set_lab_walks(folders: list) -> None:
    put("lab/walks", list(folders))
