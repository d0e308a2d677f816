"""Tagged copies of photos: each snapshot's sensor reading written into a copy's metadata
(SPEC §2.6, thesis §5.2.3 and Appendix B).

A copy gets, in EXIF,

- `ImageDescription`: the thesis's description string (`description_string`), e.g.
  `2011-08-18T16:21:45:247,-23.1000003814697,2.29999995231628,2180.39990234375,254,3,15.7`:
  rig time with milliseconds after a colon, pitch, roll, heading in tenths of a degree (the
  HMC6343's unit), sonar range in inches, category, and the focal length in mm (empty when
  unknown). Angles are the float32 values the rig records, printed as .NET prints a double:
  15 significant digits;
- `UserComment`: the whole reading as JSON (`Reading.to_json`), behind the `ASCII\\0\\0\\0`
  character-code prefix;
- `GPSImgDirection` (RATIONAL, degrees in [0, 360), 1/100 degree) with `GPSImgDirectionRef`
  `M` (magnetic: the camera's compass heading), and `GPSVersionID` 2.3.0.0 when the GPS IFD
  has none;
- `CameraElevationAngle` (Exif IFD tag 0x9405, SRATIONAL, EXIF 2.31): the pitch, up positive;
- `SubjectDistance` (RATIONAL): the sonar range in metres;
- `ExifVersion` raised to 0231 when it is missing or lower: CameraElevationAngle is an EXIF
  2.31 tag, and validators (`exiftool -validate`) flag it in an older block;

and an XMP packet with the Photo Sphere pose (`GPano:PoseHeadingDegrees` 0-360,
`GPano:PosePitchDegrees` -90..90, `GPano:PoseRollDegrees` (-180, 180], the rig's roll sign:
positive turns the camera clockwise as the photographer sees it). Only the pose is written,
never `GPano:ProjectionType` or `UsePanoramaViewer`, so viewers do not take a photo for a
panorama. An existing XMP packet keeps everything else and only its pose properties change.

The original is opened for reading only. The copy keeps every segment of the original in
order (JFIF, other APPn, COM, ICC profiles, tables) byte for byte except the EXIF and XMP
ones, and every byte from the first SOS marker to the end of the file. The EXIF block keeps
the original's bytes where they were and appends the changed IFDs (see `sims_core.jpeg`), so
every existing tag survives, maker notes included. A new EXIF segment goes after the leading
APP0 segments (JFIF, JFXX); an IFD the copy gets that the original lacked holds the tags
EXIF requires of it (`required_defaults`). A new XMP segment goes right after the EXIF one.
New segments thus come before any APP2 MPF segment, whose offsets are relative to itself and
stay right. The copy is written to a temporary file beside the destination and renamed into
place, and gets the original's access and modification times.

A copy of a tagged copy replaces the reading; its EXIF segment grows by the replaced IFDs
(a few hundred bytes) each time, since old bytes are never moved.
"""
from __future__ import annotations

import json
import math
import os
import re
import struct
from dataclasses import dataclass, field, fields
from datetime import datetime

from . import xmp
from ..errors import SimsError, read_bytes
from ..output import Outputs
from .jpeg import (APP0, APP1, ASCII, BYTE, EXIF_HEADER, LONG, RATIONAL, SHORT, SRATIONAL,
                   UNDEFINED, ExifBlock, Segment, Value, jpeg_bytes, read_jpeg)
from .xmp import POSE, XMP_HEADER

# EXIF tags written (IDs as in the EXIF 2.32 tables and ExifTool's)
IMAGE_DESCRIPTION = 0x010E
EXIF_VERSION = 0x9000
#: the ExifVersion a copy has at least (CameraElevationAngle came with EXIF 2.31)
EXIF_VERSION_MIN = b"0231"
SUBJECT_DISTANCE = 0x9206
USER_COMMENT = 0x9286
CAMERA_ELEVATION_ANGLE = 0x9405
GPS_VERSION_ID = 0x0000
GPS_IMG_DIRECTION_REF = 0x0010
GPS_IMG_DIRECTION = 0x0011
#: angles in EXIF rationals and XMP are rounded to 1/ANGLE_DEN degree
ANGLE_DEN = 100
FLOAT32_MAX = 3.4028234663852886e38
#: key and version of the JSON in UserComment
JSON_FORMAT = "sims-reading/1"
_CHARSET_ASCII = b"ASCII\x00\x00\x00"
_CHARSET_UNICODE = b"UNICODE\x00"


@dataclass(frozen=True)
class Reading:
    """The camera's sensor reading of one snapshot, as tagging writes it."""

    rig_time: datetime            # the snapshot's rig time (naive; kept to the millisecond)
    yaw: float                    # camera heading, degrees (HMC6343)
    pitch: float                  # degrees, up positive
    roll: float                   # degrees, camera turned clockwise (right side down) positive
    range_in: int                 # sonar range, inches
    category: int                 # pad button, 1-4
    focal_mm: float | None = None  # focal length from the photo's EXIF, mm
    record: int | None = None     # index of the snapshot's record in the walk
    source: str | None = None     # the walk the reading comes from
    viewpoint: int | None = None  # index of the photo's viewpoint on the route
    x: float | None = None        # viewpoint position, stride units or metres
    y: float | None = None

    def __post_init__(self):
        def put(name, value):
            object.__setattr__(self, name, value)

        if not isinstance(self.rig_time, datetime) or self.rig_time.tzinfo is not None:
            raise SimsError(f"reading: rig_time must be a naive datetime, not {self.rig_time!r}")
        put("rig_time", self.rig_time.replace(microsecond=self.rig_time.microsecond // 1000 * 1000))
        for name in ("yaw", "pitch", "roll", "focal_mm", "x", "y"):
            v = getattr(self, name)
            if v is None and name in ("focal_mm", "x", "y"):
                continue
            try:
                v = float(v)
            except (TypeError, ValueError):
                raise SimsError(f"reading: {name} must be a number, not {v!r}") from None
            if not math.isfinite(v):
                raise SimsError(f"reading: {name} must be finite, not {v}")
            if name in ("yaw", "pitch", "roll") and abs(v) > FLOAT32_MAX:
                raise SimsError(f"reading: {name} {v} does not fit the rig's float32")
            put(name, v)
        if self.focal_mm is not None and self.focal_mm <= 0:
            raise SimsError(f"reading: focal_mm must be positive, not {self.focal_mm}")
        for name in ("range_in", "category", "record", "viewpoint"):
            v = getattr(self, name)
            if v is None and name in ("record", "viewpoint"):
                continue
            try:
                iv = int(v)
                ok = iv == float(v)
            except (TypeError, ValueError, OverflowError):
                ok = False
            if not ok or (name in ("range_in", "category") and iv < 0):
                limit = " >= 0" if name in ("range_in", "category") else ""
                raise SimsError(f"reading: {name} must be a whole number{limit}, not {v!r}")
            put(name, iv)
        if self.source is not None:
            put("source", str(self.source))

    def to_dict(self) -> dict:
        """The reading as JSON-ready values (rig_time ISO 8601 with milliseconds); optional
        fields only when set."""
        d = {"format": JSON_FORMAT}
        for f in fields(self):
            v = getattr(self, f.name)
            if v is None:
                continue
            d[f.name] = v.isoformat(timespec="milliseconds") if f.name == "rig_time" else v
        return d

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), separators=(",", ":"))

    @classmethod
    def from_dict(cls, d: dict) -> "Reading":
        """The inverse of `to_dict`; unknown keys are ignored. SimsError when it is not one."""
        if not isinstance(d, dict) or d.get("format") != JSON_FORMAT:
            raise SimsError("reading: not a SIMS reading")
        names = {f.name for f in fields(cls)}
        kw = {k: v for k, v in d.items() if k in names}
        try:
            kw["rig_time"] = datetime.fromisoformat(kw["rig_time"])
            return cls(**kw)
        except (KeyError, TypeError, ValueError) as e:
            raise SimsError(f"reading: incomplete or malformed ({e})") from None

    @classmethod
    def from_json(cls, text: str) -> "Reading":
        try:
            d = json.loads(text)
        except RecursionError:
            raise SimsError("reading: not JSON (nested too deeply)") from None
        except ValueError as e:
            raise SimsError(f"reading: not JSON ({e})") from None
        return cls.from_dict(d)


# --- the thesis's description string (Appendix B) -----------------------------------------

def _f32(x: float) -> float:
    """x rounded to float32, as the rig stores its angles."""
    return struct.unpack("<f", struct.pack("<f", x))[0]


def net_double(x: float) -> str:
    """x as .NET Framework's Double.ToString() prints it: 15 significant digits, exponent
    `E+XX` outside 1e-5 .. 1e15, and `0` for zero of either sign."""
    if x == 0:
        return "0"
    s = format(x, ".15g")
    if "e" in s:
        mant, exp = s.split("e")
        s = f"{mant}E{exp[0]}{exp[1:].lstrip('0').rjust(2, '0')}"
    return s


def heading_deg(yaw: float) -> float:
    """yaw in [0, 360)."""
    h = yaw % 360.0
    return 0.0 if h >= 360.0 else h


def _stamp(t: datetime) -> str:
    return (f"{t.year:04d}-{t.month:02d}-{t.day:02d}T{t.hour:02d}:{t.minute:02d}:"
            f"{t.second:02d}:{t.microsecond // 1000:03d}")


def description_string(reading: Reading) -> str:
    """The thesis's Appendix B string: time, pitch, roll, heading ×10, range, category, focal."""
    tenths = _f32(heading_deg(reading.yaw) * 10.0)
    if tenths >= 3600.0:
        tenths = 0.0
    focal = "" if reading.focal_mm is None else net_double(reading.focal_mm)
    return ",".join([_stamp(reading.rig_time), net_double(_f32(reading.pitch)),
                     net_double(_f32(reading.roll)), net_double(tenths),
                     str(reading.range_in), str(reading.category), focal])


_RE_STAMP = re.compile(r"(\d{4})-(\d{2})-(\d{2})T(\d{2}):(\d{2}):(\d{2})[:.](\d{3})")
_RE_NUM = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_RE_INT = re.compile(r"\+?\d+")


def parse_description(text: str) -> Reading:
    """A `Reading` from a description string, with or without the 7th (focal length) field.
    The heading field is tenths of a degree. SimsError saying what is wrong."""
    s = text.strip().rstrip("\x00") if isinstance(text, str) else None
    parts = [p.strip() for p in s.split(",")] if s else []
    if len(parts) not in (6, 7):
        raise SimsError(f"description {text!r}: expected 6 or 7 comma-separated fields "
                        f"(time, pitch, roll, heading x10, range, category[, focal mm]), "
                        f"found {len(parts)}")
    m = _RE_STAMP.fullmatch(parts[0])
    if not m:
        raise SimsError(f"description {text!r}: {parts[0]!r} is not a time "
                        "yyyy-mm-ddThh:mm:ss:fff")
    y, mo, d, h, mi, sec, ms = (int(g) for g in m.groups())
    try:
        t = datetime(y, mo, d, h, mi, sec, ms * 1000)
    except ValueError as e:
        raise SimsError(f"description {text!r}: {parts[0]!r} is not a valid time ({e})") \
            from None
    nums = []
    for name, p in zip(("pitch", "roll", "heading"), parts[1:4]):
        if not _RE_NUM.fullmatch(p):
            raise SimsError(f"description {text!r}: {name} {p!r} is not a number")
        nums.append(float(p))
    ints = []
    for name, p in zip(("range", "category"), parts[4:6]):
        if not _RE_INT.fullmatch(p):
            raise SimsError(f"description {text!r}: {name} {p!r} is not a whole number")
        ints.append(int(p))
    focal = None
    if len(parts) == 7 and parts[6]:
        if not _RE_NUM.fullmatch(parts[6]) or float(parts[6]) <= 0:
            raise SimsError(f"description {text!r}: focal length {parts[6]!r} is not a "
                            "positive number")
        focal = float(parts[6])
    pitch, roll, tenths = nums
    return Reading(rig_time=t, yaw=tenths / 10.0, pitch=pitch, roll=roll, range_in=ints[0],
                   category=ints[1], focal_mm=focal)


# --- values written -----------------------------------------------------------------------

def _pose(reading: Reading) -> tuple[int, int, int]:
    """(heading, pitch, roll) in 1/ANGLE_DEN degree: heading in [0, 360), pitch clamped to
    [-90, 90], roll in (-180, 180]."""
    h = round(heading_deg(reading.yaw) * ANGLE_DEN) % (360 * ANGLE_DEN)
    p = round(max(-90.0, min(90.0, reading.pitch)) * ANGLE_DEN)
    r = round(reading.roll * ANGLE_DEN) % (360 * ANGLE_DEN)
    if r > 180 * ANGLE_DEN:
        r -= 360 * ANGLE_DEN
    return h, p, r


def _angle_text(hundredths: int) -> str:
    return net_double(hundredths / ANGLE_DEN)


def exif_changes(reading: Reading, block: ExifBlock | None) -> dict:
    """The EXIF tags to write for `reading`, given the copy's existing EXIF (or None)."""
    h, p, _ = _pose(reading)
    comment = _CHARSET_ASCII + reading.to_json().encode("ascii")
    exif = {USER_COMMENT: Value(UNDEFINED, comment),
            CAMERA_ELEVATION_ANGLE: Value(SRATIONAL, ((p, ANGLE_DEN),))}
    if reading.range_in > 0:
        exif[SUBJECT_DISTANCE] = Value(RATIONAL, ((reading.range_in * 254, 10_000),))
    version = None if block is None else block.get("Exif", EXIF_VERSION)
    if not (isinstance(version, bytes) and len(version) == 4 and version >= EXIF_VERSION_MIN):
        # CameraElevationAngle is an EXIF 2.31 tag: the block now is 2.31
        exif[EXIF_VERSION] = Value(UNDEFINED, EXIF_VERSION_MIN)
    gps = {GPS_IMG_DIRECTION_REF: Value(ASCII, b"M\x00"),
           GPS_IMG_DIRECTION: Value(RATIONAL, ((h, ANGLE_DEN),))}
    if block is None or block.get("GPS", GPS_VERSION_ID) is None:
        gps[GPS_VERSION_ID] = Value(BYTE, bytes([2, 3, 0, 0]))
    desc = description_string(reading).encode("ascii") + b"\x00"
    return {"0th": {IMAGE_DESCRIPTION: Value(ASCII, desc)}, "Exif": exif, "GPS": gps}


_SOF = {*range(0xC0, 0xC4), *range(0xC5, 0xC8), *range(0xC9, 0xCC), *range(0xCD, 0xD0)}


def required_defaults(segments) -> dict:
    """The tags EXIF requires of a JPEG in IFD0 and the Exif IFD, for an IFD the copy gets
    that the original lacked: EXIF's defaults, or read from the file (resolution from JFIF,
    size and components from SOF); ColorSpace 0xFFFF, uncalibrated. An IFD that exists is
    left as it is."""
    xres = yres = (72, 1)
    unit = 2
    width = height = ncomp = None
    for s in segments:
        pl = s.payload
        if s.is_app(0, b"JFIF\x00") and len(pl) >= 12 and pl[7] in (1, 2):
            x, y = struct.unpack(">HH", pl[8:12])
            if x and y:
                xres, yres, unit = (x, 1), (y, 1), pl[7] + 1
        elif s.marker in _SOF and len(pl) >= 6 and width is None:
            height, width = struct.unpack(">HH", pl[1:5])
            ncomp = pl[5]
    ifd0 = {0x011A: Value(RATIONAL, (xres,)), 0x011B: Value(RATIONAL, (yres,)),
            0x0128: Value(SHORT, (unit,)), 0x0213: Value(SHORT, (1,))}
    exif = {0xA000: Value(UNDEFINED, b"0100"), 0xA001: Value(SHORT, (0xFFFF,))}
    if width and height:
        exif[0xA002] = Value(LONG, (width,))
        exif[0xA003] = Value(LONG, (height,))
    if ncomp in (1, 3):
        exif[0x9101] = Value(UNDEFINED, bytes([1, 2, 3, 0]) if ncomp == 3 else bytes([1, 0, 0, 0]))
    return {"0th": ifd0, "Exif": exif}


def xmp_pose_values(reading: Reading) -> dict:
    """{property: text} of the GPano pose written for `reading`."""
    return dict(zip(POSE, (_angle_text(v) for v in _pose(reading))))


def new_xmp(reading: Reading) -> bytes:
    """A fresh XMP packet holding the reading's pose."""
    return xmp.new_packet(xmp_pose_values(reading))


def update_xmp(packet: bytes, reading: Reading) -> bytes:
    """`packet` with its pose properties replaced by the reading's (see xmp.update_packet)."""
    return xmp.update_packet(packet, xmp_pose_values(reading))


read_xmp_pose = xmp.read_pose


# --- tagging files ------------------------------------------------------------------------

@dataclass
class TagReport:
    """What became of one photo: `ok` with the copy's path, or the problem."""

    src: str
    dst: str | None
    ok: bool
    problem: str | None = None
    warnings: list = field(default_factory=list)


def _is_exif(seg: Segment) -> bool:
    return seg.marker == APP1 and seg.payload.startswith(b"Exif\x00")


def _is_xmp(seg: Segment) -> bool:
    return seg.marker == APP1 and seg.payload.startswith(XMP_HEADER)


def tagged_bytes(data: bytes, reading: Reading, name: str) -> tuple[bytes, list]:
    """(the tagged copy's bytes, warnings) for the JPEG `data`; SimsError naming `name`."""
    jpeg = read_jpeg(data, name)
    warnings = []
    if not jpeg.complete:
        warnings.append(f"{name}: the image data has no end marker (file cut short?); "
                        "copied as it is")
    segs = list(jpeg.segments)
    exif_at = next((i for i, s in enumerate(segs) if _is_exif(s)), None)
    block = None
    if exif_at is not None:
        payload = segs[exif_at].payload
        block = ExifBlock(payload[6:], name)
        head = payload[:6]
    else:
        head = EXIF_HEADER
    changes = exif_changes(reading, block)
    for key, tags in required_defaults(segs).items():   # only in the IFDs this creates
        if block is None or key not in block.ifds:
            changes[key] = {**tags, **changes[key]}
    tiff = ExifBlock.new(changes) if block is None else block.with_changes(changes)
    try:
        exif_seg = Segment.make(APP1, head + tiff)
    except ValueError:
        raise SimsError(f"{name}: the EXIF segment would exceed 64 KB with the reading added")
    if exif_at is not None:
        segs[exif_at] = exif_seg
    else:
        exif_at = 0
        while exif_at < len(segs) and segs[exif_at].marker == APP0:
            exif_at += 1
        segs.insert(exif_at, exif_seg)
    xmp_at = next((i for i, s in enumerate(segs) if _is_xmp(s)), None)
    if xmp_at is None:
        segs.insert(exif_at + 1, Segment.make(APP1, XMP_HEADER + new_xmp(reading)))
    else:
        try:
            packet = update_xmp(segs[xmp_at].payload[len(XMP_HEADER):], reading)
            segs[xmp_at] = Segment.make(APP1, XMP_HEADER + packet)
        except ValueError as e:
            warnings.append(f"{name}: existing XMP kept as it is, pose not written to XMP ({e})")
    out = jpeg_bytes(segs, jpeg.scan)
    if read_jpeg(out, name).scan != jpeg.scan:  # the promise, checked on every copy
        raise SimsError(f"{name}: internal error: the copy's image data would differ")
    return out, warnings


def _same_file(a: str, b: str) -> bool:
    if os.path.realpath(a) == os.path.realpath(b):
        return True
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def _check_destination(src: str, dst: str, overwrite: bool) -> None:
    if _same_file(src, dst):
        raise SimsError(f"{dst}: is the original photo {src}; tagging writes a copy elsewhere")
    if os.path.isdir(dst):
        raise SimsError(f"{dst}: is a folder, not a file name for the copy")
    if os.path.lexists(dst) and not overwrite:
        raise SimsError(f"{dst}: already exists (not overwritten)")
    folder = os.path.dirname(os.path.abspath(dst))
    if not os.path.isdir(folder):
        raise SimsError(f"{dst}: folder {folder} does not exist")


def tag_copy(src, dst, reading: Reading, overwrite: bool = False,
             outputs: Outputs | None = None) -> TagReport:
    """Write a copy of the JPEG `src` to `dst` with `reading` in its metadata.

    The copy's bytes from the first SOS marker on equal the original's; `src` is only ever
    opened for reading. Refuses (SimsError naming the file) a `dst` that is `src` (also through
    a link), an existing `dst` unless `overwrite`, a missing destination folder, and a `src`
    that is not a readable JPEG or is cut short before its image data.
    """
    src, dst = os.fspath(src), os.fspath(dst)
    _check_destination(src, dst, overwrite)
    try:
        with open(src, "rb") as f:
            st = os.fstat(f.fileno())
            data = f.read()
    except OSError as e:
        raise SimsError(f"{src}: cannot read ({e.strerror or e})") from None
    out, warnings = tagged_bytes(data, reading, src)
    guard = outputs if outputs is not None else Outputs()
    guard.add_input(src)
    guard.write_new(dst, out, (st.st_atime_ns, st.st_mtime_ns), overwrite)
    return TagReport(src=src, dst=dst, ok=True, warnings=warnings)


def tag_folder(pairs, out_dir, progress=None, overwrite: bool = False,
               outputs: Outputs | None = None) -> list:
    """Tag a copy of each (photo path, Reading) into `out_dir` under the photo's own name.

    Returns one TagReport per pair, in order; a photo that cannot be tagged is reported and
    the others go on. `progress(i, n, name)` is called after each photo. `outputs` guards
    the inputs of the work (the photo folder: no copy lands in it).
    """
    out_dir = os.fspath(out_dir)
    pairs = list(pairs)
    guard = outputs if outputs is not None else Outputs()
    guard.check_folder(out_dir)
    try:
        os.makedirs(out_dir, exist_ok=True)
    except OSError as e:
        raise SimsError(f"{out_dir}: cannot create the folder ({e.strerror or e})") from None
    reports = []
    written = set()
    for i, (src, reading) in enumerate(pairs):
        src = os.fspath(src)
        name = os.path.basename(src)
        dst = os.path.join(out_dir, name)
        if os.path.normcase(name) in written:
            reports.append(TagReport(src, None, False,
                                     f"{src}: another photo named {name} was already tagged "
                                     f"into {out_dir}"))
        else:
            try:
                reports.append(tag_copy(src, dst, reading, overwrite=overwrite, outputs=guard))
                written.add(os.path.normcase(name))
            except SimsError as e:
                reports.append(TagReport(src, None, False, str(e)))
            except OSError as e:
                reports.append(TagReport(src, None, False, f"{src}: {e.strerror or e}"))
        if progress:
            progress(i + 1, len(pairs), name)
    return reports


# --- reading back -------------------------------------------------------------------------

def _comment_text(raw: bytes, order: str) -> str | None:
    code, body = raw[:8], raw[8:]
    if code == _CHARSET_ASCII:
        return body.rstrip(b"\x00").decode("ascii", "replace")
    if code == _CHARSET_UNICODE:
        enc = "utf-16-le" if order == "<" else "utf-16-be"
        return body.decode(enc, "replace").rstrip("\x00")
    if code == b"\x00" * 8:
        return body.rstrip(b"\x00").decode("utf-8", "replace")
    return None


def _ratio(v):
    if isinstance(v, tuple) and len(v) == 2 and isinstance(v[0], int):
        return v[0] / v[1] if v[1] else None
    return None


def read_tags(path) -> dict:
    """What `tag_copy` writes, read back from a JPEG (None for what is absent):
    ImageDescription, UserComment (text), GPSImgDirection, GPSImgDirectionRef,
    CameraElevationAngle, SubjectDistance (metres), the XMP pose properties, and `reading`:
    the Reading of the UserComment JSON, else of the description string, else None.
    SimsError when the file cannot be read, is not a JPEG or its EXIF is damaged."""
    path = os.fspath(path)
    data = read_bytes(path)
    jpeg = read_jpeg(data, path)
    out = {k: None for k in ("ImageDescription", "UserComment", "GPSImgDirection",
                             "GPSImgDirectionRef", "CameraElevationAngle", "SubjectDistance",
                             *POSE, "reading")}
    exif = next((s for s in jpeg.segments if _is_exif(s)), None)
    if exif is not None:
        block = ExifBlock(exif.payload[6:], path)
        desc = block.get("0th", IMAGE_DESCRIPTION)
        if isinstance(desc, bytes):
            out["ImageDescription"] = desc.decode("latin-1")
        ref = block.get("GPS", GPS_IMG_DIRECTION_REF)
        if isinstance(ref, bytes):
            out["GPSImgDirectionRef"] = ref.decode("latin-1")
        out["GPSImgDirection"] = _ratio(block.get("GPS", GPS_IMG_DIRECTION))
        out["CameraElevationAngle"] = _ratio(block.get("Exif", CAMERA_ELEVATION_ANGLE))
        out["SubjectDistance"] = _ratio(block.get("Exif", SUBJECT_DISTANCE))
        comment = block.get("Exif", USER_COMMENT)
        if isinstance(comment, bytes):
            out["UserComment"] = _comment_text(comment, block.order)
    xmp = next((s for s in jpeg.segments if _is_xmp(s)), None)
    if xmp is not None:
        try:
            out.update(read_xmp_pose(xmp.payload[len(XMP_HEADER):]))
        except ValueError:
            pass
    for parse, text in ((Reading.from_json, out["UserComment"]),
                        (parse_description, out["ImageDescription"])):
        if text and out["reading"] is None:
            try:
                out["reading"] = parse(text)
            except SimsError:
                pass
    return out
