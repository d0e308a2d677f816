"""The walk model: one object whichever input it came from."""
import numpy as np
import pytest

from sims_core.errors import SimsError
from sims_core.formats import csvexport
from sims_core.formats.walklog import StreamDecoder, TICKS_PER_SECOND, encode_records
from sims_core.processing.walk import PAUSE_S, Walk
from tests.conftest import make_records


def test_dat_csv_and_stream_give_the_same_walk(tmp_path):
    recs = make_records(500, seed=5)
    data = encode_records(recs)
    (tmp_path / "w.dat").write_bytes(data)
    a = Walk.load(tmp_path / "w.dat")
    csvexport.write_csv(a.records, tmp_path / "w.csv")
    b = Walk.load(tmp_path / "w.csv")   # chosen by content
    s = StreamDecoder()
    for i in range(0, len(data), 1000):
        s.feed(data[i:i + 1000])
    s.finish()
    c = Walk.from_stream(s)
    assert a.kind == "log" and b.kind == "csv" and c.kind == "live"
    assert len(a) == len(b) == len(c) == 500
    np.testing.assert_array_equal(a.snapshot_idx, np.flatnonzero(recs["snapshot"][:, 0]))
    np.testing.assert_array_equal(b.snapshot_idx, a.snapshot_idx)
    np.testing.assert_allclose(b.t_s, a.t_s, atol=1e-3)   # CSV keeps milliseconds
    np.testing.assert_array_equal(c.t_s, a.t_s)
    np.testing.assert_array_equal(a.gyro_heading, np.mod(-recs["gyro_angle_raw"].astype(int), 360))
    np.testing.assert_allclose(b.field("compass_heading"), a.field("compass_heading"), rtol=1e-6)


def test_time_never_runs_backwards_and_pauses_are_found():
    recs = make_records(100, seed=6)
    recs["timestamp"][50:] += 120 * TICKS_PER_SECOND   # a two-minute pause
    recs["timestamp"][70] = recs["timestamp"][69] - TICKS_PER_SECOND // 2  # clock stepped back
    w = Walk(recs)
    assert (np.diff(w.t_s) >= 0).all()
    assert w.pauses.tolist() == [50]
    assert w.dt_s[50] == 0 and w.dt_s[0] == 0 and (w.dt_s <= PAUSE_S).all()
    assert w.duration_s > 120


def test_damage_is_reported_in_notes(tmp_path):
    data = encode_records(make_records(50, seed=8))
    (tmp_path / "d.dat").write_bytes(data[:1000] + b"junk!" + data[1000:-20])
    w = Walk.load(tmp_path / "d.dat")
    text = " ".join(w.notes)
    assert "skipped" in text and "incomplete" in text and str(tmp_path / "d.dat") in text
    assert w.summary()["gaps"] == 1 and w.summary()["partial_bytes"] == 46


def test_a_folder_loads_its_walk_dat(tmp_path):
    (tmp_path / "walk.dat").write_bytes(encode_records(make_records(10)))
    assert len(Walk.load(tmp_path)) == 10
    with pytest.raises(SimsError, match="no walk.dat"):
        Walk.load(tmp_path / "..")


def test_a_corrupt_csv_names_the_file_and_line(tmp_path):
    p = tmp_path / "bad.csv"
    p.write_text(",".join(csvexport.COLUMNS) + "\n" + ",".join(["1"] * 18) + "\n" + "1,2,x\n")
    with pytest.raises(SimsError, match="bad.csv"):
        Walk.load(p)


def test_snapshot_csv_loads_as_a_walk_of_snapshots(tmp_path):
    from tests.conftest import ROOT
    import os
    w = Walk.load(os.path.join(ROOT, "tests", "data", "appendix_a.csv"))
    assert w.kind == "snapshots" and len(w) == 16 and len(w.snapshot_idx) == 16
    assert w.t_s[-1] == pytest.approx(125.0)   # 1:42:05 to 1:44:10
