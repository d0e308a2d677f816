"""The edges a small deliberate bug would move unnoticed (issue 28): each test here fails
with the mutant named and passes without it."""
import os
import struct

import numpy as np
import pytest

from sims_core.formats.records import RECORD_SIZE
from sims_core.formats.walklog import decode_bytes, encode_records
from tests.conftest import SAMPLE, make_records


def test_a_stray_marker_in_the_next_record_does_not_steal_its_place():
    """Record 7 loses its last 10 bytes; record 8's camera yaw has AB AB as its low bytes,
    so 66 bytes after record 7's start sits a stray end marker. The rival-block search
    finds record 8 where it truly starts and keeps it intact (without the search, the
    damaged record 7 takes the stray marker and record 8 is lost)."""
    rec = make_records(20, seed=3)
    yaw = struct.unpack("<f", b"\xab\xab" + struct.pack("<f", 100.0)[2:])[0]
    rec["camera_yaw"][8] = yaw
    data = bytearray(encode_records(rec))
    assert data[8 * RECORD_SIZE + 8:8 * RECORD_SIZE + 10] == b"\xab\xab"
    cut = 8 * RECORD_SIZE - 10
    damaged = bytes(data[:cut] + data[8 * RECORD_SIZE:])
    # the stray marker lies where record 7's own marker would be
    assert damaged[7 * RECORD_SIZE + 64:7 * RECORD_SIZE + 66] == b"\xab\xab"
    got = decode_bytes(damaged).records
    stamps = got["timestamp"].tolist()
    assert int(rec["timestamp"][8]) in stamps
    k = stamps.index(int(rec["timestamp"][8]))
    for f in rec.dtype.names:
        np.testing.assert_array_equal(got[f][k], rec[f][8], err_msg=f)
    assert int(rec["timestamp"][7]) not in stamps            # the cut record is dropped
    assert len(got) == 19


@pytest.mark.parametrize("d,want", [(179.5, 179.5), (180.0, -180.0), (-180.0, -180.0),
                                    (-180.5, 179.5), (539.9, 179.9), (-0.25, -0.25),
                                    (359.75, -0.25)])
def test_the_scalar_wrap_keeps_its_edges(d, want):
    """wrap180_scalar (the kernels' form) puts angles in [-180, 180) exactly as the array
    form does: 180 → -180, 179.5 stays."""
    from sims_core.processing.heading.compass import wrap180, wrap180_scalar
    assert wrap180_scalar(d) == pytest.approx(want, abs=1e-9)
    assert float(wrap180(np.array([d]))[0]) == pytest.approx(want, abs=1e-9)


def test_a_photo_tolerance_of_zero_still_matches_a_photo_within_its_second():
    """photo_tolerance_s = 0 is allowed: a snapshot that falls within a photo's own EXIF
    second (its resolution) still matches it; only beyond that second the tolerance
    counts."""
    from sims_core.photos.exif import PhotoOptions, scan_folder
    from sims_core.photos.matching import match_photos
    from sims_core.processing.walk import Walk
    walk = Walk.load(SAMPLE)
    photos, _ = scan_folder(os.path.join(SAMPLE, "photos"), PhotoOptions())
    est = match_photos(walk, photos, PhotoOptions())
    assert est.matched == 30
    exact = match_photos(walk, photos, PhotoOptions(offset_s=est.offset_s, tolerance_s=0.0))
    assert 0 < exact.matched <= 30             # (strictly within 0 s: none would match)


def test_the_step_threshold_means_strictly_above_and_rearm_strictly_below():
    """A swing that reaches the threshold exactly is no step; one a hair above is; the
    detector re-arms only strictly below the re-arm level: the kernel and the whole
    detector agree."""
    from sims_core.processing.steps import _threshold, detect_steps
    from sims_core.processing.walk import Walk
    from sims_core.settings import preset
    x = np.array([0, 10.0, 0, 10.000001, 4.0, 11.0, 3.9, 11.0])
    out = np.empty(len(x), dtype=np.int64)
    k, _ = _threshold(x, 10.0, 4.0, True, out)
    assert out[:k].tolist() == [3, 7]           # 10 is not above 10; 4 does not re-arm
    # the same through the detector, on leg gyro counts (rest 0)
    rec = make_records(400, seed=1)
    rec["left_leg_gyro"] = 0
    rec["right_leg_gyro"] = 0
    for i, v in ((50, 100), (100, 101), (150, 100), (200, 101)):
        rec["left_leg_gyro"][i] = v
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        p = os.path.join(d, "walk.dat")
        open(p, "wb").write(encode_records(rec))
        walk = Walk.load(p)
    s = preset("thesis").replace(leg_rest=0.0, leg_threshold=100.0, leg_rearm=50.0,
                                 min_step_interval_s=0.0)
    st = detect_steps(walk, s)
    assert st.idx.tolist() == [100, 200]
