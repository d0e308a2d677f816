"""The walk-log decoder: the thesis's bytes, damage of every kind, streaming equals whole."""
import hashlib
import json
import os
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from sims_core.errors import SimsError
from sims_core.formats import csvexport
from sims_core.formats.walklog import (RECORD_SIZE, TICKS_PER_SECOND, StreamDecoder, decode_bytes,
                                       decode_file, encode_records)
from sims_core.formats.walklog_scan import SHARED_TIMESTAMP
from tests.conftest import ROOT, make_records

# Thesis Appendix D, "FD Sensors.9.dat": four whole records and 40 bytes of a fifth.
APPENDIX_D_HEX = """
6C 73 7C 0F 34 8B A5 01 66 66 CB 42 00 00 90 C0 00 00 B0 40 56 00 66 66 2E 43 45 01 00 03 FF 02
01 00 00 00 D8 4C 4E BF 99 0F E5 BD 0A D7 A3 3B 43 46 D2 BE 7D 46 C8 3D 87 09 C8 BC D6 85 7A BF
AB AB 20 59 90 0F 34 8B A5 01 00 00 99 42 33 33 13 40 33 33 B3 BF 56 00 00 00 2C 43 44 01 FE 02
01 03 01 00 00 00 D8 4C 4E BF 54 11 E2 BD EE C1 99 3B AF FF D1 BE 96 53 DB 3D 2F E3 22 BD DC 11
77 BF AB AB 14 93 A6 0F 34 8B A5 01 33 33 97 42 CD CC 8C 40 66 66 A6 3F 56 00 CD 4C 2D 43 44 01
03 03 F4 02 01 00 00 00 D8 4C 4E BF A6 B2 E2 BD D2 AC 8F 3B 98 6E D2 BE 48 E6 E3 3D 8A 4F 06 BD
D1 2B 78 BF AB AB FB 80 AA 0F 34 8B A5 01 66 66 9F 42 66 66 46 40 CD CC 8C 3F 56 00 CD 4C 2D 43
44 01 04 03 FC 02 01 00 00 00 D8 4C 4E BF A6 B2 E2 BD D2 AC 8F 3B 98 6E D2 BE 48 E6 E3 3D 8A 4F
06 BD D1 2B 78 BF AB AB EC 48 AE 0F 34 8B A5 01 66 66 9F 42 66 66 46 40 CD CC 8C 3F 56 00 CD CC
2C 43 44 01 FC 02 FB 02 01 00 00 00 02 0F 61 BF
"""
APPENDIX_D = bytes.fromhex(" ".join(APPENDIX_D_HEX.split()))
APPENDIX_D_ROWS = [
    "0,101.7,-4.5,5.5,86,174.4,35,768,767,1,0,-0.80586,-0.1118462,0.005,-0.4106923,0.0977907,-0.02441861,-0.9786047",
    "130,76.5,2.3,-1.4,86,172,36,766,769,1,0,-0.80586,-0.1103846,0.004692308,-0.4101538,0.107093,-0.03976744,-0.9651163",
    "276,75.6,4.4,1.3,86,173.3,36,771,756,1,0,-0.80586,-0.1106923,0.004384615,-0.411,0.1112791,-0.0327907,-0.9694186",
    "301,79.7,3.1,1.1,86,173.3,36,772,764,1,0,-0.80586,-0.1106923,0.004384615,-0.411,0.1112791,-0.0327907,-0.9694186",
]


def test_appendix_d_bytes_decode_to_the_thesis_csv_rows():
    r = decode_bytes(APPENDIX_D)
    assert len(r.records) == 4
    assert r.partial_bytes == 40 and r.skipped_bytes == 0 and r.gaps == []
    lines = csvexport.format_csv(r.records).splitlines()
    assert lines[0].split(",") == csvexport.COLUMNS and len(csvexport.COLUMNS) == 18
    assert lines[1:] == APPENDIX_D_ROWS


def test_csv_round_trip(records):
    text = csvexport.format_csv(records)
    path = os.path.join(os.environ.get("TMPDIR", "/tmp"), f"rt-{os.getpid()}.csv")
    with open(path, "w") as f:
        f.write(text)
    try:
        back = csvexport.read_csv(path)
    finally:
        os.unlink(path)
    assert csvexport.format_csv(back) == text


def test_clean_log_is_a_zero_copy_view(log_bytes, records):
    r = decode_bytes(np.frombuffer(log_bytes, dtype=np.uint8))
    assert len(r.records) == len(records)
    assert r.records.base is not None  # a view over the buffer, not a copy
    np.testing.assert_array_equal(r.records, records)


@pytest.mark.parametrize("cut", range(0, 5 * RECORD_SIZE + 1))
def test_truncated_at_every_length_keeps_every_whole_record(cut):
    data = encode_records(make_records(5, seed=1))[:cut]
    r = decode_bytes(data)
    assert len(r.records) == cut // RECORD_SIZE
    assert r.partial_bytes == cut % RECORD_SIZE
    assert r.skipped_bytes == 0


def test_a_pause_is_kept_and_one_bad_timestamp_is_dropped():
    recs = make_records(60, seed=2)
    recs["timestamp"][30:] += 600 * TICKS_PER_SECOND  # ten-minute pause of the rig
    recs["timestamp"][45] += 3 * 3600 * TICKS_PER_SECOND  # one damaged timestamp
    r = decode_bytes(encode_records(recs))
    assert len(r.records) == 59
    assert r.gaps == [(45 * RECORD_SIZE, RECORD_SIZE)]
    assert 45 * RECORD_SIZE not in r.offsets.tolist()


def test_a_bad_first_timestamp_does_not_take_the_log_down():
    recs = make_records(40, seed=3)
    recs["timestamp"][0] -= 10**15
    r = decode_bytes(encode_records(recs))
    assert len(r.records) == 39 and r.gaps == [(0, RECORD_SIZE)]


def test_garbage_between_records_is_reported_where_it_is():
    recs = make_records(20, seed=4)
    data = encode_records(recs)
    garbage = bytes(range(37)) + b"\xab\xab" + bytes(30)
    damaged = data[: 7 * RECORD_SIZE] + garbage + data[7 * RECORD_SIZE:]
    r = decode_bytes(damaged)
    assert len(r.records) == 20
    assert r.gaps == [(7 * RECORD_SIZE, len(garbage))]


@pytest.mark.parametrize("name,data,words", [
    ("empty", b"", "empty"),
    ("zeros", bytes(5000), "zero bytes"),
    ("random", np.random.default_rng(0).integers(0, 256, 20000, dtype=np.uint8).tobytes(), "not a walk log"),
    ("jpeg", b"\xff\xd8\xff\xe0" + bytes(3000), "JPEG"),
    ("short", b"\xab" * 10, "too short"),
])
def test_not_a_log_gives_one_clear_line(tmp_path, name, data, words):
    path = tmp_path / f"{name}.dat"
    path.write_bytes(data)
    with pytest.raises(SimsError) as e:
        decode_file(path)
    msg = str(e.value)
    assert str(path) in msg and words in msg and "\n" not in msg


def test_missing_file_is_named(tmp_path):
    with pytest.raises(SimsError, match="cannot read"):
        decode_file(tmp_path / "nope.dat")


# --- damage, at random ---------------------------------------------------------------------

def damage(data: bytes, ops):
    """Apply (kind, position, payload) edits; return the bytes, each byte's original index
    (-1 where inserted) and whether it was changed in place."""
    buf = bytearray(data)
    origin = list(range(len(data)))
    changed = [False] * len(data)
    for kind, pos, payload in ops:
        pos = min(pos, len(buf))
        if kind == "insert":
            buf[pos:pos] = payload
            origin[pos:pos] = [-1] * len(payload)
            changed[pos:pos] = [True] * len(payload)
        elif kind == "delete":
            del buf[pos: pos + len(payload)]
            del origin[pos: pos + len(payload)]
            del changed[pos: pos + len(payload)]
        elif kind == "flip" and pos < len(buf):
            buf[pos] ^= payload[0] or 1
            changed[pos] = True
    return bytes(buf), np.array(origin, dtype=np.int64), np.array(changed)


ops_strategy = st.lists(
    st.tuples(st.sampled_from(["insert", "delete", "flip"]), st.integers(0, 40 * RECORD_SIZE),
              st.binary(min_size=1, max_size=90)),
    min_size=1, max_size=6)


def intact_starts(origin, changed, n_records):
    """Offsets in the damaged buffer of every original record that survived untouched."""
    found = {}
    for j in np.flatnonzero((origin >= 0) & (origin % RECORD_SIZE == 0)):
        o = origin[j]
        seg = origin[j: j + RECORD_SIZE]
        if (o // RECORD_SIZE < n_records and len(seg) == RECORD_SIZE
                and np.array_equal(seg, np.arange(o, o + RECORD_SIZE))
                and not changed[j: j + RECORD_SIZE].any()):
            found[o // RECORD_SIZE] = int(j)
    return found


def assert_genuine(seg):
    """A decoded block must sit where an original record was: most of its bytes at their own
    places in one original record. (An edit that keeps every field plausible and the marker
    in place, such as a flip or a few bytes swapped for others, no decoder can see.)"""
    idx = np.flatnonzero(seg >= 0)
    assert len(idx) > RECORD_SIZE // 2, "a record made mostly of inserted bytes"
    if seg[0] >= 0 and seg[0] % RECORD_SIZE == 0 and seg[-1] < seg[0] + RECORD_SIZE + 8:
        return  # starts where a record started and lost bytes inside (a marker survived)
    starts, counts = np.unique(seg[idx] - idx, return_counts=True)
    start = starts[np.argmax(counts)]
    assert start % RECORD_SIZE == 0, "a record decoded from a shifted block"
    assert counts.max() > RECORD_SIZE // 2


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(ops=ops_strategy, seed=st.integers(0, 2**16))
# cases a longer search once found: a record losing its first byte, one gaining a byte
# in its timestamp, a genuine record between two broken ones whose timestamps are garbled
@example(ops=[("delete", 462, b"\x00")], seed=0)
@example(ops=[("insert", 69, b"\x00")], seed=0)
@example(ops=[("insert", 528, bytes(17)), ("delete", 528, bytes(2)), ("delete", 528, bytes(16)),
              ("delete", 528, bytes(16))], seed=771)
@example(ops=[("delete", 334, b"\x00"), ("delete", 264, bytes(3)), ("insert", 462, b"\x00")],
         seed=0)
@example(ops=[("delete", 228, b"\x00")], seed=1480)
def test_random_damage_keeps_every_intact_record_and_invents_none(ops, seed):
    recs = make_records(40, seed=seed)
    data, origin, changed = damage(encode_records(recs), ops)
    r = decode_bytes(data)
    intact = intact_starts(origin, changed, len(recs))
    got = dict(zip(r.offsets.tolist(), range(len(r.records))))
    decoded = r.offsets.tolist()
    for idx, off in intact.items():
        if off not in got:
            # the one loss no decoder can avoid: the record before lost a byte late in its
            # block and this record's first byte is AB, so the broken block ends in a marker
            # and overlaps this one by at most a timestamp's width: the two readings of
            # those bytes are equally plausible, and the earlier block is kept
            assert any(0 < d + RECORD_SIZE - off <= SHARED_TIMESTAMP for d in decoded), \
                f"intact record {idx} at {off} lost"
            continue
        assert r.records[got[off]].tobytes() == recs[idx].tobytes()
    for off in r.offsets.tolist():  # nothing decoded from a shifted or made-up block
        assert_genuine(origin[off: off + RECORD_SIZE])
    covered = len(r.records) * RECORD_SIZE + r.skipped_bytes + r.partial_bytes
    assert covered == len(data)  # every byte is in a record, a gap or the partial tail


@settings(max_examples=150, deadline=None)
@given(ops=st.one_of(st.just([]), ops_strategy), seed=st.integers(0, 2**16),
       chunks=st.lists(st.integers(1, 400), min_size=1, max_size=30))
def test_chunked_decoding_equals_whole(ops, seed, chunks):
    data, _, _ = damage(encode_records(make_records(40, seed=seed)), ops)
    whole = decode_bytes(data)
    s = StreamDecoder()
    got, i, c = [], 0, 0
    while i < len(data):
        size = chunks[c % len(chunks)]
        got.append(s.feed(data[i: i + size]))
        i += size
        c += 1
    got.append(s.finish())
    streamed = np.concatenate(got)
    assert streamed.tobytes() == whole.records.tobytes()
    res = s.result()
    assert res.summary() == whole.summary()
    assert res.offsets.tolist() == whole.offsets.tolist()


def test_pure_python_decoder_gives_identical_results(tmp_path):
    recs = make_records(200, seed=11)
    data, _, _ = damage(encode_records(recs), [("insert", 700, b"\x01\xab\xab" * 9),
                                            ("delete", 3000, b"12345"),
                                            ("flip", 5000, b"\x80"), ("insert", 9000, bytes(70))])
    path = tmp_path / "d.dat"
    path.write_bytes(data)
    from sims_core import _jit
    if _jit.HAVE_JIT:
        assert _jit.activate()  # compiled here, plain Python in the child
    r = decode_file(path)
    script = ("import hashlib,json,sys; from sims_core.formats.walklog import decode_file;"
              "from sims_core import _jit; r=decode_file(sys.argv[1]);"
              "print(json.dumps([_jit.HAVE_JIT, r.summary(), hashlib.sha256(r.records.tobytes()).hexdigest()]))")
    env = dict(os.environ, SIMS_NO_JIT="1")
    out = subprocess.run([sys.executable, "-c", script, str(path)], env=env, cwd=ROOT,
                         capture_output=True, text=True, check=True).stdout
    have_jit, summary, digest = json.loads(out)
    assert have_jit is False
    assert summary == json.loads(json.dumps(r.summary()))
    assert digest == hashlib.sha256(r.records.tobytes()).hexdigest()


def test_a_sparse_log_keeps_every_record():
    """Snapshot-only recordings hold records seconds apart: all in order, all kept."""
    recs = make_records(16, seed=12, period_s=8.0)
    r = decode_bytes(encode_records(recs))
    assert len(r.records) == 16 and r.gaps == []


def test_a_broken_block_between_genuine_ones_is_dropped_by_time():
    recs = make_records(30, seed=13)
    recs["timestamp"][10] += 40 * 3600 * TICKS_PER_SECOND  # every other field plausible
    recs["timestamp"][11] -= 30 * TICKS_PER_SECOND
    r = decode_bytes(encode_records(recs))
    assert r.offsets.tolist() == [i * RECORD_SIZE for i in range(30) if i not in (10, 11)]


@pytest.mark.parametrize("chunk,splice", [(1000, None), (4096, None), (66 * 50, None),
                                          (1000, 0), (4096, 200), (2000, 66 * 40)])
def test_reading_in_a_second_thread_gives_the_same_records(tmp_path, monkeypatch, chunk,
                                                          splice):
    """decode_file scans each chunk while the next is read, the two halves of the file in
    two threads; the result must not depend on where chunks end or where halves meet
    (splice 0: they cannot meet, and the first scan finishes alone)."""
    from sims_core.formats import walklog_file as walklog
    recs = make_records(3000, seed=21)
    data, _, _ = damage(encode_records(recs), [("insert", 5000, b"\xab\xab" * 20),
                                               ("delete", 70000, bytes(7)),
                                               ("insert", 99000, bytes(30)),
                                               ("flip", 120000, b"\x40"),
                                               ("insert", 150001, bytes(130))])
    path = tmp_path / "big.dat"
    path.write_bytes(data)
    monkeypatch.setattr(walklog, "READ_CHUNK", chunk)
    if splice is not None:
        monkeypatch.setattr(walklog, "SPLICE_BYTES", splice)
    threaded = decode_file(path)
    whole = decode_bytes(data)
    assert threaded.summary() == whole.summary()
    assert threaded.records.tobytes() == whole.records.tobytes()
    assert threaded.offsets.tolist() == whole.offsets.tolist()


# --- the clean case without the scanner -----------------------------------------------------

def _same(a, b):
    assert a.summary() == b.summary()
    assert a.runs.tolist() == b.runs.tolist()
    assert a.records.tobytes() == b.records.tobytes()


@pytest.mark.parametrize("seed", range(6))
def test_clean_case_equals_the_scanner(seed):
    """Clean logs of any length and tail, with pauses, clock jitter and single bad stamps
    that are still plausible: the vectorised clean case gives the scanner's result."""
    from sims_core.formats.walklog_scan import clean_exceptions, scan_bytes
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 400))
    recs = make_records(n, seed=seed)
    if n > 10:
        recs["timestamp"][n // 2:] += int(rng.integers(6, 90)) * TICKS_PER_SECOND  # a pause
        j = int(rng.integers(1, n - 1))
        recs["timestamp"][j] += int(rng.integers(-3, 4)) * 10 * TICKS_PER_SECOND  # one stray
    data = encode_records(recs) + bytes(rng.integers(0, 256, int(rng.integers(0, 66)),
                                               dtype=np.uint8))
    buf = np.frombuffer(data, np.uint8)
    assert clean_exceptions(buf) is not None
    _same(decode_bytes(data), scan_bytes(buf))


def test_clean_case_declines_every_implausible_field():
    from sims_core.formats.walklog_scan import clean_exceptions, scan_bytes
    recs = make_records(50, seed=3)
    for field, value in (("camera_yaw", 361.0), ("camera_pitch", np.nan), ("camera_roll", -181),
                         ("sonar_range", 1024), ("compass_heading", np.inf),
                         ("left_leg_gyro", 1024), ("right_leg_gyro", 4000), ("category", 16),
                         ("gyro_rate", 2001.0), ("mag_y", 17.0), ("acc_z", -np.inf),
                         ("timestamp", -5)):
        bad = recs.copy()
        bad[field][20] = value
        buf = np.frombuffer(encode_records(bad), np.uint8)
        assert clean_exceptions(buf) is None, field
        _same(decode_bytes(buf), scan_bytes(buf))
    data = bytearray(encode_records(recs))
    data[66 * 7 + 65] = 0  # a broken marker
    assert clean_exceptions(np.frombuffer(bytes(data), np.uint8)) is None


def test_repeated_records_are_those_a_duplicated_block_brought_back_byte_for_byte():
    from sims_core.formats.records import repeated_mask
    from sims_core.sim.synthetic import random_records
    r = random_records(300, np.random.default_rng(5))
    assert not repeated_mask(r).any()                       # time always advances
    dup = np.concatenate((r[:200], r[100:150], r[200:]))    # 50 records again, byte for byte
    assert np.flatnonzero(repeated_mask(dup)).tolist() == list(range(200, 250))
    stall = r.copy()
    stall["timestamp"][10] = stall["timestamp"][9]          # the clock stands still once
    assert not repeated_mask(stall).any()                   # other bytes differ: kept
    back = r.copy()
    back["timestamp"][20] = back["timestamp"][5]            # a damaged stamp, earlier
    assert not repeated_mask(back).any()
    same = np.concatenate((r[:10], r[9:10], r[10:]))        # one record twice in a row
    assert np.flatnonzero(repeated_mask(same)).tolist() == [10]


# --- the scan's word that time advanced: the look for repeated stretches skipped -----------

def _repeat_cases():
    from sims_core.sim.synthetic import random_records
    r = random_records(3000, np.random.default_rng(8))
    stall = r.copy()
    stall["timestamp"][1800] = stall["timestamp"][1799]      # the clock stands still once
    return {"clean": (r, True),
            "a block again, in the second half": (np.concatenate((r[:2000], r[1900:1950],
                                                                  r[2000:])), False),
            "a block again, in the first half": (np.concatenate((r[:400], r[300:350],
                                                                 r[400:])), False),
            "one record twice": (np.concatenate((r[:2500], r[2499:2500], r[2500:])), False),
            "the clock standing still": (stall, False)}


@pytest.mark.parametrize("case", list(_repeat_cases()))
@pytest.mark.parametrize("splice", [None, 0])
def test_the_scan_says_whether_time_advanced_throughout(tmp_path, monkeypatch, case, splice):
    """`advancing` is True only where every record's time is later than the one before's:
    then `without_repeats` skips its look, and must lose nothing by it. Read in two threads
    whose halves meet (or, splice 0, cannot), and by the scanner alone."""
    from sims_core.formats import walklog_file
    from sims_core.formats.records import repeated_mask
    from sims_core.formats.walklog_scan import scan_bytes, without_repeats
    recs, advancing = _repeat_cases()[case]
    data = encode_records(recs)
    path = tmp_path / "walk.dat"
    path.write_bytes(data)
    monkeypatch.setattr(walklog_file, "READ_CHUNK", 66 * 300)
    if splice is not None:
        monkeypatch.setattr(walklog_file, "SPLICE_BYTES", splice)
    for result in (decode_file(path), scan_bytes(np.frombuffer(data, np.uint8))):
        assert result.advancing is advancing
        assert len(result.records) == len(recs)
        kept, notes = without_repeats(result)
        dup = repeated_mask(recs)
        assert len(kept.records) == len(recs) - int(dup.sum())
        assert bool(notes) == bool(dup.any())
    if case.startswith("a block"):
        assert dup.sum() == 50


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 2**32 - 1))
def test_a_log_said_to_advance_never_holds_a_repeat(seed):
    """Random damage, duplicated blocks and clock stalls: wherever the scan says time
    advanced, the full look would have found nothing either."""
    from sims_core.formats.records import repeated_mask
    from sims_core.formats.walklog_scan import scan_bytes
    from sims_core.sim.synthetic import random_records
    rng = np.random.default_rng(seed)
    r = random_records(int(rng.integers(20, 400)), rng)
    if rng.random() < 0.4:
        a = int(rng.integers(0, len(r) - 5))
        r = np.concatenate((r[:a + 5], r[a:a + int(rng.integers(1, 5))], r[a + 5:]))
    if rng.random() < 0.3:
        k = int(rng.integers(1, len(r)))
        r["timestamp"][k] = r["timestamp"][k - 1]
    data = bytearray(encode_records(r))
    for _ in range(int(rng.integers(0, 4))):
        data[int(rng.integers(0, len(data)))] = int(rng.integers(0, 256))
    result = scan_bytes(np.frombuffer(bytes(data), np.uint8))
    if result.advancing:
        assert np.all(np.diff(result.records["timestamp"]) > 0)
        assert not repeated_mask(result.records).any()
