"""The rig's record layout (SPEC §1.1, thesis Appendix D): one 64-byte little-endian record
and the end-of-record marker AB AB, 66 bytes a block.

Everything that needs the layout without decoding (the simulator, photo matching, the CSV
readers) imports it from here; it needs numpy alone, so importing it costs nothing more.
"""
from __future__ import annotations

import numpy as np

RECORD_SIZE = 66
MARKER = 0xAB
TICKS_PER_SECOND = 10_000_000
#: DateTime.MaxValue.Ticks + 1: timestamps must be in (0, MAX_TICKS)
MAX_TICKS = 3_155_378_976_000_000_000

RECORD_DTYPE = np.dtype([
    ("timestamp", "<i8"),
    ("camera_yaw", "<f4"),
    ("camera_pitch", "<f4"),
    ("camera_roll", "<f4"),
    ("sonar_range", "<i2"),
    ("compass_heading", "<f4"),
    ("gyro_angle_raw", "<i2"),
    ("left_leg_gyro", "<u2"),
    ("right_leg_gyro", "<u2"),
    ("category", "u1"),
    ("snapshot", "u1", (3,)),
    ("gyro_rate", "<f4"),
    ("mag_x", "<f4"), ("mag_y", "<f4"), ("mag_z", "<f4"),
    ("acc_x", "<f4"), ("acc_y", "<f4"), ("acc_z", "<f4"),
    ("marker", "u1", (2,)),
])
assert RECORD_DTYPE.itemsize == RECORD_SIZE


def encode_records(records: np.ndarray) -> bytes:
    """The bytes of a log holding `records` (markers set), as the rig writes them."""
    out = np.ascontiguousarray(records, dtype=RECORD_DTYPE).copy()
    out["marker"] = MARKER
    return out.tobytes()


def empty_records(n: int) -> np.ndarray:
    """n records at rest: leg gyros 765, accelerometer (0, 0, -1) g, marker set."""
    r = np.zeros(n, dtype=RECORD_DTYPE)
    r["left_leg_gyro"] = 765
    r["right_leg_gyro"] = 765
    r["category"] = 1
    r["acc_z"] = -1.0
    r["marker"] = MARKER
    return r


def repeated_mask(records: np.ndarray) -> np.ndarray:
    """True for each record that repeats an earlier one byte for byte while the time does
    not advance (a duplicated block: the rig's clock never runs backwards)."""
    n = len(records)
    out = np.zeros(n, dtype=bool)
    if n < 2:
        return out
    t = np.ascontiguousarray(records["timestamp"])   # one pass over the 66-byte stride
    if (t[1:] > t[:-1]).all():      # time always advances (the common case): no repeats
        return out
    back = np.zeros(n, dtype=bool)
    back[1:] = t[1:] <= np.maximum.accumulate(t)[:-1]
    if not back.any():
        return out
    raw = np.ascontiguousarray(records).view(np.dtype((np.void, records.dtype.itemsize)))
    _, first, inverse = np.unique(t, return_index=True, return_inverse=True)
    f = first[inverse.reshape(-1)]
    out[:] = back & (f < np.arange(n)) & (raw.reshape(-1) == raw.reshape(-1)[f])
    return out
