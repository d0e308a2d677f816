"""Photo ↔ snapshot matching by time differences alone (SPEC §2.4, thesis §5.2.3).

The camera's clock is set by hand and the rig's often never (year 0377), so the offset
between them (`offset_s` = camera clock minus rig clock, SPEC §4) is unknown and can be
years; both clocks are accurate relative to themselves. The offset is estimated from the two
sequences of times, then photos and snapshot records are paired one to one in time order.

Times. A snapshot's rig time S is its record's timestamp (ms resolution). A photo's EXIF
time P is its camera time floored to the EXIF resolution r (1 s, or 10^-n s with n digits
of SubSecTimeOriginal), so the shutter fell in [P, P + r) and the difference to its own
snapshot is P − S ∈ (offset − r, offset]: a plain median of differences would be biased low
by r/2. Each pair therefore says offset ∈ [P − S, P − S + r), and the estimate is the
midpoint of the interval most pairs agree on (the intersection of all of them when they are
consistent; `offset_range_s`). A camera that fires consistently late is absorbed into the
offset, which is all matching needs.

Estimation (`estimate_offset`). Every (photo, snapshot) pair proposes the interval
[P − S − tol, P − S + r + tol] of offsets; a sweep over their end points finds where most
intervals overlap. The deepest few distinct places are each tried: pair at that offset,
re-estimate the offset from the pairs, pair again (twice); the offset that pairs the most
photos, then with the least summed misfit, wins. It is accepted only when it pairs at least
two photos and at least half of the smaller of the two sets (MIN_MATCHED_FRACTION), and
when photos from another walk or day would not be expected to line up as well by chance
(`chance_alignments`: two of three photos against a dozen snapshots do, several times over;
the match of a folder of photos to most of its snapshots never does), nor pair as many at
another offset. An estimate a chance alignment could explain now and then is kept with a
"weak match" note. A wrong match would put another walk's photos on this walk's map; a
refused one asks for the offset.

Pairing (`align`). A photo and a snapshot may pair when the snapshot, moved onto the camera
clock, falls within `tolerance_s` of the photo's interval [P, P + r). Among those, the
pairing keeps time order on both sides (no crossing, no reuse) and pairs as many as
possible, then those that fit best (distance outside the interval, then distance from its
middle): an exact alignment within each cluster of nearby photos and snapshots, so a burst of
photos with the same EXIF second goes to its snapshots in order. Photos with no snapshot
(the ID sheet, photos with the rig off) and snapshots whose photo was deleted stay unmatched.

Residuals are the photo's interval middle (P + r/2) minus the snapshot's time on the camera
clock (S + offset).
"""
from __future__ import annotations

import datetime as _dt
import math
import os
from dataclasses import dataclass, field

import numpy as np

from ..formats.records import TICKS_PER_SECOND
from .exif import EPOCH, PhotoInfo, PhotoOptions, scan_folder, sort_key

#: an estimated offset must pair at least this share of the smaller of photos and snapshots
MIN_MATCHED_FRACTION = 0.5
#: an estimate is kept only when it is this sure not to be chance: the probability that
#: photos of another walk line up as well (1 − e^−E for E expected chance alignments,
#: `chance_alignments`) must not exceed 1 − CONFIDENCE; above it, no match (an inspector's
#: evidence must not be attached to the wrong spot) and the offset can be given
CONFIDENCE = 0.95
CHANCE_LIMIT = -math.log(CONFIDENCE)        # the expectation E at that probability
#: a kept estimate whose chance is above this says so in a note
WEAK_CHANCE = 0.001
#: distinct candidate offsets tried, and more beside the deepest
CANDIDATES = 8
NEAR = 4
#: above this many (photo, snapshot) pairs, candidates come from an even subset of photos
MAX_PAIRS = 4_000_000


@dataclass
class OffsetEstimate:
    offset_ticks: int
    pairs: list            # [(photo index, snapshot index)]
    cost: float            # summed misfit of the pairs, s
    range_ticks: tuple | None   # the interval all (most) pairs agree on
    runner_up: tuple | None     # (offset_ticks, pairs) of the best other distinct offset


@dataclass
class PhotoMatch:
    """Result of matching a walk's snapshots to photos."""

    offset_s: float | None          # camera clock minus rig clock, s (None: no match)
    pairs: list                     # [(record index, PhotoInfo)], in record order
    unmatched_photos: list          # names
    unmatched_snapshots: list       # record indices
    method: str                     # 'manual' | 'estimated'
    residual_s: float | None        # median |residual| of the pairs, s
    notes: list = field(default_factory=list)
    residuals: list = field(default_factory=list)   # signed residual of each pair, s
    offset_range_s: tuple | None = None
    tolerance_s: float = 0.5
    problems: list = field(default_factory=list)    # of the photo files (scan_folder)
    # why the photos' times settled no offset (too few pairs, chance, a tie), or None
    refused: str | None = None
    # the probability that photos of another walk would line up as well (estimated
    # offsets; None when given or when nothing was estimated)
    chance: float | None = None
    # every photo read (PhotoInfo), in camera-time order: what a correction of the offset
    # matches again ("this photo was taken at …")
    photos: list = field(default_factory=list, repr=False)

    @property
    def matched(self) -> int:
        return len(self.pairs)

    def photo_for(self, record: int) -> PhotoInfo | None:
        for r, p in self.pairs:
            if r == record:
                return p
        return None

    def to_json(self, photos_dir=None) -> dict:
        """The `photo_match` object of the `sims process` JSON (SPEC §4)."""
        return {
            "offset_s": self.offset_s, "matched": self.matched,
            "unmatched_photos": list(self.unmatched_photos),
            "unmatched_snapshots": [int(r) for r in self.unmatched_snapshots],
            "method": self.method,
            "residual_s": None if self.residual_s is None else round(self.residual_s, 4),
            "problems": list(self.problems), "notes": list(self.notes),
            "tolerance_s": self.tolerance_s,
            "chance": None if self.chance is None else float(f"{self.chance:.3g}"),
            "confidence": CONFIDENCE,
            "offset_range_s": None if self.offset_range_s is None
            else [round(v, 4) for v in self.offset_range_s],
            "pairs": [{"record": int(r), "file": _file_name(p, photos_dir),
                       "residual_s": round(e, 4)}
                      for (r, p), e in zip(self.pairs, self.residuals)],
        }


# --- pairing at a given offset ------------------------------------------------------------
def _edges(P, R, S, off, tol):
    """Pairable mask and misfit of every photo (rows) x snapshot (columns) of a cluster."""
    x = S[None, :] + off
    dist = np.maximum(np.maximum(P[:, None] - x, x - (P + R)[:, None]), 0) / TICKS_PER_SECOND
    centre = np.abs((P + R // 2)[:, None] - x) / TICKS_PER_SECOND
    return dist <= tol / TICKS_PER_SECOND, dist + 1e-3 * centre


def _best_alignment(ok, cost):
    """Non-crossing pairs of a cluster: most pairs, then least summed cost. [(i, j)], cost."""
    A, B = ok.shape
    if A == 1 or B == 1:
        if not ok.any():
            return [], 0.0
        flat = np.where(ok, cost, np.inf)
        i, j = np.unravel_index(int(np.argmin(flat)), flat.shape)
        return [(int(i), int(j))], float(cost[i, j])
    okl, cl = ok.tolist(), cost.tolist()
    cnt = [[0] * (B + 1) for _ in range(A + 1)]
    cst = [[0.0] * (B + 1) for _ in range(A + 1)]
    move = [[0] * (B + 1) for _ in range(A + 1)]   # 1: skip photo, 2: skip snapshot, 3: pair
    for i in range(1, A + 1):
        ci, ci1, si, si1, mi = cnt[i], cnt[i - 1], cst[i], cst[i - 1], move[i]
        row_ok, row_c = okl[i - 1], cl[i - 1]
        for j in range(1, B + 1):
            bc, bs, bm = ci1[j], si1[j], 1
            if ci[j - 1] > bc or (ci[j - 1] == bc and si[j - 1] < bs):
                bc, bs, bm = ci[j - 1], si[j - 1], 2
            if row_ok[j - 1]:
                c, s = ci1[j - 1] + 1, si1[j - 1] + row_c[j - 1]
                if c > bc or (c == bc and s < bs):
                    bc, bs, bm = c, s, 3
            ci[j], si[j], mi[j] = bc, bs, bm
    out, i, j = [], A, B
    while i > 0 and j > 0:
        m = move[i][j]
        if m == 3:
            out.append((i - 1, j - 1))
            i, j = i - 1, j - 1
        elif m == 1:
            i -= 1
        else:
            j -= 1
    return out[::-1], cst[A][B]


def align(photo_ticks, resolution_ticks, snapshot_ticks, offset_ticks: int,
          tolerance_ticks: int) -> tuple[list, float]:
    """One-to-one, time-ordered pairs [(photo index, snapshot index)] at a clock offset.

    Both time arrays sorted ascending (int64 ticks); a photo's time is floored to its
    resolution. Returns the pairs and their summed misfit (s).
    """
    P = np.asarray(photo_ticks, dtype=np.int64)
    R = np.asarray(resolution_ticks, dtype=np.int64)
    S = np.asarray(snapshot_ticks, dtype=np.int64)
    n = len(P)
    if n == 0 or len(S) == 0:
        return [], 0.0
    off, tol = np.int64(offset_ticks), np.int64(tolerance_ticks)
    lo = np.searchsorted(S, P - tol - off, "left")
    hi = np.searchsorted(S, P + R + tol - off, "right")
    pairs, total, i = [], 0.0, 0
    while i < n:
        if lo[i] >= hi[i]:
            i += 1
            continue
        a, j0, top, k = i, int(lo[i]), int(hi[i]), i + 1
        while k < n and lo[k] < top:
            top = max(top, int(hi[k]))
            k += 1
        ok, cost = _edges(P[a:k], R[a:k], S[j0:top], off, tol)
        got, c = _best_alignment(ok, cost)
        pairs.extend((a + pi, j0 + sj) for pi, sj in got)
        total += c
        i = k
    return pairs, total


# --- estimating the offset ----------------------------------------------------------------
def _deepest(lo, hi, ends_first: bool):
    """(depth, start, end) of the place most of the intervals [lo, hi] overlap."""
    coords = np.concatenate([lo, hi])
    delta = np.concatenate([np.ones(len(lo), np.int64), -np.ones(len(hi), np.int64)])
    order = np.lexsort((delta if ends_first else -delta, coords))
    c, d = coords[order], delta[order]
    depth = np.cumsum(d)
    q = int(np.argmax(depth))
    return int(depth[q]), int(c[q]), int(c[min(q + 1, len(c) - 1)])


def _refine(P, R, S, pairs) -> tuple[int, tuple | None]:
    """Offset (ticks) of a set of pairs: middle of the interval most of them agree on."""
    i = np.array([p for p, _ in pairs], dtype=np.int64)
    j = np.array([s for _, s in pairs], dtype=np.int64)
    d = P[i] - S[j]
    depth, a, b = _deepest(d, d + R[i], ends_first=True)
    if depth >= max(1, math.ceil(len(pairs) / 2)) and b >= a:
        return (a + b) // 2, (a, b)
    return int(np.median(d + R[i] // 2)), None


def _candidate_offsets(P, R, S, tol, k=CANDIDATES) -> list[int]:
    """Up to k distinct offsets (ticks) where the most pairs' intervals overlap."""
    step = max(1, math.ceil(len(P) * len(S) / MAX_PAIRS))
    Pc, Rc = P[::step], R[::step]
    d = (Pc[:, None] - S[None, :]).ravel()
    r = np.broadcast_to(Rc[:, None], (len(Pc), len(S))).ravel()
    coords = np.concatenate([d - tol, d + r + tol])
    delta = np.concatenate([np.ones(len(d), np.int64), -np.ones(len(d), np.int64)])
    order = np.lexsort((-delta, coords))
    c, dl = coords[order], delta[order]
    depth = np.cumsum(dl)
    starts = np.flatnonzero(dl > 0)
    nxt = np.append(c[1:], c[-1])
    mids = (c[starts] + nxt[starts]) // 2
    rank = np.argsort(-depth[starts], kind="stable")
    sep = 2 * tol + int(R.max())
    chosen: list[int] = []
    for q in rank[:20_000]:
        m = int(mids[q])
        if all(abs(m - o) > sep for o in chosen):
            chosen.append(m)
            if len(chosen) == k:
                break
    # next to the deepest place, the next deepest a little way off too: in a burst (several
    # photos a second) neighbouring photos and snapshots overlap most at an offset a second
    # or so from the true one, which pairs all but one of them
    near: list[int] = []
    fine = max(1, int(R.max()) // 4)
    for q in rank[:20_000] if chosen else ():
        m = int(mids[q])
        if 0 < abs(m - chosen[0]) <= sep and all(abs(m - o) > fine for o in near):
            near.append(m)
            if len(near) == NEAR:
                break
    return chosen + near


def estimate_offset(photo_ticks, resolution_ticks, snapshot_ticks,
                    tolerance_ticks: int) -> OffsetEstimate | None:
    """The camera-minus-rig offset that pairs the most photos (None without any pair).

    Not yet judged: see MIN_MATCHED_FRACTION for when `match_photos` trusts it.
    """
    P = np.asarray(photo_ticks, dtype=np.int64)
    R = np.asarray(resolution_ticks, dtype=np.int64)
    S = np.asarray(snapshot_ticks, dtype=np.int64)
    if len(P) == 0 or len(S) == 0:
        return None
    tried = []
    for off in _candidate_offsets(P, R, S, int(tolerance_ticks)):
        rng = None
        pairs, cost = align(P, R, S, off, tolerance_ticks)
        for _ in range(3):
            if not pairs:
                break
            new_off, new_rng = _refine(P, R, S, pairs)
            new_pairs, new_cost = align(P, R, S, new_off, tolerance_ticks)
            if (len(new_pairs), -new_cost) < (len(pairs), -cost):
                break
            same = new_pairs == pairs
            off, pairs, cost, rng = new_off, new_pairs, new_cost, new_rng
            if same:
                break
        if pairs:
            tried.append((len(pairs), -cost, off, pairs, rng))
    if not tried:
        return None
    tried.sort(key=lambda t: (t[0], t[1]), reverse=True)
    n, negcost, off, pairs, rng = tried[0]
    sep = 2 * int(tolerance_ticks) + int(R.max())
    others = [t for t in tried[1:] if abs(t[2] - off) > sep]
    runner = (others[0][2], others[0][0]) if others else None
    return OffsetEstimate(off, pairs, -negcost, rng, runner)


# --- could it be chance? -----------------------------------------------------------------
def chance_alignments(n_photos: int, n_snapshots: int, k: int, window_s: float,
                      span_s: float) -> float:
    """How many alignments of k photos with k snapshots as close as the estimate's would be
    expected by chance, were the photos another walk's.

    Any k of the photos in order may meet any k of the snapshots in order; they pair at
    one offset when their k differences photo − snapshot lie within `window_s` of each
    other. Were the photos' times owed nothing by the walk of `span_s` seconds, those
    differences would spread evenly over it, and k of them fall within a window of
    q = window / span with probability k·q^(k−1) − (k−1)·q^k: in all
    C(n_photos, k) · C(n_snapshots, k) · that. With a dozen snapshots and three photos, two
    of them line up by chance several times over; with thirty photos matched it is never
    chance. Computed in logarithms (large sets).
    """
    if k < 1 or n_photos < k or n_snapshots < k:
        return 0.0
    q = min(1.0, max(window_s, 0.0) / max(span_s, 1e-9))
    if q == 0.0:
        return 0.0 if k > 1 else float(n_photos * n_snapshots)

    def log_comb(n, r):
        return math.lgamma(n + 1) - math.lgamma(r + 1) - math.lgamma(n - r + 1)
    # k q^(k-1) - (k-1) q^k = q^(k-1) (k - (k-1) q), positive for q <= 1
    log_e = (log_comb(n_photos, k) + log_comb(n_snapshots, k) + (k - 1) * math.log(q)
             + math.log(k - (k - 1) * q))
    return math.exp(min(log_e, 700.0))


def _pairing_window(P, R, S, est) -> float:
    """How closely the estimate's pairs fit (s): the EXIF resolution plus twice the largest
    distance of a snapshot outside its photo's interval [P, P + r) on the camera clock."""
    out = 0
    for i, j in est.pairs:
        s = int(S[j]) + int(est.offset_ticks)
        out = max(out, int(P[i]) - s, s - int(P[i]) - int(R[i]))
    return (int(R.max()) + 2 * max(out, 0)) / TICKS_PER_SECOND


def _percent(p: float) -> str:
    return f"{p:.0%}" if p >= 0.01 else f"{p:.1%}"


def _one_in(expected: float) -> str:
    """'1 time in 3' for the chance of at least one such alignment."""
    p = 1.0 - math.exp(-expected)
    return f"1 time in {max(2, round(1.0 / p))}" if p > 0 else "never"


# --- the walk and its photos --------------------------------------------------------------
def _span(seconds: float) -> str:
    """'+597035 d 02:42:26.139 (≈1634.6 years)' of a clock offset."""
    sign = "-" if seconds < 0 else "+"
    s = abs(seconds)
    days, rest = divmod(s, 86_400)
    h, rest = divmod(rest, 3600)
    m, sec = divmod(rest, 60)
    text = f"{sign}{int(days)} d {int(h):02d}:{int(m):02d}:{sec:06.3f}"
    if days >= 365:
        text += f" (≈{days / 365.2425:.1f} years)"
    return text


def _year_of(ticks: int) -> int | None:
    try:
        return (EPOCH + _dt.timedelta(microseconds=int(ticks) // 10)).year
    except (OverflowError, ValueError):
        return None


def _file_name(p: PhotoInfo, photos_dir) -> str:
    if photos_dir is None:
        return p.name.replace(os.sep, "/")
    return os.path.relpath(p.path, os.fspath(photos_dir)).replace(os.sep, "/")


def match_photos(walk, photos, options: PhotoOptions | None = None) -> PhotoMatch:
    """Pair a walk's snapshot records with photos by their times (SPEC §2.4); see
    `_match_photos`. The match keeps every photo it was given (`photos`)."""
    m = _match_photos(walk, photos, options)
    m.photos = sorted(photos, key=sort_key)
    return m


def _match_photos(walk, photos, options: PhotoOptions | None = None) -> PhotoMatch:
    """Pair a walk's snapshot records with photos by their times (SPEC §2.4).

    With `options.offset_s` the offset is taken as given ('manual'); otherwise it is
    estimated from the two time sequences ('estimated') and is None when no offset pairs
    enough of them. Photos without a camera time are never matched.
    """
    o = PhotoOptions() if options is None else options
    tol = int(round(o.tolerance_s * TICKS_PER_SECOND))
    photos = sorted(photos, key=sort_key)
    dated = [p for p in photos if p.camera_ticks is not None]
    undated = [p.name for p in photos if p.camera_ticks is None]
    snap_idx = np.asarray(walk.snapshot_idx, dtype=np.int64)
    snap_t = walk.records["timestamp"][snap_idx].astype(np.int64)
    order = np.lexsort((snap_idx, snap_t))
    snap_idx, snap_t = snap_idx[order], snap_t[order]
    P = np.array([p.camera_ticks for p in dated], dtype=np.int64)
    R = np.array([max(1, int(round(p.time_resolution_s * TICKS_PER_SECOND))) for p in dated],
                 dtype=np.int64)
    notes, problems = [], [f"{p.name}: {q}" for p in photos for q in p.problems]
    method = "manual" if o.offset_s is not None else "estimated"
    if undated:
        notes.append(f"{len(undated)} photo(s) without a camera time, not matched: "
                     + ", ".join(undated))

    def result(off_ticks, pairs, rng=None):
        pairs = sorted(pairs, key=lambda ij: snap_idx[ij[1]])
        res = [float(P[i] + R[i] // 2 - snap_t[j] - off_ticks) / TICKS_PER_SECOND
               for i, j in pairs]
        used_p = {i for i, _ in pairs}
        used_s = {j for _, j in pairs}
        m = PhotoMatch(
            offset_s=None if off_ticks is None else round(off_ticks / TICKS_PER_SECOND, 4),
            pairs=[(int(snap_idx[j]), dated[i]) for i, j in pairs],
            unmatched_photos=[p.name for k, p in enumerate(dated) if k not in used_p]
            + undated,
            unmatched_snapshots=sorted(int(snap_idx[j]) for j in range(len(snap_idx))
                                       if j not in used_s),
            method=method,
            residual_s=float(np.median(np.abs(res))) if res else None,
            notes=notes, residuals=res,
            offset_range_s=None if rng is None else (rng[0] / TICKS_PER_SECOND,
                                                     rng[1] / TICKS_PER_SECOND),
            tolerance_s=o.tolerance_s, problems=problems)
        if pairs:
            notes.append(f"{m.matched} photo(s) matched, median residual "
                         f"{m.residual_s:.3f} s, largest {max(abs(e) for e in res):.3f} s")
            outside = [max(abs(e) - R[i] / 2 / TICKS_PER_SECOND, 0.0)
                       for e, (i, _) in zip(res, pairs)]
            late = [x for x in outside if x > 0]
            if late:
                notes.append(f"{len(late)} pair(s) fall outside their photo's EXIF time "
                             f"interval, by up to {max(late):.3f} s (within the tolerance of "
                             f"{o.tolerance_s} s: shutter lag, clock drift or chance)")
        if m.unmatched_photos and pairs:
            notes.append(f"{len(m.unmatched_photos)} photo(s) with no snapshot: "
                         + ", ".join(m.unmatched_photos))
        if m.unmatched_snapshots and pairs:
            notes.append(f"{len(m.unmatched_snapshots)} snapshot(s) with no photo (deleted "
                         f"on the camera?): records "
                         + ", ".join(str(r) for r in m.unmatched_snapshots))
        return m

    if len(snap_idx) == 0:
        notes.append("the walk has no snapshot records: no photo can be matched")
        off = None if o.offset_s is None else int(round(o.offset_s * TICKS_PER_SECOND))
        return result(off, [])
    if not dated:
        notes.append("no photo with a camera time: nothing to match")
        off = None if o.offset_s is None else int(round(o.offset_s * TICKS_PER_SECOND))
        return result(off, [])
    year = _year_of(int(snap_t[0]))
    if year is not None and year < 2000:
        notes.append(f"the rig clock reads year {year:04d} (never set)")

    est = estimate_offset(P, R, snap_t, tol)
    if o.offset_s is not None:
        off = int(round(o.offset_s * TICKS_PER_SECOND))
        pairs, _ = align(P, R, snap_t, off, tol)
        notes.append(f"clock offset given: camera = rig {_span(o.offset_s)} "
                     f"(offset_s = {o.offset_s})")
        if est is not None and len(est.pairs) > len(pairs) and \
                abs(est.offset_ticks - off) > tol + int(R.max()):
            notes.append(f"the photos' times suggest offset_s = "
                         f"{est.offset_ticks / TICKS_PER_SECOND:.3f} instead "
                         f"({len(est.pairs)} matches, against {len(pairs)})")
        if not pairs:
            notes.append("the given offset matches no photo to a snapshot")
        return result(off, pairs)

    def refuse(reason: str) -> PhotoMatch:
        notes.append(f"{reason}: nothing matched. If they are this walk's, give the offset "
                     f"(offset_s)")
        m = result(None, [])
        m.refused = reason
        return m

    need = max(2, math.ceil(MIN_MATCHED_FRACTION * min(len(dated), len(snap_idx))))
    if est is None or len(est.pairs) < need:
        best = 0 if est is None else len(est.pairs)
        return refuse(f"no clock offset matches enough photos to snapshots (best: {best} of "
                      f"{len(dated)} photos and {len(snap_idx)} snapshots; at least {need} "
                      f"needed): the photos are probably from another walk or day")
    # another offset as good: which fits a little better within the tolerance is a guess
    if est.runner_up is not None and est.runner_up[1] >= len(est.pairs):
        return refuse(f"ambiguous: clock offsets {est.offset_ticks / TICKS_PER_SECOND:.3f} "
                      f"and {est.runner_up[0] / TICKS_PER_SECOND:.3f} each pair "
                      f"{len(est.pairs)} of {len(dated)} photos with snapshots, too few to "
                      f"tell them apart (the photos may be from another walk or day)")
    window = _pairing_window(P, R, snap_t, est)
    # only the photos that fall within the walk at this offset could pair by chance there
    # (5,000 photos a minute apart over days put a handful inside a 5-minute walk)
    pad = int(window * TICKS_PER_SECOND)
    cam = P - int(est.offset_ticks)
    in_span = int(np.count_nonzero((cam + R >= int(snap_t[0]) - pad)
                                   & (cam <= int(snap_t[-1]) + pad)))
    expected = chance_alignments(max(in_span, len(est.pairs)), len(snap_idx),
                                 len(est.pairs), window, walk.duration_s)
    chance = 1.0 - math.exp(-expected)
    if expected > CHANCE_LIMIT:
        m = refuse(f"the best clock offset pairs only {len(est.pairs)} of {len(dated)} "
                   f"photos with {len(snap_idx)} snapshots, and photos from another walk "
                   f"or day would line up as well by chance {_percent(chance)} of the time "
                   f"(SIMS matches only when that is {1 - CONFIDENCE:.0%} or less)")
        m.chance = chance
        return m
    off_s = est.offset_ticks / TICKS_PER_SECOND
    where = "" if est.range_ticks is None else (
        f", within [{est.range_ticks[0] / TICKS_PER_SECOND:.3f}, "
        f"{est.range_ticks[1] / TICKS_PER_SECOND:.3f}]")
    notes.append(f"clock offset estimated from {len(est.pairs)} matched pair(s): camera = "
                 f"rig {_span(off_s)} (offset_s = {off_s:.4f}{where})")
    if est.runner_up is not None and est.runner_up[1] >= len(est.pairs) - 1:
        notes.append(f"nearly ambiguous: offset_s = {est.runner_up[0] / TICKS_PER_SECOND:.3f} "
                     f"matches {est.runner_up[1]} photos; check the matches, or give the "
                     f"offset (offset_s)")
    if chance >= WEAK_CHANCE:
        notes.append(f"weak match: photos from another walk would line up as well about "
                     f"{_one_in(expected)} by chance ({len(est.pairs)} photo(s) matched); "
                     f"check the matches, or give the offset (offset_s)")
    m = result(est.offset_ticks, est.pairs, est.range_ticks)
    m.chance = chance
    return m


def match_folder(walk, folder, options: PhotoOptions | None = None) -> PhotoMatch:
    """Scan a photo folder and match it to the walk; the scan's problems come along."""
    photos, problems = scan_folder(folder, options)
    m = match_photos(walk, photos, options)
    m.problems = problems
    return m


def apply_to_process_json(out: dict, match: PhotoMatch, photos_dir=None) -> dict:
    """Fill the `sims process` JSON's photo fields and `photo_match` (SPEC §4) in place.

    Each viewpoint photo whose record was matched gets `file` (relative to photos_dir, or the
    scanned name), `focal_mm`, `hfov` and `vfov`; unmatched ones keep their nulls.
    """
    by_record = {r: (p, e) for (r, p), e in zip(match.pairs, match.residuals)}
    for vp in out.get("viewpoints", []):
        for ph in vp.get("photos", []):
            hit = by_record.get(ph.get("record"))
            if hit is None:
                continue
            p, _ = hit
            ph["file"] = _file_name(p, photos_dir)
            ph["focal_mm"] = p.focal_mm
            ph["hfov"] = None if p.hfov is None else round(p.hfov, 3)
            ph["vfov"] = None if p.vfov is None else round(p.vfov, 3)
    out["photo_match"] = match.to_json(photos_dir)
    return out
