"""`make bundle-check`: run the one-folder bundle and its download the way a user would, and
print their figures against the goals.

    python installer/bundle_check.py dist/sims [dist/sims-VERSION-linux-ARCH.tar.zst]

With every kernel required to run compiled (SIMS_REQUIRE_COMPILED=1: a kernel left out of
the build would fail the command instead of running 100× slower), the bundled `sims`
decodes the bundled sample walk and a damaged copy of it, processes it with every heading
method and step sensor, sweeps a threshold, composes a viewpoint's photos, and opens the
window (`sims --window-check`, QT_QPA_PLATFORM=offscreen) to a non-blank screenshot. It
checks that the bundle holds the compiled kernels and no numba, LLVM or build tools, that
every library in it finds the libraries it needs, that nothing is written into the bundle,
and it times (median of 3 fresh processes, a fresh user cache each) the first `sims process`
of a 10 MB walk and the launch to the first window. Given the archive, it unpacks it,
installs it with its install.sh into a scratch ~/.local, runs the installed `sims` and the
menu entry's validator, and removes it again. Exits non-zero on the first failure or a
missed goal.
"""
from __future__ import annotations

import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

#: the goals (issue: bundle without numba): folder and download sizes, first runs
GOAL_FOLDER_MB = 260
GOAL_ARCHIVE_MB = 90
GOAL_PROCESS_S = 1.0
GOAL_WINDOW_S = 1.5


def _size(folder):
    return sum(os.path.getsize(os.path.join(d, f)) for d, _, files in os.walk(folder)
               for f in files if not os.path.islink(os.path.join(d, f)))


def _listing(folder):
    return sorted(os.path.join(d, f) for d, _, files in os.walk(folder) for f in files)


def _fail(msg):
    sys.exit(f"bundle-check: {msg}")


def _run(cmd, env, **kw):
    r = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600, **kw)
    if r.returncode != 0:
        _fail(f"{' '.join(map(str, cmd))} failed ({r.returncode}):\n{r.stdout}{r.stderr}")
    return r


def _elf(path):
    try:
        with open(path, "rb") as f:
            return f.read(4) == b"\x7fELF"
    except OSError:
        return False


def _contents(bundle):
    """The compiled kernels are in; numba, llvmlite and the build tools are not."""
    internal = os.path.join(bundle, "_internal")
    kernels = [f for f in os.listdir(os.path.join(internal, "sims_core"))
               if f.startswith("_kernels_aot.") and f.endswith((".so", ".pyd"))]
    if not kernels or not os.path.isfile(os.path.join(internal, "sims_core",
                                                      "_kernels_aot.json")):
        _fail("the bundle has no kernels compiled ahead of time (sims_core/_kernels_aot)")
    unwanted = [p for p in _listing(internal) + [d for d, _, _ in os.walk(internal)]
                if any(part in ("numba", "llvmlite", "setuptools", "pkg_resources",
                                "_distutils_hack") or part.startswith("libllvmlite")
                       for part in os.path.relpath(p, internal).split(os.sep))]
    if unwanted:
        _fail(f"the bundle holds what it should leave out: {unwanted[:5]}")
    print(f"bundle-check: kernels compiled ahead of time: {kernels[0]}; no numba, llvmlite "
          "or setuptools")


def _libraries(bundle):
    """Every library in the bundle finds the libraries it needs (ldd: none 'not found'),
    so no trim took away something still in use."""
    if not sys.platform.startswith("linux") or not shutil.which("ldd"):
        return
    internal = os.path.join(bundle, "_internal")
    env = dict(os.environ, LD_LIBRARY_PATH=internal + os.pathsep
               + os.path.join(internal, "PySide6", "Qt", "lib"))
    missing = {}
    elves = [p for p in _listing(internal) if not os.path.islink(p) and _elf(p)]
    for path in elves:
        out = subprocess.run(["ldd", path], capture_output=True, text=True, env=env).stdout
        lost = [line.split()[0] for line in out.splitlines() if "not found" in line]
        if lost:
            missing[os.path.relpath(path, internal)] = lost
    if missing:
        _fail(f"libraries whose dependencies are not in the bundle or the system: {missing}")
    print(f"bundle-check: {len(elves)} libraries, each finds what it needs")


def _compiled_runs(sims, env, work, sample, records):
    """Every kernel runs compiled: the commands fail on one that would run as Python."""
    env = dict(env, SIMS_REQUIRE_COMPILED="1")
    walk = os.path.join(sample, "walk.dat")
    out = json.loads(_run([sims, "decode", "--json", walk], env, cwd=work).stdout)
    if out["records"] != records or out["skipped_bytes"] != 0:
        _fail(f"decode gave {out}")
    with open(walk, "rb") as f:
        data = bytearray(f.read())
    data[1000:1003] = b"\xab\xab\x00"              # a stray marker: resynchronisation
    data[40_000:40_020] = bytes(20)                # and a lost stretch
    damaged = os.path.join(work, "damaged.dat")
    with open(damaged, "wb") as f:
        f.write(data)
    out = json.loads(_run([sims, "decode", "--json", damaged], env, cwd=work).stdout)
    if not 0 < out["records"] < records or out["skipped_bytes"] == 0:
        _fail(f"decode of the damaged copy gave {out}")
    print(f"bundle-check: sims decode: {records} records; damaged copy: {out['records']} "
          f"records, {out['skipped_bytes']} bytes skipped")
    # every heading method the bundled command offers (its own list, so none is missed)
    helptext = _run([sims, "process", "--help"], env, cwd=work).stdout
    found = re.search(r"--method \{([^}]*)\}", helptext)
    if not found:
        _fail(f"sims process --help names no heading methods:\n{helptext}")
    methods = found.group(1).split(",")
    for method in methods:
        _run([sims, "process", sample, "--method", method, "--json",
              os.path.join(work, f"p-{method}.json")], env, cwd=work)
    for sensor in ("accnorm", "accz"):
        for step in ("threshold", "zero_crossing"):
            _run([sims, "process", sample, "--set", f"step_sensor={sensor}", "--set",
                  f"step_method={step}", "--json", os.path.join(work, "p.json")], env,
                 cwd=work)
    _run([sims, "calibrate", sample, "--setting", "leg_threshold", "--range", "90:130:20",
          "--json", os.path.join(work, "sweep.json")], env, cwd=work)
    png = os.path.join(work, "composite.png")
    _run([sims, "composite", walk, "--photos", os.path.join(sample, "photos"),
          "--viewpoint", "1", "-o", png], env, cwd=work)
    if os.path.getsize(png) < 10_000:
        _fail(f"the composite {png} is blank")
    print(f"bundle-check: every kernel ran compiled: {len(methods)} heading methods, 3 step "
          "sensors, a sweep and a composite")


def _median_time(cmd, env, work, n=3, until=None, lines=None):
    """Median seconds of n fresh processes, each with a fresh user cache; `until` times to
    the first line equal to it instead of to the exit; `lines` gets the last one's output."""
    times = []
    for _ in range(n):
        e = dict(env, XDG_CACHE_HOME=os.path.join(work, f"cache-{time.monotonic_ns()}"))
        start = time.perf_counter()
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True, env=e, cwd=work)
        at = None
        out = []
        for line in proc.stdout:
            out.append(line.rstrip("\n"))
            if until is not None and line.strip() == until and at is None:
                at = time.perf_counter() - start
        err = proc.stderr.read()
        if proc.wait(timeout=600) != 0 or (until is not None and at is None):
            _fail(f"{' '.join(cmd)} failed ({proc.returncode}):\n{err}")
        times.append(at if until is not None else time.perf_counter() - start)
        if lines is not None:
            lines[:] = out
    return statistics.median(times)


def _archive(archive, env, work):
    """Unpack the download, install it with its install.sh into a scratch home, run it,
    remove it: nothing of it is left."""
    home = os.path.join(work, "home")
    os.makedirs(home)
    _run(["tar", "-I", "zstd", "-xf", archive, "-C", work], env)
    (top,) = [d for d in os.listdir(work) if d.startswith("sims-")
              and os.path.isdir(os.path.join(work, d))]
    env = dict(env, HOME=home)
    env.pop("XDG_DATA_HOME", None)
    _run(["sh", os.path.join(work, top, "install.sh")], env)
    local = os.path.join(home, ".local")
    sims = os.path.join(local, "bin", "sims")
    version = _run([sims, "--version"], env, cwd=home).stdout.strip()
    entry = os.path.join(local, "share", "applications", "org.sims.Sims.desktop")
    with open(entry, encoding="utf-8") as f:
        execs = [line for line in f if line.startswith("Exec=")]
    if execs != [f'Exec="{os.path.join(local, "lib", "sims", "sims")}" gui %f\n']:
        _fail(f"the installed menu entry runs {execs}")
    if shutil.which("desktop-file-validate"):
        _run(["desktop-file-validate", entry], env)
    _run(["sh", os.path.join(work, top, "install.sh"), "--remove"], env)
    left = [p for p in _listing(local) if "org.sims" in p or "/lib/sims" in p
            or p.endswith("/bin/sims")]
    if left or os.path.lexists(sims):
        _fail(f"install.sh --remove left {left or [sims]}")
    print(f"bundle-check: the archive installs into ~/.local ({version} from "
          f"{os.path.relpath(sims, home)}, the menu entry valid) and removes cleanly")


def main() -> int:
    bundle = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else "dist/sims")
    archive = os.path.abspath(sys.argv[2]) if len(sys.argv) > 2 else None
    sims = os.path.join(bundle, "sims.exe" if os.name == "nt" else "sims")
    work = tempfile.mkdtemp(prefix="sims-bundle-check-")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME",
                                                            "VIRTUAL_ENV", "NUMBA_CACHE_DIR")}
    env.update(QT_QPA_PLATFORM="offscreen", XDG_CACHE_HOME=os.path.join(work, "cache"),
               PATH="/usr/bin:/bin")

    version = _run([sims, "--version"], env, cwd=work).stdout.strip()
    print(f"bundle-check: {version}")
    _contents(bundle)
    _libraries(bundle)

    sample = os.path.join(bundle, "_internal", "sims_core", "_resources", "sample_walk")
    if not os.path.isfile(os.path.join(sample, "walk.dat")):
        _fail(f"the sample walk is not in the bundle ({sample})")
    with open(os.path.join(sample, "truth.json"), encoding="utf-8") as f:
        records = json.load(f)["records"]       # what the simulator wrote
    before = _listing(bundle)
    _compiled_runs(sims, env, work, sample, records)

    # a 10 MB walk (about 80 minutes) written by the bundle's own simulator
    big = os.path.join(work, "big")
    _run([sims, "simulate", big, "--seed", "3", "--laps", "190", "--no-photos"], env, cwd=work)
    mb = os.path.getsize(os.path.join(big, "walk.dat")) / 1e6
    first_process = _median_time([sims, "process", big, "--json",
                                  os.path.join(work, "big.json")], env, work)
    print(f"bundle-check: first sims process of a {mb:.1f} MB walk: {first_process:.2f} s "
          f"(median of 3 fresh processes; goal under {GOAL_PROCESS_S} s)")

    png = os.path.join(work, "window.png")
    said = []
    first_window = _median_time([sims, "--window-check", png],
                                dict(env, SIMS_REQUIRE_COMPILED="1"), work,
                                until="window shown", lines=said)
    prefix = [line.split(": ", 1)[1] for line in said if line.startswith("qt prefix: ")]
    if not prefix or not os.path.realpath(prefix[0]).startswith(os.path.realpath(bundle)):
        _fail(f"Qt's prefix is not inside the bundle (qt.conf not registered): {prefix}")
    if not os.path.exists(png) or os.path.getsize(png) < 10_000:
        _fail(f"the screenshot {png} is missing or blank")
    print(f"bundle-check: window screenshot: {png} ({os.path.getsize(png)} bytes)")
    print(f"bundle-check: launch to first window: {first_window:.2f} s (median of 3; goal "
          f"under {GOAL_WINDOW_S} s)")
    if _listing(bundle) != before:
        _fail("running the bundle wrote into the bundle's folder")

    folder_mb = _size(bundle) / 1e6
    print(f"bundle-check: bundle folder: {folder_mb:.0f} MB ({bundle}; goal at most "
          f"{GOAL_FOLDER_MB} MB)")
    missed = []
    if archive:
        archive_mb = os.path.getsize(archive) / 1e6
        print(f"bundle-check: download: {archive_mb:.0f} MB ({archive}; goal at most "
              f"{GOAL_ARCHIVE_MB} MB)")
        _archive(archive, env, os.path.join(work, "unpacked"))
        if archive_mb > GOAL_ARCHIVE_MB:
            missed.append(f"download {archive_mb:.0f} MB")
    if folder_mb > GOAL_FOLDER_MB:
        missed.append(f"folder {folder_mb:.0f} MB")
    if first_process >= GOAL_PROCESS_S:
        missed.append(f"first process {first_process:.2f} s")
    if first_window >= GOAL_WINDOW_S:
        missed.append(f"first window {first_window:.2f} s")
    if missed:
        _fail("goals missed: " + ", ".join(missed))
    print("bundle-check: all goals met")
    return 0


if __name__ == "__main__":
    sys.exit(main())
