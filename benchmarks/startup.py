"""Start-up of the `sims` command against `python -c "import numpy"`, measured in the same run.

    .venv/bin/python benchmarks/startup.py [--repeat 9]

Each command runs as a fresh process `--repeat` times, interleaved so that load on the
machine falls on all of them alike; the medians and their ratios to the numpy import are
printed, with the goals of issue 7 (help within 2x, decode of the sample within 3x). The
last rows show what the compiled kernels cost to load (`SIMS_JIT_MIN_ITEMS=0`).
"""
from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SIMS = os.path.join(os.path.dirname(sys.executable), "sims")
SAMPLE = os.path.join(ROOT, "resources", "sample_walk")

COMMANDS = {
    "python -c 'import numpy'": ([sys.executable, "-c", "import numpy"], {}),
    "sims --help": ([SIMS, "--help"], {}),
    "sims decode sample": ([SIMS, "decode", os.path.join(SAMPLE, "walk.dat")], {}),
    "sims process sample": ([SIMS, "process", SAMPLE, "--json", os.devnull], {}),
    "sims decode sample, compiled": ([SIMS, "decode", os.path.join(SAMPLE, "walk.dat")],
                                     {"SIMS_JIT_MIN_ITEMS": "0"}),
    "sims process sample, compiled": ([SIMS, "process", SAMPLE, "--json", os.devnull],
                                      {"SIMS_JIT_MIN_ITEMS": "0"}),
}
GOALS = {"sims --help": 2.0, "sims decode sample": 3.0}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=9)
    a = ap.parse_args()
    times = {k: [] for k in COMMANDS}
    for _ in range(a.repeat):
        for name, (cmd, env) in COMMANDS.items():
            t = time.perf_counter()
            subprocess.run(cmd, env=dict(os.environ, **env), stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL, check=True)
            times[name].append(time.perf_counter() - t)
    base = statistics.median(times["python -c 'import numpy'"])
    print(f"{'command':34} {'median s':>9} {'ratio':>6}  goal")
    for name, ts in times.items():
        m = statistics.median(ts)
        goal = GOALS.get(name)
        verdict = "" if goal is None else f"<= {goal:.0f}x {'met' if m / base <= goal else 'MISSED'}"
        print(f"{name:34} {m:9.3f} {m / base:6.2f}  {verdict}")
    print(f"({a.repeat} runs each, {os.cpu_count()} cores, python {sys.version.split()[0]})")


if __name__ == "__main__":
    main()
