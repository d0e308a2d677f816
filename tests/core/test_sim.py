"""The rig simulator: its log, photos, reference and truth must hold what the thesis describes."""
from __future__ import annotations

import argparse
import datetime as dt
import json
import os

import numpy as np
import piexif
import pytest
from PIL import Image

from sims_core.errors import SimsError
from sims_core.formats.walklog import RECORD_SIZE, TICKS_PER_SECOND, decode_bytes
from sims_core.sim import SimOptions, add_arguments, options_from_args, run, simulate
from sims_core.sim.common import APPENDIX_D_START_TICKS, angle_of_view, body_axes, rng_for
from sims_core.sim.route import make_route
from sims_core.sim.scene import build_scene, render_view, view_directions
from sims_core.sim.sensors import tilt_compensated_heading

REST = 765
LEG_THRESHOLD = 110


# --- fixtures -----------------------------------------------------------------------------

@pytest.fixture(scope="module")
def walk(tmp_path_factory):
    """Two laps of the table with photos (default size), decoded."""
    out = tmp_path_factory.mktemp("walk")
    summary = simulate(out, SimOptions(seed=7, laps=2))
    return _load(out, summary)


@pytest.fixture(scope="module")
def walk3(tmp_path_factory):
    """Three laps, no photos: enough corners and steps for statistics."""
    out = tmp_path_factory.mktemp("walk3")
    summary = simulate(out, SimOptions(seed=11, laps=3, photos=False))
    return _load(out, summary)


def _load(out, summary):
    data = (out / "walk.dat").read_bytes()
    res = decode_bytes(data)
    truth = json.loads((out / "truth.json").read_text())
    rec = res.records
    t = (rec["timestamp"] - rec["timestamp"][0]) / TICKS_PER_SECOND
    return {"dir": out, "summary": summary, "data": data, "res": res, "rec": rec, "t": t,
            "truth": truth}


def _crossings(x, threshold):
    """Rising crossings of a threshold, re-arming when the signal falls back below it."""
    above = np.asarray(x) > threshold
    return int(np.count_nonzero(above[1:] & ~above[:-1]) + above[0])


def _true_heading(w):
    path = w["truth"]["path"]
    unwrapped = np.degrees(np.unwrap(np.radians(path["heading"])))
    return np.interp(w["t"], path["t_s"], unwrapped)


def _wrap180(a):
    return (np.asarray(a) + 180.0) % 360.0 - 180.0


def _mask(t, intervals, trim=0.0):
    m = np.zeros(len(t), dtype=bool)
    for a, b in intervals:
        m |= (t > a + trim) & (t < b - trim)
    return m


# --- the log ------------------------------------------------------------------------------

def test_log_decodes_every_record_without_gaps(walk):
    res, truth = walk["res"], walk["truth"]
    assert res.gaps == [] and res.partial_bytes == 0
    assert len(res.records) == truth["records"] == walk["summary"]["records"]
    assert len(walk["data"]) == RECORD_SIZE * truth["records"]
    assert np.all(np.diff(res.records["timestamp"]) > 0)
    first = res.records["timestamp"][0]
    assert first == APPENDIX_D_START_TICKS == truth["rig_clock"]["start_ticks"]
    assert truth["rig_clock"]["start"].startswith("0377-01-01T01:01:30")


def test_sampling_is_about_30_hz_with_garbage_collection_pauses(walk3):
    dt_ = np.diff(walk3["t"])
    assert 0.030 < np.median(dt_) < 0.036
    slow = dt_ >= 0.150
    assert slow.sum() >= 10
    # the slow intervals fall in the garbage-collection pauses recorded in truth
    pauses = walk3["truth"]["sampling"]["gc_pauses"]
    assert len(pauses) >= 5
    mid = (walk3["t"][1:] + walk3["t"][:-1]) / 2
    in_pause = _mask(mid, [(a - 0.3, b + 0.3) for a, b in pauses])
    assert np.all(in_pause[slow])
    assert 0.5 <= min(b - a for a, b in pauses) and max(b - a for a, b in pauses) <= 1.0


def test_leg_gyro_peaks_clear_the_threshold_and_count_the_steps(walk3):
    rec, t, steps = walk3["rec"], walk3["t"], walk3["truth"]["steps"]
    left, right = rec["left_leg_gyro"].astype(int), rec["right_leg_gyro"].astype(int)
    standing = _mask(t, [(s["begin_s"], s["end_s"]) for s in walk3["truth"]["stops"]], 0.7)
    assert abs(np.median(left[standing]) - REST) <= 3
    assert abs(np.median(right[standing]) - REST) <= 3
    assert np.percentile(np.abs(left[standing] - REST), 95) <= 8
    peaks = []
    for s in steps:
        sig = left if s["leg"] == "L" else right
        other = right if s["leg"] == "L" else left
        w = (t > s["t_s"] - 0.6) & (t < s["t_s"] + 0.05)
        peaks.append(sig[w].max() - REST)
        mid = (t > s["t_s"] - 0.35) & (t < s["t_s"] + 0.05)
        assert other[mid].max() - REST < 60        # the stance leg does not swing
    peaks = np.array(peaks)
    assert np.mean(peaks > LEG_THRESHOLD) >= 0.95
    assert np.median(peaks) > 140 and peaks.max() < 260
    found = (_crossings(left, REST + LEG_THRESHOLD) + _crossings(right, REST + LEG_THRESHOLD))
    assert abs(found - len(steps)) <= 2
    # strides correlate with swing (Eq. 6.38)
    stride = np.array([s["stride"] for s in steps])
    swing = np.array([s["swing_counts"] for s in steps])
    assert np.corrcoef(stride, swing)[0, 1] > 0.45
    assert 0.55 <= np.percentile(stride, 90) <= 0.75


def test_accelerometer_rest_and_step_impacts(walk3):
    rec, t, steps = walk3["rec"], walk3["t"], walk3["truth"]["steps"]
    acc = np.stack([rec["acc_x"], rec["acc_y"], rec["acc_z"]], axis=1).astype(float)
    mag = np.linalg.norm(acc, axis=1)
    rest = t < 2.0
    assert abs(np.mean(mag[rest]) - 1.0) < 0.02
    assert np.mean(acc[rest, 2]) < -0.98 and 0.04 < np.mean(acc[rest, 0]) < 0.15
    for s in steps:
        w = (t > s["t_s"] - 0.2) & (t < s["t_s"] + 0.2)
        assert mag[w].max() > 1.06
    assert abs(_crossings(mag, 1.06) - len(steps)) <= 3
    assert abs(_crossings(acc[:, 2], -0.88) - len(steps)) <= 6
    walking = _mask(t, [(s["begin_s"], s["end_s"]) for s in walk3["truth"]["straights"]])
    assert np.std(acc[walking, 0]) > 3 * np.std(acc[rest, 0])


def test_gyro_rate_with_the_thesis_offset_turns_90_degrees_per_corner(walk3):
    rec, t, truth = walk3["rec"], walk3["t"], walk3["truth"]
    rate = rec["gyro_rate"].astype(float) + truth["gyro"]["offset_to_apply_dps"]
    assert truth["gyro"]["offset_to_apply_dps"] == -5.2
    q = np.round(rec["gyro_rate"].astype(float) / 0.07326)
    assert np.allclose(q * 0.07326, rec["gyro_rate"], atol=1e-4)
    angle = np.concatenate(([0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(t))))
    turns = []
    for tr in truth["turns"]:
        a, b = np.searchsorted(t, tr["begin_s"] - 0.3), np.searchsorted(t, tr["end_s"] + 0.3)
        turns.append(angle[b] - angle[a])
        assert tr["value"] == "-90"
    turns = np.array(turns)
    assert len(turns) == 4 * 3
    assert abs(np.median(turns) + 90) < 4
    assert np.all(np.abs(turns + 90) < 15)
    # over the whole walk, the corrected gyro follows the true heading change
    true = _true_heading(walk3)
    assert abs((angle[-1] - angle[0]) - (true[-1] - true[0])) < 20
    # without the offset it drifts by about 5.2 °/s
    raw = rec["gyro_rate"].astype(float)
    drift = np.sum(0.5 * (raw[1:] + raw[:-1]) * np.diff(t)) - (true[-1] - true[0])
    assert abs(drift / t[-1] - 5.2) < 0.3


def test_gyro_angle_raw_is_counter_clockwise_integrated_heading(walk3):
    rec, t, truth = walk3["rec"], walk3["t"], walk3["truth"]
    raw = rec["gyro_angle_raw"].astype(int)
    assert raw.min() >= 0 and raw.max() < 360
    heading = (-raw) % 360
    true = _true_heading(walk3)
    change = _wrap180(heading - heading[0])
    expect = _wrap180(true - true[0])
    drift = abs(truth["gyro"]["angle_drift_dps"]) * t
    steady = ~_mask(t, [(s["begin_s"] - 0.2, s["end_s"] + 0.2) for s in truth["turns"]])
    assert np.all(np.abs(_wrap180(change - expect))[steady] <= drift[steady] + 2.5)
    # a left corner lowers the heading the raw angle gives by about 90°
    for tr in truth["turns"]:
        a, b = np.searchsorted(t, tr["begin_s"] - 0.3), np.searchsorted(t, tr["end_s"] + 0.3)
        assert -100 < _wrap180(heading[b] - heading[a]) < -80


def test_compass_heading_is_accurate_standing_and_worse_walking(walk3):
    rec, t, truth = walk3["rec"], walk3["t"], walk3["truth"]
    ch = rec["compass_heading"].astype(float)
    assert ch.min() >= 0 and ch.max() < 360
    assert np.allclose(np.round(ch * 10) / 10, ch, atol=1e-3)
    err = _wrap180(ch - _true_heading(walk3))
    standing = _mask(t, [(s["begin_s"], s["end_s"]) for s in truth["stops"]], 1.2)
    walking = _mask(t, [(s["begin_s"], s["end_s"]) for s in truth["straights"]])
    rms_stand = np.sqrt(np.mean(err[standing] ** 2))
    rms_walk = np.sqrt(np.mean(err[walking] ** 2))
    assert rms_stand < 3.0
    assert rms_walk > 2 * rms_stand and rms_walk > 4.0
    # the HMC6343 repeats its output between its 10 Hz updates
    same = np.mean(np.diff(ch) == 0)
    assert 0.4 < same < 0.9


def test_tilt_compensation_convention():
    # level, heading 30°: gravity straight down, field toward magnetic north and down
    axes = body_axes(np.array([30.0, 30.0]), np.array([0.0, 20.0]), np.array([0.0, -15.0]))
    from sims_core.sim.common import to_body
    acc = to_body(np.array([0.0, 0.0, -1.0]), axes)
    field = to_body(0.489 * np.array([0.0, np.cos(np.radians(66)), -np.sin(np.radians(66))]), axes)
    assert np.allclose(tilt_compensated_heading(acc, field), 30.0, atol=1e-6)
    # level magnetometer: atan2(my, mx) is the heading (SPEC Eq. 4.2, no declination)
    assert np.isclose(np.degrees(np.arctan2(field[0, 1], field[0, 0])), 30.0)


def test_magnetometer_field_and_interference_zone(walk3):
    rec, t, truth = walk3["rec"], walk3["t"], walk3["truth"]
    raw = np.stack([rec["mag_x"], rec["mag_y"], rec["mag_z"]], axis=1).astype(float)
    # every walk's rig carries hard and soft iron (sim.calibration): undo it to see the field
    mag = truth["magnetic"]
    assert np.linalg.norm(mag["hard_iron_g"]) > 0.05
    m = (raw - np.array(mag["hard_iron_g"])) @ np.linalg.inv(np.array(mag["soft_iron"])).T
    norm = np.linalg.norm(m, axis=1)
    rest = t < 2.0
    acc = np.stack([rec["acc_x"], rec["acc_y"], rec["acc_z"]], axis=1).astype(float)
    tilted = tilt_compensated_heading(acc[rest], m[rest]).mean()
    assert abs(_wrap180(tilted - 85.0)) < 3        # the start heading
    flat = np.degrees(np.arctan2(m[rest, 1], m[rest, 0])).mean()
    assert 3 < abs(_wrap180(flat - 85.0)) < 15     # the 2-D compass feels the 5° lean
    assert -0.47 < m[rest, 2].mean() < -0.41
    path = truth["path"]
    x, y = np.interp(t, path["t_s"], path["x"]), np.interp(t, path["t_s"], path["y"])
    zone = truth["magnetic"]["interference"]
    d = np.hypot(x - zone["center"][0], y - zone["center"][1])
    near, far = d < zone["sigma_m"], d > 3 * zone["sigma_m"]
    assert near.sum() > 20 and far.sum() > 100
    dev_near = np.abs(norm[near] - 0.489).mean()
    dev_far = np.abs(norm[far] - 0.489).mean()
    assert dev_far < 0.01 and dev_near > 3 * dev_far


def test_interference_zone_turns_the_compass(walk3, tmp_path):
    """The same walk without the zone differs only in the magnetic readings, near the zone."""
    rec, t, truth = walk3["rec"], walk3["t"], walk3["truth"]
    simulate(tmp_path, SimOptions(seed=truth["seed"], laps=truth["options"]["laps"],
                                  photos=False, interference=0.0))
    clean = decode_bytes((tmp_path / "walk.dat").read_bytes()).records
    assert np.array_equal(clean["timestamp"], rec["timestamp"])
    assert np.array_equal(clean["gyro_rate"], rec["gyro_rate"])
    assert np.array_equal(clean["acc_z"], rec["acc_z"])
    path, zone = truth["path"], truth["magnetic"]["interference"]
    x, y = np.interp(t, path["t_s"], path["x"]), np.interp(t, path["t_s"], path["y"])
    d = np.hypot(x - zone["center"][0], y - zone["center"][1])
    dh = np.abs(_wrap180(rec["compass_heading"] - clean["compass_heading"]))
    assert np.median(dh[d < zone["sigma_m"]]) > 5.0
    assert np.percentile(dh[d > 3 * zone["sigma_m"]], 99) < 1.0   # the lag carries it a little


# --- photos -------------------------------------------------------------------------------

def test_snapshots_match_photos_in_truth(walk):
    rec, truth = walk["rec"], walk["truth"]
    snaps = np.flatnonzero(rec["snapshot"].any(axis=1))
    photos = [p for p in truth["photos"] if p["kind"] == "walk"]
    assert len(snaps) == len(photos) == truth["snapshots"] == 3 * 2
    assert [p["record"] for p in photos] == snaps.tolist()
    for p in photos:
        r = rec[p["record"]]
        assert r["timestamp"] == p["rig_ticks"]
        assert np.isclose(r["camera_yaw"], p["measured"]["yaw"], atol=1e-3)
        assert np.isclose(r["camera_pitch"], p["measured"]["pitch"], atol=1e-3)
        assert np.isclose(r["camera_roll"], p["measured"]["roll"], atol=1e-3)
        assert abs(_wrap180(p["measured"]["yaw"] - p["true"]["yaw"])) < 12
        assert r["sonar_range"] == p["range_in"]
        assert 6 <= p["range_in"] <= 254
        assert abs(p["range_in"] * 0.0254 - p["range_m"]) < 0.05
        assert 1.5 < p["range_m"] < 3.2
        assert r["category"] == p["category"]
        want = 3 if p["zoomed"] else p["spot"]
        assert p["category"] == want
        aim = 60.0 if p["spot"] == 1 else 355.0
        assert abs(_wrap180(p["true"]["yaw"] - aim)) < 25
    # the shutter time lies between the previous poll and the one it was written into
    t = rec["timestamp"]
    assert np.all(t[snaps] > t[snaps - 1])


@pytest.mark.parametrize("bad", [dict(laps=0), dict(route="maze"), dict(photo_size=(8, 8)),
                                 dict(elan_time="frames"), dict(soft_iron=0.9),
                                 dict(hard_iron=(0.1, 0.2))])
def test_bad_options_raise_a_one_line_sims_error(tmp_path, bad):
    with pytest.raises(SimsError) as e:
        simulate(tmp_path / "out", SimOptions(**bad))
    assert "\n" not in str(e.value)
    assert not (tmp_path / "out").exists()


def test_photo_exif_and_camera_clock(walk):
    truth, folder = walk["truth"], walk["dir"] / "photos"
    offset = truth["camera_offset_s"]
    zoomed = [p for p in truth["photos"] if p["zoomed"]]
    assert len(zoomed) == 1 and zoomed[0]["focal_mm"] == pytest.approx(12.6)
    files = sorted(os.listdir(folder))
    assert files == [p["file"] for p in truth["photos"]]
    assert files[0] == "SAM_0001.JPG" and truth["photos"][0]["kind"] == "id_sheet"
    epoch = dt.datetime(1, 1, 1)
    first = truth["rig_clock"]["start_ticks"]
    for p in truth["photos"]:
        path = folder / p["file"]
        with Image.open(path) as im:
            assert im.size == (640, 480) and im.format == "JPEG"
        ex = piexif.load(str(path))
        assert ex["0th"][piexif.ImageIFD.Make] == b"SAMSUNG"
        assert ex["0th"][piexif.ImageIFD.Model] == b"ES15"
        num, den = ex["Exif"][piexif.ExifIFD.FocalLength]
        assert num / den == pytest.approx(p["focal_mm"])
        assert ex["Exif"][piexif.ExifIFD.PixelXDimension] == 640
        assert piexif.ExifIFD.FocalLengthIn35mmFilm not in ex["Exif"]
        assert piexif.ExifIFD.SubSecTimeOriginal not in ex["Exif"]
        stamp = ex["Exif"][piexif.ExifIFD.DateTimeOriginal].decode()
        shown = dt.datetime.strptime(stamp, "%Y:%m:%d %H:%M:%S")
        assert 2011 <= shown.year <= 2012
        cam = epoch + dt.timedelta(microseconds=p["rig_ticks"] // 10) + dt.timedelta(seconds=offset)
        assert dt.timedelta(0) <= cam - shown < dt.timedelta(seconds=1, milliseconds=1)
        if p["kind"] == "walk":
            assert p["rig_ticks"] == walk["rec"]["timestamp"][p["record"]]
            assert (p["hfov"], p["vfov"]) == pytest.approx(angle_of_view(p["focal_mm"]))
        else:                                    # the ID sheet: 1-4 minutes before the walk
            assert 60 * TICKS_PER_SECOND <= first - p["rig_ticks"] <= 240 * TICKS_PER_SECOND
    assert angle_of_view(6.3) == pytest.approx((51.89, 40.11), abs=0.01)


def test_photos_show_the_scene_at_the_true_orientation(walk):
    truth, folder = walk["truth"], walk["dir"] / "photos"
    pairs = {}
    for p in truth["photos"]:
        if p.get("spot") == 2:
            pairs.setdefault(p["lap"], []).append(p)
    a, b = next(v for v in pairs.values() if not any(p["zoomed"] for p in v))
    assert _wrap180(b["true"]["yaw"] - a["true"]["yaw"]) > 10    # the second looks further right
    # the same scene rendered from truth matches the photo at the true orientation only
    o = SimOptions(seed=truth["seed"], laps=truth["options"]["laps"])
    scene = build_scene(make_route(o, rng_for(o.seed, "route")), rng_for(o.seed, "scene"))
    zoomed = [p for p in truth["photos"] if p["zoomed"]]
    spot1 = [p for p in truth["photos"] if p.get("spot") == 1]
    for p in [a, b] + zoomed[:1] + spot1[:1]:
        photo = np.asarray(Image.open(folder / p["file"]).convert("RGB"), dtype=float)
        assert photo.std() > 20                                  # feature-rich, not blank
        v = p["true"]

        def diff(dyaw=0.0, dpitch=0.0, droll=0.0):
            img = render_view(scene, p["position"], v["yaw"] + dyaw, v["pitch"] + dpitch,
                              v["roll"] + droll, p["hfov"], 640, 480)
            return np.mean(np.abs(photo - img))
        right = diff()
        assert right < 5.0
        assert min(diff(dyaw=1.5), diff(dpitch=1.5), diff(droll=3.0)) > 1.5 * right


def test_view_direction_conventions():
    d = view_directions(30.0, 10.0, 0.0, 50.0, 64, 48).reshape(48, 64, 3)
    centre = (d[23, 31] + d[24, 32]) / 2
    az = np.degrees(np.arctan2(centre[0], centre[1]))
    el = np.degrees(np.arcsin(centre[2] / np.linalg.norm(centre)))
    assert az == pytest.approx(30.0, abs=0.5) and el == pytest.approx(10.0, abs=0.5)
    right = d[24, 63]
    assert np.degrees(np.arctan2(right[0], right[1])) > 50      # yaw grows to the right
    rolled = view_directions(0.0, 0.0, 20.0, 50.0, 64, 48).reshape(48, 64, 3)
    assert rolled[24, 63, 2] < 0 < rolled[24, 0, 2]             # positive roll: right side down


# --- reference and truth ------------------------------------------------------------------

def _parse_reference(text):
    rows = []
    for line in text.splitlines():
        cols = line.split("\t")
        assert len(cols) == 6 and cols[1] == ""
        rows.append(cols)
    return rows


def test_reference_txt_is_an_elan_export(walk):
    truth = walk["truth"]
    rows = _parse_reference((walk["dir"] / "reference.txt").read_text())
    tiers = {}
    for tier, _, b, e, d, v in rows:
        b, e, d = float(b), float(e), float(d)
        assert 0 <= b <= e <= walk["t"][-1] + 1 and abs(b + d - e) < 0.0015
        tiers.setdefault(tier, []).append((b, e, v))
    assert set(tiers) == {"Steps", "Turns", "Straights", "Laps"}
    assert len(tiers["Steps"]) == len(truth["steps"]) == walk["summary"]["steps"]
    assert {v for _, _, v in tiers["Steps"]} == {"L", "R"}
    assert [v for _, _, v in tiers["Turns"]] == ["-90"] * 8
    assert [v for _, _, v in tiers["Laps"]] == ["1", "2"]
    for (b, e, _), s in zip(tiers["Steps"], truth["steps"]):
        assert b < s["t_s"] < e
    # steps happen during straights and turns, never during a lap's stops
    for b, e, v in tiers["Laps"]:
        assert 10 < e - b < 40
    heads = {int(v) for _, _, v in tiers["Straights"]}
    assert heads <= {85, 355, 265, 175}


def test_reference_options_hms_and_header(tmp_path):
    simulate(tmp_path, SimOptions(seed=3, laps=1, photos=False, elan_time="hms", elan_header=True))
    lines = (tmp_path / "reference.txt").read_text().splitlines()
    assert lines[0].startswith("Tier\tParticipant\tBegin Time")
    for line in lines[1:]:
        cols = line.split("\t")
        assert len(cols) == 6
        for c in cols[2:5]:
            h, m, s = c.split(":")
            assert len(h) == 2 and len(m) == 2 and len(s) == 6 and s[2] == "."


def test_truth_json_schema(walk):
    truth = walk["truth"]
    for key in ("path", "steps", "photos", "camera_offset_s", "gyro", "magnetic", "options",
                "damage", "laps", "turns", "straights", "stops", "sampling", "rig_clock"):
        assert key in truth
    path = truth["path"]
    assert set(path) == {"t_s", "x", "y", "heading"}
    assert 9 < 1 / np.median(np.diff(path["t_s"])) < 11
    assert path["x"][0] == 0 and path["y"][0] == 0
    # the table loop closes: every lap ends where it started
    for lap in truth["laps"]:
        i = np.searchsorted(path["t_s"], lap["end_s"] + 0.5)
        assert np.hypot(path["x"][i], path["y"][i]) < 0.1
    assert truth["gyro"]["bias_nominal_dps"] == 5.2 and truth["gyro"]["bias_spread_dps"] == 0.15
    assert truth["gyro"]["bias_start_dps"] != 5.2 and abs(truth["gyro"]["bias_start_dps"] - 5.2) < 1
    assert truth["options"]["laps"] == 2
    assert truth["damage"] == [] and truth["damaged_records"] == []
    text = (walk["dir"] / "truth.json").read_text()
    assert json.dumps(json.loads(text), sort_keys=True, indent=1) + "\n" == text


# --- options, damage, determinism ---------------------------------------------------------

def test_same_seed_gives_identical_bytes(tmp_path):
    o = SimOptions(seed=5, laps=1, photo_size=(160, 120), calibration_spin=True,
                   damage_garbage=2, damage_drop=1, subsec=True, extra_photos=2)
    simulate(tmp_path / "a", o)
    simulate(tmp_path / "b", o)
    simulate(tmp_path / "c", SimOptions(seed=6, laps=1, photo_size=(160, 120)))

    def files(root):
        return sorted(os.path.relpath(os.path.join(d, f), root)
                      for d, _, fs in os.walk(root) for f in fs)
    names = files(tmp_path / "a")
    assert names == files(tmp_path / "b")
    assert "mag_calibration.dat" in names and len([n for n in names if n.endswith(".JPG")]) == 5
    for n in names:
        assert (tmp_path / "a" / n).read_bytes() == (tmp_path / "b" / n).read_bytes(), n
    assert (tmp_path / "a" / "walk.dat").read_bytes() != (tmp_path / "c" / "walk.dat").read_bytes()


def test_damage_is_reported_where_the_decoder_finds_it(tmp_path):
    o = SimOptions(seed=9, laps=2, photos=False, damage_garbage=4, damage_drop=4,
                   damage_flip=3, damage_partial_end=True)
    simulate(tmp_path, o)
    truth = json.loads((tmp_path / "truth.json").read_text())
    data = (tmp_path / "walk.dat").read_bytes()
    res = decode_bytes(data)
    ops = truth["damage"]
    assert [d["kind"] for d in ops].count("garbage") == 4
    assert [d["kind"] for d in ops].count("drop") == 4
    partial = [d for d in ops if d["kind"] == "partial_end"][0]
    assert res.partial_bytes == partial["kept"]
    regions = [d["region"] for d in ops if d["kind"] != "partial_end"]
    for off, length in res.gaps:                 # every gap lies in a damaged region
        assert any(r0 <= off and off + length <= r0 + rl for r0, rl in regions), (off, length)
    for d in ops:                                # every insertion and deletion leaves a gap
        if d["kind"] in ("garbage", "drop"):
            r0, rl = d["region"]
            assert any(off < r0 + rl and r0 < off + length for off, length in res.gaps), d
    n = truth["records"]
    broken = {r for d in ops if d["kind"] in ("garbage", "drop") for r in d["records"]}
    flips = sum(d["kind"] == "flip" for d in ops)
    assert n - 1 - len(broken) - flips <= len(res.records) <= n - 1 - len(broken)
    assert truth["damaged_records"] == sorted({r for d in ops for r in d["records"]})


def test_too_much_damage_is_a_clear_error(tmp_path):
    with pytest.raises(SimsError, match="too much damage"):
        simulate(tmp_path, SimOptions(laps=1, photos=False, damage_garbage=5000))


def test_cli_options_defaults_and_errors(tmp_path, capsys):
    parser = argparse.ArgumentParser()
    add_arguments(parser)
    args = parser.parse_args([str(tmp_path / "out")])
    o = options_from_args(args)
    assert o == SimOptions()
    assert (o.laps, o.seed, o.photo_size, o.gyro_bias) == (10, 1, (640, 480), 5.2)
    assert o.extra_photos == 1 and o.route == "table" and o.rig_start is None
    args = parser.parse_args([str(tmp_path / "out"), "--seed", "4", "--laps", "1", "--no-photos",
                              "--photo-size", "320x240", "--elan-time", "hms"])
    summary = run(args)
    assert summary["records"] > 500 and summary["photos"] == 0 and summary["steps"] > 10
    assert summary["outdir"] == str(tmp_path / "out")
    assert "wrote" in capsys.readouterr().err
    for bad in (["--laps", "0"], ["--photo-size", "8x8"], ["--rig-start", "yesterday"],
                ["--missing-photos", "99"]):
        with pytest.raises(SimsError):
            run(parser.parse_args([str(tmp_path / "bad"), "--laps", "1"] + bad))
        assert not (tmp_path / "bad").exists()
    with pytest.raises(SystemExit):
        parser.parse_args([str(tmp_path), "--photo-size", "big"])


def test_refuses_a_folder_that_is_not_a_simulation(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(SimsError, match="not empty"):
        simulate(tmp_path, SimOptions(laps=1, photos=False))
    assert (tmp_path / "notes.txt").read_text() == "mine"


def test_simulating_again_replaces_an_earlier_simulation(tmp_path):
    simulate(tmp_path, SimOptions(seed=1, laps=1, photo_size=(64, 48)))
    assert len(os.listdir(tmp_path / "photos")) == 4
    simulate(tmp_path, SimOptions(seed=1, laps=1, photo_size=(64, 48), extra_photos=0,
                                  missing_photos=2))
    assert sorted(os.listdir(tmp_path / "photos")) == sorted(
        p["file"] for p in json.loads((tmp_path / "truth.json").read_text())["photos"]
        if not p["deleted"])
    assert len(os.listdir(tmp_path / "photos")) == 1


def test_missing_and_extra_photos_and_exif_options(tmp_path):
    o = SimOptions(seed=2, laps=1, photo_size=(96, 72), missing_photos=1, extra_photos=3,
                   subsec=True, exif_35mm=True, camera_offset=12345.678,
                   rig_start="2011-08-18T16:00:00")
    simulate(tmp_path, o)
    truth = json.loads((tmp_path / "truth.json").read_text())
    assert truth["camera_offset_s"] == 12345.678
    photos = truth["photos"]
    kinds = [p["kind"] for p in photos]
    assert kinds.count("walk") == 3 and kinds.count("id_sheet") == 1 and kinds.count("extra") == 2
    gone = [p for p in photos if p["deleted"]]
    assert len(gone) == 1 and gone[0]["kind"] == "walk"
    on_disk = sorted(os.listdir(tmp_path / "photos"))
    assert on_disk == [p["file"] for p in photos if not p["deleted"]] and len(on_disk) == 5
    rec = decode_bytes((tmp_path / "walk.dat").read_bytes()).records
    assert int(rec["snapshot"].any(axis=1).sum()) == 3      # the deleted photo's snapshot stays
    assert dt.datetime(1, 1, 1) + dt.timedelta(microseconds=int(rec["timestamp"][0]) // 10) \
        == dt.datetime(2011, 8, 18, 16, 0, 0)
    for p in photos:
        if p["deleted"]:
            continue
        ex = piexif.load(str(tmp_path / "photos" / p["file"]))["Exif"]
        assert ex[piexif.ExifIFD.SubSecTimeOriginal].decode() == f"{p['subsec_ms']:03d}"
        assert ex[piexif.ExifIFD.FocalLengthIn35mmFilm] in (35, 70)
        stamp = ex[piexif.ExifIFD.DateTimeOriginal].decode()
        shown = dt.datetime.strptime(stamp, "%Y:%m:%d %H:%M:%S")
        cam = dt.datetime(1, 1, 1) + dt.timedelta(microseconds=p["rig_ticks"] // 10,
                                                   seconds=12345.678)
        assert abs((cam - shown).total_seconds() - p["subsec_ms"] / 1000) < 0.002


def test_calibration_spin_lies_on_the_distorted_ellipsoid(tmp_path):
    simulate(tmp_path, SimOptions(seed=4, laps=1, photos=False, calibration_spin=True))
    truth = json.loads((tmp_path / "truth.json").read_text())
    cal = truth["calibration"]
    res = decode_bytes((tmp_path / "mag_calibration.dat").read_bytes())
    assert res.gaps == [] and len(res.records) == cal["records"] > 1000
    r = res.records
    m = np.stack([r["mag_x"], r["mag_y"], r["mag_z"]], axis=1).astype(float)
    h, S = np.array(cal["hard_iron_g"]), np.array(cal["soft_iron"])
    assert np.linalg.norm(h) > 0.04 and not np.allclose(S, np.eye(3))
    b = np.linalg.solve(S, (m - h).T).T
    assert np.abs(np.linalg.norm(b, axis=1) - 0.489).max() < 0.015
    assert np.ptp(np.linalg.norm(m, axis=1)) > 0.05            # raw: not a sphere
    assert np.allclose(truth["magnetic"]["hard_iron_g"], h)    # the walk has the same distortion
    assert r["timestamp"][-1] < truth["rig_clock"]["start_ticks"]


def test_corridor_route(tmp_path):
    simulate(tmp_path, SimOptions(seed=3, route="corridor", legs=5, photo_size=(96, 72)))
    truth = json.loads((tmp_path / "truth.json").read_text())
    assert len(truth["turns"]) == 4 and {t["value"] for t in truth["turns"]} <= {"90", "-90"}
    assert truth["laps"] == []
    res = decode_bytes((tmp_path / "walk.dat").read_bytes())
    assert res.gaps == []
    assert int(res.records["snapshot"].any(axis=1).sum()) == truth["snapshots"] >= 1
    end = np.hypot(truth["path"]["x"][-1], truth["path"]["y"][-1])
    assert end > 3.0
    walk = [p for p in truth["photos"] if p["kind"] == "walk"]
    assert sum(p["zoomed"] for p in walk) == 1


def test_ten_laps_are_complete(tmp_path):
    s = simulate(tmp_path, SimOptions(seed=1, laps=10, photos=False))
    assert s["snapshots"] == 30 and 120 < s["steps"] < 220 and 120 < s["duration_s"] < 300
