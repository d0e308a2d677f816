"""Where SIMS finds the files it ships: the camera table and the sample walk.

Every module asks here, so the one place that knows the layout is this one. The files live
in the repository's top-level `resources/` folder, which pyproject.toml installs as the
package `sims_core._resources`; they are found through importlib.resources, so a wheel, an
editable install and the checkout all give a real path.
"""
from __future__ import annotations

import atexit
import contextlib
import functools
import importlib.resources
import importlib.util
import os

PACKAGE = "sims_core._resources"

#: the checkout's `resources/` folder, used only when SIMS runs from a checkout that was never
#: installed (its sims_core is imported from the source tree and no package data is installed)
CHECKOUT = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "resources")

_extracted = contextlib.ExitStack()
atexit.register(_extracted.close)


def _installed() -> bool:
    try:
        return importlib.util.find_spec(PACKAGE) is not None
    except ModuleNotFoundError:
        return False


@functools.lru_cache(maxsize=None)
def resource(*parts: str) -> str:
    """The filesystem path of a shipped file or folder, e.g. `resource("sample_walk")`."""
    if not _installed():
        if os.path.isdir(CHECKOUT):
            return os.path.join(CHECKOUT, *parts)
        raise FileNotFoundError(f"SIMS's package data ({PACKAGE}) is not installed")
    ref = importlib.resources.files(PACKAGE).joinpath(*parts)
    # as_file gives a real path: the file itself when installed on disk, a temporary copy
    # (kept until exit) when the package is imported from an archive
    return os.fspath(_extracted.enter_context(importlib.resources.as_file(ref)))
