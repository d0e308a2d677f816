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
import os
import sys

from ..analysis import metrics
from ..analysis.walk_sweep import parse_range, sweep_walks
from ..output import Outputs
from ..settings import METHODS, PRESETS, preset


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
    parser.add_argument("--preset", choices=PRESETS, default="default",
                        help="the base settings: default or thesis (the thesis's constants)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="change a base setting (repeatable)")


def _say(msg: str) -> None:
    print(f"sims calibrate: {msg}", file=sys.stderr, flush=True)


def run(args) -> dict:
    """Run the sweep of parsed `args`, write the JSON, return a summary dict."""
    from ..analysis import sweep as sw
    sw.check_setting(args.setting)
    values = parse_range(args.range)
    settings = preset(args.preset).with_assignments(args.set or [])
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
