"""Decoding a walk-log file: two threads each read and scan one half as it arrives.

The scans are those of `walklog_scan._scan`, so the result is exactly `decode_bytes` of the
file's bytes (tests vary the chunk size and the meeting window to prove it).
"""
from __future__ import annotations

import os
import stat
import threading

import numpy as np

from .. import _jit
from ..errors import SimsError
from .records import RECORD_SIZE
from .walklog_scan import (S_BACK, S_COUNT, S_EXC, S_RUNS, DecodeResult, _finish, _new_state,
                           _outputs, _scan, clean_exceptions, decode_bytes, explain_empty)

#: decode_file reads in chunks of this size and scans each while the next is read
READ_CHUNK = 8 << 20
#: a pipe, a device, or a file larger than memory is given up on after this many bytes
#: without a record (/dev/zero, /dev/urandom, a sparse file of zeros)
GIVE_UP_BYTES = 64 << 20
#: pipes and devices are read through the stream decoder in pieces of this size
STREAM_CHUNK = 4 << 20


def _memory_bytes() -> int:
    """Physical memory, or a very large number where the system does not say."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 1 << 62


def _decode_stream(path: str, f) -> DecodeResult:
    """A pipe or device, read in pieces with bounded memory; SimsError when it gives
    GIVE_UP_BYTES without a record (an endless device) or no record at all."""
    from .walklog_stream import StreamDecoder
    dec = StreamDecoder()
    got = last = 0
    head = b""
    while True:
        chunk = f.read(STREAM_CHUNK)
        if not chunk:
            break
        if len(head) < 4096:
            head += chunk[: 4096 - len(head)]
        got += len(chunk)
        if len(dec.feed(chunk)):
            last = got
        if got - last > GIVE_UP_BYTES:
            raise SimsError(f"{path}: gave up after {GIVE_UP_BYTES >> 20} MiB without a "
                            f"record (read {got} bytes): not a walk log, or an endless device")
    dec.finish()
    result = dec.result()
    if len(result.records) == 0:
        raise SimsError(f"{path}: {explain_empty(np.frombuffer(head, np.uint8))}"
                        if got <= len(head) else f"{path}: no record in {got} bytes: "
                        f"not a walk log")
    return result


def _refuse_too_large(path: str, f, size: int) -> None:
    """A file larger than memory: say whether it is a log at all, and why it cannot open."""
    head = np.frombuffer(f.read(GIVE_UP_BYTES), dtype=np.uint8)
    if len(decode_bytes(head).records) == 0:
        raise SimsError(f"{path}: no record in the first {GIVE_UP_BYTES >> 20} MiB of "
                        f"{size / 1e9:.1f} GB: not a walk log")
    raise SimsError(f"{path}: {size / 1e9:.1f} GB is larger than this machine's memory "
                    f"({_memory_bytes() / 1e9:.1f} GB); split the log to open it")


def decode_file(path) -> DecodeResult:
    """Decode a `.dat` log; raises SimsError with a one-line reason if it holds no record.

    A second thread reads the file in chunks while the scanner (which releases the GIL)
    works on what has arrived, so decoding costs little more than reading.
    """
    from ..output import open_input
    path = os.fspath(path)
    try:
        with open_input(path) as f:
            st = os.fstat(f.fileno())
            if not stat.S_ISREG(st.st_mode):  # a pipe or device: its size is unknown
                return _decode_stream(path, f)
            if st.st_size > _memory_bytes():
                _refuse_too_large(path, f, st.st_size)
            try:
                buf = np.empty(st.st_size, dtype=np.uint8)
            except MemoryError:
                raise SimsError(f"{path}: not enough memory to read {st.st_size / 1e9:.1f} "
                                f"GB") from None
            n, runs, exc, advancing = _read_and_scan(f, buf)
    except OSError as e:
        raise SimsError(f"{path}: cannot read: {e.strerror or e}") from None
    if not len(runs):
        raise SimsError(f"{path}: {explain_empty(buf[:n])}")
    result = _finish(buf, n, runs, exc, owned=True, advancing=advancing)
    if len(result.records) == 0:
        raise SimsError(f"{path}: no record survived the time check")
    return result


def _read_scan(fd, buf, read_from: int, read_to: int, start: int, sync: bool, stop: int,
               runs, exc, state):
    """Read buf[read_from:read_to] from the file chunk by chunk, scanning what has arrived
    from `start` after each chunk, non-final until `stop` bytes, final at the file's end.
    Returns (pos, sync, bytes in buf)."""
    view = memoryview(buf)
    got, pos = read_from, start
    while True:
        end = min(got + READ_CHUNK, read_to)
        r = os.preadv(fd, [view[got:end]], got) if end > got else 0
        got += r
        at_end = r == 0 or got >= len(buf)
        n = min(got, stop)
        final = at_end and got <= stop
        pos, sync = _scan(buf, n, pos, sync, final, runs, exc, state)
        if final or n >= stop or (at_end and got >= read_to):
            return pos, sync, got


def _splice(runs_a, exc_a, state_a, pos_a, sync_a, runs_b, exc_b, state_b):
    """Join the first half's scan to the second's where they met, or None.

    The two scans agree from a candidate on when both reached it in sync from the same
    previous candidate: every later decision depends only on position, sync and the
    previous candidate's time. The second scan started blind, so its first candidate is
    never the meeting point.
    """
    if not sync_a or state_a[S_RUNS] == 0:
        return None
    ra = runs_a[: state_a[S_RUNS]]
    last_a = ra[-1, 0] + (ra[-1, 1] - 1) * RECORD_SIZE
    rb = runs_b[: state_b[S_RUNS]]
    first = 0  # candidate index (in the second scan) of the run's first block
    for r in range(min(len(rb), 64)):
        start, count = int(rb[r, 0]), int(rb[r, 1])
        if start <= pos_a < start + count * RECORD_SIZE and (pos_a - start) % RECORD_SIZE == 0:
            j = first + (pos_a - start) // RECORD_SIZE
            prev = pos_a - RECORD_SIZE if pos_a > start else (
                int(rb[r - 1, 0] + (rb[r - 1, 1] - 1) * RECORD_SIZE) if r > 0 else -1)
            if j < 1 or prev != last_a:
                return None
            tail = rb[r:].copy()
            tail[0, 0] = pos_a
            tail[0, 1] = count - (pos_a - start) // RECORD_SIZE
            eb = exc_b[: state_b[S_EXC]]
            eb = eb[eb >= j] - j + state_a[S_COUNT]
            return (np.concatenate((ra, tail)),
                    np.concatenate((exc_a[: state_a[S_EXC]], eb)))
        first += count
    return None


#: the first half's scan runs this far past the middle to meet the second half's
SPLICE_BYTES = 1 << 16


def _read_and_scan(f, buf: np.ndarray):
    """Read the file into buf and scan it: two threads each read and scan one half as it
    arrives (the scanner releases the GIL), and are joined where they meet; failing that,
    the first finishes alone. The result is that of one scan over the whole file: (bytes
    read, runs, exceptions, whether time was seen to advance throughout)."""
    size = len(buf)
    fd = f.fileno()
    if size <= 2 * READ_CHUNK or not hasattr(os, "preadv"):
        runs, exc = _outputs(size)
        state = _new_state()
        n = f.readinto(memoryview(buf)) if size else 0
        if n < _jit.MIN_ITEMS:  # as decode_bytes: the clean case without the scanner
            clean = clean_exceptions(buf[:n])
            if clean is not None:
                return n, np.array([[0, n // RECORD_SIZE]], dtype=np.int64), clean, False
        _scan(buf, n, 0, True, True, runs, exc, state)
        return n, runs[: state[S_RUNS]], exc[: state[S_EXC]], bool(state[S_BACK] == 0)

    half = size // 2
    stop_a = half + SPLICE_BYTES
    runs_a, exc_a = _outputs(size)   # room for the whole file, should the halves not meet
    state_a = _new_state()
    runs_b, exc_b = _outputs(size - half)
    state_b = _new_state()
    second = {}

    def scan_second():
        try:
            second["end"] = _read_scan(fd, buf, half, size, half, False, size + 1, runs_b,
                                       exc_b, state_b)
        except BaseException as e:  # re-raised by the main thread
            second["error"] = e

    t = threading.Thread(target=scan_second, name="sims-scan", daemon=True)
    t.start()
    try:
        pos_a, sync_a, got_a = _read_scan(fd, buf, 0, min(stop_a, size), 0, True, stop_a,
                                          runs_a, exc_a, state_a)
    finally:
        t.join()
    if "error" in second:
        raise second["error"]
    n = second["end"][2] if got_a >= half else got_a  # bytes read (less if it shrank)
    joined = None
    if got_a >= stop_a and n > stop_a:
        joined = _splice(runs_a, exc_a, state_a, pos_a, sync_a, runs_b, exc_b, state_b)
        # the second scan's candidates before the meeting point may have set its flag:
        # then "not known", which only costs the look for repeats
        advancing = joined is not None and state_a[S_BACK] == 0 and state_b[S_BACK] == 0
    if joined is None:  # the halves never met: the first scan finishes alone
        _scan(buf, n, pos_a, sync_a, True, runs_a, exc_a, state_a)
        joined = runs_a[: state_a[S_RUNS]], exc_a[: state_a[S_EXC]]
        advancing = state_a[S_BACK] == 0
    return n, joined[0], joined[1], bool(advancing)
