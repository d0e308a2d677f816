"""The walk's categories (the keypad's 1-4 and any others its snapshots carry): their colours,
names and visibility, and which categories each viewpoint holds."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sims_core.errors import SimsError

#: Okabe & Ito's colour-blind-safe palette, in the order categories 1, 2, 3, 4, ... take it
OKABE_ITO = ["#D55E00", "#0072B2", "#009E73", "#E69F00", "#CC79A7", "#56B4E9", "#F0E442",
             "#000000"]


def default_colour(cat: int) -> str:
    return OKABE_ITO[(int(cat) - 1) % len(OKABE_ITO)] if cat >= 1 else "#999999"


def hex_to_rgb(colour: str) -> tuple:
    c = colour.lstrip("#")
    return tuple(int(c[i:i + 2], 16) for i in (0, 2, 4))


def valid_colour(colour) -> str:
    if not (isinstance(colour, str) and len(colour) == 7 and colour[0] == "#"):
        raise SimsError(f"colour {colour!r}: expected #rrggbb")
    try:
        hex_to_rgb(colour)
    except ValueError:
        raise SimsError(f"colour {colour!r}: expected #rrggbb") from None
    return colour.lower()


@dataclass
class Category:
    number: int
    name: str
    colour: str                 # #rrggbb
    visible: bool = True


def marker_categories(processed) -> list:
    """The categories present at each viewpoint, as tuples: computed once per route (in
    the worker that made it, when it can) and kept with it."""
    cached = getattr(processed, "_sims_marker_cats", None)
    if cached is not None:
        return cached
    vps = processed.route.viewpoints
    if not vps:
        out = []
    else:   # vectorised: a long walk has thousands of viewpoints
        cat = processed.walk.records["category"]
        lengths = np.array([len(vp.records) for vp in vps])
        recs = np.concatenate([vp.records for vp in vps])
        owner = np.repeat(np.arange(len(vps)), lengths)
        pairs = np.unique(owner.astype(np.int64) * 256 + cat[recs].astype(np.int64))
        by_vp = np.split(pairs % 256, np.searchsorted(pairs // 256, np.arange(1, len(vps))))
        out = [tuple(a.tolist()) for a in by_vp]
    processed._sims_marker_cats = out
    return out
