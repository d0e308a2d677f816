"""One theme throughout (issue 26): light and dark apply to every view and plot and the
floor plan's underlay, with text at 4.5:1 and route lines at 3:1 against what is beneath
them, measured on the rendered pixels."""
import numpy as np
import pytest
from PySide6.QtGui import QColor

from app import theme
from app.views.route_figure import DARK, LIGHT


def _img(widget):
    img = widget.grab().toImage()
    return img


def _dominant(img):
    """The most common colour of an image (its background)."""
    w, h = img.width(), img.height()
    cols = {}
    for x in range(0, w, 7):
        for y in range(0, h, 7):
            c = img.pixelColor(x, y).name()
            cols[c] = cols.get(c, 0) + 1
    return max(cols, key=cols.get)


@pytest.mark.parametrize("dark", [False, True])
def test_every_plot_takes_the_theme(win, dark):
    w = win.window
    w.set_dark(dark)
    for key in ("signals", "headings", "sweeps"):
        w.docks[key].show()
        w.docks[key].raise_()
    win.wait()
    want = theme.PLOT[dark]["background"]
    for plot in (w.signals.plot, w.headings.glw, w.sweeps.plot, w.coverage.plot,
                 w.route.plot):
        bg = plot.backgroundBrush().color().name()
        assert bg in (want, (DARK if dark else LIGHT)["background"]), plot.objectName()
    # the rendered route view: its background is the theme's, not white in the dark
    got = _dominant(_img(w.route.plot.viewport()))
    assert theme.contrast(got, (DARK if dark else LIGHT)["background"]) < 1.2


@pytest.mark.parametrize("dark", [False, True])
def test_colours_meet_the_contrast_they_need(dark, qapp):
    bg = theme.PLOT[dark]["background"]
    assert theme.contrast(theme.PLOT[dark]["text"], bg) >= 4.5
    assert theme.contrast(theme.PLOT[dark]["axis"], bg) >= 4.5
    cols = theme.METHOD_COLOURS[dark]
    for m, c in cols.items():
        assert theme.contrast(c, bg) >= 3.0, m
    # the window's toned text (a found value, a warning, an error) on its window colour
    from PySide6.QtGui import QPalette
    from PySide6.QtWidgets import QApplication
    from app.qapp import apply_palette
    app = QApplication.instance()
    apply_palette(app, dark)
    try:
        window = app.palette().color(QPalette.ColorRole.Window).name()
        for name, tones in theme.TONES.items():
            assert theme.contrast(tones[dark], window) >= 4.5, name
        placeholder = app.palette().color(QPalette.ColorRole.PlaceholderText).name()
        base = app.palette().color(QPalette.ColorRole.Base).name()
        assert theme.contrast(placeholder, base) >= 4.5
    finally:
        apply_palette(app, False)
    route = DARK if dark else LIGHT
    assert theme.contrast(route["path"], route["background"]) >= 3.0
    assert theme.contrast(route["text"], route["background"]) >= 4.5
    # the methods are told apart: no two share nearly one colour
    vals = [np.array([QColor(c).red(), QColor(c).green(), QColor(c).blue()], float)
            for c in cols.values()]
    for i in range(len(vals)):
        for j in range(i + 1, len(vals)):
            assert np.abs(vals[i] - vals[j]).sum() > 90, (list(cols)[i], list(cols)[j])


def test_a_floor_plan_under_the_dark_route_keeps_the_route_visible(win, tmp_path):
    """A light drawing under the dark theme's light route: the plan is shown inverted, and
    the route's line stands out from it by 3:1 on the rendered pixels."""
    from PIL import Image, ImageDraw
    plan = tmp_path / "plan.png"
    im = Image.new("RGB", (400, 300), "white")
    d = ImageDraw.Draw(im)
    for x in range(0, 400, 40):
        d.line([(x, 0), (x, 300)], fill="black", width=2)
    im.save(plan)
    win.load_plan(plan)
    w = win.window
    w.set_dark(True)
    win.wait()
    assert w.route.figure.plan_item.image.mean() < 80        # dark paper
    bg = _dominant(_img(w.route.plot.viewport()))
    assert theme.contrast(DARK["path"], bg) >= 3.0
    w.set_dark(False)
    win.wait()
    assert w.route.figure.plan_item.image.mean() > 170


def test_the_heading_plots_read(win, qtbot):
    """Every quarter of the heading axis labelled with its compass point, no legend over
    the data, an unwrapped view on request."""
    v = win.window.headings
    win.window.docks["headings"].show()
    win.window.docks["headings"].raise_()
    win.wait()
    ax = v.upper.getAxis("left")
    labels = [t for _v, t in ax._tickLevels[0]]
    assert labels == ["0 N", "90 E", "180 S", "270 W", "360 N"]
    assert v.upper.legend is None and v.lower.legend is None
    assert "2-D compass" in v.sensors.text()
    qtbot.waitUntil(lambda: bool(v._series), timeout=20000)
    m = win.settings()["method"]
    c = v.curves[m]
    y = c.getOriginalDataset()[1]
    assert np.nanmax(y) <= 360 and np.isnan(y).any()          # wrapped, broken at 0/360
    v.unwrap.setChecked(True)
    win.wait()
    y = c.getOriginalDataset()[1]
    np.testing.assert_array_equal(y, v._series[m])             # continuous, no breaks
    assert not np.isnan(y).any() and np.ptp(y) > 360           # ten laps add up
    assert v.upper.getAxis("left")._tickLevels is None
    v.unwrap.setChecked(False)
    win.wait()
    np.testing.assert_array_equal(c.getOriginalDataset()[1], v._wrapped[m])


def test_no_wall_at_a_wrap_however_far_out_the_view_is(win, qtbot):
    """Drawn every ds-th sample, a wrapped heading still breaks at 0/360°: no segment of
    what is drawn jumps more than 180°."""
    v = win.window.headings
    win.window.docks["headings"].show()
    win.window.docks["headings"].raise_()
    win.wait()
    qtbot.waitUntil(lambda: bool(v._series), timeout=20000)
    m = win.settings()["method"]
    c = v.curves[m]
    for c in (v.curves[m], v.raw["compass"]):
        x, y = c.getData()               # what is drawn (subsampled)
        ok = np.isfinite(y)
        jumps = np.abs(np.diff(y))[ok[1:] & ok[:-1]]
        assert c.opts["downsample"] >= 1 and len(y) > 10
        assert (jumps <= 180).all(), c.opts["downsample"]


def _pixels(img):
    from PySide6.QtGui import QImage
    img = img.convertToFormat(QImage.Format.Format_RGB888)
    w, h, bpl = img.width(), img.height(), img.bytesPerLine()
    a = np.frombuffer(img.constBits(), np.uint8, count=bpl * h).reshape(h, bpl)
    return a[:, :w * 3].reshape(h, w, 3).astype(float)


def _luminance(rgb):
    c = rgb / 255.0
    c = np.where(c <= 0.03928, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    return c @ np.array([0.2126, 0.7152, 0.0722])


@pytest.mark.parametrize("dark", [False, True])
def test_every_text_in_sight_reads_at_4_5_to_1_on_the_rendered_pixels(win, dark):
    """Each dock brought forward in turn, the window grabbed: every label and enabled
    button in full sight has a pixel (its glyphs' cores) at 4.5:1 or more against its
    background, the colour it covers most. A fixed colour (a style sheet's gray, a link
    laid out in the light theme's blue) fails this in the other theme."""
    from PySide6.QtWidgets import QAbstractButton, QLabel
    mw = win.window
    mw.set_dark(dark)
    win.wait()
    worst, checked = {}, set()
    for key, dock in mw.docks.items():
        dock.show()
        dock.raise_()
        win.wait()
        full = _pixels(mw.grab().toImage())
        for w in mw.findChildren(QLabel) + mw.findChildren(QAbstractButton):
            if not (w.isVisible() and w.isEnabled() and any(c.isalnum() for c in w.text())):
                continue                  # ("…": three dots too small for a glyph's core)
            if isinstance(w, QLabel) and w.pixmap() is not None and not w.pixmap().isNull():
                continue
            seen = w.visibleRegion().boundingRect()
            if seen.size() != w.size() or w.width() < 6 or w.height() < 6:
                continue                              # not in full sight (scrolled, hidden)
            tl = w.mapTo(mw, seen.topLeft())
            a = full[tl.y():tl.y() + w.height(), tl.x():tl.x() + w.width()].reshape(-1, 3)
            if len(a) < w.width() * w.height():
                continue                              # partly outside the window
            vals, counts = np.unique(a, axis=0, return_counts=True)
            lb = _luminance(vals[counts.argmax()][None])[0]
            lum = _luminance(a)
            ratio = max((lum.max() + 0.05) / (lb + 0.05), (lb + 0.05) / (lum.min() + 0.05))
            name = f"{type(w).__name__} {w.objectName() or w.text()[:40]!r}"
            checked.add(name)
            worst[name] = min(ratio, worst.get(name, 99.0))
    assert len(checked) > 60                       # the window's texts, not a handful
    low = {n: round(r, 2) for n, r in worst.items() if r < 4.5}
    assert not low, low
