"""Evaluation against reference annotations and the paired comparisons of methods."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy import stats

from sims_core.analysis import evaluation as ev
from sims_core.errors import SimsError
from sims_core.formats.elan import Annotations
from sims_core.processing.pipeline import Processed, process
from sims_core.processing.route import build_route
from sims_core.settings import METHODS, Settings
from sims_core.processing.steps import Steps, detect_steps
from sims_core.processing.walk import Walk
from tests.conftest import make_records, simulate_walks


SEEDS = (301, 302, 303, 304, 305, 306)


# --- fixtures -----------------------------------------------------------------------------

@pytest.fixture(scope="session")
def sim_dirs(tmp_path_factory):
    """Six simulated three-lap walks (no photos) with reference.txt and truth.json."""
    return simulate_walks(tmp_path_factory, "eval_walks", SEEDS)


@pytest.fixture(scope="session")
def one(sim_dirs):
    d = sim_dirs[0]
    return {"dir": d, "walk": Walk.load(d), "ann": ev.load_reference(d),
            "truth": json.loads((d / "truth.json").read_text())}


def synthetic_walk(n=301, period=0.1):
    """A walk of n records exactly `period` s apart (0 .. (n-1)·period s), no snapshots."""
    r = make_records(n, seed=3)
    r["timestamp"] = r["timestamp"][0] + (np.arange(n) * period * 1e7).astype(np.int64)
    r["snapshot"][:] = False
    return Walk(r, "synthetic")


def processed_with(walk, heading, step_idx=()):
    idx = np.asarray(step_idx, dtype=np.int64)
    steps = Steps(idx, walk.t_s[idx], np.zeros(len(idx), np.int64), np.ones(len(idx)))
    return Processed(walk, Settings(), "compass", np.asarray(heading, float), -5.2,
                     build_route(walk, steps, np.asarray(heading, float)), [])


def make_annotations(rows, source="ref.txt"):
    tiers, b, e, v = zip(*rows) if rows else ((), (), (), ())
    return Annotations(list(tiers), list(b), list(e), list(v), source)


# --- the metrics on synthetic headings ----------------------------------------------------

def test_heading_at_interpolates_linearly_and_clamps():
    t = np.array([0.0, 1.0, 2.0, 2.0, 4.0])
    h = np.array([0.0, 10.0, 20.0, 30.0, 50.0])
    got = ev.heading_at(t, h, np.array([-1.0, 0.5, 1.5, 2.0, 3.0, 9.0]))
    assert got.tolist() == [0.0, 5.0, 15.0, 30.0, 40.0, 50.0]
    two = ev.heading_at(t, np.vstack([h, 2 * h]), np.array([0.5, 3.0]))
    assert two.tolist() == [[5.0, 40.0], [10.0, 80.0]]


def test_turn_error_is_the_difference_of_magnitudes():
    w = synthetic_walk()
    t = w.t_s
    # a left turn of 80° between 5 and 6 s, a right turn of 100° between 20 and 21 s
    h = 85.0 - 80.0 * np.clip(t - 5, 0, 1) + 100.0 * np.clip(t - 20, 0, 1)
    a = make_annotations([("Turns", 5.0, 6.0, "-90"), ("Turns", 20.0, 21.0, "90"),
                     ("Turns", 4.9, 6.1, "corner"), ("Steps", 1.0, 1.2, "L")])
    r = ev.evaluate(processed_with(w, h), a)
    assert [round(x["detected_deg"], 9) for x in r["turns"]] == [-80.0, 100.0, -80.0]
    assert [round(x["error_deg"], 9) for x in r["turns"]] == [10.0, 10.0, 10.0]
    assert r["turns"][2]["reference_deg"] == ev.DEFAULT_TURN_DEG   # no number: a corner
    assert r["turn_error_deg"] == pytest.approx(10.0)
    assert r["turn_wrong_direction"] == 0
    # the same turns detected the wrong way round: same magnitudes, counted as wrong
    r2 = ev.evaluate(processed_with(w, 2 * 85.0 - h), a)
    assert r2["turn_error_deg"] == pytest.approx(10.0)
    assert r2["turn_wrong_direction"] == 2


def test_stability_is_the_mean_sd_about_each_straights_own_mean():
    w = synthetic_walk()
    t = w.t_s
    h = np.where(t < 10, 40.0 + 3.0 * np.sin(2 * np.pi * t), 400.0 + 0.5 * (t - 10))
    a = make_annotations([("Straights", 0.0, 9.95, "40"), ("Straights", 12.0, 20.0, "45"),
                     ("Straights", 25.0, 25.05, "45")])     # one record only: left out
    r = ev.evaluate(processed_with(w, h), a)
    in1 = (t >= 0) & (t <= 9.95)
    in2 = (t >= 12) & (t <= 20)
    sd1, sd2 = np.std(h[in1]), np.std(h[in2])
    assert [s["sd_deg"] for s in r["straights"][:2]] == pytest.approx([sd1, sd2], abs=1e-12)
    assert r["straights"][2]["sd_deg"] is None and r["straights"][2]["records"] == 1
    assert r["stability_deg"] == pytest.approx((sd1 + sd2) / 2, abs=1e-12)
    assert sd1 == pytest.approx(3 / math.sqrt(2), rel=0.01)
    # mean of the second straight is 400 + 0.5·6 = 403° = 43° magnetic: 2° off 45
    assert r["straights"][1]["mean_deg"] == pytest.approx(43.0, abs=1e-9)
    assert r["straight_heading_error_deg"] == pytest.approx((abs(
        np.mean(h[in1]) - 40.0) + 2.0) / 2, abs=1e-9)
    assert any("fewer than two records" in n for n in r["notes"])


def test_steps_route_and_missing_tiers():
    w = synthetic_walk()
    h = np.full(len(w), 90.0)
    p = processed_with(w, h, step_idx=[10, 20, 30, 40])
    a = make_annotations([("step", 1.0, 1.2, "L"), ("step", 2.0, 2.2, "R"), ("step", 3.0, 3.2, "L"),
                     ("Step", 3.0, 3.2, "R"), ("Step", 4.0, 4.2, "L"),
                     ("step", 99.0, 99.2, "R")])    # after the recording's 30 s: ignored
    r = ev.evaluate(p, a)
    assert r["reference_steps"] == 5 and r["step_count"] == 4
    assert r["step_error"] == -1 and r["step_error_percent"] == pytest.approx(-20.0)
    assert r["path_length"] == 4.0
    assert r["loop_closure_error"] == pytest.approx(4.0)
    assert r["loop_closure_percent"] == pytest.approx(100.0)
    assert r["turn_error_deg"] is None and r["stability_deg"] is None and r["turns"] == []
    text = " | ".join(r["notes"])
    assert "ignored 1 of 6 Steps" in text and "no Turns tier" in text
    assert "no Straights tier" in text and text.startswith("ref.txt")
    s = ev.evaluate_steps(w, p.steps, a)
    assert (s["step_count"], s["reference_steps"], s["step_error"]) == (4, 5, -1)
    assert s["step_error_percent"] == pytest.approx(-20.0)
    assert any("ignored 1 of 6 Steps" in n for n in s["notes"])
    json.dumps(r)


def test_no_steps_no_steps_tier_and_no_annotations():
    w = synthetic_walk()
    p = processed_with(w, np.zeros(len(w)))
    r = ev.evaluate(p, make_annotations([("Steps", 1.0, 1.2, "L"), ("Steps", 2.0, 2.2, "R")]))
    assert r["step_count"] == 0 and r["step_error"] == -2
    assert r["loop_closure_percent"] is None and r["path_length"] == 0.0
    assert any("loop closure as a percentage is undefined" in n for n in r["notes"])
    r = ev.evaluate(p, make_annotations([]))
    assert r["reference_steps"] is None and r["step_error"] is None
    assert r["step_error_percent"] is None
    assert any("no Steps tier" in n for n in r["notes"])
    r = ev.evaluate(p, make_annotations([("Steps", 1.0, 1.2, "L"), ("Turns", 50, 51, "90")]))
    assert r["turn_error_deg"] is None and r["turns"] == []
    assert any("no Turns annotation inside" in n for n in r["notes"])


def test_evaluate_without_reference():
    w = synthetic_walk()
    r = ev.evaluate(processed_with(w, np.full(len(w), 30.0), step_idx=[5, 9]), None)
    assert r["step_count"] == 2 and r["reference_steps"] is None and r["notes"] == []
    assert r["loop_closure_percent"] == pytest.approx(100.0)


def test_load_reference_folder_without_reference(tmp_path):
    with pytest.raises(SimsError, match="no reference.txt"):
        ev.load_reference(tmp_path)


# --- on simulated walks -------------------------------------------------------------------

def test_reference_matches_truth_and_step_error_small(one):
    truth, w, a = one["truth"], one["walk"], one["ann"]
    p = process(w, Settings(), "gyro")
    r = ev.evaluate(p, a)
    assert r["reference_steps"] == len(truth["steps"])
    assert abs(r["step_error"]) <= 3
    assert r["step_count"] == len(detect_steps(w, Settings()))
    assert len(r["turns"]) == len(truth["turns"]) == 12
    assert len(r["straights"]) == len(truth["straights"])
    assert r["reference_laps"] == 3
    assert r["notes"] == []
    json.dumps(r)


def test_turn_errors_of_the_methods(one):
    w, a = one["walk"], one["ann"]
    bias = one["truth"]["gyro"]["offset_to_apply_dps"]
    gyro = ev.evaluate(process(w, Settings(gyro_bias=bias), "gyro"), a)
    raw = ev.evaluate(process(w, Settings(gyro_bias=0.0), "gyro"), a)
    compass = ev.evaluate(process(w, Settings(), "compass"), a)
    # the corrected gyro follows the corners; the uncorrected one loses bias × duration on
    # every (left) turn, exactly
    assert gyro["turn_error_deg"] < 5.0
    for g, u in zip(gyro["turns"], raw["turns"]):
        dur = u["end_s"] - u["begin_s"]
        assert u["detected_deg"] - g["detected_deg"] == pytest.approx(-bias * dur, abs=1e-6)
    assert raw["turn_error_deg"] > gyro["turn_error_deg"] + 3.0
    # the compass suffers from the walk's accelerations, the interference, its soft iron
    # and its lag (0.15-0.3 s, which the end of a quick turn shows in full), still < 35°
    assert compass["turn_error_deg"] < 35.0
    # and the gyro is the steadier on the straights (thesis §4.8.4)
    assert gyro["stability_deg"] < compass["stability_deg"]


# --- statistics ---------------------------------------------------------------------------

def test_sidak_by_hand():
    # 21 comparisons (7 methods): 1 − 0.99^21 = 1 − e^(21 ln 0.99)
    #                                        = 1 − e^−0.211057 = 0.190272
    assert ev.sidak(0.01, 21) == pytest.approx(0.190272, abs=1e-6)
    assert ev.sidak(0.01, 21) == pytest.approx(1 - 0.99 ** 21, rel=1e-12)
    assert ev.sidak(0.002, 3) == pytest.approx(1 - 0.998 ** 3, rel=1e-12)   # 0.005988...
    assert ev.sidak(0.3, 1) == pytest.approx(0.3, rel=1e-12)
    assert ev.sidak(0.0, 21) == 0.0 and ev.sidak(1.0, 21) == 1.0
    got = ev.sidak(np.array([1e-12, 0.05, np.nan]), 21)
    assert got[0] == pytest.approx(21e-12, rel=1e-9)       # tiny p: m·p, no cancellation
    assert got[1] == pytest.approx(1 - 0.95 ** 21) and np.isnan(got[2])
    with pytest.raises(ValueError):
        ev.sidak(0.1, 0)


def test_paired_tests_equal_scipy():
    rng = np.random.default_rng(5)
    a = rng.normal(10, 2, 12)
    b = a + rng.normal(0.8, 1.0, 12)
    r = ev.paired_tests(a, b)
    t = stats.ttest_rel(a, b)
    w = stats.wilcoxon(a, b)
    assert r["n"] == 12
    assert r["t"] == pytest.approx(t.statistic, rel=1e-12)
    assert r["p_t"] == pytest.approx(t.pvalue, rel=1e-12)
    assert r["wilcoxon_w"] == pytest.approx(w.statistic)
    assert r["p_wilcoxon"] == pytest.approx(w.pvalue, rel=1e-12)
    assert r["mean_difference"] == pytest.approx(np.mean(a - b))
    # a missing value drops its pair
    a2 = a.copy()
    a2[3] = np.nan
    r2 = ev.paired_tests(a2, b)
    keep = np.arange(12) != 3
    assert r2["n"] == 11
    assert r2["p_t"] == pytest.approx(stats.ttest_rel(a[keep], b[keep]).pvalue, rel=1e-12)
    same = ev.paired_tests(a, a)
    assert same["p_t"] == 1.0 and same["p_wilcoxon"] == 1.0
    assert ev.paired_tests([1.0], [2.0])["p_t"] is None


def test_pairwise_adjusts_over_all_pairs():
    rng = np.random.default_rng(9)
    base = rng.normal(10, 1, 8)
    table = {m: base + k * 0.3 + rng.normal(0, 0.2, 8) for k, m in enumerate(METHODS)}
    rows = ev.pairwise(table)
    n = len(METHODS) * (len(METHODS) - 1) // 2          # 28: the thesis's 21 and adaptive's 7
    assert len(rows) == n == 28
    for r in rows:
        p = stats.ttest_rel(table[r["a"]], table[r["b"]]).pvalue
        assert r["p_t_sidak"] == pytest.approx(min(1.0, 1 - (1 - p) ** n), rel=1e-9, abs=1e-15)
        assert r["significant_t"] == (r["p_t_sidak"] < 0.05)


@pytest.fixture(scope="session")
def twenty_dirs(tmp_path_factory):
    """Twenty simulated two-lap walks (no photos)."""
    return simulate_walks(tmp_path_factory, "compare_walks", range(601, 621), laps=2)


def test_compass2d_is_significantly_worse_than_compass(twenty_dirs):
    """The thesis's main finding (§7.6, Figure 77) holds on twenty simulated walks.

    (On six walks it does not reliably: the simulator's 2-D compass is sometimes as good
    as the tilt-compensated one, and Šidák over 28 pairs asks for p < 0.0018.)"""
    seen = []
    r = ev.compare_methods(twenty_dirs,
                           progress=lambda i, n, name: seen.append((i, n, name)))
    assert seen[-1] == (20, 20, "w620")
    assert r["comparisons"] == 28 and len(r["walks"]) == 20
    pair = next(x for x in r["pairwise"] if (x["a"], x["b"]) == ("compass", "compass2d"))
    assert pair["n"] == 20
    assert pair["mean_difference"] < -3.0          # compass − compass2d: 2-D is worse
    assert pair["p_t_sidak"] < 0.001 and pair["significant_t"]
    assert pair["p_wilcoxon_sidak"] < 0.01 and pair["significant_wilcoxon"]
    s = r["summary"]
    assert s["compass2d"]["mean"] > s["compass"]["mean"]
    # compass and the Kalman filter do not differ significantly (as in Figure 77)
    ck = next(x for x in r["pairwise"] if (x["a"], x["b"]) == ("compass", "kalman"))
    assert not ck["significant_t"]
    # per-walk values are those of process()
    w = Walk.load(twenty_dirs[2])
    assert r["per_walk"]["w603"]["kalman"] == pytest.approx(
        process(w, Settings(), "kalman").route.loop_closure_percent, rel=1e-12)
    json.dumps(r)


def test_wilcoxon_cannot_pass_sidak_on_six_walks():
    """Six pairs all one way give the smallest exact two-sided p, 2/2^6 = 0.03125, which
    21 comparisons adjust to 0.49: the signed-rank test needs ten walks or more."""
    a = np.array([10.0, 11.0, 12.0, 13.5, 9.0, 10.5])
    b = a + np.array([5.0, 6.0, 4.5, 7.0, 8.0, 6.5])
    r = ev.pairwise({"x": a, "y": b, **{f"m{k}": a + k for k in range(5)}})
    xy = next(q for q in r if (q["a"], q["b"]) == ("x", "y"))
    assert xy["p_wilcoxon"] == pytest.approx(2 / 2 ** 6)
    assert xy["p_wilcoxon_sidak"] == pytest.approx(1 - (1 - 2 / 64) ** 21)
    assert not xy["significant_wilcoxon"] and xy["significant_t"]


def test_compare_methods_reference_metric_and_errors(sim_dirs, tmp_path):
    r = ev.compare_methods(sim_dirs[:3], metric="turn_error_deg", methods=["gyro", "compass"])
    assert r["comparisons"] == 1
    assert all(r["per_walk"][w]["gyro"] < r["per_walk"][w]["compass"] for w in r["walks"])
    with pytest.raises(SimsError, match="unknown metric"):
        ev.compare_methods(sim_dirs, metric="speed")
    with pytest.raises(SimsError, match="unknown method"):
        ev.compare_methods(sim_dirs, methods=["compass", "sextant"])
    with pytest.raises(SimsError, match="no walk.dat"):
        ev.compare_methods([tmp_path], methods=["compass", "gyro"])
