# PyInstaller runtime hook: keep numba's cache out of the bundle, or do without numba.
#
# A bundle has no .py sources, so numba ignores NUMBA_CACHE_DIR and the in-tree __pycache__
# there: its UserWideCacheLocator caches compiled kernels in the user's cache folder
# (numba.misc.appdirs.user_cache_dir("numba"), the paths below), keyed on the executable.
# When that folder cannot be written, `cache=True` kernels would fail to compile, so SIMS runs
# its kernels as plain Python instead (SIMS_NO_JIT=1: the same results, see sims_core/_jit.py).
# Importing numba here would cost every start a second, so its folder is worked out by hand.
import os
import sys
import tempfile


def _numba_user_cache():
    if sys.platform == "win32":
        base = os.environ.get("LOCALAPPDATA") or os.path.expanduser("~\\AppData\\Local")
        return os.path.join(base, "numba", "Cache")
    if sys.platform == "darwin":
        return os.path.expanduser("~/Library/Caches/numba")
    return os.path.join(os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"),
                        "numba")


def _writable(folder):
    try:
        os.makedirs(folder, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            return True
    except OSError:
        return False


if "SIMS_NO_JIT" not in os.environ and not _writable(_numba_user_cache()):
    os.environ["SIMS_NO_JIT"] = "1"
