"""Heading methods (SPEC §2.2, thesis §6.3): against truth, reference filters, the wrap, NaNs,
chunking and the compiled/pure-Python equality."""
from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import example, given, settings as hsettings, strategies as st
from scipy.signal import lfilter

from sims_core.processing import heading as H
from sims_core import _jit
from sims_core._jit import HAVE_JIT
from sims_core.errors import SimsError
from sims_core.formats.walklog import TICKS_PER_SECOND, empty_records
from sims_core.processing.heading import filters as F
from sims_core.settings import METHODS, Settings, preset
from sims_core.sim import SimOptions, simulate
from sims_core.processing.walk import Walk

from ..conftest import T0

DEFAULT = preset("thesis")     # the thesis's constants: its −5.2 °/s offset, unit strides
#: ... with the adaptive heading filtered forwards only, as a live filter is
FORWARD = DEFAULT.replace(adaptive_smooth_s=0.0, adaptive_compass_lag_s=0.2)   # its lag


# --- fixtures -----------------------------------------------------------------------------

def _sim(tmp_path_factory, name, **kw):
    out = tmp_path_factory.mktemp(name)
    simulate(out, SimOptions(photos=False, **kw), progress=lambda msg: None)
    walk = Walk.load(out / "walk.dat")
    truth = json.loads((out / "truth.json").read_text())
    p = truth["path"]
    true_heading = np.interp(walk.t_s, p["t_s"], np.unwrap(np.array(p["heading"]), period=360))
    return {"dir": out, "walk": walk, "truth": truth, "true": true_heading}


@pytest.fixture(scope="session")
def sim3(tmp_path_factory):
    """Three laps of the table; the gyro's bias exactly the thesis's (no per-walk spread)."""
    return _sim(tmp_path_factory, "heading3", seed=11, laps=3, gyro_bias_spread=0.0)


@pytest.fixture(scope="session")
def sim1(tmp_path_factory):
    """One lap with a distorted magnetometer and its calibration spin, fitted to a file."""
    d = _sim(tmp_path_factory, "heading1", seed=4, laps=1, calibration_spin=True)
    cal = H.MagCalibration.fit_file(d["dir"] / "mag_calibration.dat")
    cal.to_json(d["dir"] / "cal.json")
    d["settings"] = DEFAULT.replace(mag_calibration=str(d["dir"] / "cal.json"))
    return d


def _damaged(records, pause_at=150, nan_at=None):
    """A copy of `records` with a 5 s pause of the rig before `pause_at` and NaN fields:
    nan_at = {field: [indices]}."""
    r = records.copy()
    r["timestamp"][pause_at:] += 5 * TICKS_PER_SECOND
    for name, idx in (nan_at or {}).items():
        r[name][idx] = np.nan
    return r


@pytest.fixture(scope="session")
def damaged(sim1):
    """sim1's records with a pause and a scattering of NaNs in every field."""
    rec = sim1["walk"].records
    nan_at = {"compass_heading": [40, 151, 300], "gyro_rate": [41, 150, 420],
              "mag_x": [60, 500], "mag_z": [61], "acc_y": [70, 301]}
    return _damaged(rec, nan_at=nan_at)


def synthetic_walk(heading_deg, dt_s=1 / 30, field=0.489, dip=66.0, bias=5.2):
    """A level, still walker whose heading follows `heading_deg` (degrees per record): exact
    compass, gyro rate (+ bias, as the sensor reads it) and magnetometer."""
    h = np.asarray(heading_deg, dtype=np.float64)
    n = len(h)
    r = empty_records(n)
    t = np.arange(n) * dt_s
    r["timestamp"] = T0 + np.rint(t * TICKS_PER_SECOND).astype(np.int64)
    r["compass_heading"] = np.mod(h, 360)
    rate = np.gradient(h, t) if n > 1 else np.zeros(n)
    r["gyro_rate"] = rate + bias
    hz = field * np.cos(np.radians(dip))
    r["mag_x"] = hz * np.cos(np.radians(h))
    r["mag_y"] = hz * np.sin(np.radians(h))
    r["mag_z"] = -field * np.sin(np.radians(dip))
    r["acc_z"] = -1.0
    return Walk(r)


def _rms(e):
    return float(np.sqrt(np.mean(np.square(e))))


# --- against the simulator's truth ----------------------------------------------------------

# RMS / max error bounds (degrees) on the 3-lap walk. The simulated compass carries walking
# tilt errors, soft iron, a 0.15-0.3 s lag and 10 Hz sample-and-hold in turns and an
# interference zone at one corner (±50°); the 2-D compass has the rig's hard iron as well;
# the bias-corrected gyro has none of these, and the adaptive method follows it.
BOUNDS = {"compass": (13, 55), "gyro": (5, 10), "compass2d": (42, 100),
          "complementary": (13, 55), "kalman": (13, 55), "toggle": (13, 55),
          "compensating": (13, 55), "adaptive": (5, 10)}


def test_every_method_follows_the_true_heading(sim3):
    hs = H.all_headings(sim3["walk"], DEFAULT)
    assert set(hs) == set(METHODS)
    errors = {}
    for m, h in hs.items():
        assert h.dtype == np.float64 and h.shape == (len(sim3["walk"]),)
        assert np.all(np.isfinite(h))
        # unwrapped: no 360° jumps (the 2-D compass's hard iron, every rig's since the
        # simulator gives each one, swings it fast where the field's horizontal part is weak)
        assert np.max(np.abs(np.diff(h))) < (150 if m == "compass2d" else 60), m
        ref = sim3["true"] + (DEFAULT.declination if m == "compass2d" else 0.0)
        e = H.wrap180(h - ref)
        errors[m] = _rms(e)
        rms, worst = BOUNDS[m]
        assert errors[m] < rms and np.max(np.abs(e)) < worst, (m, errors[m])
        # three counter-clockwise laps: the unwrapped series turns by about -1080°
        assert abs((h[-1] - h[0]) - (ref[-1] - ref[0])) < 40, m
    assert errors["gyro"] < 0.5 * min(v for k, v in errors.items() if k not in ("gyro",
                                                                                "adaptive"))
    assert errors["adaptive"] < 0.5 * errors["compass"]
    # the fusions that follow the compass are no worse than it
    for m in ("complementary", "kalman", "compensating"):
        assert errors[m] < errors["compass"] + 0.5, m


def test_all_headings_equals_heading_series(sim3):
    hs = H.all_headings(sim3["walk"], DEFAULT)
    for m in METHODS:
        assert np.array_equal(hs[m], H.heading_series(sim3["walk"], DEFAULT, m))
    assert np.array_equal(H.heading_series(sim3["walk"], DEFAULT.replace(method="toggle")),
                          hs["toggle"])


def test_heading_series_of_equals_heading_series_and_names_what_it_cannot(sim3):
    w = sim3["walk"]
    checked = []
    out, errors = H.heading_series_of(w, DEFAULT, ["kalman", "gyro", "nope"],
                                      check=lambda: checked.append(1))
    assert set(out) == {"kalman", "gyro"} and "nope" in errors["nope"]
    for m in out:
        assert np.array_equal(out[m], H.heading_series(w, DEFAULT, m))
    assert len(checked) == 3
    rec = w.records.copy()
    rec["compass_heading"] = np.nan                  # a walk with no compass reading
    from sims_core.processing.walk import Walk
    bad = Walk(rec)
    out, errors = H.heading_series_of(bad, DEFAULT, list(METHODS))
    assert "compass heading" in errors["compass"] and "compass2d" in out
    for m in METHODS:                 # each as the one-method call gives it, or its message
        if m in out:
            assert np.array_equal(out[m], H.heading_series(bad, DEFAULT, m))
        else:
            with pytest.raises(SimsError) as e:
                H.heading_series(bad, DEFAULT, m)
            assert str(e.value) == errors[m]


def test_compass_series_is_the_unwrapped_compass(sim3):
    w = sim3["walk"]
    c = H.heading_series(w, DEFAULT, "compass")
    raw = w.field("compass_heading")
    assert np.allclose(c, np.unwrap(raw, period=360), atol=1e-9)
    assert np.allclose(np.mod(c, 360), raw, atol=1e-9)


def test_gyro_bias_offset_matters_by_far(sim3):
    w, true = sim3["walk"], sim3["true"]
    good = _rms(H.wrap180(H.heading_series(w, DEFAULT, "gyro") - true))
    none = _rms(H.wrap180(H.heading_series(w, DEFAULT.replace(gyro_bias=0.0), "gyro") - true))
    assert good < 5 and none > 10 * good
    # the offset is added: +5.2 doubles the drift instead of removing it
    worse = H.heading_series(w, DEFAULT.replace(gyro_bias=5.2), "gyro")
    span = w.duration_s
    assert (worse[-1] - H.heading_series(w, DEFAULT.replace(gyro_bias=0.0), "gyro")[-1]) \
        == pytest.approx(5.2 * span, rel=0.01)


def test_gyro_is_the_trapezoid_rule(sim3):
    w = sim3["walk"]
    rate = w.field("gyro_rate") - 5.2
    dt = w.dt_s
    inc = np.r_[0.0, dt[1:] * (rate[1:] + rate[:-1]) / 2]
    expect = w.field("compass_heading")[0] + np.cumsum(inc)
    assert np.allclose(H.heading_series(w, DEFAULT, "gyro"), expect, atol=1e-9)


def test_auto_gyro_bias_matches_the_true_bias(sim3):
    s = DEFAULT.replace(gyro_bias="auto")
    est = H.estimate_gyro_bias(sim3["walk"], s)
    assert est.source == "auto" and est.samples > 100 and est.still_s > 5
    assert est.offset_dps == pytest.approx(-sim3["truth"]["gyro"]["bias_mean_dps"], abs=0.3)
    assert H.effective_gyro_bias(sim3["walk"], s) == est.offset_dps
    assert "estimated" in H.gyro_bias_note(sim3["walk"], s)
    assert H.effective_gyro_bias(sim3["walk"], DEFAULT) == -5.2
    assert H.gyro_bias_note(sim3["walk"], DEFAULT) is None
    # heading_series uses it
    assert np.allclose(H.heading_series(sim3["walk"], s, "gyro"),
                       H.heading_series(sim3["walk"], DEFAULT.replace(
                           gyro_bias=float(est)), "gyro"))


def test_auto_gyro_bias_without_still_period_falls_back_and_says_so():
    walk = synthetic_walk(np.linspace(0, 720, 600))            # turning all the time
    walk.records["acc_z"] = -1.3                                # and never at 1 g
    est = H.estimate_gyro_bias(walk, DEFAULT.replace(gyro_bias="auto"))
    assert est.source == "default" and est.offset_dps == -5.2
    assert "no still period" in est.note
    # a still walker: the offset is minus its rate
    still = synthetic_walk(np.full(300, 42.0), bias=3.1)
    est = H.estimate_gyro_bias(still, DEFAULT.replace(gyro_bias="auto"))
    assert est.source == "auto" and est.offset_dps == pytest.approx(-3.1, abs=1e-6)
    # too short to count
    short = DEFAULT.replace(gyro_bias="auto", still_min_s=20)
    assert H.estimate_gyro_bias(still, short).source == "default"


# --- reference implementations -------------------------------------------------------------

def test_complementary_equals_lowpass_plus_highpass_by_lfilter(sim1):
    w = sim1["walk"]
    for z in (0.1, 0.5, 0.93):
        s = DEFAULT.replace(comp_z=z)
        theta = np.unwrap(w.field("compass_heading"), period=360)
        rate = w.field("gyro_rate") - 5.2
        x = np.cumsum(rate * w.dt_s)                           # integrated gyro, x[0] = 0
        lp = lfilter([1 - z], [1, -z], theta, zi=[z * theta[0]])[0]          # Eq. 6.5
        a0 = (1 + z) / 2
        hp = lfilter([a0, -a0], [1, -z], x, zi=[-a0 * x[0]])[0]              # Eq. 6.6
        ours = H.heading_series(w, s, "complementary")
        assert np.max(np.abs(ours - (lp + hp))) < 1e-9, z
        assert ours[0] == theta[0]                              # no start transient


def test_complementary_filter_constant_extremes(sim1):
    w = sim1["walk"]
    theta = np.unwrap(w.field("compass_heading"), period=360)
    rate = w.field("gyro_rate") - 5.2
    # z = 0: the compass itself plus half this sample's gyro increment
    z0 = H.heading_series(w, DEFAULT.replace(comp_z=0.0), "complementary")
    assert np.allclose(z0, theta + 0.5 * rate * w.dt_s, atol=1e-9)
    # z = 1: the low pass freezes at the first reading, the high pass integrates the gyro
    z1 = H.heading_series(w, DEFAULT.replace(comp_z=1.0), "complementary")
    assert np.allclose(z1, theta[0] + np.cumsum(rate * w.dt_s), atol=1e-9)


def test_kalman_equals_filterpy(sim1):
    from filterpy.kalman import KalmanFilter
    w = sim1["walk"]
    s = DEFAULT.replace(kalman_q_yaw=37.0, kalman_q_rate=3.5, kalman_r_compass=4.0,
                        kalman_r_gyro=0.9)
    c = np.unwrap(w.field("compass_heading"), period=360)
    rate = w.field("gyro_rate") - 5.2
    dt = w.dt_s
    kf = KalmanFilter(dim_x=2, dim_z=2)
    kf.x = np.array([[c[0]], [rate[0]]])
    kf.P = np.diag([s.kalman_r_compass, s.kalman_r_gyro])
    kf.H = np.eye(2)
    kf.R = np.diag([s.kalman_r_compass, s.kalman_r_gyro])
    kf.Q = np.diag([s.kalman_q_yaw, s.kalman_q_rate])
    ref = [c[0]]
    for k in range(1, len(c)):
        kf.F = np.array([[1.0, dt[k]], [0.0, 1.0]])
        kf.predict()
        kf.update(np.array([c[k], rate[k]]))
        ref.append(kf.x[0, 0])
    ours = H.heading_series(w, s, "kalman")
    assert np.max(np.abs(ours - np.array(ref))) < 1e-9


def test_kalman_noise_settings_move_it_between_compass_and_gyro(sim3):
    w = sim3["walk"]
    compass = H.heading_series(w, DEFAULT, "compass")
    trust_compass = H.heading_series(w, DEFAULT.replace(kalman_r_compass=1e-6), "kalman")
    assert np.max(np.abs(trust_compass - compass)) < 0.01

    def roughness(h):
        return float(np.sum(np.diff(h, 2) ** 2))
    smooth = [roughness(H.heading_series(w, DEFAULT.replace(kalman_r_compass=r), "kalman"))
              for r in (0.5, 2, 20, 200)]
    assert smooth == sorted(smooth, reverse=True)
    # trusting the gyro model more (small Q) follows the true heading better here
    true = sim3["true"]
    e_default = _rms(H.wrap180(H.heading_series(w, DEFAULT, "kalman") - true))
    e_gyro = _rms(H.wrap180(H.heading_series(
        w, DEFAULT.replace(kalman_q_yaw=0.01, kalman_q_rate=0.5, kalman_r_compass=400),
        "kalman") - true))
    assert e_gyro < e_default


def test_toggle_threshold_extremes(sim3):
    w = sim3["walk"]
    rate = w.field("gyro_rate") - 5.2
    dt = w.dt_s
    alpha = np.r_[0.0, dt[1:] * (rate[1:] + rate[:-1]) / 2]
    compass = H.heading_series(w, DEFAULT, "compass")
    # t = 0: the compass wherever the gyro moved at all (alpha = 0 integrates a zero step)
    t0 = H.heading_series(w, DEFAULT.replace(toggle_t=0.0), "toggle")
    moved = alpha != 0
    assert moved[1:].all()                  # no pause, no exactly cancelling rates here ...
    assert np.array_equal(t0, compass)      # ... so t = 0 is the compass exactly
    # after a pause (dt = 0, alpha = 0) it holds the previous heading for that record
    paused = Walk(_damaged(w.records, pause_at=500))
    tp = H.heading_series(paused, DEFAULT.replace(toggle_t=0.0), "toggle")
    assert tp[500] == tp[499] and np.array_equal(np.delete(tp, 500), np.delete(
        H.heading_series(paused, DEFAULT, "compass"), 500))
    # t = 360: never the compass: gamma_k = gamma_{k-1} + omega_k dt (Eq. 6.32, rectangle)
    rect = compass[0] + np.cumsum(rate * dt)
    t360 = H.heading_series(w, DEFAULT.replace(toggle_t=360.0), "toggle")
    assert np.allclose(t360, rect, atol=1e-9)
    # the default switches to the compass exactly where |alpha| > 3
    t3 = H.heading_series(w, DEFAULT, "toggle")
    snap = np.abs(alpha) > 3
    assert 0 < snap.sum() < 0.2 * len(w)
    assert np.allclose(t3[snap], np.mod(compass[snap], 360) + 360 * np.round(
        (t3[snap] - np.mod(compass[snap], 360)) / 360), atol=1e-9)


def test_compensating_constant_extremes(sim3):
    w = sim3["walk"]
    rect = H.heading_series(w, DEFAULT.replace(toggle_t=360.0), "toggle")
    # c = 0: no weight on the compass: the gyro integrated by Eq. 6.35's omega_k dt
    c0 = H.heading_series(w, DEFAULT.replace(comp_c=0.0), "compensating")
    assert np.array_equal(c0, rect)
    # Eq. 6.35's rectangle rule drifts from the trapezoid rule (Eq. 6.8) where the rig
    # samples slowly (~5 Hz garbage-collection stretches) during turns
    gyro = H.heading_series(w, DEFAULT, "gyro")
    assert 0.5 < np.max(np.abs(c0 - gyro)) < 25.0
    # perfect sensors (|a| = 1 g, |m| = the local field): weight 1, the compass
    syn = synthetic_walk(30 * np.sin(np.linspace(0, 6, 400)) + 120)
    comp = H.heading_series(syn, DEFAULT, "compensating")
    assert np.allclose(comp, H.heading_series(syn, DEFAULT, "compass"), atol=1e-6)
    # a field 30 % off comp_field: weight 0.7 (between the compass and the gyro)
    weak = H.heading_series(syn, DEFAULT.replace(comp_field=0.489 / 0.7), "compensating")
    # accelerating hard (|a| = 2.5 g): weight 0, the gyro
    syn.records["acc_z"] = -2.5
    hard = H.heading_series(syn, DEFAULT, "compensating")
    assert np.array_equal(hard, H.heading_series(syn, DEFAULT.replace(toggle_t=360.0),
                                                 "toggle"))
    assert 1e-5 < np.max(np.abs(weak - comp)) < 0.1 * np.max(np.abs(hard - comp))


def test_compensating_weight_formula():
    # one step from a known state: g = 10 + 20 * 0.1 = 12, compass 352 (= -8 on g's branch)
    f = H.CompensatingHeading(DEFAULT.replace(comp_c=0.9), bias=0.0)
    out = f.run(compass_heading=[10.0, 352.0], gyro_rate=[0.0, 20.0], dt_s=[0.0, 0.1],
                mag_x=[0.489, 0.5], mag_y=[0, 0], mag_z=[0, 0],
                acc_x=[0, 0], acc_y=[0, 0], acc_z=[1.0, 1.05])
    wgt = 0.9 - max(0.05, abs(0.489 - 0.5) / 0.489)
    assert out[0] == 10.0
    assert out[1] == pytest.approx(12 + wgt * (-8 - 12), abs=1e-12)


# --- the wrap ------------------------------------------------------------------------------

def test_north_facing_walker_never_jumps_by_360():
    t = np.arange(900) / 30
    true = 10 * np.sin(2 * np.pi * t / 6)                       # 350° <-> 10°
    walk = synthetic_walk(true)
    hs = H.all_headings(walk, DEFAULT.replace(declination=0.0))
    for m, h in hs.items():
        assert np.max(np.abs(np.diff(h))) < 5, m
        assert np.max(np.abs(h)) < 15, m                        # stays near 0, not near 360
        assert np.max(np.abs(h - true)) < 1.5, m


def test_unwrap_matches_numpy_and_holds_through_nan():
    rng = np.random.default_rng(3)
    a = np.mod(np.cumsum(rng.normal(0, 40, 5000)), 360)
    assert np.allclose(H.unwrap_deg(a), np.unwrap(a, period=360), atol=1e-9)
    b = a.copy()
    b[[0, 1, 17, 18, 400]] = [np.nan, np.inf, np.nan, -np.inf, np.nan]
    u = H.unwrap_deg(b)
    assert np.all(np.isfinite(u))
    assert u[0] == u[1] == u[2] and u[17] == u[18] == u[16] and u[400] == u[399]
    assert np.allclose(H.wrap180([179.0, 180.0, -180.0, 540.0, -541.0]),
                       [179.0, -180.0, -180.0, -180.0, 179.0])


# --- damaged input -------------------------------------------------------------------------

SKIP_FIELDS = {"compass": ["compass_heading"], "gyro": ["gyro_rate"],
               "compass2d": ["mag_x", "mag_z"],
               "complementary": ["compass_heading", "gyro_rate"],
               "kalman": ["compass_heading", "gyro_rate"],
               "toggle": ["compass_heading", "gyro_rate"],
               "compensating": ["compass_heading", "gyro_rate", "mag_z", "acc_x"],
               "adaptive": ["compass_heading", "gyro_rate", "mag_z", "acc_x"]}


@pytest.mark.parametrize("method", METHODS)
def test_nan_record_is_skipped_as_if_it_were_not_there(sim1, method):
    rec = sim1["walk"].records
    bad = np.array([33, 150, 151, 152, 400, 401, 600])          # 150: first after the pause
    fields = SKIP_FIELDS[method]
    nan_at = {f: bad[i::len(fields)] for i, f in enumerate(fields)}
    damaged = Walk(_damaged(rec, nan_at=nan_at))
    removed = Walk(np.delete(_damaged(rec), bad))
    s = sim1["settings"]
    a = H.heading_series(damaged, s, method)
    b = H.heading_series(removed, s, method)
    assert np.all(np.isfinite(a))
    assert np.allclose(np.delete(a, bad), b, atol=1e-9, rtol=0)
    for k in bad:
        assert a[k] == a[k - 1]                                 # held


@pytest.mark.parametrize("method", METHODS)
def test_leading_nan_and_all_nan(method):
    walk = synthetic_walk(np.linspace(100, 130, 90))
    field = "mag_y" if method == "compass2d" else "compass_heading"
    walk.records[field][:5] = np.nan
    h = H.heading_series(walk, DEFAULT, method)
    assert np.all(np.isfinite(h)) and np.all(h[:5] == h[5])
    live = H.HeadingFilter(method, DEFAULT).run_records(walk.records, walk.dt_s)
    forward = H.heading_series(walk, FORWARD, method)       # what a live filter can give
    assert np.all(np.isnan(live[:5])) and np.array_equal(live[5:], forward[5:])
    walk.records[field][:] = np.nan
    with pytest.raises(SimsError, match="no record has a usable"):
        H.heading_series(walk, DEFAULT, method)


@pytest.mark.parametrize("n", [0, 1, 2])
def test_tiny_walks(n):
    walk = synthetic_walk(np.full(n, 200.0))
    hs = H.all_headings(walk, DEFAULT.replace(declination=0.0))
    for m, h in hs.items():
        assert h.shape == (n,) and h.dtype == np.float64
        assert np.allclose(h, 200.0), m


def test_bad_method_and_bad_calibration_file(tmp_path, sim1):
    with pytest.raises(SimsError, match="unknown heading method"):
        H.heading_series(sim1["walk"], DEFAULT, "magic")
    bad = tmp_path / "broken.json"
    bad.write_text("{not json")
    with pytest.raises(SimsError, match="broken.json"):
        H.heading_series(sim1["walk"], DEFAULT.replace(mag_calibration=str(bad)), "compass2d")
    with pytest.raises(SimsError, match="needs mag_x"):
        H.Compass2DHeading(DEFAULT).run(compass_heading=[1.0], dt_s=[0.0])


# --- live == batch -------------------------------------------------------------------------

@hsettings(max_examples=40, deadline=None)
@given(cuts=st.lists(st.integers(0, 1000), max_size=10))
@example(cuts=[249, 250])       # a chunk of one record (the calibrated magnetometer's case)
def test_chunked_live_filters_equal_the_batch_series(damaged, sim1, cuts):
    walk = Walk(damaged)
    n = len(walk)
    edges = sorted({0, n, *[c * n // 1000 for c in cuts]})
    s = sim1["settings"]
    for method in METHODS:
        batch = H.heading_series(walk, s.replace(adaptive_smooth_s=0.0,
                                                 adaptive_compass_lag_s=0.2), method)
        f = H.HeadingFilter(method, s, bias=H.effective_gyro_bias(walk, s))
        parts = [f.run_records(walk.records[a:b], walk.dt_s[a:b])
                 for a, b in zip(edges[:-1], edges[1:])]
        assert np.array_equal(np.concatenate(parts), batch), method


def test_named_filter_classes_and_array_inputs(sim1):
    w, s = sim1["walk"], sim1["settings"]
    classes = {"compass": H.CompassHeading, "gyro": H.GyroHeading,
               "compass2d": H.Compass2DHeading, "complementary": H.ComplementaryHeading,
               "kalman": H.KalmanHeading, "toggle": H.ToggleHeading,
               "compensating": H.CompensatingHeading}
    arrays = {k: w.field(k) for k in F.FIELDS}
    for m, cls in classes.items():
        f = cls(s)
        assert f.method == m and not f.started
        half = len(w) // 2
        first = f.run(dt_s=w.dt_s[:half], **{k: v[:half] for k, v in arrays.items()})
        second = f.run(dt_s=w.dt_s[half:], **{k: v[half:] for k, v in arrays.items()})
        out = np.concatenate([first, second])
        assert f.started
        assert np.array_equal(out, H.heading_series(w, s, m)), m
        f.reset()
        assert not f.started
    auto = H.KalmanHeading(DEFAULT.replace(gyro_bias="auto"))
    assert auto.gyro_bias == -5.2 and "auto" in auto.note
    # run(records, dt_s) positionally is run_records
    f = H.HeadingFilter("toggle", s)
    assert np.array_equal(f.run(w.records, w.dt_s), H.heading_series(w, s, "toggle"))
    with pytest.raises(SimsError, match="walk records"):
        f.run(w.field("compass_heading"), w.dt_s)
    with pytest.raises(SimsError, match="unknown input"):
        f.run(dt_s=w.dt_s, compass=w.field("compass_heading"))
    with pytest.raises(SimsError, match="values for"):
        f.run(dt_s=w.dt_s[:3], compass_heading=w.field("compass_heading"),
              gyro_rate=w.field("gyro_rate"))


def test_bias_result_is_a_float_and_can_be_overridden(sim3):
    w = sim3["walk"]
    b = H.effective_gyro_bias(w, DEFAULT.replace(gyro_bias="auto"))
    assert isinstance(b, float) and b.value == float(b) and b.source == "auto"
    assert b.notes == [] and "estimated from" in b.note and -5.6 < b < -4.8   # no problem
    fixed = H.effective_gyro_bias(w, DEFAULT)
    assert fixed == -5.2 and fixed.source == "setting" and fixed.notes == []
    assert np.array_equal(H.heading_series(w, DEFAULT, "kalman", bias=-1.0),
                          H.heading_series(w, DEFAULT.replace(gyro_bias=-1.0), "kalman"))
    hs = H.all_headings(w, DEFAULT, bias=0.0)
    assert np.array_equal(hs["gyro"], H.heading_series(w, DEFAULT.replace(gyro_bias=0.0),
                                                       "gyro"))


# --- compiled == pure Python ---------------------------------------------------------------

_DIGEST = """
import hashlib, json, sys
from sims_core.processing import heading as H
from sims_core._jit import HAVE_JIT
from sims_core.settings import Settings
from sims_core.processing.walk import Walk
walk = Walk.load(sys.argv[1])
s = Settings(mag_calibration=sys.argv[2], gyro_bias="auto")
out = {m: hashlib.sha256(h.tobytes()).hexdigest() for m, h in H.all_headings(walk, s).items()}
print(json.dumps({"jit": HAVE_JIT, "digests": out}))
"""


@pytest.mark.skipif(not HAVE_JIT, reason="numba not available: nothing to compare")
def test_compiled_and_pure_python_give_identical_headings(sim1):
    args = [str(sim1["dir"] / "walk.dat"), str(sim1["dir"] / "cal.json")]
    env = dict(os.environ, SIMS_NO_JIT="1")
    res = subprocess.run([sys.executable, "-c", _DIGEST, *args], env=env, capture_output=True,
                         text=True, check=True)
    pure = json.loads(res.stdout)
    assert pure["jit"] is False
    s = Settings(mag_calibration=args[1], gyro_bias="auto")
    assert _jit.activate() and _jit.active()  # this process compiled, whatever the size
    here = {m: hashlib.sha256(h.tobytes()).hexdigest()
            for m, h in H.all_headings(sim1["walk"], s).items()}
    assert here == pure["digests"]


@pytest.mark.skipif(not HAVE_JIT, reason="numba not available: nothing to compare")
def test_kernels_py_func_match_compiled(damaged, sim1):
    assert _jit.activate()
    walk = Walk(damaged)
    p = H.prepare(walk, sim1["settings"])
    for kern, args in ((F.gyro_kernel, (p.compass, p.rate, p.dt)),
                       (F.kalman_kernel, (p.compass, p.rate, p.dt, 120.0, 28.8, 2.0, 0.48)),
                       (F.compensating_kernel, (p.compass, p.rate, p.dt, p.anorm, p.mnorm,
                                                0.489, 1.0))):
        a, b = np.empty(len(walk)), np.empty(len(walk))
        assert not isinstance(kern, _jit.Kernel)  # the compiled dispatcher since activate()
        kern(*args, np.zeros(F.STATE_LEN), a)
        kern.py_func(*args, np.zeros(F.STATE_LEN), b)
        assert np.array_equal(a, b)
