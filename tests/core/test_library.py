"""The library (issue 25): walks imported from the rig's drive, checked byte for byte,
never writing to the drive; resumed when cut short; recognised when imported twice; a full
disk and a read-only library folder are messages, and the library keeps no half walk."""
import hashlib
import json
import io
import os
import shutil
import subprocess

import numpy as np
import pytest

from sims_core import library
from sims_core.errors import SimsError
from tests.conftest import SAMPLE


def _tree(folder) -> dict:
    """Every file under `folder`: {relative path: (size, mtime_ns, sha256)}."""
    out = {}
    for root, _dirs, names in os.walk(folder):
        for n in names:
            p = os.path.join(root, n)
            st = os.stat(p)
            out[os.path.relpath(p, folder)] = (st.st_size, st.st_mtime_ns,
                                               hashlib.sha256(open(p, "rb").read()).hexdigest())
    return out


@pytest.fixture
def drive(tmp_path):
    """The rig's drive as it comes: walk.dat at the top, the camera's DCIM folder."""
    d = tmp_path / "drive"
    d.mkdir()
    shutil.copy(os.path.join(SAMPLE, "walk.dat"), d / "walk.dat")
    shutil.copytree(os.path.join(SAMPLE, "photos"), d / "DCIM" / "100SAMSG")
    return d


@pytest.fixture(scope="module")
def two_walks(tmp_path_factory):
    """A drive with two walks of one morning (the rig's clock set): walk_0900.dat and
    walk_1100.dat, their photos in two camera folders with the same file names."""
    from sims_core.cli.main import main
    d = tmp_path_factory.mktemp("two") / "drive"
    for k, (hour, seed) in enumerate(((9, 3), (11, 4))):
        out = d.parent / f"sim{k}"
        assert main(["simulate", str(out), "--seed", str(seed), "--laps", "2", "--rig-start",
                     f"2026-03-02T{hour:02d}:00:00", "--photo-size", "320x240"]) == 0
        os.makedirs(d / "DCIM", exist_ok=True)
        shutil.copy(out / "walk.dat", d / f"walk_{hour:02d}00.dat")
        shutil.copytree(out / "photos", d / "DCIM" / f"10{k}CAM")
    return d


def test_a_drive_is_copied_whole_and_checked_and_never_written(drive, tmp_path):
    root = tmp_path / "lib"
    before = _tree(drive)
    cands = library.survey(str(drive), str(root))
    assert len(cands) == 1
    c = cands[0]
    assert c.date == "2011-08-14 22:43" and c.clock == "camera" and len(c.photos) == 31
    assert c.describe().startswith("2011-08-14 22:43 · 4 min 56 s · 31 photos · walk.dat")
    (got,) = library.import_walks(cands, str(root), str(drive))
    assert got.new and os.path.basename(got.path) == c.walk_id
    assert _tree(drive) == before                       # not a byte, not a time changed
    # byte for byte, and the manifest says what came from where
    assert open(os.path.join(got.path, "walk.dat"), "rb").read() == \
        open(drive / "walk.dat", "rb").read()
    for n in os.listdir(drive / "DCIM" / "100SAMSG"):
        assert open(os.path.join(got.path, "photos", n), "rb").read() == \
            open(drive / "DCIM" / "100SAMSG" / n, "rb").read()
    m = json.load(open(os.path.join(got.path, "walk.json")))
    assert m["log"]["sha256"] == hashlib.sha256(open(drive / "walk.dat", "rb").read()).hexdigest()
    assert m["photos"] == 31 and m["steps"] == 180 and m["viewpoints"] == 20
    for e in m["files"]:
        data = open(os.path.join(got.path, e["name"]), "rb").read()
        assert hashlib.sha256(data).hexdigest() == e["sha256"] and len(data) == e["size"]
    (w,) = library.walks(str(root))
    assert w["path"] == got.path and w["date"] == "2011-08-14 22:43" and w["photos"] == 31
    assert w["thumbnail"] and os.path.getsize(w["thumbnail"]) > 500
    assert not [n for n in os.listdir(root) if n.startswith(".")]


def test_a_drive_imported_twice_is_recognised(drive, tmp_path):
    root = str(tmp_path / "lib")
    library.import_walks(library.survey(str(drive), root), root)
    again = library.survey(str(drive), root)
    assert again[0].existing and "already in the library" in again[0].describe()
    (got,) = library.import_walks(again, root)
    assert not got.new and got.copied_bytes == 0
    assert len(library.walks(root)) == 1 and len(os.listdir(root)) == 1


def test_several_logs_import_as_several_walks_each_with_its_photos(two_walks, tmp_path):
    drive = two_walks
    root = str(tmp_path / "lib")
    cands = sorted(library.survey(str(drive), root), key=lambda c: c.date)
    assert [c.date[:13] for c in cands] == ["2026-03-02 09", "2026-03-02 11"]
    first, second = cands
    assert {os.path.basename(c.log) for c in cands} == {"walk_0900.dat", "walk_1100.dat"}
    # each walk takes the photos its clock matches; a photo that matches neither (each
    # camera folder's first, taken with the rig off) goes with both: nothing on the drive
    # is left behind
    stray = [p for p in first.photos if os.path.basename(p) == "SAM_0001.JPG"]
    assert len(stray) == 2 and first.unassigned == second.unassigned == 2
    assert sorted(stray) == sorted(p for p in second.photos if p.endswith("SAM_0001.JPG"))
    assert len(first.photos) > 3 and all("100CAM" in p for p in first.photos if p not in stray)
    assert len(second.photos) > 3 and all("101CAM" in p for p in second.photos
                                           if p not in stray)
    assert "2026-03-02 09" in first.describe() and "photos · walk_0900.dat" in first.describe()
    got = library.import_walks(cands, root, str(drive))
    assert len({g.path for g in got}) == 2 and len(library.walks(root)) == 2
    for g, c in zip(got, cands):
        names = sorted(os.listdir(os.path.join(g.path, "photos")))
        assert "100CAM_SAM_0001.JPG" in names and "101CAM_SAM_0001.JPG" in names
        assert len(names) == len(c.photos)
    # each walk's thumbnail is one of its own photos, not the stray both carry
    from PIL import Image, ImageOps
    thumbs = []
    for g, c in zip(got, cands):
        own = next(p for p in c.photos if os.path.abspath(p) in c.matched)
        with Image.open(own) as im:
            im = ImageOps.exif_transpose(im)
            im.thumbnail((library.THUMB_PX, library.THUMB_PX))
            buf = io.BytesIO()
            im.convert("RGB").save(buf, "JPEG", quality=80)
        want = np.asarray(Image.open(buf), dtype=float)
        got_px = np.asarray(Image.open(os.path.join(g.path, library.THUMBNAIL)), dtype=float)
        assert got_px.shape == want.shape and np.abs(got_px - want).max() == 0
        thumbs.append(got_px)
    assert np.abs(thumbs[0] - thumbs[1]).mean() > 4


def test_a_photo_no_walk_matches_goes_with_every_walk(two_walks, tmp_path):
    drive = tmp_path / "drive"
    shutil.copytree(two_walks, drive)
    stray = drive / "DCIM" / "100CAM" / "STRAY.JPG"
    from PIL import Image
    Image.new("RGB", (64, 48), "grey").save(stray)          # no EXIF: no time to match
    cands = library.survey(str(drive))
    assert all(str(stray) in c.photos for c in cands)
    assert all(c.unassigned == 3 for c in cands)      # with each folder's SAM_0001


def test_an_import_cut_short_leaves_no_half_walk_and_resumes(drive, tmp_path):
    root = str(tmp_path / "lib")
    cands = library.survey(str(drive), root)
    moved = tmp_path / "unplugged"
    calls = [0]

    def pull_the_drive():                   # the drive is pulled out mid-copy
        calls[0] += 1
        if calls[0] == 40:
            shutil.move(str(drive), str(moved))
    with pytest.raises(SimsError, match="cannot read.*was the drive removed"):
        library.import_walks(cands, root, str(drive), check=pull_the_drive)
    assert library.walks(root) == []                           # no half walk
    partial = [n for n in os.listdir(root) if n.startswith(".partial-")]
    assert len(partial) == 1
    assert not [p for r, _d, ns in os.walk(root) for p in ns if p.endswith(".part")]
    shutil.move(str(moved), str(drive))                        # plugged in again
    (got,) = library.import_walks(library.survey(str(drive), root), root, str(drive))
    assert got.new and got.resumed_files >= 1
    assert [n for n in os.listdir(root) if n.startswith(".")] == []
    m = json.load(open(os.path.join(got.path, "walk.json")))
    assert len(m["files"]) == 1 + 31                # the log and the photos
    for e in m["files"]:
        assert hashlib.sha256(open(os.path.join(got.path, e["name"]), "rb").read()
                              ).hexdigest() == e["sha256"]


def test_a_resumed_copy_that_was_damaged_is_copied_again(drive, tmp_path):
    root = str(tmp_path / "lib")
    cands = library.survey(str(drive), root)
    calls = [0]

    def cancel():
        calls[0] += 1
        if calls[0] == 30:
            raise KeyboardInterrupt
    with pytest.raises(KeyboardInterrupt):
        library.import_walks(cands, root, check=cancel)
    part = os.path.join(root, [n for n in os.listdir(root) if n.startswith(".partial-")][0])
    with open(os.path.join(part, "walk.dat"), "r+b") as f:      # a bit gone bad on disk
        f.seek(100)
        b = f.read(1)
        f.seek(100)
        f.write(bytes([b[0] ^ 1]))
    (got,) = library.import_walks(cands, root)
    assert open(os.path.join(got.path, "walk.dat"), "rb").read() == \
        open(drive / "walk.dat", "rb").read()


def _mount(folder, options) -> bool:
    return subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(folder)],
                          capture_output=True).returncode == 0


@pytest.fixture
def small_disk(tmp_path):
    """A folder on a 1 MB filesystem of its own (skipped where nothing can be mounted)."""
    small = tmp_path / "small"
    small.mkdir()
    if not _mount(small, "size=1m"):
        pytest.skip("cannot mount a small filesystem here (not root)")
    try:
        yield small
    finally:
        subprocess.run(["umount", str(small)])


def test_a_full_disk_is_a_message_and_nothing_is_written(drive, small_disk):
    root = str(small_disk / "lib")
    cands = library.survey(str(drive), root)
    with pytest.raises(SimsError, match=r"MB to import and .* MB free: free some space"):
        library.import_walks(cands, root)
    assert os.listdir(root) == []


def test_a_disk_that_fills_during_the_copy_leaves_no_half_file(drive, small_disk,
                                                              monkeypatch):
    root = str(small_disk / "lib")
    cands = library.survey(str(drive), root)
    # the free space looked enough (another program filled the disk meanwhile)
    monkeypatch.setattr(library.shutil, "disk_usage",
                        lambda p: shutil._ntuple_diskusage(1 << 40, 0, 1 << 40))
    with pytest.raises(SimsError, match="the disk is full"):
        library.import_walks(cands, root)
    assert library.walks(root) == []
    assert not [p for r, _d, ns in os.walk(root) for p in ns if p.endswith(".part")]


def test_a_read_only_library_folder_is_named(drive, tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    if not _mount(ro, "ro,size=1m"):
        pytest.skip("cannot mount a read-only filesystem here (not root)")
    try:
        with pytest.raises(SimsError, match=rf"library folder {ro}: cannot write there "
                                            rf"\(read-only\)"):
            library.import_walks(library.survey(str(drive)), str(ro))
    finally:
        subprocess.run(["umount", str(ro)])


def test_a_drive_without_a_walk_is_a_message(tmp_path):
    empty = tmp_path / "card"
    (empty / "DCIM").mkdir(parents=True)
    with pytest.raises(SimsError, match="no walk log .* nothing to import"):
        library.survey(str(empty))
    with pytest.raises(SimsError, match="no such folder"):
        library.survey(str(tmp_path / "gone"))


def test_the_list_is_newest_first_and_searchable(two_walks, tmp_path):
    root = str(tmp_path / "lib 2026-03-02 11")       # the library's own path is no match
    got = library.import_walks(library.survey(str(two_walks), root), root)
    ws = library.walks(root)
    assert [w["date"][:13] for w in ws] == ["2026-03-02 11", "2026-03-02 09"]
    library.set_site(ws[1]["path"], "Depot 4")
    assert [w["site"] for w in library.walks(root)] == ["", "Depot 4"]
    assert [w["date"][:13] for w in library.walks(root) if library.matches(w, "depot")] == \
        ["2026-03-02 09"]
    assert [w["date"][:13] for w in library.walks(root) if library.matches(w, "03-02 11")] \
        == ["2026-03-02 11"]
    assert library.walk_folder_of(os.path.join(got[0].path, "walk.dat")) == got[0].path
    assert library.walk_folder_of(str(two_walks / "walk_0900.dat")) is None
    # a damaged manifest is not a walk (and breaks nothing else)
    open(os.path.join(ws[0]["path"], "walk.json"), "w").write("{")
    assert len(library.walks(root)) == 1


def test_the_default_library_is_the_platforms_data_folder(monkeypatch, tmp_path):
    monkeypatch.delenv("SIMS_LIBRARY", raising=False)
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "data"))
    if os.name == "posix" and not os.uname().sysname == "Darwin":
        assert library.default_root() == str(tmp_path / "data" / "sims" / "library")
    monkeypatch.setenv("SIMS_LIBRARY", str(tmp_path / "mine"))
    assert library.default_root() == str(tmp_path / "mine")
