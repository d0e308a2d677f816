"""Writes docs/accuracy.md: every heading method's loop closure (unit and swing strides side
by side, and the route along the true heading as the strides' floor) and its difference from
the compass beside the thesis's own (§7.6, Figure 77), its heading error and the position
error it leaves, the adaptive method against the better of compass and gyro walk by walk on
each (on the accuracy set and on walks with a stronger interference or another gyro bias),
the step-error curve of the leg threshold and every step detector's count error, on
simulated walks with fixed seeds.

    .venv/bin/python scripts/accuracy.py [--walks 20] [--laps 10] [--hard-walks 10]
                                         [--out docs/accuracy.md]
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from sims_core import sim  # noqa: E402
from sims_core.processing.pipeline import process  # noqa: E402
from sims_core.processing.route import build_route  # noqa: E402
from sims_core.settings import METHODS, Settings, preset  # noqa: E402
from sims_core.processing.steps import detect_steps  # noqa: E402
from sims_core.processing.walk import Walk  # noqa: E402

THESIS = {  # §7.6, Figure 78: loop-closure error as % of path length
    "compass": "≈ 9", "gyro": "≈ 11", "compass2d": "≈ 29", "complementary": "≈ 9",
    "kalman": "≈ 9", "toggle": "≈ 9", "compensating": "≈ 9", "adaptive": "(beyond the thesis)"}
#: §7.6, Figure 77: mean difference (method − compass), percentage points, and its Šidák p
THESIS_DIFF = {"gyro": ("+0.954", "0.949"), "compass2d": ("+21.913", "< 0.001"),
               "complementary": ("+0.052", "0.698"), "kalman": ("+0.030", "0.189"),
               "toggle": ("−0.015", "1.000"), "compensating": ("+0.309", "< 0.001")}
DETECTORS = [("legs", "threshold"), ("accnorm", "threshold"), ("accz", "threshold"),
             ("legs", "zero_crossing"), ("accnorm", "zero_crossing"), ("accz", "zero_crossing")]
#: simulated walks with the disturbances the adaptive method is for
HARD = [("interference 0.3 G", {"interference": 0.3}),
        ("gyro bias 2 °/s (settings −5.2)", {"gyro_bias": 2.0}),
        ("gyro bias 8 °/s (settings −5.2)", {"gyro_bias": 8.0}),
        ("gyro bias 0 °/s and interference 0.3 G", {"gyro_bias": 0.0, "interference": 0.3})]
THRESHOLDS = np.arange(20.0, 241.0, 10.0)
TRUE = "true heading"    # the route along the simulator's true heading: the strides' own error


def loop_table(seeds, laps, tmp, extra=None, thresholds=False):
    """({stride mode, "rms", "pos": {method: [per walk]}}, the detectors' count errors,
    (each walk's |miscount| per threshold, each walk's true steps))."""
    from sims_core.analysis.sweep import threshold_counts
    loop = {mode: {m: [] for m in (*METHODS, TRUE)} for mode in ("unit", "swing")}
    loop["rms"] = {m: [] for m in METHODS}
    loop["pos"] = {m: [] for m in METHODS}
    steps = {d: [] for d in DETECTORS}
    curve, n_steps = [], []
    for seed in seeds:
        out = os.path.join(tmp, f"walk{seed}-{abs(hash(json.dumps(extra or {}))) % 10**6}")
        sim.simulate(out, sim.SimOptions(seed=seed, laps=laps, photos=False, **(extra or {})))
        truth = json.load(open(os.path.join(out, "truth.json")))
        n_true = len(truth["steps"])
        walk = Walk.load(out)
        p = truth["path"]
        true_h = np.interp(walk.t_s, p["t_s"], np.unwrap(np.array(p["heading"]), period=360))
        for mode in ("unit", "swing"):
            base = preset("thesis").replace(stride_mode=mode)
            found = detect_steps(walk, base)
            along = build_route(walk, found, true_h)
            for m in METHODS:
                done = process(walk, base, m, steps=found)
                loop[mode][m].append(done.route.loop_closure_percent)
                if mode == "unit":
                    ref = true_h + (base.declination if m == "compass2d" else 0.0)
                    e = (done.heading - ref + 180.0) % 360.0 - 180.0
                    loop["rms"][m].append(float(np.sqrt(np.mean(e * e))))
                else:
                    d = np.hypot(done.route.x - along.x, done.route.y - along.y)
                    loop["pos"][m].append(100.0 * float(np.sqrt(np.mean(d * d)))
                                          / along.path_length)
            loop[mode][TRUE].append(along.loop_closure_percent)
        if thresholds:
            base = preset("thesis")
            for sensor, method in DETECTORS:
                st = detect_steps(walk, base.replace(step_sensor=sensor, step_method=method))
                steps[(sensor, method)].append(100.0 * (len(st) - n_true) / n_true)
            per = [base.replace(leg_threshold=float(v)) for v in THRESHOLDS]
            curve.append(np.abs(threshold_counts(walk, per) - n_true))
            n_steps.append(n_true)
        print(f"walk seed {seed} {extra or ''}", file=sys.stderr, flush=True)
    return loop, steps, (np.array(curve), np.array(n_steps))


sys.path.insert(0, os.path.join(ROOT, "benchmarks"))
import heading_peers as peers  # noqa: E402
from step_calibration import SENSORS, errors as step_errors, population as step_population  # noqa: E402,E501


def real_recordings(folder):
    """Steps (fixed and auto), U-turns (SIMS and the peers) and the foot loop on the real
    recordings in `folder`, or None when it is not there."""
    if not os.path.isdir(folder):
        return None
    gait = sorted(os.path.join(folder, d) for d in os.listdir(folder) if d.startswith("ipol_"))
    steps = {sensor: (step_errors(gait, sensor, "fixed"), step_errors(gait, sensor, "auto"))
             for sensor in SENSORS}
    turns = peers.real(gait, Settings())
    loops = {}
    foot = os.path.join(folder, "xio_short_walk")
    if os.path.isdir(foot):
        w = Walk.load(foot)
        for name, s in (("default", Settings()), ("thesis", preset("thesis"))):
            p = process(w, s)
            loops[name] = (p.method, p.route.loop_closure_percent)
    return {"gait": [os.path.basename(g) for g in gait], "steps": steps, "turns": turns,
            "foot": loops}


def ms(v):
    v = np.asarray(v)
    return f"{v.mean():.1f} ± {v.std(ddof=1):.1f}"


def no_worse_than_best(loop, method="adaptive"):
    """(walks where `method` <= min(compass, gyro), walks, worst excess pp, max of it %)."""
    a = np.array(loop[method])
    best = np.minimum(loop["compass"], loop["gyro"])
    return int(np.sum(a <= best + 1e-9)), len(a), float(np.max(a - best)), float(a.max())


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--walks", type=int, default=20)
    ap.add_argument("--laps", type=int, default=10)
    ap.add_argument("--hard-walks", type=int, default=10)
    ap.add_argument("--first-seed", type=int, default=100)
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "accuracy.md"))
    ap.add_argument("--real", default=os.path.join(ROOT, "..", "shared", "real"),
                    help="the folder of real recordings (left out when missing)")
    ap.add_argument("--stress-seeds", type=int, default=3)
    ap.add_argument("--gait-trials", metavar="SOURCE",
                    help="a checkout (or git directory) of the IPOL gait data set: its usable "
                         "trials measured too (scripts/gait_trials.py)")
    a = ap.parse_args()
    seeds = list(range(a.first_seed, a.first_seed + a.walks))
    from sims_core import _jit
    _jit.activate()                      # many walks: the compiled kernels pay at once
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        loop, steps, (miss, n_true) = loop_table(seeds, a.laps, tmp, thresholds=True)
        pct = miss / n_true[:, None] * 100.0
        hard = [(name, loop_table(seeds[:a.hard_walks], a.laps, tmp, extra)[0])
                for name, extra in HARD]
        folders = [os.path.join(tmp, f"walk{seed}-{abs(hash(json.dumps({}))) % 10**6}")
                   for seed in seeds]
        found = {sensor: (step_errors(folders, sensor, "fixed"),
                          step_errors(folders, sensor, "auto")) for sensor in SENSORS}
        crowd = step_population(tmp, range(200, 200 + a.walks), 4)
        found_pop = {sensor: (step_errors(crowd, sensor, "fixed"),
                              step_errors(crowd, sensor, "auto")) for sensor in SENSORS}
        stress = peers.simulated(list(range(200, 200 + a.stress_seeds)), 4, tmp)
    real = real_recordings(a.real)
    gait = gait_trial_lines(a.gait_trials) if a.gait_trials else None
    took = time.perf_counter() - t0
    cmd = (f"python scripts/accuracy.py --walks {a.walks} --laps {a.laps} "
           f"--hard-walks {a.hard_walks}")
    if a.gait_trials:
        cmd += " --gait-trials SOURCE"
    lines = [
        "# Accuracy on simulated walks",
        "",
        f"Produced by `{cmd}` (seeds {seeds[0]}–{seeds[-1]}, {a.laps} counter-clockwise laps "
        "around the table each, the thesis's settings (preset thesis) but for the method "
        "and stride mode compared, unless a section says otherwise; each seed is a different walker: "
        "cadence, pace and look before shooting at the photo spots, leg swing and shuffles, "
        f"the rig's iron, the gyro's switch-on bias); it took {took:.0f} s on {platform.machine()} with Python "
        f"{platform.python_version()}. Figures are mean ± one standard deviation over the "
        "walks.",
        "",
        "## Loop closure by heading method (SPEC §2.3, thesis §7.6)",
        "",
        "Distance from the start to the final viewpoint (the photo spot at the start) as a "
        "percentage of the path length; steps from the leg gyroscopes at 110 counts. Unit: one "
        "unit per step (the thesis's); swing: Eq. 6.38, the stride from the leg gyroscope's "
        "swing lobe (the percentage does not depend on `leg_length_m`).",
        "",
        "| method | unit strides (%) | swing strides (%) | − compass, unit (pp) | "
        "− compass, swing (pp) | thesis (%) | thesis − compass (pp, Šidák p) | "
        "heading error, rms (°) | position error from the heading, rms (% of path) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for m in METHODS:
        du = np.mean(np.subtract(loop["unit"][m], loop["unit"]["compass"]))
        dsw = np.mean(np.subtract(loop["swing"][m], loop["swing"]["compass"]))
        th = THESIS_DIFF.get(m)
        thd = f"{th[0]} (p {th[1]})" if th else ("0" if m == "compass" else "—")
        lines.append(f"| {m} | {ms(loop['unit'][m])} | {ms(loop['swing'][m])} | "
                     f"{du:+.2f} | {dsw:+.2f} | {THESIS[m]} | {thd} | "
                     f"{ms(loop['rms'][m])} | {ms(loop['pos'][m])} |")
    lines.append(f"| *{TRUE}* | {ms(loop['unit'][TRUE])} | {ms(loop['swing'][TRUE])} | "
                 "| | | | 0 | 0 |")
    means = {mode: {m: float(np.mean(loop[mode][m])) for m in loop[mode]} for mode in loop}
    lines += [
        "",
        f"*{TRUE}*: the route of the same steps along the simulator's true heading of the "
        "torso (what the compass and gyro measure), the error the strides leave with a "
        "perfect heading. Heading error: every record's heading against that true heading, "
        "over the whole walk; loop closure sees only the part of it tied to the place on "
        "the lap. Position error from the heading: the rms distance between each step's "
        "position along the method's heading and along the true heading (the same steps "
        "and swing strides), so the strides' own error does not enter it.",
        "",
        "The thesis's differences are Figure 77's mean differences (I − J) with I = the "
        "tilt-compensated compass, sign turned so that a positive figure is worse than the "
        "compass. The toggle filter here compares the trapezoid-mean gyro rate in °/s with "
        "t = 3 (`toggle_reading=rate`, the reading §7.5.3 tunes over 0–30 °/s); with "
        "`toggle_reading=change`, Eq. 6.32–6.33 read literally (per-sample change in degrees), "
        "it hardly ever takes the compass and follows the gyro.",
        "",
        "## The adaptive method walk by walk",
        "",
        "Goal (issue 13): on every walk, loop closure no worse than the better of the compass "
        "and the gyro on that walk, and under 3 % of the path on 10-lap walks.",
        "",
        "| walks | strides | adaptive ≤ min(compass, gyro) | worst excess (pp) | "
        "adaptive mean (%) | adaptive worst (%) | compass mean | gyro mean | "
        "true heading mean | true heading ≤ min(compass, gyro) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    sets = [(f"accuracy set ({a.walks})", loop)] + [(f"{name} ({a.hard_walks})", lp)
                                                     for name, lp in hard]
    for name, lp in sets:
        for mode in ("unit", "swing"):
            k, n, excess, worst = no_worse_than_best(lp[mode])
            lines.append(f"| {name} | {mode} | {k}/{n} | {excess:+.2f} | "
                         f"{np.mean(lp[mode]['adaptive']):.2f} | {worst:.2f} | "
                         f"{np.mean(lp[mode]['compass']):.2f} | "
                         f"{np.mean(lp[mode]['gyro']):.2f} | "
                         f"{np.mean(lp[mode][TRUE]):.2f} | "
                         f"{no_worse_than_best(lp[mode], TRUE)[0]}/{n} |")
    for key, what, unit in (("rms", "heading error (rms over every record)", "°"),
                            ("pos", "position error of the steps from the heading (rms "
                             "distance to the same steps along the true heading, swing "
                             "strides, % of the path)", "pp")):
        lines += [
            "",
            f"The same walks by {what}:",
            "",
            f"| walks | adaptive ≤ min(compass, gyro) | worst excess ({unit}) | "
            "adaptive mean | adaptive worst | compass mean | gyro mean |",
            "|---|---|---|---|---|---|---|",
        ]
        for name, lp in sets:
            k, n, excess, worst = no_worse_than_best(lp[key])
            lines.append(f"| {name} | {k}/{n} | {excess:+.2f} | "
                         f"{np.mean(lp[key]['adaptive']):.2f} | {worst:.2f} | "
                         f"{np.mean(lp[key]['compass']):.2f} | "
                         f"{np.mean(lp[key]['gyro']):.2f} |")
    lines += [
        "",
        "## Step-error curve of the leg threshold (SPEC §2.1, thesis §4.8.1.1, Figure 8)",
        "",
        "|detected − true| / true steps (%) by threshold (ADC counts above rest), over the "
        "accuracy set.",
        "",
        "| threshold | " + " | ".join(f"{v:.0f}" for v in THRESHOLDS) + " |",
        "|---|" + "---|" * len(THRESHOLDS),
        "| error (%) | " + " | ".join(f"{v:.2f}" for v in pct.mean(axis=0)) + " |",
        "",
    ]
    good = miss <= miss.min(axis=1, keepdims=True) + 2      # within two steps of its best
    common = THRESHOLDS[good.all(axis=0)]
    mean = pct.mean(axis=0)
    lowest = THRESHOLDS[int(np.argmin(mean))]
    at110 = float(mean[THRESHOLDS == 110.0][0])
    lines += [
        f"Lowest mean error at {lowest:.0f} counts ({mean.min():.2f} %); 110 counts: "
        f"{at110:.2f} %. Thresholds within two steps of every walk's own best count: "
        + (f"{', '.join(f'{v:.0f}' for v in common)} counts, the lowest {common.min():.0f}"
           if len(common) else "none")
        + " (§4.8.1.1 chose 110 counts as \"the lowest common threshold for all "
        "participants\").", ""]
    lines += [
        "## Step count error by detector (SPEC §2.1, thesis §4.8.2)",
        "",
        "(detected − true) / true steps, in %; thresholds at the thesis's calibrated values.",
        "",
        "| sensor | method | error (%) |",
        "|---|---|---|",
    ]
    lines += [f"| {s} | {m} | {ms(steps[(s, m)])} |" for s, m in DETECTORS]
    order = sorted(METHODS, key=means["swing"].get)
    lines += [
        "",
        "## Reading these figures",
        "",
        f"- Ranking by mean loop closure with swing strides, best first: {', '.join(order)}.",
        f"- The 2-D compass is the worst method ({means['unit']['compass2d']:.1f} % with unit "
        f"strides against {means['unit']['compass']:.1f} % for the compass); the thesis "
        "measured 29 %. Its error here comes from the rig's hard and soft iron, which the "
        "raw magnetometer keeps, and from the torso's 5° lean, which Eq. 4.2 does not "
        "compensate.",
        f"- Toggle and compass: {means['unit']['toggle']:.1f} % and "
        f"{means['unit']['compass']:.1f} % (unit strides), as §7.6 found them equal.",
        "- Unit strides put every step at the same length, while the walker shortens the "
        "steps leaving and reaching each photo spot at the same places every lap, so even a "
        "perfect heading leaves a loop-closure error of several percent; swing strides follow "
        "those shorter steps.",
        "- On lap walks the loop closure hardly sees a slow heading drift (each lap still "
        "closes), which is why the gyro does well here even with a wrong bias; what it does "
        "see is heading error tied to the place on the lap (the compass's iron, lag and "
        "interference).",
        f"- With unit strides the true heading itself closes to {means['unit'][TRUE]:.1f} %, "
        "so unit-stride loop closure cannot rank the heading methods: a figure below it (the "
        "gyro's with a wrong bias) is the heading's drift happening to offset the strides' "
        f"error. With swing strides the floor is {means['swing'][TRUE]:.2f} %: the adaptive "
        f"method's {means['swing']['adaptive']:.2f} % and the gyro's "
        f"{means['swing']['gyro']:.2f} % are within a point of it, and which of the two is "
        "lower on a walk is decided by a few tenths.",
        "- The goal's \"on every walk\" asks more than a perfect heading gives: the true "
        "heading itself, with no heading error at all, closes no worse than the better of "
        "compass and gyro on "
        f"{no_worse_than_best(loop['unit'], TRUE)[0]} of {a.walks} walks with unit strides and "
        f"{no_worse_than_best(loop['swing'], TRUE)[0]} of {a.walks} with swing strides (last "
        "column of the walk-by-walk table). On the others the compass's or the gyro's error "
        "happens to cancel part of the strides' own.",
        f"- The adaptive method has the lowest heading error on "
        f"{no_worse_than_best(loop['rms'])[0]} of {a.walks} walks of the accuracy set "
        f"({np.mean(loop['rms']['adaptive']):.1f}° rms against the compass's "
        f"{np.mean(loop['rms']['compass']):.1f}° and the gyro's "
        f"{np.mean(loop['rms']['gyro']):.1f}°), which places every viewpoint: the position "
        f"error it leaves is {np.mean(loop['pos']['adaptive']):.2f} % of the path against the "
        f"gyro's {np.mean(loop['pos']['gyro']):.2f} %. Its loop closure is no worse than the "
        f"better of compass and gyro on {no_worse_than_best(loop['swing'])[0]} of {a.walks} "
        "walks with swing strides: what error it has left is tied to places (it takes the "
        "compass at each photo spot, where the rig's iron turns it by a few degrees), and a "
        "lap walk repeats those places every lap.",
        "",
        "The simulator's noise and gait are models (see `sims_core/sim/`), not the thesis's "
        "participants: the figures are a regression check of SIMS's processing on known "
        "ground truth, not a replication of the thesis's study.",
        "",
    ]
    lines += criterion_lines(loop, a.walks)
    lines += found_lines(found, found_pop, real, a.walks)
    lines += stress_lines(stress, a.stress_seeds)
    lines += real_lines(real)
    lines += gait or ["## The whole gait data set", "",
                      "(not measured this time: give `--gait-trials SOURCE`)", ""]
    os.makedirs(os.path.dirname(a.out), exist_ok=True)
    with open(a.out, "w") as f:
        f.write("\n".join(lines))
    print("\n".join(lines))


def criterion_lines(loop, n):
    """The criterion that replaces "loop closure no worse than the better single sensor on
    every walk" (which even the true heading fails)."""
    rms, pos = loop["rms"], loop["pos"]
    ok_h = sum(a <= min(c, 4.0) for a, c in zip(rms["adaptive"], rms["compass"]))
    ok_p = sum(p <= 1.0 for p in pos["adaptive"])
    return [
        "## The criterion: heading error and the position error it leaves",
        "",
        "On every walk of the accuracy set: the adaptive heading's rms error no more than "
        "the compass's and no more than 4°, and the position error the heading leaves no "
        "more than 1 % of the path; loop closure beside the true heading's own, the floor "
        "the strides leave.",
        "",
        "| walks | heading rms ≤ min(compass, 4°) | worst heading rms (°) | position error "
        "≤ 1 % of the path | worst position error (%) | loop closure, swing (%) | "
        "true heading's (%) |",
        "|---|---|---|---|---|---|---|",
        f"| {n} | {ok_h}/{n} | {max(rms['adaptive']):.2f} | {ok_p}/{n} | "
        f"{max(pos['adaptive']):.2f} | {ms(loop['swing']['adaptive'])} | "
        f"{ms(loop['swing'][TRUE])} |",
        "",
    ]


def found_lines(found, found_pop, real, n):
    lines = [
        "## Steps with levels found from the walk (`step_calibration`)",
        "",
        "|step error| in % of the reference's steps, median and largest, with the thesis's "
        "fixed levels and with the levels found from each walk (SIMS's default; "
        "`scripts/step_calibration.py` measures the same on any folders).",
        "",
        "| walks | sensor | fixed: median, max | auto: median, max |",
        "|---|---|---|---|",
    ]
    sets = [(f"simulated ({n})", found),
            (f"simulated population ({n} walkers, 4 laps)", found_pop)]
    if real is not None:
        sets.append((f"real gait trials ({len(real['gait'])})", real["steps"]))
    for name, per in sets:
        for sensor, (f, au) in per.items():
            lines.append(f"| {name} | {sensor} | {np.median(f):.1f}, {f.max():.1f} | "
                         f"{np.median(au):.1f}, {au.max():.1f} |")
    return lines + [""]


def stress_lines(table, seeds):
    methods = list(next(iter(table.values())))
    lines = [
        "## Heading under stress, beside x-io Fusion and VQF",
        "",
        f"`benchmarks/heading_peers.py` (median of {seeds} walks of 4 laps per kind): the "
        "heading error at the steps against the true heading, rms about each method's own "
        "mean error, degrees. SIMS's default settings (gyro_bias=auto: the offset estimated "
        "from the walk's still periods, applied to the peers' gyro as to SIMS's), the peers "
        "fed the same records (their gyroscope the one vertical axis; the magnetometer as "
        "logged; see the script for the frames).",
        "",
    ]
    return lines + method_table("kind", methods, [
        (kind, [np.median(per[m]) for m in methods]) for kind, per in table.items()]) + [""]


def method_table(first, methods, rows):
    """A Markdown table: a row per (name, a figure per method)."""
    return (["| " + first + " | " + " | ".join(methods) + " |",
             "|---|" + "---|" * len(methods)]
            + [f"| {name} | " + " | ".join(f"{v:.1f}" for v in vals) + " |"
               for name, vals in rows])


def gait_trial_lines(source):
    """The section on every usable trial of the IPOL gait data set (scripts/gait_trials.py)."""
    import gait_trials
    with tempfile.TemporaryDirectory() as tmp:
        folders, skipped = gait_trials.write_trials(gait_trials.Source(source), tmp, 0.01)
        if not folders:
            return ["## The whole gait data set", "", "(no usable trial in the source given)", ""]
        return [
            "## The whole gait data set (scripts/gait_trials.py)",
            "",
            f"The {len(folders)} trials of the IPOL data set five of ../shared/real/ come from "
            f"that lost at most 1 % of any sensor's packets ({len(skipped)} others did), "
            "converted in memory as ../shared/real/ was (the leg gyros' axis found from each "
            "foot's rotation, so it may differ slightly from the official conversion's) and "
            "read from a checkout of the data set, not the project. SIMS's defaults; steps "
            "against the annotated footsteps; U-turn as above.",
            "",
        ] + gait_trials.step_table(folders) + [""] + gait_trials.turn_table(folders) + [""]


def real_lines(real):
    if real is None:
        return ["## Real recordings", "", "(../shared/real/ was not there when this was made)",
                ""]
    ms_ = list(real["turns"][0][1]) if real["turns"] else []
    lines = [
        "## Real recordings (../shared/real/)",
        "",
        "Public recordings by others with real sensors, converted to the rig's log "
        "(../shared/real/README.md); read from there, not copied into the project. U-turn: "
        "|turn − 180°| from 1 s before the annotated turn to 1 s after, degrees, with "
        "gyro_bias=auto.",
        "",
    ]
    rows = [(name, [turn[m] for m in ms_]) for name, turn in real["turns"]]
    if rows:
        rows.append(("mean", [np.mean([t[m] for _, t in real["turns"]]) for m in ms_]))
    lines += method_table("walk", ms_, rows)
    for name, (method, pct) in real["foot"].items():
        lines.append("")
        lines.append(f"Foot loop with no magnetometer (xio_short_walk), {name} settings: "
                     f"{method} heading, loop closure {pct:.1f} % of the path.")
    return lines + [""]


if __name__ == "__main__":
    main()
