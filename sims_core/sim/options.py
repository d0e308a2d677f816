"""Every option of `sims simulate`, with its default, in one dataclass.

The command line (`add_arguments`, `options_from_args`), scripts and tests (`SimOptions(...)`)
share these names; `validate` is the one place that rejects bad values, with a one-line
`SimsError`.
"""
from __future__ import annotations

import argparse
import math
import datetime as _dt
from dataclasses import asdict, dataclass, fields

from ..errors import SimsError

ROUTES = ("table", "corridor")
ELAN_TIMES = ("seconds", "hms")


@dataclass
class SimOptions:
    """A synthetic walk. Units: metres, seconds, degrees, gauss, °/s."""

    seed: int = 1
    route: str = "table"             # "table": laps around a table; "corridor": legs and turns
    laps: int = 10                   # table route
    legs: int = 6                    # corridor route
    start_heading: float = 85.0      # heading of travel at the start (85: photos at 60°, 355°)
    stride: float = 0.65             # metres per step at full pace
    cadence: float = 1.8             # steps per second
    rate: float = 30.0               # mean sampling rate, Hz
    gc_interval: float = 6.0         # mean seconds between garbage-collection pauses (0: none)
    compass_hz: float = 10.0         # HMC6343 output rate, held in between (0: every record)
    gyro_bias: float = 5.2           # torso gyro rate bias at the start, °/s
    gyro_bias_spread: float = 0.15   # the walk's own bias departs from gyro_bias by N(0, this), °/s
    gyro_bias_walk: float = 0.003    # bias random walk, °/s per √s
    gyro_noise: float = 0.5          # rate noise, °/s (1 σ)
    gyro_scale: float = 0.0          # scale-factor error of the rate (0.02: reads 2 % high)
    gyro_range: float = 0.0          # the rate saturates at ± this, °/s (0: never)
    gyro_bias_drift: float = 0.0     # the bias drifts by this much over the walk, °/s (linear)
    steel_turn: float = 0.0          # a steel object at a photo spot turns the field by this
    #                                  much at its centre (degrees), |m| and dip unchanged
    steel_stop: int = 1              # ... at this stop of the route (0: the start)
    steel_rest: float = 0.0          # a rest of this many seconds more at that stop
    acc_chatter: float = 0.0         # trunk accelerometer chatter while walking, g (1 σ)
    fidget: float = 0.0              # ... and while standing too: the walker never rests
    swing_peak: float | None = None  # the walker's full-stride leg swing peak, counts
    #                                  (None: 235-265 by seed); its shuffles scale with it
    population: bool = False         # draw the walker from the population by seed: swing
    #                                  peak 90-250 counts, cadence 1.4-2.2 steps/s
    interference: float = 0.12       # peak field of the magnetic interference zone, gauss (0: none)
    hard_iron: tuple | None = None   # torso magnetometer offset (x, y, z) gauss; None: see below
    soft_iron: float | None = None   # soft-iron size (0.1: ±10 % axis scale); None: see below
    calibration_spin: bool = False   # also write mag_calibration.dat (implies a random distortion
    #                                  when hard_iron / soft_iron are None)
    rig_start: str | None = None     # ISO time of the first record; None: the Appendix D log's
    camera_offset: float | None = None  # camera clock minus rig clock, s; None: random by seed
    subsec: bool = False             # write SubSecTimeOriginal
    photos: bool = True              # render the photos (False: the log, reference and truth only)
    photo_size: tuple = (640, 480)
    jpeg_quality: int = 85
    extra_photos: int = 1            # photos with no snapshot (the first: the participant-ID sheet)
    missing_photos: int = 0          # walk photos deleted on the camera
    exif_35mm: bool = False          # write FocalLengthIn35mmFilm
    panoramas: bool = False          # write an equirectangular panorama of each photo spot
    elan_time: str = "seconds"       # "seconds" (12.345) or "hms" (hh:mm:ss.mmm)
    elan_header: bool = False
    damage_partial_end: bool = False
    damage_garbage: int = 0
    damage_drop: int = 0
    damage_flip: int = 0

    def to_json(self) -> dict:
        d = asdict(self)
        d["photo_size"] = list(self.photo_size)
        if self.hard_iron is not None:
            d["hard_iron"] = [float(v) for v in self.hard_iron]
        return d


def rig_start_ticks(options: SimOptions) -> int:
    """.NET ticks of the first record."""
    # here, not at the top: the command line's parser imports this module, and `common`
    # brings numpy, which `sims --help` and `sims --version` never need
    from .common import APPENDIX_D_START_TICKS, ticks_from_datetime
    if options.rig_start is None:
        return APPENDIX_D_START_TICKS
    return ticks_from_datetime(_parse_iso(options.rig_start))


def _parse_iso(text: str) -> _dt.datetime:
    try:
        when = _dt.datetime.fromisoformat(text)
    except ValueError:
        raise SimsError(f"--rig-start: not an ISO date/time: {text!r}") from None
    return when.replace(tzinfo=None)


def validate(o: SimOptions) -> SimOptions:
    """Raise SimsError naming the first bad option; return the options otherwise."""
    def need(ok, msg):
        if not ok:
            raise SimsError(msg)

    for f in fields(o):  # nan and inf pass every range check below: refuse them first
        v = getattr(o, f.name)
        vals = v if isinstance(v, (tuple, list)) else (v,)
        if any(isinstance(x, float) and not math.isfinite(x) for x in vals):
            need(False, f"--{f.name.replace('_', '-')} must be a finite number (got {v})")
    need(o.route in ROUTES, f"--route must be one of {', '.join(ROUTES)} (got {o.route!r})")
    need(1 <= o.laps <= 500, f"--laps must be 1..500 (got {o.laps})")
    need(1 <= o.legs <= 200, f"--legs must be 1..200 (got {o.legs})")
    need(0.3 <= o.stride <= 1.2, f"--stride must be 0.3..1.2 m (got {o.stride})")
    need(0.8 <= o.cadence <= 3.0, f"--cadence must be 0.8..3 steps/s (got {o.cadence})")
    need(8 <= o.rate <= 200, f"--rate must be 8..200 Hz (got {o.rate})")
    need(o.gc_interval == 0 or o.gc_interval >= 1.5,
         f"--gc-interval must be 0 or at least 1.5 s (got {o.gc_interval})")
    need(0 <= o.compass_hz <= 100, f"--compass-hz must be 0..100 (got {o.compass_hz})")
    need(abs(o.gyro_bias) <= 100, f"--gyro-bias must be within ±100 °/s (got {o.gyro_bias})")
    need(0 <= o.gyro_bias_spread <= 10,
         f"--gyro-bias-spread must be 0..10 °/s (got {o.gyro_bias_spread})")
    need(0 <= o.gyro_bias_walk <= 1, f"--gyro-bias-walk must be 0..1 (got {o.gyro_bias_walk})")
    need(0 <= o.gyro_noise <= 20, f"--gyro-noise must be 0..20 °/s (got {o.gyro_noise})")
    need(0 <= o.interference <= 2, f"--interference must be 0..2 gauss (got {o.interference})")
    need(abs(o.gyro_scale) <= 0.2, f"--gyro-scale must be within ±0.2 (got {o.gyro_scale})")
    need(o.gyro_range == 0 or 50 <= o.gyro_range <= 5000,
         f"--gyro-range must be 0 or 50..5000 °/s (got {o.gyro_range})")
    need(abs(o.gyro_bias_drift) <= 50,
         f"--gyro-bias-drift must be within ±50 °/s (got {o.gyro_bias_drift})")
    need(abs(o.steel_turn) <= 180, f"--steel-turn must be within ±180° (got {o.steel_turn})")
    need(0 <= o.steel_stop <= 500, f"--steel-stop must be 0..500 (got {o.steel_stop})")
    need(0 <= o.steel_rest <= 3600, f"--steel-rest must be 0..3600 s (got {o.steel_rest})")
    need(0 <= o.acc_chatter <= 2, f"--acc-chatter must be 0..2 g (got {o.acc_chatter})")
    need(0 <= o.fidget <= 2, f"--fidget must be 0..2 g (got {o.fidget})")
    if o.swing_peak is not None:
        need(40 <= o.swing_peak <= 255,
             f"--swing-peak must be 40..255 counts (got {o.swing_peak})")
    if o.hard_iron is not None:
        need(len(o.hard_iron) == 3 and all(abs(v) <= 2 for v in o.hard_iron),
             f"--hard-iron must be three values within ±2 gauss (got {o.hard_iron})")
    if o.soft_iron is not None:
        need(0 <= o.soft_iron <= 0.5, f"--soft-iron must be 0..0.5 (got {o.soft_iron})")
    if o.rig_start is not None:
        when = _parse_iso(o.rig_start)
        need(when.year >= 2 and when.year <= 9000, f"--rig-start year out of range: {o.rig_start}")
    if o.camera_offset is not None:
        need(abs(o.camera_offset) < 2.5e11, f"--camera-offset too large: {o.camera_offset}")
    w, h = o.photo_size
    need(16 <= w <= 4096 and 16 <= h <= 4096,
         f"--photo-size must be 16..4096 pixels a side (got {w}x{h})")
    need(30 <= o.jpeg_quality <= 100, f"--jpeg-quality must be 30..100 (got {o.jpeg_quality})")
    need(0 <= o.extra_photos <= 20, f"--extra-photos must be 0..20 (got {o.extra_photos})")
    need(o.missing_photos >= 0, f"--missing-photos must be >= 0 (got {o.missing_photos})")
    need(o.elan_time in ELAN_TIMES,
         f"--elan-time must be one of {', '.join(ELAN_TIMES)} (got {o.elan_time!r})")
    for name in ("damage_garbage", "damage_drop", "damage_flip"):
        v = getattr(o, name)
        need(0 <= v <= 10_000, f"--{name.replace('_', '-')} must be 0..10000 (got {v})")
    return o


def _photo_size(text: str) -> tuple:
    try:
        w, h = text.lower().split("x")
        return int(w), int(h)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT, e.g. 640x480 (got {text!r})")


def _triple(text: str) -> tuple:
    try:
        vals = tuple(float(v) for v in text.split(","))
    except ValueError:
        vals = ()
    if len(vals) != 3:
        raise argparse.ArgumentTypeError(f"expected X,Y,Z in gauss (got {text!r})")
    return vals


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of `sims simulate OUTDIR ...` (names and defaults of `SimOptions`)."""
    d = SimOptions()

    def a(*names, **kw):
        if kw.get("default") not in (None, False) and "default" not in kw.get("help", ""):
            kw["help"] += " (default: %(default)s)"
        parser.add_argument(*names, **kw)

    a("outdir", help="folder to write walk.dat, photos/, reference.txt and truth.json into")
    a("--seed", type=int, default=d.seed, help="random seed; the same seed gives the same bytes")
    a("--route", choices=ROUTES, default=d.route,
      help="table: counter-clockwise laps around a 180x120 cm table (thesis §4.3, §7.1); "
           "corridor: straight legs with 90° turns")
    a("--laps", type=int, default=d.laps, help="laps of the table route")
    a("--legs", type=int, default=d.legs, help="straight legs of the corridor route")
    a("--start-heading", type=float, default=d.start_heading,
      help="magnetic heading of travel at the start, degrees")
    a("--stride", type=float, default=d.stride, help="metres per step at full pace")
    a("--cadence", type=float, default=d.cadence, help="steps per second")
    a("--rate", type=float, default=d.rate, help="mean sampling rate of the rig, Hz")
    a("--gc-interval", type=float, default=d.gc_interval,
      help="mean seconds between garbage-collection pauses (~5 Hz for 0.5-1 s); 0: none")
    a("--compass-hz", type=float, default=d.compass_hz,
      help="HMC6343 output rate (records in between repeat it); 0: a new value every record")
    a("--gyro-bias", type=float, default=d.gyro_bias, help="torso gyro rate bias, °/s")
    a("--gyro-bias-spread", type=float, default=d.gyro_bias_spread,
      help="the walk's own bias at switch-on departs from --gyro-bias by a normal draw of this "
           "standard deviation, °/s (0: exactly --gyro-bias)")
    a("--gyro-bias-walk", type=float, default=d.gyro_bias_walk,
      help="random walk of the gyro bias, °/s per √s")
    a("--gyro-noise", type=float, default=d.gyro_noise, help="torso gyro rate noise, °/s")
    a("--gyro-scale", type=float, default=d.gyro_scale,
      help="scale-factor error of the gyro rate (0.02: every rate reads 2 %% high)")
    a("--gyro-range", type=float, default=d.gyro_range,
      help="the gyro rate saturates at ± this many °/s (0: never)")
    a("--gyro-bias-drift", type=float, default=d.gyro_bias_drift,
      help="the gyro bias drifts by this many °/s over the walk, linearly")
    a("--steel-turn", type=float, default=d.steel_turn,
      help="a steel object at a photo spot (--steel-stop) turns the magnetic field by this "
           "many degrees at its centre, fading over about a metre, |m| and dip unchanged "
           "(so no field-strength test sees it)")
    a("--steel-stop", type=int, default=d.steel_stop,
      help="the stop of the route the steel object stands at (0: the start)")
    a("--steel-rest", type=float, default=d.steel_rest,
      help="the walker rests this many seconds more at that stop, inside the disturbance")
    a("--acc-chatter", type=float, default=d.acc_chatter,
      help="trunk accelerometer chatter while walking, g (1 σ, on each axis)")
    a("--fidget", type=float, default=d.fidget,
      help="trunk accelerometer chatter while standing too, g (1 σ): the walker never rests, "
           "so no still period shows the gyro's bias")
    a("--swing-peak", type=float, default=d.swing_peak,
      help="the walker's full-stride leg-gyro swing peak, counts above rest (default: "
           "235-265 by seed); the turning shuffles scale with it")
    a("--population", action="store_true",
      help="the walker drawn from a population by the seed: swing peak 90-250 counts, "
           "cadence 1.4-2.2 steps/s (overrides --swing-peak and --cadence)")
    a("--interference", type=float, default=d.interference,
      help="peak field of the magnetic interference zone near one corner, gauss; 0: none")
    a("--hard-iron", type=_triple, default=d.hard_iron, metavar="X,Y,Z",
      help="torso magnetometer hard-iron offset, gauss (default: none, or random with "
           "--calibration-spin)")
    a("--soft-iron", type=float, default=d.soft_iron, metavar="F",
      help="torso magnetometer soft-iron distortion, fraction of axis scale (default: none, "
           "or random with --calibration-spin)")
    a("--calibration-spin", action="store_true",
      help="also write mag_calibration.dat: the rig turned through many orientations in place")
    a("--rig-start", default=d.rig_start, metavar="ISO",
      help="rig clock at the first record (default: the thesis's Appendix D log, year 0377)")
    a("--camera-offset", type=float, default=d.camera_offset, metavar="S",
      help="camera clock minus rig clock, seconds (default: random by seed)")
    a("--subsec", action="store_true", help="also write EXIF SubSecTimeOriginal")
    a("--no-photos", dest="photos", action="store_false",
      help="do not render photos (log, reference and truth only)")
    a("--photo-size", type=_photo_size, default=d.photo_size, metavar="WxH",
      help="photo size in pixels (default 640x480)")
    a("--jpeg-quality", type=int, default=d.jpeg_quality, help="JPEG quality of the photos")
    a("--extra-photos", type=int, default=d.extra_photos,
      help="photos with no snapshot; the first is the participant-ID sheet before the walk")
    a("--missing-photos", type=int, default=d.missing_photos,
      help="walk photos deleted on the camera (their snapshots stay in the log)")
    a("--exif-35mm", action="store_true", help="write EXIF FocalLengthIn35mmFilm")
    a("--panoramas", action="store_true",
      help="also write panoramas/: an equirectangular view of the scene at each photo spot")
    a("--elan-time", choices=ELAN_TIMES, default=d.elan_time,
      help="time format of reference.txt: seconds (12.345) or hms (hh:mm:ss.mmm)")
    a("--elan-header", action="store_true", help="write a column header line in reference.txt")
    a("--damage-partial-end", action="store_true",
      help="cut the last block of walk.dat in the middle")
    a("--damage-garbage", type=int, default=0, metavar="N",
      help="insert N bursts of 1-200 garbage bytes into walk.dat")
    a("--damage-drop", type=int, default=0, metavar="N",
      help="delete 1-10 bytes at N places of walk.dat")
    a("--damage-flip", type=int, default=0, metavar="N", help="flip N random bytes of walk.dat")


def options_from_args(args: argparse.Namespace) -> SimOptions:
    """SimOptions from parsed arguments (attributes missing from `args` keep their defaults)."""
    kw = {f.name: getattr(args, f.name) for f in fields(SimOptions) if hasattr(args, f.name)}
    return validate(SimOptions(**kw))
