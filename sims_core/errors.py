"""The one exception type the core raises for bad input.

Its message is a single line naming the file and what is wrong; the CLI prints it as it is
and the window shows it in a dialog. Anything else that escapes is a bug.
"""


class SimsError(Exception):
    """Bad input or an impossible request, with a message fit to show a user."""


#: the largest JSON file (settings, calibration, session) SIMS reads
MAX_JSON_BYTES = 64 << 20


def load_json(path, what: str = "JSON file"):
    """The parsed JSON of a file; SimsError naming the file and what is wrong with it
    (unreadable, too large, not UTF-8, not JSON, nested too deeply)."""
    import json
    import os
    name = os.fspath(path)
    try:
        with open(name, "rb") as f:
            data = f.read(MAX_JSON_BYTES + 1)
    except OSError as e:
        raise SimsError(f"{name}: cannot read: {e.strerror or e}") from None
    if len(data) > MAX_JSON_BYTES:
        raise SimsError(f"{name}: too large for a {what} (over {MAX_JSON_BYTES >> 20} MiB)")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise SimsError(f"{name}: not a {what}: not UTF-8 text (byte {e.start})") from None
    try:
        return json.loads(text)
    except RecursionError:
        raise SimsError(f"{name}: not a {what}: nested too deeply") from None
    except ValueError as e:
        raise SimsError(f"{name}: not a {what}: {e}") from None


#: a pipe or device read as a whole file gives up after this much (an endless one such as
#: /dev/zero would fill the memory)
STREAM_LIMIT = 256 << 20


def read_bytes(path, limit: int = STREAM_LIMIT) -> bytes:
    """A whole file's bytes; SimsError naming the file when it cannot be read. A named pipe
    is opened without waiting for a writer; a pipe or device gives up after `limit` bytes."""
    import os
    import stat
    name = os.fspath(path)
    try:
        mode = os.stat(name).st_mode
        if stat.S_ISREG(mode):
            with open(name, "rb") as f:
                return f.read()
        if stat.S_ISFIFO(mode):
            import fcntl
            fd = os.open(name, os.O_RDONLY | os.O_NONBLOCK)
            fcntl.fcntl(fd, fcntl.F_SETFL, fcntl.fcntl(fd, fcntl.F_GETFL) & ~os.O_NONBLOCK)
            f = os.fdopen(fd, "rb")
        else:
            f = open(name, "rb")
        with f:
            chunks, n = [], 0
            while True:
                b = f.read(1 << 20)
                if not b:
                    return b"".join(chunks)
                n += len(b)
                if n > limit:
                    raise SimsError(f"{name}: a device or pipe that goes on past "
                                    f"{limit >> 20} MiB: not a file SIMS can read")
                chunks.append(b)
    except OSError as e:
        raise SimsError(f"{name}: cannot read: {e.strerror or e}") from None
