"""The rig's sensors and firmware, turning the true motion into log records (SPEC §1.1).

Sampling. The firmware polls about `rate` (30) times a second, each interval ±10 %; a
garbage collection of the .NET Micro Framework (thesis §4.5) about every `gc_interval`
seconds (at least 2 s apart) slows it to ~5 Hz (190 ± 15 ms) for 0.5-1 s.

Torso unit (HMC6343 compass and ADIS16255 gyroscope, at the back of the neck):
- accelerometer, g, body axes x forward, y left, z up: gravity minus linear acceleration,
  (0, 0, -1) level at rest (so the 5° forward lean reads acc_x ≈ +0.09), noise 0.01 g;
- magnetometer, gauss: the Earth's field (0.489 G, dip 66°, pointing magnetic north; level,
  atan2(mag_y, mag_x) is the magnetic heading, SPEC Eq. 4.2 without declination) plus the
  interference zone (a fixed field vector fading as a Gaussian of σ = 0.8 m around a point near
  a corner; 60 % of it along or against the Earth's field, so |m| changes, 80 % across it,
  horizontal, so the heading changes), through the soft-iron matrix, plus the hard-iron
  offset, noise 0.002 G;
- compass_heading: the HMC6343's tilt-compensated heading from its own accelerometer and
  magnetometer, taking the accelerometer for gravity (so walking accelerations tilt its idea of
  "down" and give heading errors) after its hard-iron calibration (soft iron stays; see
  `calibration` for the distortion every walk has), lagging the truth through a first-order
  filter of 0.15-0.3 s per walk (the module's own averaging before each output: a modelling
  choice that makes the compass trail the gyro through the corners, which §6.3.1.3's toggle
  filter was designed around), noise 0.3° on top of what the sensors' noise gives, 0.1°
  steps, [0, 360); with `compass_hz` > 0 these three are updated at that rate and repeated
  in between (Appendix D shows this);
- gyro_rate, °/s, positive clockwise: true yaw rate + bias + noise `gyro_noise`, in steps of
  0.07326 °/s. The bias starts at `gyro_bias` + N(0, `gyro_bias_spread`) (the switch-on bias
  differs from walk to walk: the thesis calibrated one offset, −5.2 °/s, for all its walks
  (§7.4), yet the bias-corrected gyro's error ranged from 4 % to 20 % of the path between
  participants (§7.6, Figure 80); a spread of 0.15 °/s drifts 45° over a 300 s walk) and
  random-walks by `gyro_bias_walk`;
- gyro_angle_raw: the gyro's own integrated angle, counter-clockwise whole degrees, such that
  (-raw) mod 360 = an arbitrary start angle + the true heading change + 0.02-0.05 °/s drift.

Leg gyroscopes (analogue, 10-bit ADC): rest 765 + a per-leg offset of up to 3 counts + noise
1.5 counts + the shank's swing (see `motion`), clipped to 0..1023.

Camera (see `camera`): measured yaw/pitch/roll and sonar at every record. When the shutter
fires the firmware stamps the next polled record with the shutter time and the camera's
readings at the shutter, and sets snapshot byte 0 to 1 (thesis §6.2.2). Category: the last
button pressed (1 at the start: the top button starts the recording).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..formats.records import TICKS_PER_SECOND, empty_records
from .common import GYRO_LSB, body_axes, random_walk, to_body, wrap360

FIELD_G = 0.489
DIP_DEG = 66.0
DECLINATION_DEG = 2.0
ZONE_SIGMA = 0.8
#: time constant of the HMC6343 heading's lag, drawn per walk (s)
COMPASS_LAG_S = (0.15, 0.3)


def sample_times(duration: float, rate: float, gc_interval: float, rng: np.random.Generator):
    """Poll times from 0 past `duration`, and the garbage-collection pauses [(t0, t1)]."""
    pauses = []
    if gc_interval > 0:
        t = rng.uniform(1.0, gc_interval)
        while t < duration:
            d = rng.uniform(0.5, 1.0)
            pauses.append((t, t + d))
            t += d + max(2.0, rng.exponential(gc_interval))
    out, t = [np.zeros(1)], 0.0
    dt0 = 1.0 / rate
    edges = [p for pair in pauses for p in pair] + [duration + 2 * dt0]
    slow = False
    for edge in edges:
        while t < edge:
            if slow:
                n = int((edge - t) / 0.15) + 2
                dts = np.clip(rng.normal(0.19, 0.015, n), 0.15, 0.26)
            else:
                n = int((edge - t) / (0.6 * dt0)) + 2
                dts = np.clip(rng.normal(dt0, 0.1 * dt0, n), 0.6 * dt0, 1.8 * dt0)
            ts = t + np.cumsum(dts)
            k = int(np.searchsorted(ts, edge)) + 1     # the first poll at or past the edge
            out.append(ts[:k])
            t = float(ts[k - 1])
        slow = not slow
    times = np.concatenate(out)
    return times[times <= duration + 3 * dt0], pauses


@dataclass
class MagModel:
    zone_center: np.ndarray        # (x, y) m
    zone_vector: np.ndarray        # (east, north, up) gauss at the centre
    hard_iron: np.ndarray          # body (x, y, z) gauss
    soft_iron: np.ndarray          # 3 × 3, body
    steel_center: np.ndarray = None  # (x, y) m of the steel object (`steel_turn`)
    steel_turn: float = 0.0          # degrees the field turns at its centre

    def earth(self) -> np.ndarray:
        d = np.radians(DIP_DEG)
        return FIELD_G * np.array([0.0, np.cos(d), -np.sin(d)])

    def world_field(self, x, y) -> np.ndarray:
        r2 = (x - self.zone_center[0]) ** 2 + (y - self.zone_center[1]) ** 2
        fall = np.exp(-0.5 * r2 / ZONE_SIGMA ** 2)
        earth = np.repeat(self.earth()[None, :], len(np.atleast_1d(x)), axis=0)
        if self.steel_turn:
            # the horizontal field turned about the vertical: |m| and dip as they were
            s2 = (x - self.steel_center[0]) ** 2 + (y - self.steel_center[1]) ** 2
            a = np.radians(self.steel_turn) * np.exp(-0.5 * s2 / ZONE_SIGMA ** 2)
            h = earth[:, 1].copy()
            earth[:, 0], earth[:, 1] = -h * np.sin(a), h * np.cos(a)
        return earth + fall[:, None] * self.zone_vector[None, :]

    def to_json(self) -> dict:
        return {"field_g": FIELD_G, "dip_deg": DIP_DEG, "declination_deg": DECLINATION_DEG,
                "north": "magnetic",
                "interference": {"center": [float(v) for v in self.zone_center],
                                 "sigma_m": ZONE_SIGMA,
                                 "vector_g": [float(v) for v in self.zone_vector],
                                 "peak_g": float(np.linalg.norm(self.zone_vector))},
                "steel": None if not self.steel_turn else {
                    "center": [float(v) for v in self.steel_center], "sigma_m": ZONE_SIGMA,
                    "turn_deg": float(self.steel_turn)},
                "hard_iron_g": [float(v) for v in self.hard_iron],
                "soft_iron": [[float(v) for v in row] for row in self.soft_iron]}


def make_mag_model(o, route, rng: np.random.Generator, distortion) -> MagModel:
    # 60 % along (or against) the Earth's field, so |m| changes; 80 % across it, horizontal,
    # so the heading changes
    earth = np.array([0.0, np.cos(np.radians(DIP_DEG)), -np.sin(np.radians(DIP_DEG))])
    side = rng.choice([-1.0, 1.0])
    across = np.array([side, 0.0, 0.0])
    along = rng.choice([-1.0, 1.0]) * earth
    vec = o.interference * (0.6 * along + 0.8 * across)
    hard, soft = distortion
    steel = None
    if o.steel_turn:
        stops = route.stops
        stop = stops[min(o.steel_stop, len(stops) - 1)]
        x, y, _, _ = route.path.at(np.array([stop.s]))
        steel = np.array([float(x[0]), float(y[0])])
    return MagModel(np.array(route.interference_center), vec, hard, soft, steel,
                    float(o.steel_turn))


def tilt_compensated_heading(acc, mag):
    """Heading (deg, [0, 360)) of the body's x axis from body-frame accelerometer (taken as
    the direction of gravity: it reads "down") and magnetometer vectors (N, 3)."""
    down = acc / np.linalg.norm(acc, axis=1, keepdims=True)
    east = np.cross(down, mag)
    north = np.cross(-down, east)
    return wrap360(np.degrees(np.arctan2(east[:, 0], north[:, 0])))


def compass_lag(heading, t, tau):
    """The heading (deg) at times t through a first-order lag of time constant tau (s),
    unwrapped so the filter never averages across 0/360; back in [0, 360)."""
    u = np.unwrap(np.asarray(heading, dtype=float), period=360.0)
    out = np.empty_like(u)
    if len(u) == 0:
        return out
    out[0] = u[0]
    a = 1.0 - np.exp(-np.diff(t, prepend=t[0]) / tau)
    from scipy.signal import lfilter
    # y_k = y_{k-1} + a_k (x_k - y_{k-1}); a varies with the interval, so loop in blocks
    # of the common interval (the update clock is regular but for the first)
    if len(u) > 1 and np.allclose(a[1:], a[1]):
        out[1:], _ = lfilter([a[1]], [1.0, -(1.0 - a[1])], u[1:], zi=[(1.0 - a[1]) * u[0]])
    else:
        for k in range(1, len(u)):
            out[k] = out[k - 1] + a[k] * (u[k] - out[k - 1])
    return wrap360(out)


def torso_readings(motion, times, o, mag: MagModel, rng: np.random.Generator):
    """Accelerometer, magnetometer and compass heading at `times`, after the HMC6343's
    sample-and-hold. Returns dict of arrays and the true state at `times`."""
    if o.compass_hz > 0:
        phase = rng.uniform(0, 1.0 / o.compass_hz)
        j = np.maximum(np.floor((times - phase) * o.compass_hz), 0).astype(np.int64)
        upd, inv = np.unique(j, return_inverse=True)
        ut = phase + upd / o.compass_hz
        ut[0] = min(ut[0], times[0])
    else:
        ut, inv = times, np.arange(len(times))
    st = motion.state(ut)
    axes = body_axes(st["yaw"], st["pitch"], st["roll"])
    g_w = np.array([0.0, 0.0, -9.80665])
    acc = to_body((g_w[None, :] - st["acc"]) / 9.80665, axes)
    acc = acc + rng.normal(0, 0.01, acc.shape)
    if o.acc_chatter or o.fidget:   # its own stream: the rest of the walk stays as it was
        chat = np.random.default_rng([int(o.seed) & 0xFFFFFFFF, 0xC4A7])
        sd = np.where(st["walking"] > 0, max(o.acc_chatter, o.fidget), o.fidget)
        acc = acc + chat.normal(0, 1.0, acc.shape) * sd[:, None]
    b_body = to_body(mag.world_field(st["x"], st["y"]), axes)
    b_soft = b_body @ mag.soft_iron.T
    mag_noise = rng.normal(0, 0.002, b_soft.shape)
    m_raw = b_soft + mag.hard_iron[None, :] + mag_noise
    heading = tilt_compensated_heading(acc, b_soft + mag_noise)
    heading = compass_lag(heading, ut, rng.uniform(*COMPASS_LAG_S))
    heading = heading + rng.normal(0, 0.3, len(heading))
    heading = wrap360(np.round(heading * 10) / 10)
    heading = np.where(heading >= 359.95, 0.0, heading)
    return {"acc": acc[inv], "mag": m_raw[inv], "heading": heading[inv]}


def gyro_readings(state, times, o, rng: np.random.Generator):
    """gyro_rate (°/s, quantised) and gyro_angle_raw (int16) at `times`; and the truth."""
    bias0 = o.gyro_bias + (rng.normal(0.0, o.gyro_bias_spread) if o.gyro_bias_spread else 0.0)
    bias = bias0 + random_walk(rng, times, o.gyro_bias_walk)
    if o.gyro_bias_drift and len(times) > 1:
        bias = bias + o.gyro_bias_drift * (times - times[0]) / (times[-1] - times[0])
    rate = state["yaw_rate"] * (1.0 + o.gyro_scale) + bias + rng.normal(0, o.gyro_noise,
                                                                        len(times))
    if o.gyro_range:
        rate = np.clip(rate, -o.gyro_range, o.gyro_range)
    rate = np.round(rate / GYRO_LSB) * GYRO_LSB
    start = float(rng.uniform(0, 360))
    drift = float(rng.choice([-1, 1]) * rng.uniform(0.02, 0.05))
    ang = start + (state["yaw"] - state["yaw"][0]) + drift * times + rng.normal(0, 0.15, len(times))
    heading_int = np.mod(np.rint(ang), 360).astype(np.int64)
    raw = np.mod(-heading_int, 360).astype(np.int16)
    return rate, raw, {"bias_nominal_dps": float(o.gyro_bias), "bias_spread_dps":
                       float(o.gyro_bias_spread), "bias_start_dps": float(bias0),
                       "bias_end_dps": float(bias[-1]),
                       "bias_mean_dps": float(bias.mean()), "bias_walk": float(o.gyro_bias_walk),
                       "noise_dps": float(o.gyro_noise), "lsb_dps": GYRO_LSB,
                       "scale_error": float(o.gyro_scale), "range_dps": float(o.gyro_range),
                       "bias_drift_dps": float(o.gyro_bias_drift),
                       "angle_start_deg": start, "angle_drift_dps": drift}


def leg_readings(motion, times, rng: np.random.Generator):
    rest = 765 + rng.integers(-3, 4, 2)
    out = []
    for leg in (0, 1):
        v = rest[leg] + motion.leg_signal(times, leg) + rng.normal(0, 1.5, len(times))
        out.append(np.clip(np.rint(v), 0, 1023).astype(np.uint16))
    return out[0], out[1], [int(r) for r in rest]


def snapshot_records(times: np.ndarray, shutter: np.ndarray) -> np.ndarray:
    """Index of the record each shutter press is written into: the next poll."""
    idx = np.searchsorted(times, shutter, side="left")
    if len(idx) and (idx[-1] >= len(times) or np.any(np.diff(idx) <= 0)):
        raise ValueError("shutter presses must fall before the last poll and a poll apart")
    return idx


def build_records(motion, camera, o, start_ticks: int, mag: MagModel, rngs: dict):
    """The walk's records and an account of what went into them."""
    times, pauses = sample_times(motion.duration, o.rate, o.gc_interval, rngs["timing"])
    shutter = np.array([s.t for s in motion.shots])
    snap = snapshot_records(times, shutter)
    state = motion.state(times)
    n = len(times)
    rec = empty_records(n)
    ticks = start_ticks + np.rint(times * TICKS_PER_SECOND).astype(np.int64)
    if len(snap):
        ticks[snap] = start_ticks + np.rint(shutter * TICKS_PER_SECOND).astype(np.int64)
    rec["timestamp"] = ticks

    torso = torso_readings(motion, times, o, mag, rngs["compass"])
    rec["acc_x"], rec["acc_y"], rec["acc_z"] = torso["acc"].T
    rec["mag_x"], rec["mag_y"], rec["mag_z"] = torso["mag"].T
    rec["compass_heading"] = torso["heading"]
    rate, raw, gyro = gyro_readings(state, times, o, rngs["gyro"])
    rec["gyro_rate"] = rate
    rec["gyro_angle_raw"] = raw
    left, right, rest = leg_readings(motion, times, rngs["legs"])
    rec["left_leg_gyro"], rec["right_leg_gyro"] = left, right

    # camera: held at the compass rate like the torso's HMC6343, exact at the shutter
    if o.compass_hz > 0:
        phase = rngs["camera_phase"].uniform(0, 1.0 / o.compass_hz)
        cam_t = phase + np.floor(np.maximum(times - phase, 0) * o.compass_hz) / o.compass_hz
        cam_t = np.minimum(cam_t, times)
    else:
        cam_t = times
    cstate = motion.state(cam_t)
    cy, cp, cr, cw, cpos = camera.truth(cam_t, cstate)
    my, mp, mr = camera.measure(cam_t, cy, cp, cr, cstate["walking"])
    ry, rp, _, rw, rpos = camera.truth(times, state)
    rec["camera_yaw"], rec["camera_pitch"], rec["camera_roll"] = my, mp, mr
    rec["sonar_range"], _ = camera.sonar(times, ry, rp, rw, rpos)
    rec["category"] = motion.category_at(times)

    shots = []
    if len(snap):
        sstate = motion.state(shutter)
        ty, tp, tr, tw, tpos = camera.truth(shutter, sstate)
        sy, sp, sr = camera.measure(shutter, ty, tp, tr, sstate["walking"])
        srange, true_m = camera.sonar(shutter, ty, tp, np.ones(len(shutter)), tpos)
        rec["camera_yaw"][snap], rec["camera_pitch"][snap], rec["camera_roll"][snap] = sy, sp, sr
        rec["sonar_range"][snap] = srange
        rec["category"][snap] = motion.category_at(shutter)
        rec["snapshot"][snap, 0] = 1
        for k, s in enumerate(motion.shots):
            shots.append({"record": int(snap[k]), "t_s": float(shutter[k]),
                          "ticks": int(ticks[snap[k]]),
                          "true": (float(wrap360(ty[k])), float(tp[k]), float(tr[k])),
                          "measured": (float(sy[k]), float(sp[k]), float(sr[k])),
                          "range_in": int(srange[k]), "range_m": float(true_m[k]),
                          "position": tpos[k].tolist(), "category": int(rec["category"][snap[k]])})
    info = {"times": times, "pauses": pauses, "state": state, "gyro": gyro, "leg_rest": rest,
            "shots": shots}
    return rec, info
