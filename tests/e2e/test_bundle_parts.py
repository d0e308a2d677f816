"""The parts of the Linux download that run without building it (`make bundle-check` runs
the whole): install.sh into a scratch home and out again, and the bundle's stand-in for
Qt's OpenGL binding, which pyqtgraph imports but SIMS never uses."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys

import pytest

from tests.conftest import ROOT

pytestmark = pytest.mark.e2e
LINUX = os.path.join(ROOT, "installer", "linux")


def _unpacked(tmp_path):
    """The archive's layout (Makefile, bundle): sims/ with the program, share/, install.sh;
    the program here is a script that says its version."""
    top = tmp_path / "sims-0.1.0-linux-x86_64"
    (top / "sims" / "_internal" / "sims_core").mkdir(parents=True)
    prog = top / "sims" / "sims"
    prog.write_text("#!/bin/sh\necho 'sims 0.1.0'\n")
    prog.chmod(0o755)
    (top / "share").mkdir()
    for name in os.listdir(LINUX):
        if name.startswith("org.sims.Sims."):
            shutil.copy(os.path.join(LINUX, name), top / "share" / name)
    shutil.copy(os.path.join(LINUX, "install.sh"), top / "install.sh")
    return top


def _sh(args, home, **kw):
    env = {k: v for k, v in os.environ.items() if not k.startswith("XDG_")}
    env.update(HOME=str(home), PATH="/usr/bin:/bin", **kw)
    return subprocess.run(["sh", *map(str, args)], capture_output=True, text=True, env=env,
                          timeout=60)


def test_install_sh_installs_for_the_user_and_removes_everything_it_installed(tmp_path):
    top = _unpacked(tmp_path)
    home = tmp_path / "home"
    (home / ".local" / "share" / "applications").mkdir(parents=True)
    mine = home / ".local" / "share" / "applications" / "other.desktop"
    mine.write_text("[Desktop Entry]\n")                    # someone else's: untouched
    r = _sh([top / "install.sh"], home)
    assert r.returncode == 0, r.stderr
    local = home / ".local"
    assert "not on your PATH" in r.stdout                  # PATH has no ~/.local/bin here
    out = subprocess.run([str(local / "bin" / "sims")], capture_output=True, text=True)
    assert out.stdout.strip() == "sims 0.1.0"
    assert os.path.realpath(local / "bin" / "sims") == str(local / "lib" / "sims" / "sims")
    entry = local / "share" / "applications" / "org.sims.Sims.desktop"
    text = entry.read_text()
    assert f'Exec="{local}/lib/sims/sims" gui %f\n' in text
    assert f"TryExec={local}/lib/sims/sims\n" in text
    if shutil.which("desktop-file-validate"):
        v = subprocess.run(["desktop-file-validate", str(entry)], capture_output=True,
                           text=True)
        assert v.returncode == 0, v.stdout + v.stderr
    for rel in ("icons/hicolor/scalable/apps/org.sims.Sims.svg",
                "mime/packages/org.sims.Sims.xml", "metainfo/org.sims.Sims.metainfo.xml"):
        assert (local / "share" / rel).is_file(), rel

    again = _sh([top / "install.sh"], home)                # a second install replaces
    assert again.returncode == 0, again.stderr

    r = _sh([top / "install.sh", "--remove"], home)
    assert r.returncode == 0, r.stderr
    left = [os.path.join(d, f) for d, _, fs in os.walk(local) for f in fs
            if "org.sims" in f or "/lib/sims" in d or f == "sims"]
    assert left == [] and not os.path.lexists(local / "bin" / "sims")
    assert mine.read_text() == "[Desktop Entry]\n"


def test_install_sh_refuses_to_replace_a_sims_command_it_did_not_install(tmp_path):
    top = _unpacked(tmp_path)
    home = tmp_path / "home"
    (home / ".local" / "bin").mkdir(parents=True)
    theirs = home / ".local" / "bin" / "sims"
    theirs.write_text("#!/bin/sh\n")
    r = _sh([top / "install.sh"], home)
    assert r.returncode == 1 and "is not this installer's link" in r.stderr
    assert theirs.read_text() == "#!/bin/sh\n"
    assert not (home / ".local" / "lib" / "sims").exists()


def test_install_sh_leaves_a_folder_it_did_not_make_alone(tmp_path):
    top = _unpacked(tmp_path)
    home = tmp_path / "home"
    theirs = home / ".local" / "lib" / "sims"
    theirs.mkdir(parents=True)
    (theirs / "notes.txt").write_text("mine")
    for args in ([top / "install.sh"], [top / "install.sh", "--remove"]):
        r = _sh(args, home)
        assert r.returncode == 1 and "is not a SIMS this installer made" in r.stderr
        assert (theirs / "notes.txt").read_text() == "mine"


def test_install_sh_outside_the_unpacked_archive_says_so(tmp_path):
    shutil.copy(os.path.join(LINUX, "install.sh"), tmp_path / "install.sh")
    r = _sh([tmp_path / "install.sh"], tmp_path / "home")
    assert r.returncode == 1 and "run this from the unpacked archive" in r.stderr


QTOPENGL = r"""
import runpy, sys
class LeftOut:                        # the bundle: no PySide6.QtOpenGL to import
    def find_spec(self, name, path=None, target=None):
        if name == "PySide6.QtOpenGL":
            raise ImportError("not in the bundle")
sys.meta_path.insert(0, LeftOut())
runpy.run_path(sys.argv[1])
import pyqtgraph as pg
from PySide6 import QtWidgets
app = QtWidgets.QApplication([])
w = pg.PlotWidget()
w.plot([0, 1, 2], [0, 1, 0])
w.resize(200, 150)
w.show()
app.processEvents()
print(w.grab().width())
from pyqtgraph.graphicsItems import PlotCurveItem as m
try:
    m.QtOpenGL.QOpenGLBuffer
except AttributeError as e:
    print(e)
"""


def test_without_qts_opengl_binding_pyqtgraph_plots_and_a_use_says_why(tmp_path):
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen")
    r = subprocess.run([sys.executable, "-c", QTOPENGL,
                        os.path.join(ROOT, "installer", "rthook_qtopengl.py")],
                       capture_output=True, text=True, env=env, timeout=120, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    width, why = r.stdout.strip().splitlines()
    assert int(width) == 200
    assert why == ("PySide6.QtOpenGL.QOpenGLBuffer: Qt's OpenGL binding is not in this bundle "
                   "(SIMS draws without OpenGL)")
