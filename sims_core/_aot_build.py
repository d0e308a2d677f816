"""Compile the kernels ahead of time (`_aot`): `python -m sims_core._aot_build`."""
from __future__ import annotations

import contextlib
import importlib
import json
import os
import sys

from ._aot import (HERE, MODULES, NAME, export_name, load, signatures, source_hashes,
                   source_stats)


@contextlib.contextmanager
def _releasing_the_gil():
    """Compile every export to release the GIL while it runs, as the JIT's kernels do
    (`nogil=True`): pycc has no option for it, and without it the decoder's two threads
    take turns instead of scanning the log's halves at once (0.87 s against 0.50 s for a
    333 MB log). pycc builds its exports with numba's compiler flags; the flag that makes
    the Python wrapper let go of the GIL around the compiled call is set on them here."""
    from numba.pycc import compiler
    plain = compiler.Flags

    class Flags(plain):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            self.release_gil = True

    compiler.Flags = Flags
    try:
        yield
    finally:
        compiler.Flags = plain


def build(output_dir: str = HERE, quiet: bool = False) -> str:
    """Compile every kernel of `signatures` into `output_dir`/_kernels_aot; the folder."""
    import warnings
    from . import _jit
    if not _jit.activate():
        raise RuntimeError("numba is needed to build the kernels ahead of time (and "
                           "SIMS_NO_JIT=1 turns it off)")
    for name in MODULES:
        importlib.import_module(name)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")         # pycc's pending-deprecation notice
        from numba.pycc import CC
    cc = CC(NAME)
    cc.output_dir = output_dir
    cc.verbose = False
    sigs = signatures()
    for qual, variants in sigs.items():
        mod, fn = qual.split(":")
        func = getattr(sys.modules[mod], fn).py_func
        for k, sig in enumerate(variants):
            cc.export(export_name(qual, k), sig)(func)
    with warnings.catch_warnings(), _releasing_the_gil():
        warnings.simplefilter("ignore")
        cc.compile()
    with open(os.path.join(output_dir, NAME + ".json"), "w", encoding="utf-8") as fh:
        json.dump({"sources": source_hashes(), "stats": source_stats(),
                   "kernels": {q: len(v) for q, v in sigs.items()}}, fh, indent=1)
        fh.write("\n")
    if not quiet:
        print(f"kernels compiled ahead of time: {sum(len(v) for v in sigs.values())} "
              f"signatures of {len(sigs)} kernels in {output_dir}")
    return output_dir


def main(argv=None) -> int:
    import argparse
    ap = argparse.ArgumentParser(prog="python -m sims_core._aot_build", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--check", action="store_true", help="say what the build covers")
    a = ap.parse_args(argv)
    if a.check:
        mod, kernels = load()
        if mod is None:
            print("no kernels compiled ahead of time "
                  "(python -m sims_core._aot_build builds them)")
            return 1
        want = signatures()
        stale = sorted(set(want) - set(kernels))
        print(f"{len(kernels)} of {len(want)} kernels compiled ahead of time and fresh"
              + (f"; stale or missing: {', '.join(stale)}" if stale else ""))
        return 1 if stale else 0
    build()
    return 0


if __name__ == "__main__":
    sys.exit(main())
