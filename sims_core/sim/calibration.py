"""The magnetometer calibration recording (`mag_calibration.dat`, thesis §6.2.1.3, Figs 51-52).

The rig is held in place, away from the interference zone, and turned slowly through many
orientations for about 60 s: six turns of yaw while pitch sweeps ±70° and roll ±50° at other
rates, so the readings cover the sphere. The torso magnetometer reads
`m = S · b_body + h + noise`, the Earth's field in body axes through the soft-iron matrix S
plus the hard-iron offset h: its points lie on an ellipsoid centred on h (Figure 51's
offset, non-circular ellipses). The same distortion applies to the walk's magnetometer, so a
calibration fitted here corrects the walk. The recording ends 5 minutes before the walk
starts, on the same rig clock; it has no photos, the legs rest.

Distortion by default (no `hard_iron` / `soft_iron` given): every rig carries iron (the
battery pack, the camera's motor and the wiring beside the torso unit), so every walk has
some. Hard iron HARD_IRON_G per axis (random sign), soft iron S = Q·diag(1 + e)·Qᵀ with a
random rotation Q and e uniform in ±SOFT_IRON; with `calibration_spin` the distortion is the
larger one a calibration is made for (hard iron 0.03-0.08 G per axis, e in ±0.15).
`soft_iron` F sets e uniform in ±F. The sizes are modelling choices: Figure 51 shows the
thesis's rig's offset ellipses without figures, and the HMC6343's own calibration removes
only the hard iron from its heading (FIELD-NOTES), so the tilt-compensated compass keeps the
soft iron and the 2-D compass (Eq. 4.2, from the raw readings) keeps both.
"""
from __future__ import annotations

import numpy as np

from ..formats.records import TICKS_PER_SECOND, empty_records
from .common import GYRO_LSB, body_axes, to_body
from .sensors import MagModel, sample_times, tilt_compensated_heading

SPIN_SECONDS = 60.0


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    q, r = np.linalg.qr(rng.standard_normal((3, 3)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return q


#: default distortion of a walk without a calibration spin: hard iron per axis (G), soft iron ±
HARD_IRON_G = (0.06, 0.1)
SOFT_IRON = 0.05


def make_distortion(o, rng: np.random.Generator):
    """(hard_iron (3,), soft_iron (3, 3)) of the torso magnetometer."""
    want = o.calibration_spin
    lo, hi = (0.03, 0.08) if want else HARD_IRON_G
    if o.hard_iron is not None:
        hard = np.array(o.hard_iron, dtype=float)
    else:
        hard = rng.uniform(lo, hi, 3) * rng.choice([-1.0, 1.0], 3)
    f = o.soft_iron if o.soft_iron is not None else (0.15 if want else SOFT_IRON)
    if f > 0:
        q = random_rotation(rng)
        soft = q @ np.diag(1.0 + rng.uniform(-f, f, 3)) @ q.T
    else:
        soft = np.eye(3)
    return hard, soft


def spin_orientation(t):
    u = t / SPIN_SECONDS
    yaw = 360.0 * 6 * u
    pitch = 70.0 * np.sin(2 * np.pi * 3.3 * u)
    roll = 50.0 * np.sin(2 * np.pi * 2.1 * u + 1.0)
    rate = np.full(len(t), 360.0 * 6 / SPIN_SECONDS)
    return yaw, pitch, roll, rate


def calibration_records(o, mag: MagModel, walk_start_ticks: int, rng: np.random.Generator):
    """Records of the spin and a summary for truth.json."""
    times, _ = sample_times(SPIN_SECONDS, o.rate, o.gc_interval, rng)
    times = times[times <= SPIN_SECONDS]
    n = len(times)
    yaw, pitch, roll, rate = spin_orientation(times)
    axes = body_axes(yaw, pitch, roll)
    acc = to_body(np.array([0.0, 0.0, -1.0]), axes) + rng.normal(0, 0.01, (n, 3))
    b = to_body(mag.earth(), axes) @ mag.soft_iron.T
    noise = rng.normal(0, 0.002, (n, 3))
    m = b + mag.hard_iron[None, :] + noise
    rec = empty_records(n)
    start = walk_start_ticks - int((SPIN_SECONDS + 300) * TICKS_PER_SECOND)
    rec["timestamp"] = start + np.rint(times * TICKS_PER_SECOND).astype(np.int64)
    rec["acc_x"], rec["acc_y"], rec["acc_z"] = acc.T
    rec["mag_x"], rec["mag_y"], rec["mag_z"] = m.T
    head = tilt_compensated_heading(acc, b + noise)
    rec["compass_heading"] = np.mod(np.round(head * 10) / 10, 360)
    gr = rate + o.gyro_bias + rng.normal(0, o.gyro_noise, n)
    rec["gyro_rate"] = np.round(gr / GYRO_LSB) * GYRO_LSB
    rec["gyro_angle_raw"] = np.mod(-np.rint(yaw), 360).astype(np.int16)
    rec["camera_yaw"] = np.mod(np.round(yaw * 10) / 10, 360)
    rec["camera_pitch"] = np.round(pitch * 10) / 10
    rec["camera_roll"] = np.round(roll * 10) / 10
    rec["sonar_range"] = 40
    legs = 765 + np.rint(rng.normal(0, 1.5, (2, n)))
    rec["left_leg_gyro"], rec["right_leg_gyro"] = legs.astype(np.uint16)
    rec["compass_heading"] = np.where(rec["compass_heading"] >= 359.95, 0.0, rec["compass_heading"])
    info = {"file": "mag_calibration.dat", "records": n, "duration_s": float(times[-1]),
            "first_ticks": int(rec["timestamp"][0]), "model": "m = S @ b + h + noise",
            "hard_iron_g": [float(v) for v in mag.hard_iron],
            "soft_iron": [[float(v) for v in row] for row in mag.soft_iron],
            "noise_g": 0.002}
    return rec, info
