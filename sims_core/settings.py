"""Every processing constant of SPEC §2, in one typed, validated, serialisable object.

The CLI's `--set NAME=VALUE`, the calibration panels, saved sessions and the README all use
these names. Defaults are the thesis's calibrated values where nothing measured better, and
SIMS's own where something did (the adaptive heading, swing strides, the gyro bias and the
step levels found from the walk: `THESIS` holds the thesis's values, the "thesis" preset puts
them back); each field carries its unit, the thesis section it comes from and its valid
range, and `validate` is the only place that checks them.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

from .errors import SimsError

METHODS = ("compass", "gyro", "compass2d", "complementary", "kalman", "toggle", "compensating",
           "adaptive")
#: how the toggle filter reads its threshold t (SPEC §2.2): "rate", the trapezoid-mean gyro
#: rate in °/s (§7.5.3's sweep over 0-30 °/s); "change", the per-sample heading change in
#: degrees (Eq. 6.32-6.33 read literally)
TOGGLE_READINGS = ("rate", "change")
STEP_SENSORS = ("legs", "accnorm", "accz")
#: which way acc_z passes its threshold at a step (accz_edge)
ACCZ_EDGES = ("fall", "rise")
STEP_METHODS = ("threshold", "zero_crossing")
STEP_CALIBRATIONS = ("fixed", "auto")
STRIDE_MODES = ("unit", "metres", "swing")


def _f(default, doc, unit="", lo=-math.inf, hi=math.inf, lo_open=False, ref="", own=False):
    """A number setting; ref: the thesis's section; own: the default is SIMS's, not the
    thesis's (which gives the equation, not a value)."""
    return field(default=default, metadata=dict(doc=doc, unit=unit, lo=lo, hi=hi,
                                                lo_open=lo_open, ref=ref, own=own))


def _r(doc, unit, lo, hi):
    """A re-arm level: a number, or 'threshold' (the default: re-arm where it fired)."""
    return field(default="threshold", metadata=dict(
        doc=doc + "; 'threshold' (default): the threshold itself, as the thesis's detector",
        unit=unit, lo=lo, hi=hi, keyword="threshold"))


def _c(default, choices, doc, ref=""):
    return field(default=default, metadata=dict(doc=doc, choices=choices, ref=ref))


@dataclass(frozen=True)
class Settings:
    # --- steps (SPEC §2.1, thesis §4.6.1, §4.8.1) ---------------------------------------
    step_sensor: str = _c("legs", STEP_SENSORS,
                          "sensor for step detection: both leg gyroscopes merged, the "
                          "normalised torso accelerometer |a|, or its Z axis", "§4.9")
    step_method: str = _c("threshold", STEP_METHODS,
                          "threshold peak detection, or zero crossing of the signal minus its "
                          "moving mean", "§4.6.1")
    step_calibration: str = _c("auto", STEP_CALIBRATIONS,
                               "threshold detection: 'fixed' uses the thresholds, re-arm levels "
                               "and min_step_interval_s below; 'auto' finds them from the walk's "
                               "own signal (a fraction of its typical step peak, re-arm near "
                               "rest, a hold-off from its cadence)")
    leg_rest: float = _f(765.0, "leg gyroscope reading at rest", "ADC counts", 0, 1023,
                         ref="§4.8.1.1")
    leg_threshold: float = _f(110.0, "a leg step starts when the gyro rises this far above "
                              "rest", "ADC counts", 0, 1023, lo_open=True, ref="§4.8.1.1")
    leg_rearm: float | str = _r("the leg detector re-arms when the gyro falls below this far "
                                "above rest", "ADC counts", -1023, 1023)
    accnorm_threshold: float = _f(1.06, "a step when |a| rises above this", "g", 0, 16,
                                  lo_open=True, ref="§4.8.1.3")
    accnorm_rearm: float | str = _r("|a| re-arm level", "g", 0, 16)
    accz_edge: str = _c("fall", ACCZ_EDGES,
                        "acc_z: a step where it falls below the threshold (the heel strike, "
                        "once a step) or rises above it (the body's lift, the thesis's; a "
                        "walker coming to a stop lifts once more)", "§4.8.1.2")
    accz_threshold: float = _f(-1.12, "a step when acc_z passes this (accz_edge: falls below "
                               "or rises above)", "g", -16, 16, ref="§4.8.1.2")
    accz_rearm: float | str = _r("acc_z re-arm level (passed back the other way)", "g",
                                 -16, 16)
    zc_window_s: float = _f(4.0, "zero crossing: length of the trailing moving mean", "s",
                            0, 600, lo_open=True)
    min_step_interval_s: float = _f(0.0, "ignore a step this soon after the previous one "
                                    "(0: the thesis's detector, no hold-off)", "s", 0, 10)
    stride_mode: str = _c("swing", STRIDE_MODES,
                          "step length: one unit per step, stride_m metres per step, or "
                          "scaled by the leg-gyro swing (Eq. 6.38)", "§6.4.1")
    stride_m: float = _f(0.65, "metres per step for stride_mode=metres", "m", 0, 5,
                         lo_open=True)
    leg_length_m: float = _f(0.22, "stride_mode=swing: stride = the shank's inclination "
                             "range over the swing (rad) times this (Eq. 6.38); calibrate it "
                             "per walker with sims calibrate", "m", 0, 3, lo_open=True,
                             ref="§6.4.1", own=True)
    # --- heading (SPEC §2.2, thesis §4.6.2, §6.3, §7.4-7.5) -----------------------------
    method: str = _c("adaptive", METHODS, "heading method", "§6.3")
    gyro_bias: float | str = field(default="auto", metadata=dict(
        doc="offset added to every gyro rate before integrating, or 'auto' to estimate it "
            "from the walk's still periods", unit="°/s", lo=-100, hi=100, ref="§7.4",
        auto=True))
    still_rate_dps: float = _f(3.0, "gyro_bias=auto: a still period keeps the gyro rate "
                               "within this of its median", "°/s", 0, 100, lo_open=True)
    still_acc_g: float = _f(0.05, "gyro_bias=auto: ... and |a| within this of 1 g", "g", 0, 2,
                            lo_open=True)
    still_min_s: float = _f(1.5, "gyro_bias=auto: shortest still period used", "s", 0, 600,
                            lo_open=True)
    declination: float = _f(2.0, "magnetic declination added to the 2-D compass (Eq. 4.2)",
                            "°", -180, 180, ref="§4.6.2")
    mag_calibration: str = _c("", None, "JSON file of a magnetometer hard/soft-iron "
                              "calibration (sims magcal) applied to the 2-D compass; empty: "
                              "none")
    comp_z: float = _f(0.1, "complementary filter constant z (Eq. 6.5-6.7)", "", 0, 1,
                       ref="§7.5.1")
    kalman_q_yaw: float = _f(120.0, "Kalman process noise of the yaw (Q[0,0], Eq. 6.21)",
                             "deg²", 0, 1e9, ref="§7.5.2")
    kalman_q_rate: float = _f(28.8, "Kalman process noise of the rate (Q[1,1])", "(°/s)²",
                              0, 1e9, ref="§7.5.2")
    kalman_r_compass: float = _f(2.0, "Kalman measurement noise of the compass (R[0,0], "
                                 "Eq. 6.19)", "deg²", 0, 1e9, lo_open=True, ref="§6.3.1.2")
    kalman_r_gyro: float = _f(0.48, "Kalman measurement noise of the gyro rate (R[1,1])",
                              "(°/s)²", 0, 1e9, lo_open=True, ref="§6.3.1.2")
    toggle_t: float = _f(3.0, "toggle filter: integrate the gyro while its reading "
                         "(toggle_reading) is at most this, else take the compass (Eq. 6.32)",
                         "°/s (rate) or ° (change)", 0, 360, ref="§7.5.3")
    toggle_reading: str = _c("rate", TOGGLE_READINGS,
                             "what the toggle threshold is compared with: 'rate', the "
                             "trapezoid-mean gyro rate (ω_k + ω_k-1)/2 in °/s, as §7.5.3 tunes "
                             "t over 0-30 °/s; 'change', the per-sample heading change "
                             "Δt (ω_k + ω_k-1)/2 in degrees, Eq. 6.32-6.33 read literally",
                             "§6.3.1.3, §7.5.3")
    comp_field: float = _f(0.489, "compensating filter: the local magnetic field strength "
                           "(Eq. 6.36)", "G", 0, 10, lo_open=True, ref="§6.3.1.4")
    comp_c: float = _f(1.0, "compensating filter constant c (Eq. 6.36)", "", 0, 1,
                       ref="§7.5.4")
    # --- adaptive heading (SPEC §2.2, beyond the thesis; FIELD-NOTES: Fusion, VQF) ------
    adaptive_tau_s: float = _f(60.0, "adaptive: time constant of the compass correction of "
                               "the integrated gyro heading while moving (larger: trusts the "
                               "gyro longer); until the correction has run this long it is "
                               "the running mean of compass − heading",
                               "s", 0, 1e6, lo_open=True)
    adaptive_rest_corr_tau_s: float = _f(10.0, "adaptive: time constant of the compass "
                                         "correction at rest, where the compass is at its "
                                         "best (no walking tilt, no lag in a turn)", "s", 0,
                                         1e6, lo_open=True)
    adaptive_bias_tau_s: float = _f(10.0, "adaptive: time constant of the gyro bias learnt "
                                    "from the compass while walking (the integral term; "
                                    "larger: slower)", "s", 0, 1e6, lo_open=True)
    adaptive_rest_tau_s: float = _f(0.5, "adaptive: time constant of the gyro bias learnt "
                                    "while at rest (the rate at rest is all bias: the bias "
                                    "moves toward minus the rest's mean rate)", "s", 0,
                                    1e6, lo_open=True)
    adaptive_rest_dps: float = _f(2.0, "adaptive: at rest, the gyro rate stays within this "
                                  "of its low-passed value (VQF's 2 °/s)", "°/s", 0, 100,
                                  lo_open=True)
    adaptive_rest_acc_g: float = _f(0.05, "adaptive: at rest, |a| stays within this of 1 g "
                                    "(VQF's 0.5 m/s²)", "g", 0, 2, lo_open=True)
    adaptive_rest_s: float = _f(1.5, "adaptive: shortest rest used for the bias (VQF's "
                                "1.5 s); the compass may also move at most "
                                "adaptive_rest_dps × this over the rest", "s", 0, 600,
                                lo_open=True)
    adaptive_mag_tol: float = _f(0.10, "adaptive: the compass correction is gated off while "
                                 "|m| departs from the local field by more than this "
                                 "fraction (VQF's 10 %)", "", 0, 10, lo_open=True)
    adaptive_dip_tol_deg: float = _f(10.0, "adaptive: ... or the field's dip departs from the "
                                     "local dip by more than this (VQF's 10°)", "°", 0, 180,
                                     lo_open=True)
    adaptive_field_lp_s: float = _f(1.0, "adaptive: time constant of the low pass on |m| and "
                                    "the dip before they are compared (averages the walking "
                                    "tilt out of the dip)", "s", 0, 60)
    adaptive_recover_s: float = _f(20.0, "adaptive: a departure that lasts this long while the "
                                   "walker turns is taken as the new local field and the "
                                   "correction resumes (VQF's 20 s, counted as VQF does: "
                                   "standing in a disturbance does not make it the field)",
                                   "s", 0, 1e6, lo_open=True)
    adaptive_field_ref_tau_s: float = _f(20.0, "adaptive: while the field is trusted, the "
                                         "local field follows |m| and the dip with this time "
                                         "constant, so the rig's own iron, which moves |m| "
                                         "with the heading, does not gate the correction "
                                         "(VQF's 20 s; 0: the first record's field, kept)",
                                         "s", 0, 1e6)
    adaptive_gap_s: float = _f(0.1, "adaptive: across an interval longer than this (the "
                               "rig's logging gaps, e.g. its garbage-collection pauses) the "
                               "turn is the gyro's own integrated angle's change (record "
                               "field gyro_angle_raw), which kept integrating through the gap, "
                               "where it differs from the trapezoid by more than "
                               "adaptive_angle_tol_deg", "s", 0, 2, lo_open=True)
    adaptive_angle_tol_deg: float = _f(1.5, "adaptive: the integrated angle's change replaces "
                                       "the trapezoid's across a gap only beyond this (the "
                                       "angle is whole degrees)", "°", 0, 180)
    adaptive_reject_deg: float = _f(10.0, "adaptive: at rest, a compass this far from its "
                                    "usual disagreement with the gyro-carried heading is not "
                                    "followed (steel at a photo spot that turns the field "
                                    "without changing |m| or the dip: the gyro holds the "
                                    "heading while the walker stands); 0: never rejected",
                                    "°", 0, 180, own=True)
    adaptive_reject_s: float = _f(20.0, "adaptive: the compass's usual disagreement with the "
                                  "heading follows it with this time constant while the "
                                  "walker moves (a bias makes it grow slowly), and stands "
                                  "still at rest", "s", 0, 1e6, lo_open=True, own=True)
    adaptive_compass_lag_s: float | str = field(default="auto", metadata=dict(
        doc="adaptive: how far the compass trails the heading in a turn (its own "
            "averaging): it is compared with the heading that long ago (compass + lag × "
            "rate), or 'auto' to find the lag from the walk, from how the compass's "
            "disagreement with the gyro follows the rate", unit="s", lo=0, hi=5, auto=True,
        own=True))
    adaptive_smooth_s: float = _f(60.0, "adaptive: the walk is filtered backwards too, from "
                                  "where the forward pass ended, and the two averaged; the "
                                  "forward pass weighs in over this long from the walk's "
                                  "start, where it is still settling (0: forward only, as "
                                  "a live filter is)", "s", 0, 1e6, own=True)
    adaptive_turn_dps: float = _f(10.0, "adaptive: the rate above which the walker counts as "
                                  "turning, for the new field's time",
                                  "°/s", 0, 1000, own=True)

    # --- photos (SPEC §1.4, §2.4, thesis §5.2.3) ------------------------------------------
    photo_offset_s: float | str = field(default="auto", metadata=dict(
        doc="camera clock minus rig clock, or 'auto' to estimate it from the photo and "
            "snapshot times (within ±3.1e11 s: the ticks' 0001-9999 years)", unit="s",
        lo=-3.1e11, hi=3.1e11, ref="§5.2.3", auto=True))
    photo_tolerance_s: float = _f(0.5, "a photo matches a snapshot within this beyond its EXIF "
                                  "time's resolution", "s", 0, 60)
    sensor_width_mm: float = _f(0.0, "sensor width for cameras the table does not know (0: "
                                "unknown, no angle of view)", "mm", 0, 100)
    sensor_height_mm: float = _f(0.0, "sensor height for cameras the table does not know",
                                 "mm", 0, 100)

    # --- behaviour ------------------------------------------------------------------------
    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        """Raise SimsError naming the first setting that is out of range or of a wrong type."""
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            md = f.metadata
            if "choices" in md:
                if not isinstance(v, str):
                    raise SimsError(f"setting {f.name}: expected text, got {v!r}")
                if md["choices"] is not None and v not in md["choices"]:
                    raise SimsError(f"setting {f.name}={v!r}: choose one of "
                                    + ", ".join(md["choices"]))
                continue
            if md.get("auto") and v == "auto":
                continue
            if md.get("keyword") and v == md["keyword"]:
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise SimsError(f"setting {f.name}: expected a number, got {v!r}")
            if not math.isfinite(v):
                raise SimsError(f"setting {f.name}: {v} is not a finite number")
            lo, hi = md["lo"], md["hi"]
            if v < lo or v > hi or (md.get("lo_open") and v == lo):
                rng = f"{'(' if md.get('lo_open') else '['}{lo:g}, {hi:g}]"
                unit = f" {md['unit']}" if md.get("unit") else ""
                raise SimsError(f"setting {f.name}={v:g}{unit} is out of range {rng}")
        for sensor in ("leg", "accnorm", "accz"):
            a, b = f"{sensor}_rearm", f"{sensor}_threshold"
            if getattr(self, a) == "threshold":
                continue
            if sensor == "accz" and self.accz_edge == "fall":
                if getattr(self, a) < getattr(self, b):
                    raise SimsError(f"setting {a}={getattr(self, a):g} must not be below "
                                    f"{b}={getattr(self, b):g} (accz_edge=fall)")
            elif getattr(self, a) > getattr(self, b):
                raise SimsError(f"setting {a}={getattr(self, a):g} must not exceed "
                                f"{b}={getattr(self, b):g}")

    def rearm(self, sensor: str) -> float:
        """The re-arm level in force for 'leg', 'accnorm' or 'accz'."""
        v = getattr(self, f"{sensor}_rearm")
        return getattr(self, f"{sensor}_threshold") if v == "threshold" else float(v)

    def replace(self, **changes) -> "Settings":
        unknown = set(changes) - set(names())
        if unknown:
            raise SimsError(_unknown(sorted(unknown)[0]))
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> "Settings":
        """Settings from a saved dict; names it does not know are an error. `"preset":
        "thesis"` starts from that preset (the others then change it)."""
        if not isinstance(d, dict):
            raise SimsError("settings must be an object of name: value")
        d = dict(d)
        base = preset(str(d.pop("preset"))) if "preset" in d else cls()
        unknown = sorted(set(d) - set(names()))
        if unknown:
            raise SimsError(_unknown(unknown[0]))
        return base.replace(**{k: _coerce(k, v) for k, v in d.items()})

    def with_assignments(self, assignments) -> "Settings":
        """Apply `NAME=VALUE` strings (the CLI's --set)."""
        changes = {}
        for a in assignments:
            name, sep, value = a.partition("=")
            name = name.strip()
            if not sep or not name:
                raise SimsError(f"--set {a!r}: expected NAME=VALUE")
            if name not in names():
                raise SimsError(_unknown(name))
            changes[name] = _coerce(name, value.strip())
        return self.replace(**changes)

    def changed(self) -> dict:
        """The settings that differ from the defaults."""
        base = Settings()
        return {k: v for k, v in self.to_dict().items() if getattr(base, k) != v}


#: the thesis's own values where SIMS's defaults differ (the defaults are what measured best:
#: docs/accuracy.md); the "thesis" preset puts them back
THESIS = {"method": "kalman", "stride_mode": "unit", "gyro_bias": -5.2,
          "step_calibration": "fixed", "accz_edge": "rise", "accz_threshold": -0.88}
PRESETS = ("default", "thesis")


def preset(name: str) -> Settings:
    """The settings of a preset: "default" (SIMS's) or "thesis" (the thesis's constants)."""
    if name not in PRESETS:
        raise SimsError(f"unknown preset {name!r}: choose one of {', '.join(PRESETS)}")
    return Settings() if name == "default" else Settings(**THESIS)


def preset_of(settings: Settings) -> str | None:
    """The preset `settings` are exactly, or None (changed from both)."""
    for name in PRESETS:
        if settings == preset(name):
            return name
    return None


def nearest_preset(settings: Settings) -> str:
    """The preset `settings` differ least from (the default on a tie)."""
    return min(PRESETS, key=lambda k: len(differences(settings, k)))


def differences(settings: Settings, name: str) -> dict:
    """{setting: value} where `settings` differ from the preset `name`."""
    base = preset(name)
    return {k: v for k, v in settings.to_dict().items() if getattr(base, k) != v}


def names() -> list:
    return [f.name for f in dataclasses.fields(Settings)]


def numeric_names() -> list:
    """Settings a sweep can vary (the numeric ones, including those that may be a keyword)."""
    return [f.name for f in dataclasses.fields(Settings) if "choices" not in f.metadata]


#: each heading method in one line (the method box's descriptions)
METHOD_WORDS = {
    "compass": "the rig's compass heading as it reads (thesis §6.3.1)",
    "gyro": "the torso gyro integrated from the first compass reading (§6.3.2)",
    "compass2d": "the magnetometer's own 2-D heading, Eq. 4.2 (§6.3.3)",
    "complementary": "gyro and compass blended by a fixed constant z (§6.3.4)",
    "kalman": "a Kalman filter of compass and gyro (§6.3.5, the thesis's choice)",
    "toggle": "the gyro while it turns, the compass while it is steady (§6.3.6)",
    "compensating": "the compass only where the field's strength is right (§6.3.7)",
    "adaptive": "SIMS's: the gyro, its bias learnt, corrected by a compass checked for "
                "disturbances (the default)",
}

#: the methods that integrate the gyro (and so use its bias)
GYRO_METHODS = ("gyro", "complementary", "kalman", "toggle", "compensating", "adaptive")
#: the methods that read the magnetometer itself (its calibration applies)
MAG_METHODS = ("compass2d", "compensating", "adaptive")
#: each method's own constants, by prefix
METHOD_PREFIXES = {"complementary": ("comp_z",), "kalman": ("kalman_",),
                   "toggle": ("toggle_",), "compensating": ("comp_field", "comp_c"),
                   "adaptive": ("adaptive_",)}


def _is(name: str, keys) -> bool:
    return any(name == k or (k.endswith("_") and name.startswith(k)) for k in keys)


def used(name: str, s: "Settings") -> bool:
    """Whether the setting `name` changes anything with the settings `s`: the chosen
    heading method's constants, the chosen step sensor's and detector's levels, the stride
    mode's length (what the settings panels show; the others wait, unchanged)."""
    m, sensor, det = s.method, s.step_sensor, s.step_method
    if name in ("method", "step_sensor", "step_method", "stride_mode", "min_step_interval_s"):
        return True
    if name == "step_calibration":
        return det == "threshold"
    if name == "leg_rest":
        return sensor == "legs"
    if name == "accz_edge":
        return sensor == "accz"
    for sens in ("leg", "accnorm", "accz"):
        if name in (f"{sens}_threshold", f"{sens}_rearm"):
            return det == "threshold" and sensor == ("legs" if sens == "leg" else sens)
    if name == "zc_window_s":
        return det == "zero_crossing"
    if name == "stride_m":
        return s.stride_mode == "metres"
    if name == "leg_length_m":
        return s.stride_mode == "swing"
    if name == "gyro_bias":
        return m in GYRO_METHODS
    if name.startswith("still_"):
        return m in GYRO_METHODS and s.gyro_bias == "auto"
    if name == "declination":
        return m == "compass2d"
    if name == "mag_calibration":
        return m in MAG_METHODS
    for method, keys in METHOD_PREFIXES.items():
        if _is(name, keys):
            return m == method
    return True


#: the settings panels' groups: (panel, title, prefixes), in the order shown
SETTING_GROUPS = (
    ("steps", "Sensor and detector", ("step_sensor", "step_method", "step_calibration")),
    ("steps", "Levels", ("leg_", "accnorm_", "accz_")),
    ("steps", "Timing", ("zc_window_s", "min_step_interval_s")),
    ("steps", "Stride", ("stride_", "leg_length_m")),
    ("heading", "Method", ("method",)),
    ("heading", "Gyroscope", ("gyro_bias", "still_")),
    ("heading", "Compass", ("declination", "mag_calibration")),
    ("heading", "Method's constants", ("comp_", "kalman_", "toggle_", "adaptive_")),
)


def group_of(name: str) -> str | None:
    """The title of the settings group `name` is shown in (None: in none)."""
    for _panel, title, keys in SETTING_GROUPS:
        if name == "leg_length_m" and title == "Levels":
            continue
        if _is(name, keys):
            return title
    return None


#: the significant digits a setting's value is given to (a dragged or stepped value)
STEP_DIGITS = 3


def step_of(name: str) -> float:
    """The step a setting's value is given in: its default's third significant digit
    (110 ADC counts → 1, 0.65 m → 0.001, 60 s → 0.1), 0.01 for a setting whose default is
    not a number or is zero."""
    f = _field(name)
    d = f.default
    if isinstance(d, bool) or not isinstance(d, (int, float)) or d == 0:
        return 0.01
    return 10.0 ** (math.floor(math.log10(abs(float(d)))) - (STEP_DIGITS - 1))


def round_to_step(name: str, value: float) -> float:
    """`value` rounded to the setting's step (a float without binary tails: 118.0,
    0.657)."""
    step = step_of(name)
    digits = max(0, -int(math.floor(math.log10(step))))
    return round(round(float(value) / step) * step, digits)


def describe() -> list:
    """(name, default, unit, range, doc, thesis section) for every setting (README, panels)."""
    out = []
    for f in dataclasses.fields(Settings):
        md = f.metadata
        if "choices" in md:
            rng = " | ".join(md["choices"]) if md["choices"] else "text"
        else:
            rng = f"{'(' if md.get('lo_open') else '['}{md['lo']:g}, {md['hi']:g}]"
            if md.get("auto"):
                rng += " or auto"
            if md.get("keyword"):
                rng += f" or {md['keyword']}"
        out.append((f.name, f.default, md.get("unit", ""), rng, md["doc"], md.get("ref", "")))
    return out


def _field(name):
    return {f.name: f for f in dataclasses.fields(Settings)}[name]


def _coerce(name, value):
    f = _field(name)
    if "choices" in f.metadata:
        return str(value)
    if f.metadata.get("auto") and str(value).strip().lower() == "auto":
        return "auto"
    kw = f.metadata.get("keyword")
    if kw and str(value).strip().lower() == kw:
        return kw
    if isinstance(value, bool):
        raise SimsError(f"setting {name}={value!r}: expected a number, not true/false")
    try:
        return float(value)
    except (TypeError, ValueError, OverflowError):
        raise SimsError(f"setting {name}={str(value)[:40]!r}: expected a number") from None


def _unknown(name):
    import difflib
    near = difflib.get_close_matches(name, names(), n=1)
    return f"unknown setting {name!r}" + (f" (did you mean {near[0]!r}?)" if near else "")


def load(path) -> Settings:
    from .errors import load_json
    d = load_json(path, "settings file")
    try:
        return Settings.from_dict(d)
    except SimsError as e:
        raise SimsError(f"{path}: {e}") from None
