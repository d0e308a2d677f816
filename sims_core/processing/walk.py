"""One walk: the decoded records plus the fields every later stage derives from them.

A `Walk` is loaded from a `.dat` log, a CSV export of one, a snapshot-only CSV (Appendix A)
or a live stream's decoder, and is the only input the processing, photo and window code
take. Records stay a numpy structured array (RECORD_DTYPE); derived fields are arrays of the
same length, computed once on first use.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ..errors import SimsError
from ..formats import csvexport, walklog

#: an interval between records longer than this is a pause of the rig (start/stop button),
#: not sampling: processing does not integrate across it
PAUSE_S = 2.0


@dataclass(eq=False)
class Walk:
    records: np.ndarray
    source: str = "<memory>"
    kind: str = "log"                 # log | csv | snapshots | live
    decode: walklog.DecodeResult | None = None
    notes: list = field(default_factory=list)   # one line per thing the user should know

    def __post_init__(self):
        if self.records.dtype != walklog.RECORD_DTYPE:
            raise TypeError("Walk.records must have RECORD_DTYPE")

    # --- loading -------------------------------------------------------------------------
    @classmethod
    def load(cls, path) -> "Walk":
        """Load any walk input, choosing the reader by content rather than by extension."""
        path = os.fspath(path)
        if os.path.isdir(path):
            candidate = os.path.join(path, "walk.dat")
            if not os.path.exists(candidate):
                raise SimsError(f"{path}: folder holds no walk.dat")
            return cls.from_dat(candidate)
        if not os.path.exists(path):
            raise SimsError(f"{path}: no such file")
        if not os.path.isfile(path):  # a pipe or device: read once, as a walk log
            return cls.from_dat(path)
        head = _head(path)
        if head.startswith(csvexport.COLUMNS[0].encode()) or head.startswith(
                b"\xef\xbb\xbf" + csvexport.COLUMNS[0].encode()):
            return cls.from_csv(path)
        from ..formats import snapshot_csv
        if snapshot_csv.is_snapshot_csv(path):
            return cls.from_snapshot_csv(path)
        return cls.from_dat(path)

    @classmethod
    def from_dat(cls, path) -> "Walk":
        result, repeats = walklog.without_repeats(walklog.decode_file(path), os.fspath(path))
        walk = cls(result.records, os.fspath(path), "log", result)
        walk.notes.extend(damage_notes(os.fspath(path), result) + repeats)
        return walk

    @classmethod
    def from_csv(cls, path) -> "Walk":
        records, notes = csvexport.read_csv_report(path)
        return cls(records, os.fspath(path), "csv", notes=notes)

    @classmethod
    def from_snapshot_csv(cls, path) -> "Walk":
        from ..formats import snapshot_csv
        log = snapshot_csv.read_snapshot_csv(path)
        return cls(snapshot_csv.to_records(log), os.fspath(path), "snapshots")

    @classmethod
    def from_stream(cls, decoder: walklog.StreamDecoder, source="<live>") -> "Walk":
        """The walk so far of a live stream (records decided until now)."""
        result, notes = walklog.without_repeats(decoder.result(), source)
        return cls(result.records, source, "live", result, notes)

    # --- derived fields ------------------------------------------------------------------
    def __len__(self) -> int:
        return len(self.records)

    @cached_property
    def elapsed_ticks(self) -> np.ndarray:
        """Ticks since the first record, never decreasing (a backwards jump counts as 0).

        Integer arithmetic, so a walk built up chunk by chunk (`elapsed_ticks_from`) gets
        exactly these values.
        """
        return elapsed_ticks_from(self.records["timestamp"])

    @cached_property
    def t_s(self) -> np.ndarray:
        """Seconds since the first record, never decreasing."""
        return self.elapsed_ticks / walklog.TICKS_PER_SECOND

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1]) if len(self) else 0.0

    @cached_property
    def dt_s(self) -> np.ndarray:
        """Interval before each record (0 for the first and after a pause)."""
        return intervals_s(self.elapsed_ticks)

    @cached_property
    def pauses(self) -> np.ndarray:
        """Indices of records that resume after a pause of the rig."""
        return np.flatnonzero(np.diff(self.t_s) > PAUSE_S) + 1

    @cached_property
    def gyro_heading(self) -> np.ndarray:
        """The torso gyro's own integrated heading in degrees: (-raw) mod 360."""
        return csvexport.gyro_heading_deg(self.records["gyro_angle_raw"]).astype(np.float64)

    @cached_property
    def snapshot_idx(self) -> np.ndarray:
        """Indices of the records where a photo was taken."""
        return np.flatnonzero(csvexport.snapshot_flags(self.records))

    def field(self, name: str) -> np.ndarray:
        """A record field as float64 (the dtype processing works in)."""
        return self.records[name].astype(np.float64)

    def summary(self) -> dict:
        d = {"source": self.source, "kind": self.kind, "records": len(self),
             "duration_s": round(self.duration_s, 3), "snapshots": int(len(self.snapshot_idx)),
             "pauses": int(len(self.pauses))}
        if self.decode is not None:
            s = self.decode.summary()
            d.update(partial_bytes=s["partial_bytes"], skipped_bytes=s["skipped_bytes"],
                     gaps=len(s["gaps"]))
        return d


def elapsed_ticks_from(ticks: np.ndarray, prev_tick=None, prev_elapsed: int = 0) -> np.ndarray:
    """Elapsed, never-decreasing ticks of `ticks`, continuing from a previous chunk."""
    t = ticks.astype(np.int64)
    if len(t) == 0:
        return np.zeros(0, dtype=np.int64)
    first = np.int64(0) if prev_tick is None else max(np.int64(t[0]) - np.int64(prev_tick), 0)
    d = np.diff(t)
    np.maximum(d, 0, out=d)
    return prev_elapsed + first + np.concatenate(([0], np.cumsum(d)))


def intervals_s(elapsed: np.ndarray, prev_elapsed=None) -> np.ndarray:
    """Seconds between records, 0 for the first and across a pause (> PAUSE_S)."""
    if len(elapsed) == 0:
        return np.zeros(0)
    e0 = elapsed[:1] if prev_elapsed is None else np.array([prev_elapsed], dtype=np.int64)
    d = np.diff(elapsed, prepend=e0) / walklog.TICKS_PER_SECOND
    d[d > PAUSE_S] = 0.0
    return d


def damage_notes(path: str, result: walklog.DecodeResult) -> list:
    """What a user should be told about a log that decoded with losses."""
    notes = []
    if result.gaps:
        first = result.gaps[0][0]
        notes.append(f"{path}: skipped {result.skipped_bytes} damaged bytes in "
                     f"{len(result.gaps)} place(s), first at byte {first}; "
                     f"every intact record was kept")
    if result.partial_bytes:
        notes.append(f"{path}: the last block is incomplete ({result.partial_bytes} of "
                     f"{walklog.RECORD_SIZE} bytes: the rig was switched off, or a live capture "
                     f"stopped, mid-record)")
    return notes


def _head(path: str, n: int = 64) -> bytes:
    try:
        with open(path, "rb") as f:
            return f.read(n)
    except OSError as e:
        raise SimsError(f"{path}: cannot read: {e.strerror}") from None
