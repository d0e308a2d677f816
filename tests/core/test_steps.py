"""Step detection: the thesis's detectors on simulated walks, live equals batch."""
import json
import os

import numpy as np
import pytest
from hypothesis import given, settings as hsettings
from hypothesis import strategies as st

from sims_core.errors import SimsError
from sims_core.settings import Settings
from sims_core.processing.steps import StepDetector, _threshold, detect_steps
from sims_core.processing.walk import Walk
from tests.conftest import SAMPLE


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
    st_ = detect_steps(walk, Settings().replace(**kw))
    assert abs(len(st_) - len(truth["steps"])) <= tol
    # each detection lies near a true step
    true_t = np.array([s["t_s"] for s in truth["steps"]])
    nearest = np.min(np.abs(st_.t_s[:, None] - true_t[None, :]), axis=1)
    assert np.median(nearest) < 0.4


def test_a_high_threshold_misses_steps_and_a_low_one_finds_noise(sample):
    walk, truth = sample
    n = len(truth["steps"])
    assert len(detect_steps(walk, Settings(leg_threshold=400))) < n / 4
    assert len(detect_steps(walk, Settings(leg_threshold=2))) > n * 1.5


def test_zero_crossing_counts_more_than_it_should_at_rest(sample):
    walk, truth = sample
    zc = detect_steps(walk, Settings(step_method="zero_crossing"))
    assert len(zc) > len(truth["steps"])  # noise crosses the mean while standing (§4.8.2)


def test_strides(sample):
    walk, truth = sample
    assert set(detect_steps(walk, Settings()).stride) == {1.0}
    assert set(detect_steps(walk, Settings(stride_mode="metres", stride_m=0.7)).stride) == {0.7}
    sw = detect_steps(walk, Settings(stride_mode="swing"))
    true_mean = np.mean([s["stride"] for s in truth["steps"]])
    assert abs(sw.stride.mean() - true_mean) < 0.15 * true_mean
    assert sw.stride.std() > 0.01    # it varies with the swing
    with pytest.raises(SimsError, match="swing"):
        detect_steps(walk, Settings(stride_mode="swing", step_sensor="accz"))


def test_min_step_interval_drops_double_counts(sample):
    walk, _ = sample
    noisy = Settings(leg_threshold=3)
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
    s = Settings().replace(**kw)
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
    assert len(detect_steps(Walk(r), Settings())) in (0, 1)
    r = make_records(50)
    r["left_leg_gyro"] = r["right_leg_gyro"] = 765
    r["acc_x"] = r["acc_y"] = 0
    r["acc_z"] = -1
    for sensor in ("legs", "accnorm", "accz"):
        assert len(detect_steps(Walk(r), Settings(step_sensor=sensor))) == 0


def test_rearm_follows_the_threshold_unless_set(sample):
    walk, _ = sample
    s = Settings(leg_threshold=150)
    assert s.rearm("leg") == 150
    assert Settings(leg_threshold=150, leg_rearm=20).rearm("leg") == 20
    with pytest.raises(SimsError, match="must not exceed"):
        Settings(leg_threshold=100, leg_rearm=120)
    # a lower re-arm level (more hysteresis) never finds more steps
    assert len(detect_steps(walk, Settings(leg_rearm=20))) <= len(detect_steps(walk, Settings()))
