"""Route correction (sims_core/processing/correction.py): re-solving a 1-hour walk (about
3,000 steps, a viewpoint every 20) with three pins, as the window does at each move of a
dragged marker; against, in the same run, one sparse direct solve of a system of the same
size and band (scipy's spsolve of a tridiagonal matrix: the least any re-solve costs).

    .venv/bin/python benchmarks/correction.py [--steps 3000] [--repeat 15]

Prints the median and the ratio to the baseline; the goal is under 100 ms.
"""
import argparse
import os
import platform
import statistics
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from sims_core.processing.correction import Constraints, correct  # noqa: E402
from sims_core.processing.route import Route, Viewpoint, positions  # noqa: E402
from sims_core.processing.steps import Steps  # noqa: E402


def hour_walk(n_steps, seed=1):
    """A wandering walk of n_steps swing-like strides with a slow heading drift."""
    rng = np.random.default_rng(seed)
    heading = np.cumsum(rng.normal(0.0, 8.0, n_steps)) % 360.0
    stride = rng.uniform(0.5, 0.8, n_steps)
    x, y = positions(heading, stride)
    idx = np.arange(n_steps) * 36
    steps = Steps(idx, idx / 30.0, np.arange(n_steps) % 2, stride)
    vps = [Viewpoint(float(x[k]), float(y[k]), float(k * 1.2), np.array([k * 36 + 5]), k)
           for k in range(10, n_steps, 20)]
    return Route(steps, x, y, heading, vps)


def timed(f, repeat):
    out = []
    for _ in range(repeat):
        t = time.perf_counter()
        f()
        out.append(time.perf_counter() - t)
    return statistics.median(out)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--repeat", type=int, default=15)
    a = ap.parse_args()
    from scipy.sparse import diags
    from scipy.sparse.linalg import spsolve

    route = hour_walk(a.steps)
    vps = route.viewpoints
    rng = np.random.default_rng(2)
    pins = Constraints()
    for i in (0, len(vps) // 2, len(vps) - 1):
        pins = pins.pin(i, vps[i].x + rng.normal(0, 1.0), vps[i].y + rng.normal(0, 1.0))
    n_var = 4 * a.steps + 2
    band = diags([np.full(n_var - 1, -1.0), np.full(n_var, 2.5), np.full(n_var - 1, -1.0)],
                 [-1, 0, 1], format="csc")
    b = np.ones(n_var)
    correct(route, pins, "m")                       # imports and first use out of the way
    spsolve(band, b)
    base = timed(lambda: spsolve(band, b), a.repeat)
    moved = [0]

    def drag():                                     # the middle pin moved a little each time
        moved[0] += 1
        i, x, y = pins.pins[1]
        correct(route, pins.pin(i, x + 0.01 * moved[0], y), "m")

    got = timed(drag, a.repeat)
    closed = timed(lambda: correct(route, Constraints(closed=True), "m"), a.repeat)
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python "
          f"{platform.python_version()}")
    print(f"{a.steps} steps, {len(vps)} viewpoints, median of {a.repeat}:")
    print(f"  baseline, one sparse solve of {n_var} unknowns: {base * 1000:.1f} ms")
    print(f"  re-solve with 3 pins (a drag): {got * 1000:.1f} ms ({got / base:.1f}x the "
          f"baseline; goal under 100 ms)")
    print(f"  closed walk alone: {closed * 1000:.1f} ms ({closed / base:.1f}x)")


if __name__ == "__main__":
    main()
