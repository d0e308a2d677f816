"""`simulate`: run every part of the simulator and write the walk folder.

OUTDIR/
  walk.dat               the rig's log (SPEC §1.1), damaged if asked
  mag_calibration.dat    with `calibration_spin` (see `calibration`)
  photos/SAM_0001.JPG …  the camera's files (see `photos`)
  panoramas/spotN.jpg    with `panoramas`: the scene around each photo spot (see `scene`)
  reference.txt          ELAN export of steps, turns, straights and laps (see `reference`)
  distance.txt           the distance walked, metres (the reference `sims calibrate --setting
                         leg_length_m` calibrates the swing stride against)
  truth.json             what really happened (keys below)

truth.json (sorted keys, floats rounded to 6 decimals, nothing from the wall clock):
  format, version, seed, route, options, duration_s, records, snapshots,
  rig_clock {start_ticks, start}, camera_offset_s (camera clock minus rig clock),
  sampling {rate_hz, median_dt_ms, gc_pauses [[t0, t1]]},
  path {t_s, x, y, heading} at 10 Hz (torso, metres, magnetic degrees),
  steps [{t_s, leg, x, y, stride, swing_counts}],
  stops [{begin_s, end_s, kind, spot, lap, x, y, torso_turn_deg}],
  laps / turns / straights (as in reference.txt, with exact times and headings),
  photos [{file, kind (id_sheet|walk|extra), deleted, record, t_s, rig_ticks, camera_time,
           subsec_ms, focal_mm, hfov, vfov, zoomed; walk photos also true {yaw, pitch, roll},
           measured {yaw, pitch, roll} (as in the record), spot, lap, category, range_in,
           range_m (true distance along the camera axis), position [x, y, z] of the camera}],
  gyro {bias_nominal_dps, bias_spread_dps, bias_start_dps, bias_mean_dps, bias_end_dps, bias_walk, noise_dps, lsb_dps,
        angle_start_deg, angle_drift_dps, offset_to_apply_dps},
  magnetic {field_g, dip_deg, declination_deg, north, interference {center, sigma_m,
            vector_g, peak_g}, hard_iron_g, soft_iron},
  compass {rate_hz}, legs {rest_counts, threshold_counts},
  damage [{kind, offset, length, records, region, ...}], damaged_records,
  calibration (null, or the spin's file, records, distortion), scene {walls, subjects, table}.
Times (t_s, begin_s, ...) are seconds since the first record.
"""
from __future__ import annotations

import json
import os
import re
import sys

import numpy as np
from PIL import Image

from ..errors import SimsError
from ..output import Outputs
from ..formats.records import encode_records
from .calibration import calibration_records, make_distortion
from .camera import CameraModel
from .common import datetime_from_ticks, rng_for, wrap360
from .damage import damage_log
from .motion import build_motion
from .options import SimOptions, rig_start_ticks, validate
from .photos import camera_offset_s, exif_time, plan_photos, write_photos
from .reference import annotations, elan_text
from .route import make_route
from .scene import build_scene, panorama
from .sensors import build_records, make_mag_model

TRUTH_FORMAT = "sims-simulation-truth"
OUR_FILES = ("walk.dat", "mag_calibration.dat", "reference.txt", "distance.txt", "truth.json")
PHOTO_NAME = re.compile(r"^SAM_\d{4}\.JPG$")
PANO_NAME = re.compile(r"^spot\d+\.jpg$")


def _made_by_us(outdir: str) -> bool:
    """The folder holds the truth.json of an earlier simulation (so it is ours to rewrite)."""
    path = os.path.join(outdir, "truth.json")
    try:
        if not os.path.isfile(path) or os.path.getsize(path) > 256 << 20:
            return False
        with open(path, encoding="utf-8") as f:
            truth = json.load(f)
    except (OSError, ValueError, RecursionError):
        return False
    return isinstance(truth, dict) and truth.get("format") == TRUTH_FORMAT


def check_outdir(outdir: str) -> None:
    """Refuse a folder that is neither new, empty, nor an earlier simulation's (SimsError)."""
    if os.path.exists(outdir) and not os.path.isdir(outdir):
        raise SimsError(f"{outdir}: exists and is not a folder")
    if os.path.isdir(outdir):
        try:
            names = os.listdir(outdir)
        except OSError as e:
            raise SimsError(f"{outdir}: cannot read the folder: {e.strerror or e}") from None
        if names and not _made_by_us(outdir):
            raise SimsError(f"{outdir}: the folder is not empty and was not made by sims "
                            f"simulate (no truth.json of a simulation); nothing was written: "
                            f"choose an empty or new folder")


def _prepare(outdir: str) -> None:
    check_outdir(outdir)
    if os.path.isdir(outdir):
        for name in OUR_FILES:
            p = os.path.join(outdir, name)
            if os.path.isfile(p):
                os.remove(p)
        for sub, pat in (("photos", PHOTO_NAME), ("panoramas", PANO_NAME)):
            d = os.path.join(outdir, sub)
            if os.path.isdir(d):
                for name in os.listdir(d):
                    if pat.match(name):
                        os.remove(os.path.join(d, name))
    try:
        os.makedirs(outdir, exist_ok=True)
    except OSError as e:
        raise SimsError(f"{outdir}: cannot create folder: {e.strerror or e}") from None


def _clean(x, nd=6):
    """JSON-ready copy: numpy types to Python, floats rounded, tuples to lists."""
    if isinstance(x, dict):
        return {str(k): _clean(v, nd) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v, nd) for v in x]
    if isinstance(x, np.ndarray):
        return _clean(x.tolist(), nd)
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        v = float(x)
        return round(v, nd) if np.isfinite(v) else None
    return x


def _spots_and_laps(motion):
    """Per stand: (spot, lap in progress)."""
    lap, out = 1, []
    for s in motion.stands:
        stop = motion.route.stops[s.stop]
        out.append((stop.spot, min(lap, max(motion.route.laps, 1))))
        if stop.lap:
            lap += 1
    return out


def simulate(outdir, options: SimOptions | None = None, progress=None) -> dict:
    """Simulate a walk into `outdir`; returns the summary {records, photos, steps, ...}.

    `progress(message)` receives one-line progress reports.
    """
    o = validate(options if options is not None else SimOptions())
    say = progress or (lambda msg: None)
    outdir = os.fspath(outdir)
    check_outdir(outdir)  # before the work, so a refusal is immediate
    seed = o.seed
    start_ticks = rig_start_ticks(o)
    say(f"simulating a {o.route} walk (seed {seed})")
    # everything that can fail on the options runs before a file is touched
    route = make_route(o, rng_for(seed, "route"))
    motion = build_motion(route, o, rng_for(seed, "motion"))
    scene = build_scene(route, rng_for(seed, "scene"))
    distortion = make_distortion(o, rng_for(seed, "distortion"))
    mag = make_mag_model(o, route, rng_for(seed, "magnetic"), distortion)
    camera = CameraModel(motion, scene, rng_for(seed, "camera"))
    rngs = {k: rng_for(seed, k) for k in ("timing", "compass", "gyro", "legs", "camera_phase")}
    rec, info = build_records(motion, camera, o, start_ticks, mag, rngs)
    data, damage = damage_log(encode_records(rec), o, rng_for(seed, "damage"))
    offset = camera_offset_s(o, start_ticks, rng_for(seed, "camera_clock"))
    photos = plan_photos(motion, info["shots"], o, start_ticks, offset, rng_for(seed, "photos"))
    calib = crec = None
    if o.calibration_spin:
        crec, calib = calibration_records(o, mag, start_ticks, rng_for(seed, "calibration"))

    _prepare(outdir)
    out = Outputs()
    out.write_bytes(os.path.join(outdir, "walk.dat"), data)
    say(f"wrote walk.dat: {len(rec)} records, {len(motion.steps.hs)} steps, "
        f"{len(motion.shots)} snapshots, {motion.duration:.1f} s")
    if crec is not None:
        out.write_bytes(os.path.join(outdir, "mag_calibration.dat"), encode_records(crec))
        say(f"wrote mag_calibration.dat: {len(crec)} records")
    written = 0
    if o.photos:
        folder = os.path.join(outdir, "photos")
        todo = sum(not p["deleted"] for p in photos)
        write_photos(photos, info["shots"], motion, scene, o, folder, out,
                     lambda i, n: say(f"photo {i}/{n}") if i == n or i % 10 == 0 else None)
        written = todo

    tiers = annotations(motion)
    out.write_text(os.path.join(outdir, "reference.txt"), elan_text(tiers, o.elan_time,
                                                                    o.elan_header))

    out.write_text(os.path.join(outdir, "distance.txt"),
                   f"{float(np.sum(motion.steps.stride)):.3f}\n")

    spot_lap = _spots_and_laps(motion)
    if o.panoramas:
        pdir = os.path.join(outdir, "panoramas")
        os.makedirs(pdir, exist_ok=True)
        for spot, pos in _spot_positions(motion, info["shots"], spot_lap).items():
            with out.replace(os.path.join(pdir, f"spot{spot}.jpg")) as tmp:
                Image.fromarray(panorama(scene, pos, 2048)).save(tmp, "JPEG", quality=85)
        say("wrote panoramas/")

    truth = _truth(o, route, motion, rec, info, photos, offset, start_ticks, mag, damage, calib,
                   tiers, spot_lap)
    # truth.json last: a folder without it was not finished, and is not taken for ours
    out.write_text(os.path.join(outdir, "truth.json"),
                   json.dumps(_clean(truth), sort_keys=True, indent=1) + "\n")
    say(f"wrote {outdir}")
    return {"records": int(len(rec)), "photos": int(written), "steps": int(len(motion.steps.hs)),
            "snapshots": int(len(motion.shots)), "duration_s": round(float(info["times"][-1]), 3),
            "seed": int(seed), "outdir": outdir}


def _spot_positions(motion, shots, spot_lap):
    pos = {}
    for k, s in enumerate(motion.shots):
        spot = spot_lap[s.stop][0]
        pos.setdefault(spot, []).append(shots[k]["position"])
    return {spot: tuple(np.mean(v, axis=0)) for spot, v in sorted(pos.items())}


def _truth(o, route, motion, rec, info, photos, offset, start_ticks, mag, damage, calib, tiers,
           spot_lap):
    times = info["times"]
    tp = np.arange(0.0, motion.duration, 0.1)
    ps = motion.state(tp)
    st = motion.steps
    hs_state = motion.state(st.hs)
    steps = [{"t_s": float(st.hs[i]), "leg": "LR"[int(st.leg[i])], "x": hs_state["x"][i],
              "y": hs_state["y"][i], "stride": st.stride[i], "swing_counts": st.swing[i]}
             for i in range(len(st.hs))]
    stops = []
    for s, (spot, lap) in zip(motion.stands, spot_lap):
        stop = route.stops[s.stop]
        x, y, _, _ = route.path.at(np.array([s.s]))
        stops.append({"begin_s": s.t0, "end_s": s.t1, "kind": stop.kind, "spot": spot,
                      "lap": stop.lap or (lap if stop.shots else 0),
                      "x": float(x[0]), "y": float(y[0]), "torso_turn_deg": s.turn})
    cam_off = int(round(offset * 1e7))
    plist = []
    for p in photos:
        stamp, ms = exif_time(p["cam_ticks"])
        e = {"file": p["file"], "kind": p["kind"], "deleted": p["deleted"],
             "camera_time": stamp, "subsec_ms": int(ms), "focal_mm": p["focal_mm"],
             "hfov": p["hfov"], "vfov": p["vfov"], "zoomed": p["focal_mm"] > 6.4,
             "record": None, "t_s": None, "rig_ticks": int(p["cam_ticks"] - cam_off)}
        if p["kind"] == "walk":
            k = p["shot"]
            s = info["shots"][k]
            spot, lap = spot_lap[motion.shots[k].stop]
            e.update(record=s["record"], t_s=s["t_s"], spot=spot, lap=lap,
                     category=s["category"], range_in=s["range_in"], range_m=s["range_m"],
                     position=s["position"],
                     true=dict(zip(("yaw", "pitch", "roll"), s["true"])),
                     measured=dict(zip(("yaw", "pitch", "roll"), s["measured"])))
        plist.append(e)
    hit = sorted({r for d in damage for r in d["records"]})
    gyro = dict(info["gyro"], offset_to_apply_dps=-float(o.gyro_bias))
    subjects = [{"kind": s.kind, "az": s.az, "anchor": list(s.anchor), "width": s.width,
                 "height": s.height, "center_z": s.center_z} for s in route.subjects]
    return {
        "format": TRUTH_FORMAT, "version": 1, "seed": o.seed, "route": route.name,
        "options": o.to_json(), "duration_s": float(times[-1]), "records": int(len(rec)),
        "snapshots": int(len(motion.shots)),
        "rig_clock": {"start_ticks": int(start_ticks),
                      "start": datetime_from_ticks(start_ticks).isoformat()},
        "camera_offset_s": float(offset),
        "sampling": {"rate_hz": o.rate, "median_dt_ms": float(np.median(np.diff(times)) * 1e3),
                     "gc_pauses": [list(p) for p in info["pauses"]]},
        "path": {"t_s": tp, "x": ps["x"], "y": ps["y"], "heading": wrap360(ps["yaw"])},
        "steps": steps, "stops": stops,
        "laps": tiers["Laps"], "turns": tiers["Turns"], "straights": tiers["Straights"],
        "photos": plist, "gyro": gyro, "magnetic": mag.to_json(),
        "compass": {"rate_hz": o.compass_hz},
        "legs": {"rest_counts": info["leg_rest"], "threshold_counts": 110},
        "damage": damage, "damaged_records": hit, "calibration": calib,
        "scene": {"walls": route.walls, "subjects": subjects, "table": route.table},
    }


def run(args) -> dict:
    """`sims simulate`: simulate from parsed arguments, progress to stderr; returns the summary."""
    from .options import options_from_args
    o = options_from_args(args)
    return simulate(args.outdir, o, progress=lambda msg: print(msg, file=sys.stderr, flush=True))
