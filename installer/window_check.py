"""The bundle's `sims-window-check PNG`: opens the real window on the bundled sample walk,
shown (set QT_QPA_PLATFORM=offscreen without a screen), saves a screenshot to PNG and
prints `window shown` once the first window has been drawn. `make bundle-check` runs it."""
import os
import sys


def main() -> int:
    if len(sys.argv) != 2:
        print("usage: sims-window-check OUT.png", file=sys.stderr)
        return 2
    from app.automation import open_window
    from sims_core.resources import resource
    sample = resource("sample_walk")
    win = open_window(sample, os.path.join(sample, "photos"), show=True)
    win.wait()
    print("window shown", flush=True)
    print(win.grab(sys.argv[1]), flush=True)
    win.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
