"""The bundle's one executable, `sims`: the same command line as `pip install`'s, and

    sims --window-check OUT.png

which opens the real window on the bundled sample walk, shown (set QT_QPA_PLATFORM=offscreen
without a screen), prints `window shown` once the first window has been drawn, saves a
screenshot to OUT.png, prints Qt's prefix (which the bundle's qt.conf points into the
bundle: installer/rthook_qt_lazy.py) and exits: `make bundle-check` runs it.
"""
import os
import sys


def window_check(png: str) -> int:
    from app.automation import open_window
    from sims_core.resources import resource
    sample = resource("sample_walk")
    win = open_window(sample, os.path.join(sample, "photos"), show=True)
    win.wait()
    print("window shown", flush=True)
    print(win.grab(png), flush=True)
    from PySide6.QtCore import QLibraryInfo
    print("qt prefix:", QLibraryInfo.path(QLibraryInfo.LibraryPath.PrefixPath), flush=True)
    win.close()
    return 0


def main() -> int:
    if len(sys.argv) >= 2 and sys.argv[1] == "--window-check":
        if len(sys.argv) != 3:
            print("usage: sims --window-check OUT.png", file=sys.stderr)
            return 2
        return window_check(sys.argv[2])
    from sims_core.cli.main import main as cli
    return cli()


if __name__ == "__main__":
    sys.exit(main())
