"""Help for a serial port that will not open: the Live panel's "Why can't I open the port?".

On Linux a port refused with "permission denied" is nearly always the `dialout` group: the
user must be added to it once, and the group takes effect at the next login. The help says
so with the exact command, tells whether this login already has the group (or was added
and has not logged in again since), and covers the other systems' port names.
"""
from __future__ import annotations

import html
import sys

from PySide6.QtCore import Qt
from PySide6.QtGui import QGuiApplication
from PySide6.QtWidgets import QDialog, QDialogButtonBox, QLabel, QVBoxLayout

from sims_core.live.ports import DIALOUT_COMMAND, dialout_status

LINK_TEXT = "Why can't I open the port?"


def status_line(status: dict | None) -> str:
    """Where this login stands with the port's group, in one sentence."""
    if status is None:
        return ""
    g, user = status["group"], status["user"]
    if status.get("root"):
        return "This login is root, which may open any port: another program may hold it."
    if status["active"]:
        return (f"This login ({user}) already has the {g} group: if the port is still "
                f"refused, another program may hold it, or the device's group is not {g} "
                f"(see ls -l below).")
    if status["member"]:
        return (f"{user} is in the {g} group, but this login started before that: log out "
                f"and back in (or restart) and open the port again.")
    return f"{user} is not in the {g} group yet: run the command below once."


def help_html(status: dict | None, platform: str | None = None) -> str:
    platform = platform or sys.platform
    cmd = html.escape(DIALOUT_COMMAND)
    parts = []
    if platform.startswith("linux"):
        parts.append(
            "<p>On Linux, serial ports (<tt>/dev/ttyUSB0</tt>, <tt>/dev/ttyACM0</tt>) belong to "
            "the <b>dialout</b> group, and only its members may open them. Add yourself once, "
            "in a terminal:</p>"
            f"<pre>  {cmd}</pre>"
            "<p>then <b>log out and back in</b> (or restart): a new group takes effect only "
            "at the next login. <tt>groups</tt> then lists <tt>dialout</tt>.</p>")
        line = status_line(status)
        if line:
            parts.append(f"<p><i>{html.escape(line)}</i></p>")
        parts.append(
            "<p>To see which group a port belongs to: <tt>ls -l /dev/ttyUSB0</tt> (on some "
            "distributions it is <tt>uucp</tt>; add yourself to that one instead).</p>")
    else:
        parts.append("<p>A port that will not open is usually held by another program (a "
                     "terminal, the rig's own tool): close it and connect again.</p>")
    parts.append(
        "<p>Port names: <tt>/dev/ttyUSB0</tt> on Linux, <tt>COM3</tt> (or another number, "
        "see the Device Manager) on Windows, <tt>/dev/cu.usbserial-*</tt> on macOS. "
        "<b>Refresh</b> lists the ports the system sees; the command line's "
        "<tt>sims capture --list</tt> does the same.</p>")
    return "".join(parts)


def show_help(parent) -> QDialog:
    """The help, in a window that does not block the main one (returned, already shown)."""
    box = QDialog(parent)
    box.setObjectName("portHelp")
    box.setWindowTitle("SIMS — opening a serial port")
    box.setAttribute(Qt.WidgetAttribute.WA_DeleteOnClose)
    lay = QVBoxLayout(box)
    text = QLabel(help_html(dialout_status()))
    text.setObjectName("portHelpText")
    text.setWordWrap(True)
    text.setTextFormat(Qt.TextFormat.RichText)
    text.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
    text.setMinimumWidth(520)
    lay.addWidget(text)
    buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Close)
    buttons.rejected.connect(box.close)
    if sys.platform.startswith("linux"):
        copy = buttons.addButton("Copy the command", QDialogButtonBox.ButtonRole.ActionRole)
        copy.setObjectName("copyCommand")
        copy.clicked.connect(lambda: QGuiApplication.clipboard().setText(DIALOUT_COMMAND))
    lay.addWidget(buttons)
    box.show()
    return box


def help_link(panel) -> QLabel:
    """The "Why can't I open the port?" link under the Live panel's buttons."""
    link = QLabel(f'<a href="#port-help">{LINK_TEXT}</a>')
    link.setObjectName("portHelpLink")
    link.setTextInteractionFlags(Qt.TextInteractionFlag.LinksAccessibleByMouse
                                 | Qt.TextInteractionFlag.LinksAccessibleByKeyboard)
    link.setToolTip("Serial port permissions (the dialout group on Linux) and port names")
    link.linkActivated.connect(lambda _: setattr(panel, "port_help", show_help(panel)))
    return link
