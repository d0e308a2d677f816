"""Where the walker was at a time: the replay of a processed walk (SPEC §3.1 `replay_to`).

The route only moves at steps (§6.4.1: each step advances the position by one stride), so at
time t the walker stands where the last step at or before t left them, facing the fused
heading of the record at t. Viewpoints appear once their first photo is taken. These are
the numbers the window's replay slider shows; scripts get the same from here.
"""
from __future__ import annotations

import numpy as np


def time_span(processed) -> tuple:
    """(first, last) record time in seconds; (0, 0) for an empty walk."""
    t = processed.walk.t_s
    return (float(t[0]), float(t[-1])) if len(t) else (0.0, 0.0)


def walker_at(processed, t_s: float) -> dict:
    """`{"t_s", "x", "y", "heading", "record", "steps"}` of the walker at `t_s` (clamped to
    the recording): position after the last step at or before it, heading (degrees
    clockwise from north in [0, 360)) of the last record at or before it, and how many steps
    had been taken."""
    walk, route = processed.walk, processed.route
    t = walk.t_s
    if not len(t):
        return {"t_s": float(t_s), "x": 0.0, "y": 0.0, "heading": None, "record": -1,
                "steps": 0}
    lo, hi = float(t[0]), float(t[-1])
    tt = min(max(float(t_s), lo), hi)
    rec = int(np.searchsorted(t, tt, side="right")) - 1
    rec = max(rec, 0)
    step_t = t[route.steps.idx] if len(route.steps) else np.zeros(0)
    k = int(np.searchsorted(step_t, tt, side="right"))     # steps taken by tt
    x, y = (float(route.x[k - 1]), float(route.y[k - 1])) if k > 0 else route.start
    h = processed.heading
    heading = float(np.mod(h[rec], 360.0)) if len(h) > rec and np.isfinite(h[rec]) else None
    return {"t_s": tt, "x": x, "y": y, "heading": heading, "record": rec, "steps": k}


def viewpoints_reached(processed, t_s: float) -> int:
    """How many viewpoints (in route order) have had their first photo by `t_s`."""
    vps = processed.route.viewpoints
    times = np.array([vp.t_s for vp in vps], dtype=np.float64)
    return int(np.searchsorted(times, float(t_s), side="right"))
