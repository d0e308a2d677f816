"""Accessible names for every interactive control: what a screen reader says for it.

Panels name their own controls where a name says more than their label (the categories'
rows, the route, the composite). `fill(root)` gives every other control without a name or
text one from what a sighted user reads beside it: its form label, the text of the check
box or button it is part of, its tooltip's first clause, its purpose from its object name.
The window runs it when panels are built or rebuilt (a walk's categories); `unnamed(root)`
is what a test checks is empty.
"""
from __future__ import annotations

import re

from PySide6.QtWidgets import (QAbstractButton, QAbstractItemView, QAbstractSlider, QAbstractSpinBox, QComboBox, QFormLayout,
                               QHeaderView, QLabel, QLineEdit, QPlainTextEdit, QScrollBar,
                               QTabBar, QTextEdit, QWidget)

INTERACTIVE = (QAbstractButton, QAbstractSlider, QAbstractSpinBox, QComboBox, QLineEdit,
               QPlainTextEdit, QTextEdit, QAbstractItemView, QTabBar)

#: a name longer than this is cut at a word
MAX_NAME = 70


def _interactive(w: QWidget) -> bool:
    if isinstance(w, INTERACTIVE):
        return True
    try:                                  # the plots (pyqtgraph's views take the keyboard)
        import pyqtgraph as pg
        return isinstance(w, pg.GraphicsView)
    except ImportError:          # pragma: no cover
        return False


def _has_name(w: QWidget) -> bool:
    if w.accessibleName().strip():
        return True
    if isinstance(w, QAbstractButton) and w.text().replace("&", "").strip():
        return True
    return False


def _clean(text: str) -> str:
    text = re.sub(r"<[^>]+>", "", text or "").replace("&", "").strip().rstrip(":")
    return text


def _short(text: str) -> str:
    text = _clean(text)
    for stop in (" (", ". ", "; ", ": ", " — "):
        k = text.find(stop)
        if 8 < k:
            text = text[:k]
    if len(text) > MAX_NAME:
        text = text[:MAX_NAME].rsplit(" ", 1)[0] + "…"
    return text.rstrip(".")


def _in_layout(lay, w) -> bool:
    for k in range(lay.count()):
        item = lay.itemAt(k)
        if item.widget() is w or (item.widget() is not None and item.widget().isAncestorOf(w)):
            return True
        if item.layout() is not None and _in_layout(item.layout(), w):
            return True
    return False


def _form_label(w: QWidget) -> str:
    """The label a form row puts beside `w` (or beside the row `w` is in)."""
    x = w.parentWidget()
    for _ in range(3):
        if x is None:
            break
        for form in x.findChildren(QFormLayout):
            for row in range(form.rowCount()):
                field = form.itemAt(row, QFormLayout.ItemRole.FieldRole)
                if field is None:
                    continue
                hit = field.widget() is w or (field.widget() is not None and
                                              field.widget().isAncestorOf(w)) or \
                    (field.layout() is not None and _in_layout(field.layout(), w))
                if hit:
                    lab = form.itemAt(row, QFormLayout.ItemRole.LabelRole)
                    lab = lab.widget() if lab is not None else None
                    if isinstance(lab, QLabel) and _clean(lab.text()):
                        return _clean(lab.text())
                    if isinstance(lab, QAbstractButton) and _clean(lab.text()):
                        return _clean(lab.text())
        x = x.parentWidget()
    return ""


def _humanize(name: str) -> str:
    name = re.sub(r"^(setting_|qt_)", "", name or "")
    name = re.sub(r"([a-z])([A-Z])", r"\1 \2", name).replace("_", " ").strip()
    return name[:1].upper() + name[1:]


def derive(w: QWidget) -> str:
    """A name for `w` from what is shown with it ('' when nothing says anything)."""
    if isinstance(w, QScrollBar):
        return "Horizontal scroll bar" if w.orientation().name == "Horizontal" \
            else "Vertical scroll bar"
    if isinstance(w, QHeaderView):
        return "Column headers" if w.orientation().name == "Horizontal" else "Row headers"
    if isinstance(w, QLineEdit) and isinstance(w.parentWidget(), QComboBox):
        return derive(w.parentWidget())
    if isinstance(w, QLineEdit) and w.objectName() == "qt_spinbox_lineedit" and \
            w.parentWidget() is not None:
        return derive(w.parentWidget()) or _short(w.parentWidget().accessibleName())
    if isinstance(w, QTabBar):
        dock = w.parentWidget()
        return "Panels" if dock is not None else "Tabs"
    if w.accessibleName().strip():
        return w.accessibleName()
    for source in (_form_label(w), w.toolTip(), getattr(w, "placeholderText", lambda: "")(),
                   w.whatsThis()):
        if _short(source):
            return _short(source)
    if isinstance(w, QComboBox) and w.parentWidget() is not None:
        lab = _label_before(w)
        if lab:
            return lab
    return _humanize(w.objectName())


def _label_before(w: QWidget) -> str:
    """The text of the label just before `w` in its layout (a toolbar's 'Heading method:')."""
    lay = w.parentWidget().layout() if w.parentWidget() is not None else None
    if lay is None:
        return ""
    k = lay.indexOf(w)
    for j in range(k - 1, -1, -1):
        item = lay.itemAt(j)
        x = item.widget() if item is not None else None
        if isinstance(x, QLabel) and _clean(x.text()):
            return _clean(x.text())
        if x is not None:
            break
    return ""


def fill(root: QWidget) -> int:
    """Name every interactive control under `root` that has none; how many were named."""
    n = 0
    for w in [root, *root.findChildren(QWidget)]:
        if not _interactive(w) or _has_name(w):
            continue
        name = derive(w)
        if name:
            w.setAccessibleName(name)
            n += 1
    return n


def unnamed(root: QWidget, visible_only: bool = True) -> list:
    """The interactive controls under `root` without a name or text (what a screen reader
    could only call 'button' or 'edit')."""
    out = []
    for w in root.findChildren(QWidget):
        if not _interactive(w) or (visible_only and not w.isVisibleTo(root)):
            continue
        if isinstance(w, QAbstractItemView) and isinstance(w.parentWidget(), QWidget) and \
                w.parentWidget().inherits("QComboBoxPrivateContainer"):
            continue                          # a combo box's own popup list
        if not _has_name(w):
            out.append(w)
    return out


def describe(w: QWidget) -> str:
    return f"{type(w).__name__} {w.objectName()!r} in {type(w.parentWidget()).__name__}"



#: a focused view (the route, the composite, a plot) says so with a frame in the palette's
#: highlight colour (Fusion draws its own focus on buttons, boxes and fields)
FOCUS_FRAME = ("QGraphicsView { border: 2px solid transparent; }"
               "QGraphicsView:focus { border: 2px solid palette(highlight); }")


def focus_frames(root: QWidget) -> None:
    """The focus frame on every graphics view under `root` that takes the keyboard."""
    from PySide6.QtCore import Qt
    from PySide6.QtWidgets import QGraphicsView
    for v in root.findChildren(QGraphicsView):
        if v.focusPolicy() != Qt.FocusPolicy.NoFocus and not v.styleSheet():
            v.setStyleSheet(FOCUS_FRAME)
