"""Route geometry, viewpoint grouping and loop closure (SPEC §2.3)."""
import numpy as np
import pytest

from sims_core.processing.route import group_viewpoints, positions
from sims_core.processing.steps import Steps
from sims_core.processing.route import build_route
from sims_core.processing.walk import Walk
from tests.conftest import make_records


def test_a_square_closes_and_north_is_plus_y():
    h = np.repeat([0.0, 90.0, 180.0, 270.0], 5)
    x, y = positions(h, np.ones(20))
    assert (x[4], y[4]) == pytest.approx((0, 5))
    assert (x[9], y[9]) == pytest.approx((5, 5))
    assert (x[-1], y[-1]) == pytest.approx((0, 0), abs=1e-9)


def test_wrap_does_not_matter():
    x1, y1 = positions(np.array([359.0, 1.0, 721.0]), np.ones(3))
    x2, y2 = positions(np.array([-1.0, 361.0, 1.0]), np.ones(3))
    np.testing.assert_allclose([x1, y1], [x2, y2], atol=1e-12)


def test_photos_without_a_step_between_form_one_viewpoint():
    step_idx = np.array([10, 20, 30, 40])
    x = np.array([1.0, 2, 3, 4])
    y = np.zeros(4)
    t = np.arange(100) * 0.1
    vps = group_viewpoints(np.array([5, 25, 27, 29, 30, 41, 90]), step_idx, x, y, t)
    assert [v.records.tolist() for v in vps] == [[5], [25, 27, 29], [30], [41, 90]]
    assert [v.x for v in vps] == [0.0, 2.0, 3.0, 4.0]
    assert [v.after_step for v in vps] == [-1, 1, 2, 3]
    assert vps[1].t_s == pytest.approx(2.5)


def test_loop_closure_uses_the_final_viewpoint():
    recs = make_records(100)
    recs["snapshot"][:] = 0
    recs["snapshot"][[50, 99], 0] = 1
    walk = Walk(recs)
    steps = Steps(np.array([10, 20, 30, 60]), walk.t_s[[10, 20, 30, 60]], np.zeros(4, int),
                  np.ones(4))
    heading = np.zeros(100)
    heading[20:] = 90.0
    heading[60:] = 180.0
    r = build_route(walk, steps, heading)
    assert r.path_length == 4
    assert (r.viewpoints[-1].x, r.viewpoints[-1].y) == pytest.approx((2, 0))
    assert r.loop_closure_error == pytest.approx(2.0)
    assert r.loop_closure_percent == pytest.approx(50.0)


def test_no_steps_no_photos():
    walk = Walk(make_records(10))
    r = build_route(walk, Steps(np.zeros(0, int), np.zeros(0), np.zeros(0, int), np.zeros(0)),
                    np.zeros(10))
    assert r.path_length == 0 and r.loop_closure_percent == 0 and r.end == (0.0, 0.0)
