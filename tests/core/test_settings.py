"""Settings: one place for names, defaults, ranges; the README documents every one."""
import json
import os
import re
import subprocess

import pytest

from sims_core.errors import SimsError
from sims_core.settings import (PRESETS, THESIS, Settings, describe, differences, names, preset,
                                preset_of)
from tests.conftest import ROOT, SAMPLE, SIMS


def test_the_thesis_preset_is_the_thesis_values():
    s = preset("thesis")
    assert (s.method, s.stride_mode, s.step_calibration) == ("kalman", "unit", "fixed")
    assert (s.leg_threshold, s.accnorm_threshold, s.accz_threshold) == (110, 1.06, -0.88)
    assert (s.gyro_bias, s.declination, s.comp_z) == (-5.2, 2.0, 0.1)
    assert (s.kalman_q_yaw, s.kalman_q_rate, s.kalman_r_compass, s.kalman_r_gyro) == \
        (120, 28.8, 2, 0.48)
    assert (s.toggle_t, s.comp_field, s.comp_c, s.leg_rest) == (3, 0.489, 1, 765)


def test_the_defaults_differ_from_the_thesis_only_where_sims_measured_better():
    d = Settings()
    assert (d.method, d.stride_mode, d.gyro_bias, d.step_calibration) == \
        ("adaptive", "swing", "auto", "auto")
    assert differences(d, "thesis") == {k: getattr(d, k) for k in THESIS}
    assert differences(preset("thesis"), "thesis") == {}
    assert preset("default") == d and PRESETS == ("default", "thesis")
    assert preset_of(d) == "default" and preset_of(preset("thesis")) == "thesis"
    assert preset_of(d.replace(leg_rest=760)) is None
    with pytest.raises(SimsError, match="unknown preset 'paper'"):
        preset("paper")


def test_a_settings_file_may_name_its_preset(tmp_path):
    from sims_core.settings import load
    f = tmp_path / "s.json"
    f.write_text(json.dumps({"preset": "thesis", "leg_threshold": 100}))
    s = load(str(f))
    assert s == preset("thesis").replace(leg_threshold=100.0)
    f.write_text(json.dumps({"preset": "newest"}))
    with pytest.raises(SimsError, match="unknown preset"):
        load(str(f))


def test_sims_process_with_the_thesis_preset(tmp_path):
    out = tmp_path / "p.json"
    r = subprocess.run([SIMS, "process", SAMPLE, "--preset", "thesis", "--json", str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    got = json.loads(out.read_text())
    assert got["method"] == "kalman" and got["settings"] == preset("thesis").to_dict()
    r = subprocess.run([SIMS, "process", SAMPLE, "--json", str(out)], capture_output=True,
                       text=True)
    assert json.loads(out.read_text())["method"] == "adaptive"
    r = subprocess.run([SIMS, "process", SAMPLE, "--preset", "thesis", "--settings",
                        str(out), "--json", "-"], capture_output=True, text=True)
    assert r.returncode != 0 and "give one" in r.stderr


def test_readme_documents_every_setting():
    text = open(os.path.join(ROOT, "README.md"), encoding="utf-8").read()
    missing = [n for n in names() if f"`{n}`" not in text]
    assert not missing, f"README lacks {missing}"


@pytest.mark.parametrize("change,words", [
    ({"comp_z": -0.1}, "out of range"), ({"leg_threshold": 0}, "out of range (0"),
    ({"comp_c": float("nan")}, "not a finite number"), ({"method": "magic"}, "choose one of"),
    ({"gyro_bias": "fast"}, "expected a number"), ({"toggle_t": True}, "expected a number"),
])
def test_bad_values_are_refused_by_name(change, words):
    with pytest.raises(SimsError, match=re.escape(words)) as e:
        Settings().replace(**change)
    assert list(change)[0] in str(e.value)


def test_every_setting_is_described():
    d = describe()
    assert [r[0] for r in d] == names() and all(r[4] for r in d)


@pytest.mark.parametrize("value,words", [(True, "not true/false"), (10 ** 400, "expected a number")])
def test_saved_settings_with_odd_values_are_refused(value, words):
    with pytest.raises(SimsError, match=words):
        Settings.from_dict({"leg_threshold": value})


def test_a_setting_is_given_to_its_own_step():
    from sims_core.settings import round_to_step, step_of
    assert step_of("leg_threshold") == 1.0 and round_to_step("leg_threshold", 118.567) == 119.0
    assert step_of("stride_m") == pytest.approx(0.001)
    assert round_to_step("stride_m", 0.65749) == 0.657
    assert step_of("adaptive_tau_s") == pytest.approx(0.1)
    assert step_of("gyro_bias") == 0.01                  # "auto" by default
    assert repr(round_to_step("min_step_interval_s", 0.1 + 0.2)) == "0.3"


def test_a_setting_not_in_use_changes_nothing():
    """What the panels hide (settings.used) is what does not change the walk's result:
    each such setting moved far from its value leaves the steps and headings as they were."""
    import dataclasses

    import numpy as np

    from sims_core import settings as st
    from sims_core.processing.pipeline import process
    from sims_core.processing.walk import Walk
    from tests.conftest import SAMPLE
    walk = Walk.load(SAMPLE)
    for base in (st.Settings(), st.preset("thesis"),
                 st.Settings().replace(step_sensor="accnorm", method="compass2d")):
        ref = process(walk, base)
        for f in dataclasses.fields(base):
            if st.used(f.name, base) or f.name.startswith(("photo_", "sensor_")):
                continue
            v = getattr(base, f.name)
            if f.name == "mag_calibration":
                continue            # a file name: nothing to move it to
            if f.metadata.get("choices"):
                other = [c for c in f.metadata["choices"] if c != v][0]
            elif f.name.endswith("_rearm"):      # on its side of the threshold, as it must be
                thr = getattr(base, f.name.replace("_rearm", "_threshold"))
                side = 1.0 if f.name == "accz_rearm" and base.accz_edge == "fall" else -1.0
                other = thr + side * (0.2 * abs(thr) + 0.05)
            elif isinstance(v, str):
                other = 1.0                      # 'auto' → a number
            else:                                # inside its range, away from its value
                lo, hi = f.metadata["lo"], f.metadata["hi"]
                other = v + 0.5 * abs(v) + 0.1
                if other >= hi:
                    other = (max(lo, 0.0) + v) / 2 if v > max(lo, 0.0) else (v + hi) / 2
            got = process(walk, base.replace(**{f.name: other}))
            np.testing.assert_array_equal(got.route.x, ref.route.x, err_msg=f.name)
            np.testing.assert_array_equal(got.heading, ref.heading, err_msg=f.name)
