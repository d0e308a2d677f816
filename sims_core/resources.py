"""Where SIMS finds the files it ships: the camera table and the sample walk.

Every module asks here, so the one place that knows the layout is this one.
"""
from __future__ import annotations

import os

#: the `resources/` folder beside the package (the checkout, or an editable install)
ROOT = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "resources")


def resource(*parts: str) -> str:
    """The path of a shipped file or folder, e.g. `resource("sample_walk")`."""
    return os.path.join(ROOT, *parts)
