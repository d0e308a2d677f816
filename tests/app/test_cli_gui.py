"""`sims gui`, `sims demo` and `sims report` (sims_core/cli/gui.py), through the real `sims`
entry point (with the window's subcommands added when main.py does not add them yet)."""
import json
import os
import subprocess
import sys

import pytest

from tests.app.conftest import PHOTOS
from tests.conftest import ROOT, SAMPLE

RUN_SIMS = r"""
import sys
from sims_core.cli import main as m
sys.exit(m.main(sys.argv[1:]))
"""


def sims(*args, env=None, timeout=120):
    e = dict(os.environ if env is None else env)
    return subprocess.run([sys.executable, "-c", RUN_SIMS, *map(str, args)], cwd=ROOT, env=e,
                          capture_output=True, text=True, timeout=timeout)


def _no_display_env(tmp_path):
    env = {k: v for k, v in os.environ.items()
           if k not in ("DISPLAY", "WAYLAND_DISPLAY", "QT_QPA_PLATFORM")}
    env["SIMS_PREFS"] = str(tmp_path / "prefs.ini")
    return env


@pytest.mark.parametrize("args", [("gui",), ("gui", SAMPLE), ("demo",)])
def test_without_a_display_one_line_says_how_to_run_offscreen(tmp_path, args):
    if not sys.platform.startswith("linux"):
        pytest.skip("the display check is for Linux")
    r = sims(*args, env=_no_display_env(tmp_path))
    assert r.returncode == 1
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert "no display" in lines[0] and "QT_QPA_PLATFORM=offscreen" in lines[0]
    assert "Traceback" not in r.stderr and "Aborted" not in r.stderr


def test_gui_names_a_missing_path(tmp_path):
    r = sims("gui", tmp_path / "nowhere.dat", env=_no_display_env(tmp_path))
    assert r.returncode == 1 and "nowhere.dat: no such file" in r.stderr


def test_help_lists_the_window_commands_without_loading_qt():
    probe = RUN_SIMS.replace("sys.exit(m.main(sys.argv[1:]))",
                             "m.build_parser().format_help()\n"
                             "print(any(k.startswith(('PySide6', 'pyqtgraph', 'app')) "
                             "for k in sys.modules))")
    r = subprocess.run([sys.executable, "-c", probe], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout.strip() == "False", r.stderr
    h = sims("--help")
    assert "gui" in h.stdout and "demo" in h.stdout and "report" in h.stdout


def test_sims_report_makes_the_pdf_offscreen(tmp_path):
    out = tmp_path / "walk.pdf"
    env = _no_display_env(tmp_path)           # no display at all: report needs none
    r = sims("report", SAMPLE, "--photos", PHOTOS, "-o", out, env=env)
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary["viewpoints"] == 20 and summary["photos_matched"] == 30
    assert out.read_bytes().startswith(b"%PDF")
    info = subprocess.run(["pdfinfo", str(out)], capture_output=True, text=True, check=True)
    assert int(info.stdout.split("Pages:")[1].split()[0]) >= 12
    assert "[" in r.stderr and "viewpoint" in r.stderr       # progress on stderr


def test_sims_report_uses_the_session(tmp_path, win):
    from PIL import Image
    plan = tmp_path / "plan.png"
    Image.new("RGB", (400, 300), (200, 220, 240)).save(plan)
    win.set_setting("method", "compass")
    win.set_category_visible(1, False)
    win.load_plan(plan)
    session = tmp_path / "s.sims.json"
    win.save_session(session)
    out = tmp_path / "r.pdf"
    r = sims("report", SAMPLE, "--photos", PHOTOS, "-o", out, "--session", session,
             env=_no_display_env(tmp_path))
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary["method"] == "compass" and summary["floor_plan"] == str(plan)
    text = subprocess.run(["pdftotext", str(out), "-"], capture_output=True, text=True).stdout
    assert "compass" in text and "plan.png" in text


def test_sims_report_refuses_to_write_over_the_log(sample_copy):
    log = sample_copy / "walk.dat"
    before = log.read_bytes()
    r = sims("report", log, "--photos", sample_copy / "photos", "-o", log)
    assert r.returncode == 1 and "input" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert log.read_bytes() == before
