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


def read_bytes(path) -> bytes:
    """A whole file's bytes; SimsError naming the file when it cannot be read."""
    import os
    name = os.fspath(path)
    try:
        with open(name, "rb") as f:
            return f.read()
    except OSError as e:
        raise SimsError(f"{name}: cannot read: {e.strerror or e}") from None
