"""The window's tests: the real widgets on Qt's offscreen platform, driven by qtbot."""
import os
import shutil

# Qt's offscreen platform with a desktop's screen (its own is 800 x 800, where the window,
# which fits its screen, leaves the route a sliver); small screens are tested on a real X
# screen of that size (tests/e2e/test_small_screens.py)
OFFSCREEN = os.path.join(os.path.dirname(os.path.dirname(__file__)), "data",
                         "offscreen-1920x1080.json")
os.environ.setdefault("QT_QPA_PLATFORM", f"offscreen:configfile={OFFSCREEN}")

import pytest  # noqa: E402

from tests.conftest import SAMPLE  # noqa: E402

PHOTOS = os.path.join(SAMPLE, "photos")


@pytest.fixture(autouse=True)
def _private_prefs(tmp_path, monkeypatch):
    """Never read or write the user's own preferences."""
    monkeypatch.setenv("SIMS_PREFS", str(tmp_path / "prefs.ini"))


@pytest.fixture
def sample_copy(tmp_path):
    """A copy of the sample walk (for tests that try to write over its files)."""
    d = tmp_path / "walk"
    shutil.copytree(SAMPLE, d)
    return d


def open_sample(qtbot, settings=None):
    """The window on the sample walk with its photos, shown (offscreen); with `settings`
    given, those in force before the walk opens (no undo step)."""
    from app.automation import open_window
    w = open_window(None if settings is not None else SAMPLE, photos=PHOTOS, show=True)
    if settings is not None:
        w.doc.settings = settings
        w.open(SAMPLE, PHOTOS)
    qtbot.waitExposed(w.window)
    w.wait()
    return w


@pytest.fixture
def default_win(qtbot):
    """The window on the sample walk with its photos and SIMS's defaults, shown
    (offscreen)."""
    w = open_sample(qtbot)
    yield w
    w.close()


@pytest.fixture
def win(default_win):
    """The window of the tests (a test module may take `thesis_win` for it instead)."""
    return default_win


@pytest.fixture
def thesis_win(qtbot):
    """The window on the sample walk with the thesis's settings (Settings ▸ Preset: Thesis
    before the walk opens: no undo step): for the tests of the thesis's own detectors and
    filters, whose constants SIMS's defaults have since replaced where they measured
    better."""
    from sims_core.settings import preset
    w = open_sample(qtbot, preset("thesis"))
    assert w.doc.undo_stack.count() == 0 and w.window.preset_label.text() == "Settings: thesis"
    yield w
    w.close()


def pytest_collection_modifyitems(items):
    """The offscreen platform warns that it cannot propagate size hints or raise a window
    (a tooltip's; it has no window manager); that says nothing about SIMS."""
    for item in items:
        if "tests/app/" in item.nodeid.replace("\\", "/"):
            item.add_marker(pytest.mark.qt_log_ignore("propagateSizeHints",
                                                      "does not support raise"))
