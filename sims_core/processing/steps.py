"""Step detection and stride (SPEC §2.1, thesis §4.6.1, §4.8.1, §6.4.1 Eq. 6.38).

Signals: both leg gyroscopes (counts above `leg_rest`, each leg detected on its own and the
events merged), the normalised torso accelerometer |a| (Eq. 4.1), or its Z axis.

- Threshold peak detection: a step where the signal rises above the threshold while the
  detector is armed; it disarms, and re-arms once the signal falls below the re-arm level.
- Zero crossing: the signal minus its trailing moving mean (`zc_window_s`), a step at every
  rising crossing of zero. The mean trails so live and batch detection agree.
- `min_step_interval_s` drops a step that follows the previous one (same leg) too soon.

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
from ..errors import SimsError
from ..settings import Settings

LEG_DPS_PER_COUNT = 2.4  # ADIS16255 analogue output through the 10-bit ADC (§4.8.1.1)


@dataclass
class Steps:
    """Detected steps, in time order."""

    idx: np.ndarray       # record index of each step's detection
    t_s: np.ndarray       # its time
    leg: np.ndarray       # 0 left, 1 right, -1 torso sensor
    stride: np.ndarray    # step length in the route's unit

    def __len__(self):
        return len(self.idx)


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
    """[(leg id, signal)] the detector reads for the chosen sensor (leg id -1: the torso):
    what a signal plot shows, exactly what `detect_steps` thresholds."""
    return [(leg, x) for leg, x, _thr, _rearm in _signals(records, settings)]


def _signals(records, settings: Settings):
    """[(leg id, signal, threshold, rearm)] for the chosen sensor."""
    s = settings
    if s.step_sensor == "legs":
        return [(leg, records[f].astype(np.float64) - s.leg_rest, s.leg_threshold,
                 s.rearm("leg")) for leg, f in ((0, "left_leg_gyro"), (1, "right_leg_gyro"))]
    ax, ay, az = (records[f].astype(np.float64) for f in ("acc_x", "acc_y", "acc_z"))
    if s.step_sensor == "accnorm":
        return [(-1, np.sqrt(ax * ax + ay * ay + az * az), s.accnorm_threshold,
                 s.rearm("accnorm"))]
    return [(-1, az, s.accz_threshold, s.rearm("accz"))]


def _clean(x):
    """Non-finite samples (a damaged CSV) count as the signal's resting level."""
    bad = ~np.isfinite(x)
    if bad.any():
        x = x.copy()
        x[bad] = 0.0
    return x


class StepDetector:
    """Steps from records fed in chunks; `steps()` equals `detect_steps` on all of them."""

    def __init__(self, settings: Settings):
        if settings.stride_mode == "swing" and settings.step_sensor != "legs":
            raise SimsError("stride_mode=swing needs step_sensor=legs (the swing is the leg "
                            "gyroscope's)")
        self.s = settings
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

    def feed(self, records: np.ndarray, t_s: np.ndarray, dt_s: np.ndarray) -> None:
        s = self.s
        n0 = self._n
        m = len(records)
        if m == 0:
            return
        t_all = np.concatenate((self._t, t_s)) if s.step_method == "zero_crossing" else None
        for j, (leg, x, thr, rearm) in enumerate(_signals(records, s)):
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

    def _hold_off(self, j, det, t_s):
        gap = self.s.min_step_interval_s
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
        """At the end of the walk a lobe still open closes: its steps get the area so far."""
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
        order = np.lexsort((leg, idx))          # by record, then leg (stable)
        idx, leg = idx[order], leg[order]
        return Steps(idx, t_s[idx] if len(idx) else np.zeros(0), leg,
                     np.array(self._ev_stride, dtype=np.float64)[order])

    def _event(self, idx: int, leg: int, stride: float) -> None:
        self._ev_idx.append(int(idx))
        self._ev_leg.append(int(leg))
        self._ev_stride.append(float(stride))


def detect_steps(walk, settings: Settings) -> Steps:
    """All steps of a walk (the batch form of StepDetector)."""
    d = StepDetector(settings)
    d.feed(walk.records, walk.t_s, walk.dt_s)
    d.finish()
    return d.steps(walk.t_s)
