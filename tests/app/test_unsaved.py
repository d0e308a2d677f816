"""No lost work: the modified mark, Save changes? before closing, opening or going live, and
undo over categories and the floor plan's alignment."""
import pytest
from PySide6.QtWidgets import QMessageBox

from tests.app.conftest import PHOTOS
from tests.conftest import SAMPLE


def test_the_title_marks_unsaved_work_and_saving_clears_it(win, tmp_path):
    mw = win.window
    assert not win.modified()
    win.set_setting("leg_threshold", 120)
    assert win.modified() and mw.windowTitle() == "SIMS — sample_walk *"
    win.undo()
    assert not win.modified()                       # back to what was opened
    win.set_category_colour(1, "#123456")
    assert win.modified()
    win.save_session(tmp_path / "s.sims.json")
    assert not win.modified()
    assert mw.windowTitle() == "SIMS — sample_walk"
    win.pin_viewpoint(0, 1.0, 1.0)
    assert win.modified()


def test_category_names_ticks_and_colours_are_undone(win):
    cats = win.doc.categories
    before = (cats[1].name, cats[1].colour, cats[1].visible)
    win.doc.set_category_name(1, "Fire exits")
    win.set_category_colour(1, "#aa0000")
    win.set_category_visible(1, False)
    assert (cats[1].name, cats[1].colour, cats[1].visible) == ("Fire exits", "#aa0000", False)
    for _ in range(3):
        win.undo()
    assert (cats[1].name, cats[1].colour, cats[1].visible) == before
    win.redo()
    assert cats[1].name == "Fire exits"


def test_the_floor_plans_alignment_is_undone(win, tmp_path):
    from PIL import Image
    plan_file = tmp_path / "plan.png"
    Image.new("RGB", (60, 40), (230, 235, 240)).save(plan_file)
    win.load_plan(plan_file)
    placed = win.doc.plan
    n = win.doc.undo_stack.count()
    win.doc.set_plan_alignment((0, 0), (0, 0), (30, 0), (3, 0))
    for k in range(5):                              # a drag: one step in all
        win.doc.set_plan_alignment((0, 0), (0, 0), (30, 0), (3 + k, 1), dragging=True)
    win.doc.end_plan_drag()
    assert win.doc.undo_stack.count() == n + 2
    win.undo()
    assert win.doc.plan.q1 == (3.0, 0.0)
    win.undo()
    assert win.doc.plan.q1 == placed.q1


@pytest.mark.parametrize("answer, kept", [(QMessageBox.StandardButton.Cancel, True),
                                          (QMessageBox.StandardButton.Discard, False)])
def test_closing_or_opening_with_unsaved_work_asks_first(win, monkeypatch, answer, kept):
    mw = win.window
    mw.quiet = False
    win.set_setting("leg_threshold", 120)
    asked = []

    def exec_(box):
        asked.append(box.text())
        return answer
    monkeypatch.setattr(QMessageBox, "exec", exec_)
    mw.open_path(SAMPLE, PHOTOS)
    win.wait()
    assert asked and "Save them before opening" in asked[0]
    assert "(settings)" in asked[0]                 # what the work is, and nothing else
    assert win.modified() == kept                   # Discard: the walk opened afresh
    assert (win.doc.undo_stack.count() > 0) == kept
    if kept:
        mw.close()
        assert len(asked) == 2 and mw.isVisible()   # Cancel keeps the window open
    mw.quiet = True


def test_a_session_opened_is_not_modified(win, tmp_path):
    win.set_setting("leg_threshold", 120)
    s = win.save_session(tmp_path / "s.sims.json")
    win.open(s)
    assert not win.modified()


def test_tuned_settings_stay_with_their_walk_unless_kept(qtbot, sample_copy):
    """A walk opened next starts with the default settings (the tuned ones are its
    session's); Settings ▸ Keep these settings carries them over when the user says so."""
    from app.automation import open_window
    w = open_window(SAMPLE, show=True)
    try:
        w.set_setting("leg_threshold", 123)
        w.open(sample_copy)
        assert w.settings()["leg_threshold"] == 110.0
        assert "starts with the default settings" in w.window.statusBar().currentMessage()
        w.set_setting("leg_threshold", 124)
        w.window.a_keep.setChecked(True)
        w.open(SAMPLE)
        assert w.settings()["leg_threshold"] == 124
        assert w.doc.undo_stack.count() == 0
        assert "starts with the settings of the last one" in \
            w.window.statusBar().currentMessage()
        # for that walk alone: the one after starts with the defaults again, and says so
        assert not w.window.a_keep.isChecked()
        w.open(sample_copy)
        assert w.settings()["leg_threshold"] == 110.0
        assert "starts with the default settings" in w.window.statusBar().currentMessage()
    finally:
        w.close()
    # never a switch left on across windows
    w = open_window(None)
    try:
        assert not w.window.a_keep.isChecked()
    finally:
        w.close()


def test_a_default_of_ones_own(qtbot, sample_copy):
    from app.automation import open_window
    w = open_window(SAMPLE)
    try:
        w.set_setting("leg_threshold", 131)
        w.window.make_default()
    finally:
        w.close()
    w = open_window(None)
    try:
        assert w.settings()["leg_threshold"] == 131       # a new window starts with it
        w.open(SAMPLE)
        w.set_setting("leg_threshold", 99)
        w.open(sample_copy)                              # and every walk opened anew
        assert w.settings()["leg_threshold"] == 131
        w.window.forget_default()
        w.open(SAMPLE)
        assert w.settings()["leg_threshold"] == 110.0
    finally:
        w.close()


@pytest.mark.parametrize("cat", [None, 1, 3, 4])
def test_a_sessions_highlight_is_restored_whichever_it_is(qtbot, tmp_path, cat):
    """The highlighted category (1-4, the pad's buttons, or none) comes back with the
    session; category 4 through a walk that has it."""
    import numpy as np
    import shutil
    from app.automation import open_window
    from sims_core.formats.walklog import decode_bytes, encode_records
    walk = tmp_path / "walk"
    shutil.copytree(SAMPLE, walk)
    rec = decode_bytes(open(walk / "walk.dat", "rb").read()).records.copy()
    from sims_core.formats.csvexport import snapshot_flags
    snaps = np.flatnonzero(snapshot_flags(rec))
    rec["category"][snaps[:4]] = 4                  # the first viewpoint's: category 4
    (walk / "walk.dat").write_bytes(encode_records(rec))
    w = open_window(walk)
    try:
        assert 4 in w.doc.categories
        w.doc.set_highlight(cat)
        s = w.save_session(tmp_path / "h.sims.json")
    finally:
        w.close()
    w = open_window(s)
    try:
        assert w.doc.highlight == cat
        combo = w.window.composite.highlight
        assert combo.currentData() == cat or (cat is None and combo.currentIndex() == 0)
    finally:
        w.close()


def test_save_changes_names_what_changed(win, tmp_path):
    """The question names the kinds of work not kept: the record alone is the record; an
    undone change is a change too; saved, nothing is left to name."""
    assert win.doc.changes() == []
    win.set_record("site", "Block C")
    assert win.doc.changes() == ["the inspection record"]
    win.set_category_colour(1, "#123456")
    win.set_setting("leg_threshold", 121)
    assert win.doc.changes() == ["settings", "categories", "the inspection record"]
    win.save_session(str(tmp_path / "s.sims.json"))
    assert win.doc.changes() == [] and not win.modified()
    win.undo()                                       # the setting, back to before the save
    assert win.doc.changes() == ["settings"] and win.modified()
