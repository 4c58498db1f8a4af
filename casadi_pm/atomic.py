"""Atomic file writes: a temp file in the same folder, then ``os.replace``, so a reader
sees the old file or the new one, never a part (results, generated C, the export, the
compile cache, the output sets' manifest).  The one implementation: every writer calls
:func:`write_atomic`; :func:`is_temp_of` recognises its temp files (debris of a kill)."""

from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path
from typing import BinaryIO, Callable, Optional, Union

TEMP_SUFFIX = ".tmp"


def write_atomic(
    path,
    data: Union[bytes, str, Callable[[BinaryIO], object]],
    *,
    mode: Optional[int] = None,
    fsync: bool = False,
) -> Path:
    """Write ``data`` to ``path`` atomically: bytes, a str (UTF-8), or a callable that
    writes into the open binary temp file.  ``mode``: the file's permission bits (default:
    what ``open`` would give under the user's umask); ``fsync``: flush the data to disk
    before the rename (the compile cache's libraries)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if isinstance(data, str):
        data = data.encode("utf-8")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=TEMP_SUFFIX, dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            if callable(data):
                data(fh)
            else:
                fh.write(data)
            if fsync:
                fh.flush()
                os.fsync(fh.fileno())
        # mkstemp makes 0600; by default honour the user's umask like open() would
        os.chmod(tmp, 0o666 & ~_umask() if mode is None else mode)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def is_temp_of(entry: str, name: str) -> bool:
    """Whether the folder entry ``entry`` is a temp file :func:`write_atomic` makes for a
    file called ``name`` (one a kill left before its rename)."""
    return entry.startswith(f".{name}.") and entry.endswith(TEMP_SUFFIX)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_KINDS = (
    (stat.S_ISLNK, "a symbolic link"),
    (stat.S_ISDIR, "a folder"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISFIFO, "a named pipe (fifo)"),
    (stat.S_ISSOCK, "a socket"),
)


def special_kind(path) -> Optional[str]:
    """What ``path`` is if it exists and is not a regular file ("a symbolic link", "a
    character device", ...), else None.  :func:`write_atomic` replaces the directory entry:
    on such a path it would put a regular file in place of a device node (``/dev/null`` as
    root), a fifo, or a link (not write through it), so callers refuse these first.  The
    link itself is examined (lstat), not what it points to."""
    try:
        mode = os.lstat(path).st_mode
    except (FileNotFoundError, NotADirectoryError):  # a new path (a bad folder is the writer's to report)
        return None
    if stat.S_ISREG(mode):
        return None
    return next((kind for test, kind in _KINDS if test(mode)), "not a regular file")
