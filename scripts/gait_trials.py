"""The public IPOL gait trials (CyrilVoisard/ipol_dataset_1, the data set five of
../shared/real/ come from) as SIMS walk folders, and SIMS's step counts and U-turns on all
of them: a measurement over some fifty walks instead of five.

    .venv/bin/python scripts/gait_trials.py SOURCE [--out DIR] [--max-lost 0.01]

SOURCE is a checkout of the data set (the folder holding GaitData/) or its git directory;
the data stay there (AGPL-3.0) and are not copied into the project. With --out the walk
folders are kept in DIR (walk.dat and truth.json each, for `sims process` and the window);
otherwise they are written to a temporary folder and removed.

How a trial becomes a walk log, as ../shared/real/ was made (its README):
- "up" is the lower back's mean accelerometer over the still start; the rig's z axis is up,
  x and y any horizontal pair (which only turns the route); the accelerometer is written
  with the rig's sign, (0, 0, -1) g at rest; the magnetometer (Xsens units) times 0.489 in
  gauss, the factor of ../shared/real/'s conversion;
- the torso compass heading is tilt-compensated from those two (the simulator's formula);
  `gyro_rate` the lower back's rate about up, clockwise positive; `gyro_angle_raw` its
  integral, as the rig's counter;
- each leg gyro is its foot's rate about the foot's main axis of rotation while walking,
  signed so that the annotated swing phases read positive, as 765 + rate / 2.4 counts
  clipped to the 10-bit range (the official conversion's axis may differ slightly);
- packets lost on the wireless link are filled by linear interpolation over the packet
  counter; a trial that lost more than --max-lost of any sensor's packets is left out;
- truth: the annotated footsteps (LeftFootEvents + RightFootEvents) and the U-turn's
  boundaries.

Printed: per step sensor, the median and largest |step error| in % of the footsteps and how
many trials counted exactly, with SIMS's defaults; per heading method (SIMS's and the
peers'), the mean |turn - 180 deg| over the U-turn, 1 s either side, with gyro_bias=auto.
"""
from __future__ import annotations

import argparse
import io
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "benchmarks"))

from sims_core.formats.records import empty_records, encode_records  # noqa: E402
from sims_core.sim.sensors import tilt_compensated_heading  # noqa: E402

G = 9.80665
RATE_HZ = 100.0
#: Xsens magnetometer units to gauss (../shared/real/'s conversion: 0.4157 G median)
MAG_GAUSS = 0.489
LEG_REST, LEG_DPS_PER_COUNT = 765, 2.4
#: the rig's clock: 100 ns ticks; the trials start at an arbitrary fixed date
T0_TICKS = 630822816000000000


class Source:
    """The data set's files, from a checkout or a git directory."""

    def __init__(self, path: str):
        self.path = path
        self.checkout = os.path.isdir(os.path.join(path, "GaitData"))
        if not self.checkout and subprocess.run(
                ["git", "--git-dir", path, "rev-parse", "HEAD"], capture_output=True).returncode:
            raise SystemExit(f"{path}: neither a checkout holding GaitData/ nor a git "
                             "directory of the data set")

    def read(self, name: str) -> bytes:
        if self.checkout:
            with open(os.path.join(self.path, "GaitData", name), "rb") as f:
                return f.read()
        return subprocess.run(["git", "--git-dir", self.path, "show", f"HEAD:GaitData/{name}"],
                              capture_output=True, check=True).stdout

    def codes(self) -> list:
        if self.checkout:
            names = os.listdir(os.path.join(self.path, "GaitData"))
        else:
            names = subprocess.run(["git", "--git-dir", self.path, "ls-tree", "--name-only",
                                    "HEAD", "GaitData/"], capture_output=True, text=True,
                                   check=True).stdout.split()
        codes = {os.path.basename(n)[:-5] for n in names if n.endswith(".json")}
        return sorted(codes, key=lambda c: tuple(int(x) for x in c.split("-")))


def _sensor(text: bytes, max_lost: float):
    """(samples on the packet counter's full grid, fraction lost) of one sensor's file:
    columns PacketCounter, Acc_XYZ (m/s²), Gyr_XYZ (rad/s), Mag_XYZ."""
    a = np.loadtxt(io.BytesIO(text), skiprows=2, ndmin=2)
    pc = a[:, 0] - a[0, 0]
    full = np.arange(int(pc[-1]) + 1, dtype=float)
    lost = 1.0 - len(a) / len(full)
    if lost > max_lost:
        return None, lost
    return np.column_stack([np.interp(full, pc, a[:, k]) for k in range(1, a.shape[1])]), lost


def convert(meta: dict, lb: np.ndarray, lf: np.ndarray, rf: np.ndarray) -> np.ndarray:
    """The trial's records (RECORD_DTYPE) from its three sensors' samples (Acc, Gyr, Mag
    columns, on one 100 Hz grid)."""
    n = min(len(lb), len(lf), len(rf))
    lb, feet = lb[:n], {"left": lf[:n], "right": rf[:n]}
    start = int(meta["TrialBoundaries"][0])
    still = lb[: max(50, start - 50), 0:3]
    up = still.mean(axis=0)
    up /= np.linalg.norm(up)
    ref = np.array([1.0, 0.0, 0.0]) if abs(up[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    ex = ref - up * (ref @ up)
    ex /= np.linalg.norm(ex)
    rig = np.vstack([ex, np.cross(up, ex), up])          # rig from sensor, z up
    acc = -(lb[:, 0:3] @ rig.T) / G                      # the rig's sign: -1 g on z at rest
    mag = MAG_GAUSS * (lb[:, 6:9] @ rig.T)
    rec = empty_records(n)
    rec["timestamp"] = T0_TICKS + np.arange(n, dtype=np.int64) * int(1e7 / RATE_HZ)
    rec["acc_x"], rec["acc_y"], rec["acc_z"] = acc.T
    rec["mag_x"], rec["mag_y"], rec["mag_z"] = mag.T
    heading = tilt_compensated_heading(acc, mag)
    rec["compass_heading"] = heading
    rec["camera_yaw"] = heading
    rate = -np.degrees(lb[:, 3:6] @ up)                  # clockwise positive about up
    rec["gyro_rate"] = rate
    angle = np.concatenate(([0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) / RATE_HZ)))
    rec["gyro_angle_raw"] = np.clip(np.round(-angle), -32768, 32767).astype(np.int16)
    w0, w1 = (int(v) for v in meta["TrialBoundaries"])
    for side, field in (("left", "left_leg_gyro"), ("right", "right_leg_gyro")):
        gyr = np.degrees(feet[side][:, 3:6])
        walking = gyr[w0:w1] - gyr[w0:w1].mean(axis=0)
        axis = np.linalg.svd(walking, full_matrices=False)[2][0]
        r = gyr @ axis
        swing = np.zeros(n, dtype=bool)
        for a, b in meta[f"{side.capitalize()}FootEvents"]:
            swing[int(a):int(b)] = True
        if swing.any() and r[swing].mean() < 0:
            r = -r
        rec[field] = np.clip(np.round(LEG_REST + r / LEG_DPS_PER_COUNT), 0, 1023)
    rec["snapshot"][0, 0] = rec["snapshot"][-1, 0] = 1   # loop closure is defined
    return rec


def write_trials(source: Source, out: str, max_lost: float) -> tuple:
    """Writes every usable trial as out/<code>/ (walk.dat, truth.json); (folders, left out)."""
    folders, skipped = [], []
    for code in source.codes():
        meta = json.loads(source.read(f"{code}.json"))
        parts = [_sensor(source.read(f"{code}_{s}.txt"), max_lost) for s in ("lb", "lf", "rf")]
        worst = max(lost for _, lost in parts)
        if any(p is None for p, _ in parts):
            skipped.append((code, worst))
            continue
        rec = convert(meta, *(p for p, _ in parts))
        d = os.path.join(out, code)
        os.makedirs(d, exist_ok=True)
        with open(os.path.join(d, "walk.dat"), "wb") as f:
            f.write(encode_records(rec))
        steps = len(meta["LeftFootEvents"]) + len(meta["RightFootEvents"])
        with open(os.path.join(d, "truth.json"), "w", encoding="utf-8") as f:
            json.dump({"format": "sims-gait-trial", "source": f"ipol_dataset_1 {code}",
                       "step_count": steps,
                       "u_turn_s": [v / RATE_HZ for v in meta["UTurnBoundaries"]],
                       "walking_s": [v / RATE_HZ for v in meta["TrialBoundaries"]],
                       "packets_lost": round(worst, 4)}, f, indent=1)
        folders.append(d)
    return folders, skipped


def step_table(folders) -> list:
    from sims_core.processing.steps import detect_steps
    from sims_core.processing.walk import Walk
    from sims_core.settings import Settings
    lines = ["| sensor | median \\|error\\| (%) | largest (%) | trials counted exactly |",
             "|---|---|---|---|"]
    walks = [(Walk.load(d), json.load(open(os.path.join(d, "truth.json")))["step_count"])
             for d in folders]
    for sensor in ("legs", "accnorm", "accz"):
        s = Settings().replace(step_sensor=sensor)
        err = np.array([len(detect_steps(w, s)) - truth for w, truth in walks])
        truth = np.array([t for _, t in walks])
        pct = 100.0 * np.abs(err) / truth
        lines.append(f"| {sensor} | {np.median(pct):.1f} | {pct.max():.1f} | "
                     f"{int(np.sum(err == 0))}/{len(err)} |")
    return lines


def turn_table(folders) -> list:
    import heading_peers as peers
    from sims_core.settings import Settings
    rows = peers.real(folders, Settings())
    methods = list(rows[0][1])
    return ["| | " + " | ".join(methods) + " |", "|---|" + "---|" * len(methods),
            "| mean \\|turn − 180°\\| | " + " | ".join(
                f"{np.mean([t[m] for _, t in rows]):.1f}" for m in methods) + " |",
            "| trials within 10° | " + " | ".join(
                f"{sum(t[m] <= 10 for _, t in rows)}/{len(rows)}" for m in methods) + " |"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("source", help="a checkout of ipol_dataset_1, or its git directory")
    ap.add_argument("--out", help="keep the walk folders here")
    ap.add_argument("--max-lost", type=float, default=0.01,
                    help="leave out trials that lost more than this fraction of packets")
    ap.add_argument("--no-turns", action="store_true", help="steps only (no peers needed)")
    a = ap.parse_args(argv)
    source = Source(a.source)
    with tempfile.TemporaryDirectory() as tmp:
        folders, skipped = write_trials(source, a.out or tmp, a.max_lost)
        if not folders:
            print(f"no trial lost at most {a.max_lost:.1%} of its packets", file=sys.stderr)
            return 1
        print(f"{len(folders)} trials ({len(skipped)} left out, having lost more than "
              f"{a.max_lost:.1%} of a sensor's packets)\n")
        print("\n".join(step_table(folders)))
        if not a.no_turns:
            print()
            print("\n".join(turn_table(folders)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
