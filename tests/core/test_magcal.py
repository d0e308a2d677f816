"""Magnetometer hard/soft-iron calibration (thesis §6.2.1.3, Figures 51-52)."""
from __future__ import annotations

import json

import numpy as np
import pytest

from sims_core.processing import heading as H
from sims_core.errors import SimsError
from sims_core.processing.heading.magcal import MIN_SAMPLES, MagCalibration
from sims_core.settings import Settings
from sims_core.sim import SimOptions, simulate
from sims_core.processing.walk import Walk

HARD = (0.08, -0.09, 0.04)


@pytest.fixture(scope="session")
def spun(tmp_path_factory):
    """Two laps with a strongly distorted torso magnetometer and the calibration spin."""
    out = tmp_path_factory.mktemp("magcal")
    simulate(out, SimOptions(seed=21, laps=2, photos=False, calibration_spin=True,
                             hard_iron=HARD, soft_iron=0.15), progress=lambda msg: None)
    truth = json.loads((out / "truth.json").read_text())
    cal = MagCalibration.fit_file(out / "mag_calibration.dat")
    cal.to_json(out / "cal.json")
    walk = Walk.load(out / "walk.dat")
    p = truth["path"]
    true = np.interp(walk.t_s, p["t_s"], np.unwrap(np.array(p["heading"]), period=360))
    return {"dir": out, "truth": truth, "cal": cal, "walk": walk, "true": true}


def _ellipsoid_points(n, centre, distortion, radius=1.0, seed=0, noise=0.0):
    rng = np.random.default_rng(seed)
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    return radius * u @ np.asarray(distortion).T + centre + rng.normal(0, noise, (n, 3))


def test_fit_recovers_the_simulated_distortion(spun):
    cal, truth = spun["cal"], spun["truth"]
    assert truth["calibration"]["hard_iron_g"] == pytest.approx(list(HARD))
    assert np.max(np.abs(cal.hard_iron - np.array(HARD))) < 0.004             # gauss
    s = np.array(truth["calibration"]["soft_iron"])
    ws = cal.soft_iron @ s                      # the correction undoes the soft iron ...
    ws /= np.cbrt(np.linalg.det(ws))
    assert np.max(np.abs(ws - np.eye(3))) < 0.01          # ... up to scale, no rotation
    assert np.allclose(cal.soft_iron, cal.soft_iron.T) and np.linalg.det(cal.soft_iron) \
        == pytest.approx(1.0)
    assert cal.field_g == pytest.approx(0.489 * np.cbrt(np.linalg.det(s)), rel=0.01)
    assert cal.samples == truth["calibration"]["records"]


def test_field_magnitude_spread_after_calibration(spun):
    rec = Walk.load(spun["dir"] / "mag_calibration.dat").records
    m = np.stack([rec["mag_x"], rec["mag_y"], rec["mag_z"]], axis=1).astype(np.float64)
    before = np.linalg.norm(m, axis=1)
    after = np.linalg.norm(spun["cal"].apply(m), axis=1)
    assert np.std(after) / np.mean(after) < 0.02
    assert np.std(before) / np.mean(before) > 0.1
    assert spun["cal"].residual == pytest.approx(np.std(after) / np.mean(after))


def test_calibration_improves_the_2d_compass_on_the_walk(spun):
    s = Settings(declination=0.0)       # the simulator's truth is magnetic
    walk, true = spun["walk"], spun["true"]
    raw = H.heading_series(walk, s, "compass2d")
    fixed = H.heading_series(walk, s.replace(mag_calibration=str(spun["dir"] / "cal.json")),
                             "compass2d")
    e_raw = np.sqrt(np.mean(H.wrap180(raw - true) ** 2))
    e_fixed = np.sqrt(np.mean(H.wrap180(fixed - true) ** 2))
    assert e_fixed < 0.5 * e_raw and e_fixed < 12


def test_exact_ellipsoid_and_magcal_field_strength():
    # MATLAB's magcal example: semi-axes 30, 20, 50 give expmfs = 31.0723
    d = np.diag([30.0, 20.0, 50.0])
    pts = _ellipsoid_points(500, [-50, 20, 100], d)
    cal = MagCalibration.fit(pts)
    assert cal.hard_iron == pytest.approx([-50, 20, 100], abs=1e-6)
    assert cal.field_g == pytest.approx(31.0723, abs=1e-4)
    assert np.allclose(np.linalg.norm(cal.apply(pts), axis=1), cal.field_g, rtol=1e-9)
    assert cal.residual < 1e-9
    # a rotated, sheared one
    q, _ = np.linalg.qr(np.random.default_rng(5).normal(size=(3, 3)))
    s = q @ np.diag([0.9, 1.2, 1.05]) @ q.T * 0.45
    pts = _ellipsoid_points(300, [0.1, -0.2, 0.05], s, seed=2)
    cal = MagCalibration.fit(pts)
    assert cal.hard_iron == pytest.approx([0.1, -0.2, 0.05], abs=1e-9)
    assert np.allclose(cal.soft_iron, np.cbrt(np.linalg.det(s)) * np.linalg.inv(s), atol=1e-8)


def test_apply_shapes_and_components():
    cal = MagCalibration([0.1, 0.2, 0.3], np.diag([2.0, 1.0, 0.5]))
    assert cal.apply([0.1, 0.2, 0.3]) == pytest.approx([0, 0, 0])
    out = cal.apply(np.array([[1.1, 0.2, 0.3], [0.1, 1.2, 1.3]]))
    assert np.allclose(out, [[2.0, 0, 0], [0, 1.0, 0.5]])
    x, y, z = cal.apply_xyz([1.1, 0.1], [0.2, 1.2], [0.3, 1.3])
    assert np.allclose(x, [2, 0]) and np.allclose(y, [0, 1]) and np.allclose(z, [0, 0.5])


def test_a_reading_corrected_alone_is_corrected_as_among_many():
    """A live filter corrects one record at a time; the batch, the whole walk at once: the
    two must agree to the last bit (a matrix product does not: BLAS takes another kernel
    for one row, and then about two rows in three differed in the last bit)."""
    rng = np.random.default_rng(1)
    s = rng.normal(size=(3, 3))
    cal = MagCalibration(rng.normal(size=3), s @ s.T + np.eye(3))
    m = rng.normal(size=(852, 3))
    whole = cal.apply(m)
    alone = np.vstack([cal.apply(m[i:i + 1]) for i in range(len(m))])
    assert np.array_equal(whole, alone)
    assert np.array_equal(cal.apply(m[5]), whole[5])
    np.testing.assert_allclose(whole, (m - cal.hard_iron) @ cal.soft_iron, rtol=1e-12)


def test_json_round_trip(spun, tmp_path):
    path = tmp_path / "c.json"
    spun["cal"].to_json(path)
    back = MagCalibration.from_json(path)
    assert np.array_equal(back.hard_iron, spun["cal"].hard_iron)
    assert np.array_equal(back.soft_iron, spun["cal"].soft_iron)
    assert back.field_g == spun["cal"].field_g and back.residual == spun["cal"].residual
    assert back.samples == spun["cal"].samples
    assert back.source.endswith("mag_calibration.dat")
    assert json.loads(path.read_text())["format"] == "sims-mag-calibration"


@pytest.mark.parametrize("text, why", [
    ("{not json", "not a magnetometer calibration file"),
    ('{"format": "other"}', "not a usable"),
    ('{"format": "sims-mag-calibration", "version": 1, "soft_iron": [[1,0,0],[0,1,0],[0,0,1]]}',
     "hard_iron_g"),
    ('{"format": "sims-mag-calibration", "version": 1, "hard_iron_g": [0, 0], '
     '"soft_iron": [[1,0,0],[0,1,0],[0,0,1]]}', "3 values"),
    ('{"format": "sims-mag-calibration", "version": 1, "hard_iron_g": [0, 0, "x"], '
     '"soft_iron": [[1,0,0],[0,1,0],[0,0,1]]}', "bad value"),
    ('{"format": "sims-mag-calibration", "version": 1, "hard_iron_g": [0, 0, NaN], '
     '"soft_iron": [[1,0,0],[0,1,0],[0,0,1]]}', "finite"),
    ('{"format": "sims-mag-calibration", "version": 1, "hard_iron_g": [0, 0, 0], '
     '"soft_iron": [[1,0,0],[0,1,0],[0,0,0]]}', "singular"),
    ("[1, 2]", "not a usable"),
    ('{"format": "sims-mag-calibration", "hard_iron_g": [0, 0, 0], '
     '"soft_iron": [[1,0,0],[0,1,0],[0,0,1]]}', "version None"),
    ('{"format": "sims-mag-calibration", "version": 2, "hard_iron_g": [0, 0, 0], '
     '"soft_iron": [[1,0,0],[0,1,0],[0,0,1]]}', "version 2 is not one"),
    ('{"format": "sims-mag-calibration", "version": 1, "hard_iron_g": [0, 1e6, 0], '
     '"soft_iron": [[1,0,0],[0,1,0],[0,0,1]]}', "within ±16 gauss"),
    ('{"format": "sims-mag-calibration", "version": 1, "hard_iron_g": [0, 0, 0], '
     '"soft_iron": [[-1,0,0],[0,1,0],[0,0,1]]}', "mirrored"),
    ('{"format": "sims-mag-calibration", "version": 1, "hard_iron_g": [0, 0, 0], '
     '"soft_iron": [[1000,0,0],[0,1,0],[0,0,1]]}', "plausible"),
    ('{"format": "sims-mag-calibration", "version": 1, "hard_iron_g": [0, 0, 0], '
     '"soft_iron": [[1,0,0],[0,1,0],[0,0,1]], "field_g": 1e9}', "field_g"),
    ('{"a":' * 5000 + '1' + '}' * 5000, "nested too deeply"),
    (b'{"format": "\xff"}', "not UTF-8"),
])
def test_corrupt_calibration_file_is_a_one_line_error_naming_it(tmp_path, text, why):
    path = tmp_path / "corrupt.json"
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    with pytest.raises(SimsError, match=why) as e:
        MagCalibration.from_json(path)
    assert str(path) in str(e.value) and "\n" not in str(e.value)


def test_missing_files(tmp_path):
    with pytest.raises(SimsError, match="nothere.json"):
        MagCalibration.from_json(tmp_path / "nothere.json")
    with pytest.raises(SimsError, match="no such file"):
        MagCalibration.fit_file(tmp_path / "nothere.dat")


def test_refuses_recordings_that_cannot_calibrate():
    good = _ellipsoid_points(MIN_SAMPLES, [0.05, 0, 0], np.eye(3) * 0.45, noise=0.002)
    MagCalibration.fit(good)
    with pytest.raises(SimsError, match="at least 50"):
        MagCalibration.fit(good[:MIN_SAMPLES - 1])
    with pytest.raises(SimsError, match=r"\(n, 3\)"):
        MagCalibration.fit(good[:, :2])
    # NaN rows are dropped before counting
    bad = good.copy()
    bad[0, 1] = np.nan
    with pytest.raises(SimsError, match="49 magnetometer readings"):
        MagCalibration.fit(bad)
    # turned about one axis only: the readings lie on a circle
    a = np.linspace(0, 6 * np.pi, 400)
    ring = np.stack([0.2 * np.cos(a), 0.2 * np.sin(a), np.full_like(a, -0.45)], axis=1)
    with pytest.raises(SimsError, match="more than one axis|orientations|ellipsoid"):
        MagCalibration.fit(ring + np.random.default_rng(1).normal(0, 1e-4, ring.shape))
    # a small cap of orientations (tilted no more than ~20° about one pole)
    rng = np.random.default_rng(2)
    u = rng.normal(size=(400, 3)) * [0.15, 0.15, 0.0] + [0, 0, 1]
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    with pytest.raises(SimsError, match="orientations|ellipsoid|plane"):
        MagCalibration.fit(0.45 * u + rng.normal(0, 0.01, u.shape))
    # not an ellipsoid at all: points filling a cube
    with pytest.raises(SimsError, match="ellipsoid|orientations"):
        MagCalibration.fit(rng.uniform(-1, 1, (500, 3)))
