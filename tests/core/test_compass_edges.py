"""The edges of the wrap helpers, the 2-D compass and the still periods the gyro bias comes
from (`sims_core/processing/heading/compass.py`): each test here fails on a deliberate small
change that the rest of the suite let through (make mutation, docs/testing.md)."""
import numpy as np
import pytest

from sims_core.formats.records import empty_records
from sims_core.processing.heading.compass import (DEFAULT_GYRO_BIAS, compass2d_raw,
                                                  estimate_gyro_bias, fill_leading,
                                                  still_periods, unwrap_deg, wrap180, wrap360)
from sims_core.processing.walk import Walk
from sims_core.settings import Settings


def test_angles_come_back_in_float64_whatever_they_came_in():
    """The records hold float32; every heading sum after this is in float64."""
    x = np.array([10.5, 359.9, -0.25], dtype=np.float32)
    for f in (wrap180, wrap360, unwrap_deg):
        assert f(x).dtype == np.float64, f.__name__
    h = compass2d_raw(np.float32([0.3, -0.2]), np.float32([0.7, 0.05]), 0.0)
    exact = np.degrees(np.arctan2(np.float64(np.float32([0.7, 0.05])),
                                  np.float64(np.float32([0.3, -0.2])))) % 360.0
    assert h.dtype == np.float64
    np.testing.assert_allclose(h, exact, rtol=0, atol=1e-9)     # not float32's atan2


def test_wrap360_never_gives_360():
    """np.mod of a tiny negative angle rounds to 360.0 itself: that is 0."""
    assert np.mod(-1e-14, 360.0) == 360.0                      # the case the edge is for
    out = wrap360(np.array([-1e-14, -1e-300, 359.5, 360.0, 720.25]))
    assert out.tolist() == [0.0, 0.0, 359.5, 0.0, 0.25]


def test_only_the_leading_gaps_are_filled():
    x = np.array([np.nan, np.nan, 3.0, np.nan, 5.0])
    out = fill_leading(x)
    assert out is x
    np.testing.assert_array_equal(out, [3.0, 3.0, 3.0, np.nan, 5.0])
    assert np.isnan(fill_leading(np.array([np.nan, np.nan]))).all()   # nothing to fill from


# --- still periods -------------------------------------------------------------------------

S = Settings().replace(still_rate_dps=3.0, still_acc_g=0.25, still_min_s=1.5)


def _still(rate, acc, dt=0.5, t0=0.0):
    n = len(rate)
    t = t0 + dt * np.arange(n)
    dts = np.r_[0.0, np.diff(t)]
    return still_periods(t, dts, np.asarray(rate, float), np.asarray(acc, float), S)


def test_a_still_period_includes_the_rate_and_the_acceleration_at_their_limits():
    """Within still_rate_dps of the median and still_acc_g of 1 g, both inclusive (3.0 and
    0.25 are exact in binary)."""
    zeros = [0.0] * 9
    assert _still(zeros[:4] + [3.0] + zeros[:4], [1.0] * 9) == [(0, 8)]
    assert _still(zeros, [1.0] * 4 + [1.25] + [1.0] * 4) == [(0, 8)]
    assert _still(zeros[:4] + [3.5] + zeros[:4], [1.0] * 9) == [(0, 3), (5, 8)]


def test_a_still_period_lasts_at_least_still_min_s_counted_from_its_own_start():
    """1.5 s (four records 0.5 s apart) is enough; 1.0 s is not, however late in the walk."""
    assert _still([0.0] * 4, [1.0] * 4) == [(0, 3)]
    assert _still([0.0] * 3, [1.0] * 3, t0=100.0) == []
    assert _still([0.0] * 3 + [50.0] + [0.0] * 3, [1.0] * 7, t0=100.0) == []


def test_a_pause_of_the_rig_splits_a_still_period():
    """dt 0 marks where the rig paused (its clock stood still for the records after)."""
    t = np.array([0.0, 0.5, 1.0, 1.5, 2.0, 2.0, 2.5, 3.0, 3.5, 4.0])
    dts = np.r_[0.0, np.diff(t)]
    runs = still_periods(t, dts, np.zeros(len(t)), np.ones(len(t)), S)
    assert runs == [(0, 4), (5, 9)]


def test_an_empty_walk_keeps_the_default_offset_and_says_why():
    b = estimate_gyro_bias(Walk(empty_records(0), "empty.dat"), Settings())
    assert float(b) == DEFAULT_GYRO_BIAS and b.source == "default"
    assert "the walk is empty" in b.note and b.notes == [b.note]
    one = estimate_gyro_bias(Walk(empty_records(1), "one.dat"), Settings())
    assert one.source == "default" and "found no still period" in one.note
    assert one.note.startswith("one.dat: ")


def test_a_number_in_the_settings_is_taken_as_it_is():
    b = estimate_gyro_bias(Walk(empty_records(0)), Settings().replace(gyro_bias=1.25))
    assert float(b) == 1.25 and b.source == "setting" and b.note is None and b.notes == []


def test_a_rate_missing_somewhere_leaves_the_still_periods_elsewhere():
    """The median is taken over the records with both readings; a NaN rate where |a| is
    known must not make it NaN (and with it every record not still)."""
    rate = [0.0] * 4 + [np.nan] + [0.0] * 4
    assert _still(rate, [1.0] * 9) == [(0, 3), (5, 8)]


def test_no_operation_on_missing_readings_warns():
    import warnings
    with warnings.catch_warnings(), np.errstate(all="raise"):
        warnings.simplefilter("error")
        assert np.isnan(compass2d_raw([np.nan, 1.0], [0.0, np.nan], 0.0)).all()
        assert _still([np.nan] + [0.0] * 5, [1.0, np.nan] + [1.0] * 4) == [(2, 5)]


def _walk_at_rest(rate, acc_xyz=(0.6, 0.8, 0.0), dt=0.1, source="rest.dat"):
    from sims_core.formats.records import TICKS_PER_SECOND
    r = empty_records(len(rate))
    r["timestamp"] = 10 ** 17 + np.arange(len(rate)) * int(dt * TICKS_PER_SECOND)
    r["gyro_rate"] = rate
    r["acc_x"], r["acc_y"], r["acc_z"] = acc_xyz
    return Walk(r, source)


def test_the_offset_is_the_mean_rate_over_exactly_the_still_records():
    """A rig lying on its side (|a| 1 g from x and y alone), turning, still for 2 s with its
    rate varying within the still band, then turning again: the offset is minus the mean over the still
    records, no more and no fewer, and still_s their span."""
    still = [1.0, 2.0, 3.0, 2.5, 1.5] * 4 + [0.5]            # 21 records, 2.0 s
    b = estimate_gyro_bias(_walk_at_rest([60.0] * 5 + still + [60.0] * 5), Settings())
    assert b.source == "auto"
    assert float(b) == pytest.approx(-np.mean(still), abs=1e-6)
    assert b.still_s == pytest.approx(2.0) and b.samples == len(still)
    assert "rest.dat: gyro bias offset" in b.note and b.notes == []


def test_an_empty_walk_says_so_in_words():
    b = estimate_gyro_bias(Walk(empty_records(0), "empty.dat"), Settings())
    assert b.note == "gyro_bias=auto: the walk is empty; using the default offset -5.2 °/s"


def test_the_bias_reads_back_as_what_it_is():
    from sims_core.processing.heading.compass import GyroBias
    assert repr(GyroBias(1.5, "auto", 2.0, 10)) == \
        "GyroBias(1.5, source='auto', still_s=2, samples=10)"
