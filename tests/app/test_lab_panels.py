"""The lab's panels of part 2: what recomputes on a change, the re-arm line, the reference
panel, the heading plots and the time cursor, the sweeps panel (equal to `sims calibrate`,
cancel, apply best, exports), the method comparison, and the replay — real widgets, real
mouse events where a hand would use one."""
import json
import os
import subprocess
import time

import numpy as np
import pytest
from PySide6.QtCore import QPointF, Qt

from sims_core.analysis.evaluation import compare_methods, evaluate, load_reference
from sims_core.processing import heading as core_heading
from sims_core.processing.pipeline import process
from sims_core.processing.walk import Walk
from tests.app.test_calibration import _mouse, _viewport_point
from tests.conftest import SAMPLE, SIMS


@pytest.fixture
def win(thesis_win):
    """The lab's panels tuned from the thesis's constants (the Kalman filter, fixed step
    thresholds, unit strides)."""
    return thesis_win


@pytest.fixture(scope="module")
def walk():
    return Walk.load(os.path.join(SAMPLE, "walk.dat"))


def _json(win):
    out = win.process_json()
    return out["steps"], out["loop_closure"], out["step_count"]


def _core_json(settings):
    from sims_core.analysis.walk_json import process_json
    out = process_json(process(Walk.load(os.path.join(SAMPLE, "walk.dat")), settings), None)
    return out["steps"], out["loop_closure"], out["step_count"]


# --- recompute only what changes ----------------------------------------------------------

def test_a_heading_constant_keeps_the_steps_and_the_route_equals_the_core(win):
    before = win.doc.processed
    win.set_setting("kalman_q_yaw", 40.0)
    after = win.doc.processed
    assert after.steps is before.steps                 # the steps were not detected again
    assert not np.array_equal(after.heading, before.heading)
    assert _json(win) == _core_json(win.doc.settings)


def test_a_step_constant_keeps_the_heading_and_the_route_equals_the_core(win):
    before = win.doc.processed
    win.set_setting("leg_threshold", 140.0)
    after = win.doc.processed
    assert after.heading is before.heading             # the heading was not filtered again
    assert len(after.steps) != len(before.steps)
    assert _json(win) == _core_json(win.doc.settings)
    win.set_setting("stride_mode", "metres")           # a stride is a step setting too
    assert win.doc.processed.heading is before.heading
    assert _json(win) == _core_json(win.doc.settings)


def test_a_photo_setting_keeps_the_route_and_a_method_change_recomputes_it(win):
    before = win.doc.processed
    win.set_setting("photo_tolerance_s", 0.8)
    assert win.doc.processed.route is before.route
    win.set_setting("method", "toggle")
    assert win.doc.processed.steps is before.steps
    assert _json(win) == _core_json(win.doc.settings)
    win.undo()
    win.undo()
    assert win.doc.processed.method == "kalman"
    assert _json(win) == _core_json(win.doc.settings)


def test_a_setting_of_no_known_group_recomputes_everything():
    from app.document.changes import setting_kind
    assert setting_kind("kalman_q_yaw") == "heading" and setting_kind("method") == "heading"
    assert setting_kind("leg_threshold") == "steps" and setting_kind("stride_m") == "steps"
    assert setting_kind("photo_offset_s") == "photos"
    assert setting_kind("some_future_constant") == "all"


# --- the re-arm line and the reference's steps on the signal plot -------------------------

def _signals(win, qtbot):
    win.window.docks["signals"].show()
    win.window.docks["signals"].raise_()
    v = win.window.signals
    qtbot.waitUntil(v.isVisible)
    win.wait()
    return v


def _drag(win, qtbot, view, line, to_value, moves=20):
    t = float(np.mean(view.plot.getPlotItem().vb.viewRange()[0]))
    start = _viewport_point(view, t, line.value())
    end = _viewport_point(view, t, to_value)
    vp = view.plot.viewport()
    held = Qt.MouseButton.LeftButton
    _mouse(vp, "move", start, Qt.MouseButton.NoButton)
    _mouse(vp, "press", start, held)
    for k in range(1, moves + 1):
        _mouse(vp, "move", start + (end - start) * (k / moves), held)
        qtbot.wait(5)
    _mouse(vp, "release", end, Qt.MouseButton.NoButton)
    win.wait()


def test_the_rearm_line_shows_a_numeric_rearm_and_dragging_it_sets_it(win, qtbot, walk):
    view = _signals(win, qtbot)
    assert not view.rearm_line.isVisible()             # 'threshold': it re-arms where it fired
    win.set_setting("leg_rearm", 60.0)
    assert view.rearm_line.isVisible() and view.rearm_line.value() == 60.0
    _drag(win, qtbot, view, view.rearm_line, 20.0)
    s = win.doc.settings
    px = view.plot.getPlotItem().vb.viewPixelSize()[1]
    assert s.leg_rearm == pytest.approx(20.0, abs=3 * px + 1e-3) and s.leg_threshold == 110
    assert _json(win) == _core_json(s)
    assert win.doc.undo_stack.count() == 2
    win.undo()
    assert win.doc.settings.leg_rearm == 60.0 and view.rearm_line.value() == 60.0


def test_the_reference_steps_are_ticks_at_their_times(win, qtbot):
    view = _signals(win, qtbot)
    ann = load_reference(SAMPLE)
    x, _ = view.ref_ticks.getData()
    np.testing.assert_allclose(x[::2], ann.tier("Steps").begin_s)
    ev = evaluate(win.doc.processed, ann)
    assert f"reference {ev['reference_steps']} (error {ev['step_error']:+d})" in view.info.text()


def test_many_steps_are_drawn_as_one_path_of_ticks(win, qtbot, monkeypatch):
    import app.views.signals as signals
    view = _signals(win, qtbot)
    monkeypatch.setattr(signals, "MANY_MARKS", 10)
    view._steps()
    steps = win.doc.processed.steps
    assert len(view.marks.data) == 0
    for item, leg in ((view.ticks, 0), (view.ticks_r, 1)):
        x, y = item.getData()
        idx = steps.idx[steps.leg == leg]
        assert len(idx) > 0
        np.testing.assert_allclose(x[::2], win.doc.walk.t_s[idx])
        sig = dict(view._signals)[leg]
        np.testing.assert_allclose(y[::2], sig[idx])


# --- the reference panel --------------------------------------------------------------------

def test_the_walks_reference_loads_with_it_and_its_errors_follow_the_settings(win, qtbot):
    panel = win.window.reference
    win.window.docks["reference"].raise_()
    ann = load_reference(SAMPLE)
    assert win.doc.reference_path == os.path.join(SAMPLE, "reference.txt")
    want = evaluate(win.doc.processed, ann)
    shown = panel.shown()
    assert shown["steps"] == f"{want['step_count']} / {want['reference_steps']}"
    assert shown["turn_error_deg"] == f"{want['turn_error_deg']:.2f}°"
    n = want["step_count"]
    win.set_setting("leg_threshold", 200.0)
    want = evaluate(win.doc.processed, ann)
    assert want["step_count"] < n
    assert panel.shown()["step_error"].startswith(f"{want['step_error']:+d} (")
    win.set_setting("kalman_q_yaw", 10.0)
    want = evaluate(win.doc.processed, ann)
    assert panel.shown()["turn_error_deg"] == f"{want['turn_error_deg']:.2f}°"


def test_a_damaged_reference_is_a_message_and_the_loaded_one_stays(win, tmp_path):
    from sims_core.errors import SimsError
    bad = tmp_path / "ref.txt"
    bad.write_bytes(b"\x00\xff garbage \x00 not ELAN\n")
    with pytest.raises(SimsError, match="ref.txt"):
        win.doc.load_reference(str(bad))
    assert win.doc.reference_path == os.path.join(SAMPLE, "reference.txt")


def test_the_method_comparison_equals_the_core(win, qtbot, tmp_path):
    import shutil
    walks = []
    for k in range(3):
        d = tmp_path / f"w{k}"
        shutil.copytree(SAMPLE, d, ignore=shutil.ignore_patterns("photos"))
        walks.append(str(d))
    win.doc.set_lab_walks(walks)
    panel = win.window.reference
    panel.metric_box.setCurrentText("turn_error_deg")
    win.window.docks["reference"].raise_()
    qtbot.mouseClick(panel.compare_btn, Qt.MouseButton.LeftButton)
    win.wait()
    want = compare_methods(walks, win.doc.settings, "turn_error_deg")
    assert panel.comparison["summary"] == want["summary"]
    t = panel.summary_table
    assert t.rowCount() == len(want["methods"])
    assert t.item(0, 1).text() == f"{want['summary'][want['methods'][0]]['mean']:.3f}"
    assert panel.pairs_table.rowCount() == len(want["pairwise"])


# --- the heading plots and the time cursor ------------------------------------------------

def _headings(win, qtbot):
    win.window.docks["headings"].show()
    win.window.docks["headings"].raise_()
    v = win.window.headings
    qtbot.waitUntil(v.isVisible)
    win.wait()
    return v


def test_the_heading_plots_show_the_chosen_methods_and_the_raw_sensors(win, qtbot, walk):
    v = _headings(win, qtbot)
    s = win.doc.settings
    assert v.shown_methods() == ["compass", "kalman"]
    for m in ("compass", "kalman", "compass2d", "gyro"):
        np.testing.assert_allclose(v.series(m), core_heading.heading_series(walk, s, m))
    y = v._wrapped["kalman"]                             # the wrapped form, broken at wraps
    h = np.mod(core_heading.heading_series(walk, s, "kalman"), 360)
    ok = np.isfinite(y)
    np.testing.assert_allclose(y[ok], h[ok])
    assert np.count_nonzero(~ok) == np.count_nonzero(np.abs(np.diff(h)) > 180)
    # given to the curve with each break as wide as its subsampling (no wall at a wrap)
    from app.views.headings import widened_breaks
    c = v.curves["kalman"]
    given = c.getOriginalDataset()[1]
    np.testing.assert_array_equal(given, widened_breaks(y, int(c.opts["downsample"])))
    qtbot.mouseClick(v.boxes["toggle"], Qt.MouseButton.LeftButton)
    win.wait()
    assert v.curves["toggle"].isVisible()
    np.testing.assert_allclose(v.series("toggle"),
                               core_heading.heading_series(walk, s, "toggle"))
    # a step threshold changes no heading: nothing is computed again
    n = v.computed
    win.set_setting("leg_threshold", 130.0)
    assert v.computed == n
    win.set_setting("declination", 5.0)
    assert v.computed > n
    np.testing.assert_allclose(v.series("compass2d"), core_heading.heading_series(
        walk, win.doc.settings, "compass2d"))
    # an adaptive constant changes the adaptive series alone (shown: it is computed again)
    qtbot.mouseClick(v.boxes["adaptive"], Qt.MouseButton.LeftButton)
    win.wait()
    n = v.computed
    win.set_setting("adaptive_rest_corr_tau_s", 30.0)
    win.wait()
    assert v.computed == n + 1
    np.testing.assert_allclose(v.series("adaptive"), core_heading.heading_series(
        walk, win.doc.settings, "adaptive"))


def test_hovering_a_time_in_a_plot_shows_where_the_walker_was_on_the_route(win, qtbot):
    v = _headings(win, qtbot)
    vb = v.upper.vb
    scene = vb.mapViewToScene(QPointF(100.0, 180.0))
    pt = v.glw.mapFromScene(scene)
    qtbot.mouseMove(v.glw.viewport(), pt)
    qtbot.waitUntil(lambda: win.doc.cursor_t is not None)
    t = win.doc.cursor_t
    assert t == pytest.approx(100.0, abs=1.0)
    w = win.doc.walker_at(t)
    x, y = win.window.route.cursor_dot.getData()
    assert (x[0], y[0]) == (w["x"], w["y"])
    assert all(ln.isVisible() and ln.value() == t for ln in v.cursor_lines)
    assert win.window.signals.cursor_line.value() == t


# --- the sweeps panel -------------------------------------------------------------------------

def _calibrate(walks, setting, rng, metric, tmp_path):
    out = tmp_path / "cli.json"
    # (the window's sweep starts from its settings: here the thesis's)
    subprocess.run([SIMS, "calibrate", *walks, "--setting", setting, "--range", rng,
                    "--metric", metric, "--preset", "thesis", "--json", str(out)], check=True,
                   capture_output=True)
    return json.loads(out.read_text())


def _without_time(d):
    return {k: v for k, v in d.items() if k != "elapsed_s"}


def test_a_sweep_equals_sims_calibrate_and_apply_best_sets_it(win, qtbot, tmp_path):
    import shutil
    walks = []
    for k in range(2):
        d = tmp_path / f"walk{k}"
        shutil.copytree(SAMPLE, d, ignore=shutil.ignore_patterns("photos"))
        walks.append(str(d))
    got = win.run_sweep(walks, "leg_threshold", 60, 200, 20, metric="step_error")
    want = _calibrate(walks, "leg_threshold", "60:200:20", "step_error", tmp_path)
    assert _without_time(got) == _without_time(want)
    got = win.run_sweep(walks, "kalman_q_yaw", 20, 200, 60, metric="loop_closure_percent")
    want = _calibrate(walks, "kalman_q_yaw", "20:200:60", "loop_closure_percent", tmp_path)
    assert _without_time(got) == _without_time(want)
    panel = win.window.sweeps
    x, y = panel.mean.getData()
    np.testing.assert_allclose(x, want["values"])
    np.testing.assert_allclose(y, want["mean"])
    assert panel.best.data["x"][0] == want["best"]["value"]
    qtbot.mouseClick(panel.apply_btn, Qt.MouseButton.LeftButton)
    win.wait()
    assert win.doc.settings.kalman_q_yaw == want["best"]["value"]
    assert panel.current.value() == want["best"]["value"]
    # exports: the CSV holds the table; neither lands on a swept walk's files
    csv_path = tmp_path / "sweep.csv"
    panel.export_csv(str(csv_path))
    rows = csv_path.read_text().splitlines()
    assert rows[0].split(",")[:4] == ["kalman_q_yaw", "mean loop_closure_percent", "sd", "n"]
    assert len(rows) == 1 + len(want["values"])
    assert float(rows[1].split(",")[1]) == pytest.approx(want["mean"][0])
    png = tmp_path / "sweep.png"
    panel.export_png(str(png))
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    from sims_core.errors import SimsError
    before = open(os.path.join(walks[0], "walk.dat"), "rb").read()
    with pytest.raises(SimsError):
        panel.export_csv(os.path.join(walks[0], "walk.dat"))
    assert open(os.path.join(walks[0], "walk.dat"), "rb").read() == before


def test_cancel_stops_a_sweep_and_the_window_stays_usable(win, qtbot, tmp_path, monkeypatch):
    import shutil
    import threading
    import app.panels.sweeps as sweeps
    walks = []
    for k in range(4):
        d = tmp_path / f"w{k}"
        shutil.copytree(SAMPLE, d, ignore=shutil.ignore_patterns("photos"))
        walks.append(str(d))
    # the real sweep, held after its first walk until the cancel has been clicked (a sweep
    # of the sample walk is too quick to catch otherwise)
    gate, walked = threading.Event(), []
    real = sweeps.sweep_job

    class HeldJob:
        def __init__(self, job):
            self.job = job

        def progress(self, i, n, text=""):
            self.job.progress(i, n, text)
            if i >= 1:
                walked.append(i)
                gate.wait(30)

        def check(self):
            self.job.check()

        def cancelled(self):
            return self.job.cancelled()
    monkeypatch.setattr(sweeps, "sweep_job", lambda job, *a: real(HeldJob(job), *a))
    panel = win.window.sweeps
    win.doc.set_lab_walks(walks)
    panel.set_form("comp_z", 0.0, 1.0, 0.02, "loop_closure_percent", "complementary")
    win.window.docks["sweeps"].raise_()
    qtbot.mouseClick(panel.run_btn, Qt.MouseButton.LeftButton)
    assert panel.task is not None and panel.cancel_btn.isEnabled()
    assert not panel.run_btn.isEnabled()
    qtbot.waitUntil(lambda: panel.progress.value() >= 1, timeout=60000)
    qtbot.mouseClick(panel.cancel_btn, Qt.MouseButton.LeftButton)
    gate.set()
    win.wait()
    assert panel.task is None and panel.result is None
    assert "cancelled" in panel.summary.text() and panel.run_btn.isEnabled()
    assert walked == [1]                      # it stopped after the walk in hand


def test_a_sweep_of_unreadable_walks_is_a_message(win, tmp_path):
    from sims_core.errors import SimsError
    d = tmp_path / "broken"
    d.mkdir()
    (d / "walk.dat").write_bytes(b"\x00" * 10)
    with pytest.raises(SimsError):
        win.run_sweep([str(d)], "leg_threshold", 60, 100, 20)
    assert win.window.sweeps.run_btn.isEnabled()


# --- the replay -------------------------------------------------------------------------------

def test_replay_at_a_time_shows_the_route_position_then(win, qtbot):
    out = win.process_json()
    steps = out["steps"]
    for t in (0.0, 37.5, 100.0, 150.2):
        win.replay_to(t)
        pos = win.replay_position()
        done = [s for s in steps if s["t_s"] <= t]
        if done:
            assert (pos["x"], pos["y"]) == pytest.approx((done[-1]["x"], done[-1]["y"]),
                                                         abs=1e-3)
        else:
            assert (pos["x"], pos["y"]) == (0.0, 0.0)
        h = win.doc.processed.heading[np.searchsorted(win.doc.walk.t_s, t, "right") - 1]
        assert pos["heading"] == pytest.approx(float(np.mod(h, 360)))
        x, y = win.window.route.walker_dot.getData()
        assert (x[0], y[0]) == (pos["x"], pos["y"])
        reached = [vp["t_s"] <= t for vp in out["viewpoints"]]
        assert [m["visible"] for m in win.markers()] == reached
        assert win.window.signals.replay_line.value() == pytest.approx(pos["t_s"])
    qtbot.mouseClick(win.window.replay.all_btn, Qt.MouseButton.LeftButton)
    assert win.doc.replay_t is None and all(m["visible"] for m in win.markers())
    assert not win.window.route.trail.isVisible()


def test_play_moves_the_walker_at_the_chosen_speed_and_the_slider_follows(win, qtbot):
    panel = win.window.replay
    panel.speed.setCurrentIndex(panel.speed.findData(50))
    win.replay_to(10.0)
    qtbot.mouseClick(panel.play_btn, Qt.MouseButton.LeftButton)
    t0 = time.monotonic()
    # it moves on (a loaded machine only delays it), never faster than 50x
    qtbot.waitUntil(lambda: win.doc.replay_t > 10.0 + 50 * 0.3, timeout=20000)
    panel.pause()
    took = time.monotonic() - t0
    t = win.doc.replay_t
    assert t <= 10.0 + 50 * took + 1
    lo = win.doc.walk.t_s[0]
    assert panel.slider.value() == round((t - lo) * 10)
    # dragging the slider moves the walker
    panel.slider.setFocus()
    qtbot.keyClick(panel.slider, Qt.Key.Key_Home)
    assert win.doc.replay_t == pytest.approx(lo)
    assert win.replay_position()["x"] == 0.0


def test_the_automation_reaches_the_replay_and_the_sweep_docks(win):
    assert "sweeps" in win.window.docks and "reference" in win.window.docks
    assert "headings" in win.window.docks
    win.replay_to(-100)
    assert win.replay_position()["t_s"] == pytest.approx(win.doc.walk.t_s[0])


def test_a_plot_behind_another_tab_waits_and_draws_when_its_tab_comes_up(win, qtbot, walk):
    mw = win.window
    mw.docks["problems"].raise_()
    win.wait()
    v, sig = mw.headings, mw.signals
    n = v.computed
    win.set_setting("declination", 7.0)       # a heading setting: compass2d would change
    assert v.computed == n and v._stale       # nobody sees the heading plots: no work
    win.set_setting("leg_threshold", 125.0)
    assert sig._stale
    mw.docks["headings"].raise_()
    win.wait()
    assert v.computed > n and not v._stale
    np.testing.assert_allclose(v.series("compass2d"), core_heading.heading_series(
        walk, win.doc.settings, "compass2d"))
    _, y = v.raw["compass2d"].getOriginalDataset()
    assert len(y) == len(walk.t_s)
    mw.docks["signals"].raise_()
    win.wait()
    assert not sig._stale and len(sig.marks.data) == len(win.doc.processed.steps)


def test_the_whole_walk_curves_are_drawn_with_hairline_pens(win, qtbot):
    """A wider antialiased pen leaves Qt's fast path for one-pixel lines: 4,000 samples of
    a noisy heading cost 600 ms a paint at 1.2 px against 2 ms at 1 px (offscreen,
    700 x 220 px), which stalled the window while a stream was drawn; a 10-hour walk's
    30,000 step ticks at 1.5 px took the step signal's paint to 1.3 s."""
    v = _headings(win, qtbot)
    sig = win.window.signals
    curves = [*v.curves.values(), *v.raw.values(), *sig.curves, sig.ticks, sig.ticks_r,
              sig.ref_ticks]
    assert curves
    for c in curves:
        pen = c.opts["pen"]
        assert pen.widthF() <= 1 and pen.isCosmetic()


def test_the_heading_plots_share_the_step_signals_time_range(win, qtbot):
    v = _headings(win, qtbot)
    sig = win.window.signals
    sig.plot.setXRange(10.0, 50.0, padding=0.0)
    assert v.upper.vb.viewRange()[0] == pytest.approx([10.0, 50.0])
    assert v.lower.vb.viewRange()[0] == pytest.approx([10.0, 50.0])
    v.upper.setXRange(100.0, 120.0, padding=0.0)
    assert sig.plot.getPlotItem().vb.viewRange()[0] == pytest.approx([100.0, 120.0])


@pytest.mark.parametrize("which", ["signals", "headings"])
def test_a_zoom_brings_back_every_sample_the_whole_walk_left_out(win, qtbot, monkeypatch,
                                                                  which):
    """A whole long walk is drawn from a few thousand samples per curve; zoomed into a few
    seconds, every sample is there."""
    import app.views.throttle as throttle
    monkeypatch.setattr(throttle, "VISIBLE_SAMPLES", 500)
    view = _signals(win, qtbot) if which == "signals" else _headings(win, qtbot)
    t = win.doc.walk.t_s
    if which == "signals":
        vb, curve = view.plot.getPlotItem().vb, view.curves[0]
    else:
        vb, curve = view.lower.vb, view.raw["compass"]
    vb.setXRange(float(t[0]), float(t[-1]), padding=0.0)
    win.wait()
    x, _ = curve.getData()
    assert 0 < len(x) <= 4 * 500 < len(t)          # the whole walk: a few per bin
    mid = float(t[len(t) // 2])
    vb.setXRange(mid - 2.0, mid + 2.0, padding=0.0)
    win.wait()
    x, _ = curve.getData()
    inside = t[(t >= mid - 2.0) & (t <= mid + 2.0)]
    assert set(inside.tolist()) <= set(np.asarray(x).tolist())   # every sample in view
