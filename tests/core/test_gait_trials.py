"""scripts/gait_trials.py: the IPOL gait trials' files become walk logs with the rig's
signs and units (a synthetic trial in the data set's layout, with known motion)."""
import json
import os
import sys

import numpy as np
import pytest

from tests.conftest import ROOT

sys.path.insert(0, os.path.join(ROOT, "scripts"))
import gait_trials  # noqa: E402

from sims_core.processing.walk import Walk  # noqa: E402

N = 1000                     # 10 s at 100 Hz
TURN = (400, 700)            # the sensor turns counterclockwise (seen from above) at 30 °/s
SWINGS = [(150, 190), (250, 290), (750, 790), (850, 890)]


def _write(folder, code, lost=()):
    """A trial: the lower back's sensor with its x axis up, still but for a turn about up;
    each foot swinging about its y axis with the swing read negative (the converter must
    turn it round); packets in `lost` missing from every file."""
    t = np.arange(N)
    rate = np.where((t >= TURN[0]) & (t < TURN[1]), np.radians(30.0), 0.0)   # about +x (up)
    psi = np.concatenate(([0.0], np.cumsum(rate[:-1]))) / 100.0
    lb = np.zeros((N, 9))
    lb[:, 0] = 9.80665                                   # specific force: up
    lb[:, 3] = rate
    m_up, a, b = -0.6, 0.5, 0.2                          # the field seen from the sensor at 0
    lb[:, 6] = m_up                                      # ... turning the other way
    lb[:, 7] = a * np.cos(psi) + b * np.sin(psi)
    lb[:, 8] = -a * np.sin(psi) + b * np.cos(psi)
    foot = np.zeros((N, 9))
    foot[:, 0] = 9.80665
    for s0, s1 in SWINGS:
        foot[s0:s1, 4] = -np.radians(240.0) * np.sin(np.linspace(0, np.pi, s1 - s0))
    keep = np.setdiff1d(t, lost)
    header = "Acquisition frequency: 100 Hz\nPacketCounter\tAcc_X\tAcc_Y\tAcc_Z\tGyr_X\tGyr_Y\t" \
             "Gyr_Z\tMag_X\tMag_Y\tMag_Z\n"
    os.makedirs(folder / "GaitData", exist_ok=True)
    for side, data in (("lb", lb), ("lf", foot), ("rf", foot)):
        rows = np.column_stack((keep + 7.0, data[keep]))   # the counter need not start at 0
        with open(folder / "GaitData" / f"{code}_{side}.txt", "w") as f:
            f.write(header)
            np.savetxt(f, rows, delimiter="\t", fmt="%.6f")
    meta = {"TrialBoundaries": [120, 900], "UTurnBoundaries": list(TURN),
            "LeftFootEvents": [list(s) for s in SWINGS[:2]],
            "RightFootEvents": [list(s) for s in SWINGS[2:]]}
    (folder / "GaitData" / f"{code}.json").write_text(json.dumps(meta))


@pytest.fixture
def converted(tmp_path):
    src = tmp_path / "ipol"
    _write(src, "1-1", lost=[300, 301])          # 0.2 % lost: filled in
    _write(src, "1-2", lost=list(range(100, 160)))   # 6 % lost: left out
    out = tmp_path / "walks"
    folders, skipped = gait_trials.write_trials(gait_trials.Source(str(src)), str(out), 0.01)
    return folders, skipped


def test_a_trial_becomes_a_walk_log_with_the_rigs_signs(converted):
    folders, skipped = converted
    assert [os.path.basename(f) for f in folders] == ["1-1"]
    assert [c for c, _ in skipped] == ["1-2"]
    w = Walk.load(folders[0])
    r = w.records
    assert len(r) == N                                   # the lost packets filled in
    assert np.allclose(np.diff(w.t_s), 0.01)
    assert np.allclose(r["acc_z"], -1.0, atol=1e-4)      # the rig's sign at rest
    assert np.allclose(np.hypot(r["acc_x"], r["acc_y"]), 0.0, atol=1e-4)
    turning = slice(TURN[0] + 1, TURN[1] - 1)
    assert np.allclose(r["gyro_rate"][turning], -30.0, atol=1e-3)   # counterclockwise: < 0
    assert np.allclose(r["gyro_rate"][:TURN[0]], 0.0)
    assert abs(int(r["gyro_angle_raw"][-1]) - 90) <= 1   # the rig's counter: -∫ rate
    h = np.unwrap(r["compass_heading"].astype(float), period=360.0)
    assert h[-1] - h[0] == pytest.approx(-90.0, abs=0.5)  # the compass agrees with the gyro
    mag = np.sqrt(r["mag_x"] ** 2 + r["mag_y"] ** 2 + r["mag_z"] ** 2)
    assert np.allclose(mag, gait_trials.MAG_GAUSS * np.sqrt(0.6 ** 2 + 0.5 ** 2 + 0.2 ** 2),
                       rtol=1e-4)
    for field in ("left_leg_gyro", "right_leg_gyro"):
        x = r[field].astype(int)
        assert x.max() == 765 + 100                      # 240 °/s at 2.4 °/s a count, read +
        assert x.min() == 765                            # the swing turned round
        assert x[170] > 800 and x[500] == 765


def test_the_truth_is_the_annotated_footsteps_and_the_turn(converted):
    folders, _ = converted
    truth = json.load(open(os.path.join(folders[0], "truth.json")))
    assert truth["step_count"] == len(SWINGS)
    assert truth["u_turn_s"] == [TURN[0] / 100, TURN[1] / 100]
    assert truth["packets_lost"] == pytest.approx(0.002)


def test_the_step_table_counts_every_sensor(converted):
    folders, _ = converted
    lines = gait_trials.step_table(folders)
    assert [line.split(" | ")[0].strip("| ") for line in lines[2:]] == ["legs", "accnorm",
                                                                        "accz"]
    from sims_core.processing.steps import detect_steps
    from sims_core.settings import Settings
    for line, sensor in zip(lines[2:], ("legs", "accnorm", "accz")):
        n = len(detect_steps(Walk.load(folders[0]), Settings().replace(step_sensor=sensor)))
        cells = [c.strip() for c in line.strip("|").split("|")]
        assert float(cells[1]) == pytest.approx(100 * abs(n - len(SWINGS)) / len(SWINGS),
                                                abs=0.05)
        assert cells[3] == f"{int(n == len(SWINGS))}/1"


def test_a_folder_that_is_not_the_data_set_is_named(tmp_path):
    with pytest.raises(SystemExit, match="neither a checkout"):
        gait_trials.Source(str(tmp_path))


def test_the_data_set_is_read_from_its_git_directory_too(tmp_path):
    import subprocess
    src = tmp_path / "ipol"
    _write(src, "2-1")
    git = ["git", "-C", str(src), "-c", "user.name=t", "-c", "user.email=t@t"]
    subprocess.run(git[:3] + ["init", "-q"], check=True)
    subprocess.run(git + ["add", "-A"], check=True)
    subprocess.run(git + ["commit", "-qm", "trials"], check=True)
    (src / "GaitData" / "2-1_lb.txt").unlink()           # only the repository holds it now
    folders, _ = gait_trials.write_trials(gait_trials.Source(str(src / ".git")),
                                          str(tmp_path / "walks"), 0.01)
    assert len(Walk.load(folders[0]).records) == N
