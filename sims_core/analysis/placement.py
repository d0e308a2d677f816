"""Where a simulated walk's viewpoints really were, and how far a route puts them: the
measures of route correction (scripts/correction_accuracy.py, tests/core/test_correction.py).
"""
from __future__ import annotations

import json
import os

import numpy as np


def truth_viewpoints(folder, route) -> np.ndarray:
    """(n, 2) the true place of each of `route`'s viewpoints: the simulator's stop
    (`truth.json` of the walk folder) during which its first photo was taken."""
    with open(os.path.join(os.fspath(folder), "truth.json")) as f:
        stops = json.load(f)["stops"]
    out = []
    for vp in route.viewpoints:
        near = [s for s in stops if s["begin_s"] - 1 <= vp.t_s <= s["end_s"] + 1]
        s = min(near, key=lambda s: abs((s["begin_s"] + s["end_s"]) / 2 - vp.t_s))
        out.append((s["x"], s["y"]))
    return np.array(out, dtype=float).reshape(-1, 2)


def rms(est, true) -> float:
    """rms distance between corresponding points."""
    est, true = np.asarray(est, float), np.asarray(true, float)
    return float(np.sqrt(np.mean(np.sum((est - true) ** 2, axis=1))))


def rigid_rms(est, true) -> float:
    """rms distance after the best rotation and translation of `est` onto `true`."""
    a = np.asarray(est, float) - np.mean(est, axis=0)
    b = np.asarray(true, float) - np.mean(true, axis=0)
    u, _s, vt = np.linalg.svd(a.T @ b)
    r = u @ vt
    if np.linalg.det(r) < 0:
        u[:, -1] *= -1
        r = u @ vt
    return float(np.sqrt(np.mean(np.sum((a @ r - b) ** 2, axis=1))))
