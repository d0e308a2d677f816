"""JPEG files as segments, and the TIFF structure inside an EXIF segment.

`read_jpeg` splits a file into the segments before the first SOS marker (SOI, APPn, COM, DQT,
DHT, SOFn, ...) and `scan`: every byte from the SOS marker to the end of the file, which
`jpeg_bytes` writes back untouched. Each header segment keeps its bytes exactly as read, so
a segment nobody changes is copied byte for byte.

`ExifBlock` reads the TIFF block of an EXIF APP1 segment (either byte order) and
`ExifBlock.with_changes` writes a new one that keeps every byte of the old block where it was
and appends the changed IFDs after it: the header then points to the new IFD0, whose entries
point into the old bytes for everything that did not change. Nothing moves, so offsets that
maker notes keep relative to the TIFF header stay right, and tags of any type survive, known
or not. The replaced IFDs and values stay behind unreferenced.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass

from ..errors import SimsError

SOI, EOI, SOS, COM = 0xD8, 0xD9, 0xDA, 0xFE
APP0, APP1, APP2 = 0xE0, 0xE1, 0xE2
#: markers that stand alone (no length field): TEM, RST0-RST7
_STANDALONE = {0x01, *range(0xD0, 0xD8)}
EXIF_HEADER = b"Exif\x00\x00"
#: a segment's payload (after marker and length) is at most this long
MAX_PAYLOAD = 0xFFFF - 2


@dataclass(frozen=True)
class Segment:
    """One marker segment before the image data, with its bytes exactly as read."""

    marker: int      # the byte after 0xFF: 0xE0 for APP0, 0xFE for COM, ...
    raw: bytes       # the whole segment: fill bytes, marker, length and payload

    @property
    def payload(self) -> bytes:
        """The bytes after the length field."""
        return self.raw[self.raw.index(bytes([0xFF, self.marker])) + 4:]

    @classmethod
    def make(cls, marker: int, payload: bytes) -> "Segment":
        if len(payload) > MAX_PAYLOAD:
            raise ValueError(f"a segment holds at most {MAX_PAYLOAD} bytes, not {len(payload)}")
        return cls(marker, bytes([0xFF, marker]) + struct.pack(">H", len(payload) + 2) + payload)

    def is_app(self, n: int, signature: bytes) -> bool:
        """An APPn segment whose payload starts with `signature`."""
        return self.marker == 0xE0 + n and self.payload.startswith(signature)


@dataclass(frozen=True)
class JpegFile:
    """A JPEG as header segments and everything from the first SOS marker on."""

    segments: tuple     # Segment, ..., after SOI and before SOS
    scan: bytes         # the SOS marker and every byte after it, untouched
    complete: bool      # the image data ends with an EOI marker


def read_jpeg(data: bytes, name: str) -> JpegFile:
    """Split `data` into segments; SimsError naming `name` if it is not a JPEG or is cut short."""
    if len(data) < 3 or data[0] != 0xFF or data[1] != SOI or data[2] != 0xFF:
        raise SimsError(f"{name}: not a JPEG file")
    segments = []
    pos = 2
    n = len(data)
    while True:
        start = pos
        if pos >= n:
            raise SimsError(f"{name}: truncated before the image data (no SOS marker)")
        if data[pos] != 0xFF:
            raise SimsError(f"{name}: damaged JPEG header (no marker at byte {pos})")
        while pos < n and data[pos] == 0xFF:      # a marker may follow any number of fill bytes
            pos += 1
        if pos >= n:
            raise SimsError(f"{name}: truncated before the image data (no SOS marker)")
        marker = data[pos]
        pos += 1
        if marker == SOS:
            return JpegFile(tuple(segments), data[pos - 2:], _scan_complete(data, pos - 2))
        if marker in (SOI, EOI) or marker == 0x00:
            raise SimsError(f"{name}: damaged JPEG header (marker FF{marker:02X} at byte "
                            f"{pos - 2} before the image data)")
        if marker in _STANDALONE:
            segments.append(Segment(marker, data[start:pos]))
            continue
        if pos + 2 > n:
            raise SimsError(f"{name}: truncated before the image data (no SOS marker)")
        length = (data[pos] << 8) | data[pos + 1]
        if length < 2:
            raise SimsError(f"{name}: damaged JPEG header (segment FF{marker:02X} at byte "
                            f"{pos - 2} has length {length})")
        end = pos + length
        if end > n:
            raise SimsError(f"{name}: truncated before the image data (no SOS marker)")
        segments.append(Segment(marker, data[start:end]))
        pos = end


def _scan_complete(data: bytes, pos: int) -> bool:
    """Whether the image data from the SOS marker at `pos` reaches an EOI marker.

    Walks the scans: a segment's length is skipped; in entropy-coded data FF 00 is a stuffed
    byte and FF D0-D7 a restart marker, any other FF xx a marker.
    """
    n = len(data)
    while True:
        if pos + 1 >= n or data[pos] != 0xFF:
            return False
        marker = data[pos + 1]
        if marker == 0xFF:                  # fill byte
            pos += 1
            continue
        if marker == EOI:
            return True
        if marker in _STANDALONE:
            pos += 2
        else:
            if pos + 4 > n:
                return False
            pos += 2 + ((data[pos + 2] << 8) | data[pos + 3])
            if marker != SOS:
                continue
        while True:                         # entropy-coded data: find the next marker
            pos = data.find(b"\xff", pos)
            if pos < 0 or pos + 1 >= n:
                return False
            nxt = data[pos + 1]
            if nxt == 0x00 or 0xD0 <= nxt <= 0xD7:
                pos += 2
            elif nxt == 0xFF:
                pos += 1
            else:
                break


def jpeg_bytes(segments, scan: bytes) -> bytes:
    """SOI, the segments' bytes and the image data, as one file."""
    return b"".join([bytes([0xFF, SOI]), *(s.raw for s in segments), scan])


# --- TIFF inside EXIF ---------------------------------------------------------------------

BYTE, ASCII, SHORT, LONG, RATIONAL, SBYTE, UNDEFINED, SSHORT, SLONG, SRATIONAL, FLOAT, \
    DOUBLE, IFD = range(1, 14)
TYPE_SIZE = {BYTE: 1, ASCII: 1, SHORT: 2, LONG: 4, RATIONAL: 8, SBYTE: 1, UNDEFINED: 1,
             SSHORT: 2, SLONG: 4, SRATIONAL: 8, FLOAT: 4, DOUBLE: 8, IFD: 4}
_FORMAT = {BYTE: "B", SHORT: "H", LONG: "I", SBYTE: "b", SSHORT: "h", SLONG: "i", FLOAT: "f",
           DOUBLE: "d", IFD: "I", RATIONAL: "I", SRATIONAL: "i"}
EXIF_IFD_POINTER, GPS_IFD_POINTER, INTEROP_POINTER = 0x8769, 0x8825, 0xA005
#: the most entries an IFD may claim before the block counts as damaged
MAX_ENTRIES = 2000


@dataclass(frozen=True)
class Entry:
    """One IFD entry as stored: its 4-byte value field holds the value or its offset."""

    tag: int
    type: int
    count: int
    field: bytes


@dataclass(frozen=True)
class Value:
    """A value to write: bytes for BYTE, ASCII and UNDEFINED, else a tuple of numbers
    (pairs of numerator and denominator for the rational types)."""

    type: int
    data: object

    def encode(self, order: str) -> tuple[int, bytes]:
        """(count, bytes) in byte order `order` ('<' or '>')."""
        if isinstance(self.data, (bytes, bytearray)):
            return len(self.data), bytes(self.data)
        items = list(self.data)
        if self.type in (RATIONAL, SRATIONAL):
            flat = [x for pair in items for x in pair]
            return len(items), struct.pack(order + _FORMAT[self.type] * len(flat), *flat)
        return len(items), struct.pack(order + _FORMAT[self.type] * len(items), *items)


class ExifBlock:
    """The TIFF block of an EXIF segment: its IFD0, Exif and GPS IFDs and their values."""

    def __init__(self, tiff: bytes, name: str = "EXIF"):
        self.tiff = bytes(tiff)
        self.name = name
        if len(tiff) < 8 or tiff[:4] not in (b"II*\x00", b"MM\x00*"):
            raise SimsError(f"{name}: damaged EXIF (no TIFF header)")
        self.order = "<" if tiff[:2] == b"II" else ">"
        self.ifds = {}       # "0th", "Exif", "GPS": {tag: Entry}
        self.next_ifd = {}   # the 4 bytes after each IFD's entries (IFD0's: offset of IFD1)
        self.offsets = {}
        self._read("0th", self._u32(tiff[4:8]))
        ifd0 = self.ifds["0th"]
        for key, tag in (("Exif", EXIF_IFD_POINTER), ("GPS", GPS_IFD_POINTER)):
            if tag in ifd0:
                self._read(key, self._u32(ifd0[tag].field))

    def _u32(self, b: bytes) -> int:
        return struct.unpack(self.order + "I", b)[0]

    def _read(self, key: str, offset: int) -> None:
        t = self.tiff
        if offset < 8 or offset + 2 > len(t):
            raise SimsError(f"{self.name}: damaged EXIF ({key} IFD offset {offset} outside "
                            f"the {len(t)}-byte block)")
        n = struct.unpack(self.order + "H", t[offset:offset + 2])[0]
        end = offset + 2 + 12 * n
        if n > MAX_ENTRIES or end > len(t):
            raise SimsError(f"{self.name}: damaged EXIF ({key} IFD at {offset} claims {n} "
                            f"entries)")
        entries = {}
        for i in range(offset + 2, end, 12):
            tag, typ, count = struct.unpack(self.order + "HHI", t[i:i + 8])
            entries.setdefault(tag, Entry(tag, typ, count, t[i + 8:i + 12]))
        self.ifds[key] = entries
        self.offsets[key] = offset
        nxt = t[end:end + 4]
        self.next_ifd[key] = nxt if len(nxt) == 4 else b"\x00\x00\x00\x00"

    def value(self, entry: Entry):
        """The decoded value of an entry: bytes for BYTE/ASCII/UNDEFINED (ASCII without its
        trailing NULs), a number or tuple for the others; None for an unknown type or a value
        outside the block."""
        size = TYPE_SIZE.get(entry.type)
        if size is None:
            return None
        total = size * entry.count
        if total <= 4:
            raw = entry.field[:total]
        else:
            off = self._u32(entry.field)
            if off + total > len(self.tiff):
                return None
            raw = self.tiff[off:off + total]
        if entry.type in (BYTE, UNDEFINED):
            return raw
        if entry.type == ASCII:
            return raw.rstrip(b"\x00")
        vals = struct.unpack(self.order + _FORMAT[entry.type] * (total // struct.calcsize(
            _FORMAT[entry.type])), raw)
        if entry.type in (RATIONAL, SRATIONAL):
            vals = tuple(zip(vals[0::2], vals[1::2]))
        return vals[0] if len(vals) == 1 else vals

    def get(self, key: str, tag: int):
        """The decoded value of `tag` in IFD `key` ("0th", "Exif", "GPS"), or None."""
        e = self.ifds.get(key, {}).get(tag)
        return None if e is None else self.value(e)

    def with_changes(self, changes: dict) -> bytes:
        """A new TIFF block: this one, then the IFDs of `changes` {"0th"|"Exif"|"GPS":
        {tag: Value or None (remove)}} merged into the old ones, with IFD0 pointing to the
        new Exif and GPS IFDs (created when missing)."""
        return _append_ifds(self.tiff, self.order, self.ifds, self.next_ifd, changes)

    @staticmethod
    def new(changes: dict) -> bytes:
        """A TIFF block (little-endian) holding only `changes`."""
        header = b"II*\x00" + struct.pack("<I", 8)
        return _append_ifds(header, "<", {}, {}, changes)


def _append_ifds(tiff: bytes, order: str, old: dict, old_next: dict, changes: dict) -> bytes:
    keys = ("0th", "Exif", "GPS")
    merged = {}
    for key in keys:
        if key == "0th" or key in old or changes.get(key):
            entries = {tag: e for tag, e in old.get(key, {}).items()}
            for tag, v in changes.get(key, {}).items():
                if v is None:
                    entries.pop(tag, None)
                else:
                    entries[tag] = v
            merged[key] = entries
    for key, tag in (("Exif", EXIF_IFD_POINTER), ("GPS", GPS_IFD_POINTER)):
        if key in merged:
            merged["0th"][tag] = Value(LONG, (0,))   # placeholder: set below
    # encode the new values; an IFD's size does not depend on where the others go
    encoded = {}
    size = {}
    for key, entries in merged.items():
        enc = {}
        ext = 0
        for tag, e in entries.items():
            if isinstance(e, Value):
                count, raw = e.encode(order)
                enc[tag] = (e.type, count, raw)
                if len(raw) > 4:
                    ext += len(raw) + (len(raw) & 1)
        encoded[key] = enc
        size[key] = 2 + 12 * len(entries) + 4 + ext
    base = len(tiff) + (len(tiff) & 1)
    where = {}
    pos = base
    for key in merged:
        where[key] = pos
        pos += size[key]
    for key, tag in (("Exif", EXIF_IFD_POINTER), ("GPS", GPS_IFD_POINTER)):
        if key in merged:
            encoded["0th"][tag] = (LONG, 1, struct.pack(order + "I", where[key]))
    out = bytearray(tiff)
    out[4:8] = struct.pack(order + "I", where["0th"])
    if len(out) < base:
        out += b"\x00"
    for key, entries in merged.items():
        assert len(out) == where[key]
        tags = sorted(entries)
        ext_pos = where[key] + 2 + 12 * len(tags) + 4
        head = bytearray(struct.pack(order + "H", len(tags)))
        ext = bytearray()
        for tag in tags:
            if tag in encoded[key]:
                typ, count, raw = encoded[key][tag]
                if len(raw) > 4:
                    field = struct.pack(order + "I", ext_pos + len(ext))
                    ext += raw + b"\x00" * (len(raw) & 1)
                else:
                    field = raw.ljust(4, b"\x00")
            else:
                e = entries[tag]
                typ, count, field = e.type, e.count, e.field
            head += struct.pack(order + "HHI", tag, typ, count) + field
        head += old_next.get(key, b"\x00\x00\x00\x00") if key == "0th" else b"\x00" * 4
        out += head + ext
    return bytes(out)
