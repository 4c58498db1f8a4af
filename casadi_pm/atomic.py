"""Atomic file writes: a temp file in the same folder, then ``os.replace``, so a reader
sees the old file or the new one, never a part (results, generated C, the export)."""

from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path
from typing import Optional


def write_atomic(path, data) -> Path:
    """Write ``data`` (bytes or str) to ``path`` atomically, with the mode ``open`` would give."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if isinstance(data, str):
        data = data.encode("utf-8")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; honour the user's umask like open() would
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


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
