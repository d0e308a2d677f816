"""The window's subcommands: `sims gui [PATH]`, `sims demo`, `sims report` (SPEC §4).

Qt is imported only inside the functions these subcommands run (the window lives in `app/`),
so `sims --help` and every other subcommand stay light and `sims_core` imports without Qt.
"""
from __future__ import annotations

import json
import os
import sys

from ..errors import SimsError


def _need_qt():
    """SimsError unless the window's libraries are installed (looked up, not imported:
    the core never imports Qt; `app` does, once this says it can)."""
    import importlib.util
    missing = [m for m in ("PySide6", "pyqtgraph", "app")
               if importlib.util.find_spec(m) is None]
    if missing:
        raise SimsError(f"the window needs {', '.join(missing)}, which is not installed; "
                        f"install SIMS with its dependencies (make setup)")


def _open_window(path, photos, first_viewpoint=False):
    _need_qt()
    from app.main import display_problem
    problem = display_problem()
    if problem:
        raise SimsError(problem)
    from app.main import run
    return run(path, photos, first_viewpoint)


def cmd_gui(args) -> int:
    if args.path is not None and not os.path.exists(args.path):
        raise SimsError(f"{args.path}: no such file or folder")
    if args.photos is not None and not os.path.isdir(args.photos):
        raise SimsError(f"{args.photos}: no such folder")
    return _open_window(args.path, args.photos)


def cmd_demo(args) -> int:
    from ..resources import resource
    sample = resource("sample_walk")
    if not os.path.isdir(sample):
        raise SimsError(f"{sample}: the bundled sample walk is missing from this installation")
    return _open_window(sample, os.path.join(sample, "photos"), first_viewpoint=True)


def cmd_report(args) -> int:
    _need_qt()
    os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
    from ..settings import preset
    settings = None
    if args.set or args.method or args.preset:
        settings = preset(args.preset or "default").with_assignments(args.set or [])
        if args.method:
            settings = settings.replace(method=args.method)
    from app.main import quiet_platform_noise
    from app.report import make_report
    quiet_platform_noise()

    def progress(i, n, text):
        print(f"sims report: [{i}/{n}] {text}", file=sys.stderr)

    summary = make_report(args.log, args.photos, args.output, session_path=args.session,
                          settings=settings, progress=progress,
                          record={"site": args.site, "inspector": args.inspector,
                                  "notes": args.notes})
    print(json.dumps(summary))
    return 0


def add_parsers(sub) -> None:
    """Add `gui`, `demo` and `report` to the `sims` command's subparsers."""
    g = sub.add_parser("gui", help="open the window (on a walk folder, log or session)",
                       description="Open the SIMS window. PATH: a walk folder or USB drive "
                                   "(its logs and photos are found), a .dat log, a CSV, or a "
                                   "saved session. Without a display, set "
                                   "QT_QPA_PLATFORM=offscreen.")
    g.add_argument("path", nargs="?", metavar="PATH")
    g.add_argument("--photos", metavar="DIR", help="the walk's photos (default: found beside it)")
    g.set_defaults(func=cmd_gui)

    d = sub.add_parser("demo", help="open the window on the bundled sample walk",
                       description="Open the SIMS window on the sample walk shipped in "
                                   "resources/ (a simulated ten-lap walk with 31 photos).")
    d.set_defaults(func=cmd_demo)

    from ..settings import METHODS, PRESETS
    r = sub.add_parser("report", help="the inspector's walk report as a PDF (offscreen)",
                       description="Make the walk report (route, every viewpoint's composite "
                                   "with its photos, the record's site, inspector and notes, the "
                                   "problems and the settings changed) as a "
                                   "PDF, rendered offscreen by the window's own views. With "
                                   "--session, its settings, categories and floor plan are "
                                   "used.")
    r.add_argument("log", metavar="LOG")
    r.add_argument("--photos", required=True, metavar="DIR")
    r.add_argument("-o", "--output", required=True, metavar="OUT.pdf")
    r.add_argument("--session", metavar="S", help="a saved session (settings, categories, plan)")
    r.add_argument("--method", choices=METHODS, help="heading method")
    r.add_argument("--preset", choices=PRESETS, default=None,
                   help="start from a preset: default or thesis (the thesis's constants)")
    r.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="change a setting (repeatable)")
    r.add_argument("--site", metavar="T", help="the site inspected (the record's head; "
                   "replaces the session's)")
    r.add_argument("--inspector", metavar="T", help="who inspected it")
    r.add_argument("--notes", metavar="T", help="notes on the inspection")
    r.set_defaults(func=cmd_report)
