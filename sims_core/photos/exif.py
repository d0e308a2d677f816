"""Photo import: the camera's JPEGs, their EXIF times and their angle of view (SPEC §1.4).

`read_photo` reads one file and `scan_folder` a folder of them, for `matching` to pair with
the walk's snapshot records. Files are opened read-only and pixel data is never decoded: the
JPEG's marker segments are walked up to the image data, which gives the frame size (from the
SOF header, so an absurd declared size is refused before anything looks at the pixels) and
the EXIF segment (read with piexif, with Pillow's EXIF reader as a fallback); the file counts
as complete when an end-of-image marker follows the image data.

Camera time: `DateTimeOriginal` plus `SubSecTimeOriginal` when present, as .NET ticks on
the camera's own clock (`camera_ticks`). EXIF floors the time to its resolution
(`time_resolution_s`: 1 s, or 10^-n s for n sub-second digits), so the shutter fell in
[camera time, camera time + resolution).

Angle of view, per image axis (Eq. 5.1): α = 2·atan(d / 2f). The sensor size d comes from,
in order:
- '35mm': `FocalLengthIn35mmFilm`. crop = f35 / f, and the image spans the 35 mm frame's
  diagonal (43.27 mm) divided by the crop, at the image's own aspect ratio. That is Hugin's
  convention and the one makers use to state an equivalent focal length; ExifTool's (36 mm
  on the long side) gives a ≈4 % wider angle on 4:3 images.
- 'table': the camera table (`resources/cameras.json`, Make/Model → sensor mm).
- 'setting': `PhotoOptions.sensor_mm`.
Otherwise hfov/vfov stay None and the photo says why. A table or setting sensor whose aspect
ratio differs from the image's by more than 3 % is cropped to the largest rectangle of the
image's aspect (a 16:9 photo from a 4:3 sensor uses its full width). A photo shown taller
than wide (EXIF orientation 5-8 on a landscape frame, or a portrait frame) swaps the axes.
"""
from __future__ import annotations

import datetime as _dt
import functools
import json
import math
import os
import re
from dataclasses import dataclass, field

import piexif

from ..errors import SimsError
from ..resources import resource
from ..formats.records import TICKS_PER_SECOND

EPOCH = _dt.datetime(1, 1, 1)                     # .NET DateTime zero
FULL_FRAME_DIAGONAL_MM = math.hypot(36.0, 24.0)   # 43.27 mm
#: twice Pillow's MAX_IMAGE_PIXELS: the declared size above which Pillow itself refuses to
#: open an image as a decompression bomb (179 MP; the largest cameras make ~100 MP)
DEFAULT_MAX_PIXELS = 2 * 89_478_485
#: a sensor and an image whose aspect ratios differ by less than this are the same frame
ASPECT_SLACK = 0.03
CAMERA_TABLE = resource("cameras.json")
#: used when the table file is not installed: the rig's own camera (thesis §5.2.3)
_BUILTIN_CAMERAS = [{"make": "SAMSUNG", "model": "ES15", "sensor_mm": [6.13, 4.60],
                     "type": '1/2.33"', "source": "thesis §5.2.3"}]

# EXIF tags
_ORIENTATION = 274
_MAKE, _MODEL = 271, 272
_EXIF_IFD = 34665
_DATETIME_ORIGINAL = 36867
_SUBSEC_ORIGINAL = 37521
_FOCAL_LENGTH = 37386
_FOCAL_35MM = 41989

# JPEG markers
_SOI, _EOI, _SOS, _APP1 = 0xD8, 0xD9, 0xDA, 0xE1
_SOF = frozenset(range(0xC0, 0xD0)) - {0xC4, 0xC8, 0xCC}
_STANDALONE = frozenset(range(0xD0, 0xD8)) | {0x01}


@dataclass(frozen=True)
class PhotoOptions:
    """How photos are read and matched to snapshot records."""

    offset_s: float | None = None    # camera clock minus rig clock, s (None: estimate it)
    sensor_mm: tuple | None = None   # sensor width x height, mm, for cameras not in the table
    max_pixels: int = DEFAULT_MAX_PIXELS   # refuse JPEGs declaring more pixels than this
    tolerance_s: float = 0.5         # a snapshot may fall this far outside its photo's EXIF
    #                                  time interval (shutter lag, clock drift, jitter)
    recursive: bool = False          # scan_folder: also read the folder's subfolders
    camera_table: str | None = None  # a camera table JSON instead of resources/cameras.json

    def __post_init__(self):
        if self.offset_s is not None and not (isinstance(self.offset_s, (int, float))
                                              and math.isfinite(self.offset_s)
                                              and abs(self.offset_s) < 3.1e11):
            raise SimsError(f"photo_offset_s must be a finite number of seconds within "
                            f"±3.1e11 (got {self.offset_s!r})")
        if self.sensor_mm is not None:
            s = tuple(self.sensor_mm)
            if len(s) != 2 or not all(isinstance(v, (int, float)) and 0 < v < 100 for v in s):
                raise SimsError(f"photo sensor_mm must be two sizes in mm, 0..100 "
                                f"(got {self.sensor_mm!r})")
            object.__setattr__(self, "sensor_mm", (float(s[0]), float(s[1])))
        if not (isinstance(self.max_pixels, int) and self.max_pixels >= 1):
            raise SimsError(f"photo max_pixels must be a positive integer "
                            f"(got {self.max_pixels!r})")
        if not (isinstance(self.tolerance_s, (int, float)) and 0 <= self.tolerance_s <= 60):
            raise SimsError(f"photo tolerance_s must be 0..60 s (got {self.tolerance_s!r})")


@dataclass(eq=False)
class PhotoInfo:
    """What SIMS knows of one photo file. Sizes in pixels as displayed (after orientation)."""

    path: str
    name: str                         # path relative to the scanned folder
    width: int
    height: int
    orientation: int = 1              # EXIF Orientation (1-8)
    datetime_original: _dt.datetime | None = None   # naive, camera clock, whole seconds
    subsec: str | None = None         # SubSecTimeOriginal digits, as written
    camera_ticks: int | None = None   # .NET ticks of the camera clock (None: no time)
    time_resolution_s: float = 1.0    # EXIF floors camera_ticks to this
    make: str = ""
    model: str = ""
    focal_mm: float | None = None
    focal_35mm: float | None = None
    sensor_mm: tuple | None = None    # (long side, short side) of the sensor, mm
    sensor_source: str | None = None  # '35mm' | 'table' | 'setting'
    hfov: float | None = None         # degrees across the displayed image
    vfov: float | None = None
    size_bytes: int = 0
    problems: list = field(default_factory=list)

    @property
    def camera_time(self) -> _dt.datetime | None:
        """The camera-clock time with its sub-seconds (microsecond precision)."""
        if self.camera_ticks is None:
            return None
        return EPOCH + _dt.timedelta(microseconds=self.camera_ticks // 10)

    @property
    def portrait(self) -> bool:
        return self.height > self.width

    def summary(self) -> dict:
        return {"file": self.name, "width": self.width, "height": self.height,
                "orientation": self.orientation,
                "camera_time": None if self.camera_time is None
                else self.camera_time.isoformat(),
                "make": self.make, "model": self.model, "focal_mm": self.focal_mm,
                "focal_35mm": self.focal_35mm,
                "sensor_mm": list(self.sensor_mm) if self.sensor_mm else None,
                "sensor_source": self.sensor_source, "hfov": self.hfov, "vfov": self.vfov,
                "problems": list(self.problems)}


# --- angle of view ------------------------------------------------------------------------
#: a focal length outside this (mm) is no lens's: a damaged or hostile EXIF value
FOCAL_MM = (0.1, 10000.0)


def angle_of_view(focal_mm: float, width_mm: float, height_mm: float) -> tuple[float, float]:
    """Horizontal and vertical angle of view in degrees (Eq. 5.1: α = 2·atan(d / 2f))."""
    return (math.degrees(2 * math.atan(width_mm / (2 * focal_mm))),
            math.degrees(2 * math.atan(height_mm / (2 * focal_mm))))


def sensor_from_35mm(focal_mm: float, focal_35mm: float, width: int, height: int) -> tuple:
    """(long, short) mm of the frame an image spans, from its 35 mm equivalent focal length.

    The image's diagonal is the 35 mm frame's (43.27 mm) over the crop factor f35 / f.
    """
    diag = FULL_FRAME_DIAGONAL_MM * focal_mm / focal_35mm
    a = max(width, height) / max(min(width, height), 1)
    short = diag / math.hypot(a, 1.0)
    return (a * short, short)


def image_frame(sensor_mm: tuple, width: int, height: int) -> tuple:
    """(long, short) mm of the part of a sensor that an image of width x height pixels spans.

    The largest rectangle of the image's aspect ratio inside the sensor; the whole sensor when
    the two aspect ratios agree within ASPECT_SLACK.
    """
    long_mm, short_mm = max(sensor_mm), min(sensor_mm)
    a_img = max(width, height) / max(min(width, height), 1)
    a_sen = long_mm / short_mm
    if abs(a_img / a_sen - 1) <= ASPECT_SLACK:
        return (long_mm, short_mm)
    if a_img > a_sen:                  # wider image: full long side, short side cropped
        return (long_mm, long_mm / a_img)
    return (short_mm * a_img, short_mm)


def _fov(info: PhotoInfo, frame: tuple) -> None:
    long_mm, short_mm = frame
    w_mm, h_mm = (short_mm, long_mm) if info.portrait else (long_mm, short_mm)
    h, v = angle_of_view(info.focal_mm, w_mm, h_mm)
    info.hfov, info.vfov = round(h, 4), round(v, 4)


# --- camera table ---------------------------------------------------------------------------
def _norm_make(make: str) -> str:
    words = make.upper().replace("\x00", " ").replace(",", " ").replace(".", " ").split()
    return words[0] if words else ""


def _norm_model(make: str, model: str) -> str:
    m = " ".join(model.upper().replace("\x00", " ").split())
    first = _norm_make(make)
    if first and m.startswith(first + " "):
        m = m[len(first) + 1:]
    return m


@functools.lru_cache(maxsize=8)
def _load_table(path: str, mtime: float) -> dict:
    try:
        with open(path, encoding="utf-8") as f:
            doc = json.load(f)
        entries = doc["cameras"]
        table = {}
        for e in entries:
            w, h = (float(v) for v in e["sensor_mm"])
            if not (0 < w < 100 and 0 < h < 100):
                raise ValueError(f"sensor_mm out of range for {e['make']} {e['model']}")
            table[(_norm_make(e["make"]), _norm_model(e["make"], e["model"]))] = (
                (max(w, h), min(w, h)), dict(e))
        return table
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise SimsError(f"{path}: not a camera table ({exc})") from None


def camera_table(path: str | None = None) -> dict:
    """{(make, model) normalised: ((long, short) mm, entry)} of a camera table file."""
    path = CAMERA_TABLE if path is None else os.fspath(path)
    if path == CAMERA_TABLE and not os.path.exists(path):
        return {(_norm_make(e["make"]), _norm_model(e["make"], e["model"])):
                (tuple(e["sensor_mm"]), dict(e)) for e in _BUILTIN_CAMERAS}
    try:
        mtime = os.stat(path).st_mtime
    except OSError as exc:
        raise SimsError(f"{path}: cannot read the camera table ({exc.strerror})") from None
    return _load_table(path, mtime)


def lookup_sensor(make: str, model: str, table: dict | None = None) -> tuple | None:
    """(long, short) sensor mm of a camera by its EXIF Make and Model, or None if unknown."""
    table = camera_table() if table is None else table
    hit = table.get((_norm_make(make), _norm_model(make, model)))
    return None if hit is None else hit[0]


# --- reading one file ---------------------------------------------------------------------
def _content_kind(head: bytes) -> str:
    """A few words on what a file that is not a JPEG looks like it is."""
    if head.startswith(b"\x89PNG\r\n\x1a\n"):
        return "a PNG image"
    if head[:6] in (b"GIF87a", b"GIF89a"):
        return "a GIF image"
    if head[:4] in (b"II*\x00", b"MM\x00*"):
        return "a TIFF image (or camera raw file)"
    if head[4:8] == b"ftyp":
        return "an ISO media file (HEIC/MP4/MOV)"
    if head[:4] == b"RIFF":
        return "a RIFF file (WebP/AVI/WAV)"
    if head[:2] == b"BM":
        return "a BMP image"
    if head[:5] == b"%PDF-":
        return "a PDF document"
    if head[:4] == b"PK\x03\x04":
        return "a ZIP archive"
    sample = head[:256]
    if sample and all(32 <= b < 127 or b in (9, 10, 13) for b in sample):
        return "text"
    return "unrecognised content"


class _NeedMore(Exception):
    """The headers go on past the bytes read so far."""


def _parse_jpeg(buf, name: str, max_pixels: int, total: int | None = None):
    """(width, height, TIFF bytes of the EXIF segment or None, where the image data start)
    of a JPEG's headers, from its first bytes `buf` (of `total` in the file).

    Walks the marker segments from SOI to SOS without decoding anything; raises SimsError
    for a file that is not a JPEG, is cut short or declares more than max_pixels, and
    _NeedMore when the headers go on past `buf` in a longer file.
    """
    n = len(buf)
    full = n if total is None else total
    if n < 2 or buf[0] != 0xFF or buf[1] != _SOI:
        if full < 2 and full and buf[0] == 0xFF:
            raise SimsError(f"{name}: truncated JPEG ({full} byte)")
        raise SimsError(f"{name}: not a JPEG ({_content_kind(bytes(buf[:256]))})")

    def cut(where):
        if n < full:
            return _NeedMore()
        return SimsError(f"{name}: truncated JPEG (the file ends {where}, at byte {full})")

    pos, tiff, frame = 2, None, None
    while True:
        if pos >= n:
            raise cut("in its headers")
        if buf[pos] != 0xFF:
            raise SimsError(f"{name}: corrupt JPEG (no marker at byte {pos})")
        while pos < n and buf[pos] == 0xFF:
            pos += 1
        if pos >= n:
            raise cut("in its headers")
        marker = buf[pos]
        pos += 1
        if marker in _STANDALONE:
            continue
        if marker == _EOI:
            raise SimsError(f"{name}: JPEG holds no image (its end marker comes first)")
        if marker in (0x00, _SOI):
            raise SimsError(f"{name}: corrupt JPEG (bad marker at byte {pos - 1})")
        if pos + 2 > n:
            raise cut("in its headers")
        length = (buf[pos] << 8) | buf[pos + 1]
        end = pos + length
        if length < 2:
            raise SimsError(f"{name}: corrupt JPEG (bad segment length at byte {pos})")
        if end > n:
            raise cut("in its headers")
        if marker == _APP1 and tiff is None and buf[pos + 2:pos + 8] == b"Exif\x00\x00":
            tiff = bytes(buf[pos + 8:end])
        elif marker in _SOF and frame is None:
            if length < 8:
                raise SimsError(f"{name}: corrupt JPEG (short frame header)")
            h = (buf[pos + 3] << 8) | buf[pos + 4]
            w = (buf[pos + 5] << 8) | buf[pos + 6]
            if w == 0 or h == 0:
                raise SimsError(f"{name}: unsupported JPEG (frame header declares {w}x{h})")
            if w * h > max_pixels:
                raise SimsError(
                    f"{name}: refused: declares {w}x{h} pixels ({w * h / 1e6:.0f} MP), more "
                    f"than the limit of {max_pixels / 1e6:.0f} MP (max_pixels); a "
                    f"decompression bomb or a damaged header, not opened")
            frame = (w, h)
        elif marker == _SOS:
            if frame is None:
                raise SimsError(f"{name}: corrupt JPEG (image data before its frame header)")
            pos = end
            break
        pos = end
    return frame[0], frame[1], tiff, pos


#: the headers are read in this much at first (most photos' EXIF and thumbnail fit), then 4×
HEAD_BYTES = 256 * 1024
#: the end marker is looked for backwards from the end of the file, this much at a time
TAIL_BYTES = 256 * 1024


def _read_at(fd: int, offset: int, length: int) -> bytes:
    """`length` bytes at `offset` (fewer where the file now ends: it shrank under us)."""
    out = []
    while length > 0:
        b = os.pread(fd, length, offset)
        if not b:
            break
        out.append(b)
        offset += len(b)
        length -= len(b)
    return b"".join(out)


def _has_end_marker(fd: int, start: int, size: int) -> bool:
    """Whether FF D9 lies anywhere from `start` to the end (read backwards in blocks)."""
    hi = size
    while hi > start:
        lo = max(start, hi - TAIL_BYTES)
        block = _read_at(fd, lo, hi - lo + (1 if hi < size else 0))
        if b"\xff\xd9" in block:
            return True
        hi = lo
    return False


def _read_headers(f, name: str, max_pixels: int):
    """(size, width, height, TIFF bytes or None) of an open JPEG, reading what is needed:
    the headers and the end; a file that shrinks while it is read is a message, never a
    crash (a photo rewritten in place, a drive pulled)."""
    fd = f.fileno()
    size = os.fstat(fd).st_size
    if size == 0:
        raise SimsError(f"{name}: empty file (0 bytes)")
    want = min(size, HEAD_BYTES)
    while True:
        head = _read_at(fd, 0, want)
        if len(head) < want:
            raise SimsError(f"{name}: the file changed while it was read ({size} bytes, then "
                            f"{len(head)}): read it again once it is written")
        try:
            width, height, tiff, pos = _parse_jpeg(head, name, max_pixels, size)
            break
        except _NeedMore:
            want = min(size, want * 4)
    if not _has_end_marker(fd, pos, size):
        if os.fstat(fd).st_size != size:
            raise SimsError(f"{name}: the file changed while it was read: read it again "
                            f"once it is written")
        raise SimsError(f"{name}: truncated JPEG (the file ends inside the image data, "
                        f"before its end marker, at byte {size})")
    return size, width, height, tiff


def _text(v) -> str:
    if v is None:
        return ""
    if isinstance(v, bytes):
        v = v.decode("utf-8", "replace")
    return str(v).replace("\x00", " ").strip()


def _number(v) -> float | None:
    """A float of an EXIF RATIONAL / SHORT value (None if missing, 0/0 or not a number)."""
    if v is None:
        return None
    if isinstance(v, tuple) and len(v) == 2 and all(isinstance(x, int) for x in v):
        return None if v[1] == 0 else v[0] / v[1]
    if isinstance(v, tuple) and len(v) == 1:
        return _number(v[0])
    try:
        x = float(v)
    except (TypeError, ValueError, ZeroDivisionError):
        return None
    return x if math.isfinite(x) else None


def _read_exif(tiff: bytes) -> tuple[dict, dict]:
    """(IFD0, Exif IFD) tag dictionaries of an EXIF segment's TIFF data."""
    if tiff[:2] not in (b"II", b"MM"):
        raise ValueError("not TIFF data")
    try:
        d = piexif.load(tiff)
        return d.get("0th") or {}, d.get("Exif") or {}
    except Exception:  # noqa: BLE001 - piexif fails in many ways on odd EXIF; try Pillow
        from PIL import Image
        exif = Image.Exif()
        exif.load(b"Exif\x00\x00" + tiff)
        return dict(exif), dict(exif.get_ifd(_EXIF_IFD))


_DATETIME = re.compile(r"^\s*(\d{4})[:\-/](\d\d)[:\-/](\d\d)[ T](\d\d):(\d\d):(\d\d)")


def parse_exif_datetime(text: str) -> _dt.datetime | None:
    """The naive datetime of an EXIF 'YYYY:MM:DD HH:MM:SS' (None if blank or invalid)."""
    m = _DATETIME.match(text or "")
    if not m:
        return None
    try:
        return _dt.datetime(*(int(g) for g in m.groups()))
    except ValueError:
        return None


def ticks_of(when: _dt.datetime) -> int:
    """.NET ticks (100 ns since 0001-01-01) of a naive datetime, exactly."""
    d = when - EPOCH
    return (d.days * 86_400 + d.seconds) * TICKS_PER_SECOND + d.microseconds * 10


def read_photo(path, options: PhotoOptions | None = None, name: str | None = None,
               table: dict | None = None) -> PhotoInfo:
    """Read one photo's size, EXIF time, focal length and angle of view, never altering it.

    Raises SimsError naming the file when it is not a complete, plausible JPEG; anything odd
    in a readable JPEG (no EXIF, no time, no focal length, unknown camera) is listed in the
    result's `problems` instead.
    """
    o = PhotoOptions() if options is None else options
    path = os.fspath(path)
    name = os.path.basename(path) if name is None else name
    try:
        with open(path, "rb") as f:
            size, width, height, tiff = _read_headers(f, name, o.max_pixels)
    except OSError as exc:
        raise SimsError(f"{name}: cannot read ({exc.strerror or exc})") from None

    info = PhotoInfo(path=path, name=name, width=width, height=height, size_bytes=size)
    if tiff is None:
        info.problems.append("no EXIF data: no camera time, so it cannot be matched")
        return info
    try:
        ifd0, exif = _read_exif(tiff)
    except Exception as exc:  # noqa: BLE001 - any failure of both EXIF readers
        info.problems.append(f"unreadable EXIF data ({type(exc).__name__}): no camera time, "
                             f"so it cannot be matched")
        return info

    orient = ifd0.get(_ORIENTATION, 1)
    orient = orient[0] if isinstance(orient, tuple) and orient else orient
    if not isinstance(orient, int) or not 1 <= orient <= 8:
        info.problems.append(f"invalid EXIF Orientation {orient!r}: taken as 1 (upright)")
        orient = 1
    info.orientation = orient
    if orient >= 5:
        info.width, info.height = height, width
    info.make, info.model = _text(ifd0.get(_MAKE)), _text(ifd0.get(_MODEL))

    raw_time = _text(exif.get(_DATETIME_ORIGINAL))
    when = parse_exif_datetime(raw_time)
    if when is None:
        info.problems.append("no DateTimeOriginal: no camera time, so it cannot be matched"
                             if not raw_time else
                             f"invalid DateTimeOriginal {raw_time!r}: no camera time, so it "
                             f"cannot be matched")
    else:
        info.datetime_original = when
        ticks = ticks_of(when)
        sub = _text(exif.get(_SUBSEC_ORIGINAL))
        if sub:
            if sub.isdigit():
                info.subsec = sub
                digits = sub[:7]
                ticks += int(digits) * 10 ** (7 - len(digits))
                info.time_resolution_s = 10.0 ** -len(digits)
            else:
                info.problems.append(f"invalid SubSecTimeOriginal {sub!r}: ignored")
        info.camera_ticks = ticks

    focal = _number(exif.get(_FOCAL_LENGTH))
    if focal is None or not FOCAL_MM[0] <= focal <= FOCAL_MM[1]:
        info.problems.append("no FocalLength: angle of view unknown" if focal is None else
                             f"invalid FocalLength {focal:g} mm (a lens is "
                             f"{FOCAL_MM[0]:g}–{FOCAL_MM[1]:g} mm): angle of view unknown")
        return info
    info.focal_mm = round(focal, 4)
    f35 = _number(exif.get(_FOCAL_35MM))
    if f35 is not None and not FOCAL_MM[0] <= f35 <= FOCAL_MM[1]:
        info.problems.append(f"invalid FocalLengthIn35mmFilm {f35:g}: ignored")
        f35 = None
    if f35 is not None and f35 > 0:
        info.focal_35mm = f35
        info.sensor_mm = tuple(round(v, 4) for v in
                               sensor_from_35mm(focal, f35, info.width, info.height))
        info.sensor_source = "35mm"
        _fov(info, info.sensor_mm)
        return info
    table = camera_table(o.camera_table) if table is None else table
    sensor = lookup_sensor(info.make, info.model, table)
    source = "table"
    if sensor is None and o.sensor_mm is not None:
        sensor, source = (max(o.sensor_mm), min(o.sensor_mm)), "setting"
    if sensor is None:
        cam = f"{info.make} {info.model}".strip() or "an unnamed camera"
        info.problems.append(f"unknown camera ({cam}) and no FocalLengthIn35mmFilm: angle of "
                             f"view unknown; give the sensor size (sensor_mm)")
        return info
    info.sensor_mm, info.sensor_source = tuple(sensor), source
    _fov(info, image_frame(sensor, info.width, info.height))
    return info


# --- a folder -----------------------------------------------------------------------------
def _files(folder: str, recursive: bool) -> list[str]:
    """Relative paths of the folder's regular files, sorted, leaving out hidden ones."""
    out = []
    for root, dirs, names in os.walk(folder):
        dirs[:] = sorted(d for d in dirs if not d.startswith(".")) if recursive else []
        for n in sorted(names):
            if n.startswith("."):
                continue
            full = os.path.join(root, n)
            if os.path.isfile(full):
                out.append(os.path.relpath(full, folder))
    return sorted(out)


def sort_key(p: PhotoInfo):
    """Photos in camera-time order (those without a time last), then by name."""
    return (p.camera_ticks is None, p.camera_ticks or 0, p.name)


def scan_folder(folder, options: PhotoOptions | None = None) -> tuple[list, list]:
    """(photos, problems) of a folder of camera files.

    photos: every readable JPEG as a PhotoInfo, in camera-time order then by name (those
    without a camera time last). problems: one line per file that is not a usable JPEG
    (named, with what is wrong), per odd photo (its `problems`) and per group of photos with
    the same camera time (all are kept). Hidden files (names starting with '.') are skipped.
    """
    o = PhotoOptions() if options is None else options
    folder = os.fspath(folder)
    if not os.path.isdir(folder):
        raise SimsError(f"{folder}: not a folder")
    table = camera_table(o.camera_table)
    photos, problems = [], []
    for rel in _files(folder, o.recursive):
        try:
            photos.append(read_photo(os.path.join(folder, rel), o, name=rel, table=table))
        except SimsError as exc:
            problems.append(str(exc))
    photos.sort(key=sort_key)
    for p in photos:
        problems.extend(f"{p.name}: {q}" for q in p.problems)
    dated = [p for p in photos if p.camera_ticks is not None]
    i = 0
    while i < len(dated):
        j = i
        while j + 1 < len(dated) and dated[j + 1].camera_ticks == dated[i].camera_ticks:
            j += 1
        if j > i:
            names = ", ".join(p.name for p in dated[i:j + 1])
            problems.append(f"{names}: the same camera time {dated[i].camera_time} (a burst?); "
                            f"all kept, in name order")
        i = j + 1
    return photos, problems
