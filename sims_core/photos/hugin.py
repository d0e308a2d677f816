"""Hugin export and image-based refinement of sensor placements (thesis §5.6).

The hybrid of §5.6: the sensors place every photo; Hugin's control-point finder and
optimiser then tighten the placement of the photos that overlap, and the photos that share
nothing with the rest keep their sensor placement.

`write_pto` writes a Hugin project (`.pto`) that places each photo at its sensor orientation;
`read_pto` reads the images back (also from a project Hugin has optimised); `refine` runs
`cpfind --prealigned` (control points only between photos that overlap as placed; its RANSAC
fits a camera rotation with the known angles of view, `--ransacmode=rpy`), drops the points
that contradict the sensors by more than `SENSOR_GATE_DEG`, then `autooptimiser -n`
(optimises the variables the project lists), turns each linked group as a whole to fit all
its photos' sensor readings (`fit_to_sensors`), and reports each photo's correction. The
photos are only read, never written: Hugin's tools open them by name and every file they
produce goes into the work folder.

Conventions (checked against Hugin by remapping rendered photos with `nona` and comparing
them with the scene's own equirectangular view, `tests/e2e/test_hugin.py`):

- Hugin's `y` (yaw, positive to the right), `p` (pitch, positive up) and `r` (roll) take
  SIMS's yaw, pitch and roll with the same signs. SIMS's positive roll is the camera turned
  clockwise as the photographer sees it (right side down), so the scene in the photo is turned
  anticlockwise; Hugin's positive `r` turns the image clockwise on the panorama, which levels
  exactly that photo. So `r = roll`, not `-roll`.
- Yaw. The panorama's centre is Hugin's yaw 0 and an equirectangular canvas has its seam at
  ±180°, so the `y` written is the photo's yaw relative to the set's circular mean direction,
  wrapped to ±180°: a set that straddles north (350° and 10°) or south stays contiguous and
  sits in the middle of the canvas. The mean is recorded in a `# sims yaw_offset=` comment;
  `read_pto` adds it back and returns compass yaws in [0, 360).
- File names: absolute paths, so the project (and `refine`'s copies of it in a work folder)
  finds the photos wherever the `.pto` is written. `read_pto` also accepts names relative to
  the project's folder, as Hugin does.
- Lens: rectilinear (`f0`), `v` = the photo's horizontal angle of view (Eq. 5.1), no lens
  distortion, each photo its own lens (so mixed focal lengths need no linking).
- `v` lines (the variables to optimise) come after the `i` lines: `y`, `p`, `r` of every image
  but the anchor (optionally its `v` too). Hugin holds the anchor at its sensor orientation
  and places the others relative to it; `refine(align="sensors")` then turns the group so
  that no single photo's compass error sets its absolute direction.
- Control points are Hugin's: pixel x to the right and y down from the image's top-left
  corner, the image centre at (w/2, h/2) (`pixel_direction`).
"""
from __future__ import annotations

import math
import os
from ..errors import SimsError
from ..output import Outputs
from .pto import (OFFSET_COMMENT, PtoImage, _num, circular_mean,  # noqa: F401
                  read_control_points, read_pto, read_variables, read_yaw_offset, wrap180)

PROJECTIONS = {"rectilinear": 0, "equirectangular": 2}
MAX_CANVAS_PX = 20000          # longest side of the panorama canvas
MAX_RECTILINEAR_FOV = 160.0    # widest span a rectilinear canvas is asked to show


# --- writing ------------------------------------------------------------------------------

def _half_extent(im: PtoImage) -> tuple:
    """Half-width and half-height (degrees) of a photo's footprint turned by its roll."""
    c, s = abs(math.cos(math.radians(im.roll))), abs(math.sin(math.radians(im.roll)))
    hw, hh = im.hfov / 2, im.vfov / 2
    return hw * c + hh * s, hw * s + hh * c


def _check(images) -> list:
    ims = list(images)
    if not ims:
        raise SimsError("Hugin export: no images")
    for im in ims:
        name = os.fspath(im.path)
        if '"' in name or "\n" in name:
            raise SimsError(f"Hugin export: a .pto cannot name {name!r} (quote or newline)")
        if im.width <= 0 or im.height <= 0:
            raise SimsError(f"Hugin export: {name}: size {im.width}x{im.height}")
        if not 0 < im.hfov < 180:
            raise SimsError(f"Hugin export: {name}: angle of view {im.hfov}° is not 0..180")
        vals = (im.yaw, im.pitch, im.roll)
        if not all(math.isfinite(v) for v in vals):
            raise SimsError(f"Hugin export: {name}: orientation {vals} is not finite")
    return ims


def panorama_line(images, projection: str = "equirectangular", fov: float | None = None,
                  yaw_offset: float = 0.0) -> str:
    """The `p` line for `images` (yaws relative to `yaw_offset`).

    v is the span the set needs about the canvas centre (plus 5 %), or `fov`; the canvas has
    the sharpest photo's pixels per degree (capped at MAX_CANVAS_PX a side) and a crop `S`
    to the set's bounding box.
    """
    if projection not in PROJECTIONS:
        raise SimsError(f"Hugin export: projection {projection!r} is not one of "
                        f"{', '.join(PROJECTIONS)}")
    ims = _check(images)
    left = right = top = bottom = None
    for im in ims:
        hw, hh = _half_extent(im)
        y = wrap180(im.yaw - yaw_offset)
        left = y - hw if left is None else min(left, y - hw)
        right = y + hw if right is None else max(right, y + hw)
        top = im.pitch + hh if top is None else max(top, im.pitch + hh)
        bottom = im.pitch - hh if bottom is None else min(bottom, im.pitch - hh)
    half_h = 1.05 * max(abs(left), abs(right))
    half_v = 1.05 * max(abs(top), abs(bottom))
    density = max(im.width / im.hfov for im in ims)          # pixels per degree
    f = PROJECTIONS[projection]
    if f == 2:
        v = min(2 * half_h, 360.0) if fov is None else float(fov)
        if not 0 < v <= 360:
            raise SimsError(f"Hugin export: panorama angle of view {v}° is not 0..360")
        vv = min(2 * half_v, 180.0)
        scale = min(density, MAX_CANVAS_PX / v, MAX_CANVAS_PX / vv)
        w, h = max(1, round(v * scale)), max(1, round(vv * scale))

        def px(yd, pd):
            return w / 2 + yd * w / v, h / 2 - pd * h / vv
    else:
        v = 2 * half_h if fov is None else float(fov)
        if not 0 < v <= MAX_RECTILINEAR_FOV or 2 * half_v > MAX_RECTILINEAR_FOV:
            raise SimsError(f"Hugin export: the set spans {2 * half_h:.0f}° x {2 * half_v:.0f}°,"
                            f" too wide for a rectilinear panorama (at most "
                            f"{MAX_RECTILINEAR_FOV:.0f}°): use equirectangular")
        fpx = density * 180 / math.pi
        tv, tvv = math.tan(math.radians(v / 2)), math.tan(math.radians(half_v))
        fpx = min(fpx, MAX_CANVAS_PX / (2 * tv), MAX_CANVAS_PX / (2 * tvv))
        w, h = max(1, round(2 * fpx * tv)), max(1, round(2 * fpx * tvv))

        def px(yd, pd):
            return (w / 2 + fpx * math.tan(math.radians(max(min(yd, 89.0), -89.0))),
                    h / 2 - fpx * math.tan(math.radians(max(min(pd, 89.0), -89.0))))
    x0, y0 = px(left, top)
    x1, y1 = px(right, bottom)
    crop = (max(0, math.floor(x0)), min(w, math.ceil(x1)),
            max(0, math.floor(y0)), min(h, math.ceil(y1)))
    return (f'p f{f} w{w} h{h} v{_num(v)} E0 R0 S{crop[0]},{crop[1]},{crop[2]},{crop[3]} '
            f'n"TIFF_m c:LZW r:CROP"')


def image_line(im: PtoImage, yaw_offset: float = 0.0) -> str:
    """The `i` line of one photo (conventions: module docstring)."""
    name = os.path.abspath(os.fspath(im.path))
    return (f"i w{int(im.width)} h{int(im.height)} f0 v{_num(im.hfov)} Ra0 Rb0 Rc0 Rd0 Re0 "
            f"Eev0 Er1 Eb1 r{_num(im.roll)} p{_num(im.pitch)} "
            f"y{_num(wrap180(im.yaw - yaw_offset))} TrX0 TrY0 TrZ0 Tpy0 Tpp0 j0 "
            f'a0 b0 c0 d0 e0 g0 t0 Va1 Vb0 Vc0 Vd0 Vx0 Vy0 Vm5 n"{name}"')


def variable_lines(n: int, anchor: int = 0, fov: bool = False) -> list:
    """`v` lines: y, p, r (and v with `fov`) of every image but `anchor`, then the end mark."""
    out = []
    for k in range(n):
        if k == anchor:
            continue
        out += [f"v y{k}", f"v p{k}", f"v r{k}"] + ([f"v v{k}"] if fov else [])
    return out + ["v"]


def write_pto(images, out_path, projection: str = "equirectangular",
              fov: float | None = None, anchor: int = 0, optimise_fov: bool = False,
              outputs: Outputs | None = None) -> str:
    """Write a Hugin project placing `images` (PtoImage) at their sensor orientations.

    projection: "equirectangular" (p f2) or "rectilinear" (p f0); fov: the panorama's
    horizontal angle of view (default: the set's extent); anchor: the image whose
    orientation is held (no `v` lines); optimise_fov: also list each other image's `v`.
    Returns the path written.
    """
    ims = _check(images)
    if not 0 <= anchor < len(ims):
        raise SimsError(f"Hugin export: anchor {anchor} is not an image index (0..{len(ims) - 1})")
    offset = circular_mean(im.yaw for im in ims)
    lines = ["# hugin project file", "#hugin_ptoversion 2", f"{OFFSET_COMMENT}{_num(offset)}",
             panorama_line(ims, projection, fov, offset), "m i0", "", "# image lines"]
    for im in ims:
        lines += ["#-hugin  cropFactor=1", image_line(im, offset)]
    lines += ["", "# specify variables that should be optimized"]
    lines += variable_lines(len(ims), anchor, optimise_fov)
    lines += ["", "# control points", "", f"#hugin_optimizeReferenceImage {anchor}", ""]
    out_path = os.fspath(out_path)
    guard = outputs if outputs is not None else Outputs()
    for im in ims:
        guard.add_input(im.path)
    guard.write_text(out_path, "\n".join(lines))
    return out_path
