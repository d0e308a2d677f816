"""The photos as the window shows them: the composite in the side panel, the strip's
thumbnails and one photo at a time, each upright as the camera's EXIF orientation says
(the originals are only read). The jobs run on the thread pool."""
from __future__ import annotations

from dataclasses import dataclass, field

from PySide6.QtGui import QImage

from sims_core.errors import SimsError

#: the composite's width on screen, px (photos are decoded at this scale)
SCREEN_COMPOSITE_WIDTH = 1600
THUMB_SIZE = (120, 90)              # the photo strip's thumbnails


@dataclass
class Shown:
    """The composite in the side panel."""
    viewpoint: int
    layout: object              # sims_core.photos.composite.Layout
    image: QImage
    drawn: list                 # Placements that made it onto the canvas
    items: list                 # CompositeItems of the viewpoint
    notes: list = field(default_factory=list)
    thumbs: dict = field(default_factory=dict)   # photo path → QImage for the strip

    def placements_json(self) -> dict:
        from sims_core.photos.composite import centre_yaw
        images = [{**p.to_json(), "z": z} for z, p in enumerate(self.drawn)]
        return {"canvas": self.layout.canvas_json(), "images": images,
                "notes": list(self.notes), "centre_yaw": centre_yaw(self.layout)}


def pil_to_qimage(img) -> QImage:
    img = img.convert("RGB") if img.mode != "RGB" else img
    data = img.tobytes()
    q = QImage(data, img.width, img.height, 3 * img.width, QImage.Format.Format_RGB888)
    return q.copy()          # own the pixels (data is freed with this frame)


#: EXIF Orientation → the turn that shows the stored pixels upright (as exif_transpose)
_UPRIGHT = {2: "FLIP_LEFT_RIGHT", 3: "ROTATE_180", 4: "FLIP_TOP_BOTTOM", 5: "TRANSPOSE",
            6: "ROTATE_270", 7: "TRANSVERSE", 8: "ROTATE_90"}
#: the orientations whose upright picture is the stored one turned a quarter
_TURNED = (5, 6, 7, 8)


def _exif_orientation(im) -> int:
    """An open image's EXIF Orientation (1 when it has none)."""
    return int(im.getexif().get(0x0112, 1) or 1)


def _upright(img, orientation: int):
    """The stored pixels `img` turned as the EXIF `orientation` says."""
    from PIL import Image
    if orientation in _UPRIGHT:
        return img.transpose(getattr(Image.Transpose, _UPRIGHT[orientation]))
    return img


def _thumbnail(img, size, aspect=None, orientation: int = 1) -> QImage:
    """A thumbnail fitted into `size`, upright as the camera's EXIF `orientation` says.
    `img` holds the photo's stored pixels, perhaps resized out of their shape (the
    composite's decode is at its angles of view): `aspect` (w/h of the stored pixels,
    default img's) gives them their shape back."""
    from PIL import Image
    aspect = aspect or img.width / img.height
    turned = orientation in _TURNED
    bw, bh = (size[1], size[0]) if turned else size      # the box, in stored pixels
    w, h = (bw, bw / aspect) if aspect >= bw / bh else (bh * aspect, bh)
    small = img.resize((max(1, round(w)), max(1, round(h))), Image.Resampling.BILINEAR,
                       reducing_gap=2.0)
    return pil_to_qimage(_upright(small, orientation))


def composite_job(job, processed, match, n, options, thumb_size):
    from sims_core.photos import photowalk
    from sims_core.photos.composite import layout, render_report
    items = photowalk.viewpoint_items(processed, match, n)
    lay = layout(items, options)
    job.check()
    thumbs = {}
    # PhotoInfo's sizes are as displayed: the stored pixels' shape is theirs turned back
    shape = {ph.path: ((ph.height / ph.width) if ph.orientation in _TURNED
                       else (ph.width / ph.height), ph.orientation)
             for _, ph in match.pairs if ph.height and ph.width}

    def decoded(p, img):   # the strip's thumbnails from the composite's own decode
        if img.width >= thumb_size[0] or img.height >= thumb_size[1]:
            aspect, orientation = shape.get(p.item.path, (None, 1))
            try:
                thumbs[p.item.path] = _thumbnail(img, thumb_size, aspect, orientation)
            except (OSError, ValueError):   # the strip then decodes that photo itself
                pass
    img, drawn, notes = render_report(lay, options, progress=job.progress,
                                      cancel=job.cancelled, decoded=decoded)
    if not drawn:
        raise SimsError(f"viewpoint {n}: none of its photos could be read ({notes[0]})")
    return n, lay, pil_to_qimage(img), drawn, items, lay.notes + notes, thumbs


def thumbnails_job(job, paths, size):
    from PIL import Image
    out = []
    for k, path in enumerate(paths):
        job.check()
        if path is None:
            out.append(None)
            continue
        try:
            with Image.open(path) as im:
                aspect = im.width / im.height
                orientation = _exif_orientation(im)
                im.draft("RGB", size)
                out.append(_thumbnail(im if im.mode == "RGB" else im.convert("RGB"), size,
                                      aspect, orientation))
        except (OSError, ValueError, SyntaxError, EOFError) as e:
            out.append(str(e)[:120])
    return out


def photo_job(job, path, max_side):
    """One photo, upright as its EXIF orientation says, decoded to fit `max_side` px (0: at
    full resolution): (path, its upright full size, QImage)."""
    from PIL import Image
    from sims_core.photos.composite import decode_scaled
    try:
        with Image.open(path) as im:
            w, h = im.size
            orientation = _exif_orientation(im)
        k = 1.0 if max_side <= 0 else min(1.0, max_side / max(w, h))
        img, _ = decode_scaled(path, (max(1, round(w * k)), max(1, round(h * k))),
                               full_resolution=max_side <= 0)
        job.check()
        img = _upright(img, orientation)
        if orientation in _TURNED:
            w, h = h, w
    except (OSError, ValueError, SyntaxError, EOFError, Image.DecompressionBombError) as e:
        raise SimsError(f"{path}: cannot show it ({str(e)[:120]})") from None
    return path, (w, h), pil_to_qimage(img)
