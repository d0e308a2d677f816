"""A processed walk's photos: matched to snapshots, as composite items, as tag readings.

The glue between the route (`pipeline`), the photo folder (`photos`, `matching`) and the
outputs built from it (`composite`, `tagging`, `hugin`), shared by the CLI and the window.
"""
from __future__ import annotations

import datetime as _dt
import os

from ..errors import SimsError

def rig_datetime(ticks: int) -> _dt.datetime:
    """A .NET tick count as a naive datetime (the rig clock; year 0377 when it was not set)."""
    try:
        return _dt.datetime(1, 1, 1) + _dt.timedelta(microseconds=int(ticks) // 10)
    except OverflowError:
        raise SimsError(f"rig time {int(ticks)} ticks is outside the calendar (years 1-9999)") from None


def photo_options(settings):
    """The photo reader's options from the settings."""
    from .exif import PhotoOptions
    sensor = None
    if settings.sensor_width_mm > 0 and settings.sensor_height_mm > 0:
        sensor = (settings.sensor_width_mm, settings.sensor_height_mm)
    offset = None if settings.photo_offset_s == "auto" else float(settings.photo_offset_s)
    return PhotoOptions(offset_s=offset, sensor_mm=sensor,
                        tolerance_s=settings.photo_tolerance_s)


def match_folder(walk, photos_dir, settings):
    """Scan a photo folder and match it to the walk's snapshots (a PhotoMatch)."""
    from . import matching
    if not os.path.isdir(photos_dir):
        raise SimsError(f"{photos_dir}: no such folder")
    try:
        os.listdir(photos_dir)
    except OSError as e:
        raise SimsError(f"{photos_dir}: cannot read the photo folder: {e.strerror or e}") from None
    return matching.match_folder(walk, photos_dir, photo_options(settings))


def _matched(match) -> dict:
    return {int(r): ph for r, ph in match.pairs}


def viewpoint_items(processed, match, n: int) -> list:
    """The composite items of viewpoint n (0-based) from its matched photos."""
    from .composite import CompositeItem
    vps = processed.route.viewpoints
    if not vps:
        raise SimsError(f"{processed.walk.source}: the walk has no viewpoints (no snapshots)")
    if not 0 <= n < len(vps):
        raise SimsError(f"viewpoint {n} does not exist: the walk has {len(vps)} "
                        f"(0 to {len(vps) - 1})")
    rec = processed.walk.records
    by_record = _matched(match)
    items = []
    for r in vps[n].records.tolist():
        ph = by_record.get(r)
        if ph is None:
            continue
        items.append(CompositeItem(
            path=ph.path, record=r, yaw=float(rec["camera_yaw"][r]),
            pitch=float(rec["camera_pitch"][r]), roll=float(rec["camera_roll"][r]),
            hfov=ph.hfov, vfov=ph.vfov, range_in=int(rec["sonar_range"][r]),
            focal_mm=ph.focal_mm, category=int(rec["category"][r])))
    if not items:
        raise SimsError(f"viewpoint {n}: none of its {len(vps[n].records)} snapshot(s) has a "
                        f"matched photo")
    return items


def readings(processed, match) -> list:
    """(photo path, Reading) for every matched photo, with its viewpoint and position."""
    from .tagging import Reading
    walk = processed.walk
    rec = walk.records
    where = {}
    for i, vp in enumerate(processed.route.viewpoints):
        for r in vp.records.tolist():
            where[r] = (i, vp.x, vp.y)
    out = []
    for r, ph in sorted(_matched(match).items()):
        i, x, y = where.get(r, (None, None, None))
        out.append((ph.path, Reading(
            rig_time=rig_datetime(rec["timestamp"][r]), yaw=float(rec["camera_yaw"][r]),
            pitch=float(rec["camera_pitch"][r]), roll=float(rec["camera_roll"][r]),
            range_in=int(rec["sonar_range"][r]), category=int(rec["category"][r]),
            focal_mm=ph.focal_mm, record=r, source=walk.source, viewpoint=i, x=x, y=y)))
    return out
