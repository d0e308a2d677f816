"""A non-editable install: `pip install` of a built wheel into a fresh virtual environment.

The wheel is built from the checkout, installed without its dependencies into a new venv
(the dependencies come from the test's own environment through a .pth line, so nothing is
downloaded again), and that venv's `sims` decodes and processes the sample walk it carries
as package data. Every path must be inside the new venv, none in the checkout.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import sysconfig
import zipfile

import pytest

from tests.conftest import ROOT

pytestmark = pytest.mark.e2e

PROBE = ("from sims_core.resources import resource; import sims_core.photos.exif as e; "
         "print(resource('sample_walk', 'walk.dat')); print(e.CAMERA_TABLE); "
         "print(resource('sample_walk', 'photos')); print(resource('sample_walk', 'reference.txt'))")


def _run(cmd, **kw):
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=240, **kw)
    assert r.returncode == 0, f"{cmd} failed:\n{r.stdout}\n{r.stderr}"
    return r


@pytest.fixture(scope="module")
def venv(tmp_path_factory):
    import shutil
    tmp = tmp_path_factory.mktemp("install")
    wheels = tmp / "wheels"
    # from a copy of the checkout: setuptools builds in the source's build/ folder and packs
    # whatever an earlier build left there, and the test writes nothing into the checkout
    src = tmp / "src"
    shutil.copytree(ROOT, src, symlinks=True, ignore=shutil.ignore_patterns(
        ".git", ".venv", "build", "dist", "bench-data", "mutants", "*.egg-info",
        "__pycache__", "_kernels_aot*", ".hypothesis", ".pytest_cache", "walks", "tagged",
        "test-artifacts"))
    # built with the project's own build requirements (build isolation; pip caches them)
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--disable-pip-version-check",
          "-q", "-w", str(wheels), str(src)])
    (wheel,) = wheels.glob("sims-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    for shipped in ("sims_core/_resources/cameras.json",
                    "sims_core/_resources/sample_walk/walk.dat",
                    "sims_core/_resources/sample_walk/reference.txt",
                    "sims_core/_resources/sample_walk/photos/SAM_0001.JPG"):
        assert shipped in names, f"{shipped} is not in the wheel"

    env_dir = tmp / "venv"
    _run([sys.executable, "-m", "venv", "--system-site-packages", str(env_dir)])
    py = env_dir / "bin" / "python"
    site = _run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"])
    # the dependencies (PySide6, numba, ...) from this test's environment, after the venv's own
    # site-packages; that folder's .pth files (the editable install's finder) are not run
    (open(os.path.join(site.stdout.strip(), "sims-test-deps.pth"), "w")
     .write(sysconfig.get_paths()["purelib"] + "\n"))
    _run([str(py), "-m", "pip", "install", "--no-deps", "--no-index",
          "--disable-pip-version-check", "-q", str(wheel)])
    return env_dir


def _clean_env():
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["QT_QPA_PLATFORM"] = "offscreen"
    return env


def test_the_installed_sims_finds_its_package_data_inside_the_venv(venv, tmp_path):
    env = _clean_env()
    py, sims = venv / "bin" / "python", venv / "bin" / "sims"
    paths = _run([str(py), "-c", PROBE], cwd=tmp_path, env=env).stdout.split()
    assert len(paths) == 4
    for p in paths:
        assert os.path.exists(p), p
        assert os.path.realpath(p).startswith(os.path.realpath(venv) + os.sep), p
        assert not os.path.realpath(p).startswith(os.path.realpath(ROOT) + os.sep), p
    walk, table, photos, reference = paths
    with open(table) as f:
        assert json.load(f), "the camera table is empty"

    decoded = _run([str(sims), "decode", "--json", walk], cwd=tmp_path, env=env)
    summary = json.loads(decoded.stdout)
    from sims_core.formats.walklog import decode_file
    n = len(decode_file(os.path.join(ROOT, "resources", "sample_walk", "walk.dat")).records)
    assert summary["records"] == n and summary["skipped_bytes"] == 0

    out = tmp_path / "process.json"
    _run([str(sims), "process", walk, "--photos", photos, "--reference", reference,
          "--json", str(out)], cwd=tmp_path, env=env)
    result = json.loads(out.read_text())
    assert result["records"] == n
    assert result["step_count"] > 100
    assert result["photo_match"]["matched"] == 30
    assert result["viewpoints"] and result["evaluation"]["reference_steps"] == 180


def test_the_installed_sims_imports_nothing_from_the_checkout(venv, tmp_path):
    probe = "import sims_core, app; print(sims_core.__file__); print(app.__file__)"
    for f in _run([str(venv / "bin" / "python"), "-c", probe], cwd=tmp_path,
                  env=_clean_env()).stdout.split():
        assert os.path.realpath(f).startswith(os.path.realpath(venv) + os.sep), f


def test_the_wheel_ships_the_kernels_compiled_ahead_of_time(venv, tmp_path):
    """Built with a C compiler, the wheel carries the compiled kernels (setup.py): the
    installed SIMS runs every kernel from them, numba never imported, nothing in Python."""
    import shutil
    from sims_core import _aot
    from tests.core.test_aot import WORKLOAD
    if not (shutil.which("cc") or shutil.which("gcc")):
        pytest.skip("no C compiler: the wheel is pure Python and SIMS compiles with the JIT")
    py = str(venv / "bin" / "python")
    probe = ("from sims_core import _jit; mod, k = _jit.aot(); print(mod.__file__); "
             "print(_jit.aot_ready())")
    where, ready = _run([py, "-c", probe], cwd=tmp_path, env=_clean_env()).stdout.split()
    assert os.path.realpath(where).startswith(os.path.realpath(venv) + os.sep), where
    assert os.path.basename(where).startswith(_aot.NAME + ".")
    assert ready == "True"
    env = _clean_env()
    env.pop("SIMS_NO_JIT", None)
    got = json.loads(_run([py, "-c", WORKLOAD, "default",
                           os.path.join(ROOT, "resources", "sample_walk")],
                          cwd=tmp_path, env=env).stdout.strip().splitlines()[-1])
    assert got["numba"] is False and got["fallbacks"] == {} and got["active"] is False
