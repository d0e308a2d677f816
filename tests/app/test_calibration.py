"""The calibration panels and the signal plot, driven with real key and mouse events."""
import dataclasses
import os

import numpy as np
import pytest
from PySide6.QtCore import Qt

import sims_core.settings as core_settings
from sims_core.processing.pipeline import process
from sims_core.processing.steps import detect_steps
from sims_core.processing.walk import Walk
from sims_core.settings import Settings
from tests.conftest import SAMPLE

#: the panels' tests look at the thesis's constants (fixed thresholds, the Kalman filter)
THESIS = core_settings.preset("thesis")


@pytest.fixture
def win(thesis_win):
    return thesis_win


@pytest.fixture(scope="module")
def walk():
    """The sample walk, read by the core on its own (not the window's copy)."""
    return Walk.load(os.path.join(SAMPLE, "walk.dat"))


def _panel(win, qtbot, name):
    """The window's own calibration panel `name`, its dock brought to the front."""
    win.window.docks[name].raise_()
    p = win.window.calibration[name]
    qtbot.waitUntil(p.isVisible)
    return p


def _new_panel(win, qtbot, name):
    """A panel built now (from the settings object as it is now)."""
    from app.panels.calibration import CalibrationPanel
    p = CalibrationPanel(win.doc, name)
    qtbot.addWidget(p)
    p.show()
    qtbot.waitExposed(p)
    return p


def _route_equals(win, settings, walk):
    expect = process(walk, settings).route
    xs, ys = win.doc.route_xy()
    assert win.doc.settings == settings
    assert len(xs) == len(expect.x) + 1
    np.testing.assert_allclose(xs[1:], expect.x, atol=1e-9)
    np.testing.assert_allclose(ys[1:], expect.y, atol=1e-9)
    # the window's route view draws that route
    px, py = win.window.route.path.getData()
    np.testing.assert_allclose(px[1:], expect.x, atol=1e-9)
    return expect


def _type(qtbot, spin, text):
    spin.setFocus()
    qtbot.keyClick(spin, Qt.Key.Key_A, Qt.KeyboardModifier.ControlModifier)
    qtbot.keyClicks(spin, text)
    qtbot.keyClick(spin, Qt.Key.Key_Return)


def test_panels_hold_their_fields_with_ranges_units_and_tooltips(win, qtbot):
    steps, heading = _panel(win, qtbot, "steps"), _panel(win, qtbot, "heading")
    assert {"step_sensor", "step_method", "leg_threshold", "leg_rearm",
            "min_step_interval_s", "stride_mode", "stride_m", "leg_length_m"} \
        <= set(steps.bindings)
    assert {"method", "gyro_bias", "declination", "comp_z", "kalman_q_yaw", "kalman_r_gyro",
            "toggle_t", "comp_c", "comp_field", "mag_calibration"} <= set(heading.bindings)
    assert not set(steps.bindings) & set(heading.bindings)
    assert "photo_offset_s" not in steps.bindings and "photo_offset_s" not in heading.bindings
    thr = steps.widget("leg_threshold")
    assert thr.suffix() == " ADC counts" and thr.maximum() == 1023
    assert 0 < thr.minimum() < 0.01                     # (0, 1023]: 0 itself is not allowed
    assert thr.value() == 110 and "§4.8.1.1" in thr.toolTip()
    assert steps.widget("step_sensor").currentText() == "legs"
    assert [steps.widget("stride_mode").itemText(i) for i in range(3)] == \
        ["unit", "metres", "swing"]
    q = heading.widget("kalman_q_yaw")
    assert q.value() == 120 and q.suffix() == " deg²" and q.text() == "120 deg²"
    bias = heading.bindings["gyro_bias"]
    assert bias.special.text() == "auto" and not bias.special.isChecked()
    assert bias.spin.value() == pytest.approx(-5.2)
    assert steps.bindings["leg_rearm"].special.isChecked()
    assert not steps.bindings["leg_rearm"].spin.isEnabled()
    # the adaptive method's constants are tuned here too; they are SIMS's, not the thesis's
    from sims_core.settings import Settings
    adaptive = {f for f in Settings.__dataclass_fields__ if f.startswith("adaptive_")}
    assert adaptive and adaptive <= set(heading.bindings)
    tau = heading.widget("adaptive_rest_corr_tau_s")
    assert tau.value() == 10 and tau.suffix() == " s"
    assert "default: 10" in tau.toolTip() and "thesis default" not in tau.toolTip()
    leg = steps.widget("leg_length_m").toolTip()          # Eq. 6.38 gives no value
    assert "default: 0.22" in leg and "thesis default" not in leg and "§6.4.1" in leg
    assert "thesis default: 110" in thr.toolTip()


def test_a_kalman_constant_typed_in_recomputes_the_route(win, qtbot, walk):
    heading = _panel(win, qtbot, "heading")
    before = win.doc.route_xy()[0].copy()
    _type(qtbot, heading.widget("kalman_q_yaw"), "80")
    win.wait()
    assert win.settings()["kalman_q_yaw"] == 80.0
    expect = _route_equals(win, THESIS.replace(kalman_q_yaw=80.0), walk)
    assert not np.allclose(before[1:], expect.x)       # the constant matters on this walk
    assert win.doc.undo_stack.count() == 1
    # undo: the widget and the route are back; redo: both again
    win.undo()
    assert heading.widget("kalman_q_yaw").value() == 120
    _route_equals(win, THESIS, walk)
    win.redo()
    assert heading.widget("kalman_q_yaw").value() == 80
    _route_equals(win, THESIS.replace(kalman_q_yaw=80.0), walk)


def test_automation_reaches_the_widget_without_an_echo(win, qtbot):
    steps, heading = _panel(win, qtbot, "steps"), _panel(win, qtbot, "heading")
    win.set_setting("leg_threshold", 140)
    win.set_setting("method", "compass2d")
    win.set_setting("gyro_bias", "auto")
    assert steps.widget("leg_threshold").value() == 140
    assert heading.widget("method").currentText() == "compass2d"
    bias = heading.bindings["gyro_bias"]
    assert bias.special.isChecked() and not bias.spin.isEnabled()
    assert bias.note.text().startswith("estimate in use: ")
    assert float(bias.note.text().split()[3]) == pytest.approx(win.doc.processed.gyro_bias,
                                                               abs=5e-4)
    # one undo step per call: showing the value did not send it back
    assert win.doc.undo_stack.count() == 3
    # and the reverse: the widget's change is what the automation surface reports
    qtbot.mouseClick(bias.special, Qt.MouseButton.LeftButton)
    win.wait()
    assert win.settings()["gyro_bias"] == pytest.approx(-5.2)
    assert win.doc.undo_stack.count() == 4


def test_a_refused_value_is_explained_and_the_widget_shows_the_truth(win, qtbot):
    steps = _panel(win, qtbot, "steps")
    rearm = steps.bindings["leg_rearm"]
    qtbot.mouseClick(rearm.special, Qt.MouseButton.LeftButton)     # a number: 110 in force
    win.wait()
    assert win.settings()["leg_rearm"] == 110.0
    _type(qtbot, rearm.spin, "200")                                   # above the threshold
    win.wait()
    assert "must not exceed" in steps.message.text()
    assert win.settings()["leg_rearm"] == 110.0 and rearm.spin.value() == 110.0


def test_reset_is_one_undoable_step_per_panel(win, qtbot, walk):
    steps, heading = _panel(win, qtbot, "steps"), _panel(win, qtbot, "heading")
    win.set_setting("leg_threshold", 150)
    win.set_setting("min_step_interval_s", 0.3)
    win.set_setting("comp_z", 0.4)
    changed = win.doc.settings
    qtbot.mouseClick(steps.reset, Qt.MouseButton.LeftButton)
    win.wait()
    assert win.settings()["leg_threshold"] == 110 and win.settings()["min_step_interval_s"] == 0
    assert win.settings()["comp_z"] == 0.4                  # the heading panel's is kept
    assert steps.widget("leg_threshold").value() == 110
    _route_equals(win, THESIS.replace(comp_z=0.4), walk)
    win.undo()
    assert win.doc.settings == changed and steps.widget("leg_threshold").value() == 150
    qtbot.mouseClick(heading.reset, Qt.MouseButton.LeftButton)
    win.wait()
    assert win.doc.settings == changed.replace(comp_z=0.1)


def test_a_setting_appears_in_its_panel_from_metadata_alone(win, qtbot, monkeypatch, walk):
    """A field added to Settings (here by a subclass the core is made to use) gets a widget
    from its metadata, and the widget drives it like any other."""
    @dataclasses.dataclass(frozen=True)
    class More(Settings):
        kalman_extra: float = core_settings._f(7.5, "an added Kalman constant", "furlongs",
                                               0, 50, lo_open=True, ref="§9.9")
        step_flavour: str = core_settings._c("plain", ("plain", "fancy"),
                                             "an added step choice")

    monkeypatch.setattr(core_settings, "Settings", More)
    win.doc.settings = More()
    heading, steps = _new_panel(win, qtbot, "heading"), _new_panel(win, qtbot, "steps")
    spin = heading.widget("kalman_extra")
    assert spin.suffix() == " furlongs" and spin.maximum() == 50 and 0 < spin.minimum() < 0.01
    assert spin.value() == 7.5
    assert "an added Kalman constant" in spin.toolTip() and "§9.9" in spin.toolTip()
    combo = steps.widget("step_flavour")
    assert [combo.itemText(i) for i in range(combo.count())] == ["plain", "fancy"]
    assert "kalman_extra" not in steps.bindings and "step_flavour" not in heading.bindings
    _type(qtbot, spin, "12.25")
    win.wait()
    assert win.doc.settings.kalman_extra == 12.25
    win.set_setting("kalman_extra", 3)
    assert spin.value() == 3
    qtbot.mouseClick(heading.reset, Qt.MouseButton.LeftButton)
    win.wait()
    assert win.doc.settings.kalman_extra == 7.5 and spin.value() == 7.5


# --- the signal plot ----------------------------------------------------------------------

def _signals_view(win, qtbot):
    """The window's step signal plot, its dock brought to the front."""
    win.window.docks["signals"].raise_()
    v = win.window.signals
    qtbot.waitUntil(v.isVisible)
    win.wait()
    assert v.plot.height() > 100
    return v


def _viewport_point(view, x, y):
    from PySide6.QtCore import QPointF
    scene = view.plot.getPlotItem().vb.mapViewToScene(QPointF(x, y))
    return QPointF(view.plot.mapFromScene(scene))


def _mouse(widget, kind, pt, buttons):
    from PySide6.QtCore import QEvent
    from PySide6.QtGui import QMouseEvent
    from PySide6.QtWidgets import QApplication
    types = {"press": QEvent.Type.MouseButtonPress, "move": QEvent.Type.MouseMove,
             "release": QEvent.Type.MouseButtonRelease}
    button = Qt.MouseButton.NoButton if kind == "move" else Qt.MouseButton.LeftButton
    ev = QMouseEvent(types[kind], pt, widget.mapToGlobal(pt), button, buttons,
                     Qt.KeyboardModifier.NoModifier)
    QApplication.sendEvent(widget, ev)


def _drag_line(win, qtbot, view, to_value, moves=30, pause_ms=5):
    """Press on the threshold line, move in `moves` mouse events, let go; returns seconds."""
    import time
    t = float(np.mean(view.plot.getPlotItem().vb.viewRange()[0]))
    start = _viewport_point(view, t, view.line.value())
    end = _viewport_point(view, t, to_value)
    vp = view.plot.viewport()
    held = Qt.MouseButton.LeftButton
    _mouse(vp, "move", start, Qt.MouseButton.NoButton)      # hover first, as a hand would
    _mouse(vp, "press", start, held)
    t0 = time.monotonic()
    for k in range(1, moves + 1):
        _mouse(vp, "move", start + (end - start) * (k / moves), held)
        qtbot.wait(pause_ms)
    _mouse(vp, "release", end, Qt.MouseButton.NoButton)
    took = time.monotonic() - t0
    win.wait()
    return took


def test_dragging_the_threshold_line_sets_it_and_the_steps_follow(win, qtbot, walk):
    view = _signals_view(win, qtbot)
    assert view.line.value() == 110 and view.setting == "leg_threshold"
    assert view.line.label.toPlainText() == "threshold 110"
    n0 = len(detect_steps(walk, THESIS))
    assert len(view.marks.data) == len(win.doc.processed.steps) == n0
    took = _drag_line(win, qtbot, view, 150.0)
    s = win.doc.settings
    px = view.plot.getPlotItem().vb.viewPixelSize()[1]
    assert s.leg_threshold == pytest.approx(150.0, abs=3 * px + 1e-3)
    assert s.leg_threshold != 110 and view.line.value() == pytest.approx(s.leg_threshold)
    # given to the setting's own step, whole ADC counts (not 118.567)
    assert s.leg_threshold == int(s.leg_threshold)
    assert win.window.calibration["steps"].widget("leg_threshold").text() == \
        f"{int(s.leg_threshold)} ADC counts"
    core = detect_steps(walk, s)
    assert len(win.doc.processed.steps) == len(core) < n0
    np.testing.assert_array_equal(win.doc.processed.steps.idx, core.idx)
    assert len(view.marks.data) == len(core)
    np.testing.assert_allclose(view.marks.data["x"], walk.t_s[core.idx])
    assert f"{len(core)} steps" in view.info.text()
    _route_equals(win, s, walk)
    # at most MAX_RATE_HZ updates a second while it moved, plus the one when it was let go
    from app.views.signals import MAX_RATE_HZ
    assert 2 <= view.sent <= int(took * MAX_RATE_HZ) + 2
    # the whole drag is one undo step
    assert win.doc.undo_stack.count() == 1
    win.undo()
    assert win.doc.settings.leg_threshold == 110 and view.line.value() == 110
    assert view.line.label.toPlainText() == "threshold 110"
    assert win.window.calibration["steps"].widget("leg_threshold").value() == 110
    assert len(view.marks.data) == n0
    win.redo()
    assert view.line.value() == pytest.approx(s.leg_threshold)
    assert len(view.marks.data) == len(core)


def test_the_line_follows_the_settings_and_the_sensor(win, qtbot, walk):
    view = _signals_view(win, qtbot)
    win.set_setting("leg_threshold", 130)
    assert view.line.value() == 130 and win.doc.undo_stack.count() == 1   # no echo
    win.set_setting("step_sensor", "accnorm")
    assert view.setting == "accnorm_threshold" and view.line.value() == pytest.approx(1.06)
    assert view.curves[0].isVisible() and not view.curves[1].isVisible()
    x, y = view.curves[0].getOriginalDataset()
    a = walk.records
    np.testing.assert_allclose(y, np.sqrt(a["acc_x"].astype(float) ** 2
                                          + a["acc_y"].astype(float) ** 2
                                          + a["acc_z"].astype(float) ** 2))
    core = detect_steps(walk, win.doc.settings)
    assert len(view.marks.data) == len(core)
    _drag_line(win, qtbot, view, 1.2)
    assert win.doc.settings.accnorm_threshold != pytest.approx(1.06)
    assert len(view.marks.data) == len(detect_steps(walk, win.doc.settings))
    win.set_setting("step_method", "zero_crossing")
    assert not view.line.isVisible() and "zero crossing" in view.info.text()


def test_levels_found_from_the_walk_are_shown_and_a_drag_fixes_them(default_win, qtbot, walk):
    """step_calibration=auto: the panel says what was found, the lines stand at the found
    levels, and dragging the threshold is the user's override: fixed from then on, from
    the levels found, in one undoable step."""
    win = default_win
    view = _signals_view(win, qtbot)
    panel = win.window.calibration["steps"]
    combo = panel.widget("step_calibration")
    combo.setCurrentText("auto")            # the panel's own widget, as a click would
    win.wait()
    s = win.doc.settings
    assert s.step_calibration == "auto"
    cal = detect_steps(walk, s).calibration
    found = np.mean([c.threshold for c in cal.signals])
    assert view.line.value() == pytest.approx(found) and view.rearm_line.isVisible()
    assert view.rearm_line.value() == pytest.approx(np.mean([c.rearm for c in cal.signals]))
    note = panel.bindings["step_calibration"].note.text()
    assert f"left {cal.signals[0].threshold:.3g}" in note and "not used" in note
    assert f"Smaller swings from {min(c.weak for c in cal.signals):.3g} counts" in note
    assert "levels found from the walk" in view.info.text()
    assert len(win.doc.processed.steps) == len(detect_steps(walk, s))
    n_undo = win.doc.undo_stack.count()
    _drag_line(win, qtbot, view, found + 40)
    t = win.doc.settings
    assert t.step_calibration == "fixed" and t.leg_threshold > found + 20
    assert t.leg_rearm == pytest.approx(np.mean([c.rearm for c in cal.signals]), abs=1e-3)
    assert t.min_step_interval_s == pytest.approx(
        np.mean([c.hold_off_s for c in cal.signals]), abs=1e-3)
    assert win.doc.undo_stack.count() == n_undo + 1
    np.testing.assert_array_equal(win.doc.processed.steps.idx, detect_steps(walk, t).idx)
    assert panel.bindings["step_calibration"].note.text() == ""
    win.undo()
    assert win.doc.settings == s and view.line.value() == pytest.approx(found)


def test_the_thesis_preset_is_one_click_away_and_the_window_says_which_is_in_force(default_win):
    from sims_core.settings import preset
    win = default_win
    w = win.window
    label, thesis, default = w.preset_label, w.presets["thesis"], w.presets["default"]
    assert label.text() == "Settings: default" and default.isChecked() and not thesis.isChecked()
    offset = win.doc.settings.photo_offset_s
    n = win.doc.undo_stack.count()
    thesis.trigger()
    win.wait()
    s = win.doc.settings
    assert s.replace(photo_offset_s="auto") == preset("thesis")
    assert s.photo_offset_s == offset                     # the camera's, kept
    assert win.doc.processed.method == "kalman" and w.method.currentText() == "kalman"
    assert label.text() == "Settings: thesis" and thesis.isChecked()
    # metres became steps: the view shows the whole new route, not the old range
    (x0, x1), (y0, y1) = w.route.vb.viewRange()
    xs, ys = win.doc.route_xy()
    assert x0 <= xs.min() and xs.max() <= x1 and y0 <= ys.min() and ys.max() <= y1
    assert w.route.plot.getAxis("bottom").labelText == "east (steps)"
    assert win.doc.undo_stack.count() == n + 1
    win.set_setting("leg_threshold", 100)
    assert label.text() == "Settings: thesis, 1 changed" and "leg_threshold = 100" in \
        label.toolTip()
    assert not thesis.isChecked() and not default.isChecked()
    win.undo()
    win.undo()
    assert win.doc.settings == preset("default").replace(photo_offset_s=offset)
    assert label.text() == "Settings: default" and default.isChecked()
    menu = w.findChild(type(w.menuBar().actions()[0].menu()), "settingsMenu")
    assert [a.objectName() for a in menu.actions()][:2] == ["presetDefault", "presetThesis"]
    assert [a.objectName() for a in menu.actions()][3:] == [
        "keepSettings", "makeDefaultSettings", "forgetDefaultSettings"]


def test_the_docks_are_in_the_window_and_the_view_menu(win, qtbot):
    view_menu = next(a.menu() for a in win.window.menuBar().actions()
                     if a.text() == "&View")
    toggles = {a.text(): a for a in view_menu.actions()}
    for key, title in (("steps", "Step detection"), ("heading", "Heading"),
                       ("signals", "Step signal")):
        dock = win.window.docks[key]
        assert dock.windowTitle() == title and title in toggles
        assert dock.panel is (win.window.signals if key == "signals"
                                else win.window.calibration[key])
        toggles[title].trigger()
        assert dock.isHidden()
        toggles[title].trigger()
        assert not dock.isHidden()
    # the panel in the window is the one the automation surface reaches
    win.set_setting("comp_z", 0.3)
    assert win.window.calibration["heading"].widget("comp_z").value() == 0.3


def test_the_wheel_scrolls_the_panel_past_a_spin_box_until_it_is_clicked(win, qtbot):
    from PySide6.QtCore import QPoint, QPointF
    from PySide6.QtGui import QWheelEvent
    from PySide6.QtWidgets import QApplication
    heading = _panel(win, qtbot, "heading")
    spin = heading.widget("kalman_q_rate")

    def wheel():
        mid = QPointF(spin.rect().center())
        ev = QWheelEvent(mid, QPointF(spin.mapToGlobal(mid)), QPoint(0, 0), QPoint(0, 120),
                         Qt.MouseButton.NoButton, Qt.KeyboardModifier.NoModifier,
                         Qt.ScrollPhase.NoScrollPhase, False)
        QApplication.sendEvent(spin, ev)
        win.wait()

    heading.setFocus()
    wheel()
    assert spin.value() == pytest.approx(28.8) and win.settings()["kalman_q_rate"] == 28.8
    qtbot.mouseClick(spin.lineEdit(), Qt.MouseButton.LeftButton)
    assert spin.hasFocus()
    wheel()
    assert spin.value() > 28.8 and win.settings()["kalman_q_rate"] == spin.value()


def test_a_small_value_shows_as_it_is(win):
    """1e-05 in a spin box read "0.0001" (four decimals): what is shown is what is set."""
    win.set_setting("adaptive_rest_tau_s", 1e-05)
    panel = win.window.calibration["heading"]
    spin = panel.bindings["adaptive_rest_tau_s"].spin
    assert spin.text().replace(" s", "").strip() == "0.00001"
    assert spin.value() == pytest.approx(1e-05)
