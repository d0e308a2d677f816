"""Correcting the route with what the inspector knows: pins, a closed walk, same places."""
import json
import os
import subprocess

import numpy as np
import pytest

from sims_core import sim
from sims_core.analysis.placement import rigid_rms as _rigid_rms
from sims_core.analysis.placement import rms as _rms
from sims_core.analysis.placement import truth_viewpoints as _truth_viewpoints
from sims_core.errors import SimsError
from sims_core.processing import correction as C
from sims_core.processing.correction import Constraints, correct, parse_pin, parse_same
from sims_core.processing.pipeline import process
from sims_core.processing.walk import Walk
from sims_core.settings import Settings
from tests.conftest import SAMPLE, SIMS


@pytest.fixture(scope="module")
def sample():
    return process(Walk.load(SAMPLE), Settings())


@pytest.fixture(scope="module")
def walks(tmp_path_factory):
    root = tmp_path_factory.mktemp("correction")
    out = {}
    for name, opts in (("laps", {"seed": 305, "laps": 10}),
                       ("corridor", {"seed": 302, "route": "corridor", "legs": 12})):
        d = str(root / name)
        sim.simulate(d, sim.SimOptions(photos=False, **opts))
        r = process(Walk.load(d), Settings()).route
        out[name] = (r, _truth_viewpoints(d, r))
    return out


def _three_pins(route, true):
    n = len(route.viewpoints)
    c = Constraints()
    for i in sorted({0, n // 2, n - 1}):
        c = c.pin(i, *true[i])
    return c


@pytest.mark.parametrize("name", ["laps", "corridor"])
def test_three_pins_place_every_viewpoint_within_half_a_percent(walks, name):
    """Pinned at the first, a middle and the last viewpoint, every viewpoint of the walk
    lands within 0.5 % of the path (rms) of where it was; as walked, even the best rigid
    fit of all of them at once leaves more."""
    route, true = walks[name]
    est = np.array([(vp.x, vp.y) for vp in route.viewpoints])
    got = correct(route, _three_pins(route, true), "m")
    length = route.path_length
    assert _rms(got.viewpoints, true) <= 0.005 * length
    assert _rms(got.viewpoints, true) < _rigid_rms(est, true)
    assert got.units == "m" and not got.problems
    assert all(r.residual < 0.05 for r in got.residuals)


def test_a_closed_walk_at_least_halves_the_error(walks):
    route, true = walks["laps"]
    est = np.array([(vp.x, vp.y) for vp in route.viewpoints])
    got = correct(route, Constraints(closed=True), "m")
    assert _rigid_rms(got.viewpoints, true) <= 0.5 * _rigid_rms(est, true)
    (res,) = got.residuals
    assert res.kind == "closed" and res.residual < 0.05
    end = np.hypot(got.x[-1] - got.start[0], got.y[-1] - got.start[1])
    assert end < 0.05 and got.start == pytest.approx((0.0, 0.0), abs=1e-3)


def test_one_pin_only_moves_the_route(sample):
    r = sample.route
    got = correct(r, Constraints().pin(3, 10.0, -4.0), "m")
    shift = np.column_stack((got.x - r.x, got.y - r.y))
    assert np.allclose(shift, shift[0], atol=1e-3)
    assert got.viewpoints[3] == pytest.approx((10.0, -4.0), abs=1e-3)
    assert got.units == "m" and got.scale == 1.0


def test_the_error_is_spread_not_shifted(sample):
    """Closing the walk moves the start hardly at all and the end the most: the misfit is
    spread along the walk, not the whole route shifted."""
    r = sample.route
    got = correct(r, Constraints(closed=True), "m")
    moved = np.hypot(got.x - r.x, got.y - r.y)
    third = len(moved) // 3
    assert moved[:third].mean() < moved[-third:].mean()
    assert moved[0] < 0.2 * moved[-1]


def test_pins_that_contradict_the_walk_say_so_and_the_route_stays_whole(sample):
    r = sample.route
    c = Constraints().pin(0, 0.0, 0.0).pin(1, 10.0, 0.0)     # 13 steps, 10 m apart
    got = correct(r, c, "m")
    assert np.all(np.isfinite(got.x)) and np.all(np.isfinite(got.y))
    (msg,) = got.problems
    assert msg.startswith("the constraints contradict the walk")
    assert "between viewpoints 0 and 1" in msg and "check the pins" in msg
    assert [x.kind for x in got.residuals] == ["pin", "pin"]


def test_a_route_in_steps_is_scaled_to_metres_by_two_pins(tmp_path):
    d = str(tmp_path / "w")
    sim.simulate(d, sim.SimOptions(seed=302, route="corridor", legs=8, photos=False))
    p = process(Walk.load(d), Settings(stride_mode="unit"))
    true = _truth_viewpoints(d, p.route)
    n = len(p.route.viewpoints)
    got = correct(p.route, Constraints().pin(0, *true[0]).pin(n - 1, *true[-1]), "steps",
                  stride_m=0.65)
    assert got.units == "m" and 0.3 < got.scale < 1.2
    assert _rms(got.viewpoints, true) < 0.02 * p.route.path_length * got.scale


def test_any_point_of_the_route_can_be_pinned(sample):
    r = sample.route
    got = correct(r, Constraints().pin_point(0, 5.0, 5.0).pin(10, 6.0, 7.0), "m")
    assert got.start == pytest.approx((5.0, 5.0), abs=0.01)
    assert [x.kind for x in got.residuals] == ["pin", "point"]
    assert got.residuals[1].to_json()["node"] == 0
    with pytest.raises(SimsError, match="point 999 of the route does not exist"):
        correct(r, Constraints().pin_point(999, 0, 0), "m")


def test_same_place_pairs_meet(sample):
    r = sample.route
    got = correct(r, Constraints().same_place(1, 3).same_place(5, 7), "m")
    for i, j in ((1, 3), (5, 7)):
        assert np.hypot(*(got.viewpoints[i] - got.viewpoints[j])) < 0.05


def test_constraints_check_what_they_name(sample):
    r = sample.route
    with pytest.raises(SimsError, match="viewpoint 20 does not exist: the walk has 20"):
        correct(r, Constraints().pin(20, 0, 0), "m")
    with pytest.raises(SimsError, match="the same place as itself"):
        Constraints().same_place(2, 2)
    with pytest.raises(SimsError, match="finite"):
        Constraints().pin(1, float("nan"), 0)


def test_constraints_round_trip_and_refuse_damage():
    c = Constraints().pin(2, 1.5, -3.0).with_closed(True).same_place(7, 4).pin_point(9, 1, 2)
    assert Constraints.from_json(json.loads(json.dumps(c.to_json()))) == c
    assert Constraints.from_json(None) == Constraints()
    for bad in ([], {"pins": [{"viewpoint": "x", "x": 1, "y": 2}]},
                {"pins": [{"viewpoint": 1, "x": 1e400, "y": 2}]}, {"closed": "yes"},
                {"same": [[1]]}, {"pins": [{"x": 1}]}, {"pins": 5}):
        with pytest.raises(SimsError, match="^here: "):
            Constraints.from_json(bad, "here")


def test_command_line_options_parse_with_clear_messages():
    assert parse_pin("3=12.5,-4") == (3, 12.5, -4.0)
    assert parse_same("3=15") == (3, 15)
    for bad in ("3", "3=1", "a=1,2", "3=1,2,3", "-1=1,2"):
        with pytest.raises(SimsError, match="^--pin"):
            parse_pin(bad)
    with pytest.raises(SimsError, match="^--same 3: give two viewpoint numbers"):
        parse_same("3")


def test_sims_process_corrects_the_route(tmp_path):
    out = tmp_path / "p.json"
    r = subprocess.run([SIMS, "process", SAMPLE, "--pin", "0=1,1.5", "--pin", "10=1,1.6",
                        "--closed", "--same", "1=3", "--json", str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "corrected with 4 constraints" in r.stderr
    d = json.loads(out.read_text())
    assert d["units"] == "m"
    assert [c["kind"] for c in d["constraints"]] == ["pin", "pin", "closed", "same"]
    assert all(c["residual"] < 0.05 for c in d["constraints"])
    assert d["viewpoints"][0]["x"] == pytest.approx(1.0, abs=0.01)
    assert d["viewpoints"][10]["y"] == pytest.approx(1.6, abs=0.01)
    assert len(d["uncorrected"]["steps"]) == d["step_count"] == len(d["steps"])
    plain = json.loads(subprocess.run([SIMS, "process", SAMPLE], capture_output=True,
                                      text=True).stdout)
    assert d["uncorrected"]["viewpoints"][0] == {k: plain["viewpoints"][0][k]
                                                 for k in ("x", "y")}
    assert d["loop_closure"] == plain["loop_closure"] and "constraints" not in plain
    assert plain["units"] == "m"


@pytest.mark.parametrize("args, words", [
    (["--pin", "99=1,1"], "viewpoint 99 does not exist"),
    (["--pin", "1=1"], "--pin 1=1: give VIEWPOINT=X,Y"),
    (["--same", "2=2"], "the same place as itself"),
])
def test_sims_process_refuses_bad_constraints_in_one_line(args, words):
    r = subprocess.run([SIMS, "process", SAMPLE, *args], capture_output=True, text=True)
    assert r.returncode != 0 and words in r.stderr
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_a_pin_on_a_walk_without_steps_is_refused():
    """A snapshot CSV (the thesis's Appendix A) has viewpoints but no steps: nothing to
    correct, and the message says so and names the file."""
    csv = os.path.join(os.path.dirname(os.path.dirname(__file__)), "data", "appendix_a.csv")
    r = subprocess.run([SIMS, "process", csv, "--pin", "0=1,1"], capture_output=True,
                       text=True)
    assert r.returncode != 0
    assert "has no steps" in r.stderr and csv in r.stderr and "Traceback" not in r.stderr
    p = process(Walk.load(csv), Settings())
    with pytest.raises(SimsError, match="has no steps"):
        C.apply(p, Constraints(closed=True))


def test_apply_gives_the_corrected_route_and_keeps_the_walked_one(sample):
    c = Constraints().pin(0, 1.0, 1.5).pin(10, 1.0, 1.6)
    got = C.apply(sample, c)
    assert got.uncorrected is sample.route and got.walked is sample.route
    assert got.route.viewpoints[0].x == pytest.approx(1.0, abs=0.01)
    assert got.units == "m" and got.constraints == c
    assert np.allclose(np.hypot(np.diff(np.r_[got.route.start[0], got.route.x]),
                                np.diff(np.r_[got.route.start[1], got.route.y])),
                       got.route.steps.stride)
    back = C.apply(got, Constraints())
    assert back.route is sample.route and back.correction is None
    assert got.as_walked().route is sample.route


# --- suggested revisits -----------------------------------------------------------------

@pytest.fixture(scope="module")
def sample_photos(sample):
    from sims_core.photos import photowalk, revisits
    m = photowalk.match_folder(sample.walk, os.path.join(SAMPLE, "photos"), Settings())
    return revisits.viewpoint_photos(sample, m)


def test_revisits_suggested_are_one_place_on_two_passes(sample, sample_photos):
    """On the sample's laps the viewpoints alternate between two spots: every suggestion
    pairs two passes of one spot (the simulator's truth), and each spot's passes are
    chained."""
    from sims_core.photos import revisits
    got = revisits.suggest(sample.route, sample_photos)
    true = _truth_viewpoints(SAMPLE, sample.route)
    assert len(got) >= 10
    for r in got:
        assert r.i < r.j and np.hypot(*(true[r.i] - true[r.j])) < 0.3
        assert r.likeness >= 1 - revisits.ALIKE_BITS / 64 and r.yaw_deg <= revisits.YAW_DEG
        assert f"viewpoints {r.i + 1} and {r.j + 1}" in r.describe()
    assert len({r.j for r in got}) == len(got)      # each pass keeps its latest earlier one
    # pairs the constraints already tie are not suggested again
    tied = [(r.i, r.j) for r in got]
    again = revisits.suggest(sample.route, sample_photos, same=tied)
    assert not {(r.i, r.j) for r in again} & set(tied)


def test_revisits_need_photos_that_face_the_same_way(sample, sample_photos):
    from sims_core.photos import revisits
    turn = {k for k in range(len(sample_photos)) if k % 4 in (0, 1)}   # every other pass
    turned = [[(path, yaw + 90.0 * (k in turn)) for path, yaw in ph]
              for k, ph in enumerate(sample_photos)]
    got = revisits.suggest(sample.route, turned)
    assert got and all((r.i in turn) == (r.j in turn) for r in got)
    plain = revisits.suggest(sample.route, sample_photos)
    assert any((r.i in turn) != (r.j in turn) for r in plain)      # which they were before
    unreadable = [[("/nonexistent/x.jpg", yaw) for _p, yaw in ph] for ph in sample_photos]
    assert revisits.suggest(sample.route, unreadable) == []
