"""Hostile session files: whatever a session's fields hold, reading it gives a Session or
one SimsError naming the file, never another exception."""
import json
import os

import pytest
from hypothesis import HealthCheck, given, settings as hsettings
from hypothesis import strategies as st

from sims_core.errors import SimsError
from tests.conftest import SAMPLE

VALID = {
    "sims_session": 1, "saved_by": "sims test",
    "walk": {"log": {"path": os.path.join(SAMPLE, "walk.dat"), "relative": None},
             "photos": {"path": os.path.join(SAMPLE, "photos"), "relative": None}},
    "settings": {"leg_threshold": 100},
    "clock_offset_s": 12.5,
    "categories": [{"number": 1, "name": "one", "colour": "#112233", "visible": True}],
    "floor_plan": None,
    "constraints": {"pins": [{"viewpoint": 1, "x": 1.0, "y": 2.0}], "closed": True,
                    "same": [[2, 4]], "points": []},
    "view": {"selected_viewpoint": 0, "border": False, "highlight": None},
}

#: where a hostile value goes: a path of keys (and list indices) into VALID
PLACES = [("walk",), ("walk", "log"), ("walk", "log", "path"), ("walk", "photos"),
          ("settings",), ("settings", "leg_threshold"), ("clock_offset_s",), ("categories",),
          ("categories", 0), ("categories", 0, "number"), ("categories", 0, "name"),
          ("categories", 0, "colour"), ("floor_plan",), ("constraints",),
          ("constraints", "pins"), ("constraints", "pins", 0),
          ("constraints", "pins", 0, "x"), ("constraints", "same"),
          ("constraints", "same", 0), ("constraints", "closed"), ("constraints", "points"),
          ("view",), ("view", "highlight"), ("sims_session",)]

json_values = st.recursive(
    st.none() | st.booleans() | st.integers(-10 ** 400, 10 ** 400)
    | st.floats(allow_nan=False) | st.text(max_size=20),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner,
                                                                 max_size=4),
    max_leaves=12)


def _put(doc, place, value):
    node = doc
    for k in place[:-1]:
        node = node[k]
    node[place[-1]] = value


def _read(tmp_path, text):
    from app import session
    p = tmp_path / "hostile.sims.json"
    p.write_text(text)
    return session.read(str(p))


@hsettings(max_examples=300, deadline=None,
           suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(place=st.sampled_from(PLACES), value=json_values)
def test_any_value_anywhere_is_read_or_refused_in_one_line(tmp_path, place, value):
    doc = json.loads(json.dumps(VALID))
    _put(doc, place, value)
    try:
        _read(tmp_path, json.dumps(doc))
    except SimsError as e:
        assert str(e).startswith(str(tmp_path / "hostile.sims.json"))
        assert "\n" not in str(e)


@pytest.mark.parametrize("text, words", [
    ('{"sims_session": 1, "walk": {"log": "%s"}, "categories": 5}', "categories"),
    ('{"sims_session": 1, "walk": {"log": "%s"}, "categories": [{"number": 1e400, '
     '"name": "a", "colour": "#000000", "visible": true}]}', "category"),
    ('{"sims_session": 1, "walk": {"log": "%s"}, "clock_offset_s": ' + "9" * 400 + "}",
     "clock_offset_s"),
    ('{"sims_session": 1, "walk": {"log": {"path": null}}}', "no walk log"),
    ('{"sims_session": 1, "view": ' + "[" * 200000 + "]" * 200000 + "}",
     "nested too deeply"),
])
def test_the_hostile_sessions_found_are_refused_by_name(tmp_path, text, words):
    log = os.path.join(SAMPLE, "walk.dat")
    with pytest.raises(SimsError, match=words):
        _read(tmp_path, text.replace("%s", log) if "%s" in text else text)


def test_a_hostile_session_opened_in_the_window_says_why(tmp_path, qtbot):
    """Opening one in the window (as `sims gui hostile.json` does) showed no message."""
    from app.automation import open_window
    p = tmp_path / "bad.sims.json"
    p.write_text('{"sims_session": 1, "walk": {"log": {"path": null}}}')
    w = open_window(None)
    try:
        with pytest.raises(SimsError, match="bad.sims.json: damaged session file"):
            w.open(str(p))
        assert w.doc.walk is None
    finally:
        w.close()


def test_a_session_reopened_against_another_walk_is_refused(tmp_path, qtbot):
    """The log a session names was replaced by another walk's: its pinned clock offset,
    photos and pins belong to the first; the session says so instead of applying them.
    `sims report` of another walk's session likewise."""
    import shutil
    import subprocess
    from app.automation import open_window
    from sims_core import sim
    from tests.conftest import SIMS
    walk = tmp_path / "walk"
    shutil.copytree(SAMPLE, walk)
    w = open_window(str(walk), photos=str(walk / "photos"))
    try:
        s = w.save_session(tmp_path / "w.sims.json")
    finally:
        w.close()
    saved = json.load(open(s))["walk"]["log"]
    assert saved["size"] == os.path.getsize(walk / "walk.dat") and len(saved["sha256"]) == 64
    other = tmp_path / "other"
    sim.simulate(str(other), sim.SimOptions(seed=9, laps=1))
    r = subprocess.run([SIMS, "report", str(other), "--photos", str(other / "photos"),
                        "--session", s, "-o", str(tmp_path / "r.pdf")],
                       capture_output=True, text=True,
                       env={**os.environ, "QT_QPA_PLATFORM": "offscreen"})
    assert r.returncode == 1 and "saved for another walk log" in r.stderr
    shutil.copy(other / "walk.dat", walk / "walk.dat")        # the log replaced
    from app import session
    with pytest.raises(SimsError, match="saved for another walk log"):
        session.read(s)


def test_a_session_copied_with_its_walk_opens_the_copy_and_says_so(tmp_path):
    """The absolute path saved still exists (the originals), but the copy beside the
    session is what a copied session means."""
    import shutil
    from app.automation import open_window
    from app import session
    a = tmp_path / "a"
    shutil.copytree(SAMPLE, a / "walk")
    w = open_window(str(a / "walk"), photos=str(a / "walk" / "photos"))
    try:
        s = w.save_session(a / "w.sims.json")
    finally:
        w.close()
    b = tmp_path / "b"
    shutil.copytree(a, b)
    got = session.read(str(b / "w.sims.json"))
    assert got.log.startswith(str(b)) and got.photos.startswith(str(b))
    assert any("the copy beside the session" in n and str(b) in n for n in got.notes)
    assert session.read(s).notes == []
