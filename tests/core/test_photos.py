"""Photo import: EXIF times and focal length, the camera table, the angle of view (Eq. 5.1),
and bad files reported by name without touching any original."""
from __future__ import annotations

import datetime as dt
import io
import json
import math
import os
import shutil
import subprocess

import piexif
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st
from PIL import Image

from sims_core.errors import SimsError
from sims_core.photos.exif import (CAMERA_TABLE, FULL_FRAME_DIAGONAL_MM, PhotoOptions, angle_of_view,
                              camera_table, image_frame, lookup_sensor, read_photo,
                              scan_folder, sensor_from_35mm, ticks_of)

from ..conftest import SAMPLE

SAMPLE_PHOTOS = os.path.join(SAMPLE, "photos")
STAMP = "2011:08:14 22:44:05"


def exif_block(make=b"SAMSUNG", model=b"ES15", stamp=STAMP, focal=(63, 10), subsec=None,
               f35=None, orientation=1):
    zeroth = {piexif.ImageIFD.Orientation: orientation}
    if make is not None:
        zeroth[piexif.ImageIFD.Make] = make
    if model is not None:
        zeroth[piexif.ImageIFD.Model] = model
    exif = {}
    if stamp is not None:
        exif[piexif.ExifIFD.DateTimeOriginal] = stamp.encode()
    if focal is not None:
        exif[piexif.ExifIFD.FocalLength] = focal
    if subsec is not None:
        exif[piexif.ExifIFD.SubSecTimeOriginal] = subsec.encode()
    if f35 is not None:
        exif[piexif.ExifIFD.FocalLengthIn35mmFilm] = f35
    return piexif.dump({"0th": zeroth, "Exif": exif, "GPS": {}, "1st": {}, "thumbnail": None})


def jpeg_bytes(size=(64, 48), exif: bytes | None = None, color=(120, 80, 40)) -> bytes:
    buf = io.BytesIO()
    img = Image.new("RGB", size, color)
    if exif is None:
        img.save(buf, "JPEG", quality=80)
    else:
        img.save(buf, "JPEG", quality=80, exif=exif)
    return buf.getvalue()


def write(path, data: bytes):
    path.write_bytes(data)
    return path


def segments(data: bytes):
    """(marker, offset of its length field) of each header segment up to SOS."""
    pos, out = 2, []
    while True:
        assert data[pos] == 0xFF
        marker = data[pos + 1]
        out.append((marker, pos + 2))
        if marker == 0xDA:
            return out
        pos += 2 + int.from_bytes(data[pos + 2:pos + 4], "big")


def with_frame_size(data: bytes, width: int, height: int) -> bytes:
    """The same JPEG with its SOF header declaring another size."""
    b = bytearray(data)
    (_, at), = [(m, p) for m, p in segments(data) if m == 0xC0]
    b[at + 3:at + 5] = height.to_bytes(2, "big")
    b[at + 5:at + 7] = width.to_bytes(2, "big")
    return bytes(b)


# --- angle of view --------------------------------------------------------------------------

def test_es15_angle_of_view_is_the_thesis_example():
    h, v = angle_of_view(6.3, 6.13, 4.60)           # Eq. 5.2 / 5.3
    assert abs(h - 51.89) < 0.01 and abs(v - 40.11) < 0.01
    h2, v2 = angle_of_view(12.6, 6.13, 4.60)        # zoomed 2x: narrower
    assert h2 < h / 1.8 and v2 < v / 1.8


def test_sample_photo_gets_the_es15_angle_from_the_table():
    p = read_photo(os.path.join(SAMPLE_PHOTOS, "SAM_0002.JPG"))
    assert (p.make, p.model, p.focal_mm, p.focal_35mm) == ("SAMSUNG", "ES15", 6.3, None)
    assert p.sensor_source == "table" and p.sensor_mm == (6.13, 4.60)
    assert abs(p.hfov - 51.89) < 0.01 and abs(p.vfov - 40.11) < 0.01
    assert (p.width, p.height, p.orientation) == (640, 480, 1)
    assert p.problems == []


def test_camera_table_has_the_es15_and_valid_entries():
    with open(CAMERA_TABLE, encoding="utf-8") as f:
        doc = json.load(f)
    assert len(doc["cameras"]) >= 6
    for e in doc["cameras"]:
        w, h = e["sensor_mm"]
        assert 1 < h < w < 40 and 1.2 < w / h < 1.6, e
        assert e["make"] and e["model"] and e["type"] and e["source"]
    table = camera_table()
    assert lookup_sensor("SAMSUNG", "ES15", table) == (6.13, 4.60)
    # case, padding and the make repeated in the model do not matter
    assert lookup_sensor("samsung\x00", " ES15 ", table) == (6.13, 4.60)
    assert lookup_sensor("SAMSUNG", "SAMSUNG ES15", table) == (6.13, 4.60)
    assert lookup_sensor("Canon", "Canon PowerShot G12", table) == (7.6, 5.7)
    assert lookup_sensor("Canon", "PowerShot G12", table) == (7.6, 5.7)
    assert lookup_sensor("NIKON CORPORATION", "COOLPIX P7000", table) == (7.6, 5.7)
    assert lookup_sensor("SAMSUNG", "ES16", table) is None


def test_35mm_equivalent_uses_the_diagonal(tmp_path):
    """crop = f35 / f; the image spans the 43.27 mm diagonal / crop at its aspect ratio."""
    f = write(tmp_path / "a.jpg", jpeg_bytes((640, 480), exif_block(f35=35)))
    p = read_photo(f)
    assert p.sensor_source == "35mm" and p.focal_35mm == 35
    w35, h35 = FULL_FRAME_DIAGONAL_MM * 0.8, FULL_FRAME_DIAGONAL_MM * 0.6   # 4:3 in 35 mm terms
    assert abs(p.hfov - math.degrees(2 * math.atan(w35 / 70))) < 1e-3
    assert abs(p.vfov - math.degrees(2 * math.atan(h35 / 70))) < 1e-3
    assert 52.5 < p.hfov < 52.8                 # ExifTool's 36 mm long side would give 54.4°
    assert abs(p.sensor_mm[0] / p.sensor_mm[1] - 4 / 3) < 1e-3
    long_mm, short_mm = sensor_from_35mm(6.3, 35, 480, 640)    # orientation-free
    assert abs(math.hypot(long_mm, short_mm) - FULL_FRAME_DIAGONAL_MM * 6.3 / 35) < 1e-9


@pytest.mark.parametrize("size,orientation", [((640, 480), 6), ((640, 480), 8), ((480, 640), 1)])
def test_portrait_photos_swap_the_axes(tmp_path, size, orientation):
    f = write(tmp_path / "p.jpg", jpeg_bytes(size, exif_block(orientation=orientation)))
    p = read_photo(f)
    assert (p.width, p.height) == (480, 640) and p.portrait
    assert abs(p.hfov - 40.11) < 0.01 and abs(p.vfov - 51.89) < 0.01


def test_other_aspect_ratio_crops_the_sensor(tmp_path):
    f = write(tmp_path / "wide.jpg", jpeg_bytes((640, 360), exif_block()))
    p = read_photo(f)
    assert abs(p.hfov - 51.89) < 0.01
    assert abs(p.vfov - math.degrees(2 * math.atan(6.13 * 9 / 16 / 12.6))) < 1e-3
    assert image_frame((6.13, 4.60), 640, 480) == (6.13, 4.60)
    sq = image_frame((6.13, 4.60), 500, 500)
    assert sq == (4.60, 4.60)


def test_unknown_camera_needs_a_sensor_setting(tmp_path):
    f = write(tmp_path / "u.jpg", jpeg_bytes((640, 480), exif_block(make=b"ACME", model=b"Z1")))
    p = read_photo(f)
    assert p.focal_mm == 6.3 and p.hfov is None and p.vfov is None
    assert any("unknown camera (ACME Z1)" in q and "sensor_mm" in q for q in p.problems)
    q = read_photo(f, PhotoOptions(sensor_mm=(4.60, 6.13)))     # either order
    assert q.sensor_source == "setting" and abs(q.hfov - 51.89) < 0.01 and q.problems == []
    # the table wins over the setting for a known camera
    k = read_photo(write(tmp_path / "k.jpg", jpeg_bytes(exif=exif_block())),
                   PhotoOptions(sensor_mm=(10.0, 7.5)))
    assert k.sensor_source == "table"


def test_camera_time_with_and_without_subseconds(tmp_path):
    p = read_photo(write(tmp_path / "a.jpg", jpeg_bytes(exif=exif_block())))
    when = dt.datetime(2011, 8, 14, 22, 44, 5)
    assert p.datetime_original == when and p.subsec is None and p.time_resolution_s == 1.0
    assert p.camera_ticks == ticks_of(when)
    assert p.camera_ticks == 634_489_586_450_000_000
    q = read_photo(write(tmp_path / "b.jpg", jpeg_bytes(exif=exif_block(subsec="293"))))
    assert q.subsec == "293" and q.time_resolution_s == pytest.approx(0.001)
    assert q.camera_ticks == ticks_of(when) + 2_930_000
    r = read_photo(write(tmp_path / "c.jpg", jpeg_bytes(exif=exif_block(subsec="5"))))
    assert r.camera_ticks == ticks_of(when) + 5_000_000 and r.time_resolution_s == 0.1
    assert r.camera_time == when + dt.timedelta(seconds=0.5)
    y = read_photo(write(tmp_path / "y.jpg",
                         jpeg_bytes(exif=exif_block(stamp="0377:01:04 00:59:32"))))
    assert y.datetime_original.year == 377


def test_sample_times_agree_with_the_truth():
    with open(os.path.join(SAMPLE, "truth.json"), encoding="utf-8") as f:
        truth = json.load(f)
    photos, problems = scan_folder(SAMPLE_PHOTOS)
    assert problems == [] and len(photos) == 31
    off = round(truth["camera_offset_s"] * 1e7)
    for p, t in zip(photos, truth["photos"]):
        assert p.name == t["file"]
        exact = t["rig_ticks"] + off                         # the shutter on the camera clock
        assert p.camera_ticks == exact - exact % 10_000_000  # EXIF floors to the second
        assert p.focal_mm == t["focal_mm"]
        assert abs(p.hfov - t["hfov"]) < 1e-3 and abs(p.vfov - t["vfov"]) < 1e-3


@pytest.mark.e2e
@pytest.mark.skipif(shutil.which("exiftool") is None, reason="exiftool not installed")
def test_exif_values_agree_with_exiftool(tmp_path):
    files = [os.path.join(SAMPLE_PHOTOS, "SAM_0002.JPG"),
             str(write(tmp_path / "z.jpg", jpeg_bytes(exif=exif_block(
                 make=b"Canon", model=b"Canon PowerShot G12", focal=(2149, 100),
                 stamp="2012:02:29 23:59:59"))))]
    out = subprocess.run(["exiftool", "-j", "-n", "-DateTimeOriginal", "-FocalLength", "-Make",
                          "-Model", *files], capture_output=True, text=True, check=True).stdout
    for ref in json.loads(out):
        p = read_photo(ref["SourceFile"])
        assert p.datetime_original.strftime("%Y:%m:%d %H:%M:%S") == ref["DateTimeOriginal"]
        assert p.focal_mm == pytest.approx(ref["FocalLength"], abs=1e-6)
        assert (p.make, p.model) == (ref["Make"], ref["Model"])


# --- bad files ------------------------------------------------------------------------------

@pytest.fixture
def messy(tmp_path):
    """A folder with good photos and one of each kind of bad file."""
    d = tmp_path / "photos"
    d.mkdir()
    good = jpeg_bytes((64, 48), exif_block())
    write(d / "SAM_0001.JPG", good)
    write(d / "SAM_0002.JPG", jpeg_bytes((64, 48), exif_block(stamp="2011:08:14 22:44:09",
                                                             subsec="25")))
    write(d / "notes.JPG", b"this is not a photo\nreally\n")
    for cut in (1, 3, 40, len(good) // 2, len(good) - 2, len(good) - 1):
        write(d / f"cut_{cut}.JPG", good[:cut])
    write(d / "stripped.JPG", jpeg_bytes((64, 48), None))
    write(d / "nofocal.JPG", jpeg_bytes((64, 48), exif_block(stamp="2011:08:14 22:45:00",
                                                             focal=None)))
    write(d / "notime.JPG", jpeg_bytes((64, 48), exif_block(stamp=None)))
    png = io.BytesIO()
    Image.new("RGB", (8, 8)).save(png, "PNG")
    write(d / "picture.JPG", png.getvalue())
    write(d / "empty.JPG", b"")
    write(d / "bomb.JPG", with_frame_size(good, 30000, 30000))
    write(d / ".hidden.JPG", b"junk")
    return d


def test_scan_reports_each_bad_file_and_keeps_the_rest(messy):
    before = {f: (os.stat(messy / f).st_mtime_ns, (messy / f).read_bytes())
              for f in os.listdir(messy)}
    photos, problems = scan_folder(messy)
    names = [p.name for p in photos]
    assert names == ["SAM_0001.JPG", "SAM_0002.JPG", "nofocal.JPG", "notime.JPG",
                     "stripped.JPG"]            # camera-time order, undated last by name

    def about(name):
        hits = [q for q in problems if q.startswith(name + ":")]
        assert hits, f"{name} not reported in {problems}"
        return " ".join(hits)

    assert "not a JPEG (text)" in about("notes.JPG")
    assert "not a JPEG (a PNG image)" in about("picture.JPG")
    assert "empty file" in about("empty.JPG")
    for f in os.listdir(messy):
        if f.startswith("cut_"):
            assert "truncated JPEG" in about(f)
    bomb = about("bomb.JPG")
    assert "30000x30000" in bomb and "max_pixels" in bomb
    assert "no EXIF" in about("stripped.JPG")
    assert "no DateTimeOriginal" in about("notime.JPG")
    assert "no FocalLength" in about("nofocal.JPG")
    assert not any(".hidden" in q for q in problems)
    assert not any(q.startswith("SAM_") for q in problems)
    nofocal = photos[2]
    assert nofocal.camera_ticks is not None and nofocal.hfov is None and nofocal.vfov is None
    p2 = photos[1]
    assert p2.subsec == "25" and p2.time_resolution_s == pytest.approx(0.01)
    assert abs(photos[0].hfov - 51.89) < 0.01
    after = {f: (os.stat(messy / f).st_mtime_ns, (messy / f).read_bytes())
             for f in os.listdir(messy)}
    assert after == before


def test_read_photo_raises_for_files_that_are_not_jpegs(messy):
    for name in ("notes.JPG", "picture.JPG", "empty.JPG", "cut_40.JPG", "bomb.JPG"):
        with pytest.raises(SimsError) as e:
            read_photo(messy / name)
        assert str(e.value).startswith(name + ":") and "\n" not in str(e.value)


def test_pixels_are_never_decoded(messy, monkeypatch):
    def no(*a, **k):
        raise AssertionError("pixel data decoded")
    monkeypatch.setattr(Image, "open", no)
    monkeypatch.setattr(Image.Image, "load", no)
    photos, problems = scan_folder(messy)
    assert len(photos) == 5 and any("bomb.JPG" in q for q in problems)


def test_max_pixels_refuses_an_ordinary_photo_when_set_low(tmp_path):
    f = write(tmp_path / "a.jpg", jpeg_bytes((640, 480), exif_block()))
    assert read_photo(f, PhotoOptions(max_pixels=640 * 480)).width == 640
    with pytest.raises(SimsError, match="640x480 pixels"):
        read_photo(f, PhotoOptions(max_pixels=640 * 480 - 1))


def test_duplicate_times_are_kept_and_noted(tmp_path):
    data = jpeg_bytes(exif=exif_block())
    write(tmp_path / "SAM_0008.JPG", data)
    write(tmp_path / "SAM_0007.JPG", data)
    photos, problems = scan_folder(tmp_path)
    assert [p.name for p in photos] == ["SAM_0007.JPG", "SAM_0008.JPG"]
    assert len(problems) == 1 and "SAM_0007.JPG, SAM_0008.JPG" in problems[0] \
        and "same camera time" in problems[0]


def test_subfolders_only_when_recursive(tmp_path):
    (tmp_path / "100SSCAM").mkdir()
    write(tmp_path / "100SSCAM" / "SAM_0001.JPG", jpeg_bytes(exif=exif_block()))
    assert scan_folder(tmp_path) == ([], [])
    photos, _ = scan_folder(tmp_path, PhotoOptions(recursive=True))
    assert [p.name for p in photos] == [os.path.join("100SSCAM", "SAM_0001.JPG")]


def test_bad_options_and_folder_are_one_line_errors(tmp_path):
    for kw in (dict(sensor_mm=(6.13,)), dict(sensor_mm=(0, 4)), dict(max_pixels=0),
               dict(tolerance_s=-1), dict(offset_s=float("nan"))):
        with pytest.raises(SimsError):
            PhotoOptions(**kw)
    with pytest.raises(SimsError, match="not a folder"):
        scan_folder(tmp_path / "missing")


GOOD = jpeg_bytes((32, 24), exif_block(subsec="5"))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cut=st.integers(0, len(GOOD)), flips=st.lists(
    st.tuples(st.integers(0, len(GOOD) - 1), st.integers(0, 255)), max_size=4))
def test_damaged_jpegs_give_a_photo_or_a_sims_error(tmp_path_factory, cut, flips):
    data = bytearray(GOOD[:cut])
    for at, value in flips:
        if at < len(data):
            data[at] = value
    f = tmp_path_factory.mktemp("dmg") / "x.jpg"
    f.write_bytes(bytes(data))
    try:
        p = read_photo(f)
    except SimsError as e:
        assert str(e).startswith("x.jpg: ") and "\n" not in str(e)
        if not flips:
            assert cut < len(GOOD)
            assert any(w in str(e) for w in ("truncated", "not a JPEG", "empty file"))
        return
    assert p.width > 0 and p.height > 0
    if not flips:
        assert cut == len(GOOD) and p.camera_ticks is not None


@pytest.mark.parametrize("at", ["headers", "end"])
def test_a_photo_that_shrinks_while_it_is_read_is_a_message_not_a_crash(tmp_path,
                                                                        monkeypatch, at):
    """A photo rewritten in place during import (or a drive pulled mid-read): the file is
    shorter than it was when opened. Mapped whole into memory, that killed the process
    (SIGBUS); read as needed, it is one message naming the file."""
    from sims_core.errors import SimsError
    from sims_core.photos import exif
    from tests.conftest import SAMPLE
    photo = tmp_path / "SAM_0003.JPG"
    shutil.copy(os.path.join(SAMPLE, "photos", "SAM_0003.JPG"), photo)
    real = exif._read_at
    calls = []

    def shrinking(fd, offset, length):
        calls.append(offset)
        if (at == "headers" and len(calls) == 1) or (at == "end" and offset > 0):
            os.truncate(photo, 1000)            # rewritten under the reader
        return real(fd, offset, length)
    monkeypatch.setattr(exif, "_read_at", shrinking)
    with pytest.raises(SimsError, match=r"SAM_0003\.JPG: the file changed while it was read"):
        exif.read_photo(photo)


def test_a_jpeg_whose_headers_pass_the_first_read_is_read_whole(tmp_path, monkeypatch):
    """Headers longer than the first read (a large EXIF thumbnail) are read on."""
    from sims_core.photos import exif
    from tests.conftest import SAMPLE
    src = os.path.join(SAMPLE, "photos", "SAM_0003.JPG")
    monkeypatch.setattr(exif, "HEAD_BYTES", 64)
    monkeypatch.setattr(exif, "TAIL_BYTES", 100)
    small = exif.read_photo(src)
    monkeypatch.undo()
    assert (small.width, small.height, small.datetime_original) == \
        (lambda p: (p.width, p.height, p.datetime_original))(exif.read_photo(src))


@pytest.mark.parametrize("focal", [(1, 100000), (0, 1), (10 ** 9, 1)])
def test_an_impossible_focal_length_is_a_problem_of_that_photo_only(tmp_path, focal):
    """One photo with FocalLength below 0.00005 mm (it rounded to 0 and divided by zero in
    the angle of view) stopped the whole walk; now that photo has no angle of view, and
    says why, and the walk opens with every photo matched."""
    from sims_core.photos.exif import read_photo
    from tests.conftest import SAMPLE, SIMS
    photos = tmp_path / "photos"
    shutil.copytree(os.path.join(SAMPLE, "photos"), photos)
    bad = photos / "SAM_0003.JPG"
    d = piexif.load(str(bad))
    d["Exif"][piexif.ExifIFD.FocalLength] = focal
    piexif.insert(piexif.dump(d), str(bad))
    p = read_photo(bad)
    assert p.hfov is None and any("invalid FocalLength" in x for x in p.problems)
    for cmd in (["process", SAMPLE, "--photos", str(photos), "--json", str(tmp_path / "p.json")],
                ["tag", SAMPLE, "--photos", str(photos), "-o", str(tmp_path / "tagged")]):
        r = subprocess.run([SIMS, *cmd], capture_output=True, text=True)
        assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr
    out = json.load(open(tmp_path / "p.json"))
    assert out["photo_match"]["matched"] == 30


def test_an_unset_rig_clock_takes_the_walks_times_from_the_camera():
    """The sample's rig clock reads 0377 (never set): with the photos matched, its date
    and times are the camera's, and the clock is described as what it is."""
    from sims_core.photos import clock, photowalk
    from sims_core.processing.walk import Walk
    from sims_core.settings import Settings
    from tests.conftest import SAMPLE
    walk = Walk.load(SAMPLE)
    assert not clock.rig_clock_set(walk)
    m = photowalk.match_folder(walk, os.path.join(SAMPLE, "photos"), Settings())
    truth = json.load(open(os.path.join(SAMPLE, "truth.json")))
    first = [p for p in truth["photos"] if p["record"] is not None][0]
    t, which = clock.wall_time(walk, m, first["record"])
    assert which == "camera"
    want = dt.datetime.strptime(first["camera_time"], "%Y:%m:%d %H:%M:%S")
    assert abs((t - want).total_seconds()) < 1.5
    words = clock.describe(walk, m)
    assert words.startswith("rig clock not set; times from the camera, 30 photos agree")
    assert "camera − rig" not in words and "51583556546" in clock.offset_details(m)
    assert clock.date_words(walk, m).startswith("2011-08-14 ")
    assert clock.wall_time(walk, None, 0) == (None, None)
    assert "time into the walk" in clock.describe(walk, None)


def test_a_rig_clock_set_but_far_from_the_cameras_is_not_believed(tmp_path):
    """A rig clock set (2015) but 3,380 days behind the camera's: the walk's times are the
    camera's, and the clock is said to be set wrong; within a day (a time zone) the rig's
    own times stand."""
    import datetime as dt
    from sims_core import sim
    from sims_core.photos import clock, photowalk
    from sims_core.processing.walk import Walk
    from sims_core.settings import Settings
    d = tmp_path / "far"
    sim.simulate(str(d), sim.SimOptions(seed=5, laps=2, rig_start="2015-03-01T10:00:00",
                                        camera_offset=292000000.3))
    walk = Walk.load(str(d))
    m = photowalk.match_folder(walk, str(d / "photos"), Settings())
    assert clock.rig_clock_set(walk) and m.offset_s == pytest.approx(292000000.3, abs=1)
    assert not clock.rig_clock_trusted(walk, m)
    t, which = clock.wall_time(walk, m, 0)
    assert which == "camera" and t.year == 2024
    words = clock.describe(walk, m)
    assert words.startswith("rig clock set wrong (the camera's is 3380 days ahead); times "
                            "from the camera")
    assert clock.date_words(walk, m).endswith("(camera clock)")
    sim.simulate(str(tmp_path / "near"), sim.SimOptions(
        seed=5, laps=2, rig_start="2015-03-01T10:00:00", camera_offset=3600.0))
    walk = Walk.load(str(tmp_path / "near"))
    m = photowalk.match_folder(walk, str(tmp_path / "near" / "photos"), Settings())
    assert clock.rig_clock_trusted(walk, m)
    t, which = clock.wall_time(walk, m, 0)
    assert which == "rig" and t.date() == dt.date(2015, 3, 1)
    assert clock.describe(walk, m).startswith("camera ahead of the rig by 60.0 min")
