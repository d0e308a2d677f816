"""The walk report: a printable PDF made with Qt's own PDF writer, from the document alone.

Page one: the walk, its route (on the floor plan when one is aligned), and the figures of
the route. Then the settings and the clock offset used. Then every viewpoint of the ticked
categories (all of them unless some are unticked): its composite and its photos (file,
time, heading, pitch, category). `gather` takes what the report says from the document and
`route_image` draws its route with a `RouteFigure` of its own (light, the whole route, the
markers of the categories shown): nothing of what the user's view shows at the time (zoom,
theme, selection, replay) reaches the record. `export` is the one path the window's export
and `sims report` (`make_report`, with a document and no window) both take: the route is
drawn on the GUI thread, the composites and the PDF itself on the thread pool (painting on
a QPdfWriter is allowed off the GUI thread), and the file goes through the core's `Outputs`
like every other.
"""
from __future__ import annotations

import datetime as _dt
import os
import sys

import numpy as np
from PySide6.QtCore import QMarginsF, QRectF, Qt
from PySide6.QtGui import QColor, QFont, QPageLayout, QPageSize, QPainter, QPdfWriter, QPen

from sims_core import __version__
from sims_core.errors import SimsError
from sims_core.processing.steps import route_unit

DPI = 200
COMPOSITE_WIDTH = 1400        # px of each composite in the report


class Swatch:
    """A table cell: a square of `colour`, then `text`."""

    def __init__(self, colour: str, text: str):
        self.colour, self.text = colour, text


class Options:
    """What the report prints beyond the record: the selected viewpoint's arrow on the
    route, and every setting rather than those that differ from the preset."""

    def __init__(self, arrow: bool = False, full_settings: bool = False):
        self.arrow, self.full_settings = bool(arrow), bool(full_settings)


class _Pages:
    """A cursor down A4 pages: text lines, tables and images that flow to new pages."""

    def __init__(self, writer: QPdfWriter, title: str):
        self.w = writer
        self.p = QPainter()
        if not self.p.begin(writer):
            raise SimsError("the PDF could not be started")
        self.dpi = writer.resolution() or DPI      # a printer's own, or the PDF's
        self.rect = QRectF(writer.pageLayout().paintRectPixels(self.dpi))
        self.width = self.rect.width()
        self.y = 0.0
        self.page = 1
        self.title = title
        self.pt = self.dpi / 72.0
        self._footer()

    def font(self, size, bold=False):
        f = QFont("Helvetica")
        f.setPointSizeF(size)
        f.setBold(bold)
        self.p.setFont(f)
        return self.p.fontMetrics()

    def _footer(self):
        self.font(7.5)
        self.p.setPen(QColor("#666666"))
        h = self.rect.height()
        self.p.drawText(QRectF(0, h - 14 * self.pt, self.width, 14 * self.pt),
                        Qt.AlignmentFlag.AlignLeft | Qt.AlignmentFlag.AlignBottom, self.title)
        self.p.drawText(QRectF(0, h - 14 * self.pt, self.width, 14 * self.pt),
                        Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignBottom,
                        f"page {self.page}")
        self.p.setPen(QColor("#000000"))

    @property
    def bottom(self):
        return self.rect.height() - 20 * self.pt

    def new_page(self):
        self.w.newPage()
        self.page += 1
        self.y = 0.0
        self._footer()

    def need(self, h):
        if self.y + h > self.bottom and self.y > 0:
            self.new_page()

    def text(self, s, size=10, bold=False, gap=2, colour="#000000"):
        fm = self.font(size, bold)
        r = fm.boundingRect(QRectF(0, 0, self.width, 10000).toRect(),
                            int(Qt.TextFlag.TextWordWrap), s)
        self.need(r.height())
        self.p.setPen(QColor(colour))
        self.p.drawText(QRectF(0, self.y, self.width, r.height() + 2),
                        int(Qt.TextFlag.TextWordWrap), s)
        self.p.setPen(QColor("#000000"))
        self.y += r.height() + gap * self.pt

    def table(self, header, rows, widths, size=8.5, wrap=False):
        """Rows of cells under a bold header; a cell too wide is elided in the middle, or
        with `wrap`, its words wrap onto as many lines as they need (the record's facts)."""
        fm = self.font(size)
        lh = fm.height() * 1.25
        xs = [0.0]
        for wf in widths:
            xs.append(xs[-1] + wf * self.width)
        flags = int(Qt.TextFlag.TextWordWrap) | int(Qt.AlignmentFlag.AlignTop)

        def line(cells, bold=False):
            fm = self.font(size, bold)
            h = lh
            if wrap:
                for k, cell in enumerate(cells):
                    if not isinstance(cell, Swatch):
                        r = fm.boundingRect(QRectF(0, 0, xs[k + 1] - xs[k] - 4 * self.pt,
                                                   1e5).toRect(), flags, str(cell))
                        h = max(h, r.height() + 0.25 * fm.height())
            self.need(h)
            fm = self.font(size, bold)
            for k, cell in enumerate(cells):
                x0 = xs[k]
                if isinstance(cell, Swatch):       # a filled square of the colour, then text
                    side = lh * 0.7
                    self.p.setPen(QPen(QColor("#202020"), 0.5 * self.pt))
                    self.p.setBrush(QColor(cell.colour))
                    self.p.drawRect(QRectF(x0, self.y + (lh - side) / 2, side, side))
                    self.p.setBrush(Qt.BrushStyle.NoBrush)
                    self.p.setPen(QColor("#000000"))
                    x0 += side + 3 * self.pt
                    cell = cell.text
                if wrap:
                    self.p.drawText(QRectF(x0, self.y + 0.125 * fm.height(),
                                           xs[k + 1] - x0 - 4 * self.pt, h), flags, str(cell))
                    continue
                text = fm.elidedText(str(cell), Qt.TextElideMode.ElideMiddle,
                                     int(xs[k + 1] - x0 - 4 * self.pt))
                self.p.drawText(QRectF(x0, self.y, xs[k + 1] - x0, lh),
                                Qt.AlignmentFlag.AlignVCenter, text)
            self.y += h
        line(header, True)
        self.p.setPen(QPen(QColor("#999999"), 0.6 * self.pt))
        self.p.drawLine(0, int(self.y), int(self.width), int(self.y))
        self.p.setPen(QColor("#000000"))
        for r in rows:
            line(r)
        self.y += 4 * self.pt

    def image(self, img, max_h_frac=0.5):
        if img is None or img.isNull():
            return
        w = self.width
        h = w * img.height() / img.width()
        hmax = self.rect.height() * max_h_frac
        if h > hmax:
            w, h = w * hmax / h, hmax
        self.need(h)
        self.p.drawImage(QRectF((self.width - w) / 2, self.y, w, h), img)
        self.p.setPen(QPen(QColor("#bbbbbb"), 0.5 * self.pt))
        self.p.drawRect(QRectF((self.width - w) / 2, self.y, w, h))
        self.p.setPen(QColor("#000000"))
        self.y += h + 6 * self.pt

    def end(self) -> bool:
        """Finish the PDF; False when the painter could not (the writer failed)."""
        return bool(self.p.end())


def _check_pdf(path: str, painted: bool, target: str) -> None:
    """The PDF at `path` was written whole (Qt's writer reports no write error: a full disk
    leaves it cut short), or a SimsError naming `target`."""
    try:
        size = os.path.getsize(path)
        with open(path, "rb") as f:
            f.seek(max(0, size - 64))
            tail = f.read()
    except OSError as e:
        raise SimsError(f"{target}: cannot write: {e.strerror or e}") from None
    if not painted or size == 0 or b"%%EOF" not in tail:
        raise SimsError(f"{target}: cannot write: the PDF came out incomplete (a full disk?)")


#: the window asks before making a report of more viewpoints than this (each is a
#: composite and its table: a page or so, and a second or less to render with photos)
CONFIRM_VIEWPOINTS = 150


def _date(doc) -> str:
    from sims_core.photos import clock
    return clock.date_words(doc.walk, doc.match)


def constraint_words(doc) -> str:
    """The constraints the route was corrected with, each with its residual: one line."""
    p = doc.processed
    rows = doc.constraint_rows()
    parts = [f"{r['text']} (residual {r['residual']:.2f} {r['units']})" for r in rows
             if r["residual"] is not None]
    c = p.correction
    line = "; ".join(parts) + (f"; scale {c.scale:.3f}, turned {c.rotation_deg:.1f}°"
                               if (c.scale, c.rotation_deg) != (1.0, 0.0) else "")
    return line + (" — " + "; ".join(c.problems) if c.problems else "") + \
        ". The faint dotted line is the route as walked."


def coverage(doc, shown) -> str:
    """Which viewpoints the report covers: those of the ticked categories (`shown`, from
    `Document.categories_shown`)."""
    n, k = len(shown), int(shown.sum())
    on = [f"{c.number} {c.name}" for c in doc.categories.values() if c.visible]
    return (f"{k} of {n} viewpoints: those of the categories shown "
            f"({', '.join(on) if on else 'none is ticked'})")


def settings_rows(settings, full: bool = False):
    """(the preset compared with, rows of [setting, value, the preset's value]): the
    settings that differ from the nearest preset, or every one (`full`)."""
    from sims_core import settings as st
    name = st.nearest_preset(settings)
    base = st.preset(name).to_dict()
    rows = [[k, _value(v), "" if base.get(k) == v else _value(base.get(k))]
            for k, v in settings.to_dict().items() if full or base.get(k) != v]
    return name, rows


def _value(v) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def record_name(doc) -> str:
    """The file name a report of `doc` is suggested under: site-date.pdf (the walk's name
    without a site; the date from the walk's clock, or none)."""
    import re
    from sims_core.photos import clock
    site = (doc.record.get("site") or "").strip() or doc.name or "walk"
    if site.startswith("walk of "):         # a library walk's name is its date already
        site = "walk"
    day = clock.walk_day(doc.walk, doc.match) if doc.walk is not None else None
    stem = re.sub(r"[^\w.-]+", "-", site, flags=re.UNICODE).strip("-._") or "walk"
    return f"{stem[:80]}{'-' + day if day else ''}.pdf"


def gather(doc, options: Options | None = None) -> dict:
    """What the report says, taken from the document on the GUI thread."""
    options = options or Options()
    if doc.processed is None:
        raise SimsError("no walk is open: nothing to report")
    r = doc.processed.route
    walked = doc.processed.walked
    unit = doc.processed.units
    walked_unit = route_unit(doc.settings)
    vps = []
    shown = doc.categories_shown()
    for i, vp in enumerate(r.viewpoints):
        if not shown[i]:
            continue
        rows = []
        for rec, ph in doc.viewpoint_photos(i):
            rd = doc.reading(rec)
            cat = doc.categories.get(rd["category"])
            rows.append([ph.name if ph else "(no photo)", rd["time"] or "—",
                         f"{rd['t_s']:.1f} s", f"{rd['yaw']:.1f}°", f"{rd['pitch']:+.1f}°",
                         f"{rd['category']} {cat.name if cat else ''}".strip()])
        vps.append({"index": i, "x": vp.x, "y": vp.y, "t_s": vp.t_s, "rows": rows,
                    "note": doc.viewpoint_notes.get(i, ""),
                    "time": (doc.reading(int(vp.records[0]))["time"] or "")[:19]
                    if len(vp.records) else "",
                    "matched": any(ph is not None for _, ph in doc.viewpoint_photos(i))})
    m = doc.match
    matching = None
    if m is None:
        offset = "no photo folder"
    elif m.offset_s is None:
        offset = "not found (no photo matches a snapshot)"
    else:
        from sims_core.photos import clock
        from sims_core.words import plural
        offset = clock.describe(doc.walk, m, doc.offset_origin())  # raw: the appendix
        matching = (f"{plural(m.matched, 'photo')} matched to snapshots" + (
            "" if m.residual_s is None else f", within {m.residual_s:.1f} s (median)"))
    preset_name, settings = settings_rows(doc.settings, options.full_settings)
    rec = doc.record
    site = rec.get("site") or ""
    return {
        "title": f"SIMS inspection record — {site or doc.name}",
        "facts": [
            ("Site", site or "(not given)"),
            ("Inspector", rec.get("inspector") or "(not given)"),
            ("Date", _date(doc)),
            *((("Notes", rec["notes"]),) if rec.get("notes") else ()),
            ("Walk log", doc.log_path), ("Photos", doc.photos_dir or "none"),
            ("Records", f"{len(doc.walk):,} over {doc.walk.duration_s:.1f} s"),
            ("Heading method", doc.processed.method),
            ("Steps", f"{len(r.steps)}; path {walked.path_length:.1f} {walked_unit}"
                      + (f" as walked, {r.path_length:.1f} {unit} corrected"
                         if doc.processed.correction is not None else "")),
            ("Viewpoints", str(len(r.viewpoints))),
            *((("In this report", coverage(doc, shown)),) if len(vps) < len(r.viewpoints)
              else ()),
            ("Loop closure", f"{walked.loop_closure_error:.2f} {walked_unit} "
                             f"({walked.loop_closure_percent:.1f} % of the path) as walked"),
            *((("Route corrected", constraint_words(doc)),)
              if doc.processed.correction is not None else ()),
            ("Clock", offset),
            *((("Photo matching", matching),) if matching else ()),
            ("Floor plan", "none" if doc.plan is None else
             f"{os.path.basename(doc.plan.path)} ({doc.plan.scale():.4g} {unit}/px, turned "
             f"{doc.plan.rotation_deg():.1f}°)"),
            ("Made", f"{_dt.datetime.now().isoformat(sep=' ', timespec='seconds')} by SIMS "
                     f"{__version__}")],
        "settings": settings, "preset": preset_name, "full_settings": options.full_settings,
        "viewpoints": vps, "all_viewpoints": len(r.viewpoints),
        "categories": [(c.number, c.name, c.colour, c.visible) for c in doc.categories.values()],
        "problems": [(p.kind, p.subject, p.text, p.details) for p in doc.problems],
        "has_photos": doc.match is not None,
    }


def _job(job, info, route_img, processed, match, options, outputs, path):
    """Render the PDF into a file of its own and check it came out whole before it takes
    the target's place: a full disk, or a device such as /dev/full, is a message and the
    previous report stays."""
    import shutil
    import tempfile
    with outputs.replace(path) as tmp:
        special = os.path.exists(path) and not os.path.isfile(path)
        if not special:
            _render(job, info, route_img, processed, match, options, tmp, path)
        else:           # a device or a pipe, written in place: render aside, then copy
            with tempfile.TemporaryDirectory(prefix="sims-report-") as d:
                aside = os.path.join(d, "report.pdf")
                _render(job, info, route_img, processed, match, options, aside, path)
                try:
                    with open(aside, "rb") as src, open(tmp, "wb") as dst:
                        shutil.copyfileobj(src, dst)
                        dst.flush()
                except OSError as e:
                    raise SimsError(f"{path}: cannot write: {e.strerror or e}") from None
    return path


def _render(job, info, route_img, processed, match, options, tmp, path):
    writer = QPdfWriter(tmp)
    writer.setResolution(DPI)
    writer.setPageLayout(QPageLayout(QPageSize(QPageSize.PageSizeId.A4),
                                     QPageLayout.Orientation.Portrait,
                                     QMarginsF(15, 15, 15, 15),
                                     QPageLayout.Unit.Millimeter))
    writer.setTitle(info["title"])
    writer.setCreator(f"SIMS {__version__}")
    pg = _Pages(writer, info["title"])
    try:
        paint(pg, info, route_img, lambda vp: composite(job, processed, match, options, vp),
              job)
    finally:
        painted = pg.end()
    del writer                   # closes the file
    _check_pdf(tmp, painted, path)


def composite(job, processed, match, options, vp) -> tuple:
    """(QImage or None, [notes]) of one viewpoint of the report (None: no photo of it)."""
    from sims_core.photos import photowalk
    from sims_core.photos.composite import layout, render_report
    from .document.images import pil_to_qimage
    if match is None or not vp["matched"]:
        return None, []
    try:
        items = photowalk.viewpoint_items(processed, match, vp["index"])
        lay = layout(items, options)
        pil, drawn, notes = render_report(lay, options, cancel=job.cancelled)
        return (pil_to_qimage(pil) if drawn else None), lay.notes + notes
    except SimsError as e:
        return None, [str(e)]


def composites_job(job, info, processed, match, options) -> dict:
    """Every composite the report shows, made ahead (the print preview paints its pages on
    the GUI thread, where they must not be made): {viewpoint index: (QImage, notes)}."""
    out = {}
    vps = info["viewpoints"]
    for k, vp in enumerate(vps):
        job.check()
        job.progress(k, len(vps), f"viewpoint {vp['index'] + 1}")
        out[vp["index"]] = composite(job, processed, match, options, vp)
    return out


def paint(pg, info, route_img, composite_of, job=None) -> None:
    """The report's pages on `pg` (a PDF writer's or a printer's): the record, the route,
    the categories, each viewpoint (`composite_of(vp)` gives its composite), the
    appendices."""
    pg.text(info["title"], 16, True, 6)
    pg.table(["", ""], [[k, v] for k, v in info["facts"]], [0.22, 0.78], 9, wrap=True)
    pg.text("Route (north up; each marker carries its viewpoint's number and is split "
            "into one sector per category present; dashed: the loop-closure gap from "
            "the final viewpoint to the start)", 8.5, colour="#444444")
    pg.image(route_img, 0.46)
    pg.table(["category", "name", "shown"],
             [[n, Swatch(col, name), "yes" if vis else "no"]
              for n, name, col, vis in info["categories"]], [0.15, 0.65, 0.2])
    vps = info["viewpoints"]
    pg.new_page()
    for k, vp in enumerate(vps):
        if job is not None:
            job.check()
            job.progress(k, len(vps), f"viewpoint {vp['index'] + 1}")
        pg.need(pg.rect.height() * 0.3)
        pg.text(f"Viewpoint {vp['index'] + 1}" + (f" — {vp['time']}" if vp["time"] else "")
                + f" (at {vp['x']:.1f}, {vp['y']:.1f}; {vp['t_s']:.1f} s into the walk)",
                11, True, 3)
        if vp["note"]:
            pg.text(vp["note"], 9.5, gap=3)
        img, notes = composite_of(vp)
        for note in notes:
            pg.text(note, 8, colour="#a00000")
        if img is not None:
            pg.image(img, 0.32)
        elif not info["has_photos"]:
            pg.text("(no photo folder: no composite)", 8.5, colour="#666666")
        pg.table(["photo", "time", "into walk", "heading", "pitch", "category"],
                 vp["rows"], [0.2, 0.27, 0.12, 0.11, 0.1, 0.2], 8)
    if not vps and info["all_viewpoints"]:
        pg.text("No viewpoint is in this report: every category is unticked "
                "(tick categories in the Categories panel to include theirs).", 10)
    elif not vps:
        pg.text("The walk has no viewpoints (no snapshots).", 10)
    _appendix(pg, info)
    if job is not None:
        job.progress(len(vps), len(vps), "writing the PDF")


def _appendix(pg, info):
    """Problems (unmatched photos, the clock, damage: nothing of the walk is silently left
    out of the record) and the settings that differ from the preset (or all of them)."""
    pg.new_page()
    pg.text("Appendix A — problems and the clock", 13, True, 4)
    if info["problems"]:
        for kind, subject, text, details in info["problems"]:
            pg.text(f"{kind}{' — ' + subject if subject else ''}: {text}", 8.5, gap=2)
            if details:
                pg.text(f"    details: {details}", 7.5, gap=2, colour="#444444")
    else:
        pg.text("None: every photo matched a snapshot and the log is whole.", 9.5)
    pg.y += 6 * pg.pt
    rows = info["settings"]
    if info["full_settings"]:
        pg.text(f"Appendix B — every setting (compared with the {info['preset']} preset)",
                13, True, 4)
    else:
        pg.text(f"Appendix B — settings that differ from the {info['preset']} preset", 13,
                True, 4)
    if rows:
        pg.table(["setting", "value", f"{info['preset']} preset"], rows, [0.4, 0.3, 0.3], 8)
    else:
        pg.text(f"None: the walk was processed with the {info['preset']} preset as it is.",
                9.5)


#: the route's image on the page, px wide; the figure's own width (as on a screen: markers,
#: labels and lines keep their screen sizes in proportion) and its shape's limits (h / w)
ROUTE_WIDTH = 1800
FIGURE_WIDTH = 640
ROUTE_SHAPE = (0.6, 1.25)


def route_image(doc, width: int = ROUTE_WIDTH, options: Options | None = None):
    """The route of `doc` as the report prints it, `width` px wide: a figure of its own,
    light, fitted to the whole route, with the markers of the categories shown and the
    floor plan beneath, each marker numbered; no selection, no replay, unless `options` ask
    for the selected viewpoint's arrow. On the GUI thread."""
    options = options or Options()
    from PySide6.QtCore import Qt
    from .views.route_figure import RouteFigure
    if doc.processed is None:
        raise SimsError("no walk is open: nothing to report")
    xs, ys = doc.route_xy()
    vps = doc.processed.route.viewpoints
    mx = np.array([vp.x for vp in vps], float)
    my = np.array([vp.y for vp in vps], float)
    ax, ay = np.concatenate((xs, mx)), np.concatenate((ys, my))
    span_x, span_y = float(np.ptp(ax)) or 1.0, float(np.ptp(ay)) or 1.0
    shape = min(max(span_y / span_x, ROUTE_SHAPE[0]), ROUTE_SHAPE[1])
    fig = RouteFigure()
    plot = fig.plot
    # laid out at its own size, never on the screen (a hidden widget keeps Qt's default)
    plot.setAttribute(Qt.WidgetAttribute.WA_DontShowOnScreen)
    plot.resize(FIGURE_WIDTH, int(FIGURE_WIDTH * shape))
    try:
        plot.show()
        brushes = {c: fig.brush(k.colour) for c, k in doc.categories.items()}
        fig.markers.numbered = True
        fig.set_route(xs, ys, mx, my, doc.marker_cats, doc.categories_shown(), brushes, -1,
                      doc.processed.units)
        bearing = doc.arrow_bearing() if options.arrow else None
        if bearing is not None and 0 <= doc.selected < len(mx):
            fig.arrow.set_arrow((float(mx[doc.selected]), float(my[doc.selected])), bearing)
        if doc.processed.correction is not None:        # the route as walked, and pins
            pins = doc.pinned_positions()
            fig.set_correction(doc.route_xy(walked=True), pins)
        fig.set_plan(doc.plan)
        fig.fit()
        img = fig.image(width)
    finally:
        plot.close()
        plot.deleteLater()
    if img is None or img.isNull():
        raise SimsError("the route could not be drawn")
    return img


def export(doc, path: str, done, progress=None, report_options: Options | None = None):
    """Make the report of `doc` at `path` in the background; `done(path)` once it is in
    place (failures reach the document's `failed`)."""
    outputs = doc.outputs()
    outputs.check(path)
    info = gather(doc, report_options)
    img = route_image(doc, options=report_options)
    options = doc.composite_options()
    options.canvas_width = COMPOSITE_WIDTH
    options.border_px = max(3, COMPOSITE_WIDTH // 160) if doc.border else 0
    return doc.run(_job, info, img, doc.processed, doc.match, options, outputs, path,
                   done=done, name=f"the report {path}", progress=progress)


#: the composites' width for the print preview (made ahead and kept while it is open)
PRINT_COMPOSITE_WIDTH = 1000


_previews: list = []          # (preview dialog, its printer) of each preview open


def print_report(doc, parent, progress=None, report_options: Options | None = None,
                 shown=None):
    """Print the report of `doc`: its composites made in the background, then Qt's print
    preview (its Print button opens the print dialog), painted by the same `paint` as the
    PDF. `shown(dialog)` is called with the preview once it is open."""
    from PySide6.QtPrintSupport import QPrinter, QPrintPreviewDialog
    info = gather(doc, report_options)
    img = route_image(doc, options=report_options)
    options = doc.composite_options()
    options.canvas_width = PRINT_COMPOSITE_WIDTH
    options.border_px = max(3, PRINT_COMPOSITE_WIDTH // 160) if doc.border else 0

    def ready(made):
        printer = QPrinter(QPrinter.PrinterMode.HighResolution)
        printer.setPageLayout(QPageLayout(QPageSize(QPageSize.PageSizeId.A4),
                                          QPageLayout.Orientation.Portrait,
                                          QMarginsF(15, 15, 15, 15),
                                          QPageLayout.Unit.Millimeter))
        printer.setDocName(info["title"])
        dlg = QPrintPreviewDialog(printer, parent)
        dlg.setObjectName("printPreview")
        dlg.setWindowTitle(f"Print — {info['title']}")

        def pages(pr):
            pg = _Pages(pr, info["title"])
            try:
                paint(pg, info, img, lambda vp: made.get(vp["index"], (None, [])))
            finally:
                pg.end()
        dlg.paintRequested.connect(pages)
        # the printer is Python's to free: kept with the preview while it is open
        _previews.append((dlg, printer))

        def closed(_result, dlg=dlg):
            _previews[:] = [e for e in _previews if e[0] is not dlg]
            dlg.deleteLater()
        dlg.finished.connect(closed)
        from . import theme
        theme.style_preview(dlg)
        dlg.resize(900, 1000)
        dlg.open()
        if shown is not None:
            shown(dlg)
    return doc.run(composites_job, info, doc.processed, doc.match, options, done=ready,
                   name="the report to print", progress=progress)


def documents_dir() -> str:
    """Where a report is suggested: the user's documents folder (home without one)."""
    from PySide6.QtCore import QStandardPaths
    d = QStandardPaths.writableLocation(QStandardPaths.StandardLocation.DocumentsLocation)
    return d if d and os.path.isdir(d) else os.path.expanduser("~")


#: how long `sims report` waits for the walk to open and the report to be made
TIMEOUT_S = 3600


def make_report(log, photos, output, session_path=None, settings=None, progress=None,
                record=None) -> dict:
    """`sims report`: the report of the walk at `log` with the photos in `photos` (and the
    session's categories, floor plan and settings), at `output`: a document of its own,
    opened and reported as the window does, with no window."""
    from . import session
    from .document.model import Document
    from .qapp import application
    s = session.read(session_path) if session_path else None
    if s is not None:
        session.check_log(s, os.fspath(log))     # the session of this walk, not another's
        for note in s.notes:
            print(f"sims report: {s.path}: {note}", file=sys.stderr)
    if s is not None and settings is None:
        settings = s.settings
    application()
    doc = Document()
    messages = []
    doc.failed.connect(messages.append)

    def wait():
        doc.wait_idle(TIMEOUT_S)
        if messages:
            raise SimsError(messages[0])
    try:
        doc.open(os.fspath(log), os.fspath(photos), settings,
                 (lambda d: session.restore(d, s)) if s is not None else None)
        wait()
        if doc.processed is None:
            raise SimsError(f"{os.fspath(log)}: the walk did not open")
        for field, value in (record or {}).items():        # --site, --inspector, --notes
            if value is not None:
                doc.set_record(field, value)
        made = []
        export(doc, os.fspath(output), made.append, progress)
        wait()
        if not made:
            raise SimsError(f"{os.fspath(output)}: the report was not made")
        return {"output": os.fspath(output), "viewpoints": len(doc.marker_cats),
                "photos_matched": 0 if doc.match is None else doc.match.matched,
                "clock_offset_s": None if doc.match is None else doc.match.offset_s,
                "method": doc.processed.method,
                "floor_plan": None if doc.plan is None else doc.plan.path}
    finally:
        doc.end_live()
        doc.deleteLater()
