"""Image-based stitching against sensor placement on the thesis's nine set types (Table 2).

    .venv/bin/python benchmarks/stitching.py [--data bench-data/stitching] [--regenerate]
                                             [--repeat 5] [--no-hybrid] [--save DIR]
                                             [--json OUT]

Sets: `benchmarks/photosets.py` (generated on first use): overlapping, with gaps and with
zoom, 3, 6 and 9 photos each, rendered by the simulator at known TRUE orientations, with
the "sensor" orientations of the simulator's camera-compass error model. Each set goes to

- OpenCV: `cv2.Stitcher_create(cv2.Stitcher_PANORAMA).stitch(images)`, default settings.
  Images used = `len(stitcher.component())` when the status is OK, 0 otherwise (no
  panorama). Its result can change from run to run (random sampling in its matcher): the
  table shows the run with the median count and the range over the runs; every run's
  status and images are in the JSON. Time: reading the JPEGs + `stitch`.
- SIMS: sensor placement, `sims_core.photos.composite.layout` at full resolution + `render_report`
  (decode, roll, paste) from the sensor orientations. Images used = photos drawn. Placement
  error: the angle between the direction at each photo's placed centre (the canvas's own
  x -> yaw, y -> pitch mapping) and the photo's true viewing direction, mean and max.
- hybrid (thesis §5.6, `sims_core.photos.hugin`): `write_pto` from the sensor orientations, `refine`
  (cpfind --prealigned, sensor gate, autooptimiser -n; photos that share no control points
  keep their sensor placement), then the same layout and render from the refined
  orientations. Same error measure. Time: everything from writing the project.

Times are medians of `--repeat` runs, all in one process, one set after another.
"""
from __future__ import annotations

import argparse
import glob
import json
import math
import os
import platform
import statistics
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import photosets  # noqa: E402

from sims_core.photos import hugin  # noqa: E402
from sims_core.photos import hugin_refine as R  # noqa: E402
from sims_core.sim.common import body_axes  # noqa: E402

try:
    from sims_core.photos import composite as _composite
    HAVE_LAYOUT = hasattr(_composite, "layout")
except ImportError:                                  # being written: place directly
    _composite = None
    HAVE_LAYOUT = False

CV_STATUS = {0: "OK", 1: "ERR_NEED_MORE_IMGS", 2: "ERR_HOMOGRAPHY_EST_FAIL",
             3: "ERR_CAMERA_PARAMS_ADJUST_FAIL"}


def _direction(yaw, pitch):
    y, p = math.radians(yaw), math.radians(pitch)
    return np.array([math.sin(y) * math.cos(p), math.cos(y) * math.cos(p), math.sin(p)])


def _true_direction(t):
    f, _, _ = body_axes(np.array([t["yaw"]]), np.array([t["pitch"]]), np.array([t["roll"]]))
    return f[0]


def _angle(a, b):
    return math.degrees(math.acos(max(-1.0, min(1.0, float(np.dot(a, b))))))


def timed(fn, repeat):
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), times, out


# --- the three methods --------------------------------------------------------------------

def run_opencv(meta, repeat):
    import cv2
    paths = [p["path"] for p in meta["photos"]]
    runs = []
    for _ in range(repeat):
        t = time.perf_counter()
        imgs = [cv2.imread(p) for p in paths]
        s = cv2.Stitcher_create(cv2.Stitcher_PANORAMA)
        status, pano = s.stitch(imgs)
        used = [int(k) for k in np.asarray(s.component()).ravel()] if status == 0 else []
        runs.append((time.perf_counter() - t, status, used, pano))
    times = [r[0] for r in runs]
    counts = [len(r[2]) for r in runs]
    typical = statistics.median_low(counts)            # a run that used the median count
    status, used, pano = next(r[1:] for r in runs if len(r[2]) == typical)
    return {"status": CV_STATUS.get(status, str(status)),
            "repeatable": len({(r[1], tuple(r[2])) for r in runs}) == 1,
            "used": used, "used_counts": counts,
            "statuses": [CV_STATUS.get(r[1], str(r[1])) for r in runs],
            "runs_used": [r[2] for r in runs],
            "time_s": statistics.median(times), "runs_s": times,
            "pano_size": list(pano.shape[1::-1]) if status == 0 and pano is not None else None,
            "_pano": pano if status == 0 else None}


def _placed_centres(orient, meta):
    """(yaw, pitch) at each photo's placed centre, and the layout's composite (or None)."""
    photos = meta["photos"]
    if HAVE_LAYOUT:
        items = [_composite.CompositeItem(p["path"], k, o["yaw"], o["pitch"], o["roll"],
                                          p["hfov"], p["vfov"], focal_mm=p["focal_mm"])
                 for k, (p, o) in enumerate(zip(photos, orient))]
        opts = _composite.CompositeOptions(full_resolution=True)
        lay = _composite.layout(items, opts)
        image, drawn, _ = _composite.render_report(lay, opts)
        centres = {pl.item.record: (lay.yaw_at(pl.cx), lay.pitch_at(pl.cy)) for pl in drawn}
        return centres, image
    # direct placement: x = unwrapped yaw x px/deg, y = -pitch x px/deg; back again
    ppd = max(p["width"] / p["hfov"] for p in photos)
    mean = hugin.circular_mean(o["yaw"] for o in orient)
    xs = [(mean + hugin.wrap180(o["yaw"] - mean)) * ppd for o in orient]
    ys = [-o["pitch"] * ppd for o in orient]
    return {k: ((x / ppd) % 360.0, -y / ppd) for k, (x, y) in enumerate(zip(xs, ys))}, None


def _errors(centres, meta):
    errs = [_angle(_direction(*centres[k]), _true_direction(p["true"]))
            for k, p in enumerate(meta["photos"]) if k in centres]
    return errs


def run_sims(meta, repeat):
    orient = [p["sensor"] for p in meta["photos"]]
    med, times, (centres, image) = timed(lambda: _placed_centres(orient, meta), repeat)
    errs = _errors(centres, meta)
    return {"used": sorted(centres), "time_s": med, "runs_s": times,
            "error_mean_deg": statistics.fmean(errs), "error_max_deg": max(errs),
            "_image": image}


def run_hybrid(meta, workroot, repeat):
    photos = meta["photos"]

    def once():
        work = tempfile.mkdtemp(dir=workroot)
        ims = [hugin.PtoImage(p["path"], p["width"], p["height"], p["sensor"]["yaw"],
                              p["sensor"]["pitch"], p["sensor"]["roll"], p["hfov"])
               for p in photos]
        pto = hugin.write_pto(ims, os.path.join(work, "set.pto"))
        res = R.refine(pto, os.path.join(work, "hugin"))
        orient = [{"yaw": i.yaw, "pitch": i.pitch, "roll": i.roll} for i in res.images]
        centres, image = _placed_centres(orient, meta)
        return res, centres, image

    med, times, (res, centres, image) = timed(once, repeat)
    errs = _errors(centres, meta)
    return {"used": sorted(centres), "time_s": med, "runs_s": times,
            "error_mean_deg": statistics.fmean(errs), "error_max_deg": max(errs),
            "control_points": res.control_points, "rejected": res.rejected,
            "groups": res.groups, "refined": sum(len(g) for g in res.groups if len(g) > 1),
            "optimised": res.optimised, "_image": image}


# --- the table ----------------------------------------------------------------------------

def _pct(k, n):
    return f"{k}/{n} {100 * k / n:3.0f}%"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default=photosets.DEFAULT_OUT)
    ap.add_argument("--regenerate", action="store_true", help="render the photo sets again")
    ap.add_argument("--seed", type=int, default=1, help="photo sets' seed (with --regenerate)")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--no-hybrid", dest="hybrid", action="store_false")
    ap.add_argument("--save", metavar="DIR", help="write each method's composite there")
    ap.add_argument("--json", metavar="OUT")
    a = ap.parse_args(argv)
    repeat = max(1, a.repeat)
    import cv2

    if a.regenerate or not os.path.exists(os.path.join(a.data, "index.json")):
        photosets.generate(a.data, a.seed, progress=lambda m: print(m, file=sys.stderr))
    with open(os.path.join(a.data, "index.json"), encoding="utf-8") as f:
        index = json.load(f)
    if a.save:
        os.makedirs(a.save, exist_ok=True)
    rows = []
    with tempfile.TemporaryDirectory() as workroot:
        for name in index["sets"]:
            meta = photosets.load(os.path.join(a.data, name))
            print(f"{name} ...", file=sys.stderr)
            row = {"set": name, "rule": meta["rule"], "count": meta["count"],
                   "regions": meta["regions"], "opencv": run_opencv(meta, repeat),
                   "sims": run_sims(meta, repeat)}
            if a.hybrid:
                row["hybrid"] = run_hybrid(meta, workroot, repeat)
            if a.save:
                for old in glob.glob(os.path.join(a.save, f"{name}-*.jpg")):
                    os.remove(old)
                pano = row["opencv"]["_pano"]
                if pano is not None:
                    cv2.imwrite(os.path.join(a.save, f"{name}-opencv.jpg"), pano)
                for key in ("sims", "hybrid"):
                    img = row.get(key, {}).get("_image")
                    if img is not None:
                        img.save(os.path.join(a.save, f"{name}-{key}.jpg"), quality=90)
            for key in ("opencv", "sims", "hybrid"):
                row.get(key, {}).pop("_pano", None)
                row.get(key, {}).pop("_image", None)
            rows.append(row)

    res = {"sets": rows, "repeat": repeat, "data": os.path.relpath(a.data, ROOT),
           "placement": "sims_core.photos.composite.layout" if HAVE_LAYOUT else "direct",
           "opencv": cv2.__version__, "python": platform.python_version(),
           "machine": platform.machine(), "cpus": os.cpu_count(),
           "photo_size": index.get("size"), "seed": index.get("seed")}
    hy = a.hybrid
    head = (f"{'set':10s} {'regions':>7s} | {'OpenCV used':>18s} {'status':>20s} {'time':>7s} | "
            f"{'SIMS used':>12s} {'time':>7s} {'err mean/max':>13s}")
    if hy:
        head += (f" | {'hybrid used':>12s} {'refined':>7s} {'CPs':>4s} {'time':>7s} "
                 f"{'err mean/max':>13s}")
    print(f"photos {index.get('size')}, median of {repeat} runs, OpenCV {cv2.__version__}, "
          f"placement: {res['placement']}, {os.cpu_count()} CPUs")
    print(head)
    print("-" * len(head))
    tot = {"n": 0, "cv": 0, "sims": 0, "hybrid": 0, "refined": 0}
    for r in rows:
        n = r["count"]
        cv, sm = r["opencv"], r["sims"]
        status = cv["status"] + ("" if cv["repeatable"] else "*")
        lo, hi = min(cv["used_counts"]), max(cv["used_counts"])
        spread = f" ({lo}-{hi})" if lo != hi else ""
        line = (f"{r['set']:10s} {len(r['regions']):7d} | "
                f"{_pct(len(cv['used']), n) + spread:>18s} "
                f"{status:>20s} {cv['time_s']:6.2f}s | {_pct(len(sm['used']), n):>12s} "
                f"{sm['time_s']:6.2f}s {sm['error_mean_deg']:5.2f}/{sm['error_max_deg']:5.2f}°")
        tot["n"] += n
        tot["cv"] += len(cv["used"])
        tot["sims"] += len(sm["used"])
        if hy:
            h = r["hybrid"]
            line += (f" | {_pct(len(h['used']), n):>12s} {h['refined']:7d} "
                     f"{h['control_points']:4d} {h['time_s']:6.2f}s "
                     f"{h['error_mean_deg']:5.2f}/{h['error_max_deg']:5.2f}°")
            tot["hybrid"] += len(h["used"])
            tot["refined"] += h["refined"]
        print(line)
    print("-" * len(head))
    line = (f"{'total':10s} {'':7s} | {_pct(tot['cv'], tot['n']):>18s} {'':20s} {'':7s} | "
            f"{_pct(tot['sims'], tot['n']):>12s}")
    if hy:
        line += f" {'':7s} {'':13s} | {_pct(tot['hybrid'], tot['n']):>12s} {tot['refined']:7d}"
    print(line)
    print("regions: connected groups of photos sharing >= "
          f"{int(photosets.LINK_OVERLAP * 100)}% of the smaller one; err: angle between the "
          "placed centre's direction and the true one; refined: photos in groups linked by "
          "control points (the rest keep their sensor placement); OpenCV used: the median run's "
          "count (range over the runs), * = its result varied between runs")
    res["totals"] = tot
    if a.json:
        with open(a.json, "w", encoding="utf-8") as f:
            json.dump(res, f, indent=1)
            f.write("\n")
    return res


if __name__ == "__main__":
    main()
