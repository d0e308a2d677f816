"""Tagged copies: the Appendix B string, EXIF/XMP contents, and the untouched image data."""
import builtins
import io
import os
import struct
from datetime import datetime

import numpy as np
import piexif
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from PIL import Image, ImageCms

from sims_core.photos import tagging
from sims_core.errors import SimsError
from sims_core.photos.jpeg import ExifBlock, read_jpeg
from sims_core.photos.tagging import (Reading, description_string, net_double, parse_description,
                               read_tags, tag_copy, tag_folder)

APPENDIX_B = ("2011-08-18T16:21:45:247,-23.1000003814697,2.29999995231628,"
              "2180.39990234375,254,3,15.7")
T_B = datetime(2011, 8, 18, 16, 21, 45, 247000)
XMP_OTHER = (b'<?xpacket begin="\xef\xbb\xbf" id="W5M0MpCehiHzreSzNTczkc9d"?>\n'
             b'<x:xmpmeta xmlns:x="adobe:ns:meta/"><rdf:RDF '
             b'xmlns:rdf="http://www.w3.org/1999/02/22-rdf-syntax-ns#">\n'
             b' <rdf:Description rdf:about="" xmlns:xmp="http://ns.adobe.com/xap/1.0/" '
             b'xmlns:GPano="http://ns.google.com/photos/1.0/panorama/" '
             b'xmp:CreatorTool="Camera Firmware 1.0" GPano:PoseRollDegrees="45">\n'
             b'  <GPano:PoseHeadingDegrees>12.5</GPano:PoseHeadingDegrees>\n'
             b'  <GPano:CaptureSoftware>Phone</GPano:CaptureSoftware>\n'
             b' </rdf:Description>\n'
             b' <rdf:Description rdf:about="" xmlns:dc="http://purl.org/dc/elements/1.1/">\n'
             b'  <dc:title><rdf:Alt><rdf:li xml:lang="x-default">Corridor</rdf:li></rdf:Alt>'
             b'</dc:title>\n'
             b' </rdf:Description>\n'
             b'</rdf:RDF></x:xmpmeta>\n' + b' ' * 200 + b'\n<?xpacket end="w"?>')


def appendix_b_reading(**kw):
    base = dict(rig_time=T_B, yaw=218.04, pitch=-23.1, roll=2.3, range_in=254, category=3,
                focal_mm=15.7)
    base.update(kw)
    return Reading(**base)


# --- fixtures: JPEGs of many shapes -------------------------------------------------------

def pillow_jpeg(seed=0, size=(96, 64), **save):
    rng = np.random.default_rng(seed)
    img = Image.fromarray((rng.random((size[1], size[0], 3)) * 255).astype(np.uint8))
    b = io.BytesIO()
    img.save(b, "JPEG", quality=80, **save)
    return b.getvalue()


def strip_app0(data):
    """The JPEG without its JFIF APP0 segment."""
    assert data[2:4] == b"\xff\xe0"
    n = struct.unpack(">H", data[4:6])[0]
    return data[:2] + data[4 + n:]


def insert_segment(data, marker, payload, at=2):
    return data[:at] + bytes([0xFF, marker]) + struct.pack(">H", len(payload) + 2) + payload \
        + data[at:]


def tiff_block(order, ifds, makernote_target=None):
    """A TIFF block built by hand: `ifds` {"0th"|"Exif": [(tag, type, count, value bytes)]}.
    A value longer than 4 bytes goes after its IFD. With `makernote_target` the Exif IFD's
    MakerNote (0x927C) holds the absolute offset of a 8-byte marker placed before the IFDs,
    as some cameras' maker notes do."""
    pk = lambda f, *v: struct.pack(order + f, *v)  # noqa: E731
    out = bytearray(b"II*\x00" if order == "<" else b"MM\x00*") + pk("I", 0)
    target = None
    if makernote_target is not None:
        target = len(out)
        out += makernote_target
    where = {}

    def write_ifd(entries, next_ifd=0):
        start = len(out)
        ext_at = start + 2 + 12 * len(entries) + 4
        head, ext = bytearray(pk("H", len(entries))), bytearray()
        for tag, typ, count, raw in entries:
            if len(raw) > 4:
                head += pk("HHII", tag, typ, count, ext_at + len(ext))
                ext += raw + b"\x00" * (len(raw) & 1)
            else:
                head += pk("HHI", tag, typ, count) + raw.ljust(4, b"\x00")
        out.extend(head + pk("I", next_ifd) + ext)
        return start

    exif = list(ifds.get("Exif", []))
    if target is not None:
        note = b"NOTE" + pk("I", target) + b"\x00" * 8
        exif.append((0x927C, 7, len(note), note))
    exif.sort()
    where["Exif"] = write_ifd(exif)
    zeroth = sorted(list(ifds["0th"]) + [(0x8769, 4, 1, pk("I", where["Exif"]))])
    where["0th"] = write_ifd(zeroth)
    out[4:8] = pk("I", where["0th"])
    return bytes(out), target


def odd_exif(order):
    """EXIF with a MakerNote at absolute offsets, an unknown tag, a MakerNote-like tag piexif
    loads as a tuple and cannot dump, and a FLOAT tag."""
    pk = lambda f, *v: struct.pack(order + f, *v)  # noqa: E731
    ifds = {"0th": [(0x010F, 2, 8, b"SAMSUNG\x00"), (0x0110, 2, 5, b"ES15\x00"),
                    (0x0112, 3, 1, pk("H", 1)), (0xC4A5, 7, 6, b"PRINTI"),
                    (0xEEEE, 3, 3, pk("HHH", 1, 2, 3))],
            "Exif": [(0x9003, 2, 20, b"2011:08:18 16:21:45\x00"),
                     (0x920A, 5, 1, pk("II", 63, 10)),
                     (0x9286, 4, 2, pk("II", 7, 9)),        # UserComment stored as LONG
                     (0xA420, 11, 1, pk("f", 1.5))]}
    return tiff_block(order, ifds, makernote_target=b"TARGET!!")


def variants():
    """(name, JPEG bytes) of the shapes a copy must keep byte for byte."""
    plain = pillow_jpeg(1)
    icc = ImageCms.ImageCmsProfile(ImageCms.createProfile("sRGB")).tobytes()
    le, _ = odd_exif("<")
    be, _ = odd_exif(">")
    thumb_exif = piexif.dump({"0th": {piexif.ImageIFD.Make: b"X"}, "Exif": {},
                              "1st": {piexif.ImageIFD.XResolution: (72, 1)},
                              "thumbnail": pillow_jpeg(9, (16, 12))})
    return [
        ("jfif", plain),
        ("no_app0", strip_app0(plain)),
        ("progressive", pillow_jpeg(2, progressive=True)),
        ("exif_le", insert_segment(plain, 0xE1, b"Exif\x00\x00" + le, at=20)),
        ("exif_be_no_app0", insert_segment(strip_app0(plain), 0xE1, b"Exif\x00\x00" + be)),
        ("exif_thumbnail", pillow_jpeg(3, exif=thumb_exif)),
        ("icc", pillow_jpeg(4, icc_profile=icc)),
        ("comment", pillow_jpeg(5, comment=b"inspection 7")),
        ("xmp", pillow_jpeg(6, xmp=XMP_OTHER)),
        ("everything", pillow_jpeg(7, icc_profile=icc, comment=b"c", xmp=XMP_OTHER,
                                   exif=thumb_exif)),
    ]


VARIANTS = variants()


def other_segments(data):
    """The raw bytes of every segment that is neither EXIF nor XMP, in order."""
    return [s.raw for s in read_jpeg(data, "x").segments
            if not (tagging._is_exif(s) or tagging._is_xmp(s))]


@pytest.fixture
def photo(tmp_path):
    p = tmp_path / "in" / "SAM_0001.JPG"
    p.parent.mkdir()
    p.write_bytes(VARIANTS[0][1])
    return p


# --- the description string ---------------------------------------------------------------

def test_appendix_b_string_exactly():
    assert description_string(appendix_b_reading()) == APPENDIX_B


def test_float32_values_print_the_same():
    r = appendix_b_reading(yaw=np.float32(218.04), pitch=np.float32(-23.1),
                           roll=np.float32(2.3))
    assert description_string(r) == APPENDIX_B


@pytest.mark.parametrize("x, text", [(-23.1000003814697, "-23.1000003814697"), (0.0, "0"),
                                     (-0.0, "0"), (254.0, "254"), (15.7, "15.7"),
                                     (1e-5, "1E-05"), (1.5e20, "1.5E+20"),
                                     (1 / 3, "0.333333333333333"), (1e15, "1E+15"),
                                     (123456789012345.0, "123456789012345")])
def test_net_double(x, text):
    assert net_double(x) == text


def test_unknown_focal_leaves_the_last_field_empty():
    s = description_string(appendix_b_reading(focal_mm=None))
    assert s == APPENDIX_B[:-len("15.7")]
    assert parse_description(s).focal_mm is None


def test_time_before_year_1000_and_milliseconds():
    r = appendix_b_reading(rig_time=datetime(377, 2, 3, 4, 5, 6, 7999))
    assert description_string(r).startswith("0377-02-03T04:05:06:007,")


def test_parse_appendix_b():
    r = parse_description(APPENDIX_B)
    assert r.rig_time == T_B
    assert r.pitch == pytest.approx(-23.1, abs=1e-6)
    assert r.roll == pytest.approx(2.3, abs=1e-6)
    assert r.yaw == pytest.approx(218.04, abs=1e-5)
    assert (r.range_in, r.category, r.focal_mm) == (254, 3, 15.7)
    assert description_string(r) == APPENDIX_B


def test_parse_six_fields_and_spaces():
    r = parse_description(" 2011-08-18T16:21:45:247, -23.1, 2.3 ,2180.4,254,3\n")
    assert r.focal_mm is None and r.range_in == 254 and r.yaw == pytest.approx(218.04)


@pytest.mark.parametrize("bad", [
    "", "hello", APPENDIX_B + ",1", APPENDIX_B.replace("T16", " 16"),
    APPENDIX_B.replace("2011-08-18", "2011-13-18"), APPENDIX_B.replace("-23.1000003814697", "x"),
    APPENDIX_B.replace("-23.1000003814697", "nan"), APPENDIX_B.replace(",254,", ",25.4,"),
    APPENDIX_B.replace(",254,", ",-4,"), APPENDIX_B.replace(",15.7", ",0"),
    APPENDIX_B.replace(":247", ""), "1,2,3,4,5,6"])
def test_parse_refuses_malformed(bad):
    with pytest.raises(SimsError, match="description"):
        parse_description(bad)


readings = st.builds(
    Reading,
    rig_time=st.datetimes(min_value=datetime(1, 1, 1), max_value=datetime(9999, 12, 31)),
    yaw=st.floats(-720, 720), pitch=st.floats(-90, 90), roll=st.floats(-180, 180),
    range_in=st.integers(0, 255), category=st.integers(1, 4),
    focal_mm=st.one_of(st.none(), st.floats(1, 500)))


@settings(max_examples=300, deadline=None)
@given(readings)
def test_description_round_trip(r):
    s = description_string(r)
    back = parse_description(s)
    assert description_string(back) == s
    assert back.rig_time == r.rig_time
    assert back.pitch == np.float32(r.pitch) and back.roll == np.float32(r.roll)
    assert (back.range_in, back.category) == (r.range_in, r.category)
    assert back.focal_mm == (None if r.focal_mm is None else pytest.approx(r.focal_mm, rel=1e-14))


def test_reading_validation():
    with pytest.raises(SimsError, match="yaw"):
        appendix_b_reading(yaw=float("inf"))
    with pytest.raises(SimsError, match="float32"):
        appendix_b_reading(pitch=1e39)
    with pytest.raises(SimsError, match="category"):
        appendix_b_reading(category=1.5)
    with pytest.raises(SimsError, match="rig_time"):
        appendix_b_reading(rig_time="2011-08-18")
    r = appendix_b_reading(range_in=np.int16(40), category=np.uint8(2))
    assert type(r.range_in) is int and type(r.category) is int


def test_reading_json_round_trip():
    r = appendix_b_reading(record=812, source="walk.dat", viewpoint=3, x=1.25, y=-4.5,
                           yaw=float(np.float32(218.04)))
    assert Reading.from_json(r.to_json()) == r
    with pytest.raises(SimsError):
        Reading.from_json('{"yaw": 1}')


# --- tagged copies ------------------------------------------------------------------------

def tag_bytes(tmp_path, data, reading=None, name="p.jpg"):
    src = tmp_path / ("src_" + name)
    src.write_bytes(data)
    dst = tmp_path / name
    report = tag_copy(src, dst, reading or appendix_b_reading())
    assert report.ok and report.dst == str(dst)
    return dst.read_bytes(), report


@pytest.mark.parametrize("name, data", VARIANTS, ids=[v[0] for v in VARIANTS])
def test_image_data_and_other_segments_unchanged(tmp_path, name, data):
    out, report = tag_bytes(tmp_path, data)
    orig = read_jpeg(data, "orig")
    sos = data.index(orig.scan)
    assert orig.scan == data[sos:] and orig.complete
    assert out[-len(orig.scan):] == data[sos:]                 # SOS .. EOI byte for byte
    assert read_jpeg(out, "copy").scan == orig.scan
    assert other_segments(out) == other_segments(data)         # JFIF, ICC, COM, tables...
    assert report.warnings == []
    tags = read_tags(out_path := tmp_path / "p.jpg")
    assert tags["ImageDescription"] == APPENDIX_B
    assert tags["reading"] == appendix_b_reading()
    assert out_path.read_bytes() == out
    # Pillow decodes the copy to the same pixels
    a = np.asarray(Image.open(io.BytesIO(data)).convert("RGB"))
    b = np.asarray(Image.open(io.BytesIO(out)).convert("RGB"))
    assert np.array_equal(a, b)


def test_new_segments_placement(tmp_path):
    out, _ = tag_bytes(tmp_path, VARIANTS[0][1])
    segs = read_jpeg(out, "x").segments
    assert segs[0].is_app(0, b"JFIF\x00")
    assert tagging._is_exif(segs[1]) and tagging._is_xmp(segs[2])
    out, _ = tag_bytes(tmp_path, strip_app0(VARIANTS[0][1]), name="q.jpg")
    segs = read_jpeg(out, "x").segments
    assert tagging._is_exif(segs[0]) and tagging._is_xmp(segs[1])


def test_exif_values_as_piexif_reads_them(tmp_path):
    r = appendix_b_reading(record=5, source="walk.dat", viewpoint=2, x=1.5, y=-0.25)
    out, _ = tag_bytes(tmp_path, VARIANTS[0][1], r)
    d = piexif.load(out)
    assert d["0th"][piexif.ImageIFD.ImageDescription] == APPENDIX_B.encode()
    assert d["GPS"][piexif.GPSIFD.GPSImgDirectionRef] == b"M"
    assert d["GPS"][piexif.GPSIFD.GPSImgDirection] == (21804, 100)
    assert d["GPS"][piexif.GPSIFD.GPSVersionID] == (2, 3, 0, 0)
    assert d["Exif"][piexif.ExifIFD.SubjectDistance] == (254 * 254, 10000)   # 6.4516 m
    assert d["Exif"][37893] == (-2310, 100)                                  # CameraElevation
    assert d["Exif"][piexif.ExifIFD.ExifVersion] == b"0231"
    comment = d["Exif"][piexif.ExifIFD.UserComment]
    assert comment.startswith(b"ASCII\x00\x00\x00")
    assert Reading.from_json(comment[8:].decode()) == r
    assert read_tags(tmp_path / "p.jpg")["reading"] == r


@pytest.mark.parametrize("order", ["<", ">"])
def test_existing_exif_kept(tmp_path, order):
    tiff, target = odd_exif(order)
    data = insert_segment(VARIANTS[0][1], 0xE1, b"Exif\x00\x00" + tiff, at=20)
    loaded = piexif.load(data)
    with pytest.raises(Exception):
        piexif.dump(loaded)            # the UserComment stored as LONG: piexif cannot dump it
    out, _ = tag_bytes(tmp_path, data)
    old, new = ExifBlock(tiff), ExifBlock(read_jpeg(out, "x").segments[1].payload[6:])
    assert new.order == old.order and new.tiff[8:len(tiff)] == tiff[8:]   # old bytes in place
    for key in ("0th", "Exif"):
        for tag, entry in old.ifds[key].items():
            if tag in (0x8769, tagging.USER_COMMENT):
                continue
            assert new.get(key, tag) == old.get(key, tag), (key, hex(tag))
    assert new.get("Exif", tagging.USER_COMMENT).startswith(b"ASCII\x00\x00\x00")
    # the maker note's absolute offset still finds its data
    note = new.get("Exif", 0x927C)
    at = struct.unpack(order + "I", note[4:8])[0]
    assert at == target and new.tiff[at:at + 8] == b"TARGET!!"
    assert new.get("0th", 0xEEEE) == (1, 2, 3) and new.get("Exif", 0xA420) == 1.5
    assert new.get("Exif", tagging.EXIF_VERSION) == b"0231"
    assert piexif.load(out)["0th"][piexif.ImageIFD.Model] == b"ES15"


def test_thumbnail_kept(tmp_path):
    data = dict(VARIANTS)["exif_thumbnail"]
    out, _ = tag_bytes(tmp_path, data)
    assert piexif.load(out)["thumbnail"] == piexif.load(data)["thumbnail"]
    assert piexif.load(out)["thumbnail"].startswith(b"\xff\xd8")


def test_existing_newer_exif_version_kept(tmp_path):
    exif = piexif.dump({"Exif": {piexif.ExifIFD.ExifVersion: b"0232"}})
    out, _ = tag_bytes(tmp_path, pillow_jpeg(0, exif=exif))
    assert piexif.load(out)["Exif"][piexif.ExifIFD.ExifVersion] == b"0232"


def test_existing_gps_kept_and_direction_replaced(tmp_path):
    gps = {piexif.GPSIFD.GPSVersionID: (2, 2, 0, 0), piexif.GPSIFD.GPSLatitudeRef: b"N",
           piexif.GPSIFD.GPSLatitude: ((51, 1), (30, 1), (0, 1)),
           piexif.GPSIFD.GPSImgDirectionRef: b"T", piexif.GPSIFD.GPSImgDirection: (1, 1)}
    out, _ = tag_bytes(tmp_path, pillow_jpeg(0, exif=piexif.dump({"GPS": gps})))
    g = piexif.load(out)["GPS"]
    assert g[piexif.GPSIFD.GPSVersionID] == (2, 2, 0, 0)
    assert g[piexif.GPSIFD.GPSLatitude] == ((51, 1), (30, 1), (0, 1))
    assert g[piexif.GPSIFD.GPSImgDirectionRef] == b"M"
    assert g[piexif.GPSIFD.GPSImgDirection] == (21804, 100)


def test_existing_xmp_pose_replaced_rest_kept(tmp_path):
    out, _ = tag_bytes(tmp_path, pillow_jpeg(0, xmp=XMP_OTHER))
    xmps = [s for s in read_jpeg(out, "x").segments if tagging._is_xmp(s)]
    assert len(xmps) == 1
    packet = xmps[0].payload[len(tagging.XMP_HEADER):]
    for keep in (b'xmp:CreatorTool="Camera Firmware 1.0"', b"Corridor",
                 b"<GPano:CaptureSoftware>Phone</GPano:CaptureSoftware>", b"<?xpacket end"):
        assert keep in packet
    for name in tagging.POSE:
        assert packet.count(name.encode()) == 1
    assert tagging.read_xmp_pose(packet) == {"PoseHeadingDegrees": 218.04,
                                             "PosePitchDegrees": -23.1,
                                             "PoseRollDegrees": 2.3}


def test_malformed_xmp_kept_with_a_warning(tmp_path):
    bad = b"<x:xmpmeta><unclosed>"
    src = tmp_path / "a.jpg"
    src.write_bytes(pillow_jpeg(0, xmp=bad))
    report = tag_copy(src, tmp_path / "b.jpg", appendix_b_reading())
    assert report.ok and "XMP" in report.warnings[0]
    segs = read_jpeg((tmp_path / "b.jpg").read_bytes(), "x").segments
    assert [s.payload for s in segs if tagging._is_xmp(s)] == [tagging.XMP_HEADER + bad]
    assert read_tags(tmp_path / "b.jpg")["GPSImgDirection"] == 218.04


def test_tagging_a_tagged_copy_updates_it(tmp_path):
    first, _ = tag_bytes(tmp_path, VARIANTS[0][1])
    r2 = appendix_b_reading(yaw=10.0, pitch=5.0, roll=-1.0, record=2)
    src = tmp_path / "p.jpg"
    tag_copy(src, tmp_path / "p2.jpg", r2)
    second = (tmp_path / "p2.jpg").read_bytes()
    t = read_tags(tmp_path / "p2.jpg")
    assert t["reading"] == r2 and t["GPSImgDirection"] == 10.0
    assert (t["PoseHeadingDegrees"], t["PosePitchDegrees"], t["PoseRollDegrees"]) == (10, 5, -1)
    packet = [s for s in read_jpeg(second, "x").segments if tagging._is_xmp(s)][0].payload
    assert packet.count(b"PoseHeadingDegrees") == 1 and packet.count(b"rdf:Description") == 1
    assert read_jpeg(second, "x").scan == read_jpeg(first, "x").scan


@pytest.mark.parametrize("yaw, heading, tenths", [
    (359.96, 359.96, "3599.60009765625"), (-0.04, 359.96, "3599.60009765625"),
    (359.999, 0.0, "3599.98999023438"), (359.99999999, 0.0, "0"), (0.0, 0.0, "0"),
    (360.0, 0.0, "0"), (725.5, 5.5, "55"), (-90.0, 270.0, "2700")])
def test_yaw_normalised(tmp_path, yaw, heading, tenths):
    r = appendix_b_reading(yaw=yaw)
    assert description_string(r).split(",")[3] == tenths
    tag_bytes(tmp_path, VARIANTS[0][1], r)
    t = read_tags(tmp_path / "p.jpg")
    assert t["GPSImgDirection"] == pytest.approx(heading)
    assert t["PoseHeadingDegrees"] == pytest.approx(heading)
    assert 0 <= t["GPSImgDirection"] < 360


@pytest.mark.parametrize("pitch, roll, xmp_pitch, xmp_roll", [
    (-23.1, -3.25, -23.1, -3.25), (12.5, 7.0, 12.5, 7.0), (95.0, 190.0, 90.0, -170.0),
    (-91.0, -180.0, -90.0, 180.0)])
def test_pitch_and_roll_signs(tmp_path, pitch, roll, xmp_pitch, xmp_roll):
    out, _ = tag_bytes(tmp_path, VARIANTS[0][1], appendix_b_reading(pitch=pitch, roll=roll))
    t = read_tags(tmp_path / "p.jpg")
    assert t["CameraElevationAngle"] == pytest.approx(xmp_pitch)
    assert (t["PosePitchDegrees"], t["PoseRollDegrees"]) == (xmp_pitch, xmp_roll)
    num, den = piexif.load(out)["Exif"][37893]
    assert (num < 0) == (xmp_pitch < 0) and den == 100
    assert t["reading"].roll == roll and t["reading"].pitch == pitch


def test_zero_range_writes_no_subject_distance(tmp_path):
    tag_bytes(tmp_path, VARIANTS[0][1], appendix_b_reading(range_in=0))
    assert read_tags(tmp_path / "p.jpg")["SubjectDistance"] is None


def test_original_never_opened_for_writing(tmp_path, photo, monkeypatch):
    before = photo.read_bytes()
    os.chmod(photo, 0o444)
    mtime = os.stat(photo).st_mtime_ns
    opened = []
    real_open, real_os_open = builtins.open, os.open

    def spy_open(file, mode="r", *a, **kw):
        opened.append((os.fspath(file) if not isinstance(file, int) else file, mode))
        return real_open(file, mode, *a, **kw)

    def spy_os_open(path, flags, *a, **kw):
        opened.append((os.fspath(path), flags))
        return real_os_open(path, flags, *a, **kw)

    monkeypatch.setattr(builtins, "open", spy_open)
    monkeypatch.setattr(io, "open", spy_open)
    monkeypatch.setattr(os, "open", spy_os_open)
    out = tmp_path / "out"
    reports = tag_folder([(photo, appendix_b_reading())], out)
    monkeypatch.undo()
    assert reports[0].ok
    src_opens = [m for p, m in opened if isinstance(p, str) and os.path.exists(p)
                 and os.path.samefile(p, photo)]
    assert src_opens and all(m in ("rb", os.O_RDONLY) for m in src_opens), opened
    assert any(isinstance(m, int) and m & (os.O_WRONLY | os.O_RDWR) for p, m in opened)  # the spy saw writes
    assert photo.read_bytes() == before and os.stat(photo).st_mtime_ns == mtime
    copy = out / photo.name
    assert os.stat(copy).st_mtime_ns == mtime           # the copy carries the original's time
    assert os.stat(copy).st_mode & 0o200                # ...but is an ordinary writable file
    assert sorted(os.listdir(out)) == [photo.name]      # no temporary file left


def test_refuses_the_original_itself(tmp_path, photo):
    before = photo.read_bytes()
    for dst in (photo, photo.parent / "." / photo.name):
        with pytest.raises(SimsError, match="is the original"):
            tag_copy(photo, dst, appendix_b_reading(), overwrite=True)
    link = tmp_path / "link.jpg"
    link.symlink_to(photo)
    hard = tmp_path / "hard.jpg"
    os.link(photo, hard)
    for dst in (link, hard):
        with pytest.raises(SimsError, match="is the original"):
            tag_copy(photo, dst, appendix_b_reading(), overwrite=True)
    assert photo.read_bytes() == before
    for overwrite in (False, True):                          # a folder tagged onto itself
        reports = tag_folder([(photo, appendix_b_reading())], photo.parent, overwrite=overwrite)
        assert not reports[0].ok and "is the original" in reports[0].problem
    assert photo.read_bytes() == before


def test_refuses_an_existing_copy_unless_overwrite(tmp_path, photo):
    dst = tmp_path / "copy.jpg"
    dst.write_bytes(b"keep me")
    with pytest.raises(SimsError, match=f"{dst}.*already exists"):
        tag_copy(photo, dst, appendix_b_reading())
    assert dst.read_bytes() == b"keep me"
    assert tag_copy(photo, dst, appendix_b_reading(), overwrite=True).ok
    assert read_tags(dst)["ImageDescription"] == APPENDIX_B
    assert sorted(os.listdir(tmp_path)) == ["copy.jpg", "in"]


@pytest.mark.parametrize("content, why", [
    (b"", "not a JPEG"), (b"hello, world", "not a JPEG"),
    (b"\x89PNG\r\n\x1a\n" + b"\x00" * 40, "not a JPEG"),
    (VARIANTS[0][1][:30], "truncated before the image data"),
    (VARIANTS[0][1][:2] + b"\xff", "truncated"),
    (VARIANTS[0][1][:200], "truncated before the image data"),
    (b"\xff\xd8\xff\xe0\x00\x01xx", "damaged"),
])
def test_refuses_what_is_not_a_whole_jpeg(tmp_path, content, why):
    src = tmp_path / "bad.jpg"
    src.write_bytes(content)
    with pytest.raises(SimsError, match=f"{src}: .*{why}"):
        tag_copy(src, tmp_path / "out.jpg", appendix_b_reading())
    assert not (tmp_path / "out.jpg").exists()
    assert sorted(os.listdir(tmp_path)) == ["bad.jpg"]


def test_damaged_exif_refused(tmp_path):
    tiff = b"II*\x00" + struct.pack("<I", 5000)
    src = tmp_path / "a.jpg"
    src.write_bytes(insert_segment(VARIANTS[0][1], 0xE1, b"Exif\x00\x00" + tiff, at=20))
    with pytest.raises(SimsError, match=f"{src}: damaged EXIF"):
        tag_copy(src, tmp_path / "b.jpg", appendix_b_reading())


def test_exif_too_big_refused(tmp_path):
    exif = piexif.dump({"0th": {piexif.ImageIFD.Make: b"x" * 65300}})
    src = tmp_path / "a.jpg"
    src.write_bytes(insert_segment(VARIANTS[0][1], 0xE1, exif, at=20))
    with pytest.raises(SimsError, match="64 KB"):
        tag_copy(src, tmp_path / "b.jpg", appendix_b_reading())


def test_image_data_cut_short_is_copied_with_a_warning(tmp_path):
    data = VARIANTS[0][1][:-500]
    out, report = tag_bytes(tmp_path, data)
    assert "no end marker" in report.warnings[0]
    assert out.endswith(read_jpeg(data, "x").scan)


def test_data_after_eoi_kept(tmp_path):
    data = VARIANTS[0][1] + pillow_jpeg(8, (8, 8))      # e.g. a second image (MPF)
    out, report = tag_bytes(tmp_path, data)
    assert report.warnings == [] and out.endswith(read_jpeg(data, "x").scan)


def test_missing_source_and_folder(tmp_path):
    with pytest.raises(SimsError, match="missing.jpg: cannot read"):
        tag_copy(tmp_path / "missing.jpg", tmp_path / "b.jpg", appendix_b_reading())
    src = tmp_path / "a.jpg"
    src.write_bytes(VARIANTS[0][1])
    with pytest.raises(SimsError, match="does not exist"):
        tag_copy(src, tmp_path / "no" / "b.jpg", appendix_b_reading())


def test_tag_folder_reports_and_goes_on(tmp_path):
    src = tmp_path / "in"
    src.mkdir()
    (src / "A.JPG").write_bytes(VARIANTS[0][1])
    (src / "B.JPG").write_bytes(b"not a photo")
    (src / "C.JPG").write_bytes(VARIANTS[0][1][:100])
    (src / "E.JPG").write_bytes(dict(VARIANTS)["everything"])
    other = tmp_path / "other"
    other.mkdir()
    (other / "A.JPG").write_bytes(VARIANTS[1][1])
    names = ["A.JPG", "B.JPG", "C.JPG", "D.JPG", "E.JPG"]
    pairs = [(src / n, appendix_b_reading(record=i)) for i, n in enumerate(names)]
    pairs.append((other / "A.JPG", appendix_b_reading(record=9)))
    seen = []
    out = tmp_path / "out" / "tagged"
    reports = tag_folder(pairs, out, progress=lambda i, n, name: seen.append((i, n, name)))
    assert [r.ok for r in reports] == [True, False, False, False, True, False]
    assert "not a JPEG" in reports[1].problem and "B.JPG" in reports[1].problem
    assert "truncated" in reports[2].problem and "cannot read" in reports[3].problem
    assert "already tagged" in reports[5].problem
    assert seen == [(i + 1, 6, p[0].name) for i, p in enumerate(pairs)]
    assert sorted(os.listdir(out)) == ["A.JPG", "E.JPG"]
    assert read_tags(out / "A.JPG")["reading"].record == 0
    assert read_tags(out / "E.JPG")["reading"].record == 4
    again = tag_folder(pairs[:1], out)
    assert not again[0].ok and "already exists" in again[0].problem


def test_read_tags_of_an_untagged_photo(tmp_path):
    p = tmp_path / "a.jpg"
    p.write_bytes(dict(VARIANTS)["exif_le"])
    t = read_tags(p)
    assert t["reading"] is None and t["GPSImgDirection"] is None and t["PoseRollDegrees"] is None
    p.write_bytes(b"text")
    with pytest.raises(SimsError, match="not a JPEG"):
        read_tags(p)


def test_read_tags_falls_back_to_the_description(tmp_path):
    exif = piexif.dump({"0th": {piexif.ImageIFD.ImageDescription: APPENDIX_B.encode()}})
    p = tmp_path / "a.jpg"
    p.write_bytes(pillow_jpeg(0, exif=exif))
    assert read_tags(p)["reading"] == parse_description(APPENDIX_B)
