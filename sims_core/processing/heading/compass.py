"""Angles that wrap at 0/360, the two compass series and the gyro bias (thesis §4.6.2, §7.4).

- `wrap180`, `wrap360`, `unwrap_deg`: the wrap helpers every heading method uses. Unwrapping
  is causal and nearest-branch: each value moves by a whole number of turns to lie within
  180° of the previous output, which is what `np.unwrap(period=360)` does on finite input;
  a non-finite value holds the previous output instead of poisoning the rest of the series.
- `compass2d_raw`: Eq. 4.2, atan2(m_y, m_x) plus the declination, in [0, 360).
- `estimate_gyro_bias` / `effective_gyro_bias` / `gyro_bias_note`: the offset added to every
  gyro rate (§7.4's −5.2 °/s, or estimated from the walk's still periods).
"""
from __future__ import annotations

import math
import numpy as np

from ..._jit import kernel

#: the thesis's calibrated offset (§7.4), the fallback when `gyro_bias=auto` finds no still period
DEFAULT_GYRO_BIAS = -5.2


# --- wrap helpers --------------------------------------------------------------------------

@kernel(inline=True)
def wrap180_scalar(d):
    """d moved by whole turns into [-180, 180)."""
    return d - 360.0 * math.floor((d + 180.0) / 360.0)


@kernel(inline=True)
def nearest_branch(a, ref):
    """a moved by whole turns to lie within 180° of ref."""
    return a + 360.0 * math.floor((ref - a) / 360.0 + 0.5)


def wrap180(d):
    """Angles (degrees) moved by whole turns into [-180, 180)."""
    d = np.asarray(d, dtype=np.float64)
    return d - 360.0 * np.floor((d + 180.0) / 360.0)


def wrap360(a):
    """Angles (degrees) in [0, 360)."""
    a = np.mod(np.asarray(a, dtype=np.float64), 360.0)
    return np.where(a >= 360.0, 0.0, a)


#: layout of the state vector of `unwrap_kernel`
U_INIT, U_PREV = 0, 1
U_STATE = 2


@kernel
def unwrap_kernel(a, state, out):
    """Causal nearest-branch unwrap of `a` (degrees) into `out`, continuing from `state`
    ([initialised, previous output]). Non-finite values hold the previous output; before the
    first finite value the output is NaN."""
    for k in range(len(a)):
        x = a[k]
        if math.isfinite(x):
            if state[U_INIT] == 0.0:
                state[U_INIT] = 1.0
                state[U_PREV] = x
            else:
                state[U_PREV] = nearest_branch(x, state[U_PREV])
            out[k] = state[U_PREV]
        elif state[U_INIT] == 0.0:
            out[k] = np.nan
        else:
            out[k] = state[U_PREV]


def unwrap_deg(a) -> np.ndarray:
    """Continuous version of the angles `a` (degrees): no jumps of more than 180°.

    Equals `np.unwrap(a, period=360)` on finite input; a non-finite value repeats the
    previous output, and leading non-finite values take the first finite one.
    """
    a = np.ascontiguousarray(a, dtype=np.float64)
    out = np.empty_like(a)
    unwrap_kernel(a, np.zeros(U_STATE), out)
    return fill_leading(out)


def fill_leading(x: np.ndarray) -> np.ndarray:
    """Leading NaNs of `x` replaced, in place, by its first finite value (if any)."""
    if len(x) and not math.isfinite(x[0]):
        ok = np.flatnonzero(np.isfinite(x))
        if len(ok):
            x[:ok[0]] = x[ok[0]]
    return x


# --- 2-D compass (Eq. 4.2) -----------------------------------------------------------------

def compass2d_raw(mag_x, mag_y, declination: float) -> np.ndarray:
    """Eq. 4.2: heading = atan2(m_y, m_x) + declination, degrees in [0, 360) (NaN where a
    component is not finite). The magnetometer's body axes are x forward and y left, so a
    level rig facing magnetic east has m_y > 0 and reads 90°."""
    h = np.degrees(np.arctan2(np.asarray(mag_y, np.float64), np.asarray(mag_x, np.float64)))
    return wrap360(h + float(declination))


# --- gyro bias (§7.4) ----------------------------------------------------------------------

class GyroBias(float):
    """The offset (°/s) added to every gyro rate: a float, which also tells where it came from.

    source: "setting" (a number in the settings), "auto" (estimated from still periods) or
    "default" (gyro_bias=auto found no still period and fell back to −5.2 °/s); note: one
    line for the user when there is something to say (`notes`: as a list, when it is a
    problem to list).
    """

    def __new__(cls, offset_dps, source, still_s=0.0, samples=0, note=None):
        self = super().__new__(cls, offset_dps)
        self.source = source
        self.still_s = float(still_s)       # total length of the still periods used
        self.samples = int(samples)         # records in them
        self.note = note
        return self

    @property
    def value(self) -> float:
        return float(self)

    offset_dps = value

    @property
    def notes(self) -> list:
        """The note when it is a problem (no still period: the fallback offset), as a list;
        an estimate found is no problem (its `note` says what it was)."""
        return [self.note] if self.note and self.source == "default" else []

    def __repr__(self):
        return (f"GyroBias({float(self)!r}, source={self.source!r}, still_s={self.still_s:g}, "
                f"samples={self.samples})")


def still_periods(t_s, dt_s, rate, acc_norm, settings) -> list:
    """[(first, last)] record indices of the still periods: rate within still_rate_dps of the
    walk's median rate and |a| within still_acc_g of 1 g, for at least still_min_s, without
    a pause of the rig inside."""
    rate = np.asarray(rate, np.float64)
    fin = np.isfinite(rate) & np.isfinite(acc_norm)
    if not fin.any():
        return []
    med = float(np.median(rate[fin]))
    ok = fin & (np.abs(rate - med) <= settings.still_rate_dps) \
        & (np.abs(acc_norm - 1.0) <= settings.still_acc_g)
    # a run starts where ok begins or where the rig paused (dt 0 after the first record)
    start = ok.copy()
    start[1:] &= ~ok[:-1] | (np.asarray(dt_s)[1:] <= 0)
    idx = np.flatnonzero(ok)
    if not len(idx):
        return []
    run = np.cumsum(start)[idx]                  # run number of each ok record
    new_run = np.r_[True, run[1:] != run[:-1]]
    first = idx[new_run]
    last = idx[np.r_[new_run[1:], True]]
    t_s = np.asarray(t_s)
    keep = t_s[last] - t_s[first] >= settings.still_min_s
    return [(int(s), int(e)) for s, e in zip(first[keep], last[keep])]


def estimate_gyro_bias(walk, settings) -> GyroBias:
    """The gyro rate offset for this walk: `settings.gyro_bias` when it is a number; for
    'auto', −(mean rate over the still periods), or −5.2 °/s with a note when there are
    none."""
    if settings.gyro_bias != "auto":
        return GyroBias(float(settings.gyro_bias), "setting")
    if len(walk) == 0:
        return GyroBias(DEFAULT_GYRO_BIAS, "default",
                        note="gyro_bias=auto: the walk is empty; using the default offset "
                             f"{DEFAULT_GYRO_BIAS:g} °/s")
    rate = walk.field("gyro_rate")
    acc = np.sqrt(walk.field("acc_x") ** 2 + walk.field("acc_y") ** 2
                  + walk.field("acc_z") ** 2)
    runs = still_periods(walk.t_s, walk.dt_s, rate, acc, settings)
    if not runs:
        return GyroBias(DEFAULT_GYRO_BIAS, "default",
                        note=f"{walk.source}: gyro_bias=auto found no still period (at least "
                             f"{settings.still_min_s:g} s); using the default offset "
                             f"{DEFAULT_GYRO_BIAS:g} °/s")
    m = np.zeros(len(rate), bool)
    for s, e in runs:
        m[s:e + 1] = True
    still_s = float(sum(walk.t_s[e] - walk.t_s[s] for s, e in runs))
    offset = -float(np.mean(rate[m]))
    return GyroBias(offset, "auto", still_s, int(m.sum()),
                    note=f"{walk.source}: gyro bias offset {offset:+.3f} °/s estimated from "
                         f"{int(m.sum())} still records")


def effective_gyro_bias(walk, settings) -> GyroBias:
    """The offset (°/s) added to every gyro rate of this walk: a float (a `GyroBias`, which
    also carries its source and note; see `estimate_gyro_bias`)."""
    return estimate_gyro_bias(walk, settings)


def gyro_bias_note(walk, settings) -> str | None:
    """What the user should be told about the gyro offset (None for a number in the settings)."""
    return estimate_gyro_bias(walk, settings).note
