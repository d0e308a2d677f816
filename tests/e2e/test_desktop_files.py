"""The Linux desktop integration files in installer/linux/ pass their validators, and the MIME
types really recognise a walk log (by name and by its record magic) and a session."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest

from tests.conftest import ROOT, SAMPLE

pytestmark = pytest.mark.e2e

LINUX = os.path.join(ROOT, "installer", "linux")
APP_ID = "org.sims.Sims"
DESKTOP = os.path.join(LINUX, APP_ID + ".desktop")
METAINFO = os.path.join(LINUX, APP_ID + ".metainfo.xml")
MIME = os.path.join(LINUX, APP_ID + ".mime.xml")
ICON = os.path.join(LINUX, APP_ID + ".svg")


def _tool(name):
    path = shutil.which(name)
    if path is None:
        pytest.skip(f"{name} is not installed (make system-deps)")
    return path


def _ok(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, f"{' '.join(cmd)}:\n{r.stdout}{r.stderr}"
    return r.stdout + r.stderr


def test_the_desktop_file_validates_and_opens_walks_and_sessions():
    out = _ok([_tool("desktop-file-validate"), DESKTOP])
    assert "error" not in out.lower(), out
    entry = dict(line.split("=", 1) for line in open(DESKTOP, encoding="utf-8")
                 if "=" in line and not line.startswith("#"))
    assert entry["Exec"].strip() == "sims gui %f"
    assert entry["Icon"].strip() == APP_ID
    assert entry["Categories"].strip().endswith(";")
    assert set(entry["MimeType"].strip().rstrip(";").split(";")) == {
        "application/x-sims-walk-log", "application/x-sims-session"}


def test_the_metainfo_validates_and_names_the_desktop_file():
    out = _ok([_tool("appstreamcli"), "validate", "--no-net", METAINFO])
    assert "E:" not in out and "W:" not in out, out
    root = ET.parse(METAINFO).getroot()
    assert root.findtext("id") == APP_ID
    assert root.findtext("launchable") == os.path.basename(DESKTOP)


@pytest.mark.parametrize("path", [DESKTOP.replace(".desktop", ".metainfo.xml"), MIME, ICON])
def test_the_xml_files_are_well_formed(path):
    ET.parse(path)  # raises on malformed XML
    if shutil.which("xmllint"):
        _ok(["xmllint", "--noout", path])


def test_the_icon_renders_to_a_non_blank_picture():
    probe = f"""
import sys
from PySide6.QtGui import QGuiApplication, QImage, QPainter, QColor
from PySide6.QtSvg import QSvgRenderer
app = QGuiApplication(sys.argv)
r = QSvgRenderer({ICON!r})
assert r.isValid(), "invalid SVG"
img = QImage(64, 64, QImage.Format_ARGB32); img.fill(0)
p = QPainter(img); r.render(p); p.end()
colours = {{img.pixel(x, y) for x in range(64) for y in range(64)}}
print(len(colours))
"""
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen")
    r = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, env=env,
                       timeout=60)
    assert r.returncode == 0, r.stderr
    assert int(r.stdout.split()[-1]) > 10, "the icon renders (nearly) blank"


def test_the_mime_types_recognise_walk_logs_and_sessions(tmp_path):
    data = tmp_path / "share"
    (data / "mime" / "packages").mkdir(parents=True)
    shutil.copy(MIME, data / "mime" / "packages")
    _ok([_tool("update-mime-database"), str(data / "mime")])

    unnamed = tmp_path / "log_without_extension"
    with open(os.path.join(SAMPLE, "walk.dat"), "rb") as f:
        unnamed.write_bytes(f.read(4096))
    noise = tmp_path / "noise"
    noise.write_bytes(bytes(range(256)) * 2)
    session = tmp_path / "visit.sims.json"
    session.write_text("{}")
    probe = """
import sys
from PySide6.QtCore import QMimeDatabase
db = QMimeDatabase()
for f in sys.argv[1:]:
    print(db.mimeTypeForFile(f).name())
"""
    env = dict(os.environ, XDG_DATA_DIRS=f"{data}:/usr/share",
               XDG_DATA_HOME=str(tmp_path / "no-user-data"), QT_QPA_PLATFORM="offscreen")
    r = subprocess.run([sys.executable, "-c", probe, os.path.join(SAMPLE, "walk.dat"),
                        str(unnamed), str(noise), str(session)],
                       capture_output=True, text=True, env=env, timeout=60)
    assert r.returncode == 0, r.stderr
    by_name, by_magic, other, sess = r.stdout.split()
    assert by_name == "application/x-sims-walk-log"
    assert by_magic == "application/x-sims-walk-log"  # no extension: the AB AB record ends
    assert other != "application/x-sims-walk-log"
    assert sess == "application/x-sims-session"
