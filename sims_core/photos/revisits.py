"""Suggested revisits: pairs of viewpoints that look like one spot taken on two passes, for
the inspector to accept as "same place" constraints (processing.correction) or reject.
Nothing is applied here.

Evidence, per pair of viewpoints:
- as walked, they lie close together: within REVISIT_M plus REVISIT_DRIFT of the path
  walked between them (dead reckoning drifts apart the longer the walk in between);
- some photo of one and some photo of the other face the same way (camera yaw within
  YAW_DEG), and look alike: a difference hash of each photo (a 9×8 grey thumbnail, each bit
  whether a pixel is brighter than its right neighbour; Krawetz's dHash) differs in no more
  than ALIKE_BITS of its 64 bits. The photos are read small (JPEG draft mode): a few
  milliseconds each, the originals untouched.

Of the pairs that pass, each viewpoint keeps only its latest earlier match (a lap walk
then gives a chain of passes, not every pair of them), and pairs the constraints already
tie together are left out.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import SimsError

#: as walked, a revisit lies within this (m or route units) ...
REVISIT_M = 2.0
#: ... plus this fraction of the path walked between the two
REVISIT_DRIFT = 0.05
#: two photos face the same way within this (degrees of camera yaw)
YAW_DEG = 25.0
#: two photos look alike when their 64-bit difference hashes differ in at most this many bits
ALIKE_BITS = 16
HASH_SIDE = 8


@dataclass
class Revisit:
    i: int                  # the earlier viewpoint (0-based)
    j: int                  # the later one
    apart: float            # how far apart as walked (route units)
    yaw_deg: float          # the yaw difference of the alike photos
    likeness: float         # 1 − differing bits / 64 of the alike photos
    photos: tuple           # their file names (earlier, later)

    def describe(self, units: str = "m") -> str:
        return (f"viewpoints {self.i + 1} and {self.j + 1}: {self.apart:.1f} {units} apart as "
                f"walked; {self.photos[0]} and {self.photos[1]} face the same way "
                f"({self.yaw_deg:.0f}° apart) and look {self.likeness:.0%} alike")

    def to_json(self) -> dict:
        return {"viewpoints": [self.i, self.j], "apart": round(self.apart, 3),
                "yaw_deg": round(self.yaw_deg, 1), "likeness": round(self.likeness, 3),
                "photos": list(self.photos)}


def dhash(path) -> np.ndarray | None:
    """The 64-bit difference hash of a photo as booleans, or None when it cannot be read."""
    from PIL import Image
    try:
        with Image.open(path) as im:
            im.draft("L", (8 * HASH_SIDE, 8 * HASH_SIDE))
            g = im.convert("L").resize((HASH_SIDE + 1, HASH_SIDE), Image.Resampling.BILINEAR)
            a = np.asarray(g, dtype=np.int16)
    except (OSError, ValueError, SyntaxError):
        return None
    return (a[:, 1:] > a[:, :-1]).ravel()


def _tied(same, n) -> list:
    """The component of each viewpoint under the same-place pairs given."""
    parent = list(range(n))

    def find(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a
    for i, j in same:
        if i < n and j < n:
            parent[find(i)] = find(j)
    return [find(k) for k in range(n)]


def suggest(route, photos, same=(), progress=None, check=None) -> list:
    """Revisits (module docstring) among `route`'s viewpoints. `photos[i]` is a list of
    (file path, camera yaw) of viewpoint i's photos; `same` the same-place pairs already
    given. `progress(i, n, name)` as photos are read; `check()` may raise to cancel."""
    import os
    vps = route.viewpoints
    n = len(vps)
    hashes = []
    total = sum(len(p) for p in photos)
    done = 0
    for ph in photos:
        row = []
        for path, yaw in ph:
            if check is not None:
                check()
            h = dhash(path)
            done += 1
            if progress is not None:
                progress(done, total, os.path.basename(path))
            if h is not None and np.isfinite(yaw):
                row.append((os.path.basename(path), float(yaw), h))
        hashes.append(row)
    xy = np.array([(vp.x, vp.y) for vp in vps], float).reshape(-1, 2)
    cum = np.concatenate(([0.0], np.cumsum(route.steps.stride)))
    along = np.array([cum[vp.after_step + 1] for vp in vps], float)
    tied = _tied(same, n)
    best = {}
    for j in range(n):
        if not hashes[j]:
            continue
        for i in range(j - 1, -1, -1):
            if not hashes[i] or tied[i] == tied[j] or vps[i].after_step == vps[j].after_step:
                continue
            apart = float(np.hypot(*(xy[j] - xy[i])))
            if apart > REVISIT_M + REVISIT_DRIFT * (along[j] - along[i]):
                continue
            pair = _alike(hashes[i], hashes[j])
            if pair is not None:
                bits, dyaw, a, b = pair
                best[j] = Revisit(i, j, apart, dyaw, 1.0 - bits / 64.0, (a, b))
                break               # the latest earlier pass only
    return sorted(best.values(), key=lambda r: (-r.likeness, r.i, r.j))


def _alike(a, b):
    """(differing bits, yaw difference, names) of the most alike photos of a and b that face
    the same way, if alike enough; else None."""
    found = None
    for na, ya, ha in a:
        for nb, yb, hb in b:
            dyaw = abs((ya - yb + 180.0) % 360.0 - 180.0)
            if dyaw > YAW_DEG:
                continue
            bits = int(np.count_nonzero(ha != hb))
            if bits <= ALIKE_BITS and (found is None or bits < found[0]):
                found = (bits, dyaw, na, nb)
    return found


def viewpoint_photos(processed, match) -> list:
    """[(file path, camera yaw)] of each viewpoint's matched photos."""
    from . import photowalk
    out = []
    for i in range(len(processed.route.viewpoints)):
        try:
            items = photowalk.viewpoint_items(processed, match, i)
        except SimsError:           # a viewpoint without matched photos
            items = []
        out.append([(it.path, float(it.yaw)) for it in items if it.path])
    return out
