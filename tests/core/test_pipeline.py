"""The whole pipeline: batch and live agree; bad input gives a defined result."""
import json
import os
import subprocess

import numpy as np
import pytest
from hypothesis import given, settings as hsettings
from hypothesis import strategies as st

from sims_core.errors import SimsError
from sims_core.processing.pipeline import LiveProcessor, process
from sims_core.settings import METHODS, Settings
from sims_core.processing.walk import Walk
from tests.conftest import SAMPLE, SIMS, make_records


@pytest.fixture(scope="module")
def walk():
    return Walk.load(SAMPLE)


@hsettings(max_examples=20, deadline=None)
@given(cuts=st.lists(st.integers(1, 5400), min_size=1, max_size=6),
       method=st.sampled_from(METHODS),
       kw=st.sampled_from([{}, {"stride_mode": "swing"}, {"step_method": "zero_crossing"},
                           {"gyro_bias": "auto"}]))
def test_live_processing_equals_batch(walk, cuts, method, kw):
    s = Settings().replace(**kw)
    whole = process(walk, s, method)
    live = LiveProcessor(s, method)
    bounds = sorted(set([0, len(walk)] + [c for c in cuts if c < len(walk)]))
    for a, b in zip(bounds[:-1], bounds[1:]):
        live.feed(walk.records[a:b])
    got = live.result(final=True)
    np.testing.assert_array_equal(got.heading, whole.heading)
    np.testing.assert_array_equal(got.route.steps.idx, whole.route.steps.idx)
    np.testing.assert_array_equal(got.route.x, whole.route.x)
    assert got.route.loop_closure_percent == whole.route.loop_closure_percent
    assert [v.records.tolist() for v in got.route.viewpoints] == \
           [v.records.tolist() for v in whole.route.viewpoints]


def test_a_prefix_of_the_live_walk_equals_the_batch_of_that_prefix(walk):
    live = LiveProcessor(Settings(), "kalman")
    live.feed(walk.records[:2000])
    mid = live.result()
    ref = process(Walk(walk.records[:2000].copy()), Settings(), "kalman")
    np.testing.assert_array_equal(mid.heading, ref.heading)
    np.testing.assert_array_equal(mid.route.steps.idx, ref.route.steps.idx)


def test_a_live_result_stays_as_it_was_while_the_walk_grows(walk):
    """The live walk grows in place (no copy of the whole walk at every result): a route
    handed to a view earlier keeps its records, and nobody can write into them."""
    live = LiveProcessor(Settings(), "kalman")
    live.feed(walk.records[:1500])
    early = live.result()
    kept = early.walk.records.copy()
    for a in range(1500, len(walk), 700):        # past several doublings of the buffer
        live.feed(walk.records[a:a + 700])
    late = live.result()
    assert np.array_equal(early.walk.records, kept) and len(early.walk) == 1500
    assert np.array_equal(late.walk.records, walk.records)
    np.testing.assert_array_equal(late.walk.t_s, walk.t_s)
    with pytest.raises(ValueError):
        early.walk.records["gyro_rate"][0] = 0.0


def test_the_sample_walk_closes_its_loop_like_the_thesis(walk):
    res = {m: process(walk, Settings(), m).route.loop_closure_percent for m in METHODS}
    # the thesis: about 9 % for the compass and the fusion methods, 29 % for the 2-D compass
    # (§7.6), which is the worst
    assert all(r < 25 for m, r in res.items() if m != "compass2d")
    assert res["compass2d"] < 50
    assert res["compass2d"] == max(res.values())
    assert len(process(walk).route.viewpoints) == 20   # 10 laps x 2 spots


def test_degenerate_walks_give_defined_results():
    one = Walk(make_records(1))
    p = process(one)
    from sims_core.processing.steps import detect_steps
    # the pipeline's steps are the detector's (at the settings in force), and finite
    assert len(p.route.steps) == len(detect_steps(one, p.settings)) <= 2    # one a leg
    assert np.isfinite(p.heading).all()
    still = make_records(200)
    still["left_leg_gyro"] = still["right_leg_gyro"] = 765
    still["acc_x"] = still["acc_y"] = 0.0
    still["acc_z"] = -1.0
    p = process(Walk(still, source="still.dat"))
    assert len(p.route.steps) == 0 and p.route.loop_closure_percent == 0.0
    assert any("no steps" in n for n in p.notes)
    zeros = make_records(50)
    for f in ("compass_heading", "gyro_rate", "mag_x", "mag_y", "mag_z", "acc_x", "acc_y",
              "acc_z"):
        zeros[f] = 0.0
    p = process(Walk(zeros))
    assert np.isfinite(p.heading).all()


def test_non_increasing_timestamps_do_not_break_the_route(walk):
    r = walk.records.copy()
    r["timestamp"][1000:1010] = r["timestamp"][999]           # frozen clock
    r["timestamp"][3000] = r["timestamp"][2990]                # one step back
    p = process(Walk(r))
    assert np.isfinite(p.heading).all() and np.isfinite(p.route.x).all()


def sims(*args):
    return subprocess.run([SIMS, *map(str, args)], capture_output=True, text=True, timeout=300)


def test_sims_process_writes_the_contract_json(tmp_path):
    out = tmp_path / "p.json"
    r = sims("process", os.path.join(SAMPLE, "walk.dat"), "--method", "gyro",
             "--set", "leg_threshold=100", "--set", "gyro_bias=auto", "--json", out,
             "--reference", os.path.join(SAMPLE, "reference.txt"))
    assert r.returncode == 0, r.stderr
    j = json.loads(out.read_text())
    assert j["method"] == "gyro" and j["settings"]["leg_threshold"] == 100
    assert j["settings"]["gyro_bias"] == "auto" and abs(j["gyro_bias_applied"] + 5.2) < 0.5
    assert j["step_count"] == len(j["steps"]) > 150
    assert j["evaluation"]["reference_steps"] == 180
    assert j["evaluation"]["step_error"] == j["step_count"] - 180
    assert len(j["viewpoints"]) == 20 and len(j["viewpoints"][0]["photos"]) >= 1
    assert 0 < j["loop_closure"]["percent_of_path"] < 30


@pytest.mark.parametrize("args,words", [
    (["--set", "comp_z=2"], "comp_z=2 is out of range"),
    (["--set", "leg_threshhold=100"], "did you mean 'leg_threshold'"),
    (["--set", "gyro_bias"], "expected NAME=VALUE"),
    (["--method", "nope"], "invalid choice"),
])
def test_sims_process_rejects_bad_settings_in_one_line(args, words):
    r = sims("process", os.path.join(SAMPLE, "walk.dat"), *args)
    assert r.returncode != 0 and words in r.stderr and "Traceback" not in r.stderr


def test_settings_round_trip_through_a_file(tmp_path):
    s = Settings(method="toggle", toggle_t=4.5, gyro_bias="auto")
    (tmp_path / "s.json").write_text(json.dumps(s.to_dict()))
    from sims_core.settings import load
    assert load(tmp_path / "s.json") == s
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(SimsError, match="bad.json"):
        load(tmp_path / "bad.json")


def test_a_settings_file_with_a_misspelt_name_is_one_line(tmp_path):
    (tmp_path / "s.json").write_text('{"leg_treshold": 3}')
    r = sims("process", SAMPLE, "--settings", tmp_path / "s.json")
    assert r.returncode == 1 and "did you mean 'leg_threshold'" in r.stderr
    assert str(tmp_path / "s.json") in r.stderr and "Traceback" not in r.stderr


def test_decode_accepts_a_walk_folder():
    r = sims("decode", SAMPLE, "--json")
    assert r.returncode == 0 and json.loads(r.stdout)["records"] > 5000


def test_a_reference_from_another_walk_is_flagged(tmp_path):
    from sims_core import sim
    sim.simulate(tmp_path / "short", sim.SimOptions(seed=5, laps=1, photos=False))
    r = sims("process", tmp_path / "short", "--reference", os.path.join(SAMPLE, "reference.txt"),
             "--json", tmp_path / "p.json")
    assert r.returncode == 0 and "outside the recording" in r.stderr


# --- a log without what a method needs: a note and a route, never a refusal -------------

def _without(walk, **fields):
    r = walk.records.copy()
    for f, v in fields.items():
        r[f] = v
    return Walk(r, walk.source)


@pytest.mark.parametrize("method", [m for m in METHODS if m != "gyro"])
def test_no_magnetometer_falls_back_to_the_gyro_with_a_note(walk, method):
    """A rig (or a converted recording) with no magnetometer writes zeros: every method
    that needs the compass gives the gyro's heading, says so, and draws the route."""
    w = _without(walk, mag_x=0, mag_y=0, mag_z=0, compass_heading=0)
    got = process(w, Settings(), method)
    gyro = process(w, Settings(), "gyro")
    assert got.method == "gyro"
    np.testing.assert_array_equal(got.heading, gyro.heading)
    np.testing.assert_array_equal(got.route.x, gyro.route.x)
    assert any("no magnetometer readings" in n and f"instead of {method}" in n
               for n in got.notes)
    # the walk's own compass is usable: nothing changes
    assert process(walk, Settings(), method).method == method


def test_a_compass_stuck_at_one_value_while_the_gyro_turns_is_not_followed(walk):
    w = _without(walk, compass_heading=123.0)
    got = process(w, Settings(), "kalman")
    assert got.method == "gyro" and any("reads 123° throughout" in n for n in got.notes)


def test_live_without_a_magnetometer_equals_the_batch(walk):
    w = _without(walk, mag_x=0, mag_y=0, mag_z=0, compass_heading=0)
    live = LiveProcessor(Settings(), "kalman")
    for a, b in ((0, 2000), (2000, len(w))):
        live.feed(w.records[a:b])
        got = live.result(final=b == len(w))
        want = process(Walk(w.records[:b], w.source), Settings(), "kalman")
        assert got.method == want.method == "gyro"
        np.testing.assert_array_equal(got.heading, want.heading)
        np.testing.assert_array_equal(got.route.x, want.route.x)


def test_dead_leg_gyroscopes_take_the_steps_from_the_torso(walk):
    truth = json.load(open(os.path.join(SAMPLE, "truth.json")))
    w = _without(walk, left_leg_gyro=765, right_leg_gyro=765)
    got = process(w, Settings())
    assert abs(len(got.steps) - len(truth["steps"])) <= 8
    assert any("leg gyroscopes read 765 and 765 throughout" in n and "accnorm" in n
               for n in got.notes)
    live = LiveProcessor(Settings())
    live.feed(w.records)
    np.testing.assert_array_equal(live.result(final=True).steps.idx, got.steps.idx)


def test_sims_process_of_a_log_without_magnetometer_exits_0(tmp_path, walk):
    from sims_core.formats.records import encode_records
    w = _without(walk, mag_x=0, mag_y=0, mag_z=0, compass_heading=0)
    log = tmp_path / "walk.dat"
    log.write_bytes(encode_records(w.records))
    for method in ("adaptive", "kalman"):
        r = subprocess.run([SIMS, "process", str(log), "--method", method, "--json",
                            str(tmp_path / "p.json")], capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        assert "no magnetometer readings" in r.stderr
        out = json.loads((tmp_path / "p.json").read_text())
        assert out["method"] == "gyro" and out["step_count"] > 100


def test_gaps_in_the_log_are_told_and_the_route_drawn_across_them(walk):
    """The rig stopped logging twice (the records between lost): a note says how many
    gaps, the longest and where, and the route is drawn on either side; live says the
    same as the batch."""
    r = walk.records
    w = Walk(np.concatenate((r[:2000], r[2200:4000], r[4400:])), walk.source)
    t = walk.t_s
    for method in ("adaptive", "gyro"):
        got = process(w, Settings(), method)
        (note,) = [n for n in got.notes if "gaps in the log" in n]
        assert note.startswith(f"{walk.source}: 2 gaps in the log longer than 2 s")
        assert f"the longest {t[4400] - t[3999]:.1f} s, at {t[3999]:.1f} s" in note
        assert ("missing from the route" in note) == (method == "gyro")
        assert len(got.steps) > 150 and np.all(np.isfinite(got.route.x))
    live = LiveProcessor(Settings(step_calibration="fixed"), "kalman", source=walk.source)
    live.feed(w.records)
    want = process(w, Settings(step_calibration="fixed"), "kalman")
    assert [n for n in live.result(final=True).notes if "gaps" in n] == \
        [n for n in want.notes if "gaps" in n]
    assert not any("gaps in the log" in n for n in process(walk, Settings()).notes)


def test_a_walk_of_a_few_steps_asks_for_its_levels_to_be_checked(walk):
    """Under ten steps with levels found from the walk (and no note of too few swings to
    find them at all), a note asks for them to be checked; never on a whole walk."""
    told = 0
    for end in np.arange(20.0, 30.0, 0.5):
        got = process(Walk(walk.records[:np.searchsorted(walk.t_s, end)], walk.source),
                      Settings())
        note = any(f"only {len(got.steps)} steps: the step levels" in n for n in got.notes)
        assert note == (0 < len(got.steps) < 10 and not got.steps.calibration.notes)
        told += note
    assert told
    assert not any("steps: the step levels" in n for n in process(walk, Settings()).notes)
