"""Step detection: the thesis's detectors on simulated walks, live equals batch."""
import json
import os

import numpy as np
import pytest
from hypothesis import given, settings as hsettings
from hypothesis import strategies as st

from sims_core.errors import SimsError
from sims_core.settings import Settings, preset
from sims_core.processing.steps import (AUTO, AUTO_MOVING_G, AUTO_WEAK, CONFIRM_S, StepDetector,
                                        _threshold, detect_steps)
from sims_core.processing.walk import Walk
from tests.conftest import SAMPLE


#: the thesis's detectors (fixed levels, unit strides); the levels found from the walk,
#: SIMS's default, are tested below
THESIS = preset("thesis")


@pytest.fixture(scope="module")
def sample():
    return Walk.load(SAMPLE), json.load(open(os.path.join(SAMPLE, "truth.json")))


def test_threshold_detector_has_hysteresis():
    x = np.array([0, 5, 12, 15, 9, 12, 3, 0, 11, 2, 11], dtype=float)
    out = np.empty(len(x), dtype=np.int64)
    k, armed = _threshold(x, 10.0, 10.0, True, out)
    assert out[:k].tolist() == [2, 5, 8, 10]
    k, armed = _threshold(x, 10.0, 4.0, True, out)   # re-arm only below 4
    assert out[:k].tolist() == [2, 8, 10] and armed is False


# the single-axis accelerometer is the least reliable (§4.8.2); over the accuracy set it
# counts -3.2 ± 6.2 % (docs/accuracy.md), which on the sample's 180 steps is up to 17
@pytest.mark.parametrize("kw,tol", [({}, 6), ({"step_sensor": "accnorm"}, 8),
                                    ({"step_sensor": "accz"}, 17)])
def test_thesis_thresholds_count_the_true_steps(sample, kw, tol):
    walk, truth = sample
    st_ = detect_steps(walk, THESIS.replace(**kw))
    assert abs(len(st_) - len(truth["steps"])) <= tol
    # each detection lies near a true step
    true_t = np.array([s["t_s"] for s in truth["steps"]])
    nearest = np.min(np.abs(st_.t_s[:, None] - true_t[None, :]), axis=1)
    assert np.median(nearest) < 0.4


def test_a_high_threshold_misses_steps_and_a_low_one_finds_noise(sample):
    walk, truth = sample
    n = len(truth["steps"])
    assert len(detect_steps(walk, THESIS.replace(leg_threshold=400))) < n / 4
    assert len(detect_steps(walk, THESIS.replace(leg_threshold=2))) > n * 1.5


def test_zero_crossing_counts_more_than_it_should_at_rest(sample):
    walk, truth = sample
    zc = detect_steps(walk, THESIS.replace(step_method="zero_crossing"))
    assert len(zc) > len(truth["steps"])  # noise crosses the mean while standing (§4.8.2)


def test_strides(sample):
    walk, truth = sample
    assert set(detect_steps(walk, THESIS).stride) == {1.0}
    metres = THESIS.replace(stride_mode="metres", stride_m=0.7)
    assert set(detect_steps(walk, metres).stride) == {0.7}
    sw = detect_steps(walk, THESIS.replace(stride_mode="swing"))
    true_mean = np.mean([s["stride"] for s in truth["steps"]])
    assert abs(sw.stride.mean() - true_mean) < 0.15 * true_mean
    assert sw.stride.std() > 0.01    # it varies with the swing
    # the swing is the leg gyroscopes': with a torso sensor each step is one unit
    assert set(detect_steps(walk, THESIS.replace(stride_mode="swing",
                                                 step_sensor="accz")).stride) == {1.0}


def test_min_step_interval_drops_double_counts(sample):
    walk, _ = sample
    noisy = THESIS.replace(leg_threshold=3)
    a = detect_steps(walk, noisy)
    b = detect_steps(walk, noisy.replace(min_step_interval_s=0.3))
    assert len(b) < len(a)
    for leg in (0, 1):
        t = b.t_s[b.leg == leg]
        assert (np.diff(t) >= 0.3 - 1e-9).all()


@hsettings(max_examples=25, deadline=None)
@given(cuts=st.lists(st.integers(1, 5000), min_size=1, max_size=8),
       kw=st.sampled_from([{}, {"step_method": "zero_crossing"}, {"stride_mode": "swing"},
                           {"step_sensor": "accnorm"}, {"min_step_interval_s": 0.4}]))
def test_live_detection_equals_batch(sample, cuts, kw):
    walk, _ = sample
    s = THESIS.replace(**kw)
    whole = detect_steps(walk, s)
    d = StepDetector(s)
    bounds = sorted(set([0, len(walk)] + [c for c in cuts if c < len(walk)]))
    for a, b in zip(bounds[:-1], bounds[1:]):
        d.feed(walk.records[a:b], walk.t_s[a:b], walk.dt_s[a:b])
    d.finish()
    live = d.steps(walk.t_s)
    np.testing.assert_array_equal(live.idx, whole.idx)
    np.testing.assert_array_equal(live.stride, whole.stride)
    np.testing.assert_array_equal(live.leg, whole.leg)


def test_no_steps_and_tiny_walks():
    from tests.conftest import make_records
    r = make_records(1)
    # one record: a step for each leg above the threshold (each leg is detected on its
    # own, armed at the start)
    above = sum(float(r[f][0]) - THESIS.leg_rest > THESIS.leg_threshold
                for f in ("left_leg_gyro", "right_leg_gyro"))
    assert len(detect_steps(Walk(r), THESIS)) == above
    for v, want in ((THESIS.leg_rest + THESIS.leg_threshold + 1, 2),
                    (THESIS.leg_rest + THESIS.leg_threshold, 0), (THESIS.leg_rest, 0)):
        r["left_leg_gyro"] = r["right_leg_gyro"] = int(v)
        assert len(detect_steps(Walk(r), THESIS)) == want, v
    r = make_records(50)
    r["left_leg_gyro"] = r["right_leg_gyro"] = 765
    r["acc_x"] = r["acc_y"] = 0
    r["acc_z"] = -1
    for sensor in ("legs", "accnorm", "accz"):
        assert len(detect_steps(Walk(r), THESIS.replace(step_sensor=sensor))) == 0


def test_rearm_follows_the_threshold_unless_set(sample):
    walk, _ = sample
    s = THESIS.replace(leg_threshold=150)
    assert s.rearm("leg") == 150
    assert THESIS.replace(leg_threshold=150, leg_rearm=20).rearm("leg") == 20
    with pytest.raises(SimsError, match="must not exceed"):
        THESIS.replace(leg_threshold=100, leg_rearm=120)
    # a lower re-arm level (more hysteresis) never finds more steps
    assert len(detect_steps(walk, THESIS.replace(leg_rearm=20))) <= \
        len(detect_steps(walk, THESIS))


# --- step_calibration=auto: the levels found from the walk ------------------------------

def _scaled_legs(walk, k):
    """The walk with its leg gyroscopes' swing scaled by k about rest (another walker)."""
    r = walk.records.copy()
    for f in ("left_leg_gyro", "right_leg_gyro"):
        r[f] = np.clip(np.round(765 + (r[f].astype(float) - 765) * k), 0, 1023).astype(r[f].dtype)
    return Walk(r, walk.source)


# swing peaks of about 105-265 counts (the ADC ends 258 above rest)
@pytest.mark.parametrize("k", [0.45, 0.7, 1.0])
def test_auto_levels_follow_the_walker(sample, k):
    """A walker whose swing peaks lie below the fixed 110 counts loses most steps with the
    thesis's levels; the levels found from the walk count the true steps whatever the
    swing's size, and say what they found."""
    walk, truth = sample
    w = _scaled_legs(walk, k)
    n = len(truth["steps"])
    auto = detect_steps(w, Settings(step_calibration="auto"))
    assert abs(len(auto) - n) <= 4
    cal = auto.calibration
    assert cal is not None and [c.leg for c in cal.signals] == [0, 1]
    for c in cal.signals:
        assert c.threshold == pytest.approx(AUTO["legs"][0] * c.peak) and c.rearm < c.threshold
        assert c.weak == pytest.approx(AUTO_WEAK * c.peak) and c.rearm < c.weak < c.threshold
        assert 0.3 < c.period_s < 3.0 and c.hold_off_s == pytest.approx(0.5 * c.period_s)
    if k < 0.5:
        assert len(detect_steps(w, THESIS)) < 0.8 * n
    assert "steps calibrated from the walk" in cal.describe()


def _gait(n_s=40.0, hz=30.0, small_at=(), impact_at=()):
    """Records of both legs swinging 150-count lobes every 1.1 s, with 40-count lobes on
    the left leg at `small_at` (s) and a trunk impact of 0.3 g at `impact_at` (s)."""
    from tests.conftest import make_records
    n = int(n_s * hz)
    r = make_records(n, period_s=1 / hz)
    t = Walk(r).t_s
    legs = [np.zeros(n), np.zeros(n)]
    for leg in (0, 1):
        for start in np.arange(1.0 + 0.55 * leg, 20.0, 1.1):
            i = (t >= start) & (t < start + 0.4)
            legs[leg][i] = 150 * np.sin(np.pi * (t[i] - start) / 0.4)
    for start in small_at:
        i = (t >= start) & (t < start + 0.3)
        legs[0][i] = 40 * np.sin(np.pi * (t[i] - start) / 0.3)
    for leg, f in enumerate(("left_leg_gyro", "right_leg_gyro")):
        r[f] = np.round(765 + legs[leg]).astype(r[f].dtype)
    az = np.full(n, -1.0)
    for k, start in enumerate(np.arange(1.0, 20.0, 0.55)):   # heel strikes while walking
        az[(t >= start + 0.4) & (t < start + 0.45)] -= 0.2
    for ti in impact_at:
        az[(t >= ti) & (t < ti + 0.05)] -= 0.3
    r["acc_x"], r["acc_y"], r["acc_z"] = 0.0, 0.0, az
    return Walk(r)


def test_a_small_swing_is_a_step_only_where_the_trunk_moves():
    """A foot shuffled while standing (a small lobe, the trunk still) is not a step; the
    same small lobe where the body lands (a first step, a step in a turn) is."""
    plain = detect_steps(_gait(), Settings())
    shuffles = detect_steps(_gait(small_at=(25.0, 30.0)), Settings())
    assert len(shuffles) == len(plain)
    cal = shuffles.calibration
    assert cal.confirms and cal.moving_g == pytest.approx(AUTO_MOVING_G)
    assert "where the trunk moves" in cal.describe()
    landed = detect_steps(_gait(small_at=(25.0, 30.0), impact_at=(25.32, 30.32)), Settings())
    assert len(landed) == len(plain) + 2
    got = sorted(landed.t_s[landed.leg == 0])[-2:]
    assert got == pytest.approx([25.0, 30.0], abs=0.2)
    # an impact just outside the window after the lobe does not confirm it
    late = detect_steps(_gait(small_at=(25.0,), impact_at=(25.3 + CONFIRM_S + 0.2,)),
                        Settings())
    assert len(late) == len(plain)
    # with the thesis's fixed levels neither small lobe is a step, whatever the trunk does
    assert len(detect_steps(_gait(small_at=(25.0, 30.0), impact_at=(25.32, 30.32)), THESIS)) \
        == len(detect_steps(_gait(), THESIS))


@pytest.mark.parametrize("chunk", [1, 7, 31, 400])
def test_small_swings_judged_live_as_in_batch(chunk):
    """Fed in chunks of any size, the detector waits for the trunk's window and gives what
    the batch gives, strides and all."""
    from sims_core.processing.steps import StepDetector, calibrate_steps
    w = _gait(small_at=(25.0, 30.0, 35.0), impact_at=(25.32, 35.32))
    for mode in ("unit", "swing"):
        s = Settings(stride_mode=mode)
        want = detect_steps(w, s)
        d = StepDetector(s, calibrate_steps(w.records, w.t_s, s))
        for a in range(0, len(w), chunk):
            d.feed(w.records[a:a + chunk], w.t_s[a:a + chunk], w.dt_s[a:a + chunk])
        d.finish()
        got = d.steps(w.t_s)
        np.testing.assert_array_equal(got.idx, want.idx)
        np.testing.assert_array_equal(got.stride, want.stride)


def test_auto_rearms_near_rest_so_a_wiggling_lobe_is_one_step():
    """One swing lobe that dips below the found threshold and rises again (as a foot's
    gyro does) is one step: the re-arm level is near rest, not at the threshold."""
    from tests.conftest import make_records
    n = 40 * 30
    r = make_records(n)
    t = np.arange(n) / 30.0
    lobe = np.zeros(n)
    for k, start in enumerate(np.arange(1.0, 39.0, 1.1)):
        i = (t >= start) & (t < start + 0.4)
        phase = (t[i] - start) / 0.4
        lobe[i] = 150 * np.sin(np.pi * phase) * (1 - 0.75 * np.exp(-((phase - 0.5) / 0.08) ** 2))
    for f in ("left_leg_gyro", "right_leg_gyro"):
        r[f] = (765 + lobe).astype(r[f].dtype)
    w = Walk(r)
    auto = detect_steps(w, Settings(step_calibration="auto", step_sensor="legs"))
    lobes = int(np.sum(np.diff((lobe > 0).astype(int)) == 1))
    assert len(auto) == 2 * lobes                       # each leg: one step per lobe
    fixed = detect_steps(w, THESIS.replace(leg_threshold=60))   # re-arm at the threshold
    assert len(fixed) > len(auto)


def test_auto_on_the_torso_accelerometer(sample):
    walk, truth = sample
    got = detect_steps(walk, Settings(step_sensor="accnorm", step_calibration="auto"))
    assert abs(len(got) - len(truth["steps"])) <= 8
    (c,) = got.calibration.signals
    assert c.leg == -1 and 0.9 < c.rest < 1.1 and c.rearm == 0.0


def test_too_few_lobes_keep_the_settings_levels_and_say_so():
    from tests.conftest import make_records
    r = make_records(60)
    r["left_leg_gyro"] = r["right_leg_gyro"] = 765
    got = detect_steps(Walk(r), Settings(step_calibration="auto"))
    assert len(got) == 0
    assert all("too few step-like lobes" in n for n in got.calibration.notes)
    assert len(got.calibration.notes) == 2
    assert got.calibration.signals[0].threshold == THESIS.leg_threshold


def test_auto_applies_to_threshold_detection_only(sample):
    walk, _ = sample
    zc = THESIS.replace(step_method="zero_crossing")
    assert detect_steps(walk, zc.replace(step_calibration="auto")).calibration is None
    np.testing.assert_array_equal(detect_steps(walk, zc.replace(step_calibration="auto")).idx,
                                  detect_steps(walk, zc).idx)
    with pytest.raises(SimsError):
        Settings().with_assignments(["step_calibration=sometimes"])


@pytest.mark.parametrize("cuts", [[1500, 4000], [3000], [100, 200, 7000]])
def test_live_with_auto_levels_equals_process_on_each_prefix(sample, cuts):
    """The live form finds the levels from the walk so far: after any prefix it gives what
    the batch gives on that prefix."""
    from sims_core.processing.pipeline import LiveProcessor, process
    walk, _ = sample
    s = Settings(step_calibration="auto")
    live = LiveProcessor(s)
    bounds = sorted(set([0] + cuts + [len(walk)]))
    for a, b in zip(bounds[:-1], bounds[1:]):
        live.feed(walk.records[a:b])
        got = live.result(final=b == len(walk))
        want = process(Walk(walk.records[:b], walk.source), s)
        np.testing.assert_array_equal(got.route.steps.idx, want.route.steps.idx)
        assert json.dumps(got.steps.calibration.to_json()) == \
            json.dumps(want.steps.calibration.to_json())          # (NaN where too few lobes)


def test_trunk_period_is_the_steps_not_its_two_bumps():
    """The trunk's |a| bumps twice a step (heel strike, push-off), both well above rest:
    the period the hold-off is cut from is the step's, from the signal's autocorrelation,
    so the second bump is not a step."""
    from tests.conftest import make_records
    hz, n_s, period = 100.0, 30.0, 0.55
    n = int(n_s * hz)
    r = make_records(n, period_s=1 / hz)
    t = Walk(r).t_s
    az = -1.0 + np.random.default_rng(3).normal(0.0, 0.005, n)    # the sensor's noise
    starts = np.arange(2.0, 28.0, period)
    for s0 in starts:
        az[(t >= s0) & (t < s0 + 0.06)] -= 0.35          # heel strike
        az[(t >= s0 + 0.22) & (t < s0 + 0.28)] -= 0.25   # push-off
    r["acc_x"], r["acc_y"], r["acc_z"] = 0.0, 0.0, az
    got = detect_steps(Walk(r), Settings(step_sensor="accnorm"))
    (c,) = got.calibration.signals
    assert c.period_s == pytest.approx(period, abs=0.02)
    assert len(got) == len(starts)


def _bouts_with_a_stop_lift(hz=100.0, period=0.55, bouts=4, steps=12):
    """acc_z of bouts of steps: each step lifts the body (acc_z above -1 g) and lands (a
    heel strike, acc_z below); at each bout's end the body lifts once more as it comes to a
    stop, with no strike after. (records, true step count)"""
    from tests.conftest import make_records
    n_s = bouts * (steps * period + 4.0) + 2.0
    n = int(n_s * hz)
    r = make_records(n, period_s=1 / hz)
    t = Walk(r).t_s
    az = -1.0 + np.random.default_rng(5).normal(0.0, 0.004, n)
    t0 = 1.0
    for _ in range(bouts):
        for k in range(steps):
            s0 = t0 + k * period
            az[(t >= s0) & (t < s0 + 0.15)] += 0.18           # the lift
            az[(t >= s0 + 0.2) & (t < s0 + 0.28)] -= 0.35     # the heel strike
        s0 = t0 + steps * period
        az[(t >= s0) & (t < s0 + 0.1)] += 0.12                # the stop's lift
        t0 = s0 + 4.0
    r["acc_x"], r["acc_y"], r["acc_z"] = 0.0, 0.0, az
    return r, bouts * steps


def test_acc_z_falls_once_a_step_where_its_rises_count_the_stops():
    """accz_edge=fall (the default) counts heel strikes: every step once. The thesis's rise
    also counts the lift a walker makes coming to a stop, one extra step a bout."""
    r, truth = _bouts_with_a_stop_lift()
    falls = detect_steps(Walk(r), Settings(step_sensor="accz"))
    rises = detect_steps(Walk(r), Settings(step_sensor="accz", accz_edge="rise"))
    assert len(falls) == truth
    assert len(rises) == truth + 4
    (c,) = falls.calibration.signals
    assert c.sign == -1.0 and c.rest == pytest.approx(1.0, abs=0.01)   # -acc_z, as read
    assert "below -1.1" in falls.calibration.describe()
    # fixed levels: a step where acc_z falls below the threshold, re-armed above the re-arm
    fixed = Settings(step_sensor="accz", step_calibration="fixed", accz_threshold=-1.2,
                     accz_rearm=-1.05)
    assert len(detect_steps(Walk(r), fixed)) == truth
    assert len(detect_steps(Walk(r), fixed.replace(accz_threshold=-1.4, accz_rearm=-1.3))) == 0
    # the signal a plot shows is acc_z as logged, whichever way it is read
    from sims_core.processing.steps import step_signals
    ((_leg, x),) = step_signals(r, Settings(step_sensor="accz"))
    np.testing.assert_array_equal(x, r["acc_z"].astype(np.float64))


def test_acc_z_rearm_lies_on_the_side_it_is_passed_back():
    with pytest.raises(SimsError, match="must not be below"):
        Settings(accz_threshold=-1.12, accz_rearm=-1.2)
    Settings(accz_threshold=-1.12, accz_rearm=-1.0)
    with pytest.raises(SimsError, match="must not exceed"):
        Settings(accz_edge="rise", accz_threshold=-0.88, accz_rearm=-0.8)
    assert preset("thesis").accz_edge == "rise" and preset("thesis").accz_threshold == -0.88
