"""How well the route correction places viewpoints on simulated walks whose viewpoints'
true places are known (the simulator's stops): as walked after the best rigid fit of all
viewpoints at once, with three pins (the first, a middle and the last viewpoint, at their
true places), and with the walk closed alone (then after the same rigid fit).

    .venv/bin/python scripts/correction_accuracy.py [--seeds 300:306]

Prints a Markdown table, rms viewpoint error in % of the path, mean and worst over seeds.
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from sims_core import sim  # noqa: E402
from sims_core.analysis.placement import rigid_rms, rms, truth_viewpoints  # noqa: E402
from sims_core.processing.correction import Constraints, correct  # noqa: E402
from sims_core.processing.pipeline import process  # noqa: E402
from sims_core.processing.walk import Walk  # noqa: E402
from sims_core.settings import Settings  # noqa: E402

SETS = (("10 laps around the table", {"laps": 10}),
        ("corridor, 12 legs", {"route": "corridor", "legs": 12}))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", default="300:306")
    a = ap.parse_args()
    lo, hi = (int(v) for v in a.seeds.split(":"))
    print("| walks | as walked, best rigid fit | three pins | closed, best rigid fit |")
    print("|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for name, opts in SETS:
            rig, pins, closed = [], [], []
            for seed in range(lo, hi):
                d = os.path.join(tmp, f"{len(rig)}-{seed}-{name[:3]}")
                sim.simulate(d, sim.SimOptions(seed=seed, photos=False, **opts))
                r = process(Walk.load(d), Settings()).route
                true = truth_viewpoints(d, r)
                est = np.array([(vp.x, vp.y) for vp in r.viewpoints])
                n, length = len(true), r.path_length
                c = Constraints()
                for i in sorted({0, n // 2, n - 1}):
                    c = c.pin(i, *true[i])
                got = correct(r, c, "m").viewpoints
                rig.append(100 * rigid_rms(est, true) / length)
                pins.append(100 * rms(got, true) / length)
                if "laps" in opts:
                    cl = correct(r, Constraints(closed=True), "m").viewpoints
                    closed.append(100 * rigid_rms(cl, true) / length)

            def cell(v):
                return f"{np.mean(v):.2f} (worst {np.max(v):.2f})" if v else "—"
            print(f"| {name}, seeds {lo}–{hi - 1} | {cell(rig)} | {cell(pins)} | "
                  f"{cell(closed)} |")


if __name__ == "__main__":
    main()
