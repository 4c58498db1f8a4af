"""Compiled C for fast evaluation: a content-addressed, verified cache of shared libraries.

This module owns every compiled library casadi_pm loads: where it lives, what it is
named, how it is built and when it may be trusted.  After PyBaMM's
``codegen/compilation.py``:

* **Content addressed.**  The key hashes the serialized CasADi Functions, what kind of
  library they make, the compiler (path and
  ``--version``), the flags and the CasADi version; the file is ``lib-<24 hex>.so``, so two
  problems with identical Functions share one library and any change makes a new one.
  Derived Functions (:func:`compile_derived`: the kinematics' Newton FK and platform
  Jacobian) are keyed by what they are derived from and the code deriving them (its
  syntax tree without docstrings, :func:`casadi_pm.memo.code_digest`: a comment or
  docstring edit keeps every user's cache), so a hit needs none of them built.
  An in-process :class:`~casadi_pm.memo.Memo` (64 libraries, least recently used out)
  means one process hashes and loads a given library once.
* **Verified before every load.**  A library is executed code.  Each build writes a JSON
  manifest next to it (SHA-256 of the ``.so``, key, compiler, flags, CasADi version, build
  time); a library is loaded only if its bytes match the manifest and both files are ours
  and writable by nobody else.  Anything else (corrupt, truncated, manifest missing) is
  rebuilt, never loaded, and stderr says once why.
* **Private.**  The cache folder (``$CASADI_PM_CACHE``, else ``$XDG_CACHE_HOME/casadi_pm``
  or ``~/.cache/casadi_pm``) is created with mode 0700.  A folder that is owned by another
  user, writable by group or others, read-only or full is not used: the build goes into a
  private temporary folder removed at exit, and stderr says once why and what would fix it.
* **One build at a time per cache.**  Processes sharing a cache (Dask workers on one
  machine, two runs, pytest-xdist) look for a library without a lock, and on a miss take
  an exclusive ``flock`` on the cache folder itself (no lock file is left behind), look
  again and build: the second of two processes missing the same library waits and then
  loads the first one's, instead of rejecting a library whose manifest is not written
  yet and building it twice.  Where the folder cannot be locked the build goes on without.
* **Bounded builds.**  The compiler runs in a temporary folder with a time limit
  (``$CASADI_PM_BUILD_TIMEOUT`` seconds, default 300, ``0`` = none) and is killed, with its
  children, when the limit passes; a failed or killed build leaves no files behind, and
  ``*.tmp`` files left by a killed process are swept at the next build.

Where no C compiler is found (or ``CASADI_PM_CODEGEN=0``) the ``compile_*`` functions say
so once on stderr and return ``None``: callers then run on CasADi's virtual machine.
"""

from __future__ import annotations

import atexit
import contextlib
import errno
import hashlib
import json
import os
import shutil
import signal
import stat
import subprocess
import tempfile
import time
from datetime import datetime, timezone
from functools import cache
from pathlib import Path
from typing import Optional, Tuple

import casadi as ca

from ..atomic import write_atomic
from ..errors import CompilerError
from ..memo import MISSING, Memo
from ..notices import notice

# -O1, not -O2: the paper's kinematics (the HOT Functions, 0.93 MB of C) compile in 6.4 s
# instead of 13.1 s and evaluate within 4 % (FK 33.95 vs 32.75 us per pose in a batch of
# 1000, the Jacobian 11.65 vs 11.73 us; measured on this project's 2-core machine): the
# cold start of every new problem halves for a few percent of evaluation speed.
FLAGS = ("-O1", "-fPIC", "-shared")
# The NLP's pose-block derivatives are one long straight-line function each (the hexapod's
# Hessian: 53k instructions, 1.7 MB of C).  Measured on this project's 2-core machine:
# -O2 compiles in 40 s, -O1 in 30 s, -O0 in 4 s; -O1/-O2 evaluate in 53 us per pose, -O0 in
# 122 us, CasADi's VM in 452 us.  -O0 keeps the cold start short; the gain over the VM stays.
BLOCK_FLAGS = ("-O0", "-fPIC", "-shared")
DEFAULT_BUILD_TIMEOUT = 300.0
# Bumped when the layout or the manifest changes, so old entries are simply never found.
CACHE_FORMAT = "casadi_pm-cache-2"
# A *.tmp file lives only while one library is being copied in: an old one is debris
# of a killed process.  Build folders live for a whole compile, hence the longer limit.
STALE_TMP_SECONDS = 600
STALE_BUILD_SECONDS = 24 * 3600
BUILD_PREFIX = "casadi_pm_cg_"

_warned: set = set()  # messages already said on stderr (tests reset it)
# "path:<key>" | "functions:<key>" -> (stat signature of the .so, its Path, Path | {name: Function})
_memo: Memo = Memo("compiled_library", 64, "a loaded library is a dlopen handle; a run loads two to four")
_private: list = []  # the private fallback folder once made (at most one per process)


# ----------------------------------------------------------------------------- settings


def cache_dir() -> Path:
    """The configured cache folder (:func:`_library` falls back if it is unusable)."""
    env = os.environ.get("CASADI_PM_CACHE")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "casadi_pm"


def codegen_enabled() -> bool:
    return os.environ.get("CASADI_PM_CODEGEN", "1").lower() not in ("0", "no", "false", "off")


def build_timeout():
    """Seconds a compiler may run ($CASADI_PM_BUILD_TIMEOUT), or None for no limit."""
    raw = os.environ.get("CASADI_PM_BUILD_TIMEOUT", "")
    try:
        value = float(raw) if raw.strip() else DEFAULT_BUILD_TIMEOUT
    except ValueError:
        _say_once(
            ("timeout", raw),
            f"CASADI_PM_BUILD_TIMEOUT={raw!r} is not a number of seconds; using {DEFAULT_BUILD_TIMEOUT:g}",
        )
        value = DEFAULT_BUILD_TIMEOUT
    return value if value > 0 else None


@cache
def find_compiler():
    """(path, version line) of the C compiler: $CC, else gcc, cc, clang; None if none."""
    for cand in ([os.environ["CC"]] if os.environ.get("CC") else []) + ["gcc", "cc", "clang"]:
        path = shutil.which(cand)
        if path:
            try:
                ver = subprocess.run([path, "--version"], capture_output=True, text=True, timeout=30).stdout
            except (OSError, subprocess.SubprocessError):
                continue
            return path, (ver.splitlines() or [""])[0]
    return None


def _say_once(key, message):
    if key not in _warned:
        _warned.add(key)
        notice(message)


def describe_backend(flags=FLAGS):
    if not codegen_enabled():
        return "CasADi virtual machine (CASADI_PM_CODEGEN=0)"
    cc = find_compiler()
    return f"generated C ({cc[1]}, {' '.join(flags)})" if cc else "CasADi virtual machine (no C compiler found)"


def _backend_or_none():
    if not codegen_enabled():
        _say_once(
            "disabled", "code generation disabled by CASADI_PM_CODEGEN=0; using CasADi's virtual machine (slower)"
        )
        return None
    cc = find_compiler()
    if cc is None:
        _say_once("nocc", "no C compiler found (set CC or install gcc); using CasADi's virtual machine (slower)")
    return cc


def cache_key(functions, compiler, flags=FLAGS, kind="library", texts=()):
    """Hex SHA-256 of everything the compiled bytes depend on: the Functions (or, for
    :func:`compile_derived`, the Functions they are derived from and the source ``texts``
    of the code that derives them), the compiler, the flags and the CasADi version."""
    h = hashlib.sha256(repr((CACHE_FORMAT, kind, tuple(compiler), tuple(flags), ca.__version__)).encode())
    for f in functions:
        h.update(f.name().encode() + b"\0")
        h.update(f.serialize().encode() + b"\0")
    for text in texts:
        h.update((text if isinstance(text, bytes) else text.encode()) + b"\0")
    return h.hexdigest()


# ----------------------------------------------------------------------------- trust


def _foreign(st):
    return st.st_uid != os.geteuid()


def _owner_problem(st):
    """Why a file or folder with this stat may not be trusted, or None."""
    if _foreign(st):
        return f"is owned by another user (uid {st.st_uid})"
    if st.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        return f"is writable by group or others (mode {stat.S_IMODE(st.st_mode):o})"
    return None


def _make_private_folders(folder):
    """``folder`` and every missing parent, each created 0700.

    ``Path.mkdir(parents=True)`` gives the parents the umask's default mode (0777 under umask
    000): a world-writable parent lets anyone rename the cache away and plant their own."""
    missing = []
    for p in (folder, *folder.parents):
        if p.is_dir():
            break
        missing.append(p)
    for p in reversed(missing):
        try:
            os.mkdir(p, 0o700)
        except FileExistsError:
            if not p.is_dir():
                raise


def _folder_problem(folder):
    """(reason, advice) if ``folder`` cannot hold trusted libraries, else None; creates it
    and its missing parents 0700."""
    try:
        if folder.exists() and not folder.is_dir():
            return "is not a folder", "remove that file or set CASADI_PM_CACHE to a folder"
        _make_private_folders(folder)
        st = folder.stat()
    except OSError as e:
        return f"cannot be created ({e.strerror})", "set CASADI_PM_CACHE to a folder you can write"
    why = _owner_problem(st)
    if why and _foreign(st):
        return why, "set CASADI_PM_CACHE to a folder of your own"
    if why:  # someone else could have planted both a library and its manifest
        return why, "delete it (it is recreated with mode 0700) or set CASADI_PM_CACHE to a folder only you can write"
    return None


def _unwritable(folder):
    if not os.access(folder, os.W_OK | os.X_OK):
        return "is read-only", "make it writable or set CASADI_PM_CACHE to a writable folder"
    return None


def _private_folder():
    """The process's private cache (mkdtemp: mode 0700), removed at exit."""
    if _private and _private[0].is_dir():
        return _private[0]
    folder = Path(tempfile.mkdtemp(prefix="casadi_pm_cache_"))
    atexit.register(shutil.rmtree, folder, True)
    _private[:] = [folder]
    return folder


def _fall_back(folder, problem):
    reason, advice = problem
    private = _private_folder()
    _say_once(
        ("fallback", str(folder), reason.split(" (")[0]),
        f"compile cache {folder} {reason}; compiling into the private temporary folder {private} instead "
        f"(removed at exit, so nothing is reused by the next run). To fix: {advice}.",
    )
    return private


def _signature(path):
    st = os.lstat(path)
    return st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns


def _sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _rejection(lib, key):
    """Why ``lib`` must not be loaded for ``key`` (None: it may be loaded; "": plain miss)."""
    try:
        return _check_entry(lib, key)
    except OSError as e:  # e.g. removed or made unreadable while we looked
        return f"it cannot be read ({e.strerror})"


def _check_entry(lib, key):
    manifest = lib.with_suffix(".json")
    if not lib.exists() and not manifest.exists():
        return ""
    if not manifest.exists():
        return "it has no manifest (not written by casadi_pm, or an interrupted build)"
    if not lib.exists():
        return "its manifest has no library"
    for path in (lib, manifest):
        st = os.lstat(path)
        if not stat.S_ISREG(st.st_mode):
            return f"{path.name} is not a regular file"
        why = _owner_problem(st)
        if why:
            return f"{path.name} {why}"
    try:
        record = json.loads(manifest.read_text())
    except ValueError as e:
        return f"its manifest cannot be read ({e})"
    if not isinstance(record, dict) or record.get("format") != CACHE_FORMAT or record.get("key") != key:
        return "its manifest was not written by this casadi_pm for these functions"
    if record.get("sha256") != _sha256(lib):
        return "its bytes do not match its manifest (corrupted or truncated)"
    return None


def _verified(lib, key):
    """True if ``lib`` may be loaded; a rejected entry is said once and will be rebuilt."""
    why = _rejection(lib, key)
    if why:
        _say_once(("rejected", str(lib), why), f"not loading {lib}: {why}; rebuilding it")
    return why is None


# ----------------------------------------------------------------------------- building


def _sweep(folder, pattern, older_than):
    """Remove our own debris of killed builds; anything recent may belong to a running one."""
    now = time.time()
    for path in folder.glob(pattern):
        try:
            st = os.lstat(path)
            if _foreign(st) or now - st.st_mtime < older_than:
                continue
            if stat.S_ISDIR(st.st_mode):
                shutil.rmtree(path, ignore_errors=True)
            else:
                path.unlink()
        except OSError:
            pass


def _stop(proc):
    """Kill the compiler and what it started (cc1, as, ld share its process group); its output."""
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except OSError:
        proc.kill()
    try:
        return proc.communicate(timeout=10)[0] or ""
    except subprocess.TimeoutExpired:  # something left the group and still holds the pipe
        proc.stdout.close()
        proc.wait()
        return ""


def _run_compiler(cmd, cwd, label):
    timeout = build_timeout()
    # own session: killing the group reaches cc1, whose open pipe would otherwise keep
    # communicate() waiting after the gcc driver is dead
    try:
        proc = subprocess.Popen(
            cmd,
            cwd=cwd,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            errors="replace",
            start_new_session=True,
        )
    except OSError as e:
        raise CompilerError(f"cannot run the C compiler {cmd[0]} for {label}: {e}") from None
    try:
        out, _ = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        out = _stop(proc)
        raise CompilerError(
            f"compiling generated code for {label} with {cmd[0]} timed out after {timeout:g} s "
            f"(CASADI_PM_BUILD_TIMEOUT) and was stopped; its output so far:\n"
            f"{out.strip()[-4000:] or '(none)'}"
        ) from None
    except BaseException:  # Ctrl-C: the compiler is in its own session and would go on
        _stop(proc)
        raise
    if proc.returncode != 0:
        raise CompilerError(
            f"compiling generated code for {label} with {cmd[0]} failed "
            f"(exit {proc.returncode}):\n{out.strip()[-4000:]}"
        )


def _compile(write_source, base, cc, flags, label, build):
    """Compile the source ``write_source(build, base)`` writes; returns the .so in ``build``."""
    src = Path(write_source(build, base))
    out = build / f"{base}.so"
    # relative names, run inside the build folder: the random folder name stays out of the
    # binary, so concurrent builds of one key produce the same bytes
    _run_compiler([cc[0], *flags, src.name, "-o", out.name, "-lm"], build, label)
    return out


def _install(built, folder, name, key, cc, flags, seconds):
    """Copy the built library into ``folder`` with its manifest; returns the library's path."""
    lib = folder / f"{name}.so"
    with open(built, "rb") as src:
        write_atomic(folder / lib.name, lambda f: shutil.copyfileobj(src, f), mode=0o600, fsync=True)
    record = {
        "format": CACHE_FORMAT,
        "key": key,
        "sha256": _sha256(lib),
        "size": lib.stat().st_size,
        "compiler": list(cc),
        "flags": list(flags),
        "casadi": ca.__version__,
        "built": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "build_seconds": round(seconds, 3),
    }
    try:
        write_atomic(folder / f"{name}.json", json.dumps(record, indent=1), mode=0o600, fsync=True)
    except BaseException:  # a library without its manifest would only be rejected later
        lib.unlink()
        raise
    return lib


def _store_problem(error):
    if error.errno in (errno.ENOSPC, errno.EDQUOT):
        return f"is full ({error.strerror})", "free some space there or set CASADI_PM_CACHE to another folder"
    if error.errno in (errno.EROFS, errno.EACCES, errno.EPERM):
        return f"is read-only ({error.strerror})", "make it writable or set CASADI_PM_CACHE to a writable folder"
    return f"cannot be written ({error.strerror})", "set CASADI_PM_CACHE to a folder you can write"


def _build(folder, name, key, write_source, cc, flags, label):
    """Build the library into ``folder`` (or the private folder if ``folder`` cannot take it)."""
    tmp_root = Path(tempfile.gettempdir())
    _sweep(tmp_root, f"{BUILD_PREFIX}*", STALE_BUILD_SECONDS)
    build = Path(tempfile.mkdtemp(prefix=BUILD_PREFIX))
    try:
        tic = time.perf_counter()
        built = _compile(write_source, f"casadi_pm_{key[:24]}", cc, flags, label, build)
        seconds = time.perf_counter() - tic
        while True:
            _sweep(folder, "*.tmp", STALE_TMP_SECONDS)
            try:
                return _install(built, folder, name, key, cc, flags, seconds)
            except OSError as e:
                if folder in _private:
                    _say_once(
                        ("nostore", str(folder)),
                        f"cannot store compiled code in {folder} either "
                        f"({e.strerror}); using CasADi's virtual machine (slower)",
                    )
                    return None
                folder = _fall_back(folder, _store_problem(e))
    finally:
        shutil.rmtree(build, ignore_errors=True)


def _library(kind, functions, flags, write_source, label, texts=(), build=True) -> Optional[Tuple[str, Path]]:
    """(key, verified library path) for ``functions``, built on a miss (unless not ``build``:
    then None); None without a compiler."""
    cc = _backend_or_none()
    if cc is None:
        return None
    key = cache_key(functions, cc, flags, kind, texts)
    hit = _recall(f"path:{key}")
    if hit:
        return key, hit
    name = f"lib-{key[:24]}"
    home = cache_dir()
    problem = _folder_problem(home)
    folders = ([] if problem else [home]) + _private  # a read-only cache may still hold it
    for folder in folders:  # the usual case, a hit: no lock and nothing said
        lib = folder / f"{name}.so"
        if _rejection(lib, key) is None:
            return key, _remember(f"path:{key}", lib, lib)
    if not build:
        return None
    with _folder_lock(None if problem else home):
        for folder in folders:  # again: another process may have built it while we waited
            lib = folder / f"{name}.so"
            if _verified(lib, key):
                return key, _remember(f"path:{key}", lib, lib)
        problem = problem or _unwritable(home)
        target = _fall_back(home, problem) if problem else home
        lib = _build(target, name, key, write_source, cc, flags, label or name)
    return (key, _remember(f"path:{key}", lib, lib)) if lib else None


@contextlib.contextmanager
def _folder_lock(folder):
    """Exclusive ``flock`` of the cache folder while a library is looked for and built (see
    the module docstring); no lock where ``folder`` is None or cannot be locked."""
    fd = None
    if folder is not None:
        try:
            import fcntl

            fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
            fcntl.flock(fd, fcntl.LOCK_EX)
        except (OSError, ImportError):  # no such folder yet, or no flock (not POSIX): no lock
            if fd is not None:
                os.close(fd)
            fd = None
    try:
        yield
    finally:
        if fd is not None:
            os.close(fd)  # closing releases the lock


def _recall(memo_key):
    """The memo's value, if the library it came from is still the file that was verified."""
    hit = _memo.lookup(memo_key)
    hit = None if hit is MISSING else hit
    try:
        return hit[2] if hit and _signature(hit[1]) == hit[0] else None
    except OSError:
        return None


def _remember(memo_key, lib, value):
    _memo.put(memo_key, (_signature(lib), lib, value))
    return value


# ----------------------------------------------------------------------------- public API


def _source_of(functions):
    """Writer of the C source of ``functions`` (one CodeGenerator file) into a build folder."""

    def write(build, base):
        cg = ca.CodeGenerator(base, {"casadi_real": "double", "casadi_int": "long long int"})
        for f in functions:
            cg.add(f)
        return cg.generate(f"{build}{os.sep}")

    return write


def compile_library(functions, stem=None, flags=FLAGS):
    """Compile ``functions`` into one cached shared library; returns its path or None.

    ``stem`` only labels messages: the library is named by its content.
    """
    found = _library("library", functions, flags, _source_of(functions), stem)
    return found[1] if found else None


def compile_functions(functions, stem=None, flags=FLAGS):
    """Compiled replacements {name: Function} for ``functions``, or None (virtual machine)."""
    found = _library("library", functions, flags, _source_of(functions), stem)
    return None if found is None else _load(*found, [f.name() for f in functions])


def cached_derived(names, sources, texts, flags=FLAGS):
    """What :func:`compile_derived` would load, if it is cached already; else None (nothing is
    derived or built, no lock is taken)."""
    found = _library("derived", sources, flags, None, None, texts, build=False)
    return None if found is None else _load(*found, names)


def compile_derived(names, sources, texts, derive, stem=None, flags=FLAGS):
    """Compiled {name: Function} for the Functions ``derive()`` returns (named ``names``), or
    None (virtual machine), without calling ``derive`` when the library is cached.

    The key hashes ``sources``, the Functions they are derived from, and ``texts``, the
    digest of the code that derives them (:func:`casadi_pm.memo.code_digest`), instead of
    the derived Functions themselves: building those can cost more than loading the
    library (the paper's hot kinematics: 0.24 s of symbolic work on every run,
    against a few ms to serialize what they come from)."""

    def write(build, base):
        functions = derive()
        got = [f.name() for f in functions]
        if got != list(names):
            raise CompilerError(f"derived Functions {got} are not the {list(names)} asked for")
        return _source_of(functions)(build, base)

    found = _library("derived", sources, flags, write, stem, texts)
    return None if found is None else _load(*found, names)


def _load(key, lib, names):
    """{name: Function} of the verified library ``lib`` (loaded once per process)."""
    memo_key = f"functions:{key}"
    loaded = _recall(memo_key)
    if loaded is None or _memo.lookup(memo_key)[1] != lib:
        # drop our handles first: while a Function from a library at this path is alive,
        # dlopen hands back that old mapping instead of reading the (rebuilt) file
        loaded = None
        _memo.pop(memo_key)
        loaded = _remember(memo_key, lib, {n: ca.external(n, str(lib)) for n in names})
    return dict(loaded)
