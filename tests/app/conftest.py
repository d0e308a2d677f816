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


def pytest_collection_modifyitems(items):
    """The offscreen platform warns that it cannot propagate size hints or raise a window
    (a tooltip's; it has no window manager); that says nothing about SIMS."""
    for item in items:
        if "tests/app/" in item.nodeid.replace("\\", "/"):
            item.add_marker(pytest.mark.qt_log_ignore("propagateSizeHints",
                                                      "does not support raise"))
