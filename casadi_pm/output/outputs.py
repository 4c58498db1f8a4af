"""Output sets: every file of one run lands in its folder together, or none does.

A run writes several files into one folder (result.json, report.md, the figures; or the
C export).  Written one by one, a full disk or a kill half-way would leave a new PNG
beside an old result.json.  :func:`output_set` stages all of them in a temporary sibling
folder ``.<folder>.tmp-XXXXXXXX/`` and moves them into place only when all are written:

* a folder that is new, empty or holds only our files is swapped whole: an atomic
  exchange of the two folders (Linux ``renameat2``), else two renames (for a moment
  there is no folder, never a mixed one; a run killed then leaves the old folder in
  ``.<folder>.tmp-old-*/old``, which :func:`recover` puts back); the old folder is then
  removed;
* a folder that holds anything else (the user's notes, a subfolder, a current folder)
  is never swapped and nothing of the user's is deleted: the staged files are moved into
  ``<folder>/.casadi_pm_commit/``, then the manifest is rewritten with a ``pending``
  record (the commit point: one atomic rename), then our files are moved in one by one,
  those of ours the new set no longer has removed, and the manifest rewritten without
  ``pending``.  A run killed (even by SIGKILL) anywhere in this leaves either no record
  (the old set is intact; the journal folder is removed) or a record that
  :func:`recover`, called by the next run into the folder, completes: the folder then
  holds the whole old set or the whole new one, never a mix.

A symlinked folder is resolved: the files go into its target, under the same rules.
Which files are ours is recorded in ``.casadi_pm_outputs.json`` (per kind of output:
``results``, ``c-export``, ...), written with every set.  A file of the same name as one
of the new set that the manifest does not list as ours (the user's own report.md) is
never replaced unless ``force``: :func:`check_ownership` refuses it before any work and
the commit refuses it again.  A staging folder that cannot be made beside the folder
(read-only parent) is made inside it.  On any error the staged files are removed and the
folder is as it was.

:func:`check_target` refuses, before any work, a non-empty folder we did not write for
outputs that must not mix with the user's files (the C export's Makefile and example.c),
unless ``force``.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import json
import os
import shutil
import stat
import tempfile
import time
from datetime import datetime, timezone
from fnmatch import fnmatchcase
from pathlib import Path

try:
    import fcntl
except ImportError:  # not POSIX: no lock between concurrent runs into one folder
    fcntl = None  # type: ignore[assignment]

from ..atomic import is_temp_of, write_atomic
from ..errors import OutputError

MANIFEST = ".casadi_pm_outputs.json"
JOURNAL = ".casadi_pm_commit"  # inside the folder: the new files while a commit moves them in
STAGING_MARK = ".tmp-"
STALE_STAGING_S = 3600.0  # a staging folder this old is debris of a killed run


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _plain_name(name: str) -> bool:
    return bool(name) and name not in (".", "..") and "/" not in name and "\0" not in name and os.sep not in name


def _manifest_data(folder: Path) -> dict:
    try:
        data = json.loads((folder / MANIFEST).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def _plain_names(value) -> list:
    return [n for n in value if isinstance(n, str) and _plain_name(n)] if isinstance(value, list) else []


def read_manifest(folder: Path) -> dict:
    """kind -> list of file names we wrote into ``folder`` (empty if none or unreadable).
    While a commit is pending both its old and its new files are listed."""
    kinds = _manifest_data(Path(folder)).get("kinds", {})
    # plain names only: a manifest must never make us replace or delete anything outside the folder
    return {str(k): _plain_names(v) for k, v in kinds.items() if isinstance(v, list)} if isinstance(kinds, dict) else {}


def _pending(folder: Path):
    """The commit record of a move under way (kind, files to move in, files to remove), or None."""
    record = _manifest_data(folder).get("pending")
    if not isinstance(record, dict) or not isinstance(record.get("kind"), str):
        return None
    return record["kind"], _plain_names(record.get("files")), _plain_names(record.get("remove"))


@contextlib.contextmanager
def _locked(folder: Path):
    """An exclusive lock on ``folder`` (flock on the folder itself: no file added) so that
    a second run's recovery never undoes a commit still being made; a kill releases it."""
    fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    try:
        if fcntl is not None:
            fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)


def recover(folder) -> None:
    """Finish or undo what a run killed while moving its outputs into ``folder`` left:
    a pending commit is completed (the new set), a journal without a record removed (the
    old set stays), an old folder left aside by the two-rename swap put back."""
    folder = Path(os.path.realpath(folder))
    try:
        _restore_retired(folder)
        if not folder.is_dir():
            return
        if _pending(folder) is None and not os.path.lexists(folder / JOURNAL) and not _manifest_debris(folder):
            return
        with _locked(folder):
            pending = _pending(folder)
            if pending is not None:
                _roll_forward(folder, *pending)
            else:
                _remove_journal(folder)
            for name in _manifest_debris(folder):  # a manifest killed before its rename
                os.unlink(folder / name)
    except OSError as exc:
        raise OutputError(
            f"cannot complete the interrupted write of the outputs in {str(folder)!r}: {exc.strerror or exc}"
        ) from None


def _manifest_debris(folder: Path) -> list:
    """Temporary manifests (:func:`_write_manifest`) a kill left before their rename: the temp
    files of :func:`~casadi_pm.atomic.write_atomic`, and ``.casadi_pm_outputs.json.*.tmp``,
    the name an earlier version gave them."""
    return [
        n
        for n in os.listdir(folder)
        if is_temp_of(n, MANIFEST) or (n.startswith(f"{MANIFEST}.") and n.endswith(".tmp"))
    ]


def _remove_journal(folder: Path) -> None:
    journal = folder / JOURNAL
    if journal.is_symlink() or journal.is_file():
        journal.unlink()
    elif journal.is_dir():
        shutil.rmtree(journal)


def _restore_retired(folder: Path) -> None:
    """The two-rename swap killed between its renames: no folder, the old one set aside."""
    if os.path.lexists(folder) or not folder.parent.is_dir():
        return
    prefix = f".{folder.name}{STAGING_MARK}old-"
    aside = [e.path for e in os.scandir(folder.parent) if e.name.startswith(prefix) and e.is_dir(follow_symlinks=False)]
    for retired in sorted(aside, key=os.path.getmtime, reverse=True):
        if os.path.isdir(os.path.join(retired, "old")):
            os.rename(os.path.join(retired, "old"), folder)
            shutil.rmtree(retired, ignore_errors=True)
            return


def _roll_forward(folder: Path, kind: str, files: list, remove: list) -> None:
    """Complete a committed move (idempotent: a kill during this is completed by the next call)."""
    journal = folder / JOURNAL
    staged = journal.is_dir() and not journal.is_symlink()
    missing = []
    for name in files:
        if staged and os.path.lexists(journal / name):
            os.replace(journal / name, folder / name)
        elif not (folder / name).is_file():
            missing.append(name)
    for name in remove:
        target = folder / name
        if target.is_file() and not target.is_symlink():
            target.unlink()
    manifest = read_manifest(folder)
    manifest[kind] = [n for n in files if n not in missing]
    _write_manifest(folder, manifest, complete=not missing)
    _remove_journal(folder)
    if missing:
        raise OutputError(
            f"the outputs moved into {str(folder)!r} lack {', '.join(missing)} (removed while being moved in); "
            "run again to write a whole set"
        )


def would_overwrite(folder, kind: str, names) -> list:
    """Entries of ``folder`` that a ``kind`` set (file names or glob patterns ``names``)
    would replace although casadi_pm did not write them as that kind."""
    folder = Path(os.path.realpath(folder))
    if not folder.is_dir():
        return []
    recover(folder)
    mine = set(read_manifest(folder).get(kind, []))
    entries = sorted(os.listdir(folder))
    return [n for n in entries if n not in mine and any(fnmatchcase(n, pat) for pat in names)]


def check_ownership(folder, kind: str, names, *, force=False, option="--force") -> Path:
    """Before any work: refuse (OutputError) a folder where this set would replace files
    casadi_pm did not write (the user's own report.md), unless ``force``."""
    if not force:
        _refuse_overwrite(Path(folder), would_overwrite(folder, kind, names), option)
    return Path(folder)


def _shown(folder: Path) -> str:
    """The folder as given, and where it leads when that is another path (a symlink)."""
    real = os.path.realpath(folder)
    return repr(str(folder)) + ("" if real == os.path.abspath(folder) else f" (a link to {real!r})")


def _refuse_overwrite(folder: Path, clash: list, option: str) -> None:
    if not clash:
        return
    shown = ", ".join(clash[:5]) + (f", ... ({len(clash)} in all)" if len(clash) > 5 else "")
    how = "choose another output folder, move those files away" + (
        f", or pass {option} to replace them" if option else ""
    )
    raise OutputError(
        f"refusing to write the outputs into {_shown(folder)}: it holds {shown}, which casadi_pm did not write "
        f"(not listed in its {MANIFEST}) and would replace; {how}"
    )


def foreign_entries(folder, derived=()) -> list:
    """Entries of ``folder`` that casadi_pm did not write (``derived``: glob patterns of
    files made from ours, e.g. the export's build products)."""
    folder = Path(folder)
    if folder.is_dir():
        recover(folder)
    try:
        entries = sorted(os.listdir(folder))
    except FileNotFoundError:
        return []
    ours = {n for files in read_manifest(folder).values() for n in files} | {MANIFEST}
    out = []
    for name in entries:
        if name in ours or any(fnmatchcase(name, pat) for pat in derived):
            continue
        out.append(name)
    return out


def check_target(folder, *, force=False, derived=(), what="output folder", option="--force") -> Path:
    """Refuse (OutputError) a folder holding files we did not write, unless ``force``."""
    folder = Path(folder)
    if force or not folder.exists():
        return folder
    if not folder.is_dir():
        raise OutputError(f"cannot write the {what} to {str(folder)!r}: it exists and is not a folder")
    foreign = foreign_entries(folder, derived)
    if foreign:
        shown = ", ".join(foreign[:5]) + (f", ... ({len(foreign)} in all)" if len(foreign) > 5 else "")
        raise OutputError(
            f"refusing to write the {what} into {str(folder)!r}: it holds files casadi_pm did not write "
            f"({shown}); choose an empty or new folder, or pass {option} to replace files of the same name"
        )
    return folder


def _renameat2_exchange(a: Path, b: Path) -> bool:
    """Atomically exchange two paths (Linux >= 3.15, glibc >= 2.28); False if unsupported."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    return fn(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0


def _write_manifest(folder: Path, manifest: dict, complete: bool, pending=None) -> None:
    """The manifest, atomically; with ``pending`` it is the commit record of a move."""
    data = {
        "tool": "casadi_pm",
        "about": "files casadi_pm wrote here, by kind; it replaces or removes only these",
        "complete": complete,
        "written": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "kinds": {k: sorted(v) for k, v in sorted(manifest.items())},
    }
    if pending is not None:
        data["pending"] = pending
    write_atomic(folder / MANIFEST, json.dumps(data, indent=2) + "\n")


def _sweep_stale(parent: Path, name: str) -> None:
    prefix = f".{name}{STAGING_MARK}"
    try:
        for entry in os.scandir(parent):
            if not entry.name.startswith(prefix) or not entry.is_dir(follow_symlinks=False):
                continue
            if time.time() - entry.stat(follow_symlinks=False).st_mtime > STALE_STAGING_S:
                shutil.rmtree(entry.path, ignore_errors=True)
    except OSError:
        pass


def _swappable(folder: Path, kind: str, manifest: dict, derived) -> bool:
    """A folder we may replace whole: a real folder (not a symlink, not the working folder
    or one above it) holding only files of this kind that we wrote (or their derivatives)."""
    if folder.is_symlink() or not folder.is_dir():
        return False
    try:
        cwd, real = Path.cwd().resolve(), folder.resolve()
    except (OSError, RuntimeError):
        return False
    if cwd == real or real in cwd.parents:
        return False
    mine = set(manifest.get(kind, [])) | {MANIFEST}
    for entry in os.scandir(folder):
        if entry.name in mine or (
            entry.is_file(follow_symlinks=False) and any(fnmatchcase(entry.name, p) for p in derived)
        ):
            if entry.is_dir(follow_symlinks=False):
                return False
            continue
        return False
    return True


@contextlib.contextmanager
def output_set(folder, kind: str = "results", derived=(), force=False, option=None):
    """Stage the files of one run; yields the staging folder to write them into.

    On success they replace the ``kind`` files of the last run in ``folder`` (see the
    module docstring); on any exception nothing in ``folder`` changes.  A staged file
    whose name is taken by one casadi_pm did not write is refused unless ``force``."""
    folder = Path(os.path.realpath(folder))  # a symlinked folder: its target, same rules
    parent = folder.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        recover(folder)  # before the sweep: it may put back an old folder set aside in the parent
        _sweep_stale(parent, folder.name)
        if folder.is_dir():
            _sweep_stale(folder, "casadi_pm")  # staging a killed run made inside the folder
        try:
            staging = Path(tempfile.mkdtemp(prefix=f".{folder.name}{STAGING_MARK}", dir=parent))
            sibling = True
        except OSError:  # read-only parent: stage inside the folder, move file by file
            folder.mkdir(parents=True, exist_ok=True)
            staging = Path(tempfile.mkdtemp(prefix=f".casadi_pm{STAGING_MARK}", dir=folder))
            sibling = False
    except OSError as exc:
        raise OutputError(f"cannot write to {str(folder)!r}: {exc.strerror or exc}") from None
    try:
        try:
            yield staging
        except OSError as exc:  # name the file where it was meant to go, not the staging copy
            if isinstance(exc, OutputError):
                raise OutputError(str(exc).replace(str(staging), str(folder))) from None
            if not exc.filename:
                raise
            name = folder / Path(os.fsdecode(exc.filename)).name
            raise OutputError(f"cannot write {str(name)!r}: {exc.strerror or exc}") from None
        try:
            _commit(staging, folder, kind, derived, sibling, force, option)
        except OutputError:
            raise
        except OSError as exc:
            raise OutputError(
                f"cannot move the outputs into {str(folder)!r}: {exc.strerror or exc}; the previous ones are kept"
            ) from None
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def _commit(staging: Path, folder: Path, kind: str, derived, sibling: bool, force: bool, option: str) -> None:
    new = sorted(e.name for e in os.scandir(staging) if e.is_file(follow_symlinks=False) and e.name != MANIFEST)
    old = read_manifest(folder) if folder.is_dir() else {}
    if sibling and (not folder.exists() or _swappable(folder, kind, old, derived)):
        manifest = {kind: new}
        _write_manifest(staging, manifest, complete=True)
        mode = stat.S_IMODE(os.stat(folder).st_mode) if folder.exists() else 0o777 & ~_umask()
        os.chmod(staging, mode)  # mkdtemp made it 0700
        if not folder.exists():
            os.rename(staging, folder)
            return
        if _renameat2_exchange(staging, folder):
            return  # staging now holds the old set; removed by the caller
        retired = Path(tempfile.mkdtemp(prefix=f".{folder.name}{STAGING_MARK}old-", dir=folder.parent))
        os.rename(folder, retired / "old")
        try:
            os.rename(staging, folder)
        except OSError:
            os.rename(retired / "old", folder)  # put the old set back
            shutil.rmtree(retired, ignore_errors=True)
            raise
        shutil.rmtree(retired, ignore_errors=True)
        return
    # a folder with files that are not ours: replace ours (journalled, see the module
    # docstring), delete nothing else
    folder.mkdir(parents=True, exist_ok=True)
    with _locked(folder):
        pending = _pending(folder)  # a run killed since this one's check: finish its move first
        if pending is not None:
            _roll_forward(folder, *pending)
        _remove_journal(folder)
        old = read_manifest(folder)
        before = set(old.get(kind, []))
        _check_targets(folder, new, before, force, option)
        _stage_journal(staging, folder)
        manifest = dict(old)
        manifest[kind] = sorted(before | set(new))  # while files move, both sets count as ours
        remove = sorted(before - set(new))
        _write_manifest(folder, manifest, complete=False, pending={"kind": kind, "files": new, "remove": remove})
        try:  # committed: from here on the new set is what the folder will hold
            _roll_forward(folder, kind, new, remove)
        except OSError as exc:
            raise OutputError(
                f"cannot finish moving the outputs into {str(folder)!r}: {exc.strerror or exc}; "
                "the next run into this folder completes the move"
            ) from None


def _check_targets(folder: Path, new: list, mine: set, force: bool, option: str) -> None:
    """Nothing of the user's is replaced unasked, and no folder is in a file's way (found
    now, before the commit record, so that the move cannot fail half-way on it)."""
    for name in new:
        target = folder / name
        if target.is_dir() and not target.is_symlink():
            raise OutputError(f"cannot write {str(target)!r}: a folder of that name is in the way")
    if not force:
        _refuse_overwrite(folder, [n for n in new if os.path.lexists(folder / n) and n not in mine], option)


def _stage_journal(staging: Path, folder: Path) -> None:
    """The staged files into the folder's journal (one rename; a copy across file systems)."""
    journal = folder / JOURNAL
    try:
        os.rename(staging, journal)
    except OSError as exc:
        if exc.errno != errno.EXDEV:
            raise
        shutil.copytree(staging, journal)
