"""Tagged copies read back by ExifTool, a reader SIMS does not share code with."""
import json
import shutil
import subprocess

import pytest

from sims_core import sim
from sims_core.photos.jpeg import read_jpeg
from sims_core.photos.tagging import Reading, read_tags, tag_copy, tag_folder
from tests.core.test_tagging import APPENDIX_B, VARIANTS, appendix_b_reading

EXIFTOOL = shutil.which("exiftool")
pytestmark = [pytest.mark.e2e,
              pytest.mark.skipif(EXIFTOOL is None, reason="exiftool is not installed")]


def exiftool_json(path):
    out = subprocess.run([EXIFTOOL, "-j", "-n", "-G1", "-a", str(path)], capture_output=True,
                         text=True, check=True, timeout=60).stdout
    return json.loads(out)[0]


def validate(path):
    """(errors, warnings) of `exiftool -validate`."""
    out = subprocess.run([EXIFTOOL, "-j", "-validate", "-warning", "-error", "-a", str(path)],
                         capture_output=True, text=True, timeout=60).stdout
    d = json.loads(out)[0]
    as_list = lambda v: [] if v is None else v if isinstance(v, list) else [v]  # noqa: E731
    return as_list(d.get("Error")), as_list(d.get("Warning"))


def check_tags(t, r: Reading, heading, description):
    assert t["GPS:GPSImgDirectionRef"] == "M"
    assert t["GPS:GPSImgDirection"] == pytest.approx(heading)
    assert t["ExifIFD:CameraElevationAngle"] == pytest.approx(r.pitch, abs=0.005)
    assert t["ExifIFD:SubjectDistance"] == pytest.approx(r.range_in * 0.0254)
    assert t["IFD0:ImageDescription"] == description
    assert Reading.from_json(t["ExifIFD:UserComment"]) == r
    assert t["XMP-GPano:PoseHeadingDegrees"] == pytest.approx(heading)
    assert t["XMP-GPano:PosePitchDegrees"] == pytest.approx(r.pitch, abs=0.005)
    assert t["XMP-GPano:PoseRollDegrees"] == pytest.approx(r.roll, abs=0.005)


def test_exiftool_reads_what_was_written(tmp_path):
    src = tmp_path / "a.jpg"
    src.write_bytes(VARIANTS[0][1])
    r = appendix_b_reading(record=17, source="walk.dat", viewpoint=4, x=2.5, y=-1.0)
    tag_copy(src, tmp_path / "b.jpg", r)
    t = exiftool_json(tmp_path / "b.jpg")
    check_tags(t, r, 218.04, APPENDIX_B)
    assert t["ExifIFD:SubjectDistance"] == pytest.approx(6.4516)
    assert t["ExifIFD:ExifVersion"] == "0231"


def test_yaw_wraps_for_exiftool(tmp_path):
    src = tmp_path / "a.jpg"
    src.write_bytes(VARIANTS[0][1])
    r = appendix_b_reading(yaw=-0.04, pitch=-5.5, roll=-12.25)
    tag_copy(src, tmp_path / "b.jpg", r)
    t = exiftool_json(tmp_path / "b.jpg")
    assert t["GPS:GPSImgDirection"] == pytest.approx(359.96)
    assert t["XMP-GPano:PoseHeadingDegrees"] == pytest.approx(359.96)
    assert t["ExifIFD:CameraElevationAngle"] == pytest.approx(-5.5)
    assert t["XMP-GPano:PoseRollDegrees"] == pytest.approx(-12.25)


@pytest.mark.parametrize("name, data", VARIANTS, ids=[v[0] for v in VARIANTS])
def test_copies_validate(tmp_path, name, data):
    src = tmp_path / "a.jpg"
    src.write_bytes(data)
    tag_copy(src, tmp_path / "b.jpg", appendix_b_reading())
    errors, warnings = validate(tmp_path / "b.jpg")
    assert errors == []
    _, before = validate(src)
    assert set(warnings) <= set(before), warnings        # nothing the original did not have
    if b"Exif\x00\x00" not in data:                      # a new EXIF is complete
        assert warnings == []
    t = exiftool_json(tmp_path / "b.jpg")
    assert t["IFD0:ImageDescription"] == APPENDIX_B
    assert t["XMP-GPano:PoseHeadingDegrees"] == pytest.approx(218.04)
    if name in ("xmp", "everything"):
        assert t["XMP-GPano:CaptureSoftware"] == "Phone"
        assert t["XMP-xmp:CreatorTool"] == "Camera Firmware 1.0"
        assert t["XMP-dc:Title"] == "Corridor"
    if name == "exif_le":
        assert (t["IFD0:Make"], t["IFD0:Model"]) == ("SAMSUNG", "ES15")
        assert t["ExifIFD:FocalLength"] == pytest.approx(6.3)


def test_simulated_photos_tag_cleanly(tmp_path):
    sim.simulate(tmp_path / "walk", sim.SimOptions(seed=3, laps=1))
    photos = sorted((tmp_path / "walk" / "photos").glob("*.JPG"))
    assert photos
    pairs = [(p, appendix_b_reading(yaw=37.5 * i, pitch=-3.0 + i, roll=1.5 * i - 2,
                                    range_in=40 + i, category=1 + i % 4, focal_mm=6.3, record=i))
             for i, p in enumerate(photos)]
    out = tmp_path / "tagged"
    reports = tag_folder(pairs, out)
    assert all(r.ok and not r.warnings for r in reports), reports
    for (src, r), rep in zip(pairs, reports):
        dst = out / src.name
        assert read_jpeg(dst.read_bytes(), "copy").scan == read_jpeg(src.read_bytes(), "o").scan
        t = exiftool_json(dst)
        check_tags(t, r, (37.5 * r.record) % 360, read_tags(dst)["ImageDescription"])
        assert t["IFD0:Model"] == "ES15" and t["ExifIFD:DateTimeOriginal"]
        errors, warnings = validate(dst)
        _, before = validate(src)
        assert errors == [] and set(warnings) <= set(before), warnings
