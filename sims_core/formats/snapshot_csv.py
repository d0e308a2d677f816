"""The snapshot-only CSV of the first compositing module (SPEC §1.3, thesis §5.2.2, Appendix A).

One row per shutter press, no header:

    timestamp,sonar range in inches,compass heading,pitch,roll,category
    1/1/2008 1:42:05 AM,38,293.5,20.399999618530273,3.5,1

The timestamp is the rig clock's, US order month/day/year, 12-hour clock with AM/PM, whole
seconds (12:xx AM is 00:xx, 12:xx PM is 12:xx). Heading, pitch and roll are the camera's, in
degrees, printed from float32 values; the sonar range is whole inches; the category is the
button chosen on the pad.

Tolerated: runs of spaces (inside the timestamp and around fields), CRLF line ends, a trailing
newline, blank lines, a UTF-8 BOM, and a first line that is clearly a header (it names a time
or date column and holds no number). Anything else that is not a row is an error naming the
file and line. A 24-hour clock or day/month order is not accepted: the rig writes neither.
"""
from __future__ import annotations

import os
import re
from dataclasses import dataclass
from datetime import date

import numpy as np

from ..errors import SimsError, read_bytes
from .records import TICKS_PER_SECOND, empty_records

N_FIELDS = 6
#: how much of a file `is_snapshot_csv` reads
SNIFF_BYTES = 64 * 1024

_RE_TIME = re.compile(
    r"(\d{1,2})\s*/\s*(\d{1,2})\s*/\s*(\d{1,4})\s+(\d{1,2}):(\d{2}):(\d{2})\s*([AaPp][Mm])")
_RE_INT = re.compile(r"[+-]?\d+")
_RE_FLOAT = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_INT16 = (-32768, 32767)


@dataclass
class SnapshotLog:
    """The rows of a snapshot-only CSV as arrays, one entry per shutter press, in file order."""

    ticks: np.ndarray      # int64 .NET ticks (100 ns) since 0001-01-01 00:00, rig clock
    t_s: np.ndarray        # float64 seconds since the first row
    range_in: np.ndarray   # int64 sonar range, inches
    yaw: np.ndarray        # float64 camera compass heading, degrees
    pitch: np.ndarray      # float64 degrees
    roll: np.ndarray       # float64 degrees
    category: np.ndarray   # int64 pad category
    source: str = ""

    def __len__(self) -> int:
        return len(self.ticks)


def read_snapshot_csv(path) -> SnapshotLog:
    """Read a snapshot-only CSV; SimsError names the file and line of anything wrong."""
    name = os.fspath(path)
    data = read_bytes(name)
    if not data.strip():
        raise SimsError(f"{name}: the file is empty")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        at = e.start + len(data) - len(e.object)      # e.object lacks a BOM
        raise SimsError(f"{name}: not a snapshot CSV: not text (byte 0x{data[at]:02X} at "
                        f"offset {at})") from None
    return parse_snapshot_csv(text, name)


def parse_snapshot_csv(text: str, name: str = "<text>") -> SnapshotLog:
    """Parse the text of a snapshot-only CSV; `name` names it in error messages."""
    if text.startswith("\ufeff"):
        text = text[1:]
    if "\x00" in text:
        raise SimsError(f"{name}: holds NUL bytes: a binary file, not a snapshot CSV")
    rows = []
    first = True
    for line_no, line in _lines(text):
        if first:
            first = False
            if _is_header(line):
                continue
        try:
            rows.append(_parse_row(line))
        except ValueError as e:
            raise SimsError(f"{name}: line {line_no}: {e}") from None
    if not rows:
        raise SimsError(f"{name}: no snapshot rows" + ("" if first else " (only a header)"))
    ticks, rng, yaw, pitch, roll, cat = zip(*rows)
    ticks = np.array(ticks, dtype=np.int64)
    return SnapshotLog(
        ticks=ticks,
        t_s=(ticks - ticks[0]) / TICKS_PER_SECOND,
        range_in=np.array(rng, dtype=np.int64),
        yaw=np.array(yaw, dtype=np.float64),
        pitch=np.array(pitch, dtype=np.float64),
        roll=np.array(roll, dtype=np.float64),
        category=np.array(cat, dtype=np.int64),
        source=name,
    )


def is_snapshot_csv(path) -> bool:
    """Whether a file's first non-blank line (after a header, if any) is a snapshot row.

    Used to choose a reader by content: a walk log, a photo or an ELAN export gives False, so
    does a file that cannot be read. A header alone counts, so that reading it reports the
    missing rows rather than "not a walk log".
    """
    try:
        with open(os.fspath(path), "rb") as f:
            data = f.read(SNIFF_BYTES)
            at_end = not f.read(1)
        if not at_end:                   # drop a line cut short by the sniff size
            data = data[: data.rfind(b"\n") + 1]
        text = data.decode("utf-8-sig")
    except (OSError, UnicodeDecodeError, TypeError, ValueError):
        return False
    if "\x00" in text:
        return False
    lines = _lines(text)
    for _, line in lines:
        if _is_header(line):
            nxt = next(lines, None)
            return nxt is None or _is_row(nxt[1])
        return _is_row(line)
    return False


def to_records(log: SnapshotLog) -> np.ndarray:
    """Walk-log records (`RECORD_DTYPE`) holding one snapshot record per row.

    timestamp = the row's ticks, camera yaw/pitch/roll, sonar range and category from the row,
    `snapshot[0]` = 1, and the torso compass heading = the camera heading (the photographer
    faces where the camera points). Everything else is at rest: leg gyros 765, accelerometer
    (0, 0, -1) g, gyro rate and integrated angle 0, magnetometer 0. Such a log has no steps,
    so its snapshots form one viewpoint at the origin.
    """
    n = len(log)
    r = empty_records(n)
    rng = np.asarray(log.range_in)
    cat = np.asarray(log.category)
    if n and (rng.min() < _INT16[0] or rng.max() > _INT16[1]):
        raise SimsError(f"{log.source}: a sonar range does not fit a walk-log record")
    if n and (cat.min() < 0 or cat.max() > 255):
        raise SimsError(f"{log.source}: a category does not fit a walk-log record")
    r["timestamp"] = log.ticks
    r["camera_yaw"] = log.yaw
    r["camera_pitch"] = log.pitch
    r["camera_roll"] = log.roll
    r["sonar_range"] = rng
    r["compass_heading"] = log.yaw
    r["category"] = cat
    r["snapshot"][:, 0] = 1
    return r


def _lines(text: str):
    """(line number, line) of the non-blank lines, line ends of any kind removed."""
    for i, line in enumerate(text.replace("\r\n", "\n").replace("\r", "\n").split("\n")):
        if line.strip():
            yield i + 1, line


def _is_header(line: str) -> bool:
    fields = [f.strip().casefold() for f in line.split(",")]
    return (len(fields) == N_FIELDS and ("time" in fields[0] or "date" in fields[0])
            and not any(_RE_FLOAT.fullmatch(f) for f in fields)
            and not any(ch.isdigit() for ch in line))


def _is_row(line: str) -> bool:
    try:
        _parse_row(line)
    except ValueError:
        return False
    return True


def _parse_row(line: str) -> tuple:
    """(ticks, range, heading, pitch, roll, category) of one row; ValueError saying why not."""
    fields = [f.strip() for f in line.split(",")]
    if len(fields) != N_FIELDS:
        raise ValueError(f"{len(fields)} comma-separated fields, expected {N_FIELDS} "
                         "(timestamp, sonar range, heading, pitch, roll, category)")
    ticks = _parse_ticks(fields[0])
    rng = _int(fields[1], "sonar range", *_INT16)
    heading = _float(fields[2], "compass heading")
    pitch = _float(fields[3], "pitch")
    roll = _float(fields[4], "roll")
    cat = _int(fields[5], "category", 0, 255)
    return ticks, rng, heading, pitch, roll, cat


def _parse_ticks(s: str) -> int:
    m = _RE_TIME.fullmatch(s)
    if not m:
        raise ValueError(f"timestamp {s[:40]!r} is not like '1/1/2008 1:42:05 AM'")
    month, day, year, hour, minute, second = (int(g) for g in m.groups()[:6])
    if not 1 <= hour <= 12 or minute > 59 or second > 59:
        raise ValueError(f"timestamp {s!r}: no such time on a 12-hour clock")
    hour = hour % 12 + (12 if m.group(7).upper() == "PM" else 0)
    try:
        days = date(year, month, day).toordinal() - 1
    except ValueError:
        raise ValueError(f"timestamp {s!r}: no such date (month/day/year)") from None
    return (days * 86400 + hour * 3600 + minute * 60 + second) * TICKS_PER_SECOND


def _int(s: str, what: str, lo: int, hi: int) -> int:
    if not _RE_INT.fullmatch(s):
        raise ValueError(f"{what} {s[:40]!r} is not a whole number")
    v = int(s)
    if not lo <= v <= hi:
        raise ValueError(f"{what} {v} is out of range ({lo} to {hi})")
    return v


def _float(s: str, what: str) -> float:
    if not _RE_FLOAT.fullmatch(s):
        raise ValueError(f"{what} {s[:40]!r} is not a number")
    v = float(s)
    if v != v or v in (float("inf"), float("-inf")):
        raise ValueError(f"{what} {s[:40]!r} is out of range")
    return v
