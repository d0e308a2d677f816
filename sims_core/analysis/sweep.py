"""Sweeps of one setting over many walks: mean ± sd of a metric per value (SPEC §2.3, thesis
§4.8.1 Figures 7-12, §7.4-7.5 Figures 66-75).

`sweep(walks, setting, values, metric)` evaluates one metric of `evaluation` (step_error,
step_error_percent, turn_error_deg, stability_deg, straight_heading_error_deg,
loop_closure_percent, loop_closure_error, path_length, path_length_error_percent) on every
walk for every value and
returns a `SweepResult` (walks × values, mean and sd per value, the best value). The work is vectorised across the parameter axis where the maths allows:

- "kernel:steps": the hysteresis threshold detector's parameters (leg_rest, leg_threshold,
  leg_rearm, accnorm_threshold/_rearm, accz_threshold/_rearm, min_step_interval_s) with a
  step metric: one compiled pass over each signal runs the detector for every value at once
  (`threshold_counts`), giving exactly the step counts of `detect_steps`.
- "kernel:heading": the heading constants (gyro_bias, still_* with gyro_bias=auto,
  declination, comp_z, kalman_q_yaw, kalman_q_rate, kalman_r_compass, kalman_r_gyro,
  toggle_t, comp_field, comp_c, adaptive_*): the walk's inputs are prepared once and the
  heading module's own compiled kernel runs once per value on them, into one (values × records)
  array; the metrics are then computed for all values at once (`evaluation.*_table`). The
  steps are detected once per walk.
- "loop:steps": other step settings (zc_window_s, stride_m, leg_length_m), and the
  detector's parameters with a route metric: steps are detected per value, the heading
  once per walk.
- "loop:process": any other numeric setting: `pipeline.process` per value.
- "constant": the setting cannot change the metric (a heading constant and a step metric,
  or a constant of a method other than the one evaluated): computed once, with a note.

The sweep makes the swept setting matter: a sensor's threshold selects that sensor
(accnorm_threshold → step_sensor=accnorm) and the threshold method; zc_window_s selects zero
crossing; leg_length_m selects stride_mode=swing; still_* select gyro_bias=auto. Without an
explicit `method`, a heading constant is evaluated with the method it tunes, as in the
thesis (gyro_bias → gyro, §7.4; comp_z → complementary; kalman_* → kalman; toggle_t →
toggle; comp_c, comp_field → compensating; declination → compass2d; adaptive_* →
adaptive). Each such choice is said in `notes`.

A re-arm level follows its threshold when it is 'threshold' (the default: the thesis's
detector) or a number equal to the threshold in the base settings; another number stays,
lowered to the threshold where it would exceed it.

leg_length_m, the scale of stride_mode=swing (Eq. 6.38), is calibrated per walker against the
distance walked: path_length_error_percent = 100 |path_length − D| / D with D from the walk
folder's distance.txt (the simulator writes the true distance; for a real walker, the
measured course), signed in `per_walk_signed`; it is its default metric. (The loop closure
in percent of the path does not depend on it.)

Step errors are signed (step_count − reference_steps); the sweep's step_error and
step_error_percent are their absolute values (the error of Figures 7-12), the signed ones
are kept in `per_walk_signed`. The best value has the lowest mean; ties go to the lowest sd,
then to the middle one of those still tied (a plateau of equal errors gives its centre).
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

import numpy as np

from . import evaluation as ev
from .. import _jit
from .._jit import kernel
from ..errors import SimsError
from ..formats.elan import Annotations
from ..settings import METHODS, Settings, _unknown, names, numeric_names
from ..processing.steps import StepDetector, detect_steps

# --- which setting is what -----------------------------------------------------------------

#: detector parameters the threshold kernel sweeps: setting -> (sensor, role)
THRESHOLD_PARAMS = {
    "leg_rest": ("legs", "rest"), "leg_threshold": ("legs", "threshold"),
    "leg_rearm": ("legs", "rearm"),
    "accnorm_threshold": ("accnorm", "threshold"), "accnorm_rearm": ("accnorm", "rearm"),
    "accz_threshold": ("accz", "threshold"), "accz_rearm": ("accz", "rearm"),
    "min_step_interval_s": (None, "gap"),
}
#: settings that change the detected steps (and so the route) but not the heading
STEP_SETTINGS = set(THRESHOLD_PARAMS) | {"zc_window_s", "stride_m", "leg_length_m"}
#: settings that change the heading only
HEADING_SETTINGS = {"gyro_bias", "still_rate_dps", "still_acc_g", "still_min_s", "declination",
                    "comp_z", "kalman_q_yaw", "kalman_q_rate", "kalman_r_compass",
                    "kalman_r_gyro", "toggle_t", "comp_field", "comp_c"} | {
                        n for n in names() if n.startswith("adaptive_")}
_BIAS = {"gyro_bias", "still_rate_dps", "still_acc_g", "still_min_s"}
#: the heading settings each method reads
USES = {
    "compass": set(), "compass2d": {"declination"},
    "gyro": set(_BIAS), "complementary": _BIAS | {"comp_z"},
    "kalman": _BIAS | {"kalman_q_yaw", "kalman_q_rate", "kalman_r_compass", "kalman_r_gyro"},
    "toggle": _BIAS | {"toggle_t"}, "compensating": _BIAS | {"comp_field", "comp_c"},
    "adaptive": _BIAS | {n for n in names() if n.startswith("adaptive_")},
}
#: the method a heading constant is calibrated with (thesis §7.4-7.5)
CALIBRATION_METHOD = {
    "gyro_bias": "gyro", "still_rate_dps": "gyro", "still_acc_g": "gyro", "still_min_s": "gyro",
    "declination": "compass2d", "comp_z": "complementary", "kalman_q_yaw": "kalman",
    "kalman_q_rate": "kalman", "kalman_r_compass": "kalman", "kalman_r_gyro": "kalman",
    "toggle_t": "toggle", "comp_field": "compensating", "comp_c": "compensating",
    **{n: "adaptive" for n in names() if n.startswith("adaptive_")},
}
_SENSOR_PREFIX = {"legs": "leg", "accnorm": "accnorm", "accz": "accz"}


def default_metric(setting: str) -> str:
    """The thesis's measure for a setting: step error for step detection (§4.8.1), loop
    closure ("total displacement", §7.4-7.5) for everything else."""
    if setting == "leg_length_m":
        return "path_length_error_percent"     # a stride's scale: against the distance walked
    return "step_error" if setting in THRESHOLD_PARAMS or setting == "zc_window_s" \
        else "loop_closure_percent"


# --- the result ----------------------------------------------------------------------------

@dataclass
class SweepResult:
    setting: str
    metric: str
    method: str
    values: np.ndarray            # (values,)
    walks: list                   # walk names, the rows of per_walk
    per_walk: np.ndarray          # (walks, values); NaN where a walk has no such metric
    path: str                     # how it was computed (module docstring)
    per_walk_signed: np.ndarray | None = None   # step_error(_percent) with their sign
    settings: Settings | None = None            # the base settings the values replaced into
    notes: list = field(default_factory=list)

    @property
    def n(self) -> np.ndarray:
        """Walks with a value, per value."""
        return np.isfinite(self.per_walk).sum(axis=0)

    @property
    def mean(self) -> np.ndarray:
        with np.errstate(invalid="ignore"), _quiet():
            return np.nanmean(self.per_walk, axis=0) if len(self.walks) else \
                np.full(len(self.values), np.nan)

    @property
    def sd(self) -> np.ndarray:
        """Sample standard deviation across walks (ddof 1; 0 for a single walk)."""
        n = self.n
        out = np.full(len(self.values), np.nan)
        with np.errstate(invalid="ignore"), _quiet():
            if len(self.walks) > 1:
                s = np.nanstd(self.per_walk, axis=0, ddof=1)
                out = np.where(n > 1, s, out)
        return np.where(n == 1, 0.0, out)

    @property
    def best_index(self) -> int | None:
        mean, sd = self.mean, self.sd
        ok = np.flatnonzero(np.isfinite(mean))
        if not len(ok):
            return None
        m = _round(mean[ok])
        cand = ok[m == m.min()]
        s = _round(np.where(np.isfinite(sd[cand]), sd[cand], np.inf))
        cand = cand[s == s.min()]
        return int(cand[(len(cand) - 1) // 2])

    @property
    def best_value(self) -> float | None:
        i = self.best_index
        return None if i is None else float(self.values[i])

    def to_dict(self) -> dict:
        """The `sims calibrate` JSON: setting, metric, method, values, mean, sd, per_walk
        {walk: [...]}, best {value, mean, sd}, plus n, path, notes."""
        i = self.best_index
        mean, sd = self.mean, self.sd
        out = {"setting": self.setting, "metric": self.metric, "method": self.method,
               "values": _list(self.values), "mean": _list(mean), "sd": _list(sd),
               "n": [int(v) for v in self.n], "walks": list(self.walks),
               "per_walk": {w: _list(r) for w, r in zip(self.walks, self.per_walk)},
               "best": ({"value": float(self.values[i]), "mean": ev._num(mean[i]),
                         "sd": ev._num(sd[i])} if i is not None
                        else {"value": None, "mean": None, "sd": None}),
               "path": self.path, "notes": list(self.notes)}
        if self.per_walk_signed is not None:
            out["per_walk_signed"] = {w: _list(r) for w, r in
                                      zip(self.walks, self.per_walk_signed)}
        if self.settings is not None:
            out["settings"] = self.settings.to_dict()
        return out


class _quiet:
    """Silence numpy's "mean of empty slice" warnings (all-NaN columns are expected)."""

    def __enter__(self):
        import warnings
        self._w = warnings.catch_warnings()
        self._w.__enter__()
        warnings.simplefilter("ignore", RuntimeWarning)

    def __exit__(self, *exc):
        self._w.__exit__(*exc)


def _round(a):
    return np.array([float(f"{v:.12g}") for v in np.asarray(a, dtype=float)])


def _list(a) -> list:
    return [ev._num(v) for v in np.asarray(a, dtype=float)]


# --- walks ---------------------------------------------------------------------------------

@dataclass
class Case:
    """One walk of a sweep and its reference annotations (None: none)."""
    name: str
    walk: object
    annotations: Annotations | None = None
    distance_m: float | None = None     # the distance really walked (distance.txt), if known


def load_case(path, name: str | None = None, need_reference: bool = False) -> Case:
    """A walk folder (or log file) and, when `need_reference`, the reference.txt beside it.

    Raises SimsError naming the walk when it cannot be read or holds no record, or when
    its reference is needed and missing or unreadable."""
    from ..processing.walk import Walk

    walk = Walk.load(path)
    if len(walk) == 0:
        raise SimsError(f"{os.fspath(path)}: no record could be decoded")
    ann = None
    if need_reference:
        ref_path = ev.reference_path(path)
        if not os.path.exists(ref_path):
            raise SimsError(f"{os.fspath(path)}: no {ev.REFERENCE_FILE} (reference "
                            "annotations), which this metric needs")
        ann = ev.load_reference(ref_path)
    return Case(name or ev.walk_name(path), walk, ann, load_distance(path))


def load_distance(path) -> float | None:
    """The distance really walked, in metres, from the `distance.txt` in the walk's folder
    (one number; the simulator writes the true one, an inspector the measured course);
    None when there is none. SimsError when it is there but not a positive number."""
    from .metrics import DISTANCE_FILE
    folder = path if os.path.isdir(path) else os.path.dirname(os.fspath(path))
    f = os.path.join(folder, DISTANCE_FILE)
    if not os.path.isfile(f):
        return None
    try:
        text = open(f, encoding="utf-8").read().split("#")[0].strip()
        d = float(text)
    except (OSError, ValueError):
        raise SimsError(f"{f}: expected the distance walked in metres (one number)") from None
    if not (math.isfinite(d) and d > 0):
        raise SimsError(f"{f}: the distance walked must be a positive number of metres")
    return d


def _cases(walks, need_reference) -> list:
    walks = list(walks)
    paths = [w for w in walks if not isinstance(w, Case) and not hasattr(w, "records")]
    names = iter(ev.unique_names(paths))
    out = []
    for i, w in enumerate(walks):
        if isinstance(w, Case):
            out.append(w)
        elif hasattr(w, "records"):
            out.append(Case(ev.walk_name(w.source) if w.source else f"walk{i}", w, None))
        else:
            out.append(load_case(w, next(names), need_reference))
    if need_reference:
        for c in out:
            if c.annotations is None:
                raise SimsError(f"{c.name}: no reference annotations, which this metric needs")
    return out


# --- the plan ------------------------------------------------------------------------------

@dataclass
class Plan:
    setting: str
    metric: str
    method: str
    values: np.ndarray
    base: Settings                 # base settings with the sweep's selections applied
    per_value: list                # Settings for each value
    path: str
    notes: list


def check_setting(setting: str) -> None:
    """SimsError unless `setting` is a numeric setting a sweep can vary."""
    if setting not in names():
        raise SimsError(_unknown(setting))
    if setting not in numeric_names():
        raise SimsError(f"setting {setting!r} is not numeric; a sweep varies one of: "
                        + ", ".join(numeric_names()))


def settings_for(base: Settings, setting: str, value: float) -> Settings:
    """`base` with `setting` = value; a re-arm level follows its threshold (module docstring)."""
    value = float(value)
    change = {setting: value}
    if setting in THRESHOLD_PARAMS and THRESHOLD_PARAMS[setting][1] == "threshold":
        rearm = _SENSOR_PREFIX[THRESHOLD_PARAMS[setting][0]] + "_rearm"
        r = getattr(base, rearm)
        if r != "threshold" and (r == getattr(base, setting) or r > value):
            change[rearm] = value
    return base.replace(**change)


def plan_sweep(setting, values, metric=None, settings=None, method=None) -> Plan:
    """Check the request and decide how to compute it (see the module docstring)."""
    check_setting(setting)
    metric = metric or default_metric(setting)
    if metric not in ev.METRICS:
        raise SimsError(f"unknown metric {metric!r}; choose one of {', '.join(ev.METRICS)}")
    if method is not None and method not in METHODS:
        raise SimsError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")
    values = np.asarray(values, dtype=np.float64).reshape(-1)
    if len(values) == 0:
        raise SimsError("a sweep needs at least one value")
    if not np.all(np.isfinite(values)):
        raise SimsError(f"sweep of {setting}: every value must be a finite number")
    base = settings or Settings()
    notes = []
    sel = {}
    if setting in THRESHOLD_PARAMS:
        sensor = THRESHOLD_PARAMS[setting][0]
        if sensor is not None and base.step_sensor != sensor:
            sel["step_sensor"] = sensor
        if base.step_method != "threshold" and sensor is not None:
            sel["step_method"] = "threshold"
        if base.step_calibration != "fixed":      # the swept level is the one used
            sel["step_calibration"] = "fixed"
    elif setting == "zc_window_s" and base.step_method != "zero_crossing":
        sel["step_method"] = "zero_crossing"
    elif setting == "leg_length_m" and base.stride_mode != "swing":
        sel["stride_mode"] = "swing"
        if base.step_sensor != "legs":
            sel["step_sensor"] = "legs"
    elif setting in ("still_rate_dps", "still_acc_g", "still_min_s") and base.gyro_bias != "auto":
        sel["gyro_bias"] = "auto"
    if sel:
        base = base.replace(**sel)
        notes.append(f"sweeping {setting} uses " + ", ".join(f"{k}={v}" for k, v in sel.items()))
    if method is None:
        method = CALIBRATION_METHOD.get(setting, base.method)
        if setting in CALIBRATION_METHOD and method != base.method:
            notes.append(f"{setting} is evaluated with the {method} heading (the method it "
                         "tunes); give a method to choose another")
    try:
        per_value = [settings_for(base, setting, v) for v in values.tolist()]
    except SimsError as e:
        raise SimsError(f"sweep of {setting}: {e}") from None
    StepDetector(per_value[0])          # refuses impossible step settings early

    if setting in STEP_SETTINGS:
        if metric in ev.STEP_METRICS and setting in ("stride_m", "leg_length_m"):
            path = "constant"
        elif metric in ev.DISTANCE_METRICS:
            path = "loop:steps"
        elif metric in ("turn_error_deg", "stability_deg", "straight_heading_error_deg"):
            path = "constant"
        elif setting in THRESHOLD_PARAMS and metric in ev.STEP_METRICS and \
                base.step_method == "threshold":
            path = "kernel:steps"
        else:
            path = "loop:steps"
    elif setting in HEADING_SETTINGS:
        if metric in ev.STEP_METRICS or metric == "path_length" or setting not in USES[method]:
            path = "constant"
        else:
            path = "kernel:heading"
    else:
        path = "loop:process"
    if path == "constant":
        notes.append(f"{setting} does not change {metric} "
                     f"(method {method}, step sensor {base.step_sensor}); computed once")
    return Plan(setting, metric, method, values, base, per_value, path, notes)


# --- step kernel ---------------------------------------------------------------------------

@kernel
def _threshold_counts(x, t, offset, thr, rearm, gap, counts):
    """For every parameter set j, the steps `steps._threshold` and the hold-off find in
    x − offset[j] (a non-finite sample counts as 0), added to counts[j]. One pass over x.

    The detector fires when the signal rises above thr[j] while armed and re-arms below
    rearm[j]; a detection less than gap[j] s after the last kept one is dropped (gap ≤ 0:
    none is)."""
    nv = len(thr)
    armed = np.ones(nv, dtype=np.bool_)
    last = np.full(nv, -np.inf)
    for i in range(len(x)):
        xi = x[i]
        ti = t[i]
        for j in range(nv):
            v = xi - offset[j]
            if not math.isfinite(v):
                v = 0.0
            if armed[j]:
                if v > thr[j]:
                    armed[j] = False
                    if gap[j] <= 0.0 or ti - last[j] >= gap[j]:
                        counts[j] += 1
                        last[j] = ti
            elif v < rearm[j]:
                armed[j] = True


def threshold_counts(walk, per_value: list) -> np.ndarray:
    """Step counts of the threshold detector for each Settings of `per_value` (all with the
    same step sensor and step_method=threshold), in one pass over each signal."""
    s0 = per_value[0]
    counts = np.zeros(len(per_value), dtype=np.int64)
    if len(walk) == 0:
        return counts
    t = np.ascontiguousarray(walk.t_s, dtype=np.float64)
    gap = np.array([s.min_step_interval_s for s in per_value], dtype=np.float64)
    p = _SENSOR_PREFIX[s0.step_sensor]
    thr = np.array([getattr(s, p + "_threshold") for s in per_value], dtype=np.float64)
    rearm = np.array([s.rearm(p) for s in per_value], dtype=np.float64)
    if s0.step_sensor == "legs":
        offset = np.array([s.leg_rest for s in per_value], dtype=np.float64)
        signals = [walk.records[f].astype(np.float64) for f in ("left_leg_gyro",
                                                                "right_leg_gyro")]
    else:
        from ..processing.steps import _signals, edge_sign
        offset = np.zeros(len(per_value))
        k = edge_sign(s0)        # acc_z's falls are rises of the signal as read
        thr, rearm = k * thr, k * rearm
        signals = [np.ascontiguousarray(x) for _, x, _, _ in _signals(walk.records, s0)]
    for x in signals:
        _threshold_counts(x, t, offset, thr, rearm, gap, counts)
    return counts


# --- heading per value ---------------------------------------------------------------------

def heading_table(walk, plan: Plan) -> np.ndarray:
    """(values, records): the heading by plan.method for each value of plan.setting.

    The inputs are prepared once (`heading.prepare`); the heading module's compiled kernel
    for the method then runs once per value on them, so each row is what `heading_series`
    gives with that value. (The loop over values stays in Python on purpose: a compiled
    driver calling the heading kernels would be cached by numba without noticing when those
    kernels change; the per-value call costs microseconds against the kernel's pass.)"""
    from ..processing import heading as hd
    from ..processing.heading import filters as hf
    from ..processing.heading.compass import unwrap_kernel

    method, setting, sv = plan.method, plan.setting, plan.per_value
    n = len(walk)
    out = np.empty((len(sv), n))
    p = hd.prepare(walk, plan.base)
    if method == "compass2d":
        if p.cal is None:
            mx, my = walk.field("mag_x"), walk.field("mag_y")
        else:
            mx, my = p.mag_cal[:, 0], p.mag_cal[:, 1]
        with np.errstate(invalid="ignore"):
            raw = np.degrees(np.arctan2(np.asarray(my, np.float64), np.asarray(mx, np.float64)))
        for j, s in enumerate(sv):
            h2d = np.ascontiguousarray(hd.wrap360(raw + float(s.declination)))
            unwrap_kernel(h2d, hf.new_state(method), out[j])
    elif method == "compass":
        for j in range(len(sv)):
            unwrap_kernel(p.compass, hf.new_state(method), out[j])
    else:
        c, dt = p.compass, p.dt
        gyro = np.ascontiguousarray(walk.records["gyro_rate"], dtype=np.float64)
        if setting in _BIAS:
            biases = [float(hd.effective_gyro_bias(walk, s)) for s in sv]
        else:
            biases = [float(p.bias)] * len(sv)
        w, prev = None, None
        for j, s in enumerate(sv):
            if biases[j] != prev:
                w = gyro + biases[j]
                prev = biases[j]
            st = hf.new_state(method)
            if method == "gyro":
                hf.gyro_kernel(c, w, dt, st, out[j])
            elif method == "complementary":
                hf.complementary_kernel(c, w, dt, float(s.comp_z), st, out[j])
            elif method == "kalman":
                hf.kalman_kernel(c, w, dt, float(s.kalman_q_yaw), float(s.kalman_q_rate),
                                 float(s.kalman_r_compass), float(s.kalman_r_gyro), st, out[j])
            elif method == "toggle":
                hf.toggle_kernel(c, w, dt, float(s.toggle_t), s.toggle_reading == "change",
                                 st, out[j])
            elif method == "compensating":
                hf.compensating_kernel(c, w, dt, p.anorm, p.mnorm, float(s.comp_field),
                                       float(s.comp_c), st, out[j])
            elif method == "adaptive":
                from ..processing.heading.adaptive import gate_field, whole_walk
                out[j] = whole_walk(c, w, dt, p.anorm, *gate_field(p, s), p.gangle, s, p.t_s)
            else:
                raise SimsError(f"unknown heading method {method!r}")
    for j in range(len(sv)):
        if n and not np.isfinite(out[j, -1]):
            what = "magnetometer reading" if method == "compass2d" else "compass heading"
            raise SimsError(f"{walk.source}: no record has a usable {what}; cannot give a "
                            f"{method} heading")
        hd.fill_leading(out[j])
    return out


# --- metrics of one walk for all values ----------------------------------------------------

def _heading_metric(metric, walk, steps, H, ref) -> np.ndarray:
    """The metric for each row of H (values, records)."""
    v = H.shape[0]
    if metric in ev.ROUTE_METRICS:
        err, pct, length = ev.closure_table(walk, steps, H)
        return {"loop_closure_error": err, "loop_closure_percent": pct,
                "path_length": np.full(v, length)}[metric]
    if metric == "turn_error_deg":
        if not ref.has_turns or not len(ref.turn_begin) or not len(walk):
            return np.full(v, np.nan)
        return ev.turn_table(walk.t_s, H, ref)[1].mean(axis=-1)
    if metric == "stability_deg":
        if not ref.has_straights or not len(ref.straight_begin) or not len(walk):
            return np.full(v, np.nan)
        sd = ev.stability_table(walk.t_s, H, ref)[0]
        ok = np.isfinite(sd).any(axis=-1)
        with _quiet():
            return np.where(ok, np.nanmean(np.where(np.isfinite(sd), sd, np.nan), axis=-1),
                            np.nan)
    if metric == "straight_heading_error_deg":
        if not ref.has_straights or not len(ref.straight_begin) or not len(walk):
            return np.full(v, np.nan)
        mean = ev.stability_table(walk.t_s, H, ref)[1]
        off = np.abs(ev._wrap180(mean - ref.straight_deg))
        ok = np.isfinite(off)
        with _quiet():
            return np.where(ok.any(axis=-1), np.nanmean(np.where(ok, off, np.nan), axis=-1),
                            np.nan)
    raise SimsError(f"metric {metric} is not a heading metric")


def _step_metric(metric, counts, ref):
    """(|metric|, signed metric) for step counts (values,) against the reference."""
    counts = np.asarray(counts, dtype=np.float64)
    if ref is None or ref.steps is None:
        nan = np.full(len(counts), np.nan)
        return nan, nan
    err = counts - ref.steps
    if metric == "step_error_percent":
        err = 100.0 * err / ref.steps if ref.steps else np.full(len(counts), np.nan)
    return np.abs(err), err


def _walk_row(case: Case, plan: Plan):
    """(row, signed row or None, notes) of one walk."""
    from ..processing import heading as hd
    from ..processing.pipeline import process

    walk, metric, sv = case.walk, plan.metric, plan.per_value
    notes = []
    ref = None
    if case.annotations is not None:
        ref = ev.prepare_reference(case.annotations, walk.t_s)
        notes.extend(ref.notes)
    if metric in ev.REFERENCE_METRICS and ref is None:
        raise SimsError(f"{case.name}: no reference annotations, which {metric} needs")
    if metric in ev.DISTANCE_METRICS:
        if case.distance_m is None:
            raise SimsError(f"{case.name}: no {ev.DISTANCE_FILE} (the distance walked, in "
                            f"metres), which {metric} needs")
        sub = Plan(plan.setting, "path_length", plan.method, plan.values, plan.base,
                   plan.per_value, plan.path, plan.notes)
        length, _, notes = _walk_row(case, sub)
        signed = 100.0 * (length - case.distance_m) / case.distance_m
        return np.abs(signed), signed, notes
    signed = None
    path = plan.path
    if path == "constant":
        if metric in ev.STEP_METRICS:
            row, signed = _step_metric(metric, [len(detect_steps(walk, sv[0]))], ref)
        else:
            p = process(walk, sv[0], plan.method)
            row = _heading_metric(metric, walk, p.steps, p.heading[None, :], ref)
        row = np.repeat(row, len(sv))
        signed = None if signed is None else np.repeat(signed, len(sv))
    elif path == "kernel:steps":
        row, signed = _step_metric(metric, threshold_counts(walk, sv), ref)
    elif path == "loop:steps":
        steps = [detect_steps(walk, s) for s in sv]
        if metric in ev.STEP_METRICS:
            row, signed = _step_metric(metric, [len(s) for s in steps], ref)
        else:
            h = hd.heading_series(walk, plan.base, plan.method)[None, :]
            row = np.array([_heading_metric(metric, walk, s, h, ref)[0] for s in steps])
    elif path == "kernel:heading":
        steps = detect_steps(walk, plan.base)
        row = _heading_metric(metric, walk, steps, heading_table(walk, plan), ref)
    else:  # loop:process
        row = np.empty(len(sv))
        for j, s in enumerate(sv):
            p = process(walk, s, plan.method)
            if metric in ev.STEP_METRICS:
                r, sg = _step_metric(metric, [len(p.steps)], ref)
                row[j] = r[0]
                signed = np.empty(len(sv)) if signed is None else signed
                signed[j] = sg[0]
            else:
                row[j] = _heading_metric(metric, walk, p.steps, p.heading[None, :], ref)[0]
    return np.asarray(row, dtype=np.float64), signed, notes


def sweep(walks, setting: str, values, metric: str | None = None,
          settings: Settings | None = None, method: str | None = None,
          progress=None, on_error=None) -> SweepResult:
    """The metric of every walk for every value of one setting.

    walks: walk folders (walk.dat and, for reference metrics, reference.txt), `Case`s, or
    `Walk`s (route metrics only). metric: one of `evaluation.METRICS` (default: step_error
    for step-detector settings, loop_closure_percent otherwise). settings: the base settings
    the values replace into (default: the thesis's). method: the heading method (default:
    the one the setting tunes, else settings.method). progress(i, n, name): after each walk.
    on_error(name, error): when given, a walk whose processing raises SimsError is reported
    to it and left out (SimsError if none remains); otherwise the error propagates.
    """
    plan = plan_sweep(setting, values, metric, settings, method)
    cases = _cases(walks, plan.metric in ev.REFERENCE_METRICS)
    if not cases:
        raise SimsError("a sweep needs at least one walk")
    if len(cases) * len(plan.values) > 20:
        if not _jit.aot_ready():   # compiled ahead of time: nothing to load
            _jit.activate()  # many small runs: worth the compiled kernels' one-off load
    rows, signed_rows, notes, used = [], [], list(plan.notes), []
    for i, case in enumerate(cases):
        try:
            row, signed, n = _walk_row(case, plan)
        except SimsError as e:
            if on_error is None:
                raise
            on_error(case.name, e)
            continue
        used.append(case)
        rows.append(row)
        signed_rows.append(signed)
        notes.extend(n)
        if progress:
            progress(i + 1, len(cases), case.name)
    if not rows:
        raise SimsError("no walk could be processed")
    cases = used
    per_walk = np.vstack(rows)
    signed = (np.vstack(signed_rows) if plan.metric in ev.STEP_METRICS + ev.DISTANCE_METRICS
              and all(s is not None for s in signed_rows) else None)
    missing = [c.name for c, r in zip(cases, rows) if not np.isfinite(r).any()]
    if missing:
        notes.append(f"{plan.metric} is undefined for {len(missing)} walk(s) "
                     f"({', '.join(missing[:5])}{'…' if len(missing) > 5 else ''}): "
                     f"left out of the mean")
    return SweepResult(plan.setting, plan.metric, plan.method, plan.values,
                       [c.name for c in cases], per_walk, plan.path, signed, plan.base, notes)
