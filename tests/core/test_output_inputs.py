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


# --- writing a new file: write_new, append_new, and the link that names it ------------------

def _fsyncs(monkeypatch):
    """Record what os.fsync is called on, by path (files and folders)."""
    seen = []
    real = os.fsync

    def fsync(fd):
        seen.append(os.readlink(f"/proc/self/fd/{fd}"))
        return real(fd)
    monkeypatch.setattr(os, "fsync", fsync)
    return seen


def test_write_new_writes_exactly_the_data_with_a_new_files_mode_and_leaves_nothing_else(
        tmp_path, monkeypatch):
    from sims_core.output import _NEW_MODE, Outputs
    seen = _fsyncs(monkeypatch)
    name = Outputs().write_new(tmp_path / "copy.jpg", b"\x00evidence",
                               times_ns=(10**18, 2 * 10**18))
    assert name == str(tmp_path / "copy.jpg")
    st = os.stat(tmp_path / "copy.jpg")            # before reading it moves the atime
    assert st.st_mode & 0o7777 == _NEW_MODE
    assert (st.st_atime_ns, st.st_mtime_ns) == (10**18, 2 * 10**18)
    assert (tmp_path / "copy.jpg").read_bytes() == b"\x00evidence"
    assert os.listdir(tmp_path) == ["copy.jpg"]                 # no .part left
    assert any(p.startswith(str(tmp_path / ".copy.jpg.")) for p in seen)   # the data
    assert str(tmp_path) in seen                                  # and the folder's entry


def test_write_new_overwrites_only_when_asked_and_keeps_the_files_mode(tmp_path):
    from sims_core.output import Outputs
    f = tmp_path / "copy.jpg"
    f.write_bytes(b"old")
    os.chmod(f, 0o640)
    with pytest.raises(SimsError) as e:
        Outputs().write_new(f, b"new")
    assert str(e.value) == f"{f}: already exists (not overwritten)"
    Outputs().write_new(f, b"new", overwrite=True)
    assert f.read_bytes() == b"new" and os.stat(f).st_mode & 0o7777 == 0o640
    assert os.listdir(tmp_path) == ["copy.jpg"]


def test_write_new_refuses_a_pipe_and_a_missing_folder(tmp_path):
    from sims_core.output import Outputs
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    with pytest.raises(SimsError) as e:
        Outputs().write_new(fifo, b"x", overwrite=True)
    assert str(e.value) == f"{fifo}: is a device or a pipe, not a file to copy to"
    with pytest.raises(SimsError) as e:
        Outputs().write_new(tmp_path / "gone" / "x.jpg", b"x")
    assert str(e.value) == f"{tmp_path / 'gone' / 'x.jpg'}: its folder {tmp_path / 'gone'} " \
                           "does not exist"


def test_where_hard_links_fail_the_new_name_is_given_by_a_rename_that_never_clobbers(
        tmp_path, monkeypatch):
    """FAT and some shares have no hard links: link() fails with EPERM and the like; then
    the complete file is renamed to its name, unless the name appeared meanwhile. Any other
    failure is a failure."""
    import errno
    from sims_core.output import Outputs, _link_new
    calls = []

    def no_links(src, dst):
        calls.append((src, dst))
        raise OSError(errno.EPERM, "Operation not permitted")
    monkeypatch.setattr(os, "link", no_links)
    Outputs().write_new(tmp_path / "a.jpg", b"data")
    assert (tmp_path / "a.jpg").read_bytes() == b"data" and len(calls) == 1
    assert os.listdir(tmp_path) == ["a.jpg"]
    tmp = tmp_path / "t.part"
    tmp.write_bytes(b"late")
    with pytest.raises(SimsError) as e:
        _link_new(str(tmp), str(tmp_path / "a.jpg"))             # appeared meanwhile
    assert str(e.value) == f"{tmp_path / 'a.jpg'}: already exists (not overwritten)"
    assert (tmp_path / "a.jpg").read_bytes() == b"data"
    for code in (errno.ENOTSUP, errno.EXDEV, errno.EMLINK, errno.ENOSYS, errno.EACCES):
        monkeypatch.setattr(os, "link",
                            lambda s, d, c=code: (_ for _ in ()).throw(OSError(c, "no")))
        _link_new(str(tmp), str(tmp_path / f"b{code}.jpg"))
        assert (tmp_path / f"b{code}.jpg").read_bytes() == b"late"
        tmp.write_bytes(b"late")
    monkeypatch.setattr(os, "link",
                        lambda s, d: (_ for _ in ()).throw(OSError(errno.EIO, "I/O error")))
    with pytest.raises(SimsError) as e:
        Outputs().write_new(tmp_path / "c.jpg", b"x")
    assert str(e.value) == f"{tmp_path / 'c.jpg'}: cannot write: I/O error (nothing was written)"
    assert not (tmp_path / "c.jpg").exists()
    monkeypatch.setattr(os, "link",
                        lambda s, d: (_ for _ in ()).throw(FileExistsError(17, "File exists")))
    with pytest.raises(SimsError, match="already exists"):
        _link_new(str(tmp), str(tmp_path / "d.jpg"))


def test_append_new_creates_an_unbuffered_file_and_says_why_it_cannot(tmp_path, monkeypatch):
    from sims_core.output import Outputs, _umask
    seen = _fsyncs(monkeypatch)
    f = Outputs().append_new(tmp_path / "cap.dat")
    f.write(b"rec")
    assert (tmp_path / "cap.dat").read_bytes() == b"rec"        # unbuffered: already there
    f.close()
    assert os.stat(tmp_path / "cap.dat").st_mode & 0o777 == 0o644 & ~_umask()
    assert str(tmp_path) in seen                                  # the new entry made durable
    with pytest.raises(SimsError) as e:
        Outputs().append_new(tmp_path / "cap.dat")
    assert str(e.value) == f"{tmp_path / 'cap.dat'}: already exists; a capture never " \
                           "overwrites a file: choose a new name"
    with pytest.raises(SimsError) as e:
        Outputs().append_new(tmp_path / "gone" / "cap.dat")
    assert str(e.value) == f"{tmp_path / 'gone' / 'cap.dat'}: cannot create: No such file " \
                           "or directory"
