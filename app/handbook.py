"""Help ▸ Handbook: the user's guide inside the app.

The guide is the README's user part (first run, the tour of the window, settings, the
command line, troubleshooting, where SIMS keeps things, bad input), shown with its
screenshots, which ship in the package (`resources/screenshots`). A source checkout reads
its own README; an installed SIMS the copy in its package metadata (the README is the
package's description). Contents on the left go to each section; typing in the search box
finds text.
"""
from __future__ import annotations

import os
import re

from PySide6.QtCore import QUrl, Qt
from PySide6.QtGui import QTextDocument
from PySide6.QtWidgets import (QDialog, QHBoxLayout, QLineEdit, QListWidget, QPushButton,
                               QSplitter, QTextBrowser, QVBoxLayout, QWidget)

#: the README's sections from this heading on are the user's (up to DEVELOPER)
FIRST = "## First run"
DEVELOPER = "## For developers"


def readme_text() -> str:
    """The README: the checkout's own, else the installed package's description."""
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    path = os.path.join(here, "README.md")
    if os.path.isfile(path):
        with open(path, encoding="utf-8") as f:
            return f.read()
    from importlib import metadata
    try:
        meta = metadata.metadata("sims")
        return meta.get_payload() or meta.get("Description", "") or ""
    except metadata.PackageNotFoundError:
        return ""


def guide_markdown() -> str:
    """The user's part of the README, its screenshots pointing at the shipped files."""
    text = readme_text()
    a = text.find(FIRST)
    b = text.find(DEVELOPER)
    body = text[a if a >= 0 else 0:b if b > a else len(text)]
    title = "# SIMS handbook\n\n"
    from sims_core.resources import resource
    shots = resource("screenshots")
    body = re.sub(r"\]\((?:\./)?resources/screenshots/([^)]+)\)",
                  lambda m: "](" + QUrl.fromLocalFile(os.path.join(shots, m.group(1)))
                  .toString() + ")", body)
    return title + re.sub(r"\[([^\]]*)\]\((?:\./)?docs/([^)#]+\.md)\)", _doc_link, body)


#: the project's documents beside the README in a checkout (docs/*.md)
DOCS = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "docs")


def _doc_link(m) -> str:
    """A link to one of docs/*.md: the file itself where it is there (a checkout; it opens
    in the handbook, Back returns), else its name as text (an installed SIMS ships the guide
    without the project's documents)."""
    text, name = m.group(1), m.group(2)
    path = os.path.join(DOCS, name)
    if os.path.isfile(path):
        return f"[{text}]({QUrl.fromLocalFile(path).toString()})"
    return f"{text} (docs/{name} in SIMS's source)" if text.strip("`") != f"docs/{name}" \
        else f"{text} (in SIMS's source)"


def headings(md: str) -> list:
    """[(level, text)] of the guide's headings, in order."""
    out = []
    fence = False
    for line in md.splitlines():
        if line.startswith("```"):
            fence = not fence
        if fence:
            continue
        m = re.match(r"^(#{1,3}) (.+)$", line)
        if m:
            out.append((len(m.group(1)), m.group(2).strip()))
    return out


class Handbook(QDialog):
    def __init__(self, parent=None):
        super().__init__(parent)
        self.setObjectName("handbook")
        self.setWindowTitle("SIMS — handbook")
        self.md = guide_markdown()
        self.view = QTextBrowser()
        self.view.setObjectName("handbookText")
        self.view.setAccessibleName("Handbook")
        self.view.setOpenExternalLinks(True)      # web links; a document opens here
        self.view.setMarkdown(self.md)
        self.back = QPushButton("◀ Back")
        self.back.setObjectName("handbookBack")
        self.back.setAccessibleName("Back to the handbook")
        self.back.setEnabled(False)
        self.back.clicked.connect(self.go_back)
        self.view.sourceChanged.connect(self._opened)
        self._fit_images(820)
        self.contents = QListWidget()
        self.contents.setObjectName("handbookContents")
        self.contents.setAccessibleName("Contents")
        self.sections = headings(self.md)
        for level, text in self.sections:
            self.contents.addItem(("    " * (level - 1)) + text)
        self.contents.currentRowChanged.connect(self.go)
        self.search = QLineEdit()
        self.search.setObjectName("handbookSearch")
        self.search.setAccessibleName("Search the handbook")
        self.search.setPlaceholderText("Find in the handbook… (Enter: the next)")
        self.search.returnPressed.connect(self.find_next)
        left = QWidget()
        ll = QVBoxLayout(left)
        ll.setContentsMargins(0, 0, 0, 0)
        ll.addWidget(self.search)
        ll.addWidget(self.contents)
        ll.addWidget(self.back)
        split = QSplitter()
        split.addWidget(left)
        split.addWidget(self.view)
        split.setStretchFactor(1, 3)
        split.setSizes([260, 760])
        lay = QHBoxLayout(self)
        lay.addWidget(split)
        self.resize(1040, 720)

    def _fit_images(self, width: int) -> None:
        """The screenshots at most `width` px wide (their height in proportion)."""
        from PySide6.QtGui import QTextCursor
        doc = self.view.document()
        block = doc.begin()
        while block.isValid():
            it = block.begin()
            while not it.atEnd():
                frag = it.fragment()
                fmt = frag.charFormat()
                if fmt.isImageFormat():
                    img = fmt.toImageFormat()
                    size = doc.resource(QTextDocument.ResourceType.ImageResource.value,
                                        QUrl(img.name()))
                    if size is not None and hasattr(size, "width") and size.width() > width:
                        img.setWidth(width)
                        img.setHeight(size.height() * width / size.width())
                        cur = QTextCursor(doc)
                        cur.setPosition(frag.position())
                        cur.setPosition(frag.position() + frag.length(),
                                        QTextCursor.MoveMode.KeepAnchor)
                        cur.setCharFormat(img)
                it += 1
            block = block.next()

    def _image_width(self) -> int:
        """The widest a picture may be: the text's width once shown, else 720 px."""
        w = self.view.viewport().width() - 24
        return w if self.isVisible() and w > 200 else 720

    def _opened(self, url) -> None:
        """A document opened from its link: its pictures fit as the guide's do."""
        self.back.setEnabled(not url.isEmpty())
        if not url.isEmpty():
            self._fit_images(self._image_width())

    def go_back(self) -> None:
        """From a document opened by its link back to where the handbook was."""
        if self.view.isBackwardAvailable():           # one document to another before
            self.view.backward()
            return
        self.view.clearHistory()                      # the handbook itself again
        self.view.setSource(QUrl())
        self.view.setMarkdown(self.md)
        self._fit_images(self._image_width())
        self.back.setEnabled(False)

    def go(self, row: int) -> None:
        """Scroll to section `row` of the contents."""
        if not 0 <= row < len(self.sections):
            return
        text = self.sections[row][1]
        text = re.sub(r"[`*]", "", text)
        doc = self.view.document()
        cur = doc.find(text, 0, QTextDocument.FindFlag.FindCaseSensitively)
        while not cur.isNull() and cur.block().blockFormat().headingLevel() == 0:
            cur = doc.find(text, cur, QTextDocument.FindFlag.FindCaseSensitively)
        if not cur.isNull():
            self.view.setTextCursor(cur)
            bar = self.view.verticalScrollBar()
            bar.setValue(bar.maximum())               # then back: the heading at the top
            self.view.ensureCursorVisible()

    def find_next(self) -> bool:
        text = self.search.text().strip()
        if not text:
            return False
        if self.view.find(text):
            return True
        cur = self.view.textCursor()                  # from the top again
        cur.movePosition(cur.MoveOperation.Start)
        self.view.setTextCursor(cur)
        return self.view.find(text)

    def keyPressEvent(self, ev):
        if ev.key() == Qt.Key.Key_F and ev.modifiers() & Qt.KeyboardModifier.ControlModifier:
            self.search.setFocus()
            self.search.selectAll()
            return
        super().keyPressEvent(ev)
