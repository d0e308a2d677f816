"""Composites: the photos of one viewpoint arranged by their camera angles (SPEC §2.5).

The canvas is a grid of angles (thesis §5.2.3): yaw maps linearly to x (growing to the
right), pitch linearly to y (up is up: y grows downwards as pitch falls), with the same
number of pixels per degree on both axes and no spherical warp. Each photo is scaled to its
angle of view (width = hfov × px/deg, height = vfov × px/deg), turned clockwise by its roll
to level it, and centred on its (yaw, pitch). A positive roll means the camera was turned
clockwise as the photographer sees it (right side down), so the scene in the photo is turned
anticlockwise and turning the photo clockwise by the roll puts its horizon back level.

Yaws are unwrapped before they are placed: the circle of yaws is cut at the widest arc that
holds no photo centre, so a set that straddles north (350° and 10°) stays together and the
canvas is as narrow as the set allows. The canvas's yaw range is then shifted by whole
turns so that its middle lies in [0°, 360°): `yaw_min` may be negative and `yaw_max` may
exceed 360 (350° and 10° give a canvas from about -36° to +36°). `Layout.yaw_at` wraps to
[0°, 360°) for display; `Layout.x_at` accepts a yaw in any turn.

Scale. By default the canvas is `canvas_width` pixels wide and its height follows from the
pitch extent. With `full_resolution`, the scale is the native angular resolution of the
sharpest photo (its pixel width ÷ its hfov; `canvas_width` is then not used), so that photo
is pasted pixel for pixel and the canvas width follows from the yaw extent.

Drawing order (thesis §5.2.3, §6.4.1): farther photos first, nearer ones on top, by the
effective distance = sonar range ÷ magnification, where the magnification is the focal
length relative to the set's widest (smallest) one, so a 2× zoomed photo at 10 m counts as
5 m; an unknown focal length counts as no magnification and an unknown range as farthest.
Equal distances keep the given (shutter) order. Photos of the highlighted category come last
(§5.2.3). The optional category border (§6.4.2.2) is drawn beneath every photo, so photos
overwrite it.

Evidential integrity (SPEC, thesis §5.1): the photos are only ever opened for reading; the
composite is a new image. Photos are decoded at the scale the canvas needs (JPEG DCT
scaling through Pillow's draft mode, then a Lanczos resize); a turned photo is then
resampled once more, bilinearly with smooth edges by a compiled kernel (bicubically by
Pillow, with hard edges, for `full_resolution` or without numba). When the decoded size is
already within 4/3 of the canvas size, the kernel resamples the decoded photo directly
instead of after a resize. A photo's stored pixel
grid is used as it is (its EXIF orientation tag is not applied): hfov and vfov describe the
sensor's axes and the roll reading already turns a portrait shot upright.
"""
from __future__ import annotations

import json
import math
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np
from PIL import Image, ImageDraw

from .. import _jit
from .._jit import kernel
from ..errors import SimsError
from ..output import Outputs

#: category → RGB (1 red, 2 green, 3 blue, 4 orange)
DEFAULT_CATEGORY_COLOURS = {1: (228, 26, 28), 2: (77, 175, 74), 3: (55, 126, 184),
                            4: (255, 127, 0)}
#: border colour of a category with no colour of its own
OTHER_CATEGORY_COLOUR = (160, 160, 160)
#: a turned photo decoded at most this much larger than its canvas size is not resized first
_SLACK = 4 / 3
#: what a damaged, truncated or foreign file raises while it is opened or decoded
_READ_ERRORS = (OSError, ValueError, SyntaxError, EOFError, Image.DecompressionBombError)


class CompositeCancelled(Exception):
    """Rendering stopped because `cancel()` returned true."""


@dataclass
class CompositeItem:
    """One photo of a viewpoint with the camera readings of its snapshot record.

    Angles in degrees, camera compass convention (SPEC §2.5): yaw clockwise from north,
    pitch up positive, roll positive = camera turned clockwise as the photographer sees it.
    hfov, vfov: the photo's angle of view (Eq. 5.1); None → the photo cannot be placed.
    """

    path: str
    record: int
    yaw: float
    pitch: float
    roll: float
    hfov: float | None
    vfov: float | None
    range_in: float | None = None       # sonar range, inches (None: unknown, farthest)
    focal_mm: float | None = None       # None: unknown, magnification 1
    category: int = 1                   # 1-4


@dataclass
class CompositeOptions:
    """How a composite is drawn.

    canvas_width: the canvas width in px at the on-screen scale; with `full_resolution` it
    is not used (the scale is the sharpest photo's native px/deg, module docstring).
    workers: threads that decode photos at once (Pillow's decoders run without the GIL).
    """

    canvas_width: int = 2000            # px; the height follows from the pitch extent
    margin_deg: float = 1.0             # empty border around the photos, degrees
    highlight_category: int | None = None   # 1-4: photos of it are drawn last, on top
    border_px: int = 0                  # category border width, px (0: none)
    border_highlight_only: bool = False  # border only the highlighted category (§5.2.3)
    category_colours: dict = field(default_factory=lambda: dict(DEFAULT_CATEGORY_COLOURS))
    background: tuple = (0, 0, 0)
    full_resolution: bool = False       # scale = the sharpest photo's native px/deg
    max_canvas_pixels: int = 250_000_000
    workers: int = 2                    # threads decoding photos (1: in the calling thread)

    def validate(self) -> "CompositeOptions":
        def need(ok, msg):
            if not ok:
                raise SimsError(f"composite: {msg}")

        need(isinstance(self.canvas_width, (int, np.integer)) and 16 <= self.canvas_width
             <= 100_000, f"canvas_width must be 16..100000 px (got {self.canvas_width!r})")
        need(isinstance(self.margin_deg, (int, float, np.number))
             and math.isfinite(self.margin_deg) and 0 <= self.margin_deg <= 90,
             f"margin_deg must be 0..90 (got {self.margin_deg!r})")
        need(self.highlight_category is None or self.highlight_category in (1, 2, 3, 4),
             f"highlight_category must be 1-4 or none (got {self.highlight_category!r})")
        need(isinstance(self.border_px, (int, np.integer)) and 0 <= self.border_px <= 1000,
             f"border_px must be 0..1000 (got {self.border_px!r})")
        need(isinstance(self.workers, (int, np.integer)) and self.workers >= 1,
             f"workers must be at least 1 (got {self.workers!r})")
        for name, c in [("background", self.background)] + [
                (f"category_colours[{k}]", v) for k, v in self.category_colours.items()]:
            need(_is_rgb(c), f"{name} must be an (r, g, b) triple of 0..255 (got {c!r})")
        return self

    def colour(self, category: int) -> tuple:
        c = self.category_colours.get(category, DEFAULT_CATEGORY_COLOURS.get(category))
        return tuple(int(v) for v in c) if c is not None else OTHER_CATEGORY_COLOUR


def _is_rgb(c) -> bool:
    try:
        return len(c) == 3 and all(0 <= int(v) <= 255 and int(v) == v for v in c)
    except (TypeError, ValueError):
        return False


@dataclass
class Placement:
    """Where one photo goes: canvas pixels, origin top-left, y down."""

    item: CompositeItem
    yaw_canvas: float        # the yaw on the canvas's unwrapped axis (item.yaw + k·360)
    cx: float                # centre of the photo on the canvas (sub-pixel)
    cy: float
    image_width: int         # the photo scaled to its angle of view, before rotation
    image_height: int
    x: int                   # bounding box of the rotated photo
    y: int
    width: int
    height: int
    z: int                   # drawing order, 0 first
    distance: float          # effective distance, inches (inf: unknown)

    yaw = property(lambda self: self.item.yaw)
    pitch = property(lambda self: self.item.pitch)
    roll = property(lambda self: self.item.roll)
    hfov = property(lambda self: self.item.hfov)
    vfov = property(lambda self: self.item.vfov)

    def corners(self, grow: float = 0.0) -> list[tuple[float, float]]:
        """Canvas corners of the rotated photo, grown by `grow` px on every side."""
        return _corners(self.cx, self.cy, self.image_width / 2 + grow,
                        self.image_height / 2 + grow, self.item.roll)

    def to_json(self) -> dict:
        it = self.item
        return {"file": os.path.basename(it.path), "record": int(it.record),
                "yaw": float(it.yaw), "pitch": float(it.pitch), "roll": float(it.roll),
                "hfov": float(it.hfov), "vfov": float(it.vfov),
                "x": self.x, "y": self.y, "width": self.width, "height": self.height,
                "z": self.z, "category": int(it.category),
                "range_in": None if it.range_in is None else float(it.range_in),
                "focal_mm": None if it.focal_mm is None else float(it.focal_mm),
                "effective_distance_in": (round(self.distance, 6)
                                          if math.isfinite(self.distance) else None),
                "centre": [round(self.cx, 3), round(self.cy, 3)],
                "image_width": self.image_width, "image_height": self.image_height}


@dataclass
class Layout:
    """The canvas and every placed photo in drawing order.

    px_per_deg = width / (yaw_max - yaw_min) = height / (pitch_max - pitch_min).
    yaw_min, yaw_max are on the unwrapped axis (module docstring).
    """

    width: int
    height: int
    yaw_min: float
    yaw_max: float
    pitch_min: float
    pitch_max: float
    px_per_deg: float
    placements: list
    notes: list = field(default_factory=list)

    def x_at(self, yaw):
        """Canvas x of a yaw in any turn (the turn nearest the canvas's middle)."""
        mid = (self.yaw_min + self.yaw_max) / 2
        y = mid + _wrap180(np.asarray(yaw, dtype=float) - mid)
        return _scalar((y - self.yaw_min) * self.px_per_deg)

    def yaw_at(self, x):
        """The yaw at canvas x, wrapped to [0, 360)."""
        return _scalar(np.mod(self.yaw_min + np.asarray(x, dtype=float) / self.px_per_deg,
                              360.0))

    def y_at(self, pitch):
        return _scalar((self.pitch_max - np.asarray(pitch, dtype=float)) * self.px_per_deg)

    def pitch_at(self, y):
        return _scalar(self.pitch_max - np.asarray(y, dtype=float) / self.px_per_deg)

    def canvas_json(self) -> dict:
        return {"width": self.width, "height": self.height, "yaw_min": self.yaw_min,
                "yaw_max": self.yaw_max, "pitch_min": self.pitch_min,
                "pitch_max": self.pitch_max, "px_per_deg": self.px_per_deg}


def _scalar(a):
    return float(a) if np.ndim(a) == 0 else a


def _wrap180(a):
    return np.mod(a + 180.0, 360.0) - 180.0


def _corners(cx, cy, hw, hh, roll_deg):
    """Corners of a hw×hh half-size rectangle centred on (cx, cy), turned clockwise on the
    canvas (y down) by roll_deg."""
    c, s = math.cos(math.radians(roll_deg)), math.sin(math.radians(roll_deg))
    return [(cx + c * u - s * v, cy + s * u + c * v)
            for u, v in ((-hw, -hh), (hw, -hh), (hw, hh), (-hw, hh))]


# --- layout -------------------------------------------------------------------------------

def unwrap_yaws(yaws) -> np.ndarray:
    """Yaws on one continuous axis: the circle is cut at the widest arc free of yaws, and
    the result shifted by whole turns so its middle lies in [0, 360) (SPEC §2.5: sets that
    straddle north stay together)."""
    y = np.mod(np.asarray(yaws, dtype=float), 360.0)
    if len(y) < 2:
        return y
    s = np.sort(y)
    gaps = np.diff(np.append(s, s[0] + 360.0))    # gaps[i]: from s[i] to the next yaw
    start = s[(int(np.argmax(gaps)) + 1) % len(s)]
    u = start + np.mod(y - start, 360.0)
    mid = (u.min() + u.max()) / 2
    return u - 360.0 * math.floor(mid / 360.0)


def effective_distances(items) -> np.ndarray:
    """Sonar range ÷ magnification (thesis §6.4.1); magnification = focal length ÷ the
    set's widest focal length, 1 when unknown; unknown range → inf."""
    focals = [it.focal_mm for it in items if it.focal_mm is not None and it.focal_mm > 0]
    widest = min(focals) if focals else None
    out = np.empty(len(items))
    for i, it in enumerate(items):
        mag = it.focal_mm / widest if widest and it.focal_mm and it.focal_mm > 0 else 1.0
        r = it.range_in
        out[i] = math.inf if r is None or not math.isfinite(r) else float(r) / mag
    return out


def drawing_order(items, highlight_category=None) -> list[int]:
    """Indices of `items` in drawing order: farther first, highlighted category last."""
    d = effective_distances(items)
    return sorted(range(len(items)),
                  key=lambda i: (highlight_category is not None
                                 and items[i].category == highlight_category, -d[i], i))


def _usable(it: CompositeItem) -> str | None:
    """Why an item cannot be placed, or None."""
    for name in ("hfov", "vfov"):
        v = getattr(it, name)
        if v is None:
            return f"no {name} (angle of view unknown)"
        if not (math.isfinite(v) and 0 < v < 360):
            return f"{name} {v!r} is not an angle of view"
    for name in ("yaw", "pitch", "roll"):
        v = getattr(it, name)
        if v is None or not math.isfinite(v):
            return f"no {name} reading"
    return None


def _label(it: CompositeItem) -> str:
    return f"{os.path.basename(it.path)} (record {it.record})"


def layout(items, options: CompositeOptions | None = None) -> Layout:
    """Canvas extent, scale and every photo's placement (thesis §5.2.3, §6.4.1)."""
    o = (options or CompositeOptions()).validate()
    notes, keep = [], []
    for it in items:
        why = _usable(it)
        if why:
            notes.append(f"{_label(it)}: not placed, {why}")
        else:
            keep.append(it)
    native = {}
    if o.full_resolution:
        for it in list(keep):
            try:
                with Image.open(it.path) as im:
                    native[id(it)] = im.size
            except _READ_ERRORS as e:
                notes.append(f"{_label(it)}: skipped, cannot read it ({_reason(e)})")
                keep.remove(it)
    if not keep:
        raise SimsError("composite: no photo can be placed" +
                        (f" ({notes[0]})" if notes else " (the set is empty)"))

    yaw_c = unwrap_yaws([it.yaw for it in keep])
    roll = np.radians([it.roll for it in keep])
    hf = np.array([it.hfov for it in keep]) / 2
    vf = np.array([it.vfov for it in keep]) / 2
    half_w = hf * np.abs(np.cos(roll)) + vf * np.abs(np.sin(roll))
    half_h = hf * np.abs(np.sin(roll)) + vf * np.abs(np.cos(roll))
    pitch = np.array([it.pitch for it in keep])
    m = float(o.margin_deg)
    yaw_min = float(np.min(yaw_c - half_w)) - m
    yaw_max = float(np.max(yaw_c + half_w)) + m
    pitch_min = float(np.min(pitch - half_h)) - m
    pitch_max = float(np.max(pitch + half_h)) + m

    if o.full_resolution:
        ppd = max(native[id(it)][0] / it.hfov for it in keep)
        width = max(1, math.ceil((yaw_max - yaw_min) * ppd - 1e-6))
    else:
        width = int(o.canvas_width)
        ppd = width / (yaw_max - yaw_min)
    yaw_max = yaw_min + width / ppd
    height = max(1, math.ceil((pitch_max - pitch_min) * ppd - 1e-6))
    pitch_min = pitch_max - height / ppd
    if width * height > o.max_canvas_pixels:
        raise SimsError(f"composite: the canvas would be {width} × {height} px, more than "
                        f"{o.max_canvas_pixels} pixels; choose a smaller scale")

    dist = effective_distances(keep)
    placements = []
    for z, i in enumerate(drawing_order(keep, o.highlight_category)):
        it = keep[i]
        cx = (yaw_c[i] - yaw_min) * ppd
        cy = (pitch_max - it.pitch) * ppd
        iw = max(1, int(round(it.hfov * ppd)))
        ih = max(1, int(round(it.vfov * ppd)))
        if it.roll == 0:
            x, y = int(math.floor(cx - iw / 2 + 0.5)), int(math.floor(cy - ih / 2 + 0.5))
            w, h = iw, ih
        else:
            pts = _corners(cx, cy, iw / 2, ih / 2, it.roll)
            xs, ys = [p[0] for p in pts], [p[1] for p in pts]
            x, y = math.floor(min(xs) + 1e-9), math.floor(min(ys) + 1e-9)
            w, h = math.ceil(max(xs) - 1e-9) - x, math.ceil(max(ys) - 1e-9) - y
        placements.append(Placement(it, float(yaw_c[i]), float(cx), float(cy), iw, ih,
                                    int(x), int(y), int(w), int(h), z, float(dist[i])))
    return Layout(width, height, yaw_min, yaw_max, pitch_min, pitch_max, ppd, placements,
                  notes)


def direction_at(lay: Layout, x) -> float:
    """The yaw of the composite under canvas x: where the viewpoint's arrow points while
    the mouse is there (thesis §6.4.2.4)."""
    return lay.yaw_at(x)


def centre_yaw(lay: Layout) -> float:
    """The yaw of the composite's horizontal middle (thesis §6.4.2.4: -10..+20 → 5)."""
    return float(np.mod((lay.yaw_min + lay.yaw_max) / 2, 360.0))


# --- rendering ----------------------------------------------------------------------------

def _reason(e: BaseException) -> str:
    text = str(e).splitlines()[0] if str(e) else type(e).__name__
    return text[:200]


def decode_scaled(path: str, size: tuple, full_resolution: bool = False,
                  slack: float = 1.0):
    """The photo at `path` resized to `size` (w, h), and the size it was decoded at.

    A JPEG is decoded at the smallest DCT scale (1/1, 1/2, 1/4, 1/8) that is still at
    least `size` (Pillow's draft mode), unless `full_resolution`; then a Lanczos resize
    brings it to `size`, except that a decoded image at most `slack` times `size` on both
    axes (and not smaller) is returned as decoded, for a caller that resamples it anyway.
    The file is opened for reading only.
    """
    size = (int(size[0]), int(size[1]))
    with Image.open(path) as im:
        if not full_resolution:
            im.draft("RGB", size)
        im.load()
        decoded = im.size
        img = im if im.mode == "RGB" else im.convert("RGB")
        near = all(t <= d <= slack * t for d, t in zip(decoded, size))
        if img.size != size and not near:
            img = img.resize(size, Image.Resampling.LANCZOS, reducing_gap=3.0)
        elif img is im:
            img = im.copy()
    return img, decoded


@kernel
def _warp_bilinear(canvas, src, a, b, c, d, e, f, x0, y0, x1, y1):
    """Paint `src` (h, w, 3) onto `canvas` (H, W, 3) inside the box [x0, x1) × [y0, y1).

    Canvas pixel centre (X, Y) samples the photo at s = a·X + b·Y + c, t = d·X + e·Y + f
    (continuous coordinates, pixel centres at +½), bilinearly with the edge pixels
    repeated; pixels within ½ px of the photo's edge are blended by their coverage, so a
    turned photo has smooth edges.
    """
    H, W = canvas.shape[0], canvas.shape[1]
    h, w = src.shape[0], src.shape[1]
    j0, j1 = max(x0, 0), min(x1, W)
    for i in range(max(y0, 0), min(y1, H)):
        Y = i + 0.5
        s = a * (j0 + 0.5) + b * Y + c
        t = d * (j0 + 0.5) + e * Y + f
        for j in range(j0, j1):
            cov = min(min(s, w - s), min(t, h - t)) + 0.5
            if cov > 0.0:
                px = s - 0.5
                py = t - 0.5
                ix = int(math.floor(px))
                iy = int(math.floor(py))
                fx = px - ix
                fy = py - iy
                xa = min(max(ix, 0), w - 1)
                xb = min(max(ix + 1, 0), w - 1)
                ya = min(max(iy, 0), h - 1)
                yb = min(max(iy + 1, 0), h - 1)
                w00 = (1.0 - fx) * (1.0 - fy)
                w01 = fx * (1.0 - fy)
                w10 = (1.0 - fx) * fy
                w11 = fx * fy
                for ch in range(3):
                    v = (w00 * src[ya, xa, ch] + w01 * src[ya, xb, ch]
                         + w10 * src[yb, xa, ch] + w11 * src[yb, xb, ch])
                    if cov < 1.0:
                        v = canvas[i, j, ch] + (v - canvas[i, j, ch]) * cov
                    canvas[i, j, ch] = np.uint8(min(max(v + 0.5, 0.0), 255.0))
            s += a
            t += d


def _photo_coeffs(p: Placement, size=None):
    """(a, b, c, d, e, f): canvas point (X, Y) → point of the photo scaled to `size`
    (default: its size on the canvas), the inverse of turning the photo clockwise by its
    roll about its centre (cx, cy): photo = centre + Rᵀ·(canvas - c)."""
    co, si = math.cos(math.radians(p.item.roll)), math.sin(math.radians(p.item.roll))
    kx, ky = (1.0, 1.0) if size is None else (size[0] / p.image_width,
                                              size[1] / p.image_height)
    return (kx * co, kx * si, kx * (p.image_width / 2 - co * p.cx - si * p.cy),
            -ky * si, ky * co, ky * (p.image_height / 2 + si * p.cx - co * p.cy))


def _clip(p: Placement, shape):
    """The part of p's box inside a canvas of `shape`: canvas and box slices, or None."""
    x0, y0 = max(p.x, 0), max(p.y, 0)
    x1, y1 = min(p.x + p.width, shape[1]), min(p.y + p.height, shape[0])
    if x0 >= x1 or y0 >= y1:
        return None
    return (slice(y0, y1), slice(x0, x1)), (slice(y0 - p.y, y1 - p.y), slice(x0 - p.x, x1 - p.x))


def _paste(canvas: np.ndarray, img: Image.Image, p: Placement, bicubic: bool) -> None:
    """Draw one scaled photo onto the canvas array, turned clockwise by its roll."""
    if p.item.roll == 0:
        cut = _clip(p, canvas.shape)
        if cut:
            canvas[cut[0]] = np.asarray(img)[cut[1]]
        return
    a, b, c, d, e, f = _photo_coeffs(p, img.size)
    if _jit.compiled_available(_warp_bilinear) and not bicubic:
        _warp_bilinear(canvas, np.asarray(img), a, b, c, d, e, f,
                       p.x, p.y, p.x + p.width, p.y + p.height)
        return
    # Pillow: output pixel (u, v) is canvas (p.x + u, p.y + v); the mask is the photo's
    # footprint under the same transform (edges hard, as Pillow's rotate draws them)
    coeffs = (a, b, c + a * p.x + b * p.y, d, e, f + d * p.x + e * p.y)
    size = (p.width, p.height)
    filt = Image.Resampling.BICUBIC if bicubic else Image.Resampling.BILINEAR
    rot = np.asarray(img.transform(size, Image.Transform.AFFINE, coeffs, filt))
    mask = np.asarray(Image.new("L", img.size, 255).transform(
        size, Image.Transform.AFFINE, coeffs, filt)) > 127
    cut = _clip(p, canvas.shape)
    if cut:
        np.copyto(canvas[cut[0]], rot[cut[1]], where=mask[cut[1]][..., None])


def _slack(p: Placement, o: CompositeOptions) -> float:
    """How much larger than its canvas size a photo may stay when decoded: a turned photo
    that the compiled kernel resamples anyway is taken straight from a decode within 4/3
    of its size (one bilinear resampling instead of a resize and then a second one)."""
    turned = p.item.roll != 0 and _jit.compiled_available(_warp_bilinear) \
        and not o.full_resolution
    return _SLACK if turned else 1.0


def render_report(lay: Layout, options: CompositeOptions | None = None, progress=None,
                  cancel=None, decoded=None):
    """(image, drawn placements, notes about photos that could not be drawn).

    Same as `render`, for callers that need to know what made it onto the canvas. Photos
    are decoded first (by `options.workers` threads), then the borders of those that could
    be read are drawn, then the photos in drawing order. `decoded(placement, image)`, if
    given, is called on the decoding thread with each photo as decoded at its canvas size
    (a caller's thumbnails come from it without a second decode); it must not change it.
    """
    o = (options or CompositeOptions()).validate()
    todo = list(lay.placements)
    n = len(todo)
    ready, notes = {}, []

    def stop():
        return cancel is not None and cancel()

    def job(p):
        if stop():
            return p, None, None
        try:
            img, _ = decode_scaled(p.item.path, (p.image_width, p.image_height),
                                   o.full_resolution, _slack(p, o))
        except _READ_ERRORS as e:
            return p, None, e
        if decoded is not None:     # outside the read's errors: a caller's fault is no
            decoded(p, img)         # unreadable photo
        return p, img, None

    pool = ThreadPoolExecutor(max_workers=o.workers) if o.workers > 1 and n > 1 else None
    try:
        results = pool.map(job, todo) if pool else map(job, todo)
        for k, (p, img, err) in enumerate(results):
            if stop() or (img is None and err is None):
                raise CompositeCancelled("composite cancelled")
            if err is not None:
                notes.append(f"{_label(p.item)}: skipped, cannot read it ({_reason(err)})")
            else:
                ready[p.z] = img
            if progress:
                progress(k + 1, n, os.path.basename(p.item.path))
    finally:
        if pool:
            pool.shutdown(wait=True, cancel_futures=True)

    drawn = [p for p in todo if p.z in ready]
    background = tuple(int(v) for v in o.background)
    if o.border_px > 0:
        # every border first, beneath all the photos (thesis §6.4.2.2)
        base = Image.new("RGB", (lay.width, lay.height), background)
        draw = ImageDraw.Draw(base)
        for p in drawn:
            if o.border_highlight_only and p.item.category != o.highlight_category:
                continue
            draw.polygon(p.corners(grow=o.border_px), fill=o.colour(p.item.category))
        canvas = np.array(base)
    else:
        canvas = np.empty((lay.height, lay.width, 3), dtype=np.uint8)
        canvas[:] = background
    for p in drawn:
        if stop():
            raise CompositeCancelled("composite cancelled")
        _paste(canvas, ready.pop(p.z), p, bicubic=o.full_resolution)
    return Image.fromarray(canvas), drawn, notes


def render(lay: Layout, options: CompositeOptions | None = None, progress=None,
           cancel=None) -> Image.Image:
    """The composite (RGB) of a layout (thesis §5.2.3, §6.4.2.2).

    progress(i, n, file) after each photo is decoded; cancel() → true stops with
    CompositeCancelled. A photo that cannot be read is left out and a note naming it is
    appended to `lay.notes`.
    """
    canvas, _, notes = render_report(lay, options, progress, cancel)
    lay.notes.extend(notes)
    return canvas


def composite(items, out_png: str, options: CompositeOptions | None = None, progress=None,
              cancel=None, outputs: Outputs | None = None) -> dict:
    """Render the composite of `items` to OUT.png and its placements to OUT.json beside it
    (SPEC §4); returns the JSON written. Both go through `outputs` (the work's inputs,
    and the photos themselves, are never written; either both files land or neither)."""
    items = list(items)
    if not items:
        raise SimsError(f"{out_png}: no photos to composite (the set is empty)")
    guard = outputs if outputs is not None else Outputs()
    for it in items:
        guard.add_input(it.path)
    out_png = guard.check(out_png)
    out_json = guard.sibling(out_png, ".json")
    folder = os.path.dirname(os.path.abspath(out_png))
    if not os.path.isdir(folder):
        raise SimsError(f"{out_png}: the folder {folder} does not exist")
    o = (options or CompositeOptions()).validate()
    lay = layout(items, o)
    image, drawn, notes = render_report(lay, o, progress, cancel)
    notes = lay.notes + notes
    if not drawn:
        raise SimsError(f"{out_png}: none of the photos could be read ({notes[0]})")
    images = []
    for z, p in enumerate(drawn):             # drawn keeps the drawing order
        images.append({**p.to_json(), "z": z})
    result = {"canvas": lay.canvas_json(), "images": images, "notes": notes,
              "highlight_category": o.highlight_category,
              "centre_yaw": centre_yaw(lay), "png": os.path.basename(out_png)}
    with guard.replace(out_png) as tmp_png, guard.replace(out_json) as tmp_json:
        try:
            image.save(tmp_png, "PNG", compress_level=1)
        except OSError as e:
            raise SimsError(f"{out_png}: cannot write the composite ({_reason(e)}; nothing "
                            f"was written)") from None
        with open(tmp_json, "w", encoding="utf-8", newline="\n") as f:
            json.dump(result, f, indent=1)
    return result
