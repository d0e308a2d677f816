"""The window's tests: the real widgets on Qt's offscreen platform, driven by qtbot."""
import os
import shutil

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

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


@pytest.fixture
def win(qtbot):
    """The window on the sample walk with its photos, shown (offscreen)."""
    from app.automation import open_window
    w = open_window(SAMPLE, photos=PHOTOS, show=True)
    qtbot.waitExposed(w.window)
    w.wait()
    yield w
    w.close()


@pytest.fixture
def thesis_win(qtbot):
    """The window on the sample walk with the thesis's settings (Settings ▸ Preset: Thesis
    before the walk opens: no undo step): for the tests of the thesis's own detectors and
    filters, whose constants SIMS's defaults have since replaced where they measured
    better."""
    from app.automation import open_window
    from sims_core.settings import preset
    w = open_window(None, show=True)
    w.doc.settings = preset("thesis")
    w.open(SAMPLE, PHOTOS)
    qtbot.waitExposed(w.window)
    w.wait()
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
