"""`make bundle-check`: run the one-folder bundle the way a user would, and print its figures.

    python installer/bundle_check.py dist/sims

Runs the bundled `sims --version`, `sims decode` of the bundled sample walk (once plainly, once
with numba compiling from the first call, which must cache outside the bundle, and once with
no writable cache folder), and
`sims-window-check`, which opens the window on the sample walk (QT_QPA_PLATFORM=offscreen)
and saves a screenshot. Prints the bundle's size and the time from launch to the first window.
Exits non-zero on the first failure.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time


def _size(folder):
    return sum(os.path.getsize(os.path.join(d, f)) for d, _, files in os.walk(folder)
               for f in files if not os.path.islink(os.path.join(d, f)))


def _listing(folder):
    return sorted(os.path.join(d, f) for d, _, files in os.walk(folder) for f in files)


def _run(cmd, env, **kw):
    r = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600, **kw)
    if r.returncode != 0:
        sys.exit(f"bundle-check: {' '.join(cmd)} failed ({r.returncode}):\n{r.stdout}{r.stderr}")
    return r


def main() -> int:
    bundle = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else "dist/sims")
    sims = os.path.join(bundle, "sims.exe" if os.name == "nt" else "sims")
    check = os.path.join(bundle, "sims-window-check" + (".exe" if os.name == "nt" else ""))
    work = tempfile.mkdtemp(prefix="sims-bundle-check-")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME",
                                                            "VIRTUAL_ENV", "NUMBA_CACHE_DIR")}
    env.update(QT_QPA_PLATFORM="offscreen", XDG_CACHE_HOME=os.path.join(work, "cache"),
               PATH="/usr/bin:/bin")

    version = _run([sims, "--version"], env, cwd=work).stdout.strip()
    print(f"bundle-check: {version}")

    sample = os.path.join(bundle, "_internal", "sims_core", "_resources", "sample_walk")
    if not os.path.isfile(os.path.join(sample, "walk.dat")):
        sys.exit(f"bundle-check: the sample walk is not in the bundle ({sample})")
    with open(os.path.join(sample, "truth.json"), encoding="utf-8") as f:
        records = json.load(f)["records"]       # what the simulator wrote
    before = _listing(bundle)
    for label, extra in (("plain", {}), ("compiled", {"SIMS_JIT_MIN_ITEMS": "0"})):
        out = json.loads(_run([sims, "decode", "--json", os.path.join(sample, "walk.dat")],
                              dict(env, **extra), cwd=work).stdout)
        if out["records"] != records or out["skipped_bytes"] != 0:
            sys.exit(f"bundle-check: decode ({label}) gave {out}")
        print(f"bundle-check: sims decode ({label}): {out['records']} records")
    # numba's user-wide cache of a frozen app (see installer/rthook_numba.py), not the bundle
    cache = os.path.join(work, "cache", "numba")
    cached = [f for _, _, files in os.walk(cache) for f in files if f.endswith(".nbi")]
    if not cached:
        sys.exit(f"bundle-check: the compiled decode cached no kernel in {cache}")
    if _listing(bundle) != before:
        sys.exit("bundle-check: running the bundle wrote into the bundle's folder")
    print(f"bundle-check: numba cached {len(cached)} kernel(s) in {cache}, none in the bundle")
    unwritable = os.path.join(work, "not-a-folder")
    open(unwritable, "w").close()
    out = json.loads(_run([sims, "decode", "--json", os.path.join(sample, "walk.dat")],
                          dict(env, SIMS_JIT_MIN_ITEMS="0", XDG_CACHE_HOME=unwritable),
                          cwd=work).stdout)
    if out["records"] != records:
        sys.exit(f"bundle-check: decode without a writable cache gave {out}")
    print("bundle-check: sims decode without a writable cache folder: plain Python, "
          f"{out['records']} records")

    png = os.path.join(work, "window.png")
    start = time.perf_counter()
    proc = subprocess.Popen([check, png], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=env, cwd=work)
    first_window = None
    for line in proc.stdout:
        if line.strip() == "window shown" and first_window is None:
            first_window = time.perf_counter() - start
    err = proc.stderr.read()
    if proc.wait(timeout=600) != 0 or first_window is None:
        sys.exit(f"bundle-check: the bundled window failed ({proc.returncode}):\n{err}")
    from_png = os.path.getsize(png) if os.path.exists(png) else 0
    if from_png < 10_000:
        sys.exit(f"bundle-check: the screenshot {png} is missing or blank ({from_png} bytes)")
    print(f"bundle-check: window screenshot: {png} ({from_png} bytes)")
    print(f"bundle-check: bundle size: {_size(bundle) / 1e6:.0f} MB ({bundle})")
    print(f"bundle-check: time to first window: {first_window:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
