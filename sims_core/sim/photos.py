"""The camera's files: JPEGs with EXIF on the camera's own clock (SPEC §1.4).

Camera clock = rig clock + `offset_s` (SPEC §4 `offset_s`, the rig clock read as .NET ticks
since 0001-01-01). By default, when the rig clock was never set (a year before 2000, like
the thesis's 0377), the camera's clock shows a date in August 2011 - September 2012 with
millisecond phase; when the rig clock is set, the camera is off by 10 s to 3 days either
way. EXIF `DateTimeOriginal` (and `DateTime`, `DateTimeDigitized`) is the camera time
truncated to the second, as the ES15 writes it; `--subsec` adds `SubSecTimeOriginal` (ms).

Files are named SAM_0001.JPG, ... in shutter order, numbering every photo the camera took:
first the participant-ID sheet (taken before the walk with the rig off, 1-4 min before the
first record), then the walk's photos, then any further extra photos (after the walk).
Deleted photos (`missing_photos`) leave a hole in the numbering. EXIF: Make SAMSUNG, Model
ES15, FocalLength as a rational in tenths of a mm (63/10; 126/10 zoomed 2×), FNumber,
ExposureTime, ISO, ExifImageWidth/Height; FocalLengthIn35mmFilm only with `exif_35mm`
(35 mm at 6.3 mm).
"""
from __future__ import annotations

import datetime as _dt
import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from PIL import Image

from ..formats.records import TICKS_PER_SECOND
from .common import EPOCH, FOCAL_WIDE_MM, angle_of_view, datetime_from_ticks, rng_for
from .scene import _text, hash01, render_view

MAKE, MODEL = "SAMSUNG", "ES15"


def camera_offset_s(o, start_ticks: int, rng: np.random.Generator) -> float:
    """Camera clock minus rig clock in seconds (millisecond resolution)."""
    if o.camera_offset is not None:
        return float(o.camera_offset)
    rig = datetime_from_ticks(start_ticks)
    if rig.year < 2000:
        ms = int(rng.integers(0, 400 * 86_400_000))
        cam = _dt.datetime(2011, 8, 1) + _dt.timedelta(milliseconds=ms)
        ms = ((cam - EPOCH) // _dt.timedelta(milliseconds=1)) - start_ticks // 10_000
        return ms / 1000.0
    mag = 10 ** rng.uniform(1, np.log10(3 * 86_400))
    return float(np.round((1 if rng.random() < 0.5 else -1) * mag, 3))


def exif_time(ticks: int) -> tuple[str, str]:
    """('YYYY:MM:DD HH:MM:SS', milliseconds as 3 digits) of camera-clock ticks."""
    d = datetime_from_ticks(ticks)
    stamp = (f"{d.year:04d}:{d.month:02d}:{d.day:02d} "
             f"{d.hour:02d}:{d.minute:02d}:{d.second:02d}")
    return stamp, f"{(ticks % TICKS_PER_SECOND) // 10_000:03d}"


def exif_bytes(cam_ticks: int, focal_mm: float, size, subsec: bool, exif_35mm: bool) -> bytes:
    """The EXIF segment payload of a simulated photo (what the ES15 would write), with the
    tags the EXIF standard requires, laid out on even offsets so exiftool validates it."""
    from ..photos.jpeg import ASCII, EXIF_HEADER, LONG, RATIONAL, SHORT, UNDEFINED, ExifBlock, Value
    stamp, ms = exif_time(cam_ticks)
    zoomed = focal_mm > FOCAL_WIDE_MM * 1.01
    text = lambda t: Value(ASCII, t.encode() + b"\x00")  # noqa: E731
    zeroth = {0x010F: text(MAKE), 0x0110: text(MODEL), 0x0112: Value(SHORT, (1,)),
              0x011A: Value(RATIONAL, ((72, 1),)), 0x011B: Value(RATIONAL, ((72, 1),)),
              0x0128: Value(SHORT, (2,)), 0x0132: text(stamp), 0x0213: Value(SHORT, (1,))}
    exif = {0x829A: Value(RATIONAL, ((1, 60),)),                       # ExposureTime
            0x829D: Value(RATIONAL, (((46, 10) if zoomed else (35, 10)),)),  # FNumber
            0x8827: Value(SHORT, (100,)),                               # ISO
            0x9000: Value(UNDEFINED, b"0221"),                          # ExifVersion
            0x9003: text(stamp), 0x9004: text(stamp),                   # DateTimeOriginal
            0x9101: Value(UNDEFINED, b"\x01\x02\x03\x00"),              # ComponentsConfig.
            0x920A: Value(RATIONAL, ((int(round(focal_mm * 10)), 10),)),  # FocalLength
            0xA000: Value(UNDEFINED, b"0100"),                          # FlashpixVersion
            0xA001: Value(SHORT, (1,)),                                 # ColorSpace sRGB
            0xA002: Value(LONG, (int(size[0]),)), 0xA003: Value(LONG, (int(size[1]),))}
    if subsec:
        exif[0x9291] = text(ms)                                         # SubSecTimeOriginal
        exif[0x9292] = text(ms)
    if exif_35mm:
        exif[0xA405] = Value(SHORT, (int(round(focal_mm * 35 / FOCAL_WIDE_MM)),))
    return EXIF_HEADER + ExifBlock.new({"0th": zeroth, "Exif": exif})


def render_id_sheet(width: int, height: int, rng: np.random.Generator) -> np.ndarray:
    """A sheet of paper with the participant's number and name, on a desk."""
    yy, xx = np.mgrid[0:height, 0:width].astype(np.float64)
    u, v = xx / width, yy / width
    grain = 0.5 + 0.05 * np.sin(u * 90 + 4 * np.sin(v * 11))
    img = np.stack([grain, grain * 0.7, grain * 0.42], axis=-1)
    ang = np.radians(rng.uniform(-8, 8))
    cx, cy = 0.5 + rng.uniform(-0.05, 0.05), height / width / 2
    pu = (u - cx) * np.cos(ang) + (v - cy) * np.sin(ang)
    pv = -(u - cx) * np.sin(ang) + (v - cy) * np.cos(ang)
    paper = (np.abs(pu) < 0.3) & (np.abs(pv) < 0.3 * height / width * 1.1)
    img[paper] = (0.95, 0.95, 0.93)
    salt = int(rng.integers(1, 2**31))
    top = pv + 0.3 * height / width * 1.1
    big = paper & (top > 0.04) & (top < 0.12) & (np.abs(pu) < 0.2) & \
        (hash01(np.floor((pu + 0.2) / 0.04).astype(np.int64), 0, salt) < 0.7) & \
        (np.mod((pu + 0.2) / 0.04, 1) < 0.75)
    img[big] = (0.05, 0.05, 0.1)
    txt = paper & (top > 0.16) & _text(pu + 0.26, top - 0.16, salt + 7, 0.5, row_h=0.03,
                                       cell=0.011)
    img[txt] = (0.1, 0.1, 0.2)
    img = img * 255 + rng.normal(0, 1.5, (height, width, 1))
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


def plan_photos(motion, shots, o, start_ticks: int, offset_s: float, rng: np.random.Generator):
    """Every photo the camera took: file name, camera time, what to render, deleted or not."""
    off_ticks = int(round(offset_s * TICKS_PER_SECOND))
    photos = []
    if o.extra_photos > 0:
        before = int(rng.uniform(60, 240) * TICKS_PER_SECOND)
        photos.append({"kind": "id_sheet", "cam_ticks": start_ticks - before + off_ticks,
                       "focal_mm": FOCAL_WIDE_MM})
    for k, s in enumerate(shots):
        photos.append({"kind": "walk", "shot": k, "cam_ticks": s["ticks"] + off_ticks,
                       "focal_mm": motion.shots[k].plan.focal_mm})
    t_end = start_ticks + int(motion.duration * TICKS_PER_SECOND)
    for _ in range(1, o.extra_photos):
        t_end += int(rng.uniform(20, 120) * TICKS_PER_SECOND)
        photos.append({"kind": "extra", "cam_ticks": t_end + off_ticks, "focal_mm": FOCAL_WIDE_MM,
                       "yaw": float(rng.uniform(0, 360)), "pitch": float(rng.uniform(-20, 20))})
    walk = [i for i, p in enumerate(photos) if p["kind"] == "walk"]
    if o.missing_photos > len(walk):
        from ..errors import SimsError
        raise SimsError(f"--missing-photos {o.missing_photos}: the walk has only "
                        f"{len(walk)} photos")
    gone = set(int(i) for i in rng.choice(walk, size=o.missing_photos, replace=False)) \
        if o.missing_photos else set()
    for n, p in enumerate(photos):
        p["file"] = f"SAM_{n + 1:04d}.JPG"
        p["deleted"] = n in gone
        p["hfov"], p["vfov"] = angle_of_view(p["focal_mm"])
    return photos


def write_photos(photos, shots, motion, scene, o, folder: str, out, progress=None) -> None:
    """Render and save every photo that was not deleted, each through `out` (`Outputs`)."""
    os.makedirs(folder, exist_ok=True)
    w, h = o.photo_size
    end = motion.state(np.array([motion.duration]))
    end_pos = (float(end["x"][0]), float(end["y"][0]), 1.45)

    def job(p):
        rng = rng_for(o.seed, "photo:" + p["file"])
        if p["kind"] == "id_sheet":
            img = render_id_sheet(w, h, rng)
        elif p["kind"] == "walk":
            s = shots[p["shot"]]
            yaw, pitch, roll = s["true"]
            img = render_view(scene, s["position"], yaw, pitch, roll, p["hfov"], w, h, rng)
        else:
            img = render_view(scene, end_pos, p["yaw"], p["pitch"], 0.0, p["hfov"], w, h, rng)
        data = exif_bytes(p["cam_ticks"], p["focal_mm"], (w, h), o.subsec, o.exif_35mm)
        with out.replace(os.path.join(folder, p["file"])) as tmp:
            Image.fromarray(img).save(tmp, "JPEG", quality=o.jpeg_quality, exif=data)
        return p["file"]

    todo = [p for p in photos if not p["deleted"]]
    workers = max(1, min(4, os.cpu_count() or 1))
    with ThreadPoolExecutor(max_workers=workers) as pool:
        for i, _ in enumerate(pool.map(job, todo)):
            if progress:
                progress(i + 1, len(todo))
