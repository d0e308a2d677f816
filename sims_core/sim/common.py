"""Shared pieces of the rig simulator: random streams, clocks, rotations, small signals.

Every subsystem draws from its own stream, `rng_for(seed, name)`, so that an option of one
part (say, the photo size) never changes the random numbers of another (the walk).

Frames. World: x east, y north (magnetic), z up, metres. Headings are degrees clockwise from
magnetic north. Body (torso unit and camera): x forward, y left, z up. An orientation is
(yaw, pitch, roll) in degrees: yaw = heading of the forward axis, positive pitch raises the
forward axis, positive roll lowers the right side.
"""
from __future__ import annotations

import datetime as _dt
import zlib

import numpy as np

from ..formats.records import TICKS_PER_SECOND

G = 9.80665                      # m/s² per g
EPOCH = _dt.datetime(1, 1, 1)    # .NET DateTime zero
#: the thesis's Appendix D log starts at this rig time (a clock that was never set)
APPENDIX_D_START_TICKS = 118_654_020_909_560_684
#: Samsung ES15 (SPEC §1.4, thesis §5.2.3): 1/2.33" sensor, 6.3 mm at no zoom
SENSOR_W_MM = 6.13
SENSOR_H_MM = 4.60
FOCAL_WIDE_MM = 6.3
#: ADIS16255 rate LSB (°/s) at the ±320 °/s range
GYRO_LSB = 0.07326


def rng_for(seed: int, name: str) -> np.random.Generator:
    """The random stream of one subsystem: a function of the seed and the name only."""
    return np.random.default_rng([int(seed) & 0xFFFFFFFF, zlib.crc32(name.encode())])


def ticks_from_datetime(when: _dt.datetime) -> int:
    """.NET ticks (100 ns since 0001-01-01) of a naive datetime, exactly."""
    d = when - EPOCH
    return (d.days * 86_400 + d.seconds) * TICKS_PER_SECOND + d.microseconds * 10


def datetime_from_ticks(ticks: int) -> _dt.datetime:
    """The naive datetime of .NET ticks (truncated to the microsecond)."""
    return EPOCH + _dt.timedelta(microseconds=int(ticks) // 10)


def angle_of_view(focal_mm: float) -> tuple[float, float]:
    """Horizontal and vertical angle of view in degrees of the ES15 at a focal length (Eq. 5.1)."""
    return (float(np.degrees(2 * np.arctan(SENSOR_W_MM / (2 * focal_mm)))),
            float(np.degrees(2 * np.arctan(SENSOR_H_MM / (2 * focal_mm)))))


def wrap360(a):
    """Angles in [0, 360)."""
    return np.mod(a, 360.0)


def wrap180(a):
    """Angles in [-180, 180)."""
    return np.mod(np.asarray(a, dtype=float) + 180.0, 360.0) - 180.0


def smoothstep(u):
    """0 → 1 with zero slope at both ends; clamps outside [0, 1]."""
    u = np.clip(u, 0.0, 1.0)
    return u * u * (3.0 - 2.0 * u)


def smoothstep_slope(u):
    """d smoothstep / du (zero outside [0, 1])."""
    inside = (u > 0) & (u < 1)
    return np.where(inside, 6.0 * u * (1.0 - u), 0.0)


def body_axes(yaw, pitch, roll):
    """Forward, left and up axes of a body in world (ENU) components, each shaped (..., 3).

    Built by yawing the level frame, pitching about its left axis (nose up), then rolling
    about the forward axis (right side down).
    """
    psi, th, ph = (np.radians(np.asarray(a, dtype=float)) for a in (yaw, pitch, roll))
    sp, cp = np.sin(psi), np.cos(psi)
    zero = np.zeros_like(sp)
    f0 = np.stack([sp, cp, zero], axis=-1)
    l0 = np.stack([-cp, sp, zero], axis=-1)
    u0 = np.stack([zero, zero, np.ones_like(sp)], axis=-1)
    st, ct = np.sin(th)[..., None], np.cos(th)[..., None]
    f1 = f0 * ct + u0 * st
    u1 = u0 * ct - f0 * st
    sr, cr = np.sin(ph)[..., None], np.cos(ph)[..., None]
    l2 = l0 * cr + u1 * sr
    u2 = u1 * cr - l0 * sr
    return f1, l2, u2


def to_body(vec_world, axes):
    """Body components (N, 3) of world vectors (N, 3) or (3,) given `body_axes` output."""
    f, l, u = axes
    v = np.broadcast_to(vec_world, f.shape)
    return np.stack([np.sum(v * f, axis=-1), np.sum(v * l, axis=-1), np.sum(v * u, axis=-1)],
                    axis=-1)


class OU:
    """A stationary Ornstein-Uhlenbeck process (zero mean, std `sd`, correlation time `tau`)
    on [0, t_end], fixed once drawn: calling it at any times interpolates the same path."""

    def __init__(self, rng: np.random.Generator, t_end: float, tau: float, sd: float,
                 grid_dt: float = 0.05):
        n = int(np.ceil(max(t_end, 0.0) / grid_dt)) + 2
        phi = np.exp(-grid_dt / tau)
        noise = rng.standard_normal(n) * sd * np.sqrt(1.0 - phi * phi)
        noise[0] = rng.standard_normal() * sd
        from scipy.signal import lfilter
        self.x = lfilter([1.0], [1.0, -phi], noise)
        self.grid = grid_dt * np.arange(n)

    def __call__(self, t):
        return np.interp(np.asarray(t, dtype=float), self.grid, self.x)


def random_walk(rng: np.random.Generator, t: np.ndarray, sd_per_sqrt_s: float) -> np.ndarray:
    """A Brownian path starting at 0 sampled at the sorted times `t`."""
    t = np.asarray(t, dtype=float)
    if len(t) == 0 or sd_per_sqrt_s == 0:
        return np.zeros(len(t))
    dt = np.diff(t, prepend=t[0])
    return np.cumsum(rng.standard_normal(len(t)) * sd_per_sqrt_s * np.sqrt(dt))


def bump_windows(t: np.ndarray, centers: np.ndarray, left: np.ndarray, right: np.ndarray):
    """For each time, the nearest event whose window [c - left, c + right] holds it.

    Returns (index, u) with index -1 where no window holds the time; u is the time from the
    centre divided by twice the half-width on its side, so u ∈ [-0.5, 0.5].
    """
    t = np.asarray(t, dtype=float)
    idx = np.full(len(t), -1, dtype=np.int64)
    u = np.zeros(len(t))
    if len(centers) == 0:
        return idx, u
    k = np.searchsorted(centers, t)              # centers[k-1] <= t < centers[k]
    for cand in (k - 1, k):
        ok = (cand >= 0) & (cand < len(centers))
        c = np.where(ok, cand, 0)
        d = t - centers[c]
        half = np.where(d < 0, left[c], right[c])
        inside = ok & (np.abs(d) <= half) & (half > 0)
        better = inside & ((idx < 0) | (np.abs(d) < np.abs(t - centers[np.maximum(idx, 0)])))
        idx = np.where(better, c, idx)
        u = np.where(better, d / (2 * np.where(half > 0, half, 1.0)), u)
    return idx, u
