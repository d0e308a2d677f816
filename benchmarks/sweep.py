"""Sweeps: 50 values of a setting across 20 ten-lap simulated walks, against the same
sweep done as a loop of process() per value in the same run (the baseline).

    .venv/bin/python benchmarks/sweep.py [--walks 20] [--values 50] [--json OUT]
"""
import argparse
import json
import os
import platform
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from sims_core.analysis import evaluation as ev  # noqa: E402
from sims_core import sim  # noqa: E402
from sims_core.analysis import sweep as sw  # noqa: E402
from sims_core.processing.pipeline import process  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--walks", type=int, default=20)
    ap.add_argument("--values", type=int, default=50)
    ap.add_argument("--json")
    a = ap.parse_args()
    root = os.path.join(ROOT, "bench-data", "sweep-walks")
    dirs = []
    for s in range(700, 700 + a.walks):
        d = os.path.join(root, f"w{s}")
        if not os.path.exists(os.path.join(d, "walk.dat")):
            sim.simulate(d, sim.SimOptions(seed=s, laps=10, photos=False))
        dirs.append(d)
    cases = [sw.load_case(d, need_reference=True) for d in dirs]
    n = a.values
    jobs = [("leg_threshold", np.linspace(20, 265, n), "step_error"),
            ("accnorm_threshold", np.linspace(1.0, 1.245, n), "step_error"),
            ("leg_threshold", np.linspace(20, 265, n), "loop_closure_percent"),
            ("gyro_bias", np.linspace(-10, 0, n), "loop_closure_percent"),
            ("kalman_q_yaw", np.linspace(0, 960, n), "loop_closure_percent"),
            ("comp_z", np.linspace(0, 0.98, n), "turn_error_deg"),
            ("toggle_t", np.linspace(0, 30, n), "stability_deg"),
            ("comp_c", np.linspace(0, 1, n), "loop_closure_percent")]
    sw.sweep(cases[:1], "leg_threshold", [100.0], "step_error")      # load the kernels
    sw.sweep(cases[:1], "kalman_q_yaw", [100.0], "loop_closure_percent")
    rows = []
    print(f"{a.walks} walks of ~{len(cases[0].walk)} records, {n} values")
    for setting, values, metric in jobs:
        t = time.perf_counter()
        r = sw.sweep(cases, setting, values, metric)
        fast = time.perf_counter() - t
        plan = sw.plan_sweep(setting, values, metric)
        t = time.perf_counter()
        ref = np.empty((len(cases), len(values)))
        for i, c in enumerate(cases):
            for j, s in enumerate(plan.per_value):
                v = ev.evaluate(process(c.walk, s, plan.method), c.annotations)[metric]
                ref[i, j] = abs(v) if metric in ev.STEP_METRICS else v
        naive = time.perf_counter() - t
        same = bool(np.allclose(ref, r.per_walk, atol=1e-9, rtol=0, equal_nan=True))
        rows.append(dict(setting=setting, metric=metric, path=r.path, sweep_s=round(fast, 3),
                         loop_s=round(naive, 2), speedup=round(naive / fast, 1),
                         equal=same, best=float(r.best_value)))
        print(f"{setting:18s} {metric:22s} {r.path:15s} sweep {fast:7.3f} s   loop of "
              f"process() {naive:6.2f} s (x{naive / fast:.0f})  equal={same}  best {r.best_value:g}",
              flush=True)
    print(f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"walks": a.walks, "values": n, "rows": rows}, f, indent=1)


if __name__ == "__main__":
    main()
