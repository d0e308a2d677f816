"""The decoded walk log as CSV (SPEC §1.1, thesis Appendix D), written and read back.

Columns and number formats are the thesis's: milliseconds since the first record
(truncated), floats with 7 significant digits as the rig's .NET code printed them, the gyro
heading as `(-raw) mod 360`, and the snapshot flag as 0/1.
"""
from __future__ import annotations

import io
import os

import numpy as np

from ..errors import SimsError
from .records import RECORD_DTYPE, TICKS_PER_SECOND, empty_records, repeated_mask

COLUMNS = [
    "Timestamp (ms)", "Camera Yaw", "Camera Pitch", "Camera Roll", "Sonar Range",
    "Direction Compass Heading", "Direction Gyro Heading", "Left Leg Gyro", "Right Leg Gyro",
    "Category ID", "Camera Snapshot", "Direction Gyro Rate", "Magnetometer X",
    "Magnetometer Y", "Magnetometer Z", "Accelerometer X", "Accelerometer Y",
    "Accelerometer Z",
]
_FLOAT_FIELDS = {1: "camera_yaw", 2: "camera_pitch", 3: "camera_roll",
                 5: "compass_heading", 11: "gyro_rate", 12: "mag_x", 13: "mag_y",
                 14: "mag_z", 15: "acc_x", 16: "acc_y", 17: "acc_z"}
_TICKS_PER_MS = TICKS_PER_SECOND // 1000


def gyro_heading_deg(raw: np.ndarray) -> np.ndarray:
    """Heading from the torso gyro's integrated angle: (-raw) mod 360 (Appendix D)."""
    return np.mod(-raw.astype(np.int64), 360)


def snapshot_flags(records: np.ndarray) -> np.ndarray:
    """True where a photo was taken: any of the three snapshot bytes is non-zero."""
    return records["snapshot"].any(axis=1)


def table(records: np.ndarray) -> np.ndarray:
    """The 18 CSV columns as a float64 matrix (one row a record)."""
    out = np.empty((len(records), len(COLUMNS)), dtype=np.float64)
    t = records["timestamp"]
    out[:, 0] = (t - t[0]) // _TICKS_PER_MS if len(t) else 0
    for col, name in _FLOAT_FIELDS.items():
        out[:, col] = records[name]
    out[:, 4] = records["sonar_range"]
    out[:, 6] = gyro_heading_deg(records["gyro_angle_raw"])
    out[:, 7] = records["left_leg_gyro"]
    out[:, 8] = records["right_leg_gyro"]
    out[:, 9] = records["category"]
    out[:, 10] = snapshot_flags(records)
    return out


def write_csv(records: np.ndarray, path_or_file, outputs=None) -> None:
    """Write the thesis's CSV: header line, then one row per record.

    A path is written through `outputs` (an `output.Outputs` guarding the work's inputs;
    by default one with none): never over an input, never half a file.
    """
    fmt = ["%.7g" if c in _FLOAT_FIELDS else "%d" for c in range(len(COLUMNS))]
    rows = table(records)
    if isinstance(path_or_file, (str, os.PathLike)):
        from ..output import Outputs
        with (outputs or Outputs()).open(path_or_file, "w", newline="") as f:
            _write(f, rows, fmt)
    else:
        _write(path_or_file, rows, fmt)


def _write(f, rows, fmt):
    f.write(",".join(COLUMNS) + "\n")
    np.savetxt(f, rows, fmt=fmt, delimiter=",")


def format_csv(records: np.ndarray) -> str:
    buf = io.StringIO()
    write_csv(records, buf)
    return buf.getvalue()


#: per column, the range the binary decoder's plausibility check accepts (SPEC §1.1);
#: sonar -1 means no echo
_RANGES = {1: (0, 360), 2: (-90, 90), 3: (-180, 180), 4: (-1, 1023), 5: (0, 360),
           6: (0, 360), 7: (0, 1023), 8: (0, 1023), 9: (0, 15), 10: (0, 1),
           11: (-2000, 2000), 12: (-16, 16), 13: (-16, 16), 14: (-16, 16), 15: (-16, 16),
           16: (-16, 16), 17: (-16, 16)}


def plausible_rows(rows: np.ndarray) -> np.ndarray:
    """Rows whose every value lies where the binary decoder would accept it."""
    ok = np.isfinite(rows).all(axis=1) & (rows[:, 0] >= 0)
    for col, (lo, hi) in _RANGES.items():
        ok &= (rows[:, col] >= lo) & (rows[:, col] <= hi)
    return ok


def in_time(t: np.ndarray) -> np.ndarray:
    """Rows in time order: a row earlier than the last kept one is dropped, unless that
    one was a lone stray stamp ahead of both its neighbours (then the stray is dropped)."""
    keep = np.ones(len(t), dtype=bool)
    if len(t) < 2 or (np.diff(t) >= 0).all():
        return keep
    kept = []
    for i, ti in enumerate(t.tolist()):
        if kept and ti < t[kept[-1]]:
            if len(kept) >= 2 and t[kept[-2]] <= ti:
                keep[kept.pop()] = False
                kept.append(i)
            else:
                keep[i] = False
        else:
            kept.append(i)
    return keep


def read_csv(path) -> np.ndarray:
    """Records from a CSV export (see `read_csv_report`)."""
    return read_csv_report(path)[0]


def read_csv_report(path) -> tuple:
    """(records, notes) from a CSV export: the inverse of `write_csv`, to its printed
    precision, with the binary decoder's checks. Rows with a value out of its range, rows
    out of time order and rows that repeat an earlier stretch are dropped, and `notes` says
    how many and where.

    The export keeps only relative time, so timestamps come back as ticks since
    0001-01-01 of a clock that starts at the first record; the gyro's raw angle comes back
    as `(-heading) mod 360`.
    """
    path = os.fspath(path)
    try:
        with open(path, newline="", encoding="utf-8-sig") as f:
            header = f.readline()
            names = [h.strip() for h in header.strip().split(",")]
            if names != COLUMNS:
                raise SimsError(f"{path}: not a SIMS walk CSV: the header is not the "
                                f"{len(COLUMNS)} columns of a decoded walk log")
            try:
                rows = np.loadtxt(f, delimiter=",", ndmin=2, dtype=np.float64)
            except ValueError as e:
                raise SimsError(f"{path}: malformed row: {e}") from None
    except OSError as e:
        raise SimsError(f"{path}: cannot read: {e.strerror}") from None
    except UnicodeDecodeError as e:
        raise SimsError(f"{path}: not a SIMS walk CSV: not UTF-8 text ({e.reason})") from None
    if rows.size == 0:
        raise SimsError(f"{path}: the CSV has a header but no rows")
    if rows.shape[1] != len(COLUMNS):
        raise SimsError(f"{path}: rows have {rows.shape[1]} columns, expected {len(COLUMNS)}")
    notes = []
    ok = plausible_rows(rows)
    if not ok.all():
        bad = np.flatnonzero(~ok)
        notes.append(f"{path}: dropped {len(bad)} row(s) with a value out of range, first at "
                     f"line {int(bad[0]) + 2}")
        rows = rows[ok]
        if not len(rows):
            raise SimsError(f"{path}: no row holds a plausible record")
    order = in_time(rows[:, 0])
    if not order.all():
        bad = np.flatnonzero(~order)
        notes.append(f"{path}: dropped {len(bad)} row(s) out of time order (the rig's clock "
                     f"never runs backwards), the first {int(rows[bad[0], 0])} ms")
        rows = rows[order]
    r = _records_of(rows)
    dup = repeated_mask(r)
    if dup.any():
        notes.append(f"{path}: {int(dup.sum())} row(s) repeat an earlier stretch (a duplicated "
                     f"block): counted once")
        r = r[~dup]
    return r, notes


def _records_of(rows: np.ndarray) -> np.ndarray:
    r = empty_records(len(rows))
    r["timestamp"] = rows[:, 0].astype(np.int64) * _TICKS_PER_MS + _TICKS_PER_MS
    for col, name in _FLOAT_FIELDS.items():
        r[name] = rows[:, col]
    r["sonar_range"] = rows[:, 4]
    r["gyro_angle_raw"] = np.mod(-rows[:, 6].astype(np.int64), 360)
    r["left_leg_gyro"] = rows[:, 7]
    r["right_leg_gyro"] = rows[:, 8]
    r["category"] = rows[:, 9]
    r["snapshot"][:, 0] = rows[:, 10] != 0
    return r.astype(RECORD_DTYPE, copy=False)
