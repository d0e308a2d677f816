"""The live coverage guide's rectangles (thesis §5.6, Figure 46)."""
from __future__ import annotations

import numpy as np
import pytest

from sims_core.formats.records import empty_records
from sims_core.live.coverage import DEFAULT_FOV, coverage, frame


def test_the_rig_cameras_angle_of_view():
    assert DEFAULT_FOV == pytest.approx((51.89, 40.11), abs=0.01)


def test_a_frame_is_the_angle_of_view_about_the_reading():
    f = frame(100, 10, 0, 100, 50, 40)
    xs, ys = f.corners[:, 0], f.corners[:, 1]
    assert (xs.min(), xs.max(), ys.min(), ys.max()) == pytest.approx((75, 125, -10, 30))


def test_a_positive_roll_turns_the_frame_clockwise():
    """Camera turned clockwise as the photographer sees it: its right side goes down."""
    f = frame(0, 0, 30, 0, 40, 20)
    top_right, bottom_right = f.corners[1], f.corners[2]
    top_left = f.corners[0]
    assert top_right[1] < top_left[1]              # the top edge slopes down to the right
    assert bottom_right[1] < top_right[1]


def test_shots_since_the_last_step_around_north_stay_together():
    r = empty_records(10)
    r["camera_yaw"] = [0, 0, 0, 0, 0, 350, 10, 355, 5, 20]
    r["camera_pitch"] = [0, 0, 0, 0, 0, 5, -5, 0, 0, 15]
    r["camera_roll"] = 0
    r["category"] = [1, 1, 1, 1, 1, 2, 3, 2, 1, 1]
    for i in (1, 5, 6, 7, 8):
        r["snapshot"][i, 0] = 1
    cov = coverage(r, step_idx=[2, 4])              # the viewpoint began after record 4
    assert [f.record for f in cov.shots] == [5, 6, 7, 8]
    assert [f.category for f in cov.shots] == [2, 3, 2, 1]
    assert cov.centre_yaw == pytest.approx(0, abs=0.5) or cov.centre_yaw == pytest.approx(
        360, abs=0.5)
    yaws = sorted(f.yaw for f in cov.shots)
    assert max(yaws) - min(yaws) == pytest.approx(20)     # 350..10, not 350 apart
    assert cov.now.yaw % 360 == pytest.approx(20) and cov.now.pitch == 15
    assert cov.viewpoint_start == 5
    assert coverage(r, step_idx=[9]).shots == []    # a step: a new, empty viewpoint
    assert coverage(empty_records(0), []).shots == []
    assert np.isfinite(cov.now.corners).all()
