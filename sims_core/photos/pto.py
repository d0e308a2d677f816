"""Hugin project files (`.pto`): the image model and reading, shared by export and refinement.

`hugin` writes projects and `hugin_refine` runs Hugin's tools on them; both build on this
module, which imports neither. The conventions (signs, the yaw offset comment, file names)
are documented in `hugin`'s docstring.
"""
from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass

from ..errors import SimsError

OFFSET_COMMENT = "# sims yaw_offset="

@dataclass(frozen=True)
class PtoImage:
    """One photo of a Hugin project: pixels, orientation (SIMS convention), angle of view.

    yaw: degrees clockwise from north; pitch: degrees, up positive; roll: degrees, positive =
    camera turned clockwise as the photographer sees it; hfov: horizontal angle of view.
    """

    path: str
    width: int
    height: int
    yaw: float
    pitch: float
    roll: float
    hfov: float

    @property
    def vfov(self) -> float:
        """Vertical angle of view of a rectilinear photo of this size."""
        t = math.tan(math.radians(self.hfov) / 2) * self.height / self.width
        return math.degrees(2 * math.atan(t))


def wrap180(a: float) -> float:
    """An angle in [-180, 180)."""
    return (a + 180.0) % 360.0 - 180.0


def circular_mean(angles) -> float:
    """Mean direction of angles in degrees, in [0, 360) (0 for an empty or balanced set)."""
    a = [math.radians(x) for x in angles]
    s, c = sum(math.sin(x) for x in a), sum(math.cos(x) for x in a)
    if abs(s) < 1e-12 and abs(c) < 1e-12:
        return 0.0
    return math.degrees(math.atan2(s, c)) % 360.0


def _num(x: float) -> str:
    """A number as Hugin writes it: plain decimal, no exponent, no trailing zeros."""
    s = f"{float(x):.6f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


# --- reading ------------------------------------------------------------------------------

_TOKEN = re.compile(r'([A-Za-z]+)(=?)("[^"]*"|\S*)')


def _tokens(line: str) -> dict:
    """Parameters of a `p`/`i`/`c` line: name -> value string (links keep their '=')."""
    out = {}
    for m in _TOKEN.finditer(line[1:]):
        name, link, val = m.groups()
        out[name] = ("=" if link else "") + (val[1:-1] if val.startswith('"') else val)
    return out


def _read_lines(path) -> list:
    path = os.fspath(path)
    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            return f.read().splitlines()
    except OSError as e:
        raise SimsError(f"{path}: cannot read the Hugin project ({e.strerror})") from None


def read_yaw_offset(path) -> float:
    """The yaw offset `write_pto` recorded in a project (0 when it has none)."""
    for line in _read_lines(path):
        if line.startswith(OFFSET_COMMENT):
            try:
                return float(line[len(OFFSET_COMMENT):])
            except ValueError:
                break
    return 0.0


def read_pto(path, yaw_offset: float | None = None) -> list:
    """The images (PtoImage, SIMS convention, yaw in [0, 360)) of a Hugin project.

    yaw_offset: added to each `y` (default: the offset `write_pto` recorded, else 0).
    Linked parameters (`v=0`) take the linked image's value.
    """
    path = os.fspath(path)
    lines = _read_lines(path)
    if yaw_offset is None:
        yaw_offset = read_yaw_offset(path)
    rows = [_tokens(line) for line in lines if line.startswith("i ")]
    if not rows:
        raise SimsError(f"{path}: no image lines: not a Hugin project?")

    def value(k, name, depth=0):
        raw = rows[k].get(name)
        if raw is None:
            raise SimsError(f"{path}: image {k} has no '{name}'")
        if raw.startswith("="):
            j = int(raw[1:]) if raw[1:].isdigit() else -1
            if not 0 <= j < len(rows) or j == k or depth > len(rows):
                raise SimsError(f"{path}: image {k}: bad link {name}{raw}")
            return value(j, name, depth + 1)
        try:
            return float(raw)
        except ValueError:
            raise SimsError(f"{path}: image {k}: '{name}' is {raw!r}, not a number") from None

    base = os.path.dirname(os.path.abspath(path))
    out = []
    for k, row in enumerate(rows):
        name = row.get("n", "")
        if name and not os.path.isabs(name):
            name = os.path.normpath(os.path.join(base, name))
        out.append(PtoImage(name, int(value(k, "w")), int(value(k, "h")),
                            (value(k, "y") + yaw_offset) % 360.0, value(k, "p"), value(k, "r"),
                            value(k, "v")))
    return out


def read_control_points(path) -> list:
    """Control points `(n, N, x, y, X, Y)` of a project (image indices, pixel positions)."""
    out = []
    for line in _read_lines(path):
        if line.startswith("c "):
            t = _tokens(line)
            try:
                out.append((int(t["n"]), int(t["N"]), float(t["x"]), float(t["y"]),
                            float(t["X"]), float(t["Y"])))
            except (KeyError, ValueError):
                raise SimsError(f"{os.fspath(path)}: bad control point line: {line}") from None
    return out


def read_variables(path) -> dict:
    """The variables a project lists to optimise: {image index: set of names}."""
    out = {}
    for line in _read_lines(path):
        m = re.fullmatch(r"v\s+([A-Za-z]+)(\d+)\s*", line)
        if m:
            out.setdefault(int(m.group(2)), set()).add(m.group(1))
    return out
