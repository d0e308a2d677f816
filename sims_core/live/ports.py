"""Serial ports: listing them, opening them with messages a user can act on, and finding a
device again by its identity (USB vendor, product and serial number) after it was unplugged,
since the port name it comes back under may differ (`/dev/ttyUSB0` becomes `ttyUSB1`)."""
from __future__ import annotations

import errno
import os
import sys
from dataclasses import dataclass

from ..errors import SimsError

DIALOUT_HINT = ("on Linux, serial ports belong to the 'dialout' group: run "
                "'sudo usermod -aG dialout $USER', then log out and back in")
DIALOUT_COMMAND = "sudo usermod -aG dialout $USER"


def dialout_status(group: str = "dialout") -> dict | None:
    """Whether this process may open serial ports through their group (Linux):
    {"group", "user", "member": listed in the group, "active": this login has it, "root"}.
    A user added with usermod is a member at once but active only after logging in again.
    None where the system has no such group (not Linux, or another distribution's naming)."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        import grp
        import pwd
        g = grp.getgrnam(group)
        me = pwd.getpwuid(os.getuid())
    except (ImportError, KeyError):
        return None
    member = me.pw_name in g.gr_mem or me.pw_gid == g.gr_gid or os.getuid() == 0
    active = g.gr_gid in os.getgroups() or os.getegid() == g.gr_gid or os.geteuid() == 0
    return {"group": group, "user": me.pw_name, "member": member, "active": active,
            "root": os.geteuid() == 0}


def list_ports() -> list:
    """Every serial port the system knows: dicts of device, description, vid, pid,
    serial_number, location (None where the port does not have them)."""
    try:
        from serial.tools import list_ports as lp
        found = lp.comports()
    except Exception:  # pragma: no cover - a platform without enumeration
        found = []
    out = []
    for p in sorted(found, key=lambda p: p.device):
        out.append({"device": p.device, "description": p.description or "",
                    "vid": p.vid, "pid": p.pid, "serial_number": p.serial_number,
                    "location": p.location})
    return out


def pty_stamp(path: str) -> int | None:
    """For a pseudo-terminal named by the kernel (`/dev/pts/N`, not a link to one): when
    its node was made (st_ctime, ns), which reading and writing leave alone. The kernel
    gives a closed pseudo-terminal's name to the next one any program opens, so the name
    alone does not say it is the same one. None for any other port."""
    if "://" in path or os.path.islink(path) or not path.startswith("/dev/pts/"):
        return None
    try:
        return os.stat(path).st_ctime_ns
    except OSError:
        return None


@dataclass(frozen=True)
class PortIdentity:
    """What makes a port the same device: USB ids and serial number where it has them,
    else its path (a link, a built-in port; a pseudo-terminal's kernel name with the time
    its node was made)."""

    path: str
    vid: int | None = None
    pid: int | None = None
    serial_number: str | None = None
    pty: int | None = None          # pty_stamp of a pseudo-terminal's kernel name

    @classmethod
    def of(cls, path: str, ports=None) -> "PortIdentity":
        """The identity of the port at `path` (by the listing, when it is listed)."""
        real = os.path.realpath(path) if "://" not in path else path
        for p in (ports if ports is not None else list_ports()):
            if p["device"] in (path, real) and p.get("vid") is not None:
                return cls(path, p["vid"], p["pid"], p.get("serial_number"))
        return cls(path, pty=pty_stamp(path))

    def replaced(self) -> bool:
        """A pseudo-terminal's name now belongs to another one (the rig's closed; a
        program opened a new one): never the same device again."""
        if self.pty is None:
            return False
        now = pty_stamp(self.path)
        return now is not None and now != self.pty

    @property
    def by_usb(self) -> bool:
        return self.vid is not None

    def resolve(self, ports=None) -> str | None:
        """Where the device is now: the listed port with the same USB identity (never one
        with another serial number), or the path when identity is the path; None while
        it is away."""
        if self.pty is not None:        # the same pseudo-terminal, or none
            return self.path if pty_stamp(self.path) == self.pty else None
        if not self.by_usb:
            return self.path if ("://" in self.path or os.path.exists(self.path)) else None
        same = [p for p in (ports if ports is not None else list_ports())
                if p.get("vid") == self.vid and p.get("pid") == self.pid
                and p.get("serial_number") == self.serial_number]
        if not same:
            return None
        for p in same:  # the same name if it came back under it
            if p["device"] == self.path:
                return p["device"]
        return same[0]["device"] if self.serial_number is not None or len(same) == 1 else None

    def describe(self) -> str:
        if self.by_usb:
            sn = f" serial {self.serial_number}" if self.serial_number else ""
            return f"{self.path} (USB {self.vid:04x}:{self.pid:04x}{sn})"
        return self.path


def open_port(device: str, baud: int = 115200, timeout: float = 0.05):
    """An open pyserial port (8N1, no flow control); SimsError saying what to do otherwise."""
    import serial
    if not isinstance(baud, int) or baud <= 0 or baud > 12_000_000:
        raise SimsError(f"--baud {baud}: expected a positive rate in bits per second, e.g. "
                        f"115200")
    try:
        return serial.serial_for_url(device, baudrate=baud, bytesize=8, parity="N",
                                     stopbits=1, timeout=timeout, exclusive=True)
    except serial.SerialException as e:
        raise SimsError(explain(device, e)) from None
    except (OSError, ValueError) as e:
        raise SimsError(explain(device, e)) from None


def explain(device: str, e: BaseException) -> str:
    """One line on why a port would not open or stopped, with the fix where there is one."""
    code = getattr(e, "errno", None)
    text = str(e)
    if code == errno.EACCES or "Permission denied" in text:
        hint = DIALOUT_HINT if sys.platform.startswith("linux") else \
            "ask for access to the port"
        return f"{device}: permission denied; {hint}"
    if code == errno.ENOENT or "No such file" in text or "could not open port" in text \
            and "FileNotFound" in text:
        return f"{device}: no such port (is the rig's adapter plugged in? 'sims capture " \
               f"--list' shows the ports)"
    if code == errno.EBUSY or "busy" in text.lower() or "Could not exclusively lock" in text:
        return f"{device}: the port is in use by another program"
    if "returned no data" in text or code == errno.EIO:
        return f"{device}: the device went away (unplugged, or the other end hung up)"
    return f"{device}: {text.splitlines()[0] if text else type(e).__name__}"
