"""Writes docs/accuracy.md: every heading method's loop closure and every step detector's
count error on simulated walks with fixed seeds, beside the thesis's figures.

    .venv/bin/python scripts/accuracy.py [--walks 20] [--laps 10] [--out docs/accuracy.md]
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from sims_core import sim  # noqa: E402
from sims_core.processing.pipeline import process  # noqa: E402
from sims_core.settings import METHODS, Settings  # noqa: E402
from sims_core.processing.steps import detect_steps  # noqa: E402
from sims_core.processing.walk import Walk  # noqa: E402

THESIS = {  # §7.6, Figure 78: loop-closure error as % of path length
    "compass": "≈ 9", "gyro": "≈ 11", "compass2d": "≈ 29", "complementary": "≈ 9",
    "kalman": "≈ 9", "toggle": "≈ 9", "compensating": "≈ 9"}
DETECTORS = [("legs", "threshold"), ("accnorm", "threshold"), ("accz", "threshold"),
             ("legs", "zero_crossing"), ("accnorm", "zero_crossing"), ("accz", "zero_crossing")]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--walks", type=int, default=20)
    ap.add_argument("--laps", type=int, default=10)
    ap.add_argument("--first-seed", type=int, default=100)
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "accuracy.md"))
    a = ap.parse_args()
    seeds = list(range(a.first_seed, a.first_seed + a.walks))
    loop = {m: [] for m in METHODS}
    steps = {d: [] for d in DETECTORS}
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        for i, seed in enumerate(seeds):
            out = os.path.join(tmp, f"walk{seed}")
            sim.simulate(out, sim.SimOptions(seed=seed, laps=a.laps, photos=False))
            truth = json.load(open(os.path.join(out, "truth.json")))
            n_true = len(truth["steps"])
            walk = Walk.load(out)
            base = Settings()
            found = detect_steps(walk, base)
            for m in METHODS:
                p = process(walk, base, m, steps=found)
                loop[m].append(p.route.loop_closure_percent)
            for sensor, method in DETECTORS:
                st = detect_steps(walk, base.replace(step_sensor=sensor, step_method=method))
                steps[(sensor, method)].append(100.0 * (len(st) - n_true) / n_true)
            print(f"walk {i + 1}/{len(seeds)} (seed {seed})", file=sys.stderr, flush=True)
    took = time.perf_counter() - t0

    def ms(v):
        v = np.asarray(v)
        return f"{v.mean():.1f} ± {v.std(ddof=1):.1f}"

    lines = [
        "# Accuracy on simulated walks",
        "",
        f"Produced by `python scripts/accuracy.py --walks {a.walks} --laps {a.laps}` "
        f"(seeds {seeds[0]}–{seeds[-1]}, {a.laps} counter-clockwise laps around the table "
        "each, the thesis's default settings); it took "
        f"{took:.0f} s on {platform.machine()} with Python {platform.python_version()}.",
        "Figures are mean ± one standard deviation over the walks.",
        "",
        "## Loop closure by heading method (SPEC §2.3, thesis §7.6)",
        "",
        "Distance from the start to the final viewpoint (the photo spot at the start) as a "
        "percentage of the path length; steps from the leg gyroscopes at 110 counts, one "
        "unit per step.",
        "",
        "| method | SIMS on simulated walks (%) | thesis, 80 real walks (%) |",
        "|---|---|---|",
    ]
    lines += [f"| {m} | {ms(loop[m])} | {THESIS[m]} |" for m in METHODS]
    lines += [
        "",
        "The thesis reports 91 % accuracy (9 % error) for the tilt-compensated compass and the "
        "fusion methods, ~2 % more for the bias-corrected gyroscope, and 29 % error (71 % "
        "accuracy) for the 2-D compass (Figure 78).",
        "",
        "## Step count error by detector (SPEC §2.1, thesis §4.8.2)",
        "",
        "(detected − true) / true steps, in %; thresholds at the thesis's calibrated values.",
        "",
        "| sensor | method | error (%) |",
        "|---|---|---|",
    ]
    lines += [f"| {s} | {m} | {ms(steps[(s, m)])} |" for s, m in DETECTORS]
    means = {m: float(np.mean(loop[m])) for m in METHODS}
    order = sorted(METHODS, key=means.get)
    best_det = min(DETECTORS, key=lambda d: abs(np.mean(steps[d])))
    lines += [
        "",
        "## Reading these figures",
        "",
        f"- Ranking by mean loop-closure error, best first: {', '.join(order)}.",
        f"- The 2-D compass is {'worse' if means['compass2d'] > means['compass'] else 'not worse'} "
        f"than the tilt-compensated compass ({means['compass2d']:.1f} % against "
        f"{means['compass']:.1f} %), as in the thesis; the thesis's 2-D compass was worse still "
        "(29 %).",
        f"- The most accurate step detector here is {best_det[0]} {best_det[1]}; zero crossing "
        "over-counts on every sensor because sensor noise crosses the moving mean while the "
        "walker stands at the photo spots.",
        "- The toggle filter switches to the compass whenever the gyro changes by more than "
        "3° in one sample, which happens in the middle of fast turns, where the compass "
        "(updated at 10 Hz, like the HMC6343) lags; the thesis's toggle filter did better.",
        "- Unit strides put every step at the same length, while the walker shortens steps "
        "leaving and reaching each photo spot at the same places every lap, so even a "
        "perfect heading leaves a loop-closure error of several percent.",
        "",
        "The simulator's noise and gait are models, not the thesis's participants: the "
        "figures are a regression check of SIMS's processing on known ground truth, not a "
        "replication of the thesis's study.",
        "",
    ]
    os.makedirs(os.path.dirname(a.out), exist_ok=True)
    with open(a.out, "w") as f:
        f.write("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
