"""Issue 13: the toggle filter's two readings, the adaptive method (live equal to batch, the
wrap, the gate, the bias), the swing stride calibrated per walker, walkers that differ."""
from __future__ import annotations

import json

import numpy as np
import pytest

from sims_core.analysis import sweep as sw
from sims_core.processing import heading as H
from sims_core.processing.heading import filters as F
from sims_core.processing.heading.adaptive import (A_BIAS, A_GATE, adaptive_kernel,
                                                   adaptive_params)
from sims_core.processing.pipeline import LiveProcessor, process
from sims_core.processing.walk import Walk
from sims_core.settings import preset
from sims_core.sim import SimOptions, simulate

from .test_heading import synthetic_walk

S = preset("thesis")      # the thesis's base: each test names the method it looks at
#: the adaptive kernel's forward pass alone (what a live filter gives): the tests of its
#: mechanisms look at it; the walk filtered both ways has tests of its own below
FWD = S.replace(adaptive_smooth_s=0.0, adaptive_compass_lag_s=0.0)


@pytest.fixture(scope="module")
def walk(tmp_path_factory):
    d = tmp_path_factory.mktemp("adaptive")
    simulate(d, SimOptions(seed=21, laps=3, photos=False), progress=lambda m: None)
    return Walk.load(d / "walk.dat"), json.loads((d / "truth.json").read_text()), d


def _true(walk, truth):
    p = truth["path"]
    return np.interp(walk.t_s, p["t_s"], np.unwrap(np.array(p["heading"]), period=360))


# --- toggle ----------------------------------------------------------------------------------

def _walking(w, truth):
    """Records between two steps of one bout (steps under 1.5 s apart)."""
    ts = np.array([s["t_s"] for s in truth["steps"]])
    j = np.clip(np.searchsorted(ts, w.t_s), 1, len(ts) - 1)
    return (ts[j] - ts[j - 1] < 1.5) & (w.t_s > ts[0]) & (w.t_s < ts[-1])


def test_toggle_reads_the_rate_by_default_and_the_change_when_asked(walk):
    w, truth, _ = walk
    walking = _walking(w, truth)
    rate = w.field("gyro_rate") - 5.2
    mean = np.r_[0.0, (rate[1:] + rate[:-1]) / 2]
    change = np.r_[0.0, w.dt_s[1:] * (rate[1:] + rate[:-1]) / 2]
    compass = H.heading_series(w, S, "compass")
    for reading, x in (("rate", mean), ("change", change)):
        t = H.heading_series(w, S.replace(toggle_reading=reading), "toggle")
        snap = np.abs(x) > 3
        snap[0] = False
        # the compass exactly where the reading exceeds t, on the estimate's branch
        assert np.allclose(t[snap], np.mod(compass[snap], 360) + 360 * np.round(
            (t[snap] - np.mod(compass[snap], 360)) / 360), atol=1e-9), reading
        if reading == "rate":
            # largely the compass while walking (§7.6's toggle ≈ compass); the walker stands
            # at the photo spots most of the time, where the gyro holds
            assert snap[walking].mean() > 0.6 and snap[~walking].mean() < 0.3
        else:
            assert snap.mean() < 0.1           # hardly ever: the literal reading
    assert np.array_equal(H.heading_series(w, S, "toggle"),
                          H.heading_series(w, S.replace(toggle_reading="rate"), "toggle"))


# --- adaptive --------------------------------------------------------------------------------

@pytest.mark.parametrize("chunks", [[1], [7, 300], [1000]])
def test_adaptive_live_equals_batch(walk, chunks):
    w = walk[0]
    batch = H.heading_series(w, FWD, "adaptive")
    f = H.AdaptiveHeading(FWD)
    out, i, k = [], 0, 0
    while i < len(w):
        n = chunks[k % len(chunks)]
        out.append(f.run(w.records[i:i + n], w.dt_s[i:i + n]))
        i, k = i + n, k + 1
    assert np.array_equal(np.concatenate(out), batch)
    live = LiveProcessor(S, "adaptive")
    for j in range(0, len(w), 500):
        live.feed(w.records[j:j + 500])
    np.testing.assert_array_equal(live.result().heading, process(w, S, "adaptive").heading)


def test_adaptive_beats_compass_and_follows_the_truth(walk):
    w, truth, _ = walk
    true = _true(w, truth)
    rms = {m: float(np.sqrt(np.mean(H.wrap180(H.heading_series(w, S, m) - true) ** 2)))
           for m in ("compass", "adaptive")}
    assert rms["adaptive"] < 0.8 * rms["compass"] and rms["adaptive"] < 8


def test_adaptive_is_wrap_safe():
    # turning back and forth across north: compass 350 .. 10 .. 350
    h = 10 * np.sin(np.linspace(0, 12 * np.pi, 3000)) + 360.0
    syn = synthetic_walk(h, bias=0.0)
    syn.records["acc_z"] = -1.1                 # walking, never at rest
    a = H.heading_series(syn, S.replace(gyro_bias=0.0), "adaptive")
    assert np.max(np.abs(np.diff(a))) < 5
    assert np.max(np.abs(H.wrap180(a - h))) < 1.0
    # a compass that disagrees across the wrap pulls the short way, not 360° round
    syn.records["compass_heading"] = np.mod(h + 4.0, 360)
    b = H.heading_series(syn, S.replace(gyro_bias=0.0, adaptive_tau_s=1.0), "adaptive")
    assert np.max(np.abs(H.wrap180(b - h - 4.0)[-500:])) < 1.0
    assert np.max(np.abs(np.diff(b))) < 5 and np.max(np.abs(H.wrap180(b - h))) < 10


def _gate(walk, settings):
    p = H.prepare(walk, settings)
    st = F.new_state("adaptive")
    gate = np.empty(len(walk))
    o = np.empty(1)
    prm = adaptive_params(settings)
    for k in range(len(walk)):
        adaptive_kernel.py_func(p.compass[k:k + 1], p.rate[k:k + 1], p.dt[k:k + 1],
                                p.anorm[k:k + 1], p.mnorm[k:k + 1], p.sdip[k:k + 1],
                                p.gangle[k:k + 1], prm, st, o)
        gate[k] = st[A_GATE]
    return gate


def test_adaptive_gates_the_compass_off_in_a_disturbance_and_recovers():
    n = 1800                                  # 60 s still, facing 40°
    syn = synthetic_walk(np.full(n, 40.0), bias=0.0)
    r = syn.records
    # from 20 s to 30 s a magnet strengthens the field by 30 % and turns the compass by 30°
    dist = slice(600, 900)
    for f in ("mag_x", "mag_y", "mag_z"):
        r[f][dist] *= 1.3
    r["compass_heading"][dist] = 70.0
    s = S.replace(gyro_bias=0.0, adaptive_tau_s=2.0, adaptive_field_lp_s=0.1)
    a = H.heading_series(syn, s, "adaptive")
    gate = _gate(syn, s)
    assert gate[:580].sum() == 0 and gate[650:900].all() and gate[1000:].sum() == 0
    assert np.max(np.abs(a[dist] - 40.0)) < 2.0          # the gyro held it
    comp = H.heading_series(syn, s.replace(comp_c=1.0), "compensating")
    assert np.max(np.abs(comp[dist] - 40.0)) > 10.0       # Eq. 6.36 only down-weights
    # a departure that lasts adaptive_recover_s while the walker turns becomes the local
    # field (a new building); one the walker stands in never does (VQF's rule: steel at a
    # photo spot is no new field, however long the rest)
    turning = 40.0 + np.where(np.arange(n) >= 600, 20.0 * (np.arange(n) - 600) / 30.0, 0.0)
    for heading, recovers in ((turning, True), (np.full(n, 40.0), False)):
        long = synthetic_walk(heading, bias=0.0)
        for f in ("mag_x", "mag_y", "mag_z"):
            long.records[f][600:] *= 1.5
        g2 = _gate(long, s.replace(adaptive_recover_s=5.0))
        assert g2[650:700].all()
        if recovers:
            assert g2[600 + 5 * 30 + 40:].sum() == 0
        else:
            assert g2[650:].all()


def test_adaptive_holds_the_heading_at_rest_where_steel_turns_the_field():
    """Steel at a photo spot turns the field without changing |m| or the dip: the gate
    cannot see it, the rest's strong correction would follow it; the compass departing
    from its usual disagreement at rest is not followed (Fusion's rejection)."""
    n = 1800                                  # 60 s still, facing 40°
    syn = synthetic_walk(np.full(n, 40.0), bias=0.0)
    syn.records["compass_heading"][600:1200] = 70.0      # |m| and the dip as they were
    s = S.replace(gyro_bias=0.0)
    held = H.heading_series(syn, s, "adaptive")
    followed = H.heading_series(syn, s.replace(adaptive_reject_deg=0.0), "adaptive")
    assert np.max(np.abs(held[600:1200] - 40.0)) < 3.0    # (before the rest is seen again)
    assert np.max(np.abs(followed[600:1200] - 40.0)) > 15.0
    assert _gate(syn, s)[600:1200].sum() == 0             # the gate saw nothing
    # back to the true field: the heading is where it was
    assert abs(held[-1] - 40.0) < 0.5


def _with_chip_angle(walk, heading):
    """The gyro's own integrated angle of `heading` (whole degrees, as the rig stores it)."""
    walk.records["gyro_angle_raw"] = np.mod(-np.rint(heading).astype(np.int64), 360)
    return walk


def _smooth_turn(t, t0, dur, deg):
    u = np.clip((t - t0) / dur, 0.0, 1.0)
    return deg * (3 * u * u - 2 * u * u * u)


def test_adaptive_bridges_a_logging_gap_with_the_gyros_own_angle():
    t = np.arange(0, 20, 1 / 30)
    # a 60° turn at 2 s (the angle shows that it follows the rate), then a 90° turn at 10 s
    # whose fastest 0.4 s falls into a logging gap of the rig
    h = 40.0 + _smooth_turn(t, 2.0, 1.0, 60.0) + _smooth_turn(t, 10.0, 1.0, 90.0)
    keep = ~((t > 10.3) & (t < 10.7))
    full = _with_chip_angle(synthetic_walk(h, bias=0.0), h)
    full.records["acc_z"] = -1.0 - 0.3 * np.sin(2 * np.pi * 2 * t)     # walking: no rest
    syn = Walk(full.records[keep])
    tt = t[keep]
    s = FWD.replace(gyro_bias=0.0)
    after = tt > 11.5
    gyro = H.heading_series(syn, s, "gyro")
    assert np.min(np.abs(gyro[after] - 190.0)) > 5.0       # the trapezoid cut the turn short
    a = H.heading_series(syn, s, "adaptive")
    assert np.max(np.abs(a[after] - 190.0)) < 1.5
    # an angle that does not follow the rate (stuck at 0) is never taken
    syn.records["gyro_angle_raw"] = 0
    stuck = H.heading_series(syn, s, "adaptive")
    soon = (tt > 11.0) & (tt < 11.5)       # before the compass correction moves it on
    assert np.max(np.abs(stuck[soon] - gyro[soon])) < 1.0


def test_adaptive_corrects_more_at_rest_where_the_compass_is_right():
    t = np.arange(0, 80, 1 / 30)
    syn = synthetic_walk(np.full(len(t), 40.0), bias=0.0)
    walking = (t < 20) | (t >= 60)
    # walking, the compass reads 10° high (its tilt error and lag); at rest it is right
    syn.records["compass_heading"] = np.where(walking, 50.0, 40.0)
    syn.records["acc_z"] = np.where(walking, -1.0 - 0.3 * np.sin(2 * np.pi * 2 * t), -1.0)
    a = H.heading_series(syn, FWD.replace(gyro_bias=0.0), "adaptive")
    assert abs(a[np.searchsorted(t, 19.9)] - 50.0) < 0.5   # the running mean at first
    assert abs(a[np.searchsorted(t, 59.9)] - 40.0) < 0.5   # 40 s at rest: the compass there
    # 20 s walking: the slow correction while moving, gamma' = b + e / tau and
    # b' = e / (tau * bias_tau) with e = compass - gamma, pulls it only part of the way
    tau, bias_tau, h = S.adaptive_tau_s, S.adaptive_bias_tau_s, 1 / 30
    g, b = 40.0, 0.0
    for _ in range(int(20 / h)):
        e = 50.0 - g
        g += h * (b + e / tau)
        b += h * e / (tau * bias_tau)
    assert a[-1] == pytest.approx(g, abs=0.5)
    assert a[-1] - 40.0 < 0.6 * 10.0


def test_adaptive_learns_the_bias_from_the_whole_rest_not_its_last_moments():
    # 10 s still, then a slow 90° turn: its first second creeps under adaptive_rest_dps,
    # which the rest detector still counts as rest
    t = np.arange(0, 16, 1 / 30)
    h = 40.0 + _smooth_turn(t, 10.0, 5.0, 90.0)
    syn = synthetic_walk(h, bias=0.0)
    p = H.prepare(syn, S.replace(gyro_bias=0.0))
    st = F.new_state("adaptive")
    out = np.empty(len(t))
    adaptive_kernel(p.compass, p.rate, p.dt, p.anorm, p.mnorm, p.sdip, p.gangle,
                    adaptive_params(S), st, out)
    assert abs(st[A_BIAS]) < 0.1                       # the bias is still 0


def test_the_local_field_follows_the_rigs_own_iron():
    # turning in circles, one turn in 30 s, the rig's soft iron moving |m| by ±7 % with the
    # heading: no disturbance, and the correction must not be gated off
    t = np.arange(0, 120, 1 / 30)
    h = 12.0 * t
    syn = synthetic_walk(h, bias=0.0)
    scale = 1.0 + 0.07 * np.cos(np.radians(h))
    for f in ("mag_x", "mag_y", "mag_z"):
        syn.records[f] *= scale
    syn.records["acc_z"] = -1.0 - 0.3 * np.sin(2 * np.pi * 2 * t)
    s = S.replace(gyro_bias=0.0)
    assert _gate(syn, s)[30 * 30:].mean() == 0.0
    assert _gate(syn, s.replace(adaptive_field_ref_tau_s=0.0))[30 * 30:].mean() > 0.1


def test_adaptive_learns_a_wrong_gyro_bias_at_rest(tmp_path):
    # the walk's gyro reads 2 °/s where the settings expect 5.2: −3.2 °/s left over
    simulate(tmp_path, SimOptions(seed=22, laps=3, photos=False, gyro_bias=2.0,
                                  gyro_bias_spread=0.0), progress=lambda m: None)
    w = Walk.load(tmp_path / "walk.dat")
    truth = json.loads((tmp_path / "truth.json").read_text())
    true = _true(w, truth)
    p = H.prepare(w, S)
    st = F.new_state("adaptive")
    out = np.empty(len(w))
    adaptive_kernel(p.compass, p.rate, p.dt, p.anorm, p.mnorm, p.sdip, p.gangle,
                    adaptive_params(S), st, out)
    learnt = -(p.bias + st[4])                        # the bias the filter ended with
    assert learnt == pytest.approx(truth["gyro"]["bias_end_dps"], abs=0.3)
    gyro = H.heading_series(w, S, "gyro")
    e_g = np.abs(gyro - true)[-300:].mean()          # both unwrapped: the whole drift
    e_a = np.abs(H.wrap180(out - true))[-300:].mean()
    assert e_g > 100 and e_a < 10


# --- strides ---------------------------------------------------------------------------------

def test_swing_stride_calibrated_per_walker(tmp_path):
    dirs = []
    for seed in (31, 32):
        d = tmp_path / f"w{seed}"
        simulate(d, SimOptions(seed=seed, laps=3, photos=False), progress=lambda m: None)
        dirs.append(d)
    best = []
    for d in dirs:
        r = sw.sweep([sw.load_case(d)], "leg_length_m", np.arange(0.15, 0.4, 0.0025))
        assert r.metric == "path_length_error_percent" and r.path == "loop:steps"
        best.append(r.best_value)
        assert r.mean[r.best_index] < 1.5          # within 1.5 % of the distance walked
        walked = float((d / "distance.txt").read_text())
        p = process(Walk.load(d), S.replace(stride_mode="swing", leg_length_m=r.best_value))
        assert p.route.path_length == pytest.approx(walked, rel=0.015)
        # swing strides close the loop better than unit strides (shorter steps at the spots)
        unit = process(Walk.load(d), S, "gyro").route.loop_closure_percent
        swing = process(Walk.load(d), S.replace(stride_mode="swing"), "gyro")
        assert swing.route.loop_closure_percent < 0.5 * unit
    assert abs(best[0] - best[1]) > 0.005               # two walkers, two leg lengths


# --- the simulator's walkers -----------------------------------------------------------------

def test_seeds_differ_in_cadence_stops_and_photo_times(tmp_path):
    t = {}
    for seed in (41, 42):
        simulate(tmp_path / str(seed), SimOptions(seed=seed, laps=3, photos=False),
                 progress=lambda m: None)
        t[seed] = json.loads((tmp_path / str(seed) / "truth.json").read_text())
    steps = {s: np.array([x["t_s"] for x in t[s]["steps"]]) for s in t}
    cadence = {s: 1 / np.median(np.diff(steps[s])) for s in t}
    assert abs(cadence[41] - cadence[42]) > 0.02
    stands = {s: np.array([x["end_s"] - x["begin_s"] for x in t[s]["stops"]]) for s in t}
    assert np.mean(np.abs(stands[41] - stands[42])) > 0.3
    shots = {s: np.array([p["t_s"] for p in t[s]["photos"] if p["kind"] == "walk"]) for s in t}
    # after the best shift of one walk's photo times onto the other's, few fall within 0.5 s
    best = max(np.sum(np.min(np.abs(shots[41][:, None] + off - shots[42][None, :]), axis=1)
                      < 0.5) for off in (shots[42][None, :] - shots[41][:, None]).ravel())
    assert best <= 0.7 * len(shots[41])


def test_adaptive_learns_the_bias_while_walking_when_there_is_no_rest():
    """Walking without a stop for five minutes, the gyro 1 °/s off what the settings say:
    with no rest to learn the bias from, the compass correction's integral learns it while
    walking, and the heading follows the true one instead of lagging by bias × tau."""
    t = np.arange(0, 300, 1 / 30)
    true = 40.0 + 30.0 * np.sin(2 * np.pi * t / 40.0)          # wandering along a corridor
    syn = synthetic_walk(true, bias=0.0)
    syn.records["gyro_rate"] += 1.0                             # the bias the settings miss
    syn.records["acc_z"] = -1.0 - 0.3 * np.sin(2 * np.pi * 2 * t)   # never at rest
    a = H.heading_series(syn, FWD.replace(gyro_bias=0.0), "adaptive")
    late = t > 250
    assert np.max(np.abs(a[late] - true[late])) < 2.5
    err = np.abs(a - true)
    assert err[-1] < 0.5 * err[np.searchsorted(t, 150.0)]       # and still converging
    # a correction that only pulls (no integral) is left 1 °/s × tau behind
    p = H.heading_series(syn, FWD.replace(gyro_bias=0.0, adaptive_bias_tau_s=1e6), "adaptive")
    assert np.mean(p[late] - true[late]) > 0.5 * S.adaptive_tau_s


# --- the walk filtered both ways (adaptive_smooth_s) -----------------------------------------

def test_the_walk_filtered_both_ways_does_not_start_with_the_filters_settling():
    """Steel at the first photo spot: the walker stands 20 s where the compass reads 30° off,
    then walks on facing the same way. Forwards, the filter has learnt nothing yet and
    follows that compass; filtered backwards as well, the start has the rest of the walk
    behind it."""
    n = 30 * 200                               # 200 s facing 40°
    syn = synthetic_walk(np.full(n, 40.0), bias=0.0)
    r = syn.records
    r["compass_heading"][:600] = 70.0          # |m| and the dip as they were
    r["acc_z"][600:] = -1.1                    # walking from 20 s on
    s = S.replace(gyro_bias=0.0)
    forward = H.heading_series(syn, s.replace(adaptive_smooth_s=0.0), "adaptive")
    both = H.heading_series(syn, s, "adaptive")
    assert np.max(np.abs(forward[:600] - 40.0)) > 20.0     # it took the steel's compass
    assert np.max(np.abs(both[:600] - 40.0)) < 0.3 * np.max(np.abs(forward[:600] - 40.0))
    # what the forward pass made of it later (a bias learnt from that error, then unlearnt)
    # is halved by the average: the error's rms over the walk falls by more than half
    rms = [float(np.sqrt(np.mean((x - 40.0) ** 2))) for x in (forward, both)]
    assert rms[1] < 0.5 * rms[0]
    assert abs(both[-1] - 40.0) < 2.0
    assert np.max(np.abs(np.diff(both))) < 0.5              # no step where they meet


def test_the_backward_pass_is_the_kernel_run_in_reversed_time():
    """Filtered backwards alone (the forward pass weighing nothing: its start is the whole
    walk away), a walk the gyro turns through follows the same turns: the rate's sign and
    each record's interval are reversed right."""
    from sims_core.processing.heading.adaptive import smooth
    h = 40.0 + 90.0 * np.clip((np.arange(3000) - 1000) / 300.0, 0.0, 1.0)   # one 90° turn
    syn = synthetic_walk(h, bias=0.0)
    syn.records["acc_z"] = -1.1
    s = S.replace(gyro_bias=0.0)
    p = H.prepare(syn, s)
    st = F.new_state("adaptive")
    fwd = np.empty(len(syn))
    prm = adaptive_params(s)
    adaptive_kernel(p.compass, p.rate, p.dt, p.anorm, p.mnorm, p.sdip, p.gangle, prm, st, fwd)
    both = smooth(p.compass, p.rate, p.dt, p.anorm, p.mnorm, p.sdip, p.gangle, prm, st, fwd,
                  1e9, p.t_s)
    back = 2.0 * both - fwd        # the forward pass weighs ~0 everywhere: both = back / 1
    np.testing.assert_allclose(both, fwd + (back - fwd) / 2.0, atol=1e-9)
    assert np.max(np.abs(H.wrap180(both - h))) < 1.0
    # with smoothing off the forward pass is all
    assert np.array_equal(smooth(p.compass, p.rate, p.dt, p.anorm, p.mnorm, p.sdip, p.gangle,
                                 prm, st, fwd, 0.0, p.t_s), fwd)


def test_live_processing_of_the_walk_filtered_both_ways_equals_process(walk):
    """With a fixed gyro offset the live processor would carry the forward filter along;
    filtered both ways the heading depends on the walk's end, so each result works it out
    again and equals `process` on the records so far."""
    w = walk[0]
    s = S.replace(method="adaptive")
    live = LiveProcessor(s, "adaptive")
    for j in range(0, len(w), 700):
        live.feed(w.records[j:j + 700])
        part = Walk(w.records[:j + 700], w.source)
        np.testing.assert_array_equal(live.result().heading, process(part, s, "adaptive").heading)
    assert not np.array_equal(process(w, s, "adaptive").heading,
                              process(w, s.replace(adaptive_smooth_s=0.0), "adaptive").heading)


def test_the_compass_lag_is_found_from_the_walk_and_taken_out():
    """A compass that trails the heading by 0.25 s (its own averaging) on a walk turning
    one way: the lag is found from how the compass's disagreement with the gyro follows the
    rate, and the heading does not trail by lag × rate in every turn."""
    from sims_core.processing.heading.adaptive import compass_lag
    n, hz, L = 30 * 240, 30.0, 0.25
    t = np.arange(n) / hz
    turning = (np.floor(t / 6.0) % 2) == 1                 # 6 s straight, 6 s turning
    rate = np.where(turning, 15.0, 0.0)                     # °/s, clockwise: laps one way
    h = 40.0 + np.cumsum(rate) / hz
    lagged = np.empty(n)                                    # a first-order lag of L
    lagged[0] = h[0]
    a = (1 / hz) / (L + 1 / hz)
    for k in range(1, n):
        lagged[k] = lagged[k - 1] + a * (h[k] - lagged[k - 1])
    syn = synthetic_walk(h, bias=0.0)
    syn.records["compass_heading"] = np.mod(lagged, 360.0)
    syn.records["acc_z"] = -1.1                             # walking
    p = H.prepare(syn, S.replace(gyro_bias=0.0))
    found = compass_lag(p.compass, p.rate, p.dt)
    assert found == pytest.approx(L, abs=0.03)
    s = S.replace(gyro_bias=0.0, adaptive_smooth_s=0.0)
    err = {lag: float(np.sqrt(np.mean(H.wrap180(H.heading_series(
        syn, s.replace(adaptive_compass_lag_s=lag), "adaptive") - h)[n // 2:] ** 2)))
        for lag in (0.0, "auto")}
    assert err["auto"] < 0.3 * err[0.0]
    # a compass that does not trail: nothing is found, nothing moved
    syn.records["compass_heading"] = np.mod(h, 360.0)
    p = H.prepare(syn, S.replace(gyro_bias=0.0))
    assert compass_lag(p.compass, p.rate, p.dt) < 0.02


# --- the rig's own iron taken out of the gate's field (a whole walk) -------------------------

def test_the_circle_the_horizontal_field_traces_is_found_with_a_disturbance_beside_it():
    from sims_core.processing.heading.adaptive import rig_iron_xy
    rng = np.random.default_rng(4)
    turned = np.linspace(0.0, 3 * 360.0, 6000)           # three turns
    h = np.radians(turned)
    mx = 0.2 * np.cos(h) + 0.085 + rng.normal(0, 0.002, len(h))
    my = -0.2 * np.sin(h) - 0.06 + rng.normal(0, 0.002, len(h))
    mx[1000:1400] += 0.12                                 # a disturbance, 7 % of the walk
    cx, cy = rig_iron_xy(mx, my, turned)
    assert cx == pytest.approx(0.085, abs=0.004) and cy == pytest.approx(-0.06, abs=0.004)
    # a walk that never faced every way (out, a U-turn, back) leaves the circle open
    assert rig_iron_xy(mx[:1500], my[:1500], turned[:1500] * 0.9) is None
    assert rig_iron_xy(mx[:10], my[:10], turned[:10] * 100) is None


def test_the_gate_sees_a_steady_field_with_the_rigs_iron_taken_out():
    """Hard iron on the rig swings the raw |m| by ±9 % as the walker turns; taken out,
    the gate's |m| is steady; the forward pass alone (a live filter's) keeps the raw."""
    from sims_core.processing.heading.adaptive import gate_field
    t = np.arange(0, 120, 1 / 30)
    syn = synthetic_walk(12.0 * t, bias=0.0)            # four turns
    syn.records["mag_x"] += 0.09
    syn.records["mag_y"] -= 0.07
    p = H.prepare(syn, S.replace(gyro_bias=0.0))
    raw = np.asarray(p.mnorm)
    m, sdip = gate_field(p, S)
    assert np.ptp(raw) / np.mean(raw) > 0.15
    assert np.ptp(m) / np.mean(m) < 0.005
    assert np.allclose(m, 0.489, rtol=0.005)
    assert np.allclose(np.degrees(np.arcsin(np.abs(sdip))), 66.0, atol=0.5)
    assert gate_field(p, FWD)[0] is p.mnorm


def test_a_walk_begun_where_the_rigs_iron_weakens_the_field_keeps_the_compass(tmp_path):
    """Seed 117 starts at a photo spot where the rig's iron, at that heading, leaves |m| 12 %
    below what the rest of the lap reads: with the first record's field as the gate's, the
    gate shut at the other spot, whose compass was right, and the heading kept the start's
    +5° for the whole walk (5.7° rms)."""
    simulate(tmp_path, SimOptions(seed=117, laps=10, photos=False), progress=lambda m: None)
    w = Walk.load(tmp_path / "walk.dat")
    truth = json.loads((tmp_path / "truth.json").read_text())
    base = preset("thesis").replace(stride_mode="unit")
    e = (process(w, base, "adaptive").heading - _true(w, truth) + 180.0) % 360.0 - 180.0
    assert float(np.sqrt(np.mean(e * e))) < 3.0
