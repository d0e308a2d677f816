"""The one output path: never over an input, never into a photo folder, never half a file."""
from __future__ import annotations

import os

import pytest

from sims_core.errors import SimsError
from sims_core.output import Outputs


@pytest.fixture
def tree(tmp_path):
    log = tmp_path / "walk.dat"
    log.write_bytes(b"log bytes")
    photos = tmp_path / "photos"
    photos.mkdir()
    (photos / "SAM_0001.JPG").write_bytes(b"jpeg")
    return tmp_path, log, photos


@pytest.mark.parametrize("how", ["path", "other spelling", "symlink", "hard link"])
def test_a_target_that_is_an_input_is_refused(tree, how):
    root, log, photos = tree
    target = {"path": log, "other spelling": root / "." / "photos" / ".." / "walk.dat"}.get(how)
    if how == "symlink":
        target = root / "out.csv"
        target.symlink_to(log)
    elif how == "hard link":
        target = root / "out.csv"
        os.link(log, target)
    out = Outputs(inputs=[log], folders=[photos])
    with pytest.raises(SimsError, match="input") as e:
        out.write_bytes(target, b"destroyed")
    assert str(target) in str(e.value) and "\n" not in str(e.value)
    assert log.read_bytes() == b"log bytes"


def test_nothing_is_written_into_or_below_a_photo_folder(tree):
    root, log, photos = tree
    (photos / "sub").mkdir()
    out = Outputs(inputs=[log], folders=[photos])
    for target in (photos / "new.json", photos / "sub" / "x.png"):
        with pytest.raises(SimsError, match="photo folder"):
            out.write_text(target, "x")
    with pytest.raises(SimsError, match="input itself"):
        out.write_text(photos / "SAM_0001.JPG", "x")
    elsewhere = root / "linked.jpg"
    os.link(photos / "SAM_0001.JPG", elsewhere)  # a photo's hard link outside its folder
    with pytest.raises(SimsError, match="same file as the input"):
        out.write_text(elsewhere, "x")
    with pytest.raises(SimsError, match="photo folder itself"):
        out.check_folder(photos)
    with pytest.raises(SimsError, match="photo folder"):
        out.check_folder(photos / "tagged")
    link = root / "alias"
    link.symlink_to(photos)
    with pytest.raises(SimsError, match="photo folder"):
        out.write_text(link / "new.json", "x")
    assert sorted(os.listdir(photos)) == ["SAM_0001.JPG", "sub"]
    assert (photos / "SAM_0001.JPG").read_bytes() == b"jpeg"


def test_a_failure_leaves_the_previous_file_and_no_temporary(tree):
    root, log, _ = tree
    target = root / "route.png"
    target.write_bytes(b"previous")
    os.chmod(target, 0o640)
    out = Outputs(inputs=[log])
    with pytest.raises(RuntimeError):
        with out.replace(target) as tmp:
            with open(tmp, "wb") as f:
                f.write(b"half")
            raise RuntimeError("rendering failed")
    assert target.read_bytes() == b"previous"
    assert sorted(os.listdir(root)) == ["photos", "route.png", "walk.dat"]
    out.write_bytes(target, b"new")
    assert target.read_bytes() == b"new"
    assert os.stat(target).st_mode & 0o777 == 0o640   # a replaced file keeps its permissions


def test_new_files_get_ordinary_permissions(tmp_path):
    from sims_core.output import _NEW_MODE
    Outputs().write_text(tmp_path / "a.json", "{}")
    mode = os.stat(tmp_path / "a.json").st_mode & 0o777
    assert mode == _NEW_MODE and mode & 0o600 == 0o600 and mode != 0o600  # not mkstemp's 0600


def test_write_new_never_clobbers_and_append_new_refuses_an_existing_file(tmp_path):
    out = Outputs()
    out.write_new(tmp_path / "copy.jpg", b"one", times_ns=(10**18, 10**18))
    assert os.stat(tmp_path / "copy.jpg").st_mtime_ns == 10**18
    with pytest.raises(SimsError, match="already exists"):
        out.write_new(tmp_path / "copy.jpg", b"two")
    assert (tmp_path / "copy.jpg").read_bytes() == b"one"
    (tmp_path / "cap.dat").write_bytes(b"earlier capture")
    with pytest.raises(SimsError, match="never overwrites"):
        out.append_new(tmp_path / "cap.dat")
    with out.append_new(tmp_path / "cap2.dat") as f:
        f.write(b"abc")
    assert (tmp_path / "cap.dat").read_bytes() == b"earlier capture"
    assert (tmp_path / "cap2.dat").read_bytes() == b"abc"


def test_sibling_and_folder_targets(tree):
    root, log, _ = tree
    settings = root / "s.json"
    settings.write_text("{}")
    out = Outputs(inputs=[log, settings])
    with pytest.raises(SimsError, match="input"):
        out.sibling(root / "s.png", ".json")
    with pytest.raises(SimsError, match="is a folder"):
        out.write_text(root / "photos", "x")
    with pytest.raises(SimsError, match="does not exist"):
        out.write_text(root / "missing" / "x.json", "x")


def test_a_device_or_a_pipe_is_written_in_place_and_stays_one(tmp_path):
    """Renaming over /dev/null would replace the device with a file: devices and pipes are
    written directly (there is no half of a device to leave). As root the device is a
    null device of the test's own (a mutation run once renamed a file over the machine's
    /dev/null); elsewhere /dev/null, which a rename by anyone else cannot replace."""
    import stat
    import threading
    out = Outputs()
    null = tmp_path / "null"
    try:
        os.mknod(null, stat.S_IFCHR | 0o666, os.makedev(1, 3))
    except (PermissionError, AttributeError):
        null = os.devnull
    out.write_text(null, "discarded")
    assert stat.S_ISCHR(os.stat(null).st_mode)
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got = []
    reader = threading.Thread(target=lambda: got.append(open(fifo, "rb").read()))
    reader.start()
    out.write_bytes(fifo, b"through the pipe")
    reader.join(10)
    assert got == [b"through the pipe"] and stat.S_ISFIFO(os.stat(fifo).st_mode)
    assert sorted(os.listdir(tmp_path)) == (["null", "pipe"] if null != os.devnull
                                            else ["pipe"])
