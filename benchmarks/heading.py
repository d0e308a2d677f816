"""Heading throughput: the Kalman kernel against filterpy, the adaptive kernel against the
Kalman kernel, and every method, same run.

    .venv/bin/python benchmarks/heading.py [--records 860000] [--filterpy 20000]
                                           [--repeat 5] [--json OUT]

Simulates a 10-lap walk, tiles its records (with fresh sensor noise on every copy and the
clock running on) to `--records` records (860,000 ≈ an 8-hour walk at 30 Hz), then reports:
- Kalman: µs per sample of `kalman_kernel` over the whole walk (median of `--repeat` runs,
  after one warm-up call that compiles it) and of `heading_series(walk, ..., "kalman")`
  (preparation included), against filterpy's `KalmanFilter` predict/update loop on the
  first `--filterpy` records; their ratio, and the largest difference between the two on
  those records (filterpy fed the unwrapped compass, as it cannot wrap its residual);
- adaptive: µs per sample of `adaptive_kernel` over the whole walk and its ratio to the
  Kalman kernel's (goal ≤ 2), and whether the live filter over 1,000-record chunks equals the
  batch series bit for bit;
- every method's `heading_series` time and `all_headings` (all sharing one preparation),
  medians.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from sims_core.processing import heading as H  # noqa: E402
from sims_core._jit import HAVE_JIT  # noqa: E402
from sims_core.formats.walklog import TICKS_PER_SECOND  # noqa: E402
from sims_core.processing.heading import filters as F  # noqa: E402
from sims_core.settings import METHODS, Settings  # noqa: E402
from sims_core.sim import SimOptions, simulate  # noqa: E402
from sims_core.processing.walk import Walk  # noqa: E402


def long_walk(n_records: int, seed: int = 1) -> Walk:
    with tempfile.TemporaryDirectory() as d:
        simulate(d, SimOptions(seed=seed, laps=10, photos=False), progress=lambda m: None)
        base = Walk.load(os.path.join(d, "walk.dat")).records
    rng = np.random.default_rng(seed)
    reps = -(-n_records // len(base))
    out = np.tile(base, reps)[:n_records]
    span = int(base["timestamp"][-1] - base["timestamp"][0]) + TICKS_PER_SECOND // 30
    k = np.repeat(np.arange(reps, dtype=np.int64), len(base))[:n_records]
    out["timestamp"] = base["timestamp"][0] + (out["timestamp"] - base["timestamp"][0]) + k * span
    out["gyro_rate"] += rng.normal(0, 0.3, n_records).astype(np.float32)
    out["compass_heading"] = np.mod(out["compass_heading"]
                                    + rng.normal(0, 0.3, n_records).astype(np.float32), 360)
    for f in ("mag_x", "mag_y", "mag_z", "acc_x", "acc_y", "acc_z"):
        out[f] += rng.normal(0, 0.002, n_records).astype(np.float32)
    return Walk(out, source=f"<{n_records} tiled records>")


def timed(fn, repeat):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), times


def filterpy_kalman(c_unwrapped, rate, dt, s):
    from filterpy.kalman import KalmanFilter
    kf = KalmanFilter(dim_x=2, dim_z=2)
    kf.x = np.array([[c_unwrapped[0]], [rate[0]]])
    kf.P = np.diag([s.kalman_r_compass, s.kalman_r_gyro])
    kf.H = np.eye(2)
    kf.R = np.diag([s.kalman_r_compass, s.kalman_r_gyro])
    kf.Q = np.diag([s.kalman_q_yaw, s.kalman_q_rate])
    out = np.empty(len(c_unwrapped))
    out[0] = c_unwrapped[0]
    z = np.empty(2)
    for k in range(1, len(c_unwrapped)):
        kf.F = np.array([[1.0, dt[k]], [0.0, 1.0]])
        kf.predict()
        z[0], z[1] = c_unwrapped[k], rate[k]
        kf.update(z)
        out[k] = kf.x[0, 0]
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--records", type=int, default=860_000)
    ap.add_argument("--filterpy", type=int, default=20_000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--json", metavar="OUT")
    a = ap.parse_args(argv)
    s = Settings()
    from sims_core import _jit
    _jit.activate()          # 860,000 records is under the automatic switch (1,000,000 items)
    walk = long_walk(a.records)
    n = len(walk)
    p = H.prepare(walk, s)
    c, w, dt = p.compass, p.rate, p.dt

    def kernel_run():
        out = np.empty(n)
        F.kalman_kernel(c, w, dt, s.kalman_q_yaw, s.kalman_q_rate, s.kalman_r_compass,
                        s.kalman_r_gyro, np.zeros(F.STATE_LEN), out)
        return out

    t0 = time.perf_counter()
    ours = kernel_run()                              # compiles (or loads the cache)
    first_call = time.perf_counter() - t0
    k_med, _ = timed(kernel_run, a.repeat)
    s_med, _ = timed(lambda: H.heading_series(walk, s, "kalman"), a.repeat)

    from sims_core.processing.heading.adaptive import adaptive_kernel, adaptive_params
    an, mn, sd, ga, prm = p.anorm, p.mnorm, p.sdip, p.gangle, adaptive_params(s)

    def adaptive_run():
        out = np.empty(n)
        adaptive_kernel(c, w, dt, an, mn, sd, ga, prm, F.new_state("adaptive"), out)
        return out

    adaptive_run()                                   # compiles (or loads the cache)
    a_med, _ = timed(adaptive_run, a.repeat)
    batch = H.heading_series(walk, s, "adaptive")
    live = H.AdaptiveHeading(s)
    chunks = [live.run(walk.records[i:i + 1000], walk.dt_s[i:i + 1000])
              for i in range(0, n, 1000)]
    live_equal = bool(np.array_equal(np.concatenate(chunks), batch))

    m = min(a.filterpy, n)
    cu = np.unwrap(c[:m], period=360)
    t0 = time.perf_counter()
    ref = filterpy_kalman(cu, w[:m], dt[:m], s)
    fp_s = time.perf_counter() - t0
    diff = float(np.max(np.abs(ours[:m] - ref)))

    per_method = {}
    for meth in METHODS:
        per_method[meth], _ = timed(lambda: H.heading_series(walk, s, meth), a.repeat)
    all_med, all_times = timed(lambda: H.all_headings(walk, s), a.repeat)

    res = {
        "records": n, "walk_hours": round(walk.duration_s / 3600, 3),
        "jit": HAVE_JIT, "python": platform.python_version(), "numpy": np.__version__,
        "machine": platform.machine(), "processor": platform.processor() or platform.machine(),
        "cpus": os.cpu_count(), "repeat": a.repeat,
        "kalman": {"kernel_us_per_sample": k_med / n * 1e6,
                   "heading_series_us_per_sample": s_med / n * 1e6,
                   "first_call_s": first_call,
                   "filterpy_samples": m, "filterpy_us_per_sample": fp_s / m * 1e6,
                   "ratio_kernel": (fp_s / m) / (k_med / n),
                   "ratio_heading_series": (fp_s / m) / (s_med / n),
                   "max_abs_diff_deg": diff},
        "adaptive": {"kernel_us_per_sample": a_med / n * 1e6,
                     "ratio_to_kalman_kernel": a_med / k_med,
                     "live_equals_batch": live_equal},
        "heading_series_s": per_method,
        "all_headings_s": all_med, "all_headings_runs_s": all_times,
    }
    try:
        import numba
        res["numba"] = numba.__version__
    except ImportError:
        pass
    kk = res["kalman"]
    print(f"walk: {n} records ({res['walk_hours']} h), jit={HAVE_JIT}, median of {a.repeat}")
    print(f"Kalman kernel           {kk['kernel_us_per_sample']:8.4f} µs/sample "
          f"(first call {first_call:.2f} s)")
    print(f"Kalman heading_series   {kk['heading_series_us_per_sample']:8.4f} µs/sample")
    print(f"filterpy KalmanFilter   {kk['filterpy_us_per_sample']:8.2f} µs/sample "
          f"({m} samples)")
    print(f"ratio filterpy/ours     {kk['ratio_kernel']:8.0f}x kernel, "
          f"{kk['ratio_heading_series']:.0f}x heading_series")
    print(f"max |ours - filterpy|   {diff:.3e} deg over the first {m} records")
    aa = res["adaptive"]
    print(f"adaptive kernel         {aa['kernel_us_per_sample']:8.4f} µs/sample "
          f"= {aa['ratio_to_kalman_kernel']:.2f} x the Kalman kernel (goal <= 2)")
    print(f"adaptive live == batch  {live_equal} (1,000-record chunks)")
    for meth, t in per_method.items():
        print(f"heading_series {meth:14s} {t * 1e3:8.2f} ms")
    print(f"all_headings ({len(METHODS)} methods)      {all_med * 1e3:8.2f} ms")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(res, f, indent=1)
            f.write("\n")
    return res


if __name__ == "__main__":
    main()
