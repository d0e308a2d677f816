"""The one path by which SIMS writes a file: never over an input, never half a file.

Every file SIMS writes (the command line's outputs, the window's exports, sessions and live
captures) goes through an `Outputs` guard made with the inputs of the work at hand:

- a target that *is* one of the inputs is refused, compared by file identity (device and
  inode), so a symbolic link, a hard link or another spelling of the path is caught too;
- a target inside a folder being read (a photo folder: the originals are evidence) is
  refused, the folder compared by identity as well;
- the data goes to a temporary file in the target's folder, is flushed and fsynced, and is
  renamed over the target only when complete, so a failure (a full disk, an exception while
  rendering) leaves the previous file, or nothing, and never half of one;
- every refusal and failure is a SimsError whose one-line message names the file.

    out = Outputs(inputs=[log, settings_file], folders=[photo_dir])
    out.write_text("walk.json", text)
    with out.replace("route.png") as tmp:    # a path to hand to a library's save()
        image.save(tmp, "PNG")

Appending (live captures) uses `Outputs.append_new`, which creates the file exclusively:
an existing capture is never overwritten or appended to.
"""
from __future__ import annotations

import contextlib
import errno
import os
import tempfile

from .errors import SimsError


#: the files a walk's folder may hold beside its log that belong to the walk: its reference
#: annotations, the rig's magnetometer calibration recording, the simulator's truth
WALK_FOLDER_FILES = ("walk.dat", "reference.txt", "mag_calibration.dat", "distance.txt",
                     "truth.json")


def walk_inputs(log, settings=None, extra=()) -> list:
    """Every file a walk is made of, as the inputs of any work on it (module docstring's
    one rule: nothing is ever written over them): the log (a folder's walk.dat), the files
    beside it that belong to the walk (WALK_FOLDER_FILES), the magnetometer calibration the
    settings name, and `extra` (a reference given, a floor plan, a session, a settings
    file). A folder of photos is not here: it is an input folder (`Outputs.add_folder`)."""
    out = []
    if log:
        log = os.fspath(log)
        out.append(log)
        folder = log if os.path.isdir(log) else os.path.dirname(os.path.abspath(log))
        for name in WALK_FOLDER_FILES:
            p = os.path.join(folder, name)
            if os.path.exists(p):
                out.append(p)
    cal = getattr(settings, "mag_calibration", None) if settings is not None else None
    if isinstance(cal, str) and cal not in ("", "none"):
        out.append(cal)
    out.extend(os.fspath(p) for p in extra if p)
    return out


def open_input(path, what: str = "file"):
    """Open an input to read (binary). A named pipe is opened without waiting for a writer
    (an open of one with none blocks for ever): what its writer sends is read, and one with
    no writer reads as empty. Other inputs open as `open` does."""
    import stat as _stat
    path = os.fspath(path)
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return open(path, "rb")          # let open() raise its own error
    if not _stat.S_ISFIFO(mode):
        return open(path, "rb")
    import fcntl
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    flags = fcntl.fcntl(fd, fcntl.F_GETFL)
    fcntl.fcntl(fd, fcntl.F_SETFL, flags & ~os.O_NONBLOCK)   # reads wait while it writes
    return os.fdopen(fd, "rb")


def regular_file(path, what: str) -> str:
    """`path` if it is a regular file; a SimsError naming it otherwise (a folder, a pipe or
    a device is no image, plan or table to read)."""
    import stat as _stat
    path = os.fspath(path)
    try:
        mode = os.stat(path).st_mode
    except OSError as e:
        raise SimsError(f"{path}: cannot read: {_why(e)}") from None
    if not _stat.S_ISREG(mode):
        kind = ("a folder" if _stat.S_ISDIR(mode) else "a named pipe"
                if _stat.S_ISFIFO(mode) else "a device or socket")
        raise SimsError(f"{path}: {kind}, not a {what} file")
    return path


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


#: new files get the mode an ordinary open() would give them (temporary files start at 0600)
_NEW_MODE = 0o666 & ~_umask()


def _mode_for(name: str) -> int:
    try:
        return os.stat(name).st_mode & 0o7777  # a replaced file keeps its permissions
    except OSError:
        return _NEW_MODE


def _is_special(path: str) -> bool:
    """An existing target that is not a regular file (a device, a pipe, a socket)."""
    import stat
    try:
        return not stat.S_ISREG(os.stat(path).st_mode)
    except OSError:
        return False


def _identity(path) -> tuple | None:
    try:
        st = os.stat(path)
    except (OSError, ValueError):
        return None
    return (st.st_dev, st.st_ino)


def _why(e: OSError) -> str:
    return e.strerror or str(e)


class Outputs:
    """The outputs of one piece of work, checked against its inputs (see the module)."""

    def __init__(self, inputs=(), folders=()):
        self._inputs = {}
        self._folders = {}
        for p in inputs:
            self.add_input(p)
        for d in folders:
            self.add_folder(d)

    def add_input(self, path) -> None:
        """A file the work reads: it is never a target (nothing happens for None or '-')."""
        if path in (None, "-"):
            return
        ident = _identity(path)
        if ident is not None:
            self._inputs[ident] = os.fspath(path)

    def add_folder(self, path) -> None:
        """A folder the work reads (a photo folder): nothing is written into it or below it,
        and it is never a target itself."""
        if path in (None, "-"):
            return
        ident = _identity(path)
        if ident is not None:
            self._folders[ident] = os.fspath(path)
            try:  # its files, so that a hard link to one elsewhere is caught too
                with os.scandir(path) as it:
                    for entry in it:
                        if entry.is_file():
                            self.add_input(entry.path)
            except OSError:
                pass

    def check(self, path) -> str:
        """The target as a string; SimsError when writing it could alter an input."""
        if path in (None, ""):
            raise SimsError("no output file named")
        name = os.fspath(path)
        ident = _identity(name)
        if ident is not None:
            if ident in self._inputs:
                same = self._inputs[ident]
                what = "the input itself" if os.path.abspath(same) == os.path.abspath(name) \
                    else f"the same file as the input {same}"
                raise SimsError(f"{name}: that is {what}; write the output elsewhere")
            if ident in self._folders:
                raise SimsError(f"{name}: that is the photo folder itself, which is only "
                                f"read; write the output elsewhere")
            if os.path.isdir(name):
                raise SimsError(f"{name}: is a folder; name a file to write")
        self._check_parents(name)
        return name

    def check_folder(self, path) -> str:
        """An output folder (tagged copies): not a folder being read, nor inside one."""
        name = os.fspath(path)
        ident = _identity(name)
        if ident is not None and ident in self._folders:
            raise SimsError(f"{name}: that is the photo folder itself, which is only read "
                            f"(the originals are never written); choose another folder")
        self._check_parents(os.path.join(name, "x"))
        return name

    def _check_parents(self, name: str) -> None:
        if not self._folders:
            return
        # the target as named, and where a link there leads (a link to a photo is a photo)
        for path in {os.path.abspath(name), os.path.realpath(name)}:
            self._check_ancestors(name, os.path.dirname(path))

    def _check_ancestors(self, name: str, d: str) -> None:
        while True:
            ident = _identity(d)
            if ident is not None and ident in self._folders:
                raise SimsError(f"{name}: inside the photo folder {self._folders[ident]}, "
                                f"which is only read (the originals are never written); "
                                f"write the output elsewhere")
            parent = os.path.dirname(d)
            if parent == d:
                return
            d = parent

    def sibling(self, path, suffix: str) -> str:
        """`OUT.json` beside `OUT.png`: the same name with another ending, checked."""
        return self.check(os.path.splitext(os.fspath(path))[0] + suffix)

    @contextlib.contextmanager
    def replace(self, path):
        """A temporary path in the target's folder to write to; on leaving the block
        without an exception it is fsynced and renamed over the target, otherwise removed.
        A target that is a device or a pipe (/dev/null, /dev/stdout, a FIFO) is written
        in place: renaming over it would replace the device with a file."""
        name = self.check(path)
        if _is_special(name):
            yield name
            return
        folder = os.path.dirname(os.path.abspath(name))
        if not os.path.isdir(folder):
            raise SimsError(f"{name}: its folder {folder} does not exist")
        base = os.path.basename(name)
        try:
            fd, tmp = tempfile.mkstemp(prefix=f".{base}.", suffix=".part", dir=folder)
        except OSError as e:
            raise SimsError(f"{name}: cannot write: {_why(e)}") from None
        os.close(fd)
        try:
            os.chmod(tmp, _mode_for(name))
            yield tmp
            _fsync_path(tmp)
            os.replace(tmp, name)
            _fsync_dir(folder)
        except OSError as e:
            _remove(tmp)
            raise SimsError(f"{name}: cannot write: {_why(e)} (nothing was written"
                            + ("; the previous file is intact)" if os.path.exists(name)
                               else ")")) from None
        except BaseException:
            _remove(tmp)
            raise

    def write_bytes(self, path, data) -> str:
        """Write a whole file at once (see `replace`); returns its name."""
        with self.replace(path) as tmp:
            with open(tmp, "wb") as f:
                f.write(data)
        return os.fspath(path)

    def write_text(self, path, text: str) -> str:
        return self.write_bytes(path, text.encode("utf-8"))

    @contextlib.contextmanager
    def open(self, path, mode: str = "w", encoding: str | None = "utf-8", newline=None):
        """A file object to write to, renamed into place when the block completes."""
        binary = "b" in mode
        with self.replace(path) as tmp:
            with open(tmp, "wb" if binary else "w", encoding=None if binary else encoding,
                      newline=None if binary else newline) as f:
                yield f

    def write_new(self, path, data: bytes, times_ns=None, overwrite: bool = False) -> str:
        """Write a file that must not exist yet (tagged copies), atomically: the data goes
        to a temporary file, fsynced, then linked to the name, which fails if the name
        appeared meanwhile, so nothing is ever clobbered. `times_ns` (atime, mtime) are
        set on it; `overwrite` replaces an existing file instead."""
        name = self.check(path)
        if os.path.lexists(name) and not overwrite:
            raise SimsError(f"{name}: already exists (not overwritten)")
        if _is_special(name):
            raise SimsError(f"{name}: is a device or a pipe, not a file to copy to")
        folder = os.path.dirname(os.path.abspath(name))
        if not os.path.isdir(folder):
            raise SimsError(f"{name}: its folder {folder} does not exist")
        try:
            fd, tmp = tempfile.mkstemp(prefix=f".{os.path.basename(name)}.", suffix=".part",
                                       dir=folder)
        except OSError as e:
            raise SimsError(f"{name}: cannot write: {_why(e)}") from None
        try:
            with os.fdopen(fd, "wb") as f:
                os.chmod(tmp, _mode_for(name) if overwrite else _NEW_MODE)
                f.write(data)
                fsync_file(f)
            if times_ns is not None:
                os.utime(tmp, ns=times_ns)
            if overwrite:
                os.replace(tmp, name)
            else:
                _link_new(tmp, name)
            _fsync_dir(folder)
        except OSError as e:
            raise SimsError(f"{name}: cannot write: {_why(e)} (nothing was written)") from None
        finally:
            _remove(tmp) if os.path.lexists(tmp) else None
        return name

    def append_new(self, path):
        """A new file opened for appending (a live capture): refused if it exists. The
        caller flushes and fsyncs as it goes (`fsync_file`)."""
        name = self.check(path)
        try:
            fd = os.open(name, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0),
                         0o644)
        except FileExistsError:
            raise SimsError(f"{name}: already exists; a capture never overwrites a file: "
                            f"choose a new name") from None
        except OSError as e:
            raise SimsError(f"{name}: cannot create: {_why(e)}") from None
        _fsync_dir(os.path.dirname(os.path.abspath(name)))
        return os.fdopen(fd, "ab", buffering=0)


def fsync_file(f) -> None:
    """Flush and fsync an open file."""
    f.flush()
    os.fsync(f.fileno())


def _fsync_path(path: str) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _fsync_dir(folder: str) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _link_new(tmp: str, name: str) -> None:
    """Give the complete file `tmp` the name `name`, failing if `name` exists."""
    try:
        os.link(tmp, name)
        return
    except FileExistsError:
        raise SimsError(f"{name}: already exists (not overwritten)") from None
    except OSError as e:
        if e.errno not in (errno.EPERM, errno.ENOTSUP, errno.EOPNOTSUPP, errno.EXDEV,
                           errno.EMLINK, errno.ENOSYS, errno.EACCES):
            raise
    if os.path.lexists(name):  # no hard links here (FAT, some shares)
        raise SimsError(f"{name}: already exists (not overwritten)")
    os.replace(tmp, name)


def _remove(path: str) -> None:
    try:
        os.unlink(path)
    except OSError:
        pass
