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
def test_colours_meet_the_contrast_they_need(dark):
    bg = theme.PLOT[dark]["background"]
    assert theme.contrast(theme.PLOT[dark]["text"], bg) >= 4.5
    assert theme.contrast(theme.PLOT[dark]["axis"], bg) >= 4.5
    cols = theme.METHOD_COLOURS[dark]
    for m, c in cols.items():
        assert theme.contrast(c, bg) >= 3.0, m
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
