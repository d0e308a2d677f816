"""Route, viewpoints and loop closure (SPEC §2.3, thesis §6.4.1, §7.6).

Each step advances the position by its stride along the heading at the step's record
(x east, y north, start at the origin). Photos with no step between them form one
composite; its viewpoint is the route position at the last step before them. The loop
closure error is the distance from the start to the final viewpoint (or, with no photos,
the end of the route), also as a percentage of the path length. A route corrected with the
inspector's constraints (`correction`) may start elsewhere: `Route.start`.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .steps import Steps


@dataclass
class Viewpoint:
    x: float
    y: float
    t_s: float                 # time of its first photo
    records: np.ndarray        # record indices of its snapshots
    after_step: int            # index of the last step before it (-1: before any step)


@dataclass
class Route:
    steps: Steps
    x: np.ndarray              # position after each step
    y: np.ndarray
    step_heading: np.ndarray   # heading used for each step, degrees 0..360
    viewpoints: list = field(default_factory=list)
    start: tuple = (0.0, 0.0)  # the position before the first step (moved by a correction)

    @property
    def path_length(self) -> float:
        return float(self.steps.stride.sum())

    @property
    def end(self) -> tuple:
        return (float(self.x[-1]), float(self.y[-1])) if len(self.x) else self.start

    @property
    def loop_closure_error(self) -> float:
        p = (self.viewpoints[-1].x, self.viewpoints[-1].y) if self.viewpoints else self.end
        return float(np.hypot(p[0] - self.start[0], p[1] - self.start[1]))

    @property
    def loop_closure_percent(self) -> float:
        """Error as % of the path length (0 for a walk with no steps: nothing to close)."""
        length = self.path_length
        return 100.0 * self.loop_closure_error / length if length > 0 else 0.0


def positions(step_heading_deg: np.ndarray, stride: np.ndarray):
    """Cumulative positions after each step (x east, y north)."""
    h = np.deg2rad(step_heading_deg)
    return np.cumsum(stride * np.sin(h)), np.cumsum(stride * np.cos(h))


def group_viewpoints(snapshot_idx: np.ndarray, step_idx: np.ndarray, x, y, t_s) -> list:
    """Viewpoints: runs of snapshots with no step between them (§6.4.1)."""
    if len(snapshot_idx) == 0:
        return []
    # steps taken at or before each snapshot's record: a step detected at the snapshot's
    # own record counts as before it (the shutter is pressed standing, after the step)
    before = np.searchsorted(step_idx, snapshot_idx, side="right")
    out = []
    start = 0
    for i in range(1, len(snapshot_idx) + 1):
        if i == len(snapshot_idx) or before[i] != before[start]:
            k = int(before[start]) - 1
            px, py = (float(x[k]), float(y[k])) if k >= 0 else (0.0, 0.0)
            recs = snapshot_idx[start:i]
            out.append(Viewpoint(px, py, float(t_s[recs[0]]), recs, k))
            start = i
    return out


def build_route(walk, steps: Steps, heading_deg: np.ndarray) -> Route:
    """The route of `steps` along `heading_deg` (per record, any unwrapping)."""
    h = np.mod(heading_deg[steps.idx], 360.0) if len(steps) else np.zeros(0)
    x, y = positions(h, steps.stride)
    vps = group_viewpoints(walk.snapshot_idx, steps.idx, x, y, walk.t_s)
    return Route(steps, x, y, h, vps)
