"""Decoding a walk log as its bytes arrive (a live stream, a capture still being written).

`StreamDecoder` resumes `walklog_scan._scan` where it stopped and holds each candidate's time
check until the neighbours `walklog_scan._keep` looks at have arrived, so everything it returns
equals `decode_bytes` of all the bytes fed.
"""
from __future__ import annotations

import numpy as np

from .records import RECORD_DTYPE, RECORD_SIZE
from .walklog_scan import (S_EXC, S_RUNS, TIME_WINDOW, DecodeResult, _expand, _keep, _new_state,
                           _outputs, _runs_of, _scan, _stamp)


class StreamDecoder:
    """Decode a log as its bytes arrive; `feed` and `finish` return the new records.

    The concatenation of everything returned equals `decode_bytes` of all bytes fed, and
    `result()` then equals its DecodeResult: the scan resumes where it stopped, and each
    candidate's time check waits until the neighbours `_keep` looks at have arrived.
    """

    def __init__(self):
        self._buf = bytearray()
        self._base = 0               # absolute offset of _buf[0]
        self._pos = 0                # resume position within _buf
        self._sync = True
        self._state = _new_state()
        self._finished = False
        self._pending: list = []     # candidates awaiting their time check: (off, stamp, raw)
        self._stamps: list = []      # the stamps decided last, as many as _keep looks back
        self._decided = 0
        self._records: list = []
        self._offsets: list = []
        self._end = 0                # end of the last accepted record
        self.gaps: list = []
        self.partial_bytes = 0

    @property
    def bytes_fed(self) -> int:
        return self._base + len(self._buf)

    def feed(self, data) -> np.ndarray:
        if self._finished:
            raise ValueError("StreamDecoder.feed after finish")
        self._buf += data
        return self._run(final=False)

    def finish(self) -> np.ndarray:
        if self._finished:
            return np.zeros(0, dtype=RECORD_DTYPE)
        out = self._run(final=True)
        self._finished = True
        tail = self.bytes_fed - self._end
        if 0 < tail < RECORD_SIZE:
            self.partial_bytes = tail
        elif tail > 0:
            self.gaps.append((self._end, tail))
        return out

    def result(self) -> DecodeResult:
        recs = (np.concatenate(self._records) if self._records
                else np.zeros(0, dtype=RECORD_DTYPE))
        offs = np.array(self._offsets, dtype=np.int64)
        return DecodeResult(recs, _runs_of(offs), self.bytes_fed, self.partial_bytes,
                            list(self.gaps))

    def _run(self, final: bool) -> np.ndarray:
        buf = np.frombuffer(self._buf, dtype=np.uint8)
        n = len(buf)
        runs, exc = _outputs(max(0, n - self._pos))
        self._state[S_RUNS] = self._state[S_EXC] = 0
        self._pos, self._sync = _scan(buf, n, self._pos, self._sync, final, runs, exc,
                                      self._state)
        for off in _expand(runs[: self._state[S_RUNS]]).tolist():
            self._pending.append((self._base + off, _stamp(buf, off),
                                  bytes(self._buf[off: off + RECORD_SIZE])))
        del buf
        if self._pos:  # drop what no later decision needs
            try:
                del self._buf[: self._pos]
            except BufferError:   # a profiler or debugger still holds a frame with a view
                self._buf = self._buf[self._pos:]
            self._base += self._pos
            self._pos = 0
        return self._decide(final)

    def _decide(self, final: bool) -> np.ndarray:
        w = 2 * TIME_WINDOW  # candidates either side that _keep looks at
        accepted = []
        while self._pending:
            if not final and len(self._pending) <= w:
                break
            i = self._decided
            m = i + len(self._pending)
            before = [0] * (w - len(self._stamps)) + self._stamps
            after = [c[1] for c in self._pending[: w + 1]]
            win = np.array(before + after + [0] * (2 * w + 1 - len(after)), dtype=np.int64)
            off, stamp, raw = self._pending.pop(0)
            ok = _keep(m, i, win, final)
            self._stamps = (self._stamps + [stamp])[-w:]
            self._decided += 1
            if ok:
                if off > self._end:
                    self.gaps.append((self._end, off - self._end))
                self._end = off + RECORD_SIZE
                accepted.append(raw)
                self._offsets.append(off)
        if not accepted:
            return np.zeros(0, dtype=RECORD_DTYPE)
        recs = np.frombuffer(b"".join(accepted), dtype=RECORD_DTYPE).copy()
        self._records.append(recs)
        return recs
