"""What the output guard counts as a walk's inputs, and which files it will read
(`sims_core/output.py`): tested here in the core, where the mutation run looks, and not
only through the command line and the window."""
import os

import pytest

from sims_core.errors import SimsError
from sims_core.output import WALK_FOLDER_FILES, _umask, _why, regular_file, walk_inputs
from sims_core.settings import Settings


@pytest.fixture
def folder(tmp_path):
    for name in ("walk.dat", "reference.txt", "truth.json", "notes.txt"):
        (tmp_path / name).write_text("x")
    return tmp_path


def test_a_walk_is_its_log_and_the_files_beside_it_that_belong_to_it(folder):
    log = str(folder / "walk.dat")
    assert walk_inputs(log) == [log, str(folder / "walk.dat"), str(folder / "reference.txt"),
                                str(folder / "truth.json")]          # not notes.txt
    (folder / "mag_calibration.dat").write_text("x")
    (folder / "distance.txt").write_text("x")
    got = walk_inputs(folder)                                       # a folder: its walk.dat
    assert got[0] == str(folder)
    assert got[1:] == [str(folder / n) for n in WALK_FOLDER_FILES]


def test_the_calibration_named_and_the_extra_files_are_inputs_too(folder, tmp_path):
    cal = str(tmp_path / "cal.json")
    s = Settings().replace(mag_calibration=cal)
    got = walk_inputs(str(folder / "walk.dat"), s, extra=[None, tmp_path / "plan.png", ""])
    assert got[-2:] == [cal, str(tmp_path / "plan.png")]
    for none in ("", "none"):
        assert cal not in walk_inputs(str(folder / "walk.dat"), Settings().replace(
            mag_calibration=none))
    assert walk_inputs(None, s, extra=["a.json"]) == [cal, "a.json"]
    assert walk_inputs(None) == []


def test_only_a_regular_file_is_read_as_one(tmp_path):
    f = tmp_path / "plan.png"
    f.write_bytes(b"x")
    assert regular_file(f, "image") == str(f)
    with pytest.raises(SimsError, match=r"missing\.png: cannot read: No such file"):
        regular_file(tmp_path / "missing.png", "image")
    with pytest.raises(SimsError) as e:
        regular_file(tmp_path, "image")
    assert str(e.value) == f"{tmp_path}: a folder, not a image file"
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    with pytest.raises(SimsError) as e:
        regular_file(fifo, "plan")
    assert str(e.value) == f"{fifo}: a named pipe, not a plan file"
    with pytest.raises(SimsError) as e:
        regular_file("/dev/null", "table")
    assert str(e.value) == "/dev/null: a device or socket, not a table file"


def test_the_umask_is_read_without_being_changed():
    before = os.umask(0o027)
    try:
        assert _umask() == 0o027
        assert os.umask(0o027) == 0o027        # still in force after the read
    finally:
        os.umask(before)


def test_an_os_error_is_told_by_its_reason():
    assert _why(OSError(2, "No such file or directory")) == "No such file or directory"
    assert _why(OSError("the disk is on fire")) == "the disk is on fire"
