"""The kernels compiled ahead of time: one extension module, built once, used without numba.

The JIT (`_jit`) compiles each kernel the first time a long walk needs it: about 18 s on a
machine whose numba cache is empty, and numba with LLVM is most of an installer's size.
`build` compiles every kernel SIMS calls, for the signatures it calls them with
(`signatures`), into one module, `sims_core._kernels_aot`, with numba.pycc; a process then
runs them with numba never imported. numba.pycc is marked as pending deprecation, but it
compiles the very source the JIT does, so the two cannot drift apart; porting the loops to
Cython would mean two sources of every kernel (README, dependency notes).

A kernel's source may change after the module was built. The build writes, beside the
module, the SHA-256 of each source file it compiled (`_kernels_aot.json`); a module whose
file has changed since is not used (its kernels fall back to the JIT), so a stale build can
cost speed but never gives another result.

    python -m sims_core._aot_build            # build (make setup runs it)
    python -m sims_core._aot_build --check    # which kernels the build covers, fresh or not

This module names the kernels and finds the build; it imports nothing of SIMS (the JIT
asks it at import), and `_aot_build` compiles.
"""
from __future__ import annotations

import importlib
import json
import os
import sys

NAME = "_kernels_aot"
HERE = os.path.dirname(os.path.abspath(__file__))
SIDECAR = os.path.join(HERE, NAME + ".json")

#: the modules that hold kernels (imported by the build, so every kernel is registered)
MODULES = ("sims_core.formats.walklog_scan", "sims_core.processing.steps",
           "sims_core.processing.heading.state", "sims_core.processing.heading.compass",
           "sims_core.processing.heading.filters", "sims_core.processing.heading.adaptive",
           "sims_core.analysis.sweep", "sims_core.photos.composite")


def signatures() -> dict:
    """{"module:kernel": [numba signature, …]}: every signature SIMS calls a kernel with
    from Python (found by running the whole core suite with the JIT and listing what it
    compiled; `tests/core/test_aot.py` checks that the JIT compiles nothing else). Helpers
    only ever called from other kernels are compiled into their callers."""
    from numba import types as t
    f, b, i = t.float64, t.boolean, t.int64
    F, I, B = t.float64[::1], t.int64[::1], t.boolean[::1]
    I2 = t.int64[:, ::1]
    U8, U8R = t.uint8[::1], t.Array(t.uint8, 1, "C", readonly=True)
    U3, U3R = t.Array(t.uint8, 3, "C"), t.Array(t.uint8, 3, "C", readonly=True)
    none = t.none
    return {
        "sims_core.formats.walklog_scan:_scan": [
            t.Tuple((i, b))(buf, i, i, b, b, I2, I, I) for buf in (U8, U8R)],
        "sims_core.formats.walklog_scan:_pack_runs": [
            none(buf, U8, I2, b) for buf in (U8, U8R)],
        "sims_core.formats.walklog_scan:_keep": [b(i, i, I, b)],
        "sims_core.formats.walklog_scan:_keep_each": [none(i, I, I2, B)],
        "sims_core.formats.walklog_scan:_drop_from_runs": [i(I2, I, I2)],
        "sims_core.processing.steps:_threshold": [
            t.Tuple((i, b))(F, f, f, b, I), t.Tuple((i, b))(F, i, i, b, I)],
        "sims_core.processing.steps:_running_sum": [f(F, f, F)],
        "sims_core.processing.steps:_rising_zero": [t.Tuple((i, f))(F, f, I)],
        "sims_core.processing.steps:_lobes": [t.Tuple((f, b, i, i))(F, F, B, f, b, i, F)],
        "sims_core.processing.heading.state:_begin": [b(F, b, f, f, F, i)],
        "sims_core.processing.heading.state:_interval": [f(F, f)],
        "sims_core.processing.heading.state:_ok": [b(f)],
        "sims_core.processing.heading.state:_skip": [none(F, f)],
        "sims_core.processing.heading.compass:wrap180_scalar": [f(f)],
        "sims_core.processing.heading.compass:nearest_branch": [f(f, f)],
        "sims_core.processing.heading.compass:unwrap_kernel": [none(F, F, F)],
        "sims_core.processing.heading.filters:gyro_kernel": [none(F, F, F, F, F)],
        "sims_core.processing.heading.filters:complementary_kernel": [none(F, F, F, f, F, F)],
        "sims_core.processing.heading.filters:kalman_kernel": [
            none(F, F, F, f, f, f, f, F, F)],
        "sims_core.processing.heading.filters:toggle_kernel": [none(F, F, F, f, b, F, F)],
        "sims_core.processing.heading.filters:compensating_kernel": [
            none(F, F, F, F, F, f, f, F, F)],
        "sims_core.processing.heading.adaptive:_dip_deg": [f(f)],
        "sims_core.processing.heading.adaptive:adaptive_kernel": [none(*([F] * 10))],
        "sims_core.analysis.sweep:_threshold_counts": [none(F, F, F, F, F, F, I)],
        "sims_core.photos.composite:_warp_bilinear": [
            none(U3, src, f, f, f, f, f, f, i, i, i, i) for src in (U3, U3R)],
    }


#: "module:kernel" of every kernel compiled ahead of time: `signatures`' keys, named here
#: without importing numba (tests/core/test_aot.py checks that the two agree)
KERNELS = (
    "sims_core.formats.walklog_scan:_scan", "sims_core.formats.walklog_scan:_pack_runs",
    "sims_core.formats.walklog_scan:_keep", "sims_core.formats.walklog_scan:_keep_each",
    "sims_core.formats.walklog_scan:_drop_from_runs", "sims_core.processing.steps:_threshold",
    "sims_core.processing.steps:_running_sum", "sims_core.processing.steps:_rising_zero",
    "sims_core.processing.steps:_lobes", "sims_core.processing.heading.state:_begin",
    "sims_core.processing.heading.state:_interval", "sims_core.processing.heading.state:_ok",
    "sims_core.processing.heading.state:_skip",
    "sims_core.processing.heading.compass:wrap180_scalar",
    "sims_core.processing.heading.compass:nearest_branch",
    "sims_core.processing.heading.compass:unwrap_kernel",
    "sims_core.processing.heading.filters:gyro_kernel",
    "sims_core.processing.heading.filters:complementary_kernel",
    "sims_core.processing.heading.filters:kalman_kernel",
    "sims_core.processing.heading.filters:toggle_kernel",
    "sims_core.processing.heading.filters:compensating_kernel",
    "sims_core.processing.heading.adaptive:_dip_deg",
    "sims_core.processing.heading.adaptive:adaptive_kernel",
    "sims_core.analysis.sweep:_threshold_counts", "sims_core.photos.composite:_warp_bilinear")


def export_name(qual: str, k: int) -> str:
    """The module's name for signature `k` of kernel `qual` ("module:kernel")."""
    mod, fn = qual.split(":")
    return f"{mod.removeprefix('sims_core.').replace('.', '_')}__{fn}__{k}"


def _source(name: str) -> str:
    """The source file of kernel module `name`, found without importing its packages."""
    return os.path.join(HERE, *name.split(".")[1:]) + ".py"


def source_hashes(modules=MODULES) -> dict:
    """{module: SHA-256 of its source file}."""
    import hashlib      # only when a file's size or time changed: OpenSSL takes 20 ms to load
    out = {}
    for name in modules:
        with open(_source(name), "rb") as fh:
            out[name] = hashlib.sha256(fh.read()).hexdigest()
    return out


def source_stats(modules=MODULES) -> dict:
    """{module: [size, mtime in ns] of its source file}: where both are as at the build,
    the file is taken as unchanged without reading it."""
    out = {}
    for name in modules:
        st = os.stat(_source(name))
        out[name] = [st.st_size, st.st_mtime_ns]
    return out


def load():
    """(the compiled module, {"module:kernel": number of signatures} of the modules whose
    source is unchanged since the build), or (None, {}) when there is no build."""
    try:
        with open(SIDECAR, encoding="utf-8") as fh:
            meta = json.load(fh)
        mod = importlib.import_module(f"sims_core.{NAME}")
    except (OSError, ValueError, ImportError):
        return None, {}
    if getattr(sys, "frozen", False):
        # a bundle (PyInstaller): its modules are in its archive, not source files, and
        # were built together with this module: all of it is fresh
        fresh = set(meta.get("sources", {}))
    else:
        try:
            built = meta.get("stats", {})
            fresh = {m for m, st in source_stats(tuple(meta["sources"])).items()
                     if built.get(m) == st}
            unsure = tuple(m for m in meta["sources"] if m not in fresh)
            if unsure:       # touched, copied or installed since: its content decides
                now = source_hashes(unsure)
                fresh |= {m for m in unsure if now.get(m) == meta["sources"][m]}
        except (OSError, AttributeError, KeyError, TypeError):
            return None, {}
    kernels = {q: int(n) for q, n in meta.get("kernels", {}).items()
               if q.split(":")[0] in fresh}
    return mod, kernels
