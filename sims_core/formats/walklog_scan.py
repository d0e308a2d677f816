"""The walk-log scanner: the compiled pass, its state layout, and whole-buffer decoding.

A log (SPEC §1.1, thesis §6.2.3 and Appendix D) is a sequence of 66-byte blocks: a 64-byte little-endian record and the end-of-record
marker AB AB. Decoding is one pass of a compiled scanner over the bytes that

- accepts a block where its marker is in place and every field is plausible (finite floats in
  their ranges, ADC counts within 10 bits, a timestamp inside the .NET range),
- resynchronises after damage on the next plausible block, preferring one that the block after
  it confirms, so a stray AB AB inside broken bytes does not steal the alignment,
- then drops records whose timestamp disagrees with the records on both sides (one damaged
  timestamp), while a pause of the rig moves every later record forward together and is kept.

Every decision looks at most `LOOKAHEAD` bytes ahead, so `StreamDecoder` (bytes arriving in
chunks) gives exactly the records of `decode_bytes` on the whole.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from .. import _jit
from .._jit import kernel
from .records import (MARKER, MAX_TICKS, RECORD_DTYPE, RECORD_SIZE, TICKS_PER_SECOND,
                      repeated_mask)

#: bytes past a candidate block's start that a decision may look at (block, its confirming
#: successor, and an alternative start up to one block later with its own successor)
LOOKAHEAD = 3 * RECORD_SIZE
#: two neighbouring records agree in time when the later is at most this much later (a rig
#: pause is longer and moves every later record: see `_keep`)
NEAR_TICKS = 5 * TICKS_PER_SECOND
#: ... or precedes it by at most this much: a timestamp whose low bytes were damaged is
#: harmless, and jitter of the rig's clock must not cost records
BACK_TICKS = 2 * TICKS_PER_SECOND
#: the first or last record may stand this far from its neighbour and still be in order
END_TICKS = 3600 * TICKS_PER_SECOND
#: the time check looks this many candidates either side (see `_keep`)
TIME_WINDOW = 3
#: an unconfirmed block gives way to a confirmed one starting inside it only when the two
#: share more than a timestamp's 8 bytes. Sharing fewer, the first has its marker where it
#: belongs and the second is the next record with its first bytes lost, whose timestamp
#: now borrows the first one's marker: keeping the first is right, the second is broken.
SHARED_TIMESTAMP = 8
#: the scanner's fast path checks this many successive blocks at a time
BATCH = 8



def _f32_bits(x):
    return int(np.array(x, dtype="<f4").view("<u4"))


# Plausibility limits, as bit patterns of float32 magnitudes: for IEEE floats, |v| <= L is
# (bits & 0x7FFFFFFF) <= bits(L), and NaN/inf lie above every finite L.
_B360 = np.uint32(_f32_bits(360.0))
_B90 = np.uint32(_f32_bits(90.0))
_B180 = np.uint32(_f32_bits(180.0))
_B_RATE = np.uint32(_f32_bits(2000.0))   # °/s; the ADIS16255 spans ±320
_B_FIELD = np.uint32(_f32_bits(16.0))    # gauss and g; the HMC6343 spans a few of either
_NEG_ZERO = np.uint32(0x80000000)


_U8 = np.uint32(8)
_U16 = np.uint32(16)
_U24 = np.uint32(24)
_ABS = np.uint32(0x7FFFFFFF)


@kernel(inline=True)
def _u32(b, i):
    # uint32 arithmetic lets the compiler fuse the four byte loads into one
    return (np.uint32(b[i]) | (np.uint32(b[i + 1]) << _U8) | (np.uint32(b[i + 2]) << _U16)
            | (np.uint32(b[i + 3]) << _U24))


@kernel(inline=True)
def _u16(b, i):
    return np.uint32(b[i]) | (np.uint32(b[i + 1]) << _U8)


@kernel(inline=True)
def _ticks(b, i):
    """The int64 timestamp at i (negative values come back negative)."""
    return np.int64(_u32(b, i)) | (np.int64(_u32(b, i + 4)) << np.int64(32))


@kernel(inline=True)
def _marked(b, p):
    """The block at p ends in the marker: the cheap first test while searching."""
    return b[p + 64] == MARKER and b[p + 65] == MARKER


@kernel(inline=True)
def _plausible(b, p):
    """True when the 66 bytes at p form a whole, plausible record (marker included).

    Evaluated without early exits: on intact data every test passes, and straight-line
    code is faster than a chain of branches.
    """
    hi = _u32(b, p + 4)
    t = _ticks(b, p)
    ok = (b[p + 64] == MARKER) & (b[p + 65] == MARKER)
    ok &= (hi < np.uint32(0x80000000)) & (t > 0) & (t < MAX_TICKS)
    yaw = _u32(b, p + 8)
    ok &= (yaw <= _B360) | (yaw == _NEG_ZERO)                   # camera yaw 0..360
    ok &= (_u32(b, p + 12) & _ABS) <= _B90                      # camera pitch
    ok &= (_u32(b, p + 16) & _ABS) <= _B180                     # camera roll
    sonar = _u16(b, p + 20)
    ok &= (sonar <= 1023) | (sonar == 0xFFFF)                   # inches; -1 = no echo
    head = _u32(b, p + 22)
    ok &= (head <= _B360) | (head == _NEG_ZERO)                 # torso compass 0..360
    ok &= (_u16(b, p + 28) <= 1023) & (_u16(b, p + 30) <= 1023)  # 10-bit ADC leg gyros
    ok &= b[p + 32] <= 15                                       # category (1-4 on the pad)
    ok &= (_u32(b, p + 36) & _ABS) <= _B_RATE                   # torso gyro rate
    m = np.uint32(0)
    for k in range(6):                                          # magnetometer, accelerometer
        m = max(m, _u32(b, p + 40 + 4 * k) & _ABS)
    ok &= m <= _B_FIELD
    return ok


@kernel(inline=True)
def _near(a, b):
    """Two successive records agree in time: b follows a by -BACK_TICKS..NEAR_TICKS."""
    return a - BACK_TICKS <= b <= a + NEAR_TICKS  # no subtraction: stamps are positive


# _scan's state vector (int64), kept between calls so a scan resumes where it stopped:
# runs and exceptions written so far, candidates so far, the last candidate's timestamp,
# and the open run (start, count) not yet written; 1 once a candidate's time has not been
# later than the one before's (else `without_repeats` need not look for repeated stretches)
S_RUNS, S_EXC, S_COUNT, S_LAST_T, S_RUN_START, S_RUN_LEN, S_BACK = range(7)


@kernel(inline=True)
def _emit(b, p, runs, exc, nruns, nexc, k, last_t, run_start, run_len):
    """Record a candidate block at p: extend the open run of adjacent blocks or close it and
    open another, and note the candidate when its time disagrees with the one before."""
    if run_len > 0 and run_start + run_len * RECORD_SIZE == p:
        run_len += 1
    else:
        if run_len > 0:
            runs[nruns, 0] = run_start
            runs[nruns, 1] = run_len
            nruns += 1
        run_start = p
        run_len = 1
    t = _ticks(b, p)
    if k > 0 and not _near(last_t, t):
        exc[nexc] = k
        nexc += 1
    return nruns, nexc, k + 1, t, run_start, run_len


@kernel
def _scan(b, n, pos, sync, final, runs, exc, state):
    """Find candidate records in b[pos:n]; returns (pos, sync) to resume from.

    Candidates go to `runs` as [start, count] of adjacent blocks (the open run is written at
    the end of each call: `_merge_runs` joins runs split there); `exc` gets the index of
    every candidate whose timestamp disagrees with its predecessor's, so the time check
    (`_keep`) need only look there. A plausible block is taken when the block after it is
    plausible too (or the data ends). When it is not, a confirmed plausible block starting
    inside it (sharing more than SHARED_TIMESTAMP bytes, and in time with the candidate
    before wherever the first block is) wins: the first block was then a stray marker in
    damaged bytes, or held a dropped or inserted byte that happened to leave a marker in
    place. In non-final mode the scan stops where a decision would need bytes
    beyond n; resuming there with more bytes gives the same candidates as one call over all.
    """
    nruns, nexc, k, last_t = state[S_RUNS], state[S_EXC], state[S_COUNT], state[S_LAST_T]
    run_start, run_len = state[S_RUN_START], state[S_RUN_LEN]
    back = state[S_BACK]
    known = False  # the block at pos is already known to be plausible
    known_bad = False  # ... or known not to be
    while True:
        if pos + RECORD_SIZE > n:
            break
        if not final and pos + LOOKAHEAD > n:
            break
        if not sync:
            p = pos
            found = False
            while p + RECORD_SIZE <= n:
                if not final and p + LOOKAHEAD > n:
                    break
                if _marked(b, p) and _plausible(b, p):
                    found = True
                    break
                p += 1
            pos = p
            if not found:
                break
            sync = True
            known = True
            continue
        if known_bad or (not known and not _plausible(b, pos)):
            sync = False
            known_bad = False
            pos += 1
            continue
        # the common case: blocks whose successors are plausible and whose times agree
        limit = n - 2 * RECORD_SIZE if final else n - LOOKAHEAD
        next_bad = False  # the block after pos is known to be implausible
        while True:
            # BATCH candidates at once, in a loop without early exits (several times
            # faster); it takes the candidates before the first doubt, which one at a
            # time would take too, and leaves that one to the careful path
            while (k > 0 and run_len > 0 and run_start + run_len * RECORD_SIZE == pos
                   and pos + RECORD_SIZE * (BATCH - 1) <= limit):
                first_bad = np.int64(BATCH)     # one integer type for pycc too
                first_back = np.int64(BATCH)
                prev = last_t
                p = pos
                j = 0
                while j < BATCH:
                    # never true, but it proves to the compiler that p is not negative:
                    # numba reads b[i] as b[i + len(b) if i < 0 else i], and without that
                    # select on every byte the loads of a field fuse (the scan runs 4x
                    # faster: benchmarks/decode.py)
                    if p < 0:
                        first_bad = j
                        break
                    t = _ticks(b, p)
                    good = _plausible(b, p + RECORD_SIZE) & _near(prev, t)
                    if not good and j < first_bad:
                        first_bad = j
                    if t <= prev and j < first_back:
                        first_back = j
                    prev = t
                    p += RECORD_SIZE
                    j += 1
                if first_back < first_bad:
                    back = 1
                if first_bad > 0:
                    last_t = _ticks(b, pos + RECORD_SIZE * (first_bad - 1))
                    k += first_bad
                    run_len += first_bad
                    pos += RECORD_SIZE * first_bad
                if first_bad < BATCH:
                    next_bad = not _plausible(b, pos + RECORD_SIZE)
                    break
            if pos <= limit and not next_bad and _plausible(b, pos + RECORD_SIZE):
                if k > 0 and _ticks(b, pos) <= last_t:
                    back = 1
                nruns, nexc, k, last_t, run_start, run_len = _emit(
                    b, pos, runs, exc, nruns, nexc, k, last_t, run_start, run_len)
                pos += RECORD_SIZE
                continue
            break
        if pos + RECORD_SIZE > n or (not final and pos + LOOKAHEAD > n):
            break
        p = pos
        next_ok = (not next_bad and p + 2 * RECORD_SIZE <= n
                   and _plausible(b, p + RECORD_SIZE))
        if not next_ok and not (final and p + 2 * RECORD_SIZE > n):
            # a rival must also fit in time where p does: a p that follows the last
            # candidate in time is genuine unless the rival follows it too
            p_in_time = k > 0 and _near(last_t, _ticks(b, p))
            for q in range(p + 1, p + RECORD_SIZE - SHARED_TIMESTAMP):
                if q + RECORD_SIZE > n:
                    break
                if not (_marked(b, q) and _plausible(b, q)):
                    continue
                if p_in_time and not _near(last_t, _ticks(b, q)):
                    continue
                if q + 2 * RECORD_SIZE > n:  # only reached in final mode: the end confirms
                    p = q
                    break
                if _plausible(b, q + RECORD_SIZE):
                    p = q
                    next_ok = True
                    break
        if k > 0 and _ticks(b, p) <= last_t:
            back = 1
        nruns, nexc, k, last_t, run_start, run_len = _emit(
            b, p, runs, exc, nruns, nexc, k, last_t, run_start, run_len)
        known_bad = not next_ok and p == pos and p + 2 * RECORD_SIZE <= n
        pos = p + RECORD_SIZE
        known = next_ok
    if run_len > 0:  # write the open run; the next call opens a new one
        runs[nruns, 0] = run_start
        runs[nruns, 1] = run_len
        nruns += 1
    state[S_RUNS], state[S_EXC], state[S_COUNT], state[S_LAST_T] = nruns, nexc, k, last_t
    state[S_RUN_START], state[S_RUN_LEN] = 0, 0
    state[S_BACK] = back
    return pos, sync


@kernel(inline=True)
def _agree(ta, tb, steps):
    """Candidate b, `steps` places after a, agrees with it in time."""
    return ta - BACK_TICKS <= tb <= ta + NEAR_TICKS * steps


@kernel
def _keep(m, i, win, final):
    """Whether candidate i of m keeps its place in time.

    `win` holds the stamps of candidates i-2W .. i+2W (W = TIME_WINDOW); those before 0
    do not exist, nor, where `final`, those from m on (otherwise they have all arrived). A candidate is *supported* when it
    agrees with another within W places (`_agree`). A supported one is kept. An unsupported
    one (a damaged timestamp, or a broken block that passed every other check) is kept only
    when it lies in order between the nearest supported candidates before and after it
    (within W), or, with one of them, in order within END_TICKS of it. Where none within W
    is supported (a sparse log: snapshots seconds apart), it is kept when it lies in order
    between its immediate neighbours, or is an end record in order with its one neighbour.
    """
    w = TIME_WINDOW
    c = 2 * w  # the candidate's place in win

    def exists(j):
        g = i - c + j
        return g >= 0 and (not final or g < m)

    def supported(j):
        for q in range(max(0, j - w), min(4 * w + 1, j + w + 1)):
            if q != j and exists(q):
                if q < j and _agree(win[q], win[j], j - q):
                    return True
                if q > j and _agree(win[j], win[q], q - j):
                    return True
        return False

    if supported(c):
        return True
    before = -1
    for j in range(c - 1, c - w - 1, -1):
        if exists(j) and supported(j):
            before = j
            break
    after = -1
    for j in range(c + 1, c + w + 1):
        if exists(j) and supported(j):
            after = j
            break
    t = win[c]
    if before >= 0 and after >= 0:
        if win[after] < win[before] - BACK_TICKS:  # the clock stepped back here
            return True
        return win[before] - BACK_TICKS <= t <= win[after] + BACK_TICKS
    if before >= 0:
        return win[before] - BACK_TICKS <= t <= win[before] + END_TICKS
    if after >= 0:
        return win[after] - END_TICKS <= t <= win[after] + BACK_TICKS
    has_p = exists(c - 1)
    has_n = exists(c + 1)
    if has_p and has_n:
        if win[c + 1] < win[c - 1] - BACK_TICKS:
            return True
        return win[c - 1] - BACK_TICKS <= t <= win[c + 1] + BACK_TICKS
    if has_n:
        return win[c + 1] - END_TICKS <= t <= win[c + 1] + BACK_TICKS
    if has_p:
        return win[c - 1] - BACK_TICKS <= t <= win[c - 1] + END_TICKS
    return True  # the only record


@dataclass(eq=False)
class DecodeResult:
    """Records of a log with an account of every byte that is not in one."""

    records: np.ndarray              # RECORD_DTYPE, in log order
    runs: np.ndarray                 # int64 (k, 2): [offset, count] of adjacent records
    total_bytes: int
    partial_bytes: int = 0           # an incomplete last block
    gaps: list = field(default_factory=list)  # [(offset, length)] of skipped bytes
    advancing: bool = False          # known that each record's time is later than the one
                                     # before's (from the scan; False: not known)

    @cached_property
    def offsets(self) -> np.ndarray:
        """The byte offset of each record in the log."""
        return _expand(self.runs)

    @property
    def skipped_bytes(self) -> int:
        return int(sum(length for _, length in self.gaps))

    def summary(self) -> dict:
        return {"records": int(len(self.records)), "partial_bytes": int(self.partial_bytes),
                "skipped_bytes": self.skipped_bytes,
                "gaps": [[int(o), int(n)] for o, n in self.gaps],
                "bytes": int(self.total_bytes)}


def _expand(runs: np.ndarray) -> np.ndarray:
    if len(runs) == 0:
        return np.zeros(0, dtype=np.int64)
    counts = runs[:, 1]
    first = np.repeat(runs[:, 0] - np.concatenate(([0], np.cumsum(counts)[:-1])) * RECORD_SIZE,
                      counts)
    return first + np.arange(int(counts.sum()), dtype=np.int64) * RECORD_SIZE


def _runs_of(offsets: np.ndarray) -> np.ndarray:
    if len(offsets) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    brk = np.flatnonzero(np.diff(offsets) != RECORD_SIZE) + 1
    bounds = np.concatenate(([0], brk, [len(offsets)]))
    return np.stack([offsets[bounds[:-1]], np.diff(bounds)], axis=1).astype(np.int64)


def _stamp(buf: np.ndarray, off: int) -> int:
    return int(buf[off: off + 8].view("<i8")[0])


@kernel
def _keep_each(m, idx, wins, out):
    for j in range(len(idx)):
        out[j] = _keep(m, idx[j], wins[j], True)


def _time_check(buf: np.ndarray, runs: np.ndarray, exc: np.ndarray) -> np.ndarray:
    """Drop the candidates `_keep` rejects. Only a candidate with no agreeing neighbour can
    be rejected, and `exc` lists every candidate that disagrees with its predecessor."""
    m = int(runs[:, 1].sum()) if len(runs) else 0
    if m < 2 or len(exc) == 0:
        return runs
    nxt_bad = np.isin(exc + 1, exc) | (exc == m - 1)
    risky = exc[nxt_bad]
    if exc[0] == 1:
        risky = np.concatenate(([0], risky))
    if len(risky) == 0:
        return runs
    cum = np.cumsum(runs[:, 1])
    w = 2 * TIME_WINDOW
    around = (risky[:, None] + np.arange(-w, w + 1)).clip(0, m - 1)
    r = np.searchsorted(cum, around, side="right")
    offs = runs[r, 0] + (around - (cum[r] - runs[r, 1])) * RECORD_SIZE
    wins = buf[offs[..., None] + np.arange(8)].copy().view("<i8")[..., 0]
    keep = np.empty(len(risky), dtype=np.bool_)
    _keep_each(m, risky, np.ascontiguousarray(wins), keep)
    if keep.all():
        return runs
    drop = risky[~keep]
    out = np.empty((len(runs) + len(drop), 2), dtype=np.int64)
    return out[: _drop_from_runs(runs, drop, out)]


@kernel
def _drop_from_runs(runs, drop, out):
    """Runs without the candidates whose indices (sorted) are in `drop`; returns the count."""
    w = 0
    d = 0
    first = 0  # candidate index of the run's first block
    for r in range(len(runs)):
        start, count = runs[r, 0], runs[r, 1]
        j = 0  # blocks of this run already written or dropped
        while d < len(drop) and drop[d] < first + count:
            cut = drop[d] - first
            if cut > j:
                out[w, 0] = start + j * RECORD_SIZE
                out[w, 1] = cut - j
                w += 1
            j = cut + 1
            d += 1
        if count > j:
            out[w, 0] = start + j * RECORD_SIZE
            out[w, 1] = count - j
            w += 1
        first += count
    return w


@kernel
def _pack_runs(src, dst, runs, same):
    """Copy the runs' blocks one after another into dst (which may be src, `same`: each
    block moves towards the front, so a forward copy is safe). Unsigned indices keep the loop a
    plain copy."""
    at = np.uint64(0)
    one = np.uint64(1)
    for r in range(len(runs)):
        s = np.uint64(runs[r, 0])
        size = np.uint64(runs[r, 1] * RECORD_SIZE)
        if s != at or not same:
            i = np.uint64(0)
            while i < size:
                dst[at + i] = src[s + i]
                i += one
        at += size


def _merge_runs(runs: np.ndarray) -> np.ndarray:
    """Join runs that continue one another (a scan split across calls)."""
    if len(runs) < 2:
        return runs
    ends = runs[:, 0] + runs[:, 1] * RECORD_SIZE
    cont = runs[1:, 0] == ends[:-1]
    if not cont.any():
        return runs
    head = np.concatenate(([True], ~cont))
    group = np.cumsum(head) - 1
    counts = np.bincount(group, weights=runs[:, 1]).astype(np.int64)
    return np.stack([runs[head, 0], counts], axis=1)


def _account(runs: np.ndarray, end: int):
    """Gaps before, between and after the runs in [0, end), and the partial tail."""
    starts = runs[:, 0]
    ends = starts + runs[:, 1] * RECORD_SIZE
    prev_end = np.concatenate(([0], ends[:-1]))
    at = np.flatnonzero(starts > prev_end)
    gaps = list(zip(prev_end[at].tolist(), (starts[at] - prev_end[at]).tolist()))
    prev = int(ends[-1]) if len(runs) else 0
    tail = end - prev
    partial = 0
    if 0 < tail < RECORD_SIZE:
        partial = tail
    elif tail > 0:
        gaps.append((prev, tail))
    return gaps, partial


def _finish(buf: np.ndarray, n: int, runs: np.ndarray, exc: np.ndarray,
            owned: bool = False, advancing: bool = False) -> DecodeResult:
    """Time check, byte account and records for the candidates found in buf[:n].

    With `owned`, the records are packed to the front of buf itself (no second copy of the
    log in memory); otherwise into a new array. `advancing`: the scan saw every candidate's
    time later than the one before's (so the records', a subsequence of them, are too).
    """
    runs = _time_check(buf, _merge_runs(runs), exc)
    gaps, partial = _account(runs, n)
    m = int(runs[:, 1].sum()) if len(runs) else 0
    if m == 0:
        records = np.zeros(0, dtype=RECORD_DTYPE)
    elif len(runs) == 1 and runs[0, 0] == 0:  # one clean run from the start: a view
        records = buf[: m * RECORD_SIZE].view(RECORD_DTYPE)
    else:
        dst = buf if owned else np.empty(m * RECORD_SIZE, dtype=np.uint8)
        _pack_runs(buf, dst, runs, owned)
        records = dst[: m * RECORD_SIZE].view(RECORD_DTYPE)
    return DecodeResult(records, runs, n, int(partial), gaps, advancing)


def _new_state():
    return np.zeros(7, dtype=np.int64)


def _outputs(nbytes: int):
    cap = nbytes // RECORD_SIZE + 2
    return np.empty((cap, 2), dtype=np.int64), np.empty(cap, dtype=np.int64)


#: the fields `_plausible` reads, as unsigned bit patterns at their byte offsets
_BITS = np.dtype({"names": ["lo", "hi", "t", "yaw", "pitch", "roll", "sonar", "head", "left",
                            "right", "cat", "rate", "m0", "m1", "m2", "m3", "m4", "m5", "mk0",
                            "mk1"],
                  "formats": ["<u4", "<u4", "<i8", "<u4", "<u4", "<u4", "<u2", "<u4", "<u2",
                              "<u2", "u1", "<u4", "<u4", "<u4", "<u4", "<u4", "<u4", "<u4",
                              "u1", "u1"],
                  "offsets": [0, 4, 0, 8, 12, 16, 20, 22, 28, 30, 32, 36, 40, 44, 48, 52, 56,
                              60, 64, 65],
                  "itemsize": RECORD_SIZE})


def clean_exceptions(buf: np.ndarray):
    """For a log whose every 66-byte block from the start is a plausible record, the
    candidates the scan notes as out of time with their predecessor (`_emit`); None for any
    other log.

    On such a log the scan takes every block in turn, so its result is one run and these
    exceptions: vectorised, this is the clean case without a pass of the scanner, exactly
    `_plausible` and `_near` over all blocks at once.
    """
    k = len(buf) // RECORD_SIZE
    if k == 0:
        return None
    f = buf[: k * RECORD_SIZE].view(_BITS)
    ok = (f["mk0"] == MARKER) & (f["mk1"] == MARKER)
    ok &= (f["hi"] < 0x80000000) & (f["t"] > 0) & (f["t"] < MAX_TICKS)
    ok &= (f["yaw"] <= _B360) | (f["yaw"] == _NEG_ZERO)
    ok &= (f["pitch"] & _ABS) <= _B90
    ok &= (f["roll"] & _ABS) <= _B180
    ok &= (f["sonar"] <= 1023) | (f["sonar"] == 0xFFFF)
    ok &= (f["head"] <= _B360) | (f["head"] == _NEG_ZERO)
    ok &= (f["left"] <= 1023) & (f["right"] <= 1023) & (f["cat"] <= 15)
    ok &= (f["rate"] & _ABS) <= _B_RATE
    for m in ("m0", "m1", "m2", "m3", "m4", "m5"):
        ok &= (f[m] & _ABS) <= _B_FIELD
    if not ok.all():
        return None
    t = f["t"]
    near = (t[:-1] - BACK_TICKS <= t[1:]) & (t[1:] <= t[:-1] + NEAR_TICKS)
    return (np.flatnonzero(~near) + 1).astype(np.int64)


def _as_u8(data) -> np.ndarray:
    if isinstance(data, np.ndarray):
        return data.view(np.uint8).reshape(-1)
    return np.frombuffer(data, dtype=np.uint8)


def decode_bytes(data) -> DecodeResult:
    """Decode a whole log held in memory (bytes, bytearray, memoryview or uint8 array)."""
    buf = _as_u8(data)
    n = len(buf)
    if n < _jit.MIN_ITEMS:  # where the scan would run as plain Python: try the clean case
        exc = clean_exceptions(buf)
        if exc is not None:
            return _finish(buf, n, np.array([[0, n // RECORD_SIZE]], dtype=np.int64), exc)
    return scan_bytes(buf)


def scan_bytes(buf: np.ndarray) -> DecodeResult:
    """`decode_bytes` by the scanner alone (what the clean case must equal)."""
    n = len(buf)
    runs, exc = _outputs(n)
    state = _new_state()
    _scan(buf, n, 0, True, True, runs, exc, state)
    return _finish(buf, n, runs[: state[S_RUNS]], exc[: state[S_EXC]],
                   advancing=bool(state[S_BACK] == 0))


def explain_empty(buf: np.ndarray) -> str:
    """Why a buffer gave no records, in words for the user."""
    n = len(buf)
    if n == 0:
        return "the file is empty"
    if not buf.any():
        return f"the file holds only zero bytes ({n} bytes), not a walk log"
    if n < RECORD_SIZE:
        return f"too short for one record ({n} bytes; a record is {RECORD_SIZE})"
    if buf[:3].tobytes() == b"\xff\xd8\xff":
        return "this is a JPEG image, not a walk log"
    markers = int(np.count_nonzero((buf[:-1] == MARKER) & (buf[1:] == MARKER)))
    if markers == 0:
        return f"not a walk log: no end-of-record markers (AB AB) in {n} bytes"
    return f"not a walk log: no plausible 66-byte record among {markers} AB AB markers in {n} bytes"


# --- repeated stretches -------------------------------------------------------------------

def without_repeats(result: DecodeResult, name: str = "the log") -> tuple:
    """(result, notes): the records of a duplicated block counted once, its bytes accounted
    as skipped, and a line for the user per repeated stretch."""
    if result.advancing:    # the scan saw time advance throughout: nothing repeats
        return result, []
    dup = repeated_mask(result.records)
    if not dup.any():
        return result, []
    offsets = result.offsets
    runs = _runs_of(offsets[dup])
    gaps = sorted(list(result.gaps) + [(int(o), int(c) * RECORD_SIZE) for o, c in runs])
    merged = []
    for o, length in gaps:
        if merged and merged[-1][0] + merged[-1][1] == o:
            merged[-1] = (merged[-1][0], merged[-1][1] + length)
        else:
            merged.append((o, length))
    keep = ~dup
    notes = [f"{name}: {int(c)} record(s) at byte {int(o)} repeat an earlier stretch of the "
             f"log byte for byte (a duplicated block; the rig's clock never runs backwards): "
             f"counted once" for o, c in runs[:5]]
    if len(runs) > 5:
        notes.append(f"{name}: {len(runs) - 5} more repeated stretch(es), {int(dup.sum())} "
                     f"repeated records in all: counted once")
    return DecodeResult(result.records[keep], _runs_of(offsets[keep]), result.total_bytes,
                        result.partial_bytes, merged), notes

