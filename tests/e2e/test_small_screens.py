"""The first window fits the screen (issue 26): on a 1366 × 768 X screen, and at scale
factor 2 on it (683 × 384 logical pixels), the window lies within the available area and
the route keeps a fair share of it (the docks' panels scroll first)."""
import json
import os
import subprocess
import sys

import pytest

from tests.conftest import ROOT, SAMPLE
from tests.e2e.test_window_xvfb import running_xvfb

pytestmark = pytest.mark.e2e

MEASURE = r"""
import json, sys
from app.automation import open_window
from PySide6.QtWidgets import QApplication
w = open_window(sys.argv[1], show=True)
w.wait()
for _ in range(30):
    QApplication.processEvents()
mw = w.window
g = QApplication.primaryScreen().availableGeometry()
f = mw.frameGeometry()
from PySide6.QtWidgets import QToolBar
tb = mw.findChild(QToolBar, "mainToolbar")
hidden = [a.objectName() for a in tb.actions()
          if not a.isSeparator() and tb.widgetForAction(a) is not None
          and not tb.widgetForAction(a).isVisible()]
print(json.dumps({"overflow": hidden, "avail": [g.x(), g.y(), g.width(), g.height()],
                  "frame": [f.x(), f.y(), f.width(), f.height()],
                  "route": [mw.route.width(), mw.route.height()],
                  "status": mw.statusBar().isVisible()}))
w.close()
"""


@pytest.fixture
def small_x():
    with running_xvfb("1366x768") as display:
        yield display


@pytest.mark.parametrize("scale", ["1", "2"])
def test_the_first_window_fits_a_small_screen(small_x, tmp_path, scale):
    env = {**os.environ, "DISPLAY": small_x, "QT_QPA_PLATFORM": "xcb",
           "QT_SCALE_FACTOR": scale, "SIMS_PREFS": str(tmp_path / "prefs.ini")}
    r = subprocess.run([sys.executable, "-c", MEASURE, SAMPLE], capture_output=True,
                       text=True, env=env, cwd=ROOT, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    got = json.loads(r.stdout.strip().splitlines()[-1])
    ax, ay, aw, ah = got["avail"]
    fx, fy, fw, fh = got["frame"]
    assert (aw, ah) == ((1366, 768) if scale == "1" else (683, 384))
    assert ax <= fx and ay <= fy and fx + fw <= ax + aw and fy + fh <= ay + ah, got
    rw, rh = got["route"]
    assert rw >= 0.4 * fw and rh >= 0.3 * fh, got
    assert got["status"]
    assert got["overflow"] == [], got                  # every toolbar button on the bar
