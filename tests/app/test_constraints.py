"""The route's constraints in the window: pins (dragged or typed), the closed walk, same
places; undo, sessions, the report and the automation surface."""
import json
import os
import subprocess

import numpy as np
import pytest
from PySide6.QtCore import QEvent, QPointF, Qt
from PySide6.QtGui import QMouseEvent
from PySide6.QtWidgets import QApplication

from sims_core.errors import SimsError
from tests.conftest import SAMPLE, SIMS


def _mouse(widget, kind, pt, buttons, mods=Qt.KeyboardModifier.NoModifier):
    types = {"press": QEvent.Type.MouseButtonPress, "move": QEvent.Type.MouseMove,
             "release": QEvent.Type.MouseButtonRelease}
    button = Qt.MouseButton.NoButton if kind == "move" else Qt.MouseButton.LeftButton
    ev = QMouseEvent(types[kind], QPointF(pt), widget.mapToGlobal(QPointF(pt)), button,
                     buttons, mods)
    QApplication.sendEvent(widget, ev)


def _drag(win, qtbot, a, b, moves=12, mods=Qt.KeyboardModifier.NoModifier):
    vp = win.window.route.plot.viewport()
    held = Qt.MouseButton.LeftButton
    _mouse(vp, "move", a, Qt.MouseButton.NoButton, mods)
    _mouse(vp, "press", a, held, mods)
    for k in range(1, moves + 1):
        _mouse(vp, "move", a + (b - a) * (k / moves), held, mods)
        qtbot.wait(5)
    _mouse(vp, "release", b, Qt.MouseButton.NoButton, mods)
    win.wait()


def test_pins_closed_and_same_place_correct_what_the_window_gives(win):
    before = win.process_json()
    assert before["units"] == "m" and "constraints" not in before
    win.pin_viewpoint(0, 1.0, 1.5)
    win.pin_viewpoint(10, 1.0, 1.6)
    win.set_closed(True)
    win.same_place(1, 3)
    pj = win.process_json()
    assert [c["kind"] for c in pj["constraints"]] == ["pin", "pin", "closed", "same"]
    assert all(c["residual"] < 0.05 for c in pj["constraints"])
    assert pj["viewpoints"][0]["x"] == pytest.approx(1.0, abs=0.01)
    assert pj["uncorrected"]["viewpoints"][0] == {k: before["viewpoints"][0][k]
                                                  for k in ("x", "y")}
    m = win.markers()
    assert (m[10]["x"], m[10]["y"]) == pytest.approx((1.0, 1.6), abs=0.01)
    # the panel lists each with its residual, numbered as the window numbers viewpoints
    rows = win.window.constraints.rows()
    assert rows[0][0] == "viewpoint 1 pinned at (1.00, 1.50) m" and rows[0][1].endswith(" m")
    assert rows[3][0] == "viewpoints 2 and 4 are the same place"
    assert win.window.constraints.closed.isChecked()
    assert "corrected with 4 constraints" in win.summary()
    # the view draws the route as walked beneath, and rings the pinned markers
    fig = win.window.route.figure
    assert fig.walked.isVisible() and len(fig.pins.data) == 2
    win.window.constraints.show_walked.setChecked(False)
    assert not fig.walked.isVisible()
    # each constraint was one step of the undo stack
    for k in (3, 2, 1, 0):
        win.undo()
        assert len(win.process_json().get("constraints", [])) == k
    assert win.process_json()["viewpoints"] == before["viewpoints"]
    assert not win.window.constraints.closed.isChecked() and len(fig.pins.data) == 0
    win.redo()
    assert len(win.process_json()["constraints"]) == 1


def test_dragging_a_marker_pins_it_in_one_undoable_step(win, qtbot):
    route = win.window.route
    vp = win.doc.processed.route.viewpoints[4]
    target = (vp.x + 0.8, vp.y - 0.5)
    n = win.doc.undo_stack.count()
    _drag(win, qtbot, route.data_to_widget(vp.x, vp.y), route.data_to_widget(*target))
    assert win.doc.undo_stack.count() == n + 1
    assert win.doc.constraints.pinned(4) == pytest.approx(target, abs=0.05)
    m = win.markers()[4]
    assert (m["x"], m["y"]) == pytest.approx(target, abs=0.05)
    assert "pinned" in win.window.statusBar().currentMessage()
    win.undo()
    assert not win.doc.constraints and win.markers()[4]["x"] == pytest.approx(vp.x)
    # a drag that starts off the markers pans the view, as before
    r0 = route.vb.viewRange()
    _drag(win, qtbot, route.data_to_widget(-1.8, 3.4), route.data_to_widget(-1.0, 3.0))
    assert not win.doc.constraints and route.vb.viewRange() != r0


def test_shift_dragging_the_route_pins_that_point_of_it(win, qtbot):
    route = win.window.route
    r = win.doc.processed.route
    k = 30                                      # the position after step 30
    x, y = float(r.x[k - 1]), float(r.y[k - 1])
    if win.window.route.marker_at(QPointF(x, y), 30) >= 0:
        k, x, y = 27, float(r.x[26]), float(r.y[26])
    target = (x - 0.6, y + 0.4)
    _drag(win, qtbot, route.data_to_widget(x, y), route.data_to_widget(*target),
          mods=Qt.KeyboardModifier.ShiftModifier)
    (node, px, py), = win.doc.constraints.points
    assert node == k and (px, py) == pytest.approx(target, abs=0.05)
    c = win.doc.processed.route
    assert (c.x[k - 1], c.y[k - 1]) == pytest.approx(target, abs=0.05)
    rows = win.constraints()
    assert rows[0]["kind"] == "point" and f"after step {k}" in rows[0]["text"]
    panel = win.window.constraints
    panel.tree.setCurrentItem(panel.tree.topLevelItem(0))
    panel.remove.click()
    win.wait()
    assert not win.doc.constraints


def test_typed_pin_and_same_place_from_the_panel(win, qtbot, monkeypatch):
    from app.panels import constraints as panel_mod
    panel = win.window.constraints
    win.select_viewpoint(2)
    assert panel.pin.isEnabled() and panel.same.isEnabled()

    def accept(self):
        self.x.setValue(2.5)
        self.y.setValue(-1.25)
        return panel_mod.QDialog.DialogCode.Accepted
    monkeypatch.setattr(panel_mod.PinDialog, "exec", accept)
    panel.pin.click()
    win.wait()
    assert win.doc.constraints.pinned(2) == (2.5, -1.25)
    panel.other.setValue(5)
    panel.same.click()
    win.wait()
    assert win.doc.constraints.same == ((2, 4),)
    # remove the pin from the list
    panel.tree.setCurrentItem(panel.tree.topLevelItem(0))
    panel.remove.click()
    win.wait()
    assert win.doc.constraints.pins == () and win.doc.constraints.same == ((2, 4),)
    # a same place with itself is a message, and nothing changes
    panel.other.setValue(3)
    panel.same.click()
    win.wait()
    assert win.doc.constraints.same == ((2, 4),)
    assert any("same place as itself" in m for m in win.window.messages)


def test_constraints_are_saved_in_the_session_and_printed_in_the_report(win, tmp_path):
    win.pin_viewpoint(0, 1.0, 1.5)
    win.pin_viewpoint(10, 1.0, 1.6)
    win.set_closed(True)
    s = win.save_session(tmp_path / "w.sims.json")
    saved = json.load(open(s))["constraints"]
    assert saved["closed"] and [p["viewpoint"] for p in saved["pins"]] == [0, 10]
    pdf = win.export_report(tmp_path / "r.pdf")
    text = subprocess.run(["pdftotext", "-layout", pdf, "-"], capture_output=True,
                          text=True).stdout
    assert "Route corrected" in text and "viewpoint 1 pinned at (1.00, 1.50) m" in text
    want = win.process_json()
    win.close()
    from app.automation import open_window
    again = open_window(s)
    try:
        assert again.process_json()["constraints"] == want["constraints"]
        assert again.doc.undo_stack.count() == 0
    finally:
        again.close()
    # sims report of the session prints the same
    r = subprocess.run([SIMS, "report", SAMPLE, "--photos", os.path.join(SAMPLE, "photos"),
                        "--session", s, "-o", str(tmp_path / "c.pdf")],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    text = subprocess.run(["pdftotext", "-layout", str(tmp_path / "c.pdf"), "-"],
                          capture_output=True, text=True).stdout
    assert "Route corrected" in text


def test_a_session_with_damaged_constraints_is_refused_and_the_walk_stays(win, tmp_path):
    s = win.save_session(tmp_path / "w.sims.json")
    data = json.load(open(s))
    data["constraints"] = {"pins": [{"viewpoint": 1, "x": "east", "y": 2}]}
    bad = tmp_path / "bad.sims.json"
    bad.write_text(json.dumps(data))
    with pytest.raises(SimsError, match="bad.sims.json: damaged session file "
                                        r"\(constraints\): a pin's coordinate"):
        win.open(str(bad))
    assert win.doc.processed is not None and win.doc.name == "sample_walk"


def test_constraints_that_no_longer_apply_leave_the_route_as_walked_and_say_so(win):
    win.pin_viewpoint(19, 0.0, 0.0)
    assert win.process_json()["constraints"]
    # stricter step levels: the walk has fewer viewpoints, and no viewpoint 20
    win.set_setting("step_calibration", "fixed")
    win.set_setting("leg_threshold", 255)
    pj = win.process_json()
    if len(pj["viewpoints"]) > 19:
        pytest.skip("the walk kept its viewpoints")
    assert "constraints" not in pj
    assert any(p.kind == "route correction" and "viewpoint 19 does not exist" in p.text
               for p in win.doc.problems)
    win.undo()
    win.undo()
    assert win.process_json()["constraints"]


def test_suggested_revisits_are_accepted_or_rejected_by_the_user(win):
    panel = win.window.constraints
    found = win.suggest_revisits()
    assert len(found) >= 10 and not win.doc.constraints        # nothing applied
    first, second = (tuple(f["viewpoints"]) for f in found[:2])
    assert panel.suggestions.topLevelItemCount() == len(found)
    panel.suggestions.setCurrentItem(panel.suggestions.topLevelItem(0))
    panel.accept.click()
    win.wait()
    assert win.doc.constraints.same == (first,)
    assert panel.suggestions.topLevelItemCount() == len(found) - 1
    panel.suggestions.setCurrentItem(panel.suggestions.topLevelItem(0))
    panel.reject.click()
    win.wait()
    assert win.doc.constraints.same == (first,)
    again = win.suggest_revisits()
    assert first not in [tuple(f["viewpoints"]) for f in again]      # tied now
    assert second not in [tuple(f["viewpoints"]) for f in again]     # rejected
    win.undo()
    assert not win.doc.constraints


def test_revisits_without_photos_say_what_is_needed(qtbot, tmp_path):
    import shutil
    from app.automation import open_window
    shutil.copy(os.path.join(SAMPLE, "walk.dat"), tmp_path / "walk.dat")   # no photos
    w = open_window(str(tmp_path / "walk.dat"), show=True)
    try:
        with pytest.raises(SimsError, match="open the walk's photo folder first"):
            w.suggest_revisits()
        assert w.window.constraints.suggest.isEnabled()
    finally:
        w.close()


def test_ctrl_click_picks_the_second_viewpoint_of_a_same_place(win, qtbot):
    route = win.window.route
    win.select_viewpoint(1)
    vp = win.doc.processed.route.viewpoints[3]
    pt = route.data_to_widget(vp.x, vp.y).toPoint()
    qtbot.mouseClick(route.plot.viewport(), Qt.MouseButton.LeftButton,
                     Qt.KeyboardModifier.ControlModifier, pt)
    win.wait()
    assert win.doc.selected == 1 and win.window.constraints.other.value() == 4
    win.window.constraints.same.click()
    win.wait()
    assert win.doc.constraints.same == ((1, 3),)
