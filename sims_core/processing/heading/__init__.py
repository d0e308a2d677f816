"""Heading: eight ways to tell which way the walker faces (SPEC §2.2, thesis §4.6.2, §6.3):
the thesis's seven and `adaptive`, beyond the thesis (`adaptive`).

    heading_series(walk, settings, method=None) -> float64 degrees per record, unwrapped
    all_headings(walk, settings)                 -> {method: series} for all eight
    effective_gyro_bias(walk, settings)          -> the °/s offset added to every gyro rate
    gyro_bias_note(walk, settings)               -> what to tell the user about it, or None
    HeadingFilter(method, settings).run(...)     -> the same, live, chunk by chunk
    MagCalibration.fit / fit_file / from_json    -> magnetometer hard/soft-iron calibration

Series are UNWRAPPED (continuous; `% 360` gives the heading) and start at the first compass
reading. The policy for non-finite input and the filters' initial conditions are in
`filters`; the wrap helpers and the gyro bias in `compass`; the ellipsoid fit in `magcal`.
"""
from __future__ import annotations

import numpy as np

from ...errors import SimsError
from ...settings import METHODS
from .compass import (DEFAULT_GYRO_BIAS, GyroBias, compass2d_raw, effective_gyro_bias,
                      estimate_gyro_bias, fill_leading, gyro_bias_note, unwrap_deg, wrap180,
                      wrap360)
from .filters import (FIELDS, AdaptiveHeading, ComplementaryHeading, Compass2DHeading,
                      CompassHeading, CompensatingHeading, GyroHeading, HeadingFilter,
                      KalmanHeading, Prepared, ToggleHeading, load_calibration, new_state,
                      run_method)
from .magcal import MagCalibration

__all__ = [
    "METHODS", "heading_series", "heading_series_of", "all_headings", "effective_gyro_bias", "estimate_gyro_bias",
    "gyro_bias_note", "GyroBias", "DEFAULT_GYRO_BIAS", "HeadingFilter", "CompassHeading",
    "GyroHeading", "Compass2DHeading", "ComplementaryHeading", "KalmanHeading",
    "ToggleHeading", "CompensatingHeading", "AdaptiveHeading", "MagCalibration", "wrap180", "wrap360",
    "unwrap_deg", "compass2d_raw", "prepare", "compass_problem",
]


def prepare(walk, settings, bias=None) -> Prepared:
    """The per-record inputs every method shares (float64 fields, the bias-corrected rate,
    the calibrated magnetometer, |a|, |m|, the Eq. 4.2 heading), computed on first use.
    bias: the gyro offset (°/s) to use instead of `effective_gyro_bias`."""
    arrays = {k: walk.records[k] for k in FIELDS}
    if bias is None:
        bias = effective_gyro_bias(walk, settings)
    return Prepared(arrays, walk.dt_s, float(bias), load_calibration(settings),
                    settings.declination, walk.t_s)


#: a compass that never moves while the gyro turns this far in all (degrees) is dead
DEAD_COMPASS_TURN_DEG = 90.0


def compass_problem(walk) -> str | None:
    """Why the walk's compass cannot steer a heading, or None when it can: a log with no
    magnetometer (every reading zero, as a rig or a converter without one writes it), or
    a compass that never moves while the gyro turns."""
    r = walk.records
    if not len(r):
        return None
    m = [r[f].astype(np.float64) for f in ("mag_x", "mag_y", "mag_z")]
    if all(np.all(np.nan_to_num(x) == 0.0) for x in m):
        return "the log has no magnetometer readings (every one is zero)"
    c = r["compass_heading"].astype(np.float64)
    c = c[np.isfinite(c)]
    w = r["gyro_rate"].astype(np.float64)
    turned = float(np.nansum(np.abs(w) * walk.dt_s))
    if len(c) and np.ptp(c) == 0.0 and turned > DEAD_COMPASS_TURN_DEG:
        return (f"the compass reads {c[0]:g}° throughout while the gyro turns "
                f"{turned:.0f}° in all")
    return None


def _series(method, p, settings, source) -> np.ndarray:
    if method == "adaptive":        # the walk is whole: filtered both ways
        from .adaptive import gate_field, whole_walk
        out = whole_walk(p.compass, p.rate, p.dt, p.anorm, *gate_field(p, settings), p.gangle,
                         settings, p.t_s)
    else:
        out = run_method(method, p, settings, new_state(method))
    if len(out) and not np.isfinite(out[-1]):
        what = "magnetometer reading" if method == "compass2d" else "compass heading"
        raise SimsError(f"{source}: no record has a usable {what}; cannot give a "
                        f"{method} heading")
    return fill_leading(out)


def continuable(method: str, settings) -> bool:
    """Whether a live filter over the records as they come gives `heading_series` of the
    walk so far (every method but the adaptive one filtered both ways or with its compass
    lag found from the walk, whose heading also depends on where the walk so far ends)."""
    return not (method == "adaptive" and (settings.adaptive_smooth_s > 0
                                          or settings.adaptive_compass_lag_s == "auto"))


def heading_series(walk, settings, method: str | None = None, *, bias=None) -> np.ndarray:
    """The walk's heading by one method (default settings.method): float64 degrees per
    record, unwrapped. bias: the gyro offset (°/s) when already known (default
    `effective_gyro_bias(walk, settings)`). Raises SimsError for an unknown method, an
    unreadable calibration file, or a walk where no record has the readings the method
    needs."""
    method = method or settings.method
    if method not in METHODS:
        raise SimsError(f"unknown heading method {method!r}: choose one of "
                        + ", ".join(METHODS))
    return _series(method, prepare(walk, settings, bias), settings, walk.source)


def heading_series_of(walk, settings, methods, *, bias=None, check=None) -> tuple:
    """({method: heading_series(walk, settings, method)}, {method: message}) for
    `methods`, sharing one preparation of the inputs (each method converting the same
    fields again cost a heading plot of 120,000 records 17 ms of its 70). A method the walk
    lacks the readings for, or one unknown, gives its message instead of a series.
    check(): called before each method (a cancellable job's)."""
    p = prepare(walk, settings, bias)
    out, errors = {}, {}
    for m in methods:
        if check is not None:
            check()
        if m not in METHODS:
            errors[m] = f"unknown heading method {m!r}"
            continue
        try:
            out[m] = _series(m, p, settings, walk.source)
        except SimsError as e:
            errors[m] = str(e)
    return out, errors


def all_headings(walk, settings, *, bias=None) -> dict:
    """{method: heading_series(walk, settings, method)} for every method, sharing
    one preparation of the inputs."""
    p = prepare(walk, settings, bias)
    return {m: _series(m, p, settings, walk.source) for m in METHODS}
