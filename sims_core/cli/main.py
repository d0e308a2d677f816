"""The `sims` command (SPEC §4): the automation contract over the core.

Every subcommand exits 0 on success and non-zero with a one-line message on stderr on
failure; bad input never prints a traceback. JSON goes to stdout (or the named file),
progress and warnings to stderr.
"""
from __future__ import annotations

import argparse
import json
import os
import sys

from .. import __version__
from ..errors import SimsError


def _warn(msg: str) -> None:
    print(f"sims: {msg}", file=sys.stderr)


def _guard(args, settings=None):
    """The command's outputs, guarded against every file and folder it reads."""
    from ..output import Outputs, walk_inputs
    out = Outputs(inputs=walk_inputs(
        getattr(args, "log", None), settings,
        [getattr(args, name, None) for name in ("reference", "settings", "recording",
                                                 "session")]))
    photos = getattr(args, "photos", None)
    if photos:
        out.add_folder(photos)
    return out


def cmd_decode(args) -> int:
    from ..formats import csvexport
    from ..processing.walk import damage_notes
    from ..formats.walklog import decode_file

    log = args.log
    if os.path.isdir(log) and os.path.exists(os.path.join(log, "walk.dat")):
        log = os.path.join(log, "walk.dat")
    out = _guard(args)
    if args.output:
        out.check(args.output)
    from ..formats.walklog import without_repeats
    result, repeats = without_repeats(decode_file(log), log)
    for note in damage_notes(log, result) + repeats:
        _warn(note)
    if args.output:
        csvexport.write_csv(result.records, args.output, outputs=out)
    summary = result.summary()
    if args.json:
        summary.pop("bytes")
        print(json.dumps(summary))
    else:
        print(f"{args.log}: {summary['records']} records, {summary['skipped_bytes']} bytes "
              f"skipped in {len(summary['gaps'])} gap(s), {summary['partial_bytes']} bytes "
              f"in a partial last block" + (f"; CSV written to {args.output}" if args.output else ""))
    return 0


def _settings_from(args):
    from ..settings import load, preset
    if getattr(args, "settings", None) and getattr(args, "preset", None):
        raise SimsError("--preset and --settings: give one (a settings file may name its own "
                        "preset)")
    base = (load(args.settings) if getattr(args, "settings", None)
            else preset(getattr(args, "preset", None) or "default"))
    s = base.with_assignments(args.set or [])
    if getattr(args, "method", None):
        s = s.replace(method=args.method)
    return s


def cmd_process(args) -> int:
    from ..analysis.walk_json import process_json
    from ..processing.steps import route_unit
    from ..processing.pipeline import process
    from ..processing.walk import Walk

    from ..processing import correction

    settings = _settings_from(args)
    constraints = correction.Constraints(closed=bool(args.closed))
    for text in args.pin or []:
        constraints = constraints.pin(*correction.parse_pin(text))
    for text in args.same or []:
        constraints = constraints.same_place(*correction.parse_same(text))
    out_guard = _guard(args, settings)
    if args.json not in (None, "-"):
        out_guard.check(args.json)
    walk = Walk.load(args.log)
    p = process(walk, settings)
    if constraints:
        try:
            correction.check(p.route, constraints)
        except SimsError as e:
            raise SimsError(f"{args.log}: {e}") from None
    evaluation = None
    if args.reference:
        from ..analysis.evaluation import evaluate
        from ..formats.elan import read_elan
        evaluation = evaluate(p, read_elan(args.reference))
        for note in evaluation.get("notes", []):
            _warn(note)
    match = None
    if args.photos:
        from ..photos import photowalk
        match = photowalk.match_folder(walk, args.photos, settings)
        for problem in match.problems:
            _warn(problem)
        for note in match.notes:
            _warn(note)
    if constraints:         # after the evaluation, which is of the route as walked
        p = correction.apply(p, constraints)
    for note in p.notes:
        _warn(note)
    out = process_json(p, evaluation, match, args.photos)
    _write_json(out, args.json, out_guard)
    if args.json not in (None, "-"):
        r = p.walked
        unit = route_unit(settings)
        line = (f"{walk.source}: {len(walk)} records, {walk.duration_s:.0f} s; method "
                f"{p.method}: {len(r.steps)} steps, path {r.path_length:.1f} {unit}, "
                f"{len(r.viewpoints)} viewpoints, loop closure {r.loop_closure_error:.2f} "
                f"{unit} ({r.loop_closure_percent:.1f} % of the path)")
        if r.steps.calibration is not None:
            line += "; " + r.steps.calibration.describe().replace(
                " (step_calibration=auto)", "")
        if p.correction is not None:
            res = [c.residual for c in p.correction.residuals]
            line += (f"; corrected with {len(res)} constraint{'s' if len(res) > 1 else ''} "
                     f"(in {p.units}; largest residual {max(res):.2f} {p.units})")
        if match is not None:
            line += (f"; photos: {len(match.pairs)} matched, offset "
                     + ("unknown" if match.offset_s is None else f"{match.offset_s:.1f} s"))
        if evaluation is not None:
            parts = []
            if evaluation.get("step_error") is not None:
                parts.append(f"step error {evaluation['step_error']:+d}")
            if evaluation.get("turn_error_deg") is not None:
                parts.append(f"turn error {evaluation['turn_error_deg']:.1f}°")
            if parts:
                line += "; against the reference: " + ", ".join(parts)
        print(line + f"; JSON in {args.json}", file=sys.stderr)
    return 0


def dumps_readable(obj) -> str:
    """JSON with one top-level key a line, each value on its line: nearly as easy to read
    as indented JSON, and written by the json module's C encoder, which indentation turns
    off (indented, the result of a 10 MB walk took 0.35 s more)."""
    if not isinstance(obj, dict) or not obj:
        return json.dumps(obj)
    return ("{\n" + ",\n".join(f" {json.dumps(str(k))}: {json.dumps(v)}"
                                for k, v in obj.items()) + "\n}")


def _write_json(obj, path, outputs):
    text = dumps_readable(obj)
    if path in (None, "-"):
        print(text)
        return
    outputs.write_text(path, text + "\n")


def _walk_and_photos(args, settings):
    """Process the walk and match its photos (the start of composite and tag)."""
    from ..photos import photowalk
    from ..processing.pipeline import process
    from ..processing.walk import Walk

    walk = Walk.load(args.log)
    processed = process(walk, settings)
    match = photowalk.match_folder(walk, args.photos, settings)
    for problem in match.problems:
        _warn(problem)
    if not match.pairs:
        raise SimsError(f"{args.photos}: no photo matches a snapshot of {args.log}"
                        + (f" ({match.notes[-1]})" if match.notes else ""))
    return processed, match


def cmd_composite(args) -> int:
    from ..photos import photowalk
    from ..photos.composite import CompositeOptions, composite

    if args.refine and not args.pto:
        raise SimsError("--refine needs --pto OUT.pto (the project to refine)")
    settings = _settings_from(args)
    guard = _guard(args, settings)
    guard.check(args.output)
    placements = guard.sibling(args.output, ".json")
    targets = {os.path.abspath(args.output), os.path.abspath(placements)}
    if args.pto:
        guard.check(args.pto)
        if args.refine:
            guard.sibling(args.pto, "-refined.pto")
        if os.path.abspath(args.pto) in targets:
            raise SimsError(f"{args.pto}: is also the composite's own output; name another file")
        if not os.path.isdir(os.path.dirname(os.path.abspath(args.pto))):
            raise SimsError(f"{args.pto}: its folder does not exist")
    processed, match = _walk_and_photos(args, settings)
    items = photowalk.viewpoint_items(processed, match, args.viewpoint)
    options = CompositeOptions(canvas_width=args.width, highlight_category=args.highlight,
                               border_px=args.border, full_resolution=args.full_resolution)

    def progress(i, n, name):
        print(f"sims composite: [{i}/{n}] {os.path.basename(str(name))}", file=sys.stderr)

    result = composite(items, args.output, options, progress=progress, outputs=guard)
    for note in result.get("notes", []):
        _warn(note)
    summary = {"output": args.output, "placements": os.path.splitext(args.output)[0] + ".json",
               "viewpoint": args.viewpoint, "images": len(result["images"]),
               "canvas": result["canvas"]}
    if args.pto:
        from ..photos.hugin import PtoImage, write_pto
        from ..photos.exif import read_photo
        images = []
        for it in items:
            info = read_photo(it.path)
            if it.hfov is not None:
                images.append(PtoImage(it.path, info.width, info.height, it.yaw, it.pitch,
                                       it.roll, it.hfov))
        summary["pto"] = write_pto(images, args.pto, outputs=guard)
        if args.refine:
            import tempfile
            from ..errors import read_bytes
            from ..photos.hugin_refine import refine
            with tempfile.TemporaryDirectory(prefix="sims-hugin-") as work:
                r = refine(args.pto, work)
                refined = guard.write_bytes(guard.sibling(args.pto, "-refined.pto"),
                                            read_bytes(r.pto))
            summary["refined"] = {
                "pto": refined, "control_points": r.control_points, "optimised": r.optimised,
                "linked_groups": [list(g) for g in r.groups],
                "corrections_deg": [[round(float(v), 3) for v in c] for c in r.corrections],
                "control_point_error_deg": {"before": [round(float(v), 3) for v in r.error_before_deg],
                                            "after": [round(float(v), 3) for v in r.error_after_deg]}}
    print(json.dumps(summary))
    return 0


def cmd_tag(args) -> int:
    from ..photos import photowalk
    from ..photos.tagging import tag_folder

    settings = _settings_from(args)
    guard = _guard(args, settings)
    guard.check_folder(args.output)
    processed, match = _walk_and_photos(args, settings)
    pairs = photowalk.readings(processed, match)

    def progress(i, n, name):
        print(f"sims tag: [{i}/{n}] {name}", file=sys.stderr)

    reports = tag_folder(pairs, args.output, progress=progress, outputs=guard)
    failed = [r for r in reports if not r.ok]
    for r in failed:
        _warn(r.problem if str(r.src) in str(r.problem) else f"{r.src}: {r.problem}")
    print(json.dumps({"output": args.output, "tagged": len(reports) - len(failed),
                      "failed": [os.path.basename(str(r.src)) for r in failed],
                      "unmatched_photos": list(match.unmatched_photos)}))
    if failed:
        _warn(f"{len(failed)} of {len(reports)} cop{'y' if len(reports) == 1 else 'ies'} "
              f"failed: {', '.join(os.path.basename(str(r.src)) for r in failed[:10])}"
              + ("…" if len(failed) > 10 else ""))
        return 1
    return 0


def cmd_magcal(args) -> int:
    from ..processing.heading.magcal import MagCalibration

    guard = _guard(args)
    guard.check(args.output)
    cal = MagCalibration.fit_file(args.recording)
    cal.to_json(args.output, outputs=guard)
    print(json.dumps({"output": args.output, "samples": int(cal.samples),
                      "hard_iron_g": [round(float(v), 5) for v in cal.hard_iron],
                      "field_g": round(float(cal.field_g), 5),
                      "residual": round(float(cal.residual), 5)}))
    return 0


def cmd_simulate(args) -> int:
    from .. import sim

    summary = sim.run(args)
    print(json.dumps(summary))
    return 0


def _settings_args(parser) -> None:
    from ..settings import PRESETS
    parser.add_argument("--preset", choices=PRESETS, default=None,
                        help="start from a preset: default (what measured best) or thesis "
                             "(the thesis's own constants)")
    parser.add_argument("--set", action="append", metavar="KEY=VALUE",
                        help="change a setting (repeatable); names in the README")
    parser.add_argument("--settings", metavar="FILE.json", help="start from saved settings")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="sims", description="SIMS: map where indoor photos were taken from a sensor rig's walk.")
    p.add_argument("--version", action="version", version=f"sims {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    d = sub.add_parser("decode", help="decode a walk log to the thesis's CSV; report damage",
                       description="Decode a .dat walk log (SPEC §1.1). Every intact record is "
                                   "kept; damaged bytes are skipped and reported.")
    d.add_argument("log", metavar="LOG.dat")
    d.add_argument("-o", "--output", metavar="OUT.csv", help="write the decoded CSV here")
    d.add_argument("--json", action="store_true",
                   help='print {"records", "partial_bytes", "skipped_bytes", "gaps"} as JSON')
    d.set_defaults(func=cmd_decode)

    from ..settings import METHODS
    pr = sub.add_parser("process", help="the whole pipeline, headless: steps, heading, route",
                        description="Process a walk (a .dat log, its CSV export, a snapshot "
                                    "CSV or a folder holding walk.dat) and write the JSON of "
                                    "SPEC §4.")
    pr.add_argument("log", metavar="LOG.dat")
    pr.add_argument("--photos", metavar="DIR", help="the walk's photos")
    pr.add_argument("--method", choices=METHODS, help="heading method (default: settings)")
    _settings_args(pr)
    pr.add_argument("--reference", metavar="ELAN.txt",
                    help="evaluate against reference annotations (ELAN export)")
    pr.add_argument("--pin", action="append", metavar="I=X,Y",
                    help="viewpoint I (0-based) is really at X, Y metres (x east, y north; "
                         "repeatable): the route is solved again to meet it")
    pr.add_argument("--closed", action="store_true",
                    help="the walk ends where it began: the route is solved again to close")
    pr.add_argument("--same", action="append", metavar="I=J",
                    help="viewpoints I and J are the same spot (repeatable)")
    pr.add_argument("--json", metavar="OUT.json", default="-",
                    help="write the JSON here (default: stdout)")
    pr.set_defaults(func=cmd_process)

    from . import calibrate as calibrate_cli
    ca = sub.add_parser("calibrate", help="sweep a setting across walks: mean ± sd of an error",
                        description="Sweep one numeric setting over a range across many walk "
                                    "folders (each with walk.dat and reference.txt) and report "
                                    "the error per value and the best value (thesis Figures "
                                    "7-12, 66-75).")
    calibrate_cli.add_arguments(ca)
    ca.set_defaults(func=calibrate_cli.cmd_calibrate)

    co = sub.add_parser("composite", help="compose a viewpoint's photos by their orientation",
                        description="Arrange the photos of one viewpoint on a yaw/pitch canvas "
                                    "by their recorded orientation alone (SPEC §2.5): no image "
                                    "processing, originals untouched. Writes OUT.png and the "
                                    "placements in OUT.json beside it.")
    co.add_argument("log", metavar="LOG.dat")
    co.add_argument("--photos", required=True, metavar="DIR")
    co.add_argument("--viewpoint", type=int, required=True, metavar="N",
                    help="0-based, in the order of sims process's viewpoints")
    co.add_argument("-o", "--output", required=True, metavar="OUT.png")
    co.add_argument("--width", type=int, default=2000, help="canvas width in px (default 2000)")
    co.add_argument("--highlight", type=int, choices=(1, 2, 3, 4), metavar="CATEGORY",
                    help="bring photos of this category forward")
    co.add_argument("--border", type=int, default=0, metavar="PX",
                    help="category-coloured border beneath the photos")
    co.add_argument("--full-resolution", action="store_true",
                    help="decode at full resolution (the sharpest photo's own scale)")
    co.add_argument("--pto", metavar="OUT.pto",
                    help="also write a Hugin project of the set, positioned by the sensors")
    co.add_argument("--refine", action="store_true",
                    help="with --pto: refine it with Hugin's cpfind --prealigned and "
                         "autooptimiser where photos overlap (OUT-refined.pto)")
    _settings_args(co)
    co.set_defaults(func=cmd_composite, method=None)

    tg = sub.add_parser("tag", help="write copies of the photos with their sensor readings",
                        description="Write tagged copies of the walk's matched photos (SPEC "
                                    "§2.6): GPSImgDirection (magnetic), CameraElevationAngle, "
                                    "SubjectDistance, the thesis's description string, the "
                                    "whole reading as JSON and XMP Photo Sphere pose fields. "
                                    "The originals are never written; the copies' image data "
                                    "is byte-identical.")
    tg.add_argument("log", metavar="LOG.dat")
    tg.add_argument("--photos", required=True, metavar="DIR")
    tg.add_argument("-o", "--output", required=True, metavar="OUTDIR")
    _settings_args(tg)
    tg.set_defaults(func=cmd_tag, method=None)

    mc = sub.add_parser("magcal", help="fit a magnetometer calibration to a rotation recording",
                        description="Fit hard- and soft-iron correction (a least-squares "
                                    "ellipsoid) to a recording of the rig turned through many "
                                    "orientations; use it with --set mag_calibration=FILE.")
    mc.add_argument("recording", metavar="RECORDING.dat")
    mc.add_argument("-o", "--output", required=True, metavar="CAL.json")
    mc.set_defaults(func=cmd_magcal)

    from . import gui, live
    gui.add_parsers(sub)
    live.add_parsers(sub)

    from .. import sim
    s = sub.add_parser("simulate", help="write a synthetic walk with photos and ground truth",
                       description="Simulate the rig on a walk around a table (or a corridor): "
                                   "walk.dat, photos/, reference.txt (ELAN) and truth.json.")
    sim.add_arguments(s)
    s.set_defaults(func=cmd_simulate)
    return p


def main(argv=None) -> int:
    if os.environ.get("SIMS_DEBUG") != "1":
        # numpy's and Pillow's warnings are not messages for a user: what a user should know
        # reaches stderr as one line through _warn (SIMS_DEBUG=1 shows them)
        import warnings
        warnings.simplefilter("ignore")
    parser = build_parser()
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv:
        argv = ["gui"]  # bare `sims` opens the window (SPEC §4)
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return 2
    try:
        return args.func(args)
    except SimsError as e:
        _warn(str(e))
        return 1
    except KeyboardInterrupt:
        _warn("interrupted")
        return 130
    except BrokenPipeError:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except OSError as e:  # writing the output failed (a full disk, a closed stream)
        _warn(f"cannot write the output: {e.strerror or e}")
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
