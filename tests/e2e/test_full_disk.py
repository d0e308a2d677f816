"""A full disk leaves the previous file, or nothing, never half of one; the message names it.

The outputs go to a real full filesystem: a small tmpfs mounted for the test where the
machine allows it (root, or a user namespace); elsewhere every write of a temporary output
file raises ENOSPC by injection.
"""
from __future__ import annotations

import builtins
import errno
import io
import os
import shutil
import subprocess

import pytest

from sims_core.cli.main import main
from tests.conftest import SAMPLE


def _fill(folder) -> None:
    """Fill the filesystem holding `folder` to the last byte."""
    with open(os.path.join(folder, "filler"), "wb", buffering=0) as f:
        for size in (65536, 4096, 1):
            try:
                while True:
                    if f.write(b"\0" * size) < size:
                        break
            except OSError as e:
                assert e.errno == errno.ENOSPC


MOUNTED = [False]       # whether `full` is a real full filesystem (else writes are injected)


@pytest.fixture
def full(tmp_path, monkeypatch):
    """A folder on a full filesystem, with 'previous' files to be kept; how it was made."""
    mnt = tmp_path / "full"
    mnt.mkdir()
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=2m", "tmpfs", str(mnt)],
                             capture_output=True).returncode == 0
    if not mounted:  # inject: a temporary output file's writes fail as on a full disk
        real_open, real_fdopen = builtins.open, os.fdopen

        class Full(io.RawIOBase):
            def writable(self):
                return True

            def write(self, b):
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

        def fake_open(file, mode="r", *a, **kw):
            if isinstance(file, (str, os.PathLike)) and str(file).endswith(".part") \
                    and any(c in mode for c in "wa+"):
                real_open(file, mode, *a, **kw).close()
                return io.TextIOWrapper(io.BufferedWriter(Full())) if "b" not in mode \
                    else io.BufferedWriter(Full())
            return real_open(file, mode, *a, **kw)

        monkeypatch.setattr(builtins, "open", fake_open)
        monkeypatch.setattr(io, "open", fake_open)
        monkeypatch.setattr(os, "fdopen", lambda fd, mode="r", *a, **kw: (
            os.close(fd), io.BufferedWriter(Full()))[1] if "w" in mode else real_fdopen(
            fd, mode, *a, **kw))
    try:
        for name in ("out.csv", "out.json", "out.png", "cal.json", "sweep.json"):
            (mnt / name).write_bytes(b"previous " + name.encode())
        (mnt / "sim").mkdir()
        (mnt / "tagged").mkdir()
        if mounted:
            (mnt / "report.pdf").write_bytes(b"previous report.pdf")
            _fill(mnt)
        MOUNTED[0] = mounted
        yield mnt
    finally:
        monkeypatch.undo()
        if mounted:
            subprocess.run(["umount", "-l", str(mnt)], check=False)


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    from sims_core import sim
    root = tmp_path_factory.mktemp("fullin")
    spin = root / "spin"
    sim.simulate(spin, sim.SimOptions(seed=3, laps=1, photos=False, calibration_spin=True))
    return {"rec": str(spin / "mag_calibration.dat")}


def _left(folder) -> list:
    return sorted(n for n in os.listdir(folder) if n.endswith(".part"))


W, P = SAMPLE, os.path.join(SAMPLE, "photos")


@pytest.mark.parametrize("argv, target", [
    (["decode", W, "-o", "{d}/out.csv"], "out.csv"),
    (["process", W, "--json", "{d}/out.json"], "out.json"),
    (["composite", W, "--photos", P, "--viewpoint", "0", "-o", "{d}/out.png"], "out.png"),
    (["calibrate", W, "--setting", "leg_threshold", "--range", "100:110:10", "--json",
      "{d}/sweep.json"], "sweep.json"),
    (["magcal", "{rec}", "-o", "{d}/cal.json"], "cal.json"),
])
def test_a_full_disk_keeps_the_previous_file(full, inputs, capsys, argv, target):
    argv = [a.format(d=full, **inputs) for a in argv]
    code = main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1
    assert len([line for line in err if "cannot write" in line]) == 1
    assert any(str(full / target) in line for line in err), err
    assert (full / target).read_bytes() == b"previous " + target.encode()
    assert _left(full) == []
    if target == "out.png":
        assert (full / "out.json").read_bytes() == b"previous out.json"  # neither landed


def test_simulate_on_a_full_disk_leaves_no_half_photo(full, capsys):
    assert main(["simulate", str(full / "sim"), "--laps", "1"]) == 1
    err = capsys.readouterr().err
    assert "cannot write" in err and str(full / "sim") in err
    for root, _, files in os.walk(full / "sim"):
        assert not [f for f in files if f.endswith(".part")]
        for f in files:
            if f.endswith(".JPG"):  # whatever landed is whole
                from PIL import Image
                Image.open(os.path.join(root, f)).load()


def test_tag_on_a_full_disk_fails_naming_the_copies(full, capsys):
    assert main(["tag", W, "--photos", P, "-o", str(full / "tagged")]) == 1
    err = capsys.readouterr().err
    assert "30 copies failed" in err and "SAM_0002.JPG" in err
    assert os.listdir(full / "tagged") == []
    shutil.rmtree(full / "tagged")


def _report(out):
    from tests.conftest import SIMS
    return subprocess.run([SIMS, "report", W, "--photos", P, "-o", str(out)],
                          capture_output=True, text=True,
                          env={**os.environ, "QT_QPA_PLATFORM": "offscreen"})


def test_the_report_on_a_full_device_fails_and_says_so():
    """Qt's PDF writer reports no write error: the report checks what it wrote."""
    r = _report("/dev/full")
    assert r.returncode == 1
    assert "/dev/full: cannot write" in r.stderr and r.stdout.strip() == ""


def test_the_report_on_a_full_disk_keeps_the_previous_report(full):
    if not MOUNTED[0]:
        pytest.skip("no small filesystem can be mounted here to fill (needs root or a "
                    "user namespace); /dev/full covers the device case")
    r = _report(full / "report.pdf")
    assert r.returncode == 1 and "cannot write" in r.stderr and str(full / "report.pdf") in r.stderr
    assert (full / "report.pdf").read_bytes() == b"previous report.pdf"
    assert _left(full) == []
