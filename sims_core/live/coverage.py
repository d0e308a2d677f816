"""The live coverage guide (thesis §5.6, Figure 46): what the photographer has covered at the
current viewpoint, and where the camera points now.

While the rig streams, the current viewpoint is everything since the last step: each
snapshot taken there so far is a rectangle in yaw/pitch degrees (centred on its camera yaw
and pitch, its angle of view wide and high, turned by its roll), and the camera's latest
reading is one more, so gaps and overlaps show before the walker moves on. A step starts a
new viewpoint. Yaw is unwrapped about the viewpoint's mean direction, so a set that
straddles north stays together.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

#: the rig's camera (Samsung ES15 at 6.3 mm, thesis §5.2.3): Eq. 5.1 on its 6.13 x 4.60 mm
DEFAULT_FOV = (2 * math.degrees(math.atan(6.13 / (2 * 6.3))),
               2 * math.degrees(math.atan(4.60 / (2 * 6.3))))


@dataclass
class Frame:
    """One rectangle: centre (yaw unwrapped about the centre yaw, pitch), roll, corners."""

    yaw: float
    pitch: float
    roll: float
    corners: np.ndarray           # (4, 2): (yaw, pitch) of each corner, in drawing order
    record: int | None = None     # the snapshot's record (None for the live one)
    category: int | None = None


@dataclass
class Coverage:
    centre_yaw: float                               # compass degrees, [0, 360)
    shots: list = field(default_factory=list)       # Frame per snapshot at this viewpoint
    now: Frame | None = None                        # where the camera points now
    viewpoint_start: int = 0                        # first record of the current viewpoint


def _wrap180(a):
    return (np.asarray(a, float) + 180.0) % 360.0 - 180.0


def frame(yaw, pitch, roll, centre_yaw, hfov, vfov, record=None, category=None) -> Frame:
    """The rectangle a photo covers: its corners turned by the roll about its centre.
    A positive roll (camera turned clockwise as the photographer sees it) turns the
    rectangle clockwise on the yaw (right) / pitch (up) plane."""
    y = float(centre_yaw + _wrap180(yaw - centre_yaw))
    hw, hh = hfov / 2, vfov / 2
    c, s = math.cos(math.radians(roll)), math.sin(math.radians(roll))
    pts = []
    for dx, dy in ((-hw, hh), (hw, hh), (hw, -hh), (-hw, -hh)):
        # clockwise on a plane with x right and y up: (x, y) -> (x c + y s, -x s + y c)
        pts.append((y + dx * c + dy * s, pitch - dx * s + dy * c))
    return Frame(y, float(pitch), float(roll), np.array(pts), record, category)


def coverage(records: np.ndarray, step_idx, hfov: float = DEFAULT_FOV[0],
             vfov: float = DEFAULT_FOV[1]) -> Coverage:
    """The guide for the records so far: `step_idx` are the record indices of the steps."""
    n = len(records)
    if n == 0:
        return Coverage(0.0)
    steps = np.asarray(step_idx, dtype=np.int64)
    start = int(steps[-1]) + 1 if len(steps) else 0
    start = min(start, n - 1)
    snap = np.flatnonzero(records["snapshot"][start:].any(axis=1)) + start
    # only the spot's snapshots and the latest record (the walk so far is 10 times a
    # second on the window's thread: converting whole columns cost 2 ms at 120,000 records)
    used = np.append(snap, n - 1)
    yaw = records["camera_yaw"][used].astype(float)
    pitch = records["camera_pitch"][used].astype(float)
    roll = records["camera_roll"][used].astype(float)
    a = np.radians(yaw[:-1] if len(snap) else yaw[-1:])
    centre = math.degrees(math.atan2(np.sin(a).sum(), np.cos(a).sum())) % 360.0
    shots = [frame(yaw[k], pitch[k], roll[k], centre, hfov, vfov, int(r),
                   int(records["category"][r])) for k, r in enumerate(snap.tolist())]
    now = frame(yaw[-1], pitch[-1], roll[-1], centre, hfov, vfov)
    return Coverage(centre, shots, now, start)
