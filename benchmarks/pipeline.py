"""The processing budget: the full pipeline on an 8-hour walk, and re-running one method
after one setting change on a 1-hour walk (the interactive-tuning budget).

    .venv/bin/python benchmarks/pipeline.py [--records 860000] [--repeat 5] [--json OUT]

The long walks are simulated once (one hour of table laps, tiled with continuing
timestamps) and kept under bench-data/. Baseline in the same run: np.fromfile reading the
same log, so the figures travel between machines as ratios.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from sims_core import sim  # noqa: E402
from sims_core.formats.walklog import decode_file, encode_records  # noqa: E402
from sims_core.processing.pipeline import process  # noqa: E402
from sims_core.settings import Settings  # noqa: E402
from sims_core.processing.steps import detect_steps  # noqa: E402
from sims_core.processing.walk import Walk  # noqa: E402

DATA = os.path.join(ROOT, "bench-data")


def long_walk(records: int) -> str:
    """A log of `records` records: a simulated hour of table laps, repeated with continuing
    time (8 hours at the rig's ~30 Hz are about 860,000 records)."""
    path = os.path.join(DATA, f"walk-{records}.dat")
    if os.path.exists(path):
        return path
    hour = os.path.join(DATA, "hour")
    if not os.path.exists(os.path.join(hour, "walk.dat")):
        sim.simulate(hour, sim.SimOptions(seed=5, laps=180, photos=False))
    recs = decode_file(os.path.join(hour, "walk.dat")).records.copy()
    span = int(recs["timestamp"][-1] - recs["timestamp"][0]) + 333_333
    with open(path, "wb") as f:
        done, h = 0, 0
        while done < records:
            r = recs[: records - done].copy()
            r["timestamp"] += h * span
            f.write(encode_records(r))
            done += len(r)
            h += 1
    return path


CHILD = """
import sys, time
sys.path.insert(0, %r)
from sims_core.formats.walklog import decode_bytes
from sims_core.processing.pipeline import process
from sims_core.settings import METHODS, Settings
from sims_core.processing.steps import detect_steps
from sims_core.processing.walk import Walk

def hwm():
    for line in open("/proc/self/status"):
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) * 1024

w = Walk.load(sys.argv[2]); s = Settings(); st = detect_steps(w, s)   # load the kernels
for m in METHODS:
    process(w, s, m, steps=st)
base = hwm()
t0 = time.perf_counter()
walk = Walk.load(sys.argv[1])
steps = detect_steps(walk, s)
routes = [process(walk, s, m, steps=steps).route for m in METHODS]
took = time.perf_counter() - t0
print(took, hwm() - base, len(walk), len(steps), walk.duration_s)
"""


def full_pipeline(path: str, small: str, repeat: int):
    """Decode, steps, all seven methods and their routes, each run in a fresh process."""
    runs = []
    for _ in range(repeat):
        out = subprocess.run([sys.executable, "-c", CHILD % ROOT, path, small],
                             capture_output=True, text=True, check=True).stdout.split()
        runs.append((float(out[0]), int(out[1]), int(out[2]), int(out[3]), float(out[4])))
    return runs


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--records", type=int, default=860_000, help="the long walk (8 h ≈ 860,000)")
    ap.add_argument("--retune-records", type=int, default=108_000, help="the 1-hour walk")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--json")
    a = ap.parse_args()
    os.makedirs(DATA, exist_ok=True)
    big = long_walk(a.records)
    one = long_walk(a.retune_records)
    small = os.path.join(ROOT, "resources", "sample_walk", "walk.dat")
    fig = {"machine": f"{platform.machine()}, {os.cpu_count()} cores, Python "
                      f"{platform.python_version()}, numpy {np.__version__}"}

    ff = min(_timed(lambda: np.fromfile(big, dtype=np.uint8)) for _ in range(a.repeat))
    runs = full_pipeline(big, small, a.repeat)
    times = [r[0] for r in runs]
    mb = os.path.getsize(big) / 1e6
    fig["full_pipeline"] = {
        "hours": round(runs[0][4] / 3600, 2), "records": runs[0][2], "steps": runs[0][3], "file_mb": round(mb, 1),
        "median_s": round(statistics.median(times), 3), "best_s": round(min(times), 3),
        "peak_mb": round(max(r[1] for r in runs) / 1e6, 1),
        "fromfile_s": round(ff, 4), "ratio_to_fromfile": round(statistics.median(times) / ff, 1)}
    print(f"full pipeline, {runs[0][4] / 3600:.1f} h walk ({runs[0][2]} records, {runs[0][3]} steps, "
          f"{mb:.0f} MB): median {statistics.median(times):.2f} s (best {min(times):.2f}), "
          f"peak +{max(r[1] for r in runs) / 1e6:.0f} MB; np.fromfile of the log {ff * 1e3:.0f} ms",
          flush=True)

    walk = Walk.load(one)
    s = Settings()
    steps = detect_steps(walk, s)
    process(walk, s, "kalman", steps=steps)
    per = {}
    for m, name, values in (("kalman", "kalman_q_yaw", (100.0, 140.0)),
                            ("complementary", "comp_z", (0.2, 0.05)),
                            ("toggle", "toggle_t", (2.0, 4.0)),
                            ("compensating", "comp_c", (0.8, 0.9))):
        ts = []
        for i in range(max(20, a.repeat)):
            changed = s.replace(**{name: values[i % 2]})
            ts.append(_timed(lambda: process(walk, changed, m, steps=steps)))
        per[m] = round(statistics.median(ts) * 1e3, 2)
    ts = []
    for i in range(max(20, a.repeat)):
        changed = s.replace(leg_threshold=100.0 + (i % 2) * 20, leg_rearm=100.0)
        ts.append(_timed(lambda: process(walk, changed, "kalman")))
    per["kalman, after a step threshold change (steps again)"] = round(statistics.median(ts) * 1e3, 2)
    fig["retune_1h_ms_median"] = per
    fig["retune_records"] = len(walk)
    print(f"re-run one method after one setting change, 1 h walk ({len(walk)} records), "
          f"median ms: " + ", ".join(f"{k} {v}" for k, v in per.items()))
    print(fig["machine"])
    if a.json:
        with open(a.json, "w") as f:
            json.dump(fig, f, indent=1)


def _timed(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


if __name__ == "__main__":
    main()
