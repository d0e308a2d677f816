"""One theme for every view: the plots' backgrounds, axes, grids and legends, and the
heading methods' colours, light or dark, with the contrast WCAG asks for (4.5:1 for text,
3:1 for lines against their background; `contrast` measures it).

The route has its own palette (`views.route_figure.LIGHT`/`DARK`); the plots of the step
signal, the headings, the sweep chart and the coverage guide take theirs from `PLOT` via
`style_plot`, and the window switches them all at once (`MainWindow.set_dark`).
"""
from __future__ import annotations

import weakref

import pyqtgraph as pg
from PySide6.QtGui import QColor, QPalette

PLOT = {
    False: dict(background="#fbfbf8", axis="#404040", text="#202020", grid=0.2,
                legend_brush=(255, 255, 255, 210), legend_pen="#c0c0c0"),
    True: dict(background="#1d1f21", axis="#c8c8c8", text="#e8e8e8", grid=0.25,
               legend_brush=(29, 31, 33, 210), legend_pen="#555555"),
}

#: a colour per heading method, distinct from one another and at least 3:1 against the
#: plot's background in each theme
METHOD_COLOURS = {
    False: {"compass": "#000000", "gyro": "#7a6e00", "compass2d": "#5c5c5c",
            "complementary": "#00795a", "kalman": "#0050a0", "toggle": "#c0392b",
            "compensating": "#a8467f", "adaptive": "#6a2fb0"},
    True: {"compass": "#f0f0f0", "gyro": "#e6a700", "compass2d": "#4fd0dc",
           "complementary": "#2fcf9a", "kalman": "#6fb0ff", "toggle": "#ff8a4a",
           "compensating": "#f08ac8", "adaptive": "#b48cff"},
}


#: the window's own text in a tone (a found value's note, a warning, an error): each at
#: least 4.5:1 on the window's background in its theme
TONES = {
    "muted": {False: "#5f5f5f", True: "#a0a0a0"},
    "warning": {False: "#7a5a00", True: "#e0b84a"},
    "error": {False: "#b00020", True: "#ff8a80"},
}
_toned: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()   # widget -> tone
_dark = False


def tone(widget, name: str) -> None:
    """Draw `widget`'s text in the tone `name` of TONES, in whichever theme is in force,
    now and after a switch (`retone`): a style sheet's fixed colour ("color: gray") stays
    the same on the dark background, where it no longer reads."""
    _toned[widget] = name
    _apply_tone(widget, name)


def _apply_tone(widget, name):
    pal = widget.palette()
    pal.setColor(QPalette.ColorRole.WindowText, QColor(TONES[name][_dark]))
    pal.setColor(QPalette.ColorRole.Text, QColor(TONES[name][_dark]))
    widget.setPalette(pal)


def retone(dark: bool) -> None:
    """The theme switched (`qapp.apply_palette`): every toned widget takes its tone's new
    colour, and rich text (a link) is laid out again in the new palette's link colour,
    which a label keeps from when its text was set."""
    global _dark
    _dark = bool(dark)
    from PySide6.QtWidgets import QApplication, QLabel
    for widget, name in list(_toned.items()):
        try:
            _apply_tone(widget, name)
        except RuntimeError:           # its C++ side is gone
            pass
    app = QApplication.instance()
    if app is None:
        return
    for top in app.topLevelWidgets():
        for label in top.findChildren(QLabel):
            text = label.text()
            if "<a " in text:
                label.setText("")
                label.setText(text)


def style_preview(dialog) -> None:
    """A print preview in the theme: its pages stay paper (what is printed), the desk
    around them the theme's background (Qt paints it a fixed light grey, glaring in the
    dark)."""
    from PySide6.QtGui import QBrush, QColor
    from PySide6.QtWidgets import QGraphicsView
    for view in dialog.findChildren(QGraphicsView):
        view.setBackgroundBrush(QBrush(QColor(PLOT[True]["background"])) if _dark
                                else QBrush(QColor("#a0a0a4")))


def _lum(colour: str) -> float:
    h = colour.lstrip("#")
    r, g, b = (int(h[i:i + 2], 16) / 255 for i in (0, 2, 4))

    def f(c):
        return c / 12.92 if c <= 0.03928 else ((c + 0.055) / 1.055) ** 2.4
    return 0.2126 * f(r) + 0.7152 * f(g) + 0.0722 * f(b)


def contrast(a: str, b: str) -> float:
    """The WCAG contrast ratio of two colours ('#rrggbb'), 1 to 21."""
    la, lb = sorted((_lum(a), _lum(b)), reverse=True)
    return (la + 0.05) / (lb + 0.05)


def style_plot(widget_or_item, dark: bool) -> None:
    """A pyqtgraph PlotWidget (or PlotItem, or GraphicsLayoutWidget's plots) in the theme:
    background, axes and their labels, the grid, the legend."""
    c = PLOT[bool(dark)]
    items = []
    if isinstance(widget_or_item, pg.GraphicsLayoutWidget):
        widget_or_item.setBackground(c["background"])
        items = [i for i in widget_or_item.ci.items if isinstance(i, pg.PlotItem)]
    elif isinstance(widget_or_item, pg.PlotWidget):
        widget_or_item.setBackground(c["background"])
        items = [widget_or_item.getPlotItem()]
    else:
        items = [widget_or_item]
    for p in items:
        for name in ("left", "bottom", "right", "top"):
            ax = p.getAxis(name)
            if ax is None:
                continue
            ax.setPen(c["axis"])
            ax.setTextPen(c["text"])
            if ax.label is not None:
                ax.label.setDefaultTextColor(pg.mkColor(c["text"]))
        legend = getattr(p, "legend", None)
        if legend is not None:
            legend.setBrush(pg.mkBrush(*c["legend_brush"]))
            legend.setPen(pg.mkPen(c["legend_pen"]))
            legend.setLabelTextColor(c["text"])
        if p.titleLabel is not None and p.titleLabel.text:
            p.titleLabel.setText(p.titleLabel.text, color=c["text"])
