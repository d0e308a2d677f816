"""Photo ↔ snapshot matching (SPEC §2.4): the clock offset from time differences alone,
one-to-one pairs, everything unmatched reported, and the `sims process` JSON fields."""
from __future__ import annotations

import json
import math
import os
import shutil

import numpy as np
import pytest
from hypothesis import example, given, settings, strategies as st

from sims_core import sim
from sims_core.formats.walklog import TICKS_PER_SECOND, empty_records
from sims_core.photos.matching import (PhotoMatch, align, apply_to_process_json,
                                       chance_alignments, estimate_offset, match_folder,
                                       match_photos)
from sims_core.photos.exif import PhotoInfo, PhotoOptions, scan_folder
from sims_core.processing.walk import Walk

from ..conftest import SAMPLE, T0

YEAR_S = 365.25 * 86_400
SMALL = (64, 48)          # photo size: matching needs the EXIF only


def _simulate(root, name, **kw):
    d = root / name
    sim.simulate(d, sim.SimOptions(photo_size=SMALL, **kw))
    with open(d / "truth.json", encoding="utf-8") as f:
        truth = json.load(f)
    return d, Walk.load(d / "walk.dat"), truth


@pytest.fixture(scope="module")
def walks(tmp_path_factory):
    root = tmp_path_factory.mktemp("match")
    common = dict(laps=4, extra_photos=2, missing_photos=2)
    return {
        "days": _simulate(root, "days", seed=3, camera_offset=3 * 86_400 + 121.417, **common),
        "years_back": _simulate(root, "years", seed=4, rig_start="2019-06-01T10:00:00",
                                camera_offset=-(3 * YEAR_S + 1234.567), **common),
        "unset_rig": _simulate(root, "unset", seed=8, **common),
        "subsec": _simulate(root, "subsec", seed=5, subsec=True, **common),
        "corridor": _simulate(root, "corridor", seed=6, route="corridor", legs=8, cadence=2.3,
                              extra_photos=1),
    }


def check_against_truth(m: PhotoMatch, truth: dict):
    """Every walk photo paired with its record; ID sheet, extras and deleted ones not."""
    by_name = {p["file"]: p for p in truth["photos"]}
    got = {p.name: r for r, p in m.pairs}
    kept_walk = {p["file"]: p["record"] for p in truth["photos"]
                 if p["kind"] == "walk" and not p["deleted"]}
    assert got == kept_walk
    no_snapshot = sorted(p["file"] for p in truth["photos"]
                         if p["kind"] != "walk" and not p["deleted"])
    assert sorted(m.unmatched_photos) == no_snapshot
    assert {by_name[n]["kind"] for n in no_snapshot} <= {"id_sheet", "extra"}
    deleted = sorted(p["record"] for p in truth["photos"] if p["deleted"])
    assert m.unmatched_snapshots == deleted
    assert [r for r, _ in m.pairs] == sorted(r for r, _ in m.pairs)


@pytest.mark.parametrize("name", ["days", "years_back", "unset_rig"])
def test_estimated_offset_and_pairs(walks, name):
    d, walk, truth = walks[name]
    m = match_folder(walk, d / "photos")
    assert m.method == "estimated" and m.problems == []
    assert abs(m.offset_s - truth["camera_offset_s"]) < 1.0
    lo, hi = m.offset_range_s            # the truth lies in the interval the pairs agree on
    assert lo <= truth["camera_offset_s"] + 1e-3 and truth["camera_offset_s"] <= hi + 1e-3
    assert hi - lo < 1.0
    check_against_truth(m, truth)
    assert 0 <= m.residual_s <= 0.5      # centred on the EXIF second: |residual| < 0.5 s
    assert any("estimated from" in n for n in m.notes)
    assert any("with no snapshot" in n for n in m.notes)
    assert any("snapshot(s) with no photo" in n for n in m.notes)


def test_offset_sign_and_size(walks):
    assert walks["years_back"][2]["camera_offset_s"] < -2.9 * YEAR_S
    assert walks["unset_rig"][2]["camera_offset_s"] > 1600 * YEAR_S   # rig year 0377


def test_subsecond_times_give_the_offset_to_the_millisecond(walks):
    d, walk, truth = walks["subsec"]
    photos, problems = scan_folder(d / "photos")
    assert problems == [] and all(p.time_resolution_s == pytest.approx(1e-3) for p in photos)
    m = match_photos(walk, photos)
    assert abs(m.offset_s - truth["camera_offset_s"]) < 0.002
    check_against_truth(m, truth)
    assert m.residual_s < 0.001


@pytest.mark.parametrize("name", ["days", "subsec"])
def test_manual_offset_reproduces_the_estimate(walks, name):
    d, walk, truth = walks[name]
    photos, _ = scan_folder(d / "photos")
    est = match_photos(walk, photos)
    man = match_photos(walk, photos, PhotoOptions(offset_s=truth["camera_offset_s"]))
    assert man.method == "manual" and man.offset_s == pytest.approx(truth["camera_offset_s"])
    assert [(r, p.name) for r, p in man.pairs] == [(r, p.name) for r, p in est.pairs]
    assert man.unmatched_photos == est.unmatched_photos
    assert man.unmatched_snapshots == est.unmatched_snapshots
    check_against_truth(man, truth)


def test_wrong_manual_offset_matches_nothing_and_says_what_fits(walks):
    d, walk, truth = walks["days"]
    photos, _ = scan_folder(d / "photos")
    m = match_photos(walk, photos, PhotoOptions(offset_s=truth["camera_offset_s"] + 3600))
    assert m.method == "manual" and m.matched == 0 and m.residual_s is None
    assert len(m.unmatched_photos) == len(photos)
    assert m.unmatched_snapshots == sorted(walk.snapshot_idx.tolist())
    assert any("matches no photo" in n for n in m.notes)
    hint = [n for n in m.notes if "suggest" in n]
    assert hint and f"{truth['camera_offset_s']:.0f}"[:8] in hint[0]


@pytest.mark.parametrize("walk_name,photos_name", [
    ("days", "corridor"), ("corridor", "days"), ("subsec", "unset_rig")])
def test_photos_of_another_walk_match_nothing(walks, walk_name, photos_name):
    _, walk, _ = walks[walk_name]
    other, _, _ = walks[photos_name]
    m = match_folder(walk, other / "photos")
    assert m.offset_s is None and m.matched == 0
    assert len(m.unmatched_photos) == len(os.listdir(other / "photos"))
    assert m.unmatched_snapshots == sorted(walk.snapshot_idx.tolist())
    assert any("another walk or day" in n for n in m.notes)
    assert m.refused and "another walk or day" in m.refused
    if (walk_name, photos_name) == ("days", "corridor"):
        # two of three photos line up with two of twelve snapshots: no tie, but chance
        assert "would line up as well by chance" in m.refused


def test_sample_walk_matches_and_fills_the_process_json(tmp_path):
    from sims_core.analysis.walk_json import process_json
    from sims_core.processing.pipeline import process
    from sims_core.settings import Settings

    walk = Walk.load(os.path.join(SAMPLE, "walk.dat"))
    folder = os.path.join(SAMPLE, "photos")
    m = match_folder(walk, folder)       # (how fast it is: benchmarks/, not a test)
    with open(os.path.join(SAMPLE, "truth.json"), encoding="utf-8") as f:
        truth = json.load(f)
    check_against_truth(m, truth)

    out = process_json(process(walk, Settings()))
    apply_to_process_json(out, m, folder)
    pm = out["photo_match"]
    for key in ("offset_s", "matched", "unmatched_photos", "unmatched_snapshots", "method",
                "residual_s", "problems"):
        assert key in pm
    assert pm["matched"] == 30 and pm["unmatched_photos"] == ["SAM_0001.JPG"]
    assert pm["unmatched_snapshots"] == [] and pm["method"] == "estimated"
    assert abs(pm["offset_s"] - truth["camera_offset_s"]) < 1.0
    by_record = {p["record"]: p for p in truth["photos"] if p["record"] is not None}
    filled = 0
    for vp in out["viewpoints"]:
        for ph in vp["photos"]:
            t = by_record[ph["record"]]
            assert ph["file"] == t["file"]
            assert ph["focal_mm"] == t["focal_mm"]
            assert abs(ph["hfov"] - t["hfov"]) < 0.01 and abs(ph["vfov"] - t["vfov"]) < 0.01
            filled += 1
    assert filled == 30
    assert len(pm["pairs"]) == 30 and pm["pairs"][0]["file"] == "SAM_0002.JPG"
    json.dumps(out, allow_nan=False)


def test_unmatched_viewpoint_photos_keep_their_nulls(walks):
    from sims_core.analysis.walk_json import process_json
    from sims_core.processing.pipeline import process
    from sims_core.settings import Settings

    d, walk, truth = walks["days"]
    m = match_folder(walk, d / "photos")
    out = apply_to_process_json(process_json(process(walk, Settings())), m, d / "photos")
    deleted = {p["record"] for p in truth["photos"] if p["deleted"]}
    seen = set()
    for vp in out["viewpoints"]:
        for ph in vp["photos"]:
            if ph["record"] in deleted:
                seen.add(ph["record"])
                assert ph["file"] is None and ph["hfov"] is None
            else:
                assert ph["file"] is not None
    assert seen == deleted
    assert out["photo_match"]["unmatched_snapshots"] == sorted(deleted)


def test_photos_in_a_subfolder_are_named_relative_to_the_folder(walks, tmp_path):
    d, walk, _ = walks["days"]
    sub = tmp_path / "card" / "DCIM" / "100SSCAM"
    shutil.copytree(d / "photos", sub)
    card = tmp_path / "card"
    m = match_folder(walk, card, PhotoOptions(recursive=True))
    js = m.to_json(card)
    assert js["pairs"] and all(p["file"].startswith("DCIM/100SSCAM/SAM_") for p in js["pairs"])


# --- synthetic time sequences ---------------------------------------------------------------

def walk_with_snapshots(times_s, rate=30.0, t0=T0):
    """A walk of records every 1/rate s with snapshots at (the records nearest) times_s."""
    span = (max(times_s) if len(times_s) else 0.0) + 5.0
    n = int(span * rate) + 1
    r = empty_records(n)
    r["timestamp"] = t0 + np.round(np.arange(n) / rate * TICKS_PER_SECOND).astype(np.int64)
    idx = []
    for t in times_s:
        i = int(round(t * rate))
        r["timestamp"][i] = t0 + int(round(t * TICKS_PER_SECOND))   # the shutter's own time
        r["snapshot"][i, 0] = 1
        idx.append(i)
    return Walk(r), idx


def photo_at(name, rig_s, offset_s, subsec=False, t0=T0):
    exact = t0 + int(round((rig_s + offset_s) * TICKS_PER_SECOND))
    res = 10_000 if subsec else TICKS_PER_SECOND
    return PhotoInfo(path=name, name=name, width=640, height=480,
                     camera_ticks=exact - exact % res, time_resolution_s=res / TICKS_PER_SECOND)


def test_burst_in_one_second_goes_to_its_snapshots_in_order():
    offset = 1_000_000.0                               # whole seconds: shutter phase kept
    snaps = [3.0, 10.2, 10.7, 25.4, 40.1]
    walk, idx = walk_with_snapshots(snaps)
    photos = [photo_at(f"SAM_{k:04d}.JPG", t, offset) for k, t in enumerate(snaps, 1)]
    assert photos[1].camera_ticks == photos[2].camera_ticks     # the same EXIF second
    m = match_photos(walk, photos[::-1])                        # input order does not matter
    assert [(r, p.name) for r, p in m.pairs] == [(i, f"SAM_{k:04d}.JPG")
                                                 for k, i in enumerate(idx, 1)]
    assert abs(m.offset_s - offset) < 1.0


def test_walk_without_snapshots_and_folder_without_photos():
    walk, _ = walk_with_snapshots([])
    photos = [photo_at("SAM_0001.JPG", 1.0, 50.0)]
    m = match_photos(walk, photos)
    assert m.offset_s is None and m.matched == 0 and m.unmatched_photos == ["SAM_0001.JPG"]
    assert any("no snapshot records" in n for n in m.notes)
    walk2, idx = walk_with_snapshots([2.0, 5.0])
    m2 = match_photos(walk2, [])
    assert m2.offset_s is None and m2.unmatched_snapshots == idx
    assert any("nothing to match" in n for n in m2.notes)
    json.dumps(m2.to_json())


def test_photos_without_a_time_are_listed_not_matched():
    walk, idx = walk_with_snapshots([2.0, 6.5, 9.0])
    photos = [photo_at(f"SAM_{k}.JPG", t, 77.0) for k, t in enumerate([2.0, 6.5, 9.0])]
    photos.append(PhotoInfo(path="x.JPG", name="x.JPG", width=1, height=1))
    m = match_photos(walk, photos)
    assert m.matched == 3 and m.unmatched_photos == ["x.JPG"]
    assert any("without a camera time" in n for n in m.notes)


def test_a_single_pair_cannot_fix_the_offset():
    walk, idx = walk_with_snapshots([4.0])
    m = match_photos(walk, [photo_at("SAM_0001.JPG", 4.0, 300.0)])
    assert m.offset_s is None and m.matched == 0
    assert any("offset_s" in n for n in m.notes)
    man = match_photos(walk, [photo_at("SAM_0001.JPG", 4.0, 300.0)], PhotoOptions(offset_s=300))
    assert man.matched == 1


def test_truncation_bias_is_removed():
    """EXIF floors: photo − snapshot lies in (offset − 1, offset]; the estimate is not low."""
    rng = np.random.default_rng(2)
    snaps = np.cumsum(rng.uniform(2, 9, 40))
    offset = 123_456.789
    walk, _ = walk_with_snapshots(snaps.tolist())
    photos = [photo_at(f"P{k:03d}", t, offset) for k, t in enumerate(snaps)]
    d = np.array([p.camera_ticks for p in photos]) - walk.records["timestamp"][walk.snapshot_idx]
    d = d / TICKS_PER_SECOND
    assert np.all(d <= offset + 1e-6) and np.all(d > offset - 1)
    assert abs(np.median(d) - offset) > 0.3                 # the naive estimate is biased
    m = match_photos(walk, photos)
    assert abs(m.offset_s - offset) < 0.1


def test_align_and_estimate_on_arrays():
    S = np.array([0, 20, 45, 70], dtype=np.int64) * TICKS_PER_SECOND
    P = S + 500 * TICKS_PER_SECOND
    R = np.full(4, TICKS_PER_SECOND, dtype=np.int64)
    pairs, cost = align(P, R, S, 500 * TICKS_PER_SECOND, TICKS_PER_SECOND // 2)
    assert pairs == [(0, 0), (1, 1), (2, 2), (3, 3)] and cost < 0.01
    est = estimate_offset(P, R, S, TICKS_PER_SECOND // 2)
    assert len(est.pairs) == 4 and 500 * TICKS_PER_SECOND <= est.offset_ticks \
        <= 501 * TICKS_PER_SECOND
    assert estimate_offset(P[:0], R[:0], S, 1) is None


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(3, 40),
       offset=st.floats(-3e10, 3e10, allow_nan=False),
       deleted_share=st.floats(0, 0.3), extras=st.integers(0, 3), subsec=st.booleans())
def test_random_walks_are_matched_exactly(seed, n, offset, deleted_share, extras, subsec):
    """Snapshots > 2 s apart (so a deleted photo leaves no doubt), any offset, up to 30 % of
    the photos deleted and photos taken with the rig off before and after the walk: matched
    exactly, or (a few photos whose gaps another pair of snapshots repeats) refused as
    ambiguous, never matched wrongly."""
    rng = np.random.default_rng(seed)
    snaps = np.cumsum(rng.uniform(2.1, 25, n)) + 60
    walk, idx = walk_with_snapshots(snaps.tolist())
    keep = np.ones(n, bool)
    keep[rng.permutation(n)[:min(int(deleted_share * n), n - 2)]] = False
    photos = [photo_at(f"SAM_{k:04d}.JPG", t, offset, subsec)
              for k, t in enumerate(snaps) if keep[k]]
    for e in range(extras):                     # the ID sheet before, others after the walk
        t = -rng.uniform(30, 200) if e == 0 else snaps[-1] + rng.uniform(30, 200) * e
        photos.append(photo_at(f"EXTRA_{e}.JPG", t, offset, subsec))
    m = match_photos(walk, photos)
    if m.offset_s is None:
        # refused: only for a tie, which must be real: two offsets apart pair as many
        assert any(note.startswith("ambiguous: clock offsets") for note in m.notes)
        dated = sorted(photos, key=lambda p: p.camera_ticks)
        P = np.array([p.camera_ticks for p in dated])
        R = np.array([int(p.time_resolution_s * TICKS_PER_SECOND) for p in dated])
        S = np.sort(walk.records["timestamp"][walk.snapshot_idx].astype(np.int64))
        est = estimate_offset(P, R, S, TICKS_PER_SECOND // 2)
        assert est.runner_up is not None and est.runner_up[1] == len(est.pairs) <= 3
        return
    want = [(idx[k], f"SAM_{k:04d}.JPG") for k in range(n) if keep[k]]
    assert [(r, p.name) for r, p in m.pairs] == want
    assert abs(m.offset_s - offset) < (0.002 if subsec else 1.0)
    assert sorted(m.unmatched_photos) == sorted(f"EXTRA_{e}.JPG" for e in range(extras))
    assert m.unmatched_snapshots == [idx[k] for k in range(n) if not keep[k]]


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(3, 30),
       offset=st.floats(-3e10, 3e10, allow_nan=False))
# seven snapshots within 3.8 s: the deepest overlap sat 0.56 s off and paired 7 of 8
@example(seed=1532581939, n=8, offset=27756855609.306503)
def test_bursts_without_deletions_stay_in_order(seed, n, offset):
    """Snapshots as close as 0.2 s (several photos per EXIF second), none deleted. (Two
    photos against two snapshots are too few to be 95 % sure of: that case is refused,
    test_a_small_folder_that_is_hardly_chance_is_matched_and_a_weak_one_is_not.)"""
    rng = np.random.default_rng(seed)
    snaps = np.cumsum(np.where(rng.random(n) < 0.5, rng.uniform(0.2, 1.0, n),
                               rng.uniform(3, 30, n))) + 10
    walk, idx = walk_with_snapshots(snaps.tolist())
    photos = [photo_at(f"SAM_{k:04d}.JPG", t, offset) for k, t in enumerate(snaps)]
    m = match_photos(walk, photos)
    assert [(r, p.name) for r, p in m.pairs] == [(i, f"SAM_{k:04d}.JPG")
                                                 for k, i in enumerate(idx)]


# --- could it be chance? ------------------------------------------------------------------
def test_chance_alignments_counts_the_ways_a_few_photos_line_up():
    # three photos against twelve snapshots over 90 s, two within 2 s of each other:
    # 3 · 66 ways, each with probability 2q − q² (q = 2/90)
    q = 2 / 90
    assert chance_alignments(3, 12, 2, 2.0, 90.0) == pytest.approx(3 * 66 * (2 * q - q * q))
    # the spread of k even differences within q: k q^(k-1) - (k-1) q^k
    q = 0.1
    assert chance_alignments(4, 4, 4, 10.0, 100.0) == pytest.approx(4 * q**3 - 3 * q**4)
    # every photo matched to its snapshot of a long walk: never chance
    assert chance_alignments(31, 30, 30, 1.0, 600.0) < 1e-40
    # fewer matched of the same sets, or a looser fit, is likelier to be chance
    assert chance_alignments(10, 10, 3, 1.0, 300.0) > chance_alignments(10, 10, 5, 1.0, 300.0)
    assert chance_alignments(5, 5, 3, 2.0, 300.0) > chance_alignments(5, 5, 3, 0.5, 300.0)
    # nothing to align, and a window wider than the walk (every offset fits)
    assert chance_alignments(1, 5, 2, 1.0, 60.0) == 0.0
    assert chance_alignments(2, 2, 2, 100.0, 60.0) == pytest.approx(1.0)
    # huge sets do not overflow
    assert np.isfinite(chance_alignments(5000, 5000, 2500, 1.0, 1e5))


def test_a_few_photos_that_could_be_chance_are_refused_and_the_offset_still_works():
    """Two photos against a walk of twelve snapshots: two photos of any walk would line up
    with two of them somewhere; the estimate is refused, a given offset still pairs."""
    snaps = [5.0, 12.1, 16.9, 30.2, 33.0, 41.7, 55.3, 58.0, 66.4, 79.9, 84.2, 95.0]
    walk, idx = walk_with_snapshots(snaps)
    offset = 3_600.0
    photos = [photo_at("A.JPG", snaps[3], offset), photo_at("B.JPG", snaps[8], offset)]
    m = match_photos(walk, photos)
    assert m.offset_s is None and m.matched == 0
    # (here another pair of snapshots is as far apart, within the tolerance, too)
    assert any(("by chance" in n or "ambiguous" in n) and "give the offset" in n
               for n in m.notes)
    given = match_photos(walk, photos, PhotoOptions(offset_s=offset))
    assert [(r, p.name) for r, p in given.pairs] == [(idx[3], "A.JPG"), (idx[8], "B.JPG")]


def test_two_offsets_that_pair_as_many_photos_are_ambiguous():
    """Snapshots every 7.3 s: two photos 36.5 s apart pair with any two snapshots five
    apart, at seven offsets; the matcher says so rather than choosing one."""
    snaps = [5.0 + 7.3 * k for k in range(12)]
    walk, _ = walk_with_snapshots(snaps)
    photos = [photo_at("A.JPG", snaps[3], 3_600.0), photo_at("B.JPG", snaps[8], 3_600.0)]
    m = match_photos(walk, photos)
    assert m.offset_s is None and m.matched == 0
    assert any(n.startswith("ambiguous: clock offsets") and "give the offset" in n.lower()
               for n in m.notes)


def test_a_small_folder_that_is_hardly_chance_is_matched_and_a_weak_one_is_not():
    """A match carries the probability that it is chance; above 5 % (95 % confidence) it
    is no match, said with that probability, and a given offset still pairs."""
    snaps = [10.0, 23.5, 47.5, 81.0]
    walk, idx = walk_with_snapshots(snaps)
    offset = -12_345.0
    # all four: one way, and three more pairs each within a second over an 86 s walk
    m = match_photos(walk, [photo_at(f"P{k}.JPG", t, offset) for k, t in enumerate(snaps)])
    assert m.matched == 4 and m.chance is not None and m.chance < 0.001
    assert m.to_json()["chance"] == pytest.approx(m.chance, rel=1e-2)
    assert m.to_json()["confidence"] == 0.95
    # two of four: six ways, one more pair within a second (no other gap is 37.5 s)
    two = [photo_at("P0.JPG", snaps[0], offset), photo_at("P2.JPG", snaps[2], offset)]
    m = match_photos(walk, two)
    assert m.matched == 0 and m.offset_s is None and m.chance > 0.05
    assert "of the time" in m.refused and "5% or less" in m.refused
    given = match_photos(walk, two, PhotoOptions(offset_s=offset))
    assert [(r, p.name) for r, p in given.pairs] == [(idx[0], "P0.JPG"), (idx[2], "P2.JPG")]


def test_thousands_of_other_photos_a_minute_apart_leave_the_true_matches(tmp_path):
    """5,000 extra photos, one a minute over three and a half days, with the walk's 30: at
    the true offset only a handful of the extras fall inside the walk, so they cannot make
    the 30 true matches look like chance (they made the matcher refuse all of them)."""
    rng = np.random.default_rng(5)
    snaps = (10.0 + np.cumsum(rng.uniform(3.0, 30.0, 30))).tolist()
    walk, idx = walk_with_snapshots(snaps)
    offset = 86_400.0 * 2
    photos = [photo_at(f"W{k:02d}.JPG", t, offset) for k, t in enumerate(snaps)]
    photos += [photo_at(f"X{k:05d}.JPG", -3 * 86_400.0 + 60.0 * k + 0.37, offset)
               for k in range(5000)]
    m = match_photos(walk, photos)
    assert m.matched == 30 and m.chance < 1e-6
    assert sorted(p.name for _r, p in m.pairs) == [f"W{k:02d}.JPG" for k in range(30)]


def test_the_tolerance_is_in_seconds_on_either_side_of_the_photos_time():
    """A snapshot 0.3 s from where a photo's time puts it (shutter lag, a clock that
    drifted): matched within a 0.5 s tolerance, not within 0.2 s; the photos' times to the
    hundredth (SubSecTime), so only the tolerance decides."""
    offset = 1_000_000.0
    snaps = [3.0, 10.0, 17.0, 24.0, 31.0]
    walk, idx = walk_with_snapshots(snaps)
    photos = [photo_at(f"SAM_{k:04d}.JPG", t + 0.3, offset, subsec=True)
              for k, t in enumerate(snaps, 1)]
    wide = match_photos(walk, photos, PhotoOptions(offset_s=offset, tolerance_s=0.5))
    narrow = match_photos(walk, photos, PhotoOptions(offset_s=offset, tolerance_s=0.2))
    assert [r for r, _p in wide.pairs] == idx
    assert narrow.pairs == []
    # and the photos are kept in the match, in time order, whether paired or not
    assert [p.name for p in narrow.photos] == [p.name for p in photos]


@pytest.mark.parametrize("seconds,want", [
    (0.0, "+0 d 00:00:00.000"),
    (3723.25, "+0 d 01:02:03.250"),
    (-3723.25, "-0 d 01:02:03.250"),
    (86_400 * 400 + 59.25, "+400 d 00:00:59.250 (≈1.1 years)"),
    (86_400 * 364, "+364 d 00:00:00.000"),                           # under a year: no years
])
def test_a_clock_offset_reads_as_days_and_time(seconds, want):
    from sims_core.photos.matching import _span
    assert _span(seconds) == want


@pytest.mark.parametrize("expected,want", [(0.0, "never"), (1e-6, "1 time in 1000001"),   # 1 / (1 - e^-x)
                                           (math.log(2.0), "1 time in 2"),
                                           (math.log(4.0 / 3.0), "1 time in 4"),
                                           (50.0, "1 time in 2")])
def test_the_chance_is_said_as_one_time_in_n(expected, want):
    from sims_core.photos.matching import _one_in
    assert _one_in(expected) == want


def test_one_photo_lines_up_with_any_snapshot_by_chance():
    """k = 1: any photo with any snapshot is an alignment (n_photos x n_snapshots of them);
    k = 0 or more photos than there are: none."""
    assert chance_alignments(3, 12, 1, 0.5, 300.0) == pytest.approx(36.0)
    assert chance_alignments(3, 12, 1, 0.0, 300.0) == 36.0
    assert chance_alignments(3, 12, 0, 0.5, 300.0) == 0.0
    assert chance_alignments(3, 12, 4, 0.5, 300.0) == 0.0
    assert chance_alignments(12, 3, 4, 0.5, 300.0) == 0.0
    # two of three photos with a dozen snapshots: q = 1/600, C(3,2) C(12,2) (2q - q^2)
    q = 0.5 / 300.0
    assert chance_alignments(3, 12, 2, 0.5, 300.0) == pytest.approx(3 * 66 * (2 * q - q * q))
    # a window as wide as the walk: every alignment
    assert chance_alignments(3, 12, 2, 300.0, 300.0) == pytest.approx(3 * 66)


def test_the_match_as_json_has_the_keys_of_spec_4_and_its_figures_to_a_tenth_of_a_ms():
    offset = 1_000_000.0
    snaps = [3.0123456, 10.0123456, 17.0123456, 24.0123456]
    walk, idx = walk_with_snapshots(snaps)
    photos = [photo_at(f"SAM_{k:04d}.JPG", t + 0.3, offset, subsec=True)
              for k, t in enumerate(snaps, 1)]
    m = match_photos(walk, photos, PhotoOptions(offset_s=offset, tolerance_s=0.5))
    js = m.to_json()
    assert set(js) == {"offset_s", "matched", "unmatched_photos", "unmatched_snapshots",
                       "method", "residual_s", "problems", "notes", "tolerance_s", "chance",
                       "confidence", "offset_range_s", "pairs"}
    assert js["tolerance_s"] == 0.5 and js["matched"] == 4
    assert [set(p) for p in js["pairs"]] == [{"record", "file", "residual_s"}] * 4
    assert [p["record"] for p in js["pairs"]] == idx
    assert [p["file"] for p in js["pairs"]] == [p.name for p in photos]
    for p, e in zip(js["pairs"], m.residuals):
        assert p["residual_s"] == round(e, 4) and p["residual_s"] != round(e, 5)
    assert js["residual_s"] == round(m.residual_s, 4) != round(m.residual_s, 5)
    assert js["offset_range_s"] is None                 # a given offset has no range
    est = match_photos(walk, photos, PhotoOptions(tolerance_s=0.5)).to_json()
    lo, hi = est["offset_range_s"]
    assert lo < offset + 0.3 < hi and lo == round(lo, 4) and hi == round(hi, 4)
    assert est["method"] == "estimated" and js["method"] == "manual"
