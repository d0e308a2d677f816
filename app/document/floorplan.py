"""A floor plan under the route: its image and the similarity that places it."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sims_core.errors import SimsError


@dataclass
class FloorPlan:
    """A plan image under the route, placed by two pixel ↔ route correspondences.

    Pixel (u, v) has v growing downwards; the route has y north (up). The map is the
    similarity w = a·z + b with z = u − i·v and w = x + i·y (complex numbers), so a plan can
    be turned, scaled and moved but never sheared.
    """
    path: str
    image: np.ndarray           # (h, w, 3 or 4) uint8
    p0: tuple                   # plan pixel ...
    q0: tuple                   # ... at this route point
    p1: tuple
    q1: tuple
    opacity: float = 0.6

    def __post_init__(self):
        for name in ("p0", "q0", "p1", "q1"):
            setattr(self, name, _point(getattr(self, name), name))
        o = self.opacity
        if isinstance(o, bool) or not isinstance(o, (int, float)) or not np.isfinite(o) \
                or not 0.0 <= o <= 1.0:
            raise SimsError(f"floor plan: opacity must be from 0 to 1 (got {o!r})")
        self.opacity = float(o)

    @property
    def size(self) -> tuple:
        return int(self.image.shape[1]), int(self.image.shape[0])

    def coefficients(self) -> tuple:
        z0, z1 = complex(self.p0[0], -self.p0[1]), complex(self.p1[0], -self.p1[1])
        w0, w1 = complex(*self.q0), complex(*self.q1)
        if z1 == z0:
            raise SimsError("floor plan: the two alignment points are the same pixel")
        a = (w1 - w0) / (z1 - z0)
        return a, w0 - a * z0

    def to_route(self, u, v) -> tuple:
        a, b = self.coefficients()
        w = a * complex(u, -v) + b
        return w.real, w.imag

    def to_pixel(self, x, y) -> tuple:
        a, b = self.coefficients()
        z = (complex(x, y) - b) / a
        return z.real, -z.imag

    def scale(self) -> float:
        """Route units per plan pixel."""
        return abs(self.coefficients()[0])

    def rotation_deg(self) -> float:
        return float(np.degrees(np.angle(self.coefficients()[0])))

    def to_json(self) -> dict:
        return {"image": self.path, "p0": list(self.p0), "q0": list(self.q0),
                "p1": list(self.p1), "q1": list(self.q1), "opacity": self.opacity}


def _point(v, name) -> tuple:
    """(x, y) of two finite numbers, or a SimsError saying what `name` holds instead."""
    try:
        x, y = v
        if any(isinstance(c, bool) or not isinstance(c, (int, float, np.floating, np.integer))
               for c in (x, y)):
            raise TypeError
        x, y = float(x), float(y)
    except (TypeError, ValueError, OverflowError):
        raise SimsError(f"floor plan: {name} must be two numbers (got {str(v)[:40]})") from None
    if not (np.isfinite(x) and np.isfinite(y)) or max(abs(x), abs(y)) > 1e9:
        raise SimsError(f"floor plan: {name} must be finite (got {x:g}, {y:g})")
    return (x, y)


def plan_job(job, path):
    """The plan image at `path` as an array (RGB, or RGBA when it has transparency)."""
    from PIL import Image
    from sims_core.output import regular_file
    regular_file(path, "floor plan image")       # a pipe would hang the reader
    try:
        with Image.open(path) as im:
            im.load()
            mode = "RGBA" if im.mode in ("RGBA", "LA", "P") else "RGB"
            arr = np.asarray(im.convert(mode)).copy()
    except (OSError, ValueError, SyntaxError, Image.DecompressionBombError) as e:
        raise SimsError(f"{path}: not an image SIMS can read ({str(e)[:120]})") from None
    return path, arr


def initial_placement(xs, ys, w, h):
    """The plan (w × h px) over the route's extent (vertices xs, ys), unturned: a start for
    the alignment."""
    cx, cy = (xs.min() + xs.max()) / 2, (ys.min() + ys.max()) / 2
    extent = max(xs.max() - xs.min(), ys.max() - ys.min(), 1.0) * 1.2
    s = extent / max(w, h)
    return (w / 2, h / 2), (cx, cy), (w / 2 + w / 4, h / 2), (cx + s * w / 4, cy)
