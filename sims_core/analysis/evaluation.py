"""Accuracy of a processed walk against its reference annotations, and across many walks.

Per walk (SPEC §2.3, thesis §4.6.2, §4.8.2-4.8.4, §7.6), from the ELAN tiers of §1.5:

- `reference_steps`: the number of annotations in the Steps tier (one per step on the video).
- `step_count`: the steps detected in the whole walk; `step_error` = step_count −
  reference_steps (signed: positive counts too many); `step_error_percent` = 100 ×
  step_error / reference_steps (§4.8.1: "how close the step counting results ... are to the
  expected ones").
- `turn_error_deg` (§4.6.2, §4.8.3): for each Turns annotation, the detected turn is the
  change of the unwrapped heading from the annotation's begin to its end (the heading at a
  time is interpolated linearly between the records either side). Its magnitude is compared
  with the reference magnitude, |value| of the annotation (a non-numeric value counts as a
  90° corner, §4.6.2): error = | |detected| − |reference| |. `turn_error_deg` is the mean
  error over the turns; `turn_wrong_direction` counts turns detected with the opposite sign.
- `stability_deg` (§4.6.2, §4.8.4): for each Straights annotation, the standard deviation
  (population, ddof 0) of the unwrapped heading of the records inside it (begin ≤ t ≤ end)
  about the straight's own mean heading; `stability_deg` is the mean over the straights
  that hold at least two records. `straight_heading_error_deg`
  adds the mean |mean heading − annotated heading| (wrapped to ±180°) where the annotation's
  value is a number (the straight's magnetic heading).
- `loop_closure_error`, `loop_closure_percent`, `path_length` (§7.6): from the route, the
  distance of the final viewpoint (or the route's end) from the start, and as a percentage
  of the path length (None when no step was detected: there is no path to close, and a
  sweep must not mistake "no steps" for a perfect loop).

An annotation is used when it lies inside the recording (begin ≥ −ANNOTATION_SLACK_S and end
≤ duration + ANNOTATION_SLACK_S); others are ignored with a note. Tier names are matched
without case, singular or plural ("Turn" finds "Turns"). A missing tier gives None for its
metrics and a note.

Across walks: `compare_methods` computes one metric for every heading method on every walk,
mean ± sd per method and paired tests between every pair of methods (paired t test and
Wilcoxon signed-rank), with Šidák-adjusted p values as in the thesis's SPSS output (§4.8,
Figure 77): p_adj = 1 − (1 − p)^m for m comparisons.

The array forms (`turn_table`, `stability_table`, `closure_table`) take headings of shape
(values, records) so a sweep evaluates many settings at once; `evaluate` runs the same turn
and stability code on one row, and takes the loop closure from the route itself (which
`closure_table` reproduces, one route per row).
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

import numpy as np

from ..errors import SimsError
from .metrics import (DISTANCE_FILE, DISTANCE_METRICS, METRICS, REFERENCE_METRICS,  # noqa: F401
                      ROUTE_METRICS, STEP_METRICS)
from ..formats.elan import Annotations, read_elan
from ..processing.route import group_viewpoints
from ..settings import METHODS, Settings

#: an annotation may start this much before the first record or end this much after the last
ANNOTATION_SLACK_S = 0.5
#: the magnitude of a turn whose annotation carries no number: a table corner (§4.6.2)
DEFAULT_TURN_DEG = 90.0
#: the name of the reference file inside a walk folder (the simulator writes it)
REFERENCE_FILE = "reference.txt"



# --- the reference of one walk ------------------------------------------------------------

@dataclass
class Reference:
    """The annotations of one walk that lie inside its recording, by tier."""

    steps: int | None                 # annotations in the Steps tier (None: no such tier)
    turn_begin: np.ndarray
    turn_end: np.ndarray
    turn_deg: np.ndarray              # signed reference turn; NaN: not a number
    straight_begin: np.ndarray
    straight_end: np.ndarray
    straight_deg: np.ndarray          # annotated heading; NaN: not a number
    laps: int | None
    has_turns: bool
    has_straights: bool
    notes: list = field(default_factory=list)


def load_reference(path) -> Annotations:
    """The ELAN annotations of a walk: `path` is the export itself or a walk folder
    holding `reference.txt`."""
    path = os.fspath(path)
    if os.path.isdir(path):
        candidate = os.path.join(path, REFERENCE_FILE)
        if not os.path.exists(candidate):
            raise SimsError(f"{path}: folder holds no {REFERENCE_FILE}")
        path = candidate
    return read_elan(path)


def prepare_reference(annotations: Annotations, t_s: np.ndarray) -> Reference:
    """Split the annotations by tier and drop those outside the recording [t_s[0], t_s[-1]]."""
    src = annotations.source or "reference"
    t0 = float(t_s[0]) if len(t_s) else 0.0
    t1 = float(t_s[-1]) if len(t_s) else 0.0
    notes = []

    def inside(tier_name):
        a = annotations.tier(tier_name)
        if len(a) == 0:
            return None
        ok = (a.begin_s >= t0 - ANNOTATION_SLACK_S) & (a.end_s <= t1 + ANNOTATION_SLACK_S)
        dropped = int(np.count_nonzero(~ok))
        if dropped:
            notes.append(f"{src}: ignored {dropped} of {len(a)} {tier_name} annotation(s) "
                         f"outside the recording (0 to {t1:.3f} s)")
        return a[np.flatnonzero(ok)]

    steps = inside("Steps")
    turns = inside("Turns")
    straights = inside("Straights")
    laps = inside("Laps")
    for name, a in (("Steps", steps), ("Turns", turns), ("Straights", straights)):
        if a is None:
            notes.append(f"{src}: no {name} tier; its metrics are left out")
    empty = np.zeros(0)
    return Reference(
        steps=None if steps is None else len(steps),
        turn_begin=empty if turns is None else turns.begin_s,
        turn_end=empty if turns is None else turns.end_s,
        turn_deg=empty if turns is None else turns.values_float(),
        straight_begin=empty if straights is None else straights.begin_s,
        straight_end=empty if straights is None else straights.end_s,
        straight_deg=empty if straights is None else straights.values_float(),
        laps=None if laps is None else len(laps),
        has_turns=turns is not None, has_straights=straights is not None, notes=notes)


def as_reference(annotations, t_s) -> Reference:
    """`annotations` as a Reference (an Annotations is prepared against `t_s`; None: no
    reference at all, so only the route's and the step count's metrics)."""
    if annotations is None:
        empty = np.zeros(0)
        return Reference(None, empty, empty, empty, empty, empty, empty, None, False, False)
    if isinstance(annotations, Reference):
        return annotations
    if isinstance(annotations, Annotations):
        return prepare_reference(annotations, t_s)
    raise TypeError("annotations must be Annotations, Reference or None")


# --- metrics on arrays (rows: parameter values) ---------------------------------------------

def heading_at(t_s: np.ndarray, heading: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Heading (…, records) interpolated linearly at `times`; clamped outside the walk.

    Returns (…, len(times)). Records with equal times take the later one's value.
    """
    times = np.asarray(times, dtype=np.float64)
    n = len(t_s)
    if n == 0:
        return np.full(heading.shape[:-1] + times.shape, np.nan)
    if n == 1:
        return np.repeat(heading[..., :1], len(times), axis=-1)
    j = np.clip(np.searchsorted(t_s, times, side="right") - 1, 0, n - 2)
    ta, tb = t_s[j], t_s[j + 1]
    span = tb - ta
    frac = np.where(span > 0, (times - ta) / np.where(span > 0, span, 1.0), 1.0)
    frac = np.clip(frac, 0.0, 1.0)
    ha, hb = heading[..., j], heading[..., j + 1]
    return ha + frac * (hb - ha)


def turn_table(t_s, heading, ref: Reference):
    """Detected turns (…, turns) and their errors | |detected| − |reference| |."""
    heading = np.asarray(heading, dtype=np.float64)
    detected = heading_at(t_s, heading, ref.turn_end) - heading_at(t_s, heading, ref.turn_begin)
    magnitude = np.where(np.isfinite(ref.turn_deg), np.abs(ref.turn_deg), DEFAULT_TURN_DEG)
    return detected, np.abs(np.abs(detected) - magnitude)


def stability_table(t_s, heading, ref: Reference):
    """Per straight: (sd about its mean heading, mean heading, samples), each (…, straights).

    A straight with fewer than two records inside has NaN for both.
    """
    heading = np.asarray(heading, dtype=np.float64)
    m = len(ref.straight_begin)
    shape = heading.shape[:-1] + (m,)
    sd = np.full(shape, np.nan)
    mean = np.full(shape, np.nan)
    lo = np.searchsorted(t_s, ref.straight_begin, side="left")
    hi = np.searchsorted(t_s, ref.straight_end, side="right")
    for k in range(m):
        if hi[k] - lo[k] >= 2:
            seg = heading[..., lo[k]:hi[k]]
            mu = seg.mean(axis=-1)
            mean[..., k] = mu
            sd[..., k] = np.sqrt(np.mean((seg - mu[..., None]) ** 2, axis=-1))
    return sd, mean, hi - lo


def closure_table(walk, steps, heading):
    """(loop_closure_error, loop_closure_percent, path_length) for headings (…, records).

    The same sums as `route.build_route` and `Route.loop_closure_*`, one route per row;
    the percentage is NaN for a path of length 0 (no steps: nothing to close).
    """
    heading = np.asarray(heading, dtype=np.float64)
    length = float(steps.stride.sum())
    lead = heading.shape[:-1]
    if len(steps) == 0:
        return np.zeros(lead), np.full(lead, np.nan), length
    h = np.deg2rad(np.mod(heading[..., steps.idx], 360.0))
    x = np.cumsum(steps.stride * np.sin(h), axis=-1)
    y = np.cumsum(steps.stride * np.cos(h), axis=-1)
    vps = group_viewpoints(walk.snapshot_idx, steps.idx, np.zeros(len(steps)),
                           np.zeros(len(steps)), walk.t_s)
    k = vps[-1].after_step if vps else len(steps) - 1
    if k < 0:
        err = np.zeros(lead)
    else:
        err = np.hypot(x[..., k], y[..., k])
    pct = 100.0 * err / length if length > 0 else np.full(lead, np.nan)
    return err, pct, length


def _wrap180(a):
    return (np.asarray(a) + 180.0) % 360.0 - 180.0


def _num(v):
    """A JSON-ready float (None for NaN or None)."""
    if v is None:
        return None
    v = float(v)
    return v if math.isfinite(v) else None


# --- per walk -----------------------------------------------------------------------------

def step_metrics(step_count: int, reference_steps: int | None) -> dict:
    """step_count, reference_steps, step_error (signed) and step_error_percent."""
    out = {"step_count": int(step_count), "reference_steps": reference_steps,
           "step_error": None, "step_error_percent": None}
    if reference_steps is not None:
        err = int(step_count) - int(reference_steps)
        out["step_error"] = err
        out["step_error_percent"] = (100.0 * err / reference_steps if reference_steps
                                     else None)
    return out


def evaluate_steps(walk, steps, annotations) -> dict:
    """The step metrics of detected `steps` against the Steps tier (no heading needed)."""
    ref = as_reference(annotations, walk.t_s)
    out = step_metrics(len(steps), ref.steps)
    out["notes"] = list(ref.notes)
    return out


def evaluate(processed, annotations) -> dict:
    """Every per-walk metric of the module docstring for one processed walk."""
    walk = processed.walk
    ref = as_reference(annotations, walk.t_s)
    out = step_metrics(len(processed.steps), ref.steps)
    notes = list(ref.notes)
    t = walk.t_s
    h = np.asarray(processed.heading, dtype=np.float64)

    turns = []
    out["turn_error_deg"] = None
    out["turn_wrong_direction"] = None
    if ref.has_turns and len(ref.turn_begin) and len(t):
        detected, err = turn_table(t, h, ref)
        wrong = 0
        for k in range(len(ref.turn_begin)):
            r = ref.turn_deg[k]
            if np.isfinite(r) and r != 0 and np.sign(detected[k]) != np.sign(r):
                wrong += 1
            turns.append({"begin_s": float(ref.turn_begin[k]), "end_s": float(ref.turn_end[k]),
                          "reference_deg": _num(r) if np.isfinite(r) else DEFAULT_TURN_DEG,
                          "detected_deg": float(detected[k]), "error_deg": float(err[k])})
        out["turn_error_deg"] = float(np.mean(err))
        out["turn_wrong_direction"] = wrong
    elif ref.has_turns:
        notes.append(f"{ref_src(annotations)}: no Turns annotation inside the recording")
    out["turns"] = turns

    straights = []
    out["stability_deg"] = None
    out["straight_heading_error_deg"] = None
    if ref.has_straights and len(ref.straight_begin) and len(t):
        sd, mean, n = stability_table(t, h, ref)
        offsets = []
        for k in range(len(ref.straight_begin)):
            a = ref.straight_deg[k]
            off = float(abs(_wrap180(mean[k] - a))) if np.isfinite(a) and np.isfinite(
                mean[k]) else None
            if off is not None:
                offsets.append(off)
            straights.append({"begin_s": float(ref.straight_begin[k]),
                              "end_s": float(ref.straight_end[k]), "records": int(n[k]),
                              "reference_deg": _num(a), "mean_deg": _num(np.mod(mean[k], 360)),
                              "sd_deg": _num(sd[k]), "offset_deg": off})
        short = int(np.count_nonzero(~np.isfinite(sd)))
        if short:
            notes.append(f"{ref_src(annotations)}: {short} Straights annotation(s) hold fewer "
                         "than two records; left out of the stability")
        if np.isfinite(sd).any():
            out["stability_deg"] = float(np.nanmean(sd))
        if offsets:
            out["straight_heading_error_deg"] = float(np.mean(offsets))
    elif ref.has_straights:
        notes.append(f"{ref_src(annotations)}: no Straights annotation inside the recording")
    out["straights"] = straights

    route = processed.route
    out["path_length"] = route.path_length
    out["loop_closure_error"] = route.loop_closure_error
    out["loop_closure_percent"] = route.loop_closure_percent if route.path_length > 0 else None
    if route.path_length <= 0:
        notes.append(f"{walk.source}: no path (no steps detected): loop closure as a "
                     "percentage is undefined")
    out["reference_laps"] = ref.laps
    out["method"] = processed.method
    out["notes"] = notes
    return out


def route_metric(route, metric: str):
    """A metric of ROUTE_METRICS of a route (loop_closure_percent None for no path)."""
    if metric == "loop_closure_percent" and route.path_length <= 0:
        return None
    return _num(getattr(route, metric))


def ref_src(annotations) -> str:
    return getattr(annotations, "source", "") or "reference"


# --- across walks -------------------------------------------------------------------------

def sidak(p, m: int):
    """Šidák-adjusted p value(s) for m comparisons: 1 − (1 − p)^m (at most 1; NaN stays)."""
    p = np.asarray(p, dtype=np.float64)
    if m < 1:
        raise ValueError("sidak: m must be at least 1")
    with np.errstate(divide="ignore", invalid="ignore"):
        adj = -np.expm1(m * np.log1p(-np.clip(p, 0.0, 1.0)))
    adj = np.where(np.isnan(p), np.nan, np.clip(adj, 0.0, 1.0))
    return float(adj) if adj.ndim == 0 else adj


def paired_tests(a, b) -> dict:
    """Paired t test and Wilcoxon signed-rank test of a against b (same walks, same order).

    Pairs where either value is missing (NaN) are left out. With fewer than two pairs the
    p values are None; with every difference zero they are 1 (no evidence of a difference);
    with every difference the same non-zero value the t test's p is 0 (t infinite, given
    as None). The
    Wilcoxon test is scipy's default (zero differences dropped, exact distribution for
    small samples).
    """
    from scipy import stats

    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    ok = np.isfinite(a) & np.isfinite(b)
    a, b = a[ok], b[ok]
    d = a - b
    out = {"n": int(len(d)), "mean_difference": _num(d.mean()) if len(d) else None,
           "t": None, "p_t": None, "wilcoxon_w": None, "p_wilcoxon": None}
    if len(d) < 2:
        return out
    if np.all(d == 0):
        out.update(t=0.0, p_t=1.0, wilcoxon_w=0.0, p_wilcoxon=1.0)
        return out
    if np.ptp(d) <= 1e-12 * max(1.0, float(np.max(np.abs(d)))):
        # the same non-zero difference on every walk: t is infinite (None in JSON), p is 0
        out["p_t"] = 0.0
    else:
        t = stats.ttest_rel(a, b)
        out["t"], out["p_t"] = _num(t.statistic), _num(t.pvalue)
    try:
        w = stats.wilcoxon(a, b)
        out["wilcoxon_w"], out["p_wilcoxon"] = _num(w.statistic), _num(w.pvalue)
    except ValueError:
        pass
    return out


def _summary(values) -> dict:
    v = np.asarray(values, dtype=np.float64)
    v = v[np.isfinite(v)]
    return {"n": int(len(v)), "mean": _num(v.mean()) if len(v) else None,
            "sd": _num(v.std(ddof=1)) if len(v) > 1 else (0.0 if len(v) else None)}


def pairwise(per_method: dict, alpha: float = 0.05) -> list:
    """Paired tests between every pair of methods, Šidák-adjusted over all pairs.

    `per_method`: method → values over the same walks. One row per unordered pair (a, b),
    `mean_difference` = mean(a − b) as SPSS's (I − J).
    """
    names = list(per_method)
    pairs = [(a, b) for i, a in enumerate(names) for b in names[i + 1:]]
    m = len(pairs)
    rows = []
    for a, b in pairs:
        r = {"a": a, "b": b, **paired_tests(per_method[a], per_method[b])}
        for key in ("p_t", "p_wilcoxon"):
            p = r[key]
            adj = sidak(p, m) if p is not None else None
            r[key + "_sidak"] = adj
            r["significant_" + key[2:]] = bool(adj is not None and adj < alpha)
        rows.append(r)
    return rows


def walk_name(path) -> str:
    p = os.path.normpath(os.fspath(path))
    if os.path.basename(p) == "walk.dat":
        p = os.path.dirname(p)
    return os.path.basename(p) or p


def unique_names(paths) -> list:
    """Folder names of the walks, the full path where two share a name."""
    names = [walk_name(p) for p in paths]
    dup = {n for n in names if names.count(n) > 1}
    return [os.fspath(p) if n in dup else n for n, p in zip(names, paths)]


def compare_methods(walk_dirs, settings: Settings = None, metric: str = "loop_closure_percent",
                    methods=METHODS, alpha: float = 0.05, progress=None) -> dict:
    """One metric for each heading method on each walk, and paired tests between methods.

    Steps are detected once per walk (the method changes only the heading). Returns
    `{"metric", "methods", "walks", "per_walk": {walk: {method: value}}, "summary":
    {method: {"n", "mean", "sd"}}, "pairwise": [...], "comparisons", "alpha", "notes"}`;
    a missing value (a walk with no Turns for turn_error_deg) is None and leaves that walk
    out of the pairs it is in. `progress(i, n, name)` is called after each walk.
    """
    from ..processing.pipeline import process
    from ..processing.steps import detect_steps
    from ..processing.walk import Walk

    if metric not in METRICS:
        raise SimsError(f"unknown metric {metric!r}; choose one of {', '.join(METRICS)}")
    methods = list(methods)
    for m in methods:
        if m not in METHODS:
            raise SimsError(f"unknown method {m!r}; choose one of {', '.join(METHODS)}")
    if len(methods) < 2:
        raise SimsError("compare_methods needs at least two methods")
    settings = settings or Settings()
    walk_dirs = list(walk_dirs)
    names = unique_names(walk_dirs)
    per_walk = {}
    notes = []
    for i, (path, name) in enumerate(zip(walk_dirs, names)):
        walk = Walk.load(path)
        ref = None
        if metric in REFERENCE_METRICS:
            ref = prepare_reference(load_reference(reference_path(path)), walk.t_s)
            notes.extend(ref.notes)
        steps = detect_steps(walk, settings)
        row = {}
        for m in methods:
            p = process(walk, settings, m, steps=steps)
            row[m] = _num(evaluate(p, ref)[metric]) if ref is not None else route_metric(
                p.route, metric)
        per_walk[name] = row
        if progress:
            progress(i + 1, len(walk_dirs), name)
    table = {m: np.array([np.nan if per_walk[w][m] is None else per_walk[w][m]
                          for w in names]) for m in methods}
    rows = pairwise(table, alpha)
    return {"metric": metric, "methods": methods, "walks": names, "per_walk": per_walk,
            "summary": {m: _summary(table[m]) for m in methods}, "pairwise": rows,
            "comparisons": len(rows), "alpha": alpha, "notes": notes}


def reference_path(path) -> str:
    """Where the reference of a walk is: reference.txt in its folder (or beside its log)."""
    path = os.fspath(path)
    folder = path if os.path.isdir(path) else (os.path.dirname(path) or ".")
    return os.path.join(folder, REFERENCE_FILE)
