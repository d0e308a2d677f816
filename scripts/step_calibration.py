"""The step detector's count error with fixed levels and with `step_calibration=auto`, per
sensor: on walk folders given (each with walk.dat and reference.txt, e.g. the real gait
trials in ../shared/real/) and on simulated walkers with fixed seeds.

    .venv/bin/python scripts/step_calibration.py [--walks 12] [--laps 4] [FOLDER ...]

Prints a Markdown table: per set and sensor, the median and the largest |step error| in %
of the reference's steps, fixed (the settings' levels) against auto.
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
from sims_core.analysis.evaluation import load_reference  # noqa: E402
from sims_core.processing.steps import detect_steps  # noqa: E402
from sims_core.processing.walk import Walk  # noqa: E402
from sims_core.settings import Settings, preset  # noqa: E402

SENSORS = ("legs", "accnorm", "accz")


def errors(folders, sensor, calibration):
    """|step error| % per folder: "fixed", the thesis's levels (its preset); "auto", SIMS's
    defaults, which find the levels from each walk."""
    s = (preset("thesis") if calibration == "fixed" else Settings()).replace(
        step_sensor=sensor)
    out = []
    for d in folders:
        walk = Walk.load(os.path.join(d, "walk.dat"))
        truth = len(load_reference(os.path.join(d, "reference.txt")).tier("Steps"))
        out.append(100.0 * (len(detect_steps(walk, s)) - truth) / truth)
    return np.abs(np.array(out))


def population(tmp, seeds, laps):
    """Walk folders of the simulator's population of walkers (`--population`: swing peaks
    of 90-250 counts, cadences of 1.4-2.2 Hz), one walker a seed."""
    out = []
    for seed in seeds:
        d = os.path.join(tmp, f"population{seed}")
        sim.simulate(d, sim.SimOptions(seed=seed, laps=laps, photos=False, population=True))
        out.append(d)
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("folders", nargs="*", help="walk folders with walk.dat and reference.txt")
    ap.add_argument("--walks", type=int, default=12, help="simulated walkers (seeds 100...)")
    ap.add_argument("--laps", type=int, default=4)
    args = ap.parse_args()
    sets = []
    if args.folders:
        sets.append((f"given ({len(args.folders)} walks)", args.folders))
    with tempfile.TemporaryDirectory() as tmp:
        simulated = []
        for seed in range(100, 100 + args.walks):
            d = os.path.join(tmp, str(seed))
            sim.simulate(d, sim.SimOptions(seed=seed, laps=args.laps, photos=False))
            simulated.append(d)
        sets.append((f"simulated (seeds 100-{99 + args.walks}, {args.laps} laps)", simulated))
        sets.append((f"simulated population (seeds 200-{199 + args.walks}, {args.laps} laps)",
                     population(tmp, range(200, 200 + args.walks), args.laps)))
        print("| walks | sensor | fixed: median, max |error| % | auto: median, max |error| % |")
        print("|---|---|---|---|")
        for name, folders in sets:
            for sensor in SENSORS:
                f, a = errors(folders, sensor, "fixed"), errors(folders, sensor, "auto")
                print(f"| {name} | {sensor} | {np.median(f):.1f}, {f.max():.1f} | "
                      f"{np.median(a):.1f}, {a.max():.1f} |")


if __name__ == "__main__":
    main()
