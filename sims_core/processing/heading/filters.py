"""The heading methods (SPEC §2.2, thesis §6.3) as compiled kernels and a live filter: the
seven of the thesis here, the eighth (`adaptive`, beyond the thesis) in `adaptive`.

Every method is one sequential kernel `k(inputs..., params, state, out)` that continues from
`state`, so the batch series (one call over the whole walk) and the live filter (one call per
chunk, keeping `state`) run the same code and give identical output over any chunking.

Conventions shared by all methods:
- degrees; gyro rates in °/s, positive clockwise (= heading increasing), after the bias
  offset; dt = the interval before each record, 0 for the first and after a rig pause (so
  nothing is integrated across a pause);
- output UNWRAPPED: continuous, `% 360` gives the heading. Compass angles are brought to
  the branch nearest the running estimate, or innovations are wrapped to ±180°;
- start: a method starts at its first usable record, at that record's compass reading
  (compass2d: its own Eq. 4.2 heading), with nothing integrated at that record;
- non-finite input (a damaged CSV): a record where any input its method uses is NaN/inf is
  skipped: the output repeats the previous estimate and the state is untouched; its
  interval is carried into the next usable record (unless the rig paused in between, when
  that interval is 0). Before a method's first usable record its live output is NaN (no
  heading yet); the batch series (`sims_core.heading.heading_series`) holds the first
  heading back over those leading records.
- the magnetometer calibration (settings.mag_calibration) corrects the readings before
  Eq. 4.2 (compass2d) and before |m| (the compensating filter's magnetic detector); the
  tilt-compensated compass comes calibrated (hard iron) from the HMC6343 itself.
"""
from __future__ import annotations

import numpy as np

from ..._jit import kernel
from ...errors import SimsError
from ...settings import METHODS
from .compass import (DEFAULT_GYRO_BIAS, U_STATE, compass2d_raw, nearest_branch,
                      unwrap_kernel, wrap180_scalar)
from .magcal import MagCalibration
from .state import (EST, INIT, PREV_RATE, S4, S5, S6, S7, STATE_LEN, _begin, _interval, _ok,
                    _skip)

# (the state layout and the steps every fused kernel shares are in `state`, adaptive's too)


# --- kernels -------------------------------------------------------------------------------


@kernel
def gyro_kernel(c, w, dt, state, out):
    """Eq. 6.8: trapezoid integration of the corrected rate from the first compass reading."""
    for k in range(len(c)):
        if state[INIT] == 0.0:
            _begin(state, _ok(c[k]) and _ok(w[k]) and _ok(dt[k]), c[k], w[k], out, k)
            continue
        if _ok(w[k]) and _ok(dt[k]):
            h = _interval(state, dt[k])
            state[EST] += h * (w[k] + state[PREV_RATE]) * 0.5
            state[PREV_RATE] = w[k]
        else:
            _skip(state, dt[k])
        out[k] = state[EST]


@kernel
def complementary_kernel(c, w, dt, z, state, out):
    """Eq. 6.1-6.13: gamma = low-pass(unwrapped compass) + high-pass(integrated gyro).

    Low pass (Eq. 6.5, 6.10): beta_n = (1 - z) theta_n + z beta_{n-1}.
    High pass with the reset basis (Eq. 6.6, 6.12-6.13, which reduces to)
    alpha_n = z alpha_{n-1} + (1 + z)/2 * omega_n dt_n.
    Initial conditions: beta = the first compass reading, alpha = 0, so the output starts
    at that reading with no transient. state: S4 = unwrapped compass, S5 = beta, S6 = alpha.
    """
    a0 = 0.5 * (1.0 + z)
    for k in range(len(c)):
        if state[INIT] == 0.0:
            if _begin(state, _ok(c[k]) and _ok(w[k]) and _ok(dt[k]), c[k], w[k], out, k):
                state[S4] = c[k]
                state[S5] = c[k]
                state[S6] = 0.0
            continue
        if _ok(c[k]) and _ok(w[k]) and _ok(dt[k]):
            h = _interval(state, dt[k])
            theta = nearest_branch(c[k], state[S4])
            state[S4] = theta
            state[S5] = (1.0 - z) * theta + z * state[S5]
            state[S6] = z * state[S6] + a0 * w[k] * h
            state[EST] = state[S6] + state[S5]
        else:
            _skip(state, dt[k])
        out[k] = state[EST]


@kernel
def kalman_kernel(c, w, dt, q0, q1, r0, r1, state, out):
    """Eq. 6.14-6.31: state [yaw, rate], F = [[1, dt], [0, 1]], H = I, z = [compass, rate],
    Q = diag(q0, q1) (Eq. 6.21; Eq. 6.25 prints it without the yaw term), R = diag(r0, r1);
    closed-form 2 × 2 algebra. The yaw innovation is
    wrapped to ±180°; the state yaw stays unwrapped. Initial x = [first compass, first
    rate], P = diag(r0, r1) (the measurement noise: the first state is one measurement).
    state: EST = yaw, S4 = rate, S5..S7 = P00, P01 (= P10), P11."""
    for k in range(len(c)):
        if state[INIT] == 0.0:
            if _begin(state, _ok(c[k]) and _ok(w[k]) and _ok(dt[k]), c[k], w[k], out, k):
                state[S4] = w[k]
                state[S5] = r0
                state[S6] = 0.0
                state[S7] = r1
            continue
        if _ok(c[k]) and _ok(w[k]) and _ok(dt[k]):
            h = _interval(state, dt[k])
            x0 = state[EST] + h * state[S4]
            x1 = state[S4]
            p00, p01, p11 = state[S5], state[S6], state[S7]
            # P- = F P F' + Q
            p00 = p00 + h * (2.0 * p01 + h * p11) + q0
            p01 = p01 + h * p11
            p11 = p11 + q1
            # K = P- (P- + R)^-1
            s00 = p00 + r0
            s11 = p11 + r1
            det = s00 * s11 - p01 * p01
            k00 = (p00 * s11 - p01 * p01) / det
            k01 = (p01 * s00 - p00 * p01) / det
            k10 = (p01 * s11 - p11 * p01) / det
            k11 = (p11 * s00 - p01 * p01) / det
            y0 = wrap180_scalar(c[k] - x0)
            y1 = w[k] - x1
            state[EST] = x0 + k00 * y0 + k01 * y1
            state[S4] = x1 + k10 * y0 + k11 * y1
            # P = (I - K) P-
            n00 = (1.0 - k00) * p00 - k01 * p01
            n01 = (1.0 - k00) * p01 - k01 * p11
            n10 = (1.0 - k11) * p01 - k10 * p00
            n11 = (1.0 - k11) * p11 - k10 * p01
            state[S5] = n00
            state[S6] = 0.5 * (n01 + n10)
            state[S7] = n11
        else:
            _skip(state, dt[k])
        out[k] = state[EST]


@kernel
def toggle_kernel(c, w, dt, t, per_sample, state, out):
    """Eq. 6.32-6.33: the gyro's reading x_k <= t: integrate gamma_{k-1} + omega_k dt, else
    take the compass on the branch nearest gamma_{k-1}.

    per_sample false (toggle_reading=rate, the default): x_k = |omega_k + omega_{k-1}| / 2,
    the trapezoid-mean rate in °/s, which is what §7.5.3 tunes ("between 0 and 30 degrees
    per second", from rates that "average at around 16 degrees per second") and what §7.6
    measured (toggle equal to the compass). per_sample true (toggle_reading=change): x_k =
    |alpha_k| = |dt (omega_k + omega_{k-1}) / 2|, the per-sample heading change in degrees
    of Eq. 6.32-6.33 read literally."""
    for k in range(len(c)):
        if state[INIT] == 0.0:
            _begin(state, _ok(c[k]) and _ok(w[k]) and _ok(dt[k]), c[k], w[k], out, k)
            continue
        if _ok(c[k]) and _ok(w[k]) and _ok(dt[k]):
            h = _interval(state, dt[k])
            alpha = (w[k] + state[PREV_RATE]) * 0.5
            if per_sample:
                alpha *= h
            if abs(alpha) <= t:
                state[EST] += w[k] * h
            else:
                state[EST] = nearest_branch(c[k], state[EST])
            state[PREV_RATE] = w[k]
        else:
            _skip(state, dt[k])
        out[k] = state[EST]


@kernel
def compensating_kernel(c, w, dt, anorm, mnorm, field, cc, state, out):
    """Eq. 6.34-6.37: w_k = max(0, c - max(|1 - |a||, |F - |m|| / F));
    gamma_k = g + w_k wrap180(beta_k - g) with g = gamma_{k-1} + omega_k dt (Eq. 6.35 on the
    branch of beta nearest g)."""
    for k in range(len(c)):
        if state[INIT] == 0.0:
            _begin(state, _ok(c[k]) and _ok(w[k]) and _ok(dt[k]) and _ok(anorm[k])
                   and _ok(mnorm[k]), c[k], w[k], out, k)
            continue
        if _ok(c[k]) and _ok(w[k]) and _ok(dt[k]) and _ok(anorm[k]) and _ok(mnorm[k]):
            h = _interval(state, dt[k])
            g = state[EST] + w[k] * h
            wt = cc - max(abs(1.0 - anorm[k]), abs(field - mnorm[k]) / field)
            if wt < 0.0:
                wt = 0.0
            state[EST] = g + wt * wrap180_scalar(c[k] - g)
        else:
            _skip(state, dt[k])
        out[k] = state[EST]


# --- inputs --------------------------------------------------------------------------------

#: the record fields each method reads (beyond dt)
NEEDS = {"compass": ("compass_heading",), "gyro": ("compass_heading", "gyro_rate"),
         "compass2d": ("mag_x", "mag_y"), "complementary": ("compass_heading", "gyro_rate"),
         "kalman": ("compass_heading", "gyro_rate"), "toggle": ("compass_heading", "gyro_rate"),
         "compensating": ("compass_heading", "gyro_rate", "mag_x", "mag_y", "mag_z",
                          "acc_x", "acc_y", "acc_z"),
         "adaptive": ("compass_heading", "gyro_rate", "mag_x", "mag_y", "mag_z",
                      "acc_x", "acc_y", "acc_z")}
#: the record fields the methods read; gyro_angle_raw when given (no method needs it: the
#: adaptive method bridges the rig's logging gaps with it)
FIELDS = ("compass_heading", "gyro_rate", "mag_x", "mag_y", "mag_z", "acc_x", "acc_y", "acc_z",
          "gyro_angle_raw")


def load_calibration(settings) -> MagCalibration | None:
    """The magnetometer calibration named by settings.mag_calibration (None when empty)."""
    path = settings.mag_calibration
    return MagCalibration.from_json(path) if path else None


class Prepared:
    """Per-record, stateless preparation of one chunk (elementwise, so chunk-independent):
    float64 arrays, the bias-corrected rate, the calibrated magnetometer, |a|, |m| and the
    Eq. 4.2 heading, each computed on first use."""

    def __init__(self, arrays: dict, dt, bias: float, calibration, declination: float,
                 t_s=None):
        self.a = arrays
        self.dt = np.ascontiguousarray(dt, dtype=np.float64)
        self.t_s = t_s          # the records' times, where known (a whole walk's)
        self.bias = bias
        self.cal = calibration
        self.decl = declination
        self._cache = {}

    def _get(self, name):
        v = self.a.get(name)
        if v is None:
            raise SimsError(f"heading: this method needs the {name} of every record")
        return np.ascontiguousarray(v, dtype=np.float64)

    def __getattr__(self, key):
        if key.startswith("_") or key not in _DERIVED:
            raise AttributeError(key)
        if key not in self._cache:
            self._cache[key] = _DERIVED[key](self)
        return self._cache[key]


def _mag(p):
    if p.cal is None:
        return None
    return p.cal.apply(np.stack([p._get("mag_x"), p._get("mag_y"), p._get("mag_z")], axis=1))


def _mag_xy(p):
    if p.cal is None:
        return p._get("mag_x"), p._get("mag_y")
    m = p.mag_cal
    return np.ascontiguousarray(m[:, 0]), np.ascontiguousarray(m[:, 1])


def _mnorm(p):
    if p.cal is not None:
        m = p.mag_cal
        return np.ascontiguousarray(np.sqrt(np.sum(m * m, axis=1)))
    return np.sqrt(p._get("mag_x") ** 2 + p._get("mag_y") ** 2 + p._get("mag_z") ** 2)


def _sin_dip(p):
    """sin of the field's dip below the plane normal to the accelerometer's "down":
    m·a / (|m| |a|) (the sign convention does not matter: the adaptive method compares it
    with the value it learnt on the same walk)."""
    if p.cal is not None:
        m = p.mag_cal
        mx, my, mz = m[:, 0], m[:, 1], m[:, 2]
    else:
        mx, my, mz = p._get("mag_x"), p._get("mag_y"), p._get("mag_z")
    return _sin_dip_of(p, mx, my, mz, p.mnorm)


def _sin_dip_of(p, mx, my, mz, mnorm):
    ax, ay, az = p._get("acc_x"), p._get("acc_y"), p._get("acc_z")
    with np.errstate(invalid="ignore", divide="ignore"):
        s = (mx * ax + my * ay + mz * az) / (mnorm * p.anorm)
    return np.ascontiguousarray(s)


def _iron_free(p):
    """(|m|, sin dip) with the rig's iron taken out (`adaptive.rig_iron_xy`, fitted along
    the gyro's own heading) where the walk determines it and no calibration is given (which
    takes it out already); else (mnorm, sdip)."""
    if p.cal is None and "mag_x" in p.a and "gyro_rate" in p.a:
        from .adaptive import rig_iron_xy
        mx, my, mz = p._get("mag_x"), p._get("mag_y"), p._get("mag_z")
        turned = run_method("gyro", p, None, new_state("gyro"))
        centre = rig_iron_xy(mx, my, turned)
        if centre is not None:
            mx, my = mx - centre[0], my - centre[1]
            m = np.ascontiguousarray(np.sqrt(mx * mx + my * my + mz * mz))
            return m, _sin_dip_of(p, mx, my, mz, m)
    return p.mnorm, p.sdip


def _gyro_angle(p):
    """The gyro's own integrated angle as a heading, (−raw) mod 360 (Appendix D); NaN where
    the records do not carry it."""
    raw = p.a.get("gyro_angle_raw")
    if raw is None:
        return np.full(len(p.dt), np.nan)
    raw = np.asarray(raw, dtype=np.float64)
    return np.ascontiguousarray(np.mod(-raw, 360.0))


_DERIVED = {
    "compass": lambda p: p._get("compass_heading"),
    "gangle": _gyro_angle,
    "rate": lambda p: p._get("gyro_rate") + p.bias,
    "mag_cal": _mag,
    "h2d": lambda p: compass2d_raw(*_mag_xy(p), p.decl),
    "anorm": lambda p: np.sqrt(p._get("acc_x") ** 2 + p._get("acc_y") ** 2
                               + p._get("acc_z") ** 2),
    "mnorm": _mnorm,
    "sdip": _sin_dip,
    "iron_free": _iron_free,
}


def run_method(method: str, p: Prepared, settings, state: np.ndarray) -> np.ndarray:
    """One method's kernel over a prepared chunk, continuing from `state`."""
    n = len(p.dt)
    out = np.empty(n)
    s = settings
    if method == "compass":
        unwrap_kernel(p.compass, state, out)
    elif method == "compass2d":
        unwrap_kernel(p.h2d, state, out)
    elif method == "gyro":
        gyro_kernel(p.compass, p.rate, p.dt, state, out)
    elif method == "complementary":
        complementary_kernel(p.compass, p.rate, p.dt, float(s.comp_z), state, out)
    elif method == "kalman":
        kalman_kernel(p.compass, p.rate, p.dt, float(s.kalman_q_yaw), float(s.kalman_q_rate),
                      float(s.kalman_r_compass), float(s.kalman_r_gyro), state, out)
    elif method == "toggle":
        toggle_kernel(p.compass, p.rate, p.dt, float(s.toggle_t),
                      s.toggle_reading == "change", state, out)
    elif method == "compensating":
        compensating_kernel(p.compass, p.rate, p.dt, p.anorm, p.mnorm, float(s.comp_field),
                            float(s.comp_c), state, out)
    elif method == "adaptive":
        from .adaptive import adaptive_kernel, adaptive_params, compass_for, usable
        adaptive_kernel(compass_for(p.compass, p.rate, p.dt, s, usable(p)), p.rate, p.dt,
                        p.anorm, p.mnorm, p.sdip, p.gangle, adaptive_params(s), state, out)
    else:
        raise SimsError(f"unknown heading method {method!r}: choose one of "
                        + ", ".join(METHODS))
    return out


def new_state(method: str) -> np.ndarray:
    if method == "adaptive":
        from .adaptive import A_STATE_LEN
        return np.zeros(A_STATE_LEN)
    return np.zeros(U_STATE if method in ("compass", "compass2d") else STATE_LEN)


# --- the live filter -----------------------------------------------------------------------

class HeadingFilter:
    """One heading method as a stateful filter: `run` each chunk of records as it arrives;
    the concatenated outputs equal the batch series over the same records (from the first
    usable record on; before it the output is NaN: no heading yet).

    bias: the gyro rate offset (°/s); None takes settings.gyro_bias, and for 'auto' (which
    needs the whole walk) the default −5.2 °/s, saying so in `note`. calibration: a
    MagCalibration, or None to load settings.mag_calibration.
    """

    method: str = ""

    def __init__(self, method: str | None = None, settings=None, *, bias=None,
                 calibration=None):
        from ...settings import Settings
        self.settings = settings if settings is not None else Settings()
        self.method = method or self.method or self.settings.method
        if self.method not in METHODS:
            raise SimsError(f"unknown heading method {self.method!r}: choose one of "
                            + ", ".join(METHODS))
        self.note = None
        if bias is None:
            bias = self.settings.gyro_bias
            if bias == "auto":
                bias = DEFAULT_GYRO_BIAS
                self.note = ("gyro_bias=auto needs the whole walk; the live filter uses the "
                             f"default offset {DEFAULT_GYRO_BIAS:g} °/s")
        self.gyro_bias = float(bias)
        if self.method == "adaptive" and self.settings.adaptive_compass_lag_s == "auto":
            from .adaptive import DEFAULT_COMPASS_LAG_S
            self.settings = self.settings.replace(adaptive_compass_lag_s=DEFAULT_COMPASS_LAG_S)
            lag = (f"adaptive_compass_lag_s=auto needs the whole walk; the live filter takes "
                   f"{DEFAULT_COMPASS_LAG_S:g} s")
            self.note = f"{self.note}; {lag}" if self.note else lag
        self.calibration = (calibration if calibration is not None
                            else load_calibration(self.settings))
        self.state = new_state(self.method)

    @property
    def started(self) -> bool:
        """Whether the filter has a heading yet."""
        return bool(self.state[0])

    def reset(self) -> None:
        self.state = new_state(self.method)

    def run(self, records=None, dt_s=None, **arrays) -> np.ndarray:
        """Headings (unwrapped degrees) of the next chunk of records: either a slice of walk
        records (RECORD_DTYPE) and their intervals, `run(records, dt_s)`, or per-record
        arrays by name, `run(compass_heading=..., gyro_rate=..., dt_s=..., mag_x=..., ...)`
        (those the method uses must be given, all of the same length)."""
        if records is not None:
            if getattr(getattr(records, "dtype", None), "names", None) is None:
                raise SimsError("heading: run(records, dt_s) takes walk records; pass "
                                "separate arrays by name")
            arrays = {k: records[k] for k in FIELDS}
        unknown = set(arrays) - set(FIELDS)
        if unknown:
            raise SimsError(f"heading: unknown input {sorted(unknown)[0]!r}")
        if dt_s is None:
            raise SimsError("heading: dt_s (the interval before each record) is required")
        n = len(dt_s)
        for k in NEEDS[self.method]:
            if arrays.get(k) is None:
                raise SimsError(f"heading method {self.method} needs {k}")
        for k, v in arrays.items():
            if v is not None and len(v) != n:
                raise SimsError(f"heading: {k} has {len(v)} values for {n} records")
        p = Prepared(arrays, dt_s, self.gyro_bias, self.calibration, self.settings.declination)
        return run_method(self.method, p, self.settings, self.state)

    def run_records(self, records, dt_s) -> np.ndarray:
        """`run` on a slice of walk records (RECORD_DTYPE) and their intervals."""
        return self.run(records, dt_s)


def _method_filter(name: str, method: str):
    """A HeadingFilter subclass fixed to one method (`KalmanHeading(settings)` etc.)."""
    def __init__(self, settings=None, **kw):
        HeadingFilter.__init__(self, method, settings, **kw)
    __init__.__doc__ = f"The {method} method as a live filter (see HeadingFilter)."
    return type(name, (HeadingFilter,), {"method": method, "__init__": __init__,
                                         "__module__": __name__})


CompassHeading = _method_filter("CompassHeading", "compass")
GyroHeading = _method_filter("GyroHeading", "gyro")
Compass2DHeading = _method_filter("Compass2DHeading", "compass2d")
ComplementaryHeading = _method_filter("ComplementaryHeading", "complementary")
KalmanHeading = _method_filter("KalmanHeading", "kalman")
ToggleHeading = _method_filter("ToggleHeading", "toggle")
CompensatingHeading = _method_filter("CompensatingHeading", "compensating")
AdaptiveHeading = _method_filter("AdaptiveHeading", "adaptive")
