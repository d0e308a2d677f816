"""SIMS's heading methods beside x-io Fusion (`imufusion`) and VQF (`vqf`) on the same
records: the simulator's stress kinds, a few seeds each, and real recordings given.

    .venv/bin/python benchmarks/heading_peers.py [--seeds 3] [--laps 4] [REAL_WALK ...]

(`make bench` installs both peers: the `bench` extra.) For each simulated walk it prints the
heading error at the steps against the simulator's true heading, as the rms about each
method's own mean error (a constant offset only turns the map, and the peers' frames differ
from the compass's by one), in degrees; then the median per kind and method. For a real
walk with a U-turn (`truth.json` `u_turn_s`) it prints how far each method's turn is from
180°.

How the peers are fed: the rig has one torso gyro axis (vertical), so their gyroscope is
(0, 0, −rate) in °/s (x forward, y left, z up; the rig's rate is clockwise), with the
settings' gyro offset applied as SIMS's methods get it; the accelerometer as specific force
(the rig writes gravity: (0, 0, −1) g at rest, so its negation); the magnetometer as
logged (`--peer-mag logged`, the default: the same records), or on simulated walks with the
hard iron taken out that the rig's HMC6343 takes out for its own heading (`--peer-mag chip`:
a calibration the log does not hold, so the peers' best case; its soft iron stays, as in the
compass's). The rig samples at an irregular ~30 Hz: Fusion is given each interval as its sample period; VQF runs at
the mean interval with each gyro sample scaled by its own interval over that mean, so its
integrated angle is the same. Heading: clockwise from north, from each quaternion.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from sims_core import sim  # noqa: E402
from sims_core.processing.heading import heading_series_of, effective_gyro_bias  # noqa: E402
from sims_core.processing.steps import detect_steps  # noqa: E402
from sims_core.processing.walk import Walk  # noqa: E402
from sims_core.settings import Settings  # noqa: E402

#: the stress kinds: SimOptions overrides (the issue's list)
KINDS = {
    "plain laps": {},
    "rest in a steel zone": {"steel_turn": 40.0, "steel_rest": 120.0, "interference": 0.0},
    "steel at a photo spot": {"steel_turn": 40.0, "interference": 0.0},
    "bias off 0.5 °/s": {"gyro_bias": 5.7, "gyro_bias_spread": 0.0},
    "no rests, bias off 0.5 °/s": {"gyro_bias": 5.7, "gyro_bias_spread": 0.0, "fidget": 0.08},
    "no rests, bias off 1 °/s": {"gyro_bias": 6.2, "gyro_bias_spread": 0.0, "fidget": 0.08},
    "bias drifting 2 °/s": {"gyro_bias_drift": 2.0},
    "gyro scale +2 %": {"gyro_scale": 0.02},
    "gyro saturating at 300 °/s": {"gyro_range": 300.0},
}
OURS = ("compass", "gyro", "kalman", "adaptive")


def _yaw_cw(q):
    """Heading clockwise from north of quaternions (w, x, y, z) in a z-up frame."""
    w, x, y, z = q.T
    yaw = np.degrees(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))
    return (-yaw) % 360.0


def _inputs(walk, settings, distortion=None):
    r = walk.records
    bias = effective_gyro_bias(walk, settings).value
    rate = r["gyro_rate"].astype(np.float64) + bias
    gyr = np.zeros((len(r), 3))
    gyr[:, 2] = -rate
    acc = -np.column_stack([r[f].astype(np.float64) for f in ("acc_x", "acc_y", "acc_z")])
    mag = np.column_stack([r[f].astype(np.float64) for f in ("mag_x", "mag_y", "mag_z")])
    if distortion is not None:      # the simulator's own hard and soft iron taken out
        hard, soft = distortion
        mag = (mag - hard[None, :]) @ np.linalg.inv(soft).T
    return gyr, acc, mag, walk.dt_s.astype(np.float64)


def fusion_heading(walk, settings, distortion=None):
    import imufusion
    gyr, acc, mag, dt = _inputs(walk, settings, distortion)
    ahrs = imufusion.Ahrs()
    rate = 1.0 / float(np.median(dt[dt > 0]))
    st = imufusion.AhrsSettings()       # the values of Fusion's own example
    st.convention = imufusion.CONVENTION_NWU
    st.gain = 0.5
    st.gyroscope_range = 2000.0
    st.acceleration_rejection = 10.0
    st.magnetic_rejection = 10.0
    st.rejection_timeout = int(5 * rate)
    st.sample_rate = int(round(rate))
    ahrs.set_settings(st)
    out = np.empty((len(dt), 4))
    for k in range(len(dt)):
        ahrs.set_sample_period(float(dt[k]) if dt[k] > 0 else 1.0 / rate)
        ahrs.update(gyr[k], acc[k], mag[k])
        out[k] = ahrs.get_quaternion()
    return _yaw_cw(out)


def vqf_heading(walk, settings, distortion=None):
    from vqf import VQF
    gyr, acc, mag, dt = _inputs(walk, settings, distortion)
    ts = float(np.mean(dt[dt > 0]))
    scaled = gyr * (np.where(dt > 0, dt, ts) / ts)[:, None]
    f = VQF(ts)
    out = f.updateBatch(np.ascontiguousarray(np.radians(scaled)),
                        np.ascontiguousarray(acc * 9.80665), np.ascontiguousarray(mag))
    return _yaw_cw(out["quat9D"])


def headings(walk, settings, distortion=None):
    got, _ = heading_series_of(walk, settings, OURS)
    got = {m: np.asarray(h) % 360.0 for m, h in got.items()}
    got["Fusion"] = fusion_heading(walk, settings, distortion)
    got["VQF"] = vqf_heading(walk, settings, distortion)
    return got


def rms_about_mean(err):
    e = np.radians(err)
    mean = np.angle(np.mean(np.exp(1j * e)))
    d = np.degrees(np.angle(np.exp(1j * (e - mean))))
    return float(np.sqrt(np.mean(d * d)))


def simulated(seeds, laps, tmp, settings=None, kinds=None, peer_mag="logged"):
    settings = settings or Settings()
    table = {}
    for kind, extra in KINDS.items():
        if kinds and kind not in kinds:
            continue
        for seed in seeds:
            d = os.path.join(tmp, f"{len(table)}-{seed}")
            sim.simulate(d, sim.SimOptions(seed=seed, laps=laps, photos=False, **extra))
            walk = Walk.load(d)
            truth = json.load(open(os.path.join(d, "truth.json")))
            p = truth["path"]
            true_h = np.interp(walk.t_s, p["t_s"], np.unwrap(np.array(p["heading"]),
                                                                period=360))
            at = detect_steps(walk, settings).idx
            mg = truth["magnetic"]
            # peer_mag "chip": the hard iron the HMC6343 removes for its own heading (its
            # soft iron stays); "logged": the magnetometer as the log has it
            ideal = (np.array(mg["hard_iron_g"]), np.eye(3)) if peer_mag == "chip" else None
            for m, h in headings(walk, settings, ideal).items():
                err = (h[at] - true_h[at] + 180.0) % 360.0 - 180.0
                table.setdefault(kind, {}).setdefault(m, []).append(rms_about_mean(err))
            print(f"{kind}, seed {seed}: " + ", ".join(
                f"{m} {v[-1]:.1f}" for m, v in table[kind].items()), file=sys.stderr,
                flush=True)
    return table


def real(folders, settings):
    settings = settings.replace(gyro_bias="auto")
    rows = []
    for d in folders:
        truth = json.load(open(os.path.join(d, "truth.json")))
        if "u_turn_s" not in truth:
            continue
        walk = Walk.load(d)
        t0, t1 = truth["u_turn_s"]
        a, b = np.searchsorted(walk.t_s, [t0 - 1.0, t1 + 1.0])
        turn = {}
        for m, h in headings(walk, settings).items():
            u = np.unwrap(h, period=360.0)
            turn[m] = abs(abs(u[min(b, len(u) - 1)] - u[a]) - 180.0)
        rows.append((os.path.basename(d.rstrip("/")), turn))
    return rows


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("real", nargs="*", help="real walk folders with truth.json u_turn_s")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--laps", type=int, default=4)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a setting of SIMS's methods (repeatable)")
    ap.add_argument("--peer-mag", choices=("logged", "chip"), default="logged",
                    help="the peers' magnetometer: as logged, or with the chip's hard iron "
                         "taken out (simulated walks)")
    ap.add_argument("--kind", action="append", default=[], choices=list(KINDS),
                    help="only these stress kinds (repeatable)")
    args = ap.parse_args()
    settings = Settings().with_assignments(args.set)
    print(f"machine: {platform.machine()}, {os.cpu_count()} CPUs, Python "
          f"{platform.python_version()}")
    with tempfile.TemporaryDirectory() as tmp:
        table = simulated(list(range(200, 200 + args.seeds)), args.laps, tmp, settings,
                          args.kind, args.peer_mag)
    methods = list(next(iter(table.values())))
    print("\nheading error at the steps, rms about its mean, degrees (median of "
          f"{args.seeds} walks of {args.laps} laps; the peers' magnetometer: "
          f"{args.peer_mag})\n")
    print("| kind | " + " | ".join(methods) + " |")
    print("|---|" + "---|" * len(methods))
    for kind, per in table.items():
        print(f"| {kind} | " + " | ".join(f"{np.median(per[m]):.1f}" for m in methods) + " |")
    rows = real(args.real, settings)
    if rows:
        print("\nreal U-turns: |turn − 180°| from 1 s before to 1 s after, degrees "
              "(gyro_bias=auto)\n")
        ms = list(rows[0][1])
        print("| walk | " + " | ".join(ms) + " |")
        print("|---|" + "---|" * len(ms))
        for name, turn in rows:
            print(f"| {name} | " + " | ".join(f"{turn[m]:.1f}" for m in ms) + " |")
        print("| mean | " + " | ".join(f"{np.mean([t[m] for _, t in rows]):.1f}"
                                       for m in ms) + " |")


if __name__ == "__main__":
    main()
