"""Optional compilation of the core's sequential loops with numba, loaded only when it pays.

Kernels are written once, in the subset of Python that numba compiles, and decorated with
`kernel`. They run as plain Python until a call passes an array of at least `MIN_ITEMS`
items: then numba is imported, every kernel of the loaded `sims_core` modules is swapped for
its compiled form (so compiled kernels call compiled kernels), and from then on every call
in the process is compiled. Importing numba and loading the cached machine code costs about
a second; plain Python decodes and processes the bundled sample walk in a fraction of that,
so small inputs never pay it. The results are identical either way: the tests compare the
two through `.py_func`.

Where the kernels were compiled ahead of time (`_aot`: an extension module built by
`make setup` or the installer), a kernel runs its compiled form from the first call, small
input or large, and numba is never imported; an argument of a type the build did not
compile for falls back to the JIT (or, without numba, to Python, counted in `fallbacks`).

SIMS_NO_JIT=1 keeps everything plain Python (the compiled module too: mutation testing
runs the source); SIMS_JIT_MIN_ITEMS=N moves the threshold (0 compiles from the first
call); SIMS_NO_AOT=1 leaves the compiled module aside. SIMS_REQUIRE_COMPILED=1 makes a
kernel that would run as plain Python raise `NotCompiled` instead (the bundle's check:
a kernel left out of the build would otherwise cost 100× unnoticed).
"""
from __future__ import annotations

import functools
import importlib.util
import os
import sys
import threading

DISABLED = os.environ.get("SIMS_NO_JIT") == "1"
#: numba is installed (it is a declared dependency) and not disabled; nothing imported yet
HAVE_JIT = not DISABLED and importlib.util.find_spec("numba") is not None
#: a call passing an array of this many items or more switches to compiled. The decoder's
#: plain-Python scan costs about 0.55 µs a byte and loading numba with its cached kernels
#: about 0.9 s, so a 1 MB log (15,000 records) is near the break-even; the heading and step
#: kernels cost 1-4 µs a record in Python, so they switch later than they would pay, but by
#: then the decoder has switched. Heavy work over many small inputs (sweeps) calls
#: `activate` itself. Figures: `benchmarks/startup.py`.
MIN_ITEMS = int(os.environ.get("SIMS_JIT_MIN_ITEMS", 1_000_000))
#: a kernel about to run as plain Python raises NotCompiled (see the module's notes)
REQUIRE_COMPILED = os.environ.get("SIMS_REQUIRE_COMPILED") == "1"


class NotCompiled(RuntimeError):
    """A kernel would have run as plain Python where SIMS_REQUIRE_COMPILED=1 forbids it."""

_numba = None
_active = False
_lock = threading.Lock()
_aot = None                  # (module, {"module:kernel": signatures}) once looked for
#: calls of a kernel the compiled module holds that it did not take ("module:kernel": n)
fallbacks: dict = {}


def aot():
    """(the module of kernels compiled ahead of time, the kernels it holds fresh), or
    (None, {}) (`_aot.load`); looked for once."""
    global _aot
    if _aot is None:
        if DISABLED or os.environ.get("SIMS_NO_AOT") == "1":
            _aot = (None, {})
        else:
            from . import _aot as build
            _aot = build.load()
    return _aot


def compiled_available(k) -> bool:
    """Whether kernel `k` runs compiled in this process (numba, or compiled ahead of time):
    code that picks between a kernel and a library routine (the composite's warp) asks."""
    return HAVE_JIT or (isinstance(k, Kernel) and bool(k.ahead()))


def aot_ready() -> bool:
    """Whether every kernel SIMS calls is compiled ahead of time and fresh: nothing to
    compile or load (the window's warm-up has nothing to do)."""
    mod, kernels = aot()
    if mod is None:
        return False
    from . import _aot as build
    return set(build.KERNELS) <= set(kernels)


class Kernel:
    """A kernel that runs as Python until a large input switches the process to compiled."""

    def __init__(self, fn, inline: bool):
        functools.update_wrapper(self, fn)
        self.py_func = fn
        self._inline = inline
        self._compiled = None
        self._ahead = None       # the compiled-ahead forms, one per signature built
        self.qualname = f"{fn.__module__}:{fn.__name__}"

    def ahead(self) -> list:
        """The forms of this kernel compiled ahead of time ([] where there are none)."""
        if self._ahead is None:
            mod, kernels = aot()
            n = kernels.get(self.qualname, 0)
            from . import _aot as build
            self._ahead = [getattr(mod, build.export_name(self.qualname, k))
                           for k in range(n)] if mod is not None else []
        return self._ahead

    def compiled(self):
        """The numba dispatcher of this kernel (created on first use; compiled lazily)."""
        if self._compiled is None:
            opts = {"inline": "always"} if self._inline else {}
            self._compiled = _numba.njit(cache=True, nogil=True, **opts)(self.py_func)
        return self._compiled

    def __call__(self, *args):
        if not _active:
            ahead = self.ahead()
            for f in ahead:
                try:
                    return f(*args)
                except TypeError:        # not the types this form was compiled for
                    continue
            if ahead:
                fallbacks[self.qualname] = fallbacks.get(self.qualname, 0) + 1
            if not (HAVE_JIT and _large(args)):
                if REQUIRE_COMPILED:
                    why = ("no compiled form takes these arguments" if ahead
                           else "not compiled ahead of time")
                    raise NotCompiled(f"kernel {self.qualname} would run as plain Python "
                                      f"({why})")
                return self.py_func(*args)
            activate()
        return self.compiled()(*args)

    def __repr__(self):
        return f"<kernel {self.__module__}.{self.__name__}>"


def _large(args) -> bool:
    for a in args:
        size = getattr(a, "size", 0)
        if isinstance(size, int) and size >= MIN_ITEMS:
            return True
    return False


def active() -> bool:
    """Whether this process has switched to compiled kernels."""
    return _active


def activate() -> bool:
    """Import numba and swap every loaded kernel for its compiled form; False without numba.

    Kernels defined after this are compiled from the start (see `kernel`).
    """
    global _numba, _active
    if not HAVE_JIT:
        return False
    with _lock:
        if _active:
            return True
        import numba
        _numba = numba
        for name, mod in list(sys.modules.items()):
            if mod is None or not (name == "sims_core" or name.startswith("sims_core.")):
                continue
            for attr, value in list(vars(mod).items()):
                if isinstance(value, Kernel):
                    setattr(mod, attr, value.compiled())
        _active = True
    return True


def kernel(fn=None, *, inline=False):
    """Mark `fn` as a kernel: plain Python for small inputs, compiled by numba for large ones.

    `inline=True` marks small helpers that hot loops call: numba then inlines them where
    they are used instead of calling them. The Python original stays as `.py_func`.
    """
    if fn is None:
        return lambda f: kernel(f, inline=inline)
    if not HAVE_JIT and (DISABLED or aot()[0] is None):
        fn.py_func = fn
        return fn
    k = Kernel(fn, inline)
    return k.compiled() if _active else k
