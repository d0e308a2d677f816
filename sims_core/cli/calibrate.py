"""`sims calibrate`: sweep one setting over many walks and write mean ± sd per value.

    sims calibrate WALK_DIRS... --setting NAME --range START:STOP:STEP --json OUT.json
                   [--metric M] [--method M] [--set KEY=VALUE ...]

Each WALK_DIR holds walk.dat and, for the metrics that compare with a reference (step_error,
step_error_percent, turn_error_deg, stability_deg), reference.txt (the ELAN export). A walk
that cannot be read, or lacks the reference its metric needs, is reported on stderr and left
out, as long as one walk remains. The range includes STOP when it falls on the grid. The
JSON is `{"setting", "metric", "method", "values", "mean", "sd", "per_walk": {walk: [...]},
"best": {"value", "mean", "sd"}, ...}` (`sweep.SweepResult.to_dict`); `run` returns a short
summary for stdout.

`add_arguments(parser)` and `run(args)` are the glue the `sims` command uses; bad input
raises SimsError with a one-line message.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

from ..analysis import metrics
from ..errors import SimsError
from ..output import Outputs
from ..settings import METHODS, Settings

#: the most values one sweep may take
MAX_VALUES = 10_000


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of `sims calibrate` (see the module docstring)."""
    parser.add_argument("walks", nargs="+", metavar="WALK_DIR",
                        help="walk folders (walk.dat, and reference.txt for reference metrics)")
    parser.add_argument("--setting", required=True, metavar="NAME",
                        help="the numeric setting to sweep (names in the README)")
    parser.add_argument("--range", required=True, metavar="START:STOP:STEP", dest="range",
                        help="values START, START+STEP, ... up to STOP (inclusive); for a "
                             "negative START write --range=-1.2:-0.6:0.02")
    parser.add_argument("--json", required=True, metavar="OUT.json",
                        help="write the sweep here ('-' for stdout)")
    parser.add_argument("--metric", choices=metrics.METRICS, default=None,
                        help="what to minimise (default: step_error for step-detector "
                             "settings, loop_closure_percent otherwise)")
    parser.add_argument("--method", choices=METHODS, default=None,
                        help="heading method (default: the method the setting tunes, else "
                             "the settings' method)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="change a base setting (repeatable)")


def parse_range(text: str):
    """START:STOP:STEP as values; SimsError for a malformed or unreasonable range."""
    parts = str(text).split(":")
    if len(parts) != 3:
        raise SimsError(f"--range {text!r}: expected START:STOP:STEP, e.g. 50:200:5")
    try:
        start, stop, step = (float(p) for p in parts)
    except ValueError:
        raise SimsError(f"--range {text!r}: START, STOP and STEP must be numbers") from None
    if not all(math.isfinite(v) for v in (start, stop, step)):
        raise SimsError(f"--range {text!r}: START, STOP and STEP must be finite")
    if step <= 0:
        raise SimsError(f"--range {text!r}: STEP must be positive")
    if start > stop:
        raise SimsError(f"--range {text!r}: START must not exceed STOP")
    span = (stop - start) / step
    if not math.isfinite(span) or span + 1 > MAX_VALUES:
        if not math.isfinite(span):
            raise SimsError(f"--range {text!r}: too many values; at most {MAX_VALUES} "
                            f"(use a larger STEP)")
        raise SimsError(f"--range {text!r}: {math.floor(span + 1e-9) + 1} values; at most "
                        f"{MAX_VALUES} (use a larger STEP)")
    import numpy as np
    n = int(math.floor(span + 1e-9)) + 1
    values = start + step * np.arange(n)
    # print-friendly values: 1.05 rather than 1.0500000000000003
    return np.array([float(f"{v:.12g}") for v in values])


def _say(msg: str) -> None:
    print(f"sims calibrate: {msg}", file=sys.stderr, flush=True)


def run(args) -> dict:
    """Run the sweep of parsed `args`, write the JSON, return a summary dict."""
    from ..analysis import sweep as sw
    sw.check_setting(args.setting)
    values = parse_range(args.range)
    settings = Settings().with_assignments(args.set or [])
    metric = args.metric or sw.default_metric(args.setting)
    # checks the setting, metric, method and every value before any walk is read
    plan = sw.plan_sweep(args.setting, values, metric, settings, args.method)
    guard = Outputs()
    for path in args.walks:
        for name in ("", "walk.dat", "reference.txt"):
            guard.add_input(os.path.join(path, name) if name else path)
    if isinstance(settings.mag_calibration, str):
        guard.add_input(settings.mag_calibration)
    if args.json not in (None, "-"):
        guard.check(args.json)

    out = sweep_walks(args.walks, args.setting, values, plan.metric, settings, args.method,
                      say=_say)
    _write(out, args.json, guard)
    best = out["best"]
    return {"setting": out["setting"], "metric": out["metric"], "method": out["method"],
            "values": len(values), "walks": len(out["walks"]), "skipped": len(out["skipped"]),
            "best": best, "path": out["path"], "json": args.json,
            "elapsed_s": out["elapsed_s"]}


def sweep_walks(walks, setting: str, values, metric: str | None = None,
                settings: Settings | None = None, method: str | None = None,
                say=None, progress=None) -> dict:
    """The dict `sims calibrate --json` writes: the sweep of `setting` over `values` on the
    walk folders `walks`, with the walks left out (`skipped`) and the time it took. `say`
    gets one-line notes (a walk skipped); `progress(i, n, name)` follows each walk and may
    raise to stop the sweep (the window's cancel). SimsError when nothing could be scored."""
    import numpy as np
    from ..analysis import evaluation as ev
    from ..analysis import sweep as sw
    say = say or (lambda msg: None)
    settings = settings or Settings()
    values = np.asarray(values, dtype=np.float64)
    plan = sw.plan_sweep(setting, values, metric, settings, method)
    need_ref = plan.metric in ev.REFERENCE_METRICS
    cases, skipped = [], []
    names = ev.unique_names(walks)
    for path, name in zip(walks, names):
        try:
            cases.append(sw.load_case(path, name, need_reference=need_ref))
        except SimsError as e:
            skipped.append({"walk": name, "reason": str(e)})
            say(f"skipping {name}: {e}")
    if not cases:
        raise SimsError(f"no walk could be used ({len(skipped)} skipped; the first: "
                        f"{skipped[0]['reason']})" if skipped else "no walks given")
    for note in plan.notes:
        say(note)

    t0 = time.perf_counter()
    last = [t0]

    def step(i, n, name):
        now = time.perf_counter()
        say(f"[{i}/{n}] {name} ({now - last[0]:.2f} s)")
        last[0] = now
        if progress is not None:
            progress(i, n, name)

    def failed(name, err):
        skipped.append({"walk": name, "reason": str(err)})
        say(f"skipping {name}: {err}")

    result = sw.sweep(cases, setting, values, plan.metric, settings, method,
                      progress=step, on_error=failed)
    for note in result.notes[len(plan.notes):]:
        say(note)
    out = result.to_dict()
    out["skipped"] = skipped
    out["elapsed_s"] = round(time.perf_counter() - t0, 3)
    if out["best"] is None or out["best"].get("value") is None:
        raise SimsError(f"no walk could be scored: {plan.metric} is undefined for every walk "
                        f"and value" + (f" ({result.notes[-1]})" if result.notes else "")
                        + "; nothing was written")
    return out


def cmd_calibrate(args) -> int:
    """`sims calibrate`: run, print the summary JSON on stdout."""
    summary = run(args)
    if args.json not in (None, "-"):
        print(json.dumps(summary))
    return 0


def _write(obj, path, guard) -> None:
    text = json.dumps(obj, indent=1)
    if path in (None, "-"):
        print(text)
        return
    guard.write_text(path, text + "\n")
