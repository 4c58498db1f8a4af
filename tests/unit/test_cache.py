"""The compile cache (casadi_pm.codegen.cache): content addressing, integrity, permissions,
fallbacks and build limits.

Every compiled result is compared with CasADi's virtual machine evaluating the same
Function.  Each test has its own cache folder and its own temporary folder (build folders
and the private fallback land there), so "nothing left behind" can be checked.
``new_process()`` clears the in-process memo: what is then found comes from disk only.
"""

import errno
import gc
import hashlib
import json
import os
import stat
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from casadi_pm.codegen import cache
from casadi_pm.errors import CompilerError
from casadi_pm.memo import Memo

FIND_COMPILER = cache.find_compiler  # tests replace it; its lru_cache is cleared through this
FIND_COMPILER.cache_clear()
needs_cc = pytest.mark.skipif(FIND_COMPILER() is None, reason="no C compiler on this machine")
LIB_NAME = "lib-[0-9a-f]" + "[0-9a-f]" * 23 + ".so"


@pytest.fixture(autouse=True)
def isolated(tmp_path, monkeypatch):
    """A fresh cache folder, temporary folder, memo and message set for each test."""
    home, tmp = tmp_path / "cache", tmp_path / "tmp"
    tmp.mkdir()
    monkeypatch.setenv("CASADI_PM_CACHE", str(home))
    for var in ("CC", "CASADI_PM_CODEGEN", "CASADI_PM_BUILD_TIMEOUT"):
        monkeypatch.delenv(var, raising=False)
    monkeypatch.setattr(tempfile, "tempdir", str(tmp))
    monkeypatch.setattr(cache, "_private", [])
    monkeypatch.setattr(cache, "_memo", Memo("compiled_library", 64, "test"))
    monkeypatch.setattr(cache, "_warned", set())
    FIND_COMPILER.cache_clear()
    yield home, tmp
    FIND_COMPILER.cache_clear()
    gc.collect()  # unload this test's libraries


@pytest.fixture
def home(isolated):
    return isolated[0]


@pytest.fixture
def loads(monkeypatch):
    """Every library casadi.external opens, with the SHA-256 of its bytes at that moment."""
    seen, real = [], ca.external

    def spy(name, path, *rest):
        seen.append((Path(path), sha256(path)))
        return real(name, path, *rest)

    monkeypatch.setattr(ca, "external", spy)
    return seen


def new_process():
    cache._memo.clear()
    gc.collect()  # a live Function would keep dlopen handing back the old mapping


def sha256(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def manifest(lib):
    return json.loads(lib.with_suffix(".json").read_text())


def make_f(c=1.0, name="f"):
    x = ca.SX.sym("x", 3)
    return ca.Function(name, [x], [c * ca.sin(x) + x[0] * x**2, ca.sum1(ca.exp(x)) / c], ["x"], ["y", "s"])


def assert_equals_vm(compiled, f, seed=0):
    rng = np.random.default_rng(seed)
    for _ in range(3):
        x = rng.normal(0, 2, 3)
        for a, b in zip(compiled(x), f(x)):
            assert np.allclose(np.asarray(a), np.asarray(b), rtol=1e-13, atol=1e-14)


def libs(folder):
    return sorted(Path(folder).glob("lib-*.so"))


def manifests(folder):
    """{library name: its manifest (or why it has none)}: what a failed count shows."""
    found = {}
    for lib in libs(folder):
        try:
            found[lib.name] = json.loads(lib.with_suffix(".json").read_text())
        except (OSError, ValueError) as error:
            found[lib.name] = repr(error)
    return found


def leftovers(home, tmp):
    """Debris a build may leave: temp files in the cache, build folders in the temp folder."""
    found = list(Path(home).glob("*.tmp")) if Path(home).is_dir() else []
    return found + list(Path(tmp).glob("casadi_pm_cg_*"))


# ----------------------------------------------------------------------------- content addressing


@needs_cc
def test_warm_call_reuses_the_library(home, loads):
    f = make_f()
    first = cache.compile_functions([f], "problem_a")
    assert_equals_vm(first["f"], f)
    (lib,) = libs(home)
    assert lib.match(LIB_NAME) and lib.name == f"lib-{cache.cache_key([f], cache.find_compiler())[:24]}.so"
    assert manifest(lib)["sha256"] == sha256(lib)
    assert stat.S_IMODE(home.stat().st_mode) == 0o700
    mtime = lib.stat().st_mtime_ns

    # same process: the memo answers, without hashing or loading the library again
    hashed = []
    real_sha = cache._sha256
    cache._sha256 = lambda p: hashed.append(p) or real_sha(p)
    try:
        again = cache.compile_functions([make_f()], "problem_a")
    finally:
        cache._sha256 = real_sha
    assert again["f"] is first["f"] and hashed == [] and len(loads) == 1

    del first, again
    new_process()  # a later run: found on disk, not rebuilt
    later = cache.compile_functions([make_f()])
    assert_equals_vm(later["f"], f)
    assert libs(home) == [lib] and lib.stat().st_mtime_ns == mtime and len(loads) == 2


@needs_cc
def test_a_changed_constant_builds_a_second_library(home):
    f1, f2 = make_f(1.0), make_f(2.0)
    c1 = cache.compile_functions([f1])
    c2 = cache.compile_functions([f2])
    assert len(libs(home)) == 2
    assert_equals_vm(c1["f"], f1)
    assert_equals_vm(c2["f"], f2)
    assert not np.allclose(np.asarray(c1["f"]([1, 2, 3])[0]), np.asarray(c2["f"]([1, 2, 3])[0]))


def _derived_from(base, scale):
    """A Function derived from ``base`` (its Jacobian, scaled): what compile_derived builds on a miss."""
    x = ca.SX.sym("x", 3)
    dy = scale * ca.jacobian(base(x)[0], x)
    return ca.Function("g", [x], [dy, ca.sum2(dy)], ["x"], ["dy", "row_sums"])


@needs_cc
def test_derived_functions_are_built_on_a_miss_only(home, loads):
    """compile_derived keys by the base Functions and the deriving code's text: a hit loads
    the library without deriving anything; a changed text or base builds another one."""
    f = make_f()
    calls = []

    def derive(scale=2.0):
        calls.append(scale)
        return [_derived_from(f, scale)]

    first = cache.compile_derived(["g"], [f], ["recipe v1"], derive)
    assert calls == [2.0] and len(libs(home)) == 1
    assert_equals_vm(first["g"], _derived_from(f, 2.0))
    del first
    new_process()
    again = cache.compile_derived(["g"], [make_f()], ["recipe v1"], derive)
    assert calls == [2.0] and len(libs(home)) == 1  # found by its recipe: derive() not called
    assert_equals_vm(again["g"], _derived_from(f, 2.0))
    cache.compile_derived(["g"], [f], ["recipe v2"], lambda: derive(3.0))  # the deriving code changed
    cache.compile_derived(["g"], [make_f(5.0)], ["recipe v1"], derive)  # what it derives from changed
    assert calls == [2.0, 3.0, 2.0]
    # one library per (base, recipe) pair; a failure lists each library's manifest, so an
    # extra one (seen once at load 13, not reproduced) says what it was built from
    assert len(libs(home)) == 3, manifests(home)


@needs_cc
def test_looking_up_derived_functions_builds_nothing(home, isolated):
    f = make_f()
    assert cache.cached_derived(["g"], [f], ["recipe"]) is None  # a miss: no library, no lock, no build
    assert libs(home) == [] and leftovers(*isolated) == []
    cache.compile_derived(["g"], [f], ["recipe"], lambda: [_derived_from(f, 2.0)])
    new_process()
    found = cache.cached_derived(["g"], [make_f()], ["recipe"])
    assert_equals_vm(found["g"], _derived_from(f, 2.0))


@needs_cc
def test_derived_functions_with_other_names_are_refused(home, isolated):
    with pytest.raises(CompilerError, match="not the"):
        cache.compile_derived(["h"], [make_f()], ["recipe"], lambda: [_derived_from(make_f(), 1.0)])
    assert libs(home) == [] and leftovers(*isolated) == []


@needs_cc
def test_two_stems_with_identical_functions_share_one_library(home):
    lib_a = cache.compile_library([make_f()], "problem_a")
    new_process()
    lib_b = cache.compile_library([make_f()], stem="problem_b")
    lib_c = cache.compile_library([make_f()])
    assert lib_a == lib_b == lib_c and libs(home) == [lib_a]
    assert "problem" not in lib_a.name


# ----------------------------------------------------------------------------- integrity


def _truncate(data):
    return data[: len(data) // 2]


def _empty(data):
    return b""


def _random(data):
    return np.random.default_rng(1).bytes(len(data))


def _flip_one_byte(data):
    i = len(data) // 2
    return data[:i] + bytes([data[i] ^ 0x01]) + data[i + 1 :]


@needs_cc
@pytest.mark.parametrize("damage", [_truncate, _empty, _random, _flip_one_byte])
def test_damaged_library_is_rebuilt_not_loaded(home, loads, capsys, damage):
    f = make_f()
    lib = cache.compile_library([f])
    good = sha256(lib)
    lib.write_bytes(damage(lib.read_bytes()))  # in place, as a full disk or a crash would
    assert sha256(lib) != good
    new_process()
    compiled = cache.compile_functions([f])
    assert_equals_vm(compiled["f"], f)
    assert loads == [(lib, sha256(lib))] and sha256(lib) == manifest(lib)["sha256"]
    err = capsys.readouterr().err
    assert f"not loading {lib}" in err and "do not match its manifest" in err and "rebuilding" in err


def _plant(home, f_name_like, key_functions, with_manifest_of=None):
    """A valid library with the right name but other code (sin -> cos): if loaded, numbers are wrong."""
    real = cache.compile_library(key_functions)
    x = ca.SX.sym("x", 3)
    fake = ca.Function(f_name_like, [x], [ca.cos(x), ca.sum1(x)], ["x"], ["y", "s"])
    planted = cache.compile_library([fake])
    os.replace(planted, real)
    os.unlink(real.with_suffix(".json"))
    if with_manifest_of:
        os.replace(planted.with_suffix(".json"), real.with_suffix(".json"))
    return real


@needs_cc
def test_library_without_manifest_is_not_loaded(home, loads, capsys):
    f = make_f()
    lib = _plant(home, "f", [f])
    new_process()
    compiled = cache.compile_functions([f])
    assert_equals_vm(compiled["f"], f)
    assert loads == [(lib, manifest(lib)["sha256"])]
    assert "has no manifest" in capsys.readouterr().err


@needs_cc
def test_library_with_a_manifest_for_other_functions_is_not_loaded(home, capsys):
    """The planted manifest matches the planted bytes, but was written for another key."""
    f = make_f()
    lib = _plant(home, "f", [f], with_manifest_of=True)
    assert manifest(lib)["sha256"] == sha256(lib)
    new_process()
    assert_equals_vm(cache.compile_functions([f])["f"], f)
    assert "not written by this casadi_pm for these functions" in capsys.readouterr().err


@needs_cc
def test_group_writable_library_file_is_rebuilt(home, capsys):
    f = make_f()
    lib = cache.compile_library([f])
    lib.chmod(0o666)
    new_process()
    assert_equals_vm(cache.compile_functions([f])["f"], f)
    assert "writable by group or others" in capsys.readouterr().err
    assert not lib.stat().st_mode & 0o022


# ----------------------------------------------------------------------------- permissions and fallback


def _said(err, text):
    return sum(line.startswith("casadi_pm: ") and text in line for line in err.splitlines())


@needs_cc
@pytest.mark.parametrize("mode", [0o770, 0o757], ids=["group-writable", "world-writable"])
def test_group_or_world_writable_cache_is_refused(home, isolated, loads, capsys, mode):
    f = make_f()
    cache.compile_library([f])  # a valid entry that must not be trusted once the folder is open
    home.chmod(mode)
    new_process()
    compiled = cache.compile_functions([f])
    assert_equals_vm(compiled["f"], f)
    g = make_f(3.0)
    assert_equals_vm(cache.compile_functions([g])["f"], g)
    private = cache._private[0]
    assert private.parent == isolated[1] and stat.S_IMODE(private.stat().st_mode) == 0o700
    assert all(path.parent == private for path, _ in loads) and len(libs(home)) == 1
    err = capsys.readouterr().err
    assert _said(err, f"compile cache {home} is writable by group or others") == 1
    assert "private temporary folder" in err and "delete it" in err


@needs_cc
def test_private_fallback_folder_is_removed_at_exit(home, isolated):
    """A real process: its private folder (mode 0700) must be gone once it has exited."""
    home.mkdir(mode=0o700)
    home.chmod(0o777)
    script = textwrap.dedent("""\
        import casadi as ca
        from casadi_pm.codegen import cache
        x = ca.SX.sym("x", 3)
        f = cache.compile_functions([ca.Function("f", [x], [ca.sin(x)])])["f"]
        private = cache._private[0]
        assert (private.stat().st_mode & 0o777) == 0o700 and list(private.glob("lib-*.so"))
        print(private, float(f([1, 2, 3])[0]))
    """)
    env = dict(os.environ, TMPDIR=str(isolated[1]), PYTHONPATH=str(Path(__file__).resolve().parents[1]))
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=120)
    assert run.returncode == 0, run.stderr
    private, value = run.stdout.split()
    assert Path(private).parent == isolated[1] and not Path(private).exists()
    assert np.isclose(float(value), np.sin(1.0), rtol=1e-15, atol=0)
    assert run.stderr.count("casadi_pm: compile cache") == 1


@needs_cc
@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() != 0, reason="chown to another user needs root")
def test_cache_owned_by_another_user_is_refused(home, capsys):
    home.mkdir(mode=0o700)
    os.chown(home, 65534, 65534)
    f = make_f()
    assert_equals_vm(cache.compile_functions([f])["f"], f)
    assert libs(home) == []
    err = capsys.readouterr().err
    assert _said(err, "is owned by another user (uid 65534)") == 1 and "folder of your own" in err


@needs_cc
def test_read_only_cache_falls_back_once(home, monkeypatch, capsys):
    """Root ignores chmod 0500, so the folder's write permission is taken away by os.access."""
    f = make_f()
    old = cache.compile_library([f])  # built while writable
    real_access = os.access
    monkeypatch.setattr(
        os, "access", lambda p, m, **kw: False if Path(p) == home and m & os.W_OK else real_access(p, m, **kw)
    )
    new_process()
    assert cache.compile_library([f]) == old  # a read-only cache still serves what it holds
    for c in (2.0, 3.0):
        g = make_f(c)
        assert_equals_vm(cache.compile_functions([g])["f"], g)
    assert libs(home) == [old] and len(libs(cache._private[0])) == 2
    err = capsys.readouterr().err
    assert _said(err, f"compile cache {home} is read-only") == 1 and "make it writable" in err


@needs_cc
def test_cache_path_that_is_a_file_falls_back(home, capsys):
    home.write_text("not a folder")
    f = make_f()
    assert_equals_vm(cache.compile_functions([f])["f"], f)
    assert home.read_text() == "not a folder"
    assert _said(capsys.readouterr().err, f"compile cache {home} is not a folder") == 1


def _fail_in(monkeypatch, folder, code, which=".so."):
    """Writing ``which`` files into ``folder`` (any folder if None) fails with ``code`` once the
    temp file exists, as when a disk fills up (or turns read-only) halfway through a write."""
    real = os.fsync

    def fsync(fd):
        path = Path(os.readlink(f"/proc/self/fd/{fd}"))
        if (folder is None or path.parent == folder) and which in path.name:
            raise OSError(code, os.strerror(code))
        return real(fd)

    monkeypatch.setattr(os, "fsync", fsync)


@needs_cc
@pytest.mark.skipif(not Path("/proc/self/fd").is_dir(), reason="finds the written file through /proc")
@pytest.mark.parametrize("which", [".so.", ".json."])
def test_full_cache_falls_back_with_the_right_advice(home, isolated, monkeypatch, capsys, which):
    _fail_in(monkeypatch, home, errno.ENOSPC, which)
    f = make_f()
    assert_equals_vm(cache.compile_functions([f])["f"], f)
    assert list(home.iterdir()) == [] and leftovers(*isolated) == []
    assert len(libs(cache._private[0])) == 1
    err = capsys.readouterr().err
    assert _said(err, f"compile cache {home} is full") == 1
    assert "free some space" in err and "read-only" not in err


@needs_cc
@pytest.mark.skipif(not Path("/proc/self/fd").is_dir(), reason="finds the written file through /proc")
def test_nowhere_to_store_means_virtual_machine(home, isolated, monkeypatch, capsys):
    _fail_in(monkeypatch, None, errno.ENOSPC)
    assert cache.compile_functions([make_f()]) is None
    assert _said(capsys.readouterr().err, "using CasADi's virtual machine") == 1
    assert list(home.iterdir()) == [] and leftovers(*isolated) == []


# ----------------------------------------------------------------------------- building


def _fake_compiler(tmp_path, body):
    script = tmp_path / "fakecc"
    script.write_text('#!/bin/sh\nif [ "$1" = "--version" ]; then echo "fakecc 1.0"; exit 0; fi\n' + body)
    script.chmod(0o755)
    return script


def _alive(pid):
    try:
        return Path(f"/proc/{pid}/stat").read_text().split(") ")[1][0] != "Z"
    except (OSError, IndexError):
        return False


@needs_cc
@pytest.mark.skipif(sys.platform != "linux", reason="checks the killed process in /proc")
def test_compiler_timeout_stops_it_and_leaves_nothing(tmp_path, isolated, monkeypatch):
    pidfile = tmp_path / "child.pid"
    cc = _fake_compiler(
        tmp_path,
        textwrap.dedent(f"""\
        echo "fakecc: compiling $*"
        sleep 60 &
        echo $! > {pidfile}
        wait
    """),
    )
    monkeypatch.setenv("CC", str(cc))
    monkeypatch.setenv("CASADI_PM_BUILD_TIMEOUT", "1")
    cache.find_compiler.cache_clear()
    tic = time.monotonic()
    with pytest.raises(CompilerError) as err:
        cache.compile_library([make_f()], "slow")
    assert time.monotonic() - tic < 10
    message = str(err.value)
    assert "timed out after 1 s" in message and "CASADI_PM_BUILD_TIMEOUT" in message
    assert "fakecc: compiling" in message
    child = int(pidfile.read_text())
    deadline = time.monotonic() + 5
    while _alive(child) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _alive(child), "the compiler's child process survived the timeout"
    assert leftovers(*isolated) == [] and libs(isolated[0]) == []


@needs_cc
def test_compiler_error_is_surfaced_and_leaves_nothing(isolated):
    with pytest.raises(CompilerError) as err:
        cache.compile_library([make_f()], "bad", flags=cache.FLAGS + ("--no-such-flag",))
    assert "--no-such-flag" in str(err.value) and "for bad" in str(err.value)
    home, tmp = isolated
    assert leftovers(home, tmp) == [] and list(home.iterdir()) == []


@needs_cc
def test_stale_temp_files_are_swept_recent_ones_kept(home):
    home.mkdir(mode=0o700)
    stale, fresh = home / ".lib-x.so.abc.tmp", home / ".lib-y.so.def.tmp"
    stale.write_bytes(b"half a library")
    fresh.write_bytes(b"another build, still copying")
    old = time.time() - 2 * cache.STALE_TMP_SECONDS
    os.utime(stale, (old, old))
    cache.compile_library([make_f()])
    assert not stale.exists() and fresh.exists()


def test_no_compiler_means_none_said_once(monkeypatch, capsys):
    monkeypatch.setattr(cache, "find_compiler", lambda: None)

    assert cache.compile_functions([make_f()], "a") is None
    assert cache.compile_functions([make_f(2.0)]) is None
    assert cache.compile_library([make_f()]) is None
    assert _said(capsys.readouterr().err, "no C compiler found") == 1
    assert "virtual machine" in cache.describe_backend()


def test_codegen_disabled_means_none_said_once(monkeypatch, capsys):
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")
    assert cache.compile_functions([make_f()]) is None
    assert cache.compile_functions([make_f()]) is None
    assert _said(capsys.readouterr().err, "CASADI_PM_CODEGEN=0") == 1


@needs_cc
def test_missing_parents_of_the_cache_are_created_private_under_umask_000(tmp_path, isolated, monkeypatch):
    """Issue 20: Path.mkdir(parents=True) made the parents 0777 under umask 000; anyone could
    then rename the cache folder away and plant one of their own."""
    home = tmp_path / "a" / "b" / "cache"
    monkeypatch.setenv("CASADI_PM_CACHE", str(home))
    old = os.umask(0)
    try:
        f = make_f()
        assert_equals_vm(cache.compile_functions([f])["f"], f)
    finally:
        os.umask(old)
    modes = {p.name: stat.S_IMODE(p.stat().st_mode) for p in (home, home.parent, home.parent.parent)}
    assert modes == {"cache": 0o700, "b": 0o700, "a": 0o700}
    assert len(libs(home)) == 1
