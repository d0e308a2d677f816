"""The rig emulator: a log's bytes over a serial port, unchanged, at the pace they were
recorded (pauses included), `speed` times faster, with faults on request.

Each record is written when its timestamp comes due (relative to the first record), so a
stream carries exactly the log's bytes, damage included, in its rhythm. Faults, for tests
and demonstrations: `garbage_every` inserts random bytes after every Nth record (the
stream then differs from the log by those bytes), `drop_every` drops a byte of every Nth
record, `pause_at`/`pause_s` stop sending for a while, `hangup_at` closes the port.

With a pseudo-terminal (`serve_pty`) the emulator prints the port to open, waits until a
reader opens it, streams, and with `return_after` comes back on a new pseudo-terminal that
`link` points to, as a USB adapter unplugged and plugged in again would.
"""
from __future__ import annotations

import os
import select
import time
from dataclasses import dataclass

import numpy as np

from ..errors import SimsError, read_bytes
from ..formats.records import RECORD_SIZE
from ..formats.walklog_scan import decode_bytes


@dataclass
class Faults:
    garbage_every: int = 0      # insert GARBAGE_BYTES random bytes after every Nth record
    drop_every: int = 0         # drop the 10th byte of every Nth record
    pause_at: float | None = None   # seconds of log time
    pause_s: float = 0.0        # wall-clock seconds
    hangup_at: float | None = None  # seconds of log time
    seed: int = 0


GARBAGE_BYTES = 7


def schedule(data: bytes):
    """(due seconds of log time, end offset) per record: the stream is cut after each
    record and sent when that record's timestamp comes due. Bytes after the last record
    (a partial block) go with it; bytes before the first go at once."""
    res = decode_bytes(data)
    if len(res.records) == 0:
        return np.zeros(1), np.array([len(data)], dtype=np.int64)
    t = res.records["timestamp"].astype(np.int64)
    due = (t - t[0]) / 1e7
    due = np.maximum.accumulate(np.maximum(due, 0))   # a stray stamp never goes backwards
    ends = res.offsets + RECORD_SIZE
    ends[-1] = len(data)
    return due, ends


class Stream:
    """The pieces of a log to send, in order, each with when it is due."""

    def __init__(self, data: bytes, faults: Faults | None = None):
        self.data = data
        self.faults = faults or Faults()
        self.due, self.ends = schedule(data)
        self.next = 0                 # next record index to send
        self.sent_to = 0              # log offset sent so far
        self._rng = np.random.default_rng(self.faults.seed)

    @property
    def done(self) -> bool:
        return self.next >= len(self.ends)

    def pieces_due(self, log_time: float) -> bytes:
        """Every byte due by `log_time`, faults applied."""
        out = bytearray()
        f = self.faults
        while self.next < len(self.ends) and self.due[self.next] <= log_time:
            piece = bytearray(self.data[self.sent_to: self.ends[self.next]])
            k = self.next + 1
            if f.drop_every and k % f.drop_every == 0 and len(piece) > 10:
                del piece[10]
            out += piece
            if f.garbage_every and k % f.garbage_every == 0:
                out += self._rng.integers(0, 256, GARBAGE_BYTES, dtype=np.uint8).tobytes()
            self.sent_to = int(self.ends[self.next])
            self.next += 1
        return bytes(out)

    def next_due(self) -> float:
        return float(self.due[self.next]) if not self.done else float("inf")


def run(write, stream: Stream, speed: float = 1.0, stop=None, log=None) -> str:
    """Send `stream` through `write(bytes)` at its pace; returns why it ended: 'done',
    'hangup' (faults.hangup_at reached) or 'stopped' (stop() became true)."""
    if not speed > 0:
        raise SimsError(f"--speed {speed}: must be positive")
    f = stream.faults
    start = time.monotonic()
    offset = float(stream.due[stream.next]) if not stream.done else 0.0  # resume point
    paused = False
    while not stream.done:
        if stop is not None and stop():
            return "stopped"
        log_time = offset + (time.monotonic() - start) * speed
        if f.hangup_at is not None and log_time >= f.hangup_at:
            f.hangup_at = None   # once
            return "hangup"
        if not paused and f.pause_at is not None and log_time >= f.pause_at:
            paused = True
            if log:
                log(f"pausing {f.pause_s:g} s")
            time.sleep(f.pause_s)
            start += f.pause_s
            continue
        chunk = stream.pieces_due(log_time)
        if chunk:
            write(chunk)
        wait = (stream.next_due() - log_time) / speed
        time.sleep(min(max(wait, 0.0005), 0.05))
    return "done"


def stream_file(log_path: str, port: str, speed: float = 1.0, baud: int = 115200,
                faults: Faults | None = None, log=None) -> dict:
    """Stream a log over an existing serial port (a USB adapter, `socat`'s pty, ...)."""
    from .ports import open_port
    data = read_bytes(log_path)
    stream = Stream(data, faults)
    s = open_port(port, baud)
    try:
        why = run(s.write, stream, speed, log=log)
        s.flush()
    finally:
        s.close()
    return {"bytes": stream.sent_to, "records": stream.next, "ended": why}


# --- pseudo-terminals -----------------------------------------------------------------------

def check_link(link: str) -> None:
    """SimsError unless `link` is free for the port's symbolic link: nothing there, or a
    link to a pseudo-terminal (an earlier run's). Never replace a file, a folder or any
    other link (the log being streamed, say)."""
    from ..errors import SimsError
    if not os.path.lexists(link):
        folder = os.path.dirname(os.path.abspath(link))
        if not os.path.isdir(folder):
            raise SimsError(f"{link}: its folder {folder} does not exist")
        return
    if not os.path.islink(link):
        raise SimsError(f"{link}: exists and is not a link; --link names a path for a new "
                        f"symbolic link to the port (name another)")
    target = os.readlink(link)
    if not target.startswith(("/dev/pts/", "/dev/tty")):
        raise SimsError(f"{link}: is a link to {target}, not to a port; name another path")


def remove_link(link: str | None, path: str) -> None:
    """Remove the port's link at the end, if it still points at this run's port."""
    if not link:
        return
    try:
        if os.path.islink(link) and os.readlink(link) == path:
            os.unlink(link)
    except OSError:
        pass


def open_pty(link: str | None = None):
    """A new pseudo-terminal in raw mode: (master fd, slave path); `link` (if given) is a
    symbolic link made to point at the slave, replacing an earlier one."""
    import tty
    master, slave = os.openpty()
    tty.setraw(slave)          # no echo, no line editing: bytes pass unchanged
    path = os.ttyname(slave)
    os.close(slave)            # the reader opens it by name; the pty lives with the master
    if link:
        check_link(link)
        tmp = f"{link}.{os.getpid()}.new"
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        os.symlink(path, tmp)
        os.replace(tmp, link)
    return master, path


def _reader_present(master: int) -> bool:
    """A reader has the slave open (the master then stops reporting a hang-up)."""
    p = select.poll()
    p.register(master, select.POLLHUP)
    return not any(ev & select.POLLHUP for _, ev in p.poll(0))


def wait_drained(slave_path: str, timeout: float = 3.0) -> None:
    """Wait until the reader has taken every byte written (a hang-up then loses nothing
    that was sent: closing the master discards what the reader had not read yet)."""
    import fcntl
    import struct
    import termios
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        try:
            fd = os.open(slave_path, os.O_RDONLY | os.O_NOCTTY | os.O_NONBLOCK)
        except OSError:
            return
        try:
            left = struct.unpack("i", fcntl.ioctl(fd, termios.FIONREAD, b"\0" * 4))[0]
        except OSError:
            left = 0
        finally:
            os.close(fd)
        if left == 0:
            return
        time.sleep(0.01)


def wait_for_reader(master: int, stop=None, timeout: float | None = None) -> bool:
    t0 = time.monotonic()
    while not _reader_present(master):
        if stop is not None and stop():
            return False
        if timeout is not None and time.monotonic() - t0 > timeout:
            return False
        time.sleep(0.02)
    time.sleep(0.2)  # let the reader set up the line before the first byte
    return True


def _write_all(master: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        try:
            n = os.write(master, view)
        except BlockingIOError:
            select.select([], [master], [], 0.1)
            continue
        except OSError as e:
            raise SimsError(f"the reader went away ({e.strerror or e})") from None
        view = view[n:]


def serve_pty(log_path: str, speed: float = 1.0, faults: Faults | None = None,
              announce=print, link: str | None = None, return_after: float | None = None,
              log=None, linger_s: float = 30.0) -> dict:
    """Stream a log over a new pseudo-terminal: announce its path, wait for a reader,
    stream; after a hang-up come back on a new one (`link` follows) if `return_after` is
    set. At the end, wait (up to `linger_s`) for the reader to close before closing."""
    if link:
        check_link(link)
    data = read_bytes(log_path)
    stream = Stream(data, faults)
    master, path = -1, None
    hangups = 0
    try:
        master, path = open_pty(link)
        announce(f"{link or path}" + (f" -> {path}" if link else ""))
        while True:
            wait_for_reader(master)
            why = run(lambda b: _write_all(master, b), stream, speed, log=log)
            if why != "hangup":
                break
            hangups += 1
            if log:
                log(f"hanging up at record {stream.next}")
            wait_drained(path)
            os.close(master)
            master = -1
            if return_after is None:
                return {"bytes": stream.sent_to, "records": stream.next, "ended": "hangup",
                        "port": path}
            time.sleep(return_after)
            master, path = open_pty(link)
            if log:
                log(f"back on {path}")
        # let the reader take the last bytes, then close when it does (or after a while)
        t0 = time.monotonic()
        while _reader_present(master) and time.monotonic() - t0 < linger_s:
            time.sleep(0.05)
        return {"bytes": stream.sent_to, "records": stream.next, "ended": why,
                "port": path, "hangups": hangups}
    finally:
        if master >= 0:
            os.close(master)
        if path is not None:
            remove_link(link, path)
