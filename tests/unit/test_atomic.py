"""The one atomic write (casadi_pm/atomic.py), as its callers use it: bytes, text and a
writer callback (the compile cache's copy), the mode under the umask or given, fsync, and
nothing left behind when the writer fails; and that no other module of the package
writes a temp file and renames it itself."""

import ast
import os
import stat
from pathlib import Path

import pytest

from casadi_pm.atomic import is_temp_of, write_atomic

PKG = Path(__file__).resolve().parents[2] / "casadi_pm"


def test_bytes_text_and_callback_give_the_same_file(tmp_path):
    payload = "µ-leg\n" * 3
    write_atomic(tmp_path / "a.txt", payload)
    write_atomic(tmp_path / "b.txt", payload.encode("utf-8"))
    write_atomic(tmp_path / "c.txt", lambda fh: fh.write(payload.encode("utf-8")), fsync=True)
    want = payload.encode("utf-8")
    assert [(tmp_path / n).read_bytes() for n in ("a.txt", "b.txt", "c.txt")] == [want] * 3
    assert sorted(os.listdir(tmp_path)) == ["a.txt", "b.txt", "c.txt"]  # no temp file left


def test_mode_follows_the_umask_unless_given(tmp_path):
    old = os.umask(0o027)
    try:
        default = write_atomic(tmp_path / "default", b"x")
        given = write_atomic(tmp_path / "private", b"x", mode=0o600)
    finally:
        os.umask(old)
    assert stat.S_IMODE(default.stat().st_mode) == 0o640  # 0o666 & ~0o027, as open() would give
    assert stat.S_IMODE(given.stat().st_mode) == 0o600


def test_a_failing_writer_leaves_the_old_file_and_no_temp(tmp_path):
    target = write_atomic(tmp_path / "result.json", "old\n")

    def half(fh):
        fh.write(b"ne")
        raise RuntimeError("killed")

    with pytest.raises(RuntimeError, match="killed"):
        write_atomic(target, half)
    assert target.read_text() == "old\n"
    assert os.listdir(tmp_path) == ["result.json"]


def test_is_temp_of_names_the_temp_files_of_a_name():
    assert is_temp_of(".result.json.ab12cd.tmp", "result.json")
    assert is_temp_of("..casadi_pm_outputs.json.x.tmp", ".casadi_pm_outputs.json")
    assert not is_temp_of(".result.json.ab12cd.tmp", "report.md")
    assert not is_temp_of("result.json", "result.json")


def test_no_other_module_renames_a_temp_file_of_its_own():
    """A temp file (mkstemp) renamed into place (os.replace / os.rename): only atomic.py."""
    found = []
    for path in PKG.rglob("*.py"):
        if path.name == "atomic.py":
            continue
        tree = ast.parse(path.read_text())
        calls = {
            node.func.attr
            for node in ast.walk(tree)
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
        }
        if "mkstemp" in calls and ("replace" in calls or "rename" in calls):
            found.append(path.relative_to(PKG).as_posix())
    assert not found, found
