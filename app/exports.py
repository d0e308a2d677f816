"""Exports: the route (PNG, SVG), the composite shown (PNG at full resolution, placements
JSON beside it), the decoded CSV, tagged copies, the Hugin project of the viewpoint shown,
and the walk report (PDF, `app.report`).

Every file goes through the document's `Outputs` (the core's one output path): a target
that is an input, or inside the photo folder, is refused with a one-line message naming it,
and a file is renamed into place only when complete. Slow exports run on the thread pool;
`done(path)` is called on the GUI thread when the file is in place.
"""
from __future__ import annotations


from PySide6.QtCore import QBuffer, QByteArray, QIODevice
from PySide6.QtGui import QImage

from sims_core.errors import SimsError

KINDS = ("route_png", "route_svg", "composite_png", "csv", "tagged", "hugin", "report")


def _save_qimage(image: QImage, outputs, path: str) -> str:
    buf = QByteArray()
    dev = QBuffer(buf)
    dev.open(QIODevice.OpenModeFlag.WriteOnly)
    if not image.save(dev, "PNG"):
        raise SimsError(f"{path}: cannot encode the image as PNG")
    dev.close()
    outputs.write_bytes(path, bytes(buf.data()))
    return path


def route_image(route_view, width: int | None = None) -> QImage:
    """The route as the view shows it (plan, path, markers, arrow), `width` px wide."""
    import pyqtgraph.exporters as pe
    ex = pe.ImageExporter(route_view.plot.plotItem)
    w = int(width or max(1600, 2 * route_view.plot.width()))
    ex.parameters()["width"] = w
    img = ex.export(toBytes=True)
    if img is None or img.isNull():
        raise SimsError("the route could not be drawn (no walk open?)")
    return img


def route_png(doc, route_view, path: str, width: int | None = None) -> str:
    if doc.processed is None:
        raise SimsError("no walk is open: nothing to export")
    outputs = doc.outputs()
    outputs.check(path)
    return _save_qimage(route_image(route_view, width), outputs, path)


def route_svg(doc, route_view, path: str) -> str:
    """The route as a vector drawing: the view's scene painted onto Qt's SVG generator."""
    from PySide6.QtCore import QRect, QRectF, QSize
    from PySide6.QtGui import QPainter
    from PySide6.QtSvg import QSvgGenerator
    if doc.processed is None:
        raise SimsError("no walk is open: nothing to export")
    outputs = doc.outputs()
    outputs.check(path)
    plot = route_view.plot
    item = plot.plotItem
    source = item.sceneBoundingRect()
    w, h = int(source.width()), int(source.height())
    buf = QByteArray()
    dev = QBuffer(buf)
    dev.open(QIODevice.OpenModeFlag.WriteOnly)
    gen = QSvgGenerator()
    gen.setOutputDevice(dev)
    gen.setSize(QSize(w, h))
    gen.setViewBox(QRect(0, 0, w, h))
    gen.setTitle(f"SIMS route — {doc.name}")
    gen.setDescription(doc.summary())
    p = QPainter()
    if not p.begin(gen):
        raise SimsError(f"{path}: cannot start the SVG drawing")
    try:
        p.fillRect(QRectF(0, 0, w, h), plot.backgroundBrush())
        plot.scene().render(p, QRectF(0, 0, w, h), source)
    finally:
        p.end()
    dev.close()
    outputs.write_bytes(path, bytes(buf.data()))
    return path


# --- the slow ones: functions of core objects, run on the thread pool ---------------------

def _composite_job(job, processed, match, n, options, outputs, path):
    # the core's composite: the image and its placements land together, or neither
    from sims_core.photos import photowalk
    from sims_core.photos.composite import composite
    items = photowalk.viewpoint_items(processed, match, n)
    composite(items, path, options, progress=job.progress, cancel=job.cancelled,
              outputs=outputs)
    return path


def composite_png(doc, path: str, done):
    """The composite shown, rendered again at full resolution (and OUT.json beside it)."""
    if doc.shown is None:
        raise SimsError("no composite is shown: click a marker first")
    outputs = doc.outputs()
    outputs.check(path)
    outputs.sibling(path, ".json")
    return doc.run(_composite_job, doc.processed, doc.match, doc.shown.viewpoint,
                   doc.composite_options(full_resolution=True), outputs, path, done=done,
                   name=f"exporting {path}")


def _csv_job(job, records, outputs, path):
    from sims_core.formats.csvexport import write_csv
    with outputs.open(path, "w", newline="") as f:
        write_csv(records, f)
    return path


def csv(doc, path: str, done):
    """The decoded records as the thesis's CSV (equal to `sims decode -o`)."""
    if doc.walk is None:
        raise SimsError("no walk is open: nothing to export")
    outputs = doc.outputs()
    outputs.check(path)
    return doc.run(_csv_job, doc.walk.records, outputs, path, done=done,
                   name=f"exporting {path}")


def _tag_job(job, processed, match, outputs, folder):
    from sims_core.photos import photowalk
    from sims_core.photos.tagging import tag_folder
    outputs.check_folder(folder)
    pairs = photowalk.readings(processed, match)
    if not pairs:
        raise SimsError(f"{folder}: no photo matches a snapshot: nothing to tag")
    reports = tag_folder(pairs, folder, progress=job.progress)
    failed = [r for r in reports if not r.ok]
    if len(failed) == len(reports):
        raise SimsError(f"{folder}: no copy written ({failed[0].problem})")
    return folder, len(reports) - len(failed), [r.problem for r in failed]


def tagged(doc, folder: str, done):
    """Tagged copies of every matched photo into `folder` (originals never written)."""
    if doc.match is None:
        raise SimsError("no photo folder is open: nothing to tag")
    outputs = doc.outputs()
    outputs.check_folder(folder)
    return doc.run(_tag_job, doc.processed, doc.match, outputs, folder, done=done,
                   name=f"tagging into {folder}", progress=None)


def hugin(doc, path: str) -> str:
    """A Hugin project of the viewpoint shown, placed by the sensors."""
    from sims_core.photos import photowalk
    from sims_core.photos.hugin import PtoImage, write_pto
    if doc.shown is None:
        raise SimsError("no composite is shown: click a marker first")
    outputs = doc.outputs()
    outputs.check(path)
    items = photowalk.viewpoint_items(doc.processed, doc.match, doc.shown.viewpoint)
    images = []
    for it in items:
        ph = doc.match.photo_for(it.record)
        if it.hfov is not None and ph is not None:
            images.append(PtoImage(it.path, ph.width, ph.height, it.yaw, it.pitch, it.roll,
                                   it.hfov))
    if not images:
        raise SimsError(f"{path}: no photo of this viewpoint has an angle of view")
    with outputs.replace(path) as tmp:
        write_pto(images, tmp)
    return path
