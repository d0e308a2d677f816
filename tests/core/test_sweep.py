"""Sweeps of a setting over many walks, and the `sims calibrate` glue."""
from __future__ import annotations

import argparse
import json

import numpy as np
import pytest

from sims_core.cli import calibrate as cc
from sims_core.analysis import evaluation as ev
from sims_core import _jit
from sims_core.analysis import sweep as sw
from sims_core.errors import SimsError
from sims_core.processing.heading import heading_series
from sims_core.processing.pipeline import process
from sims_core.settings import Settings
from sims_core.processing.steps import detect_steps
from sims_core.processing.walk import Walk
from tests.conftest import make_records, simulate_walks

SEEDS = (401, 402, 403)


@pytest.fixture(scope="session")
def walk_dirs(tmp_path_factory):
    """Three simulated three-lap walks (no photos), with reference.txt."""
    return simulate_walks(tmp_path_factory, "sweep_walks", SEEDS)


@pytest.fixture(scope="session")
def cases(walk_dirs):
    return [sw.load_case(d, need_reference=True) for d in walk_dirs]


def random_walk(n=3000, seed=1):
    """Noisy records with damaged (NaN) accelerometer samples, as a damaged CSV gives."""
    r = make_records(n, seed=seed)
    rng = np.random.default_rng(seed)
    r["acc_z"][rng.random(n) < 0.01] = np.nan
    return Walk(r, "random")


def per_value_truth(case, plan, metric):
    """The metric by process() for each value: what every sweep path must equal."""
    out = []
    for s in plan.per_value:
        p = process(case.walk, s, plan.method)
        out.append(ev.evaluate(p, case.annotations)[metric])
    return np.array([np.nan if v is None else v for v in out], dtype=float)


# --- the step kernel ----------------------------------------------------------------------

THRESHOLD_SWEEPS = [
    ("leg_threshold", np.arange(1.0, 300.0, 7.0)),
    ("leg_rearm", np.arange(-60.0, 111.0, 10.0)),
    ("leg_rest", np.arange(700.0, 800.0, 3.5)),
    ("accnorm_threshold", np.arange(0.9, 1.4, 0.01)),
    ("accnorm_rearm", np.arange(0.9, 1.06, 0.01)),
    ("accz_threshold", np.arange(-1.3, -0.5, 0.02)),
    ("accz_rearm", np.arange(-1.12, -0.7, 0.02)),     # accz_edge=fall: above the threshold
    ("min_step_interval_s", np.arange(0.0, 1.2, 0.05)),
]


@pytest.mark.parametrize("setting,values", THRESHOLD_SWEEPS, ids=[s for s, _ in THRESHOLD_SWEEPS])
def test_threshold_kernel_counts_equal_detect_steps(cases, setting, values):
    for walk in (cases[0].walk, random_walk()):
        plan = sw.plan_sweep(setting, values, "step_error")
        assert plan.path == "kernel:steps"
        got = sw.threshold_counts(walk, plan.per_value)
        want = [len(detect_steps(walk, s)) for s in plan.per_value]
        assert got.tolist() == want
        assert len(set(want)) > 1, "the sweep should change the count"


@pytest.mark.parametrize("setting,values", [("accz_threshold", np.arange(-1.3, -0.5, 0.02)),
                                            ("accz_rearm", np.arange(-1.3, -0.88, 0.02))])
def test_threshold_kernel_counts_acc_z_rises_as_the_thesis(cases, setting, values):
    """accz_edge=rise (the thesis's): the sweep's kernel counts as the detector does."""
    base = Settings(accz_edge="rise", accz_threshold=-0.88)
    for walk in (cases[0].walk, random_walk()):
        plan = sw.plan_sweep(setting, values, "step_error", settings=base)
        got = sw.threshold_counts(walk, plan.per_value)
        want = [len(detect_steps(walk, s)) for s in plan.per_value]
        assert got.tolist() == want and len(set(want)) > 1


@pytest.mark.skipif(not _jit.HAVE_JIT, reason="numba not available: nothing to compare")
def test_threshold_kernel_python_equals_compiled(cases):
    assert _jit.activate()
    assert not isinstance(sw._threshold_counts, _jit.Kernel)
    walk = cases[1].walk
    x = walk.records["left_leg_gyro"].astype(np.float64)
    thr = np.arange(5.0, 200.0, 5.0)
    args = (x, walk.t_s, np.full(len(thr), 765.0), thr, thr.copy(), np.zeros(len(thr)))
    a = np.zeros(len(thr), np.int64)
    b = np.zeros(len(thr), np.int64)
    sw._threshold_counts(*args, a)
    sw._threshold_counts.py_func(*args, b)
    assert a.tolist() == b.tolist() and a.sum() > 0


def test_rearm_follows_threshold_only_when_equal():
    base = Settings()
    assert sw.settings_for(base, "leg_threshold", 80).rearm("leg") == 80
    equal = Settings(leg_rearm=110.0)
    assert sw.settings_for(equal, "leg_threshold", 80).rearm("leg") == 80
    fixed = Settings(leg_rearm=50.0)
    assert sw.settings_for(fixed, "leg_threshold", 80).rearm("leg") == 50
    assert sw.settings_for(fixed, "leg_threshold", 30).rearm("leg") == 30   # never above
    assert sw.settings_for(base, "accz_threshold", -0.8).rearm("accz") == -0.8


def test_leg_threshold_sweep_shape(walk_dirs):
    """Figures 7-8 on the simulator: the error rises at both extremes and is small at the
    thesis's 110. The simulator's weak steps (55-72 % of a 170-190 count swing) put its
    best plateau below 110, so the best value is searched in 20..110, not at 110."""
    values = np.arange(2.0, 252.0, 4.0)
    r = sw.sweep(walk_dirs, "leg_threshold", values, "step_error")
    assert r.path == "kernel:steps" and r.per_walk.shape == (3, len(values))
    steps = r.per_walk_signed[:, values.tolist().index(110.0)]
    mean = r.mean
    assert 20.0 <= r.best_value <= 110.0
    assert mean[r.best_index] <= 0.5
    assert mean[values.tolist().index(110.0)] <= 2.0
    assert mean[0] > 20.0                 # noise and rest wobble counted as steps
    assert mean[-1] > 40.0                # every swing missed
    assert np.all(np.diff(mean[values >= 150]) >= 0)
    assert np.all(r.per_walk_signed[:, -1] < 0) and np.all(r.per_walk_signed[:, 0] > 0)
    assert np.all(np.abs(steps) <= 3)


def test_step_sweep_selects_the_sensor(walk_dirs):
    r = sw.sweep(walk_dirs[:1], "accnorm_threshold", np.arange(1.0, 1.2, 0.02), "step_error")
    assert r.settings.step_sensor == "accnorm"
    assert any("step_sensor=accnorm" in n for n in r.notes)


# --- heading paths equal process() --------------------------------------------------------

HEADING_SWEEPS = [  # setting, values, metric, method given (None: the sweep's choice), method
    ("gyro_bias", np.arange(-8.0, -2.0, 0.75), "loop_closure_percent", None, "gyro"),
    ("gyro_bias", np.array([-6.0, -5.2, -4.0]), "turn_error_deg", "kalman", "kalman"),
    ("comp_z", np.arange(0.0, 1.01, 0.2), "loop_closure_percent", None, "complementary"),
    ("kalman_q_yaw", np.array([0.0, 1.0, 20.0, 120.0, 900.0]), "stability_deg", None, "kalman"),
    ("kalman_q_rate", np.array([0.0, 4.8, 28.8, 200.0]), "loop_closure_percent", None,
     "kalman"),
    ("kalman_r_compass", np.array([0.5, 2.0, 20.0]), "turn_error_deg", None, "kalman"),
    ("kalman_r_gyro", np.array([0.1, 0.48, 5.0]), "loop_closure_percent", None, "kalman"),
    ("toggle_t", np.arange(0.0, 30.0, 3.0), "loop_closure_percent", None, "toggle"),
    ("comp_c", np.arange(0.0, 1.01, 0.25), "stability_deg", None, "compensating"),
    ("comp_field", np.array([0.3, 0.489, 0.7]), "loop_closure_percent", None, "compensating"),
    ("declination", np.array([-10.0, 0.0, 2.0, 45.0, 179.0]), "straight_heading_error_deg",
     None, "compass2d"),
    ("still_rate_dps", np.array([1.0, 3.0, 10.0]), "loop_closure_percent", None, "gyro"),
    ("adaptive_rest_corr_tau_s", np.array([1.0, 10.0, 60.0]), "loop_closure_percent", None,
     "adaptive"),
    ("adaptive_gap_s", np.array([0.05, 0.1, 1.0]), "turn_error_deg", "adaptive", "adaptive"),
]


@pytest.mark.parametrize("setting,values,metric,given,method", HEADING_SWEEPS,
                         ids=[f"{s}-{m}" for s, _, m, _, _ in HEADING_SWEEPS])
def test_heading_sweep_equals_process(cases, setting, values, metric, given, method):
    r = sw.sweep(cases[:2], setting, values, metric, method=given)
    assert r.path == "kernel:heading" and r.method == method
    plan = sw.plan_sweep(setting, values, metric, method=given)
    for row, case in zip(r.per_walk, cases[:2]):
        want = per_value_truth(case, plan, metric)
        np.testing.assert_allclose(row, want, rtol=0, atol=1e-9)
    assert np.ptp(r.per_walk[0]) > 1e-6, "the sweep should change the metric"


def test_declination_turns_the_route_but_not_its_closure(cases):
    """A declination adds the same angle to every 2-D compass heading: the route rotates,
    so loop closure, turns and stability cannot change (only the absolute heading does)."""
    values = np.array([-10.0, 2.0, 45.0])
    for metric in ("loop_closure_percent", "turn_error_deg", "stability_deg"):
        r = sw.sweep(cases[:1], "declination", values, metric)
        assert r.path == "kernel:heading"
        assert np.ptp(r.per_walk[0]) < 1e-9
    r = sw.sweep(cases[:1], "declination", values, "straight_heading_error_deg")
    assert np.ptp(r.per_walk[0]) > 1.0


def test_heading_table_rows_equal_heading_series(cases):
    walk = cases[0].walk
    for setting, values, metric, given, _ in HEADING_SWEEPS:
        plan = sw.plan_sweep(setting, values, metric, method=given)
        table = sw.heading_table(walk, plan)
        for row, s in zip(table, plan.per_value):
            np.testing.assert_allclose(row, heading_series(walk, s, plan.method), rtol=0,
                                       atol=1e-9)


def test_explicit_method_and_constant_paths(cases):
    r = sw.sweep(cases[:1], "comp_z", [0.1, 0.5], "loop_closure_percent", method="kalman")
    assert r.path == "constant" and r.per_walk[0, 0] == r.per_walk[0, 1]
    assert any("does not change" in n for n in r.notes)
    r = sw.sweep(cases[:1], "toggle_t", [1.0, 5.0], "step_error")
    assert r.path == "constant"
    assert r.per_walk[0, 0] == abs(len(detect_steps(cases[0].walk, Settings()))
                                   - ev.prepare_reference(cases[0].annotations,
                                                          cases[0].walk.t_s).steps)


# --- loops over steps and over process ----------------------------------------------------

LOOP_SWEEPS = [
    ("leg_threshold", np.array([60.0, 110.0, 150.0]), "loop_closure_percent", "loop:steps"),
    ("zc_window_s", np.array([1.0, 4.0, 8.0]), "step_error", "loop:steps"),
    ("stride_m", np.array([0.5, 0.65]), "path_length", "loop:steps"),
    ("leg_length_m", np.array([0.2, 0.3]), "loop_closure_percent", "loop:steps"),
]


@pytest.mark.parametrize("setting,values,metric,path", LOOP_SWEEPS,
                         ids=[s for s, *_ in LOOP_SWEEPS])
def test_loop_sweeps_equal_process(cases, setting, values, metric, path):
    r = sw.sweep(cases[:1], setting, values, metric)
    assert r.path == path
    plan = sw.plan_sweep(setting, values, metric)
    want = per_value_truth(cases[0], plan, metric)
    if metric in ev.STEP_METRICS:
        want = np.abs(want)
    np.testing.assert_allclose(r.per_walk[0], want, rtol=0, atol=1e-9)


def test_process_loop_path_equals_the_fast_paths(cases):
    """The generic path (process() per value, for settings no faster path knows) agrees."""
    for setting, values, metric in (("comp_z", [0.1, 0.5], "loop_closure_percent"),
                                    ("leg_threshold", [90.0, 130.0], "step_error")):
        fast = sw.sweep(cases[:1], setting, values, metric)
        plan = sw.plan_sweep(setting, values, metric)
        plan.path = "loop:process"
        row, signed, _ = sw._walk_row(cases[0], plan)
        np.testing.assert_allclose(row, fast.per_walk[0], rtol=0, atol=1e-9)
        if metric == "step_error":
            assert signed.tolist() == fast.per_walk_signed[0].tolist()


# --- the result ---------------------------------------------------------------------------

def test_result_statistics_and_best_rule():
    per_walk = np.array([[3.0, 1.0, 1.0, 1.0, 2.0, np.nan],
                         [5.0, 1.0, 1.0, 1.0, 0.0, np.nan],
                         [4.0, 1.0, 1.0, 1.0, 1.0, np.nan]])
    r = sw.SweepResult("leg_threshold", "step_error", "kalman", np.arange(6.0) * 10,
                       ["a", "b", "c"], per_walk, "kernel:steps")
    assert r.mean[:5].tolist() == [4.0, 1.0, 1.0, 1.0, 1.0]
    assert r.sd[0] == pytest.approx(1.0)           # sample sd (ddof 1)
    assert r.sd[4] == pytest.approx(1.0) and r.sd[1] == 0.0
    # mean 1 at 10, 20, 30 (sd 0) and 40 (sd 1): lowest sd, then the middle: 20
    assert r.best_value == 20.0
    d = r.to_dict()
    json.dumps(d)
    assert d["best"] == {"value": 20.0, "mean": 1.0, "sd": 0.0}
    assert d["mean"][5] is None and d["n"] == [3, 3, 3, 3, 3, 0]
    assert d["per_walk"]["b"][:2] == [5.0, 1.0]
    one = sw.SweepResult("x", "m", "k", np.array([1.0]), ["a"], np.array([[2.0]]), "p")
    assert one.sd.tolist() == [0.0]


def test_plan_errors():
    with pytest.raises(SimsError, match="did you mean 'leg_threshold'"):
        sw.plan_sweep("leg_treshold", [1.0])
    with pytest.raises(SimsError, match="not numeric"):
        sw.plan_sweep("method", [1.0])
    with pytest.raises(SimsError, match="unknown metric"):
        sw.plan_sweep("leg_threshold", [1.0], "speed")
    with pytest.raises(SimsError, match="out of range"):
        sw.plan_sweep("comp_z", [0.5, 1.5])
    with pytest.raises(SimsError, match="at least one value"):
        sw.plan_sweep("comp_z", [])
    with pytest.raises(SimsError, match="must not exceed"):
        sw.plan_sweep("leg_rearm", [100.0, 120.0])


def test_walk_objects_need_reference_for_reference_metrics(cases):
    with pytest.raises(SimsError, match="no reference annotations"):
        sw.sweep([cases[0].walk], "leg_threshold", [100.0], "step_error")
    r = sw.sweep([cases[0].walk], "gyro_bias", [-5.2], "loop_closure_percent")
    assert r.per_walk.shape == (1, 1)


# --- sims calibrate -----------------------------------------------------------------------

def parse(argv):
    p = argparse.ArgumentParser(prog="sims calibrate")
    cc.add_arguments(p)
    return p.parse_args(argv)


def test_parse_range():
    assert cc.parse_range("50:200:50").tolist() == [50.0, 100.0, 150.0, 200.0]
    assert cc.parse_range("1:1.1:0.02").tolist() == [1.0, 1.02, 1.04, 1.06, 1.08, 1.1]
    assert cc.parse_range("-1.2:-1:0.1").tolist() == [-1.2, -1.1, -1.0]
    assert cc.parse_range("3:3:1").tolist() == [3.0]
    assert cc.parse_range("0:9999:1").size == 10_000
    for text, msg in [("1:2", "START:STOP:STEP"), ("a:2:1", "must be numbers"),
                      ("1:2:0", "STEP must be positive"), ("1:2:-1", "STEP must be positive"),
                      ("3:2:1", "START must not exceed STOP"), ("0:10000:1", "at most 10000"),
                      ("0:inf:1", "finite")]:
        with pytest.raises(SimsError, match=msg):
            cc.parse_range(text)


def test_calibrate_end_to_end(walk_dirs, tmp_path, capsys):
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "walk.dat").write_bytes(b"not a log")
    empty = tmp_path / "empty"
    empty.mkdir()
    out = tmp_path / "sweep.json"
    args = parse([*map(str, walk_dirs), str(bad), str(empty), "--setting", "leg_threshold",
                  "--range", "60:160:20", "--json", str(out)])
    summary = cc.run(args)
    err = capsys.readouterr().err
    assert "skipping bad" in err and "skipping empty" in err and "no walk.dat" in err
    assert "[3/3] w403" in err
    d = json.loads(out.read_text())
    assert d["setting"] == "leg_threshold" and d["metric"] == "step_error"
    assert d["values"] == [60.0, 80.0, 100.0, 120.0, 140.0, 160.0]
    assert sorted(d["per_walk"]) == ["w401", "w402", "w403"]
    assert len(d["mean"]) == len(d["sd"]) == 6
    assert set(d["best"]) == {"value", "mean", "sd"}
    direct = sw.sweep(walk_dirs, "leg_threshold", d["values"], "step_error")
    assert d["mean"] == pytest.approx(direct.mean.tolist())
    assert d["best"]["value"] == direct.best_value
    assert summary["walks"] == 3 and summary["skipped"] == 2 and summary["values"] == 6
    assert summary["best"] == d["best"]
    json.dumps(summary)


def test_calibrate_heading_setting_with_set_and_method(walk_dirs, tmp_path, capsys):
    out = tmp_path / "k.json"
    args = parse([str(walk_dirs[0]), "--setting", "kalman_q_rate", "--range", "0:40:10",
                  "--json", str(out), "--method", "kalman", "--set", "kalman_q_yaw=60",
                  "--metric", "turn_error_deg"])
    summary = cc.run(args)
    d = json.loads(out.read_text())
    assert summary["path"] == "kernel:heading" and d["method"] == "kalman"
    assert d["settings"]["kalman_q_yaw"] == 60.0
    case = sw.load_case(walk_dirs[0], need_reference=True)
    p = process(case.walk, Settings(kalman_q_yaw=60.0, kalman_q_rate=20.0), "kalman")
    assert d["per_walk"]["w401"][2] == pytest.approx(
        ev.evaluate(p, case.annotations)["turn_error_deg"], abs=1e-9)


def test_calibrate_errors(walk_dirs, tmp_path):
    def run(*argv):
        return cc.run(parse([str(walk_dirs[0]), "--json", str(tmp_path / "o.json"), *argv]))

    with pytest.raises(SimsError, match="did you mean 'comp_z'"):
        run("--setting", "comp_zz", "--range", "0:1:0.1")
    with pytest.raises(SimsError, match="not numeric"):
        run("--setting", "step_sensor", "--range", "0:1:0.1")
    with pytest.raises(SimsError, match="STEP must be positive"):
        run("--setting", "comp_z", "--range", "0:1:0")
    with pytest.raises(SimsError, match="out of range"):
        run("--setting", "comp_z", "--range", "0:2:0.5")
    with pytest.raises(SimsError, match="unknown setting"):
        run("--setting", "comp_z", "--range", "0:1:0.5", "--set", "nope=1")
    # no reference for a step metric: said, and with no walk left, an error
    lone = tmp_path / "lone"
    lone.mkdir()
    (lone / "walk.dat").write_bytes((walk_dirs[0] / "walk.dat").read_bytes())
    with pytest.raises(SimsError, match="no walk could be used.*reference.txt"):
        cc.run(parse([str(lone), "--setting", "leg_threshold", "--range", "100:120:10",
                      "--json", str(tmp_path / "o.json")]))
    # ... but a route metric needs none
    s = cc.run(parse([str(lone), "--setting", "gyro_bias", "--range=-6:-4:1",
                      "--json", str(tmp_path / "o.json")]))
    assert s["walks"] == 1 and s["metric"] == "loop_closure_percent" and s["method"] == "gyro"
