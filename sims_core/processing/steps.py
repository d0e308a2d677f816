"""Step detection and stride (SPEC §2.1, thesis §4.6.1, §4.8.1, §6.4.1 Eq. 6.38).

Signals: both leg gyroscopes (counts above `leg_rest`, each leg detected on its own and the
events merged), the normalised torso accelerometer |a| (Eq. 4.1), or its Z axis (its fall
at the heel strike by default, or its rise as the thesis's: `accz_edge`; a fall is read as a
rise of -acc_z, so every detector below looks for rises).

- Threshold peak detection: a step where the signal rises above the threshold while the
  detector is armed; it disarms, and re-arms once the signal falls below the re-arm level.
- Zero crossing: the signal minus its trailing moving mean (`zc_window_s`), a step at every
  rising crossing of zero. The mean trails so live and batch detection agree.
- `min_step_interval_s` drops a step that follows the previous one (same leg) too soon.
- `step_calibration=auto` (threshold detection): the threshold, re-arm level and hold-off
  of each signal come from the walk itself (`calibrate_steps`): the signal's positive lobes
  above its resting level, their typical peak P (the median of the lobes within reach of
  the largest), the threshold a fraction of P, the re-arm level just above rest (a step's
  lobe wiggles; the thesis's re-arm at the threshold counted its wiggles as steps), and a
  hold-off of a fraction of the walk's own period between those lobes. The values found are
  the detector's `calibration` and reach the user as a note.
- A small lobe (the first and last steps of a bout, steps in a turn on the spot: down to a
  fifth of P on real gait trials) is told from a foot shuffled while standing by the trunk:
  with the leg gyroscopes calibrated, a lobe that rises above the `weak` level but not the
  threshold is a step only if the trunk accelerometer's |a| leaves its resting level by
  `moving_g` or more between the crossing and `CONFIRM_S` after the lobe ends (the body
  moves with a step and lands at heel strike; it stays put while a foot turns under it).

Stride: one unit per step, `stride_m` metres per step, or, for the leg gyroscopes, Eq. 6.38:
the shank's inclination range over the step's swing (the gyro's rate above rest, at
LEG_DPS_PER_COUNT, integrated over the lobe around the detection) times `leg_length_m`.

Every detector is a compiled kernel with its state carried in and out, so `StepDetector`
(records in chunks, as they arrive live) finds exactly the steps of `detect_steps`.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._jit import kernel
from ..settings import Settings

LEG_DPS_PER_COUNT = 2.4  # ADIS16255 analogue output through the 10-bit ADC (§4.8.1.1)


@dataclass
class Steps:
    """Detected steps, in time order."""

    idx: np.ndarray       # record index of each step's detection
    t_s: np.ndarray       # its time
    leg: np.ndarray       # 0 left, 1 right, -1 torso sensor
    stride: np.ndarray    # step length in the route's unit
    calibration: "StepCalibration | None" = None   # what step_calibration=auto found

    def __len__(self):
        return len(self.idx)


#: step_calibration=auto, per sensor: the threshold and the re-arm level as fractions of the
#: typical step peak above rest, the hold-off as a fraction of the period between steps
#: (measured on real gait trials and simulated walkers: docs/accuracy.md)
AUTO = {"legs": (0.45, 0.05, 0.50), "accnorm": (0.30, 0.0, 0.60), "accz": (0.30, 0.0, 0.60)}
#: the leg gyroscopes: a lobe from this fraction of P up to the threshold is a step when the
#: trunk moves (module docstring)
AUTO_WEAK = 0.22
#: ... by this much in |a| (g), or `AUTO_MOVING_NOISE` times the accelerometer's noise at rest
AUTO_MOVING_G = 0.06
AUTO_MOVING_NOISE = 8.0
#: the trunk is watched up to this long after the small lobe ends (s): its heel strike
CONFIRM_S = 0.15
#: a lobe within this fraction of the largest (98th percentile) counts as a step's
AUTO_BIG = 0.4
#: lobes shorter than this (s) are spikes, not steps (the leg gyroscopes)
AUTO_MIN_LOBE_S = 0.05
#: the trunk's period between steps is looked for between these lags (s): cadences of
#: 0.67-3.3 steps a second
AUTO_PERIOD_S = (0.3, 1.5)
#: the hold-off stays within these bounds (s) whatever the period found
AUTO_HOLD_S = (0.15, 1.5)


@dataclass
class SignalCalibration:
    """What `calibrate_steps` found for one signal, in the signal's own unit and level
    (`rest`: the level the threshold and re-arm are above)."""

    leg: int
    rest: float
    threshold: float        # above rest
    rearm: float            # above rest
    hold_off_s: float
    peak: float             # the typical step peak, above rest
    period_s: float         # between its step lobes
    lobes: int              # lobes taken as steps' in finding them
    weak: float = float("nan")   # above rest: smaller lobes from here need the trunk to move
    sign: float = 1.0       # `edge_sign`: the levels as logged are sign × (rest + level)

    def to_json(self) -> dict:
        return {k: (round(v, 4) if isinstance(v, float) else v)
                for k, v in self.__dict__.items()}


@dataclass
class StepCalibration:
    sensor: str
    signals: list           # SignalCalibration per signal, in `_signals` order
    notes: list
    moving_g: float = float("nan")   # |a| off its rest by this much: the trunk moves (legs)
    acc_rest: float = float("nan")   # |a| at rest, g

    @property
    def confirms(self) -> bool:
        """Whether small lobes are confirmed by the trunk (module docstring)."""
        return bool(np.isfinite(self.moving_g)) and any(
            np.isfinite(c.weak) for c in self.signals)

    def describe(self) -> str:
        """One line for the user: what the detector uses, per signal."""
        unit = "counts" if self.sensor == "legs" else "g"
        names = {0: "left leg", 1: "right leg", -1: self.sensor}
        parts = []
        for c in self.signals:
            way = "below" if c.sign < 0 else "above"
            level = (f"{c.threshold:.0f} {unit} above rest (re-arm {c.rearm:.0f})"
                     if self.sensor == "legs" else
                     f"{way} {c.sign * (c.rest + c.threshold):.3f} {unit} "
                     f"(re-arm {c.sign * (c.rest + c.rearm):.3f})")
            parts.append(f"{names[c.leg]} {level}, hold-off {c.hold_off_s:.2f} s")
        line = "steps calibrated from the walk (step_calibration=auto): " + "; ".join(parts)
        if self.confirms:
            weak = min(c.weak for c in self.signals if np.isfinite(c.weak))
            line += (f"; smaller swings from {weak:.0f} counts count where the trunk moves "
                     f"(|a| off rest by {self.moving_g:.2f} g)")
        return line

    def to_json(self) -> dict:
        out = {"sensor": self.sensor, "signals": [c.to_json() for c in self.signals],
               "notes": list(self.notes)}
        if self.confirms:
            out["moving_g"] = round(float(self.moving_g), 4)
        return out


# --- kernels ------------------------------------------------------------------------------

@kernel
def _threshold(x, thr, rearm, armed, out):
    """Indices where x rises above thr while armed; returns (count, armed)."""
    k = 0
    for i in range(len(x)):
        v = x[i]
        if armed:
            if v > thr:
                out[k] = i
                k += 1
                armed = False
        elif v < rearm:
            armed = True
    return k, armed


@kernel
def _running_sum(x, total, out):
    for i in range(len(x)):
        total += x[i]
        out[i] = total
    return total


@kernel
def _rising_zero(x, prev, out):
    """Indices where x goes from <= 0 (prev: the sample before the chunk) to > 0."""
    k = 0
    for i in range(len(x)):
        v = x[i]
        if v > 0.0 and prev <= 0.0:
            out[k] = i
            k += 1
        prev = v
    return k, prev


@kernel
def _lobes(x, dt, det, start_area, start_open, start_pending, out_area):
    """Integrate the positive lobe of x (counts above rest) around each detection.

    A lobe runs while x > 0; a detection inside it (det[i]) claims the lobe's whole area
    once x falls back to <= 0. Returns (area so far, in a lobe, detections still open).
    """
    area = start_area
    inside = start_open
    pending = start_pending
    k = 0
    for i in range(len(x)):
        if x[i] > 0.0:
            area += x[i] * dt[i]
            inside = True
        elif inside:
            for _ in range(pending):
                out_area[k] = area
                k += 1
            pending = 0
            area = 0.0
            inside = False
        else:
            area = 0.0
        if det[i]:
            pending += 1
    return area, inside, pending, k


# --- signals ------------------------------------------------------------------------------

def step_signals(records, settings: Settings) -> list:
    """[(leg id, signal)] the detector reads for the chosen sensor (leg id -1: the torso),
    as logged: what a signal plot shows, `edge_sign` times what `detect_steps` thresholds."""
    k = edge_sign(settings)
    return [(leg, k * x) for leg, x, _thr, _rearm in _signals(records, settings)]


def _signals(records, settings: Settings, calibration: "StepCalibration | None" = None):
    """[(leg id, signal, threshold, rearm)] for the chosen sensor: the settings' levels, or
    those of `calibration` (found by `calibrate_steps`)."""
    s = settings
    if s.step_sensor == "legs":
        out = [(leg, records[f].astype(np.float64) - s.leg_rest, s.leg_threshold,
                s.rearm("leg")) for leg, f in ((0, "left_leg_gyro"), (1, "right_leg_gyro"))]
    else:
        ax, ay, az = (records[f].astype(np.float64) for f in ("acc_x", "acc_y", "acc_z"))
        if s.step_sensor == "accnorm":
            out = [(-1, np.sqrt(ax * ax + ay * ay + az * az), s.accnorm_threshold,
                    s.rearm("accnorm"))]
        else:   # the detector looks for a rise: a falling edge is a rise of -acc_z
            k = edge_sign(s)
            out = [(-1, k * az, k * s.accz_threshold, k * s.rearm("accz"))]
    if calibration is not None:
        weak = calibration.confirms
        out = [(leg, x, c.rest + (c.weak if weak else c.threshold), c.rest + c.rearm)
               for (leg, x, _t, _r), c in zip(out, calibration.signals)]
    return out


def edge_sign(settings: Settings) -> float:
    """-1 where the detector reads the step sensor's signal negated (acc_z with
    accz_edge=fall: its falls are the rises it looks for), else 1. The signal's levels a
    `SignalCalibration` holds are in the signal as read; times this sign gives them as
    logged."""
    return -1.0 if settings.step_sensor == "accz" and settings.accz_edge == "fall" else 1.0


def _acc_norm(records):
    ax, ay, az = (records[f].astype(np.float64) for f in ("acc_x", "acc_y", "acc_z"))
    return _clean(np.sqrt(ax * ax + ay * ay + az * az))


def _moving_level(records, t_s):
    """(|a| at rest, the departure from it that says the trunk moves), in g."""
    a = _acc_norm(records)
    if len(a) < 8:
        return float("nan"), float("nan")
    dt = float(np.median(np.diff(t_s))) if len(t_s) > 1 else 0.03
    n = max(4, int(round(0.5 / dt))) if dt > 0 else 16
    m = len(a) // n
    noise = float(np.percentile(a[:m * n].reshape(m, n).std(axis=1), 10)) if m else 0.0
    return float(np.median(a)), max(AUTO_MOVING_G, AUTO_MOVING_NOISE * noise)


def _lobe_peaks(x, t, min_s):
    """The positive lobes of x (runs above 0) at least `min_s` long: (peaks, start times)."""
    pos = np.r_[0, (x > 0).astype(np.int8), 0]
    d = np.diff(pos)
    a, b = np.flatnonzero(d == 1), np.flatnonzero(d == -1)
    if not len(a):
        return np.zeros(0), np.zeros(0)
    peaks = np.maximum.reduceat(x, a)
    long = (t[np.minimum(b, len(t) - 1)] - t[a]) >= min_s
    return peaks[long], t[a][long]


def calibrate_steps(records, t_s, settings: Settings) -> StepCalibration:
    """The threshold detector's levels found from the walk's own signals (the module's
    `step_calibration=auto`). A signal with too few lobes to tell keeps the settings'
    levels, with a note saying so."""
    s = settings
    sensor = s.step_sensor
    frac_thr, frac_rearm, frac_hold = AUTO[sensor]
    sign = edge_sign(s)
    out, notes = [], []
    for leg, x, thr, rearm in _signals(records, s):
        x = _clean(x)
        rest = 0.0 if sensor == "legs" else float(np.median(x)) if len(x) else 0.0
        peaks, starts = _lobe_peaks(x - rest, t_s, AUTO_MIN_LOBE_S if sensor == "legs" else 0.0)
        big = peaks >= AUTO_BIG * np.percentile(peaks, 98) if len(peaks) else peaks > 0
        if int(big.sum()) < 4:
            name = {0: "left leg", 1: "right leg"}.get(leg, sensor)
            notes.append(f"{name}: too few step-like lobes to calibrate from "
                         f"({int(big.sum())}); the settings' levels are used")
            hold = s.min_step_interval_s
            out.append(SignalCalibration(leg, 0.0, float(thr), float(rearm), float(hold),
                                         float("nan"), float("nan"), int(big.sum()),
                                         sign=sign))
            continue
        peak = float(np.median(peaks[big]))
        period = float(np.median(np.diff(starts[big])))
        if sensor != "legs":    # the trunk: two bumps a step (heel strike, push-off) may
            period = _cadence_period(x - rest, t_s) or period   # both be big lobes
        hold = float(min(max(frac_hold * period, AUTO_HOLD_S[0]), AUTO_HOLD_S[1]))
        out.append(SignalCalibration(leg, rest, frac_thr * peak, frac_rearm * peak, hold, peak,
                                     period, int(big.sum()),
                                     AUTO_WEAK * peak if sensor == "legs" else float("nan"),
                                     sign))
    cal = StepCalibration(sensor, out, notes)
    if sensor == "legs" and all(np.isfinite(c.weak) for c in out):
        cal.acc_rest, cal.moving_g = _moving_level(records, t_s)
    return cal


def _cadence_period(x, t):
    """The period between steps (s) of a trunk signal, from its autocorrelation: the first
    lag in AUTO_PERIOD_S where it peaks at half its largest there or more; None if none."""
    if len(t) < 16:
        return None
    gaps = np.diff(t)
    gaps = gaps[np.isfinite(gaps) & (gaps > 0)]
    if not len(gaps):
        return None
    dt = float(np.mean(gaps[gaps < 5 * np.median(gaps)]))   # lags are in samples
    lo, hi = (int(round(v / dt)) for v in AUTO_PERIOD_S)
    y = np.clip(x, 0.0, None) - np.mean(np.clip(x, 0.0, None))
    if hi >= len(y) // 2 or not np.any(y):
        return None
    m = 1 << int(np.ceil(np.log2(2 * len(y))))
    f = np.fft.rfft(y, m)
    ac = np.fft.irfft(f * np.conj(f), m)[:hi + 2]
    seg = ac[lo:hi + 1]
    peaks = np.flatnonzero((seg[1:-1] > seg[:-2]) & (seg[1:-1] >= seg[2:])) + 1
    if not len(peaks) or seg[peaks].max() <= 0:
        return None
    first = peaks[seg[peaks] >= 0.5 * seg[peaks].max()][0]
    return float((lo + first) * dt)


def _max_between(x: np.ndarray, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """max(x[s:e]) for each pair (every s < e <= len(x) - 1: x ends in a sentinel)."""
    if len(starts) == 0:
        return np.zeros(0)
    idx = np.empty(2 * len(starts), dtype=np.int64)
    idx[0::2], idx[1::2] = starts, ends
    return np.maximum.reduceat(x, idx)[0::2]


def _clean(x):
    """Non-finite samples (a damaged CSV) count as the signal's resting level."""
    bad = ~np.isfinite(x)
    if bad.any():
        x = x.copy()
        x[bad] = 0.0
    return x


class StepDetector:
    """Steps from records fed in chunks; `steps()` equals `detect_steps` on all of them."""

    def __init__(self, settings: Settings, calibration: StepCalibration | None = None):
        if swing_unavailable(settings):     # the swing is the leg gyroscopes': unit strides
            settings = settings.replace(stride_mode="unit")
        self.s = settings
        self.calibration = calibration
        n_sig = 2 if settings.step_sensor == "legs" else 1
        self._armed = [True] * n_sig
        self._prev = [0.0] * n_sig            # zero crossing: the last detrended sample
        self._total = [0.0] * n_sig           # running sums for the trailing mean
        self._sums = [np.zeros(0)] * n_sig    # running sum at every sample so far
        self._t = np.zeros(0)
        self._lobe = [(0.0, False, 0)] * n_sig   # area, inside, pending detections
        self._n = 0
        # steps decided so far, as flat lists of numbers: a tuple per step would give the
        # garbage collector tens of thousands of objects to walk on a long walk
        self._ev_idx, self._ev_leg, self._ev_stride = [], [], []
        self._open = [[] for _ in range(n_sig)]  # detections waiting for their lobe's end
        self._last_t = [-np.inf] * n_sig
        # small lobes waiting for the trunk's word (calibration.confirms): the records since
        # the oldest one waiting, their global index from `_buf0`
        self._confirm = calibration is not None and calibration.confirms
        self._waiting = []                   # (signal j, global record index)
        self._rejected = set()               # (record index, leg) of lobes that were shuffles
        self._buf0 = 0
        self._buf_t = np.zeros(0)
        self._buf_a = np.zeros(0)
        self._buf_x = [np.zeros(0)] * n_sig

    def feed(self, records: np.ndarray, t_s: np.ndarray, dt_s: np.ndarray) -> None:
        s = self.s
        n0 = self._n
        m = len(records)
        if m == 0:
            return
        t_all = np.concatenate((self._t, t_s)) if s.step_method == "zero_crossing" else None
        sigs = _signals(records, s, self.calibration)
        if self._confirm:
            self._buf_t = np.concatenate((self._buf_t, t_s))
            self._buf_a = np.concatenate((self._buf_a, _acc_norm(records)))
            self._buf_x = [np.concatenate((b, _clean(x))) for b, (_l, x, _t, _r)
                           in zip(self._buf_x, sigs)]
        for j, (leg, x, thr, rearm) in enumerate(sigs):
            x = _clean(x)
            out = np.empty(m, dtype=np.int64)
            if s.step_method == "threshold":
                k, self._armed[j] = _threshold(x, thr, rearm, self._armed[j], out)
                det = out[:k]
            else:
                sums = np.empty(m)
                self._total[j] = _running_sum(x, self._total[j], sums)
                allsums = np.concatenate((self._sums[j], sums))
                self._sums[j] = allsums
                # trailing window (t - W, t]: mean of the samples in it
                lo = np.searchsorted(t_all, t_s - s.zc_window_s, side="right")
                hi = np.arange(n0, n0 + m)
                before = np.where(lo > 0, allsums[np.maximum(lo - 1, 0)], 0.0)
                mean = (allsums[hi] - before) / (hi - lo + 1)
                k, self._prev[j] = _rising_zero(x - mean, self._prev[j], out)
                det = out[:k]
            det = self._hold_off(j, det, t_s)
            if self._confirm:
                self._waiting.extend((j, n0 + d) for d in det.tolist())
            if s.stride_mode == "swing":
                flags = np.zeros(m, dtype=np.bool_)
                flags[det] = True
                area, inside, pend = self._lobe[j]
                areas = np.empty(len(det) + pend + 1)
                area, inside, pend, k = _lobes(x, dt_s, flags, area, inside, pend, areas)
                self._lobe[j] = (area, inside, pend)
                self._open[j].extend((n0 + d) for d in det.tolist())
                for a in areas[:k].tolist():
                    idx = self._open[j].pop(0)
                    stride = np.deg2rad(a * LEG_DPS_PER_COUNT) * s.leg_length_m
                    self._event(idx, leg, stride)
            else:
                unit = s.stride_m if s.stride_mode == "metres" else 1.0
                self._ev_idx.extend((det + n0).tolist())
                self._ev_leg.extend([leg] * len(det))
                self._ev_stride.extend([unit] * len(det))
        if s.step_method == "zero_crossing":
            self._t = t_all
        self._n += m
        if self._confirm:
            self._judge(final=False)

    def _judge(self, final: bool) -> None:
        """Decide the small lobes waiting whose lobe has ended and whose trunk window is in
        (all of them when `final`); keep the records the rest still need.

        All at once, per signal: where each lobe ends (its first sample at or below rest),
        its peak, the end of its trunk window and the trunk's largest movement in it (one
        lobe at a time cost 0.27 s on a 10 MB walk)."""
        cal = self.calibration
        t, a = self._buf_t, self._buf_a
        n = len(t)
        still = []
        if self._waiting:
            w = np.array(self._waiting, dtype=np.int64).reshape(-1, 2)
            i0 = w[:, 1] - self._buf0
            stay = np.zeros(len(w), dtype=bool)
            reject = np.zeros(len(w), dtype=bool)
            dev = np.append(np.abs(a - cal.acc_rest), -1.0)     # a sentinel past the end
            for j in np.unique(w[:, 0]).tolist():
                sel = np.flatnonzero(w[:, 0] == j)
                c = cal.signals[j]
                x = self._buf_x[j]
                starts = i0[sel]
                below = np.flatnonzero(x <= c.rest)
                at = np.searchsorted(below, starts)
                ended = at < len(below)
                end = np.where(ended, below[np.minimum(at, max(len(below) - 1, 0))]
                               if len(below) else n, n)
                open_ = ~ended & (not final)             # the lobe goes on past the data
                peak = _max_between(np.append(x, -np.inf), starts,
                                    starts + np.maximum(end - starts, 1))
                small = ~open_ & (peak < c.rest + c.threshold)   # else a full swing: a step
                t_end = t[np.minimum(end, n - 1)] + CONFIRM_S
                i1 = np.searchsorted(t, t_end, side="right")
                waits = small & (i1 >= n) & (not final)  # its trunk window is not in yet
                judge = small & ~waits
                moved = _max_between(dev, starts, np.maximum(i1, starts + 1)) >= cal.moving_g
                stay[sel] = open_ | waits
                reject[sel] = judge & ~moved
            legs = self.s.step_sensor == "legs"
            for (j, idx), st, rej in zip(self._waiting, stay.tolist(), reject.tolist()):
                if st:
                    still.append((j, idx))
                elif rej:
                    self._rejected.add((idx, j if legs else -1))
        self._waiting = still
        keep = min((idx for _j, idx in still), default=self._n) - self._buf0
        keep = max(0, min(keep, len(t)))
        if keep:
            self._buf0 += keep
            self._buf_t, self._buf_a = t[keep:], a[keep:]
            self._buf_x = [b[keep:] for b in self._buf_x]

    def _hold_off(self, j, det, t_s):
        gap = (self.s.min_step_interval_s if self.calibration is None
               else self.calibration.signals[j].hold_off_s)
        if gap <= 0 or len(det) == 0:
            return det
        keep = []
        last = self._last_t[j]
        for d in det.tolist():
            if t_s[d] - last >= gap:
                keep.append(d)
                last = t_s[d]
        self._last_t[j] = last
        return np.array(keep, dtype=np.int64)

    def finish(self) -> None:
        """At the end of the walk a lobe still open closes: its steps get the area so far,
        and the small lobes still waiting are judged on the records there are."""
        if self._confirm:
            self._judge(final=True)
        if self.s.stride_mode != "swing":
            return
        for j in range(len(self._open)):
            area = self._lobe[j][0]
            leg = j  # swing strides exist only for the legs
            for idx in self._open[j]:
                self._event(idx, leg, np.deg2rad(area * LEG_DPS_PER_COUNT)
                            * self.s.leg_length_m)
            self._open[j] = []
            self._lobe[j] = (0.0, False, 0)

    def steps(self, t_s: np.ndarray) -> Steps:
        """Steps decided so far (a swing step waits for its lobe to end)."""
        idx = np.array(self._ev_idx, dtype=np.int64)
        leg = np.array(self._ev_leg, dtype=np.int64)
        stride = np.array(self._ev_stride, dtype=np.float64)
        if self._confirm and (self._waiting or self._rejected):
            out = self._rejected | {(i, j if self.s.step_sensor == "legs" else -1)
                                    for j, i in self._waiting}
            ok = np.array([(i, g) not in out for i, g in zip(self._ev_idx, self._ev_leg)],
                          dtype=bool)
            idx, leg, stride = idx[ok], leg[ok], stride[ok]
        order = np.lexsort((leg, idx))          # by record, then leg (stable)
        idx, leg = idx[order], leg[order]
        return Steps(idx, t_s[idx] if len(idx) else np.zeros(0), leg, stride[order],
                     self.calibration)

    def _event(self, idx: int, leg: int, stride: float) -> None:
        self._ev_idx.append(int(idx))
        self._ev_leg.append(int(leg))
        self._ev_stride.append(float(stride))


def swing_unavailable(settings: Settings) -> str | None:
    """Why swing strides cannot be had with these settings (a torso step sensor), or None."""
    if settings.stride_mode == "swing" and settings.step_sensor != "legs":
        return (f"stride_mode=swing scales strides by the leg gyroscopes' swing; with "
                f"step_sensor={settings.step_sensor} each step is one unit")
    return None


def route_unit(settings: Settings) -> str:
    """The route's unit with these settings: "m", or "steps" for unit strides (and for swing
    strides with a torso step sensor, which gives unit strides)."""
    return "steps" if settings.stride_mode == "unit" or swing_unavailable(settings) else "m"


def auto_calibrated(settings: Settings) -> bool:
    """Whether the detector finds its levels from the walk (threshold detection only)."""
    return settings.step_calibration == "auto" and settings.step_method == "threshold"


def detect_steps(walk, settings: Settings) -> Steps:
    """All steps of a walk (the batch form of StepDetector)."""
    cal = calibrate_steps(walk.records, walk.t_s, settings) if auto_calibrated(settings) \
        else None
    d = StepDetector(settings, cal)
    d.feed(walk.records, walk.t_s, walk.dt_s)
    d.finish()
    return d.steps(walk.t_s)
