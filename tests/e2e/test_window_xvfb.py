"""The real window on a real X server: `sims demo` under Xvfb with Qt's xcb platform, a
screenshot kept in test-artifacts/ and checked not blank."""
import contextlib
import os
import shutil
import subprocess
import sys
import time

import numpy as np
import pytest

from tests.conftest import ROOT

pytestmark = pytest.mark.e2e

ARTIFACTS = os.path.join(ROOT, "test-artifacts")
RUN_DEMO = r"""
import sys
from sims_core.cli import main as m
sys.exit(m.main(["demo"]))
"""


def _free_display():
    # each pytest-xdist worker looks in a range of its own, so two never take the same number
    worker = os.environ.get("PYTEST_XDIST_WORKER", "gw0")
    first = 91 + 50 * (int(worker[2:]) if worker[2:].isdigit() else 0)
    for n in range(first, first + 49):
        if not os.path.exists(f"/tmp/.X11-unix/X{n}") and not os.path.exists(f"/tmp/.X{n}-lock"):
            return n
    pytest.skip("no free X display number")


def _wait(cond, timeout, what):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        v = cond()
        if v:
            return v
        time.sleep(0.1)
    raise AssertionError(f"timed out waiting for {what}")


@contextlib.contextmanager
def running_xvfb(size: str = "1600x1000"):
    """A real X server of one screen of `size` on a free display; its name (":N")."""
    if shutil.which("Xvfb") is None:
        pytest.skip("Xvfb is not installed (make test installs it)")
    n = _free_display()
    proc = subprocess.Popen(["Xvfb", f":{n}", "-screen", "0", f"{size}x24", "-nolisten", "tcp"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        _wait(lambda: os.path.exists(f"/tmp/.X11-unix/X{n}") or proc.poll() is not None, 15,
              "Xvfb to start")
        if proc.poll() is not None:
            pytest.fail(f"Xvfb did not start: {proc.stderr.read().decode()[-500:]}")
        yield f":{n}"
    finally:
        proc.terminate()
        try:
            proc.wait(5)
        except subprocess.TimeoutExpired:
            proc.kill()


@pytest.fixture
def xvfb():
    with running_xvfb() as display:
        yield display


def _window_id(display, env):
    if shutil.which("xdotool") is None:
        return None
    r = subprocess.run(["xdotool", "search", "--name", "^SIMS — sample_walk$"], env=env,
                       capture_output=True, text=True)
    ids = r.stdout.split()
    return ids[0] if ids else None


def test_sims_demo_shows_the_sample_walk_on_a_real_x_server(xvfb, tmp_path):
    from PIL import Image, ImageStat
    os.makedirs(ARTIFACTS, exist_ok=True)
    ignore = os.path.join(ARTIFACTS, ".gitignore")
    if not os.path.exists(ignore):          # kept for people, never committed
        with open(ignore, "w") as f:
            f.write("*\n")
    shot = os.path.join(ARTIFACTS, "window-xvfb.png")
    if os.path.exists(shot):
        os.remove(shot)
    env = dict(os.environ, DISPLAY=xvfb, QT_QPA_PLATFORM="xcb",
               SIMS_PREFS=str(tmp_path / "prefs.ini"))
    env.pop("WAYLAND_DISPLAY", None)
    for tool in ("xdotool", "import"):        # make test installs both (system-deps.sh)
        if shutil.which(tool) is None:
            pytest.fail(f"{tool} is not installed: run make test (scripts/system-deps.sh "
                        f"installs xdotool and imagemagick)")
    app = subprocess.Popen([sys.executable, "-c", RUN_DEMO], cwd=ROOT, env=env,
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE)

    def marker_colours(path):
        """Which of the markers' category colours (Okabe-Ito vermillion, blue) a grab shows."""
        with Image.open(path) as im:
            px = np.asarray(im.convert("RGB")).reshape(-1, 3).astype(int)
        r, g, b = px[:, 0], px[:, 1], px[:, 2]
        vermillion = (np.abs(r - 0xD5) < 10) & (np.abs(g - 0x5E) < 10) & (b < 12)
        blue = (r < 10) & (np.abs(g - 0x72) < 10) & (np.abs(b - 0xB2) < 10)
        return bool(vermillion.any()), bool(blue.any())

    def grabbed_with_markers():
        """A grab of the screen once the walk has drawn: both categories' markers show (a grab
        can catch the window half painted, so one colour alone is not enough)."""
        if app.poll() is not None:
            return "exit"
        subprocess.run(["import", "-display", xvfb, "-window", "root", shot], env=env,
                       check=True, timeout=30)
        return all(marker_colours(shot))
    try:
        wid = _wait(lambda: _window_id(xvfb, env) or (app.poll() is not None and "exit"),
                    60, "the SIMS window")
        assert wid != "exit", app.stderr.read().decode()[-2000:]
        name = subprocess.run(["xdotool", "getwindowname", wid], env=env,
                              capture_output=True, text=True).stdout.strip()
        assert name == "SIMS — sample_walk"
        got = _wait(grabbed_with_markers, 60, "the walk drawn in the window")
        assert got != "exit", app.stderr.read().decode()[-2000:]
    finally:
        app.terminate()
        try:
            app.wait(10)
        except subprocess.TimeoutExpired:
            app.kill()
    with Image.open(shot) as im:
        rgb = im.convert("RGB")
        stat = ImageStat.Stat(rgb)
        assert max(stat.stddev) > 20, f"blank screenshot: {stat.stddev}"
        colours = rgb.resize((400, 250)).getcolors(100000)
        assert colours is not None and len(colours) > 200
    # the category colours of the markers are on screen (Okabe-Ito vermillion and blue)
    assert marker_colours(shot) == (True, True)
