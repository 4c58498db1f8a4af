"""Issue 20: the move of an output set into its folder survives SIGKILL at any point.

A child process (forked: no re-import) writes a new set over an old one and kills itself
with SIGKILL just before its k-th file-system change (rename, replace, unlink, mkdir,
rmdir), for every k until it gets through.  After each kill the next run's first step,
:func:`casadi_pm.output.outputs.recover`, must leave the whole old set or the whole new
one (bytes and manifest), the user's file untouched, no journal; and a further run must
work.  The old protocol (files moved one by one under a ``complete: false`` manifest)
left old and new files mixed.
"""

import json
import os
import signal
from pathlib import Path

import pytest

from casadi_pm.output import outputs
from casadi_pm.output.outputs import JOURNAL, MANIFEST, output_set

OLD = {"result.json": b"old json", "report.md": b"old report", "designs.png": b"old png"}
NEW = {"result.json": b"new json", "report.md": b"new report", "search.md": b"new search"}
USER = {"notes.txt": b"the user's own notes"}
HOOKED = ("replace", "rename", "unlink", "mkdir", "rmdir")


def write_set(folder: Path, files: dict) -> None:
    with output_set(folder) as staging:
        for name, data in files.items():
            (staging / name).write_bytes(data)


def killed_at(k: int, folder: Path, files: dict, atomic_exchange: bool) -> bool:
    """Write ``files`` as a set in a forked child killed before its k-th change; True if it was killed."""
    pid = os.fork()
    if pid == 0:  # the child: never returns into pytest
        code = 1
        try:
            calls = [0]
            for name in HOOKED:
                real = getattr(os, name)

                def hooked(*args, _real=real, **kwargs):
                    calls[0] += 1
                    if calls[0] == k:
                        os.kill(os.getpid(), signal.SIGKILL)
                    return _real(*args, **kwargs)

                setattr(os, name, hooked)
            if not atomic_exchange:
                outputs._renameat2_exchange = lambda a, b: False
            write_set(folder, files)
            code = 0
        finally:
            os._exit(code)
    _, status = os.waitpid(pid, 0)
    if os.WIFSIGNALED(status):
        assert os.WTERMSIG(status) == signal.SIGKILL
        return True
    assert os.WEXITSTATUS(status) == 0, "the child failed without being killed"
    return False


def ours(folder: Path, user: dict) -> dict:
    return {
        p.name: p.read_bytes() for p in folder.iterdir() if p.is_file() and p.name not in user and p.name != MANIFEST
    }


def assert_one_whole_set(folder: Path, user: dict) -> dict:
    files = ours(folder, user)
    assert files in (OLD, NEW), f"a mixed set: {sorted(files.items())}"
    manifest = json.loads((folder / MANIFEST).read_text())
    assert manifest["complete"] and "pending" not in manifest
    assert manifest["kinds"]["results"] == sorted(files)
    assert not os.path.lexists(folder / JOURNAL)
    for name, data in user.items():
        assert (folder / name).read_bytes() == data
    return files


@pytest.mark.parametrize(
    "user, atomic_exchange",
    [(USER, True), ({}, True), ({}, False)],
    ids=["folder-with-a-user-file", "only-ours-swapped-atomically", "only-ours-swapped-by-two-renames"],
)
def test_a_kill_at_any_step_leaves_the_old_or_the_new_set(tmp_path, user, atomic_exchange):
    outcomes = []
    k = 1
    while True:
        case = tmp_path / f"k{k}"
        case.mkdir()
        folder = case / "out"
        write_set(folder, OLD)
        for name, data in user.items():
            (folder / name).write_bytes(data)
        if not killed_at(k, folder, NEW, atomic_exchange):
            assert assert_one_whole_set(folder, user) == NEW
            break
        for name, data in user.items():  # never touched, not even half-way
            assert (folder / name).read_bytes() == data
        outputs.recover(folder)  # what the next run into the folder does first
        outcomes.append(assert_one_whole_set(folder, user) == NEW)
        write_set(folder, {"result.json": b"third"})  # and the next run works
        assert ours(folder, user) == {"result.json": b"third"}
        assert not [p for p in folder.iterdir() if p.name.startswith(".") and p.name != MANIFEST]
        k += 1
    assert k > 5 and False in outcomes  # killed early: the old set
    if user:  # the journalled move: killed after its commit record, completed to the new set
        assert True in outcomes


def test_a_users_file_that_appears_during_the_run_is_not_replaced(tmp_path):
    """The check before the work is repeated at the commit: a file of the user's that took a
    name of the new set meanwhile is refused, and nothing in the folder changes."""
    folder = tmp_path / "out"
    write_set(folder, OLD)
    (folder / "notes.txt").write_bytes(b"mine")
    refused = pytest.raises(outputs.OutputError, match=r"search\.md.*did not write.*--force")
    with refused, output_set(folder, option="--force") as staging:
        for name, data in NEW.items():
            (staging / name).write_bytes(data)
        (folder / "search.md").write_bytes(b"the user's own search notes")
    assert ours(folder, {"notes.txt": 1, "search.md": 1}) == OLD
    assert (folder / "search.md").read_bytes() == b"the user's own search notes"
    assert (folder / "notes.txt").read_bytes() == b"mine"
    with output_set(folder, force=True) as staging:  # asked for: replaced, and ours from now on
        for name, data in NEW.items():
            (staging / name).write_bytes(data)
    assert ours(folder, {"notes.txt": 1}) == NEW
    assert json.loads((folder / MANIFEST).read_text())["kinds"]["results"] == sorted(NEW)
