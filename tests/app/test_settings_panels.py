"""Settings that explain themselves (issue 26): the panels show what the chosen method and
detector use, grouped, with a search, a mark and a reset on each value changed from the
preset, and the method box describes each method."""
from PySide6.QtCore import Qt


def _panel(win, key):
    win.window.docks[key].show()
    win.window.docks[key].raise_()
    win.wait()
    return win.window.calibration[key]


def test_the_heading_panel_shows_what_the_method_uses(win):
    p = _panel(win, "heading")
    shown = set(p.shown_names())
    assert win.settings()["method"] == "adaptive"
    assert {"method", "gyro_bias", "adaptive_tau_s", "mag_calibration"} <= shown
    assert not shown & {"kalman_q_yaw", "comp_z", "toggle_t", "declination", "comp_field"}
    win.set_setting("method", "kalman")
    shown = set(p.shown_names())
    assert {"kalman_q_yaw", "kalman_r_compass", "gyro_bias"} <= shown
    assert not any(n.startswith("adaptive_") for n in shown)
    win.set_setting("method", "compass2d")
    assert set(p.shown_names()) == {"method", "declination", "mag_calibration"}
    # every setting on request, and in groups
    p.show_all.setChecked(True)
    assert set(p.shown_names()) == set(p.bindings)
    assert {"Method", "Gyroscope", "Compass", "Method's constants"} <= set(p.groups)


def test_the_steps_panel_follows_the_sensor_and_detector(win):
    p = _panel(win, "steps")
    shown = set(p.shown_names())
    assert {"leg_threshold", "leg_rearm", "leg_length_m"} <= shown
    assert not shown & {"accnorm_threshold", "zc_window_s", "stride_m"}
    win.set_setting("step_sensor", "accnorm")
    shown = set(p.shown_names())
    assert "accnorm_threshold" in shown and "leg_threshold" not in shown
    win.set_setting("step_method", "zero_crossing")
    shown = set(p.shown_names())
    assert "zc_window_s" in shown and "accnorm_threshold" not in shown
    assert "step_calibration" not in shown


def test_search_finds_a_setting_by_name_or_description(win, qtbot):
    p = _panel(win, "heading")
    qtbot.keyClicks(p.search, "kalman")
    assert set(p.shown_names()) == {n for n in p.bindings if n.startswith("kalman_")}
    p.search.clear()
    qtbot.keyClicks(p.search, "dip")
    assert "adaptive_dip_tol_deg" in p.shown_names() and "gyro_bias" not in p.shown_names()
    p.search.clear()
    assert "kalman_q_yaw" not in p.shown_names()


def test_a_changed_value_is_marked_and_reset_on_its_own(win, qtbot):
    p = _panel(win, "steps")
    b = p.bindings["leg_threshold"]
    assert b.label.text() == "leg_threshold" and not p.resets["leg_threshold"].isVisible()
    win.set_setting("leg_threshold", 123)
    win.set_setting("min_step_interval_s", 0.3)
    assert b.label.text() == "● leg_threshold" and b.label.font().bold()
    assert p.resets["leg_threshold"].isVisible()
    assert "110" in p.resets["leg_threshold"].toolTip()
    n = win.doc.undo_stack.count()
    qtbot.mouseClick(p.resets["leg_threshold"], Qt.MouseButton.LeftButton)
    win.wait()
    assert win.settings()["leg_threshold"] == 110 and win.settings()["min_step_interval_s"] == 0.3
    assert win.doc.undo_stack.count() == n + 1 and b.label.text() == "leg_threshold"
    assert p.resets["min_step_interval_s"].isVisible()


def test_the_method_box_describes_each_method(win):
    from sims_core.settings import METHODS
    box = win.window.method
    texts = [box.itemText(i) for i in range(box.count())]
    assert len(texts) == len(METHODS)
    for m, t in zip(METHODS, texts):
        assert t.startswith(f"{m} — ") and len(t) > len(m) + 10
    assert box.currentText() == "adaptive"
    box.setCurrentIndex(METHODS.index("kalman"))
    win.wait()
    assert win.settings()["method"] == "kalman" and box.currentText() == "kalman"
    panel = win.window.calibration["heading"].widget("method")
    assert panel.currentText() == "kalman" and panel.itemText(0).startswith("compass — ")


def test_numbers_in_the_panels_are_given_to_the_settings_own_step(win, qtbot):
    """A value typed in a panel is the setting's step's (119 ADC counts, 0.657 m), as a
    dragged one is; the step follows the default's third significant digit."""
    from sims_core.settings import step_of
    steps = _panel(win, "steps")
    thr = steps.widget("leg_threshold")
    assert step_of("leg_threshold") == 1
    thr.lineEdit().selectAll()
    qtbot.keyClicks(thr.lineEdit(), "118.567")
    qtbot.keyClick(thr.lineEdit(), Qt.Key.Key_Return)
    win.wait()
    assert win.settings()["leg_threshold"] == 119 and thr.text() == "119 ADC counts"
    leg = steps.widget("leg_length_m")
    leg.lineEdit().selectAll()
    qtbot.keyClicks(leg.lineEdit(), "0.65749")
    qtbot.keyClick(leg.lineEdit(), Qt.Key.Key_Return)
    win.wait()
    assert win.settings()["leg_length_m"] == 0.657 and leg.text() == "0.657 m"
    assert win.doc.undo_stack.count() == 2
    # a value far below the step keeps three significant digits, not 0
    tau = _panel(win, "heading").widget("adaptive_rest_tau_s")
    tau.lineEdit().selectAll()
    qtbot.keyClicks(tau.lineEdit(), "0.0000123456")
    qtbot.keyClick(tau.lineEdit(), Qt.Key.Key_Return)
    win.wait()
    assert win.settings()["adaptive_rest_tau_s"] == 1.23e-05
    # a script's value is shown as it is set (the panel rounds what a user gives it)
    win.set_setting("leg_threshold", 118.567)
    assert thr.text() == "118.567 ADC counts"
