"""The one in-process cache policy (casadi_pm/memo.py, docs/internals/caches.md): bounded,
least recently used out, keyed by a content digest that is the same in every process and
changes when a relevant input changes (and only then)."""

import dataclasses
import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from casadi_pm import memo
from casadi_pm.design import pose_block
from casadi_pm.memo import Memo, code_digest, digest
from casadi_pm.model import ModelFunctions, build_model
from casadi_pm.spec import load_problem

ROOT = Path(__file__).resolve().parents[2]
PROBLEM = ROOT / "problems" / "hexapod_workspace.yaml"


def test_least_recently_used_goes_first():
    built = []
    m = Memo("test_lru", 2, "test")

    def get(name):
        return m.get((name,), lambda: built.append(name) or name.upper())

    assert [get("a"), get("b"), get("a")] == ["A", "B", "A"]  # a: a hit, now the most recent
    assert get("c") == "C"  # full: b (used longest ago) goes, not a
    assert len(m) == 2 and m.evictions == 1
    assert get("a") == "A" and built == ["a", "b", "c"]
    assert get("b") == "B" and built == ["a", "b", "c", "b"]  # b was evicted: built again
    assert (m.hits, m.misses) == (2, 4)


def test_owner_shortcut_keys_the_last_owner_once(monkeypatch):
    m = Memo("test_owner", 4, "test")
    owner = ("frozen",)
    calls = []
    real = memo.digest
    monkeypatch.setattr(memo, "digest", lambda *parts: calls.append(parts) or real(*parts))
    for _ in range(5):
        assert m.get((1, 2.5), lambda: "x", owner=owner) == "x"
    assert len(calls) == 1  # hashed once for the five asks with the same owner


@dataclasses.dataclass(frozen=True)
class Part:
    names: frozenset
    table: dict
    values: tuple


def _part():
    return Part(frozenset({"alpha", "beta", "gamma", "delta"}), {"z": 1.0, "a": (2, "b")}, (0.1, np.arange(3.0)))


CHILD = """
import sys
sys.path.insert(0, {tests!r})
from test_memo import _keys
print(" ".join(_keys()))
"""


def _keys():
    """The digests of a value with sets and dicts, of a Problem and of each of its fields."""
    problem = load_problem(PROBLEM)
    fields = [digest(getattr(problem, f.name)) for f in dataclasses.fields(problem)]
    return [digest(_part()), digest(problem), *fields]


def test_key_is_the_same_in_other_processes(tmp_path):
    """Another interpreter with another string-hash salt (set order differs) gets the same keys."""
    here = _keys()
    names = ["part", "problem"] + [f.name for f in dataclasses.fields(load_problem(PROBLEM))]
    code = CHILD.format(tests=str(Path(__file__).parent))
    for seed in ("1", "2"):
        env = dict(os.environ, PYTHONHASHSEED=seed)
        # cwd: not the repository, whose casadi_pm folder "-c" would import instead of this process's
        run = [sys.executable, "-c", code]
        out = subprocess.run(run, env=env, cwd=tmp_path, capture_output=True, text=True, check=True)
        differ = [n for n, a, b in zip(names, here, out.stdout.split()) if a != b]
        assert not differ, f"keys differ in {differ}"


def test_digest_tells_values_and_types_apart():
    keys = [digest(x) for x in (1, 1.0, True, "1", b"1", (1,), [1], None, np.float64(1.5), 1.5, (1, 2), ((1,), 2))]
    assert len(set(keys)) == len(keys) - 1  # np.float64(1.5) is the float 1.5
    assert digest(np.float64(1.5)) == digest(1.5)
    assert digest({"a": 1, "b": 2}) == digest({"b": 2, "a": 1})
    assert digest(np.zeros(3)) != digest(np.zeros(3, np.float32)) != digest(np.zeros((3, 1)))
    with pytest.raises(TypeError, match="cannot key by a"):
        digest(object())


def _key(problem):
    """The pose block's memo key of ``problem`` (what :func:`shared_block` asks with)."""
    seen = []
    real = pose_block._SHARED.get
    pose_block._SHARED.get = lambda parts, build, owner=None: seen.append(pose_block._SHARED.key(*parts))
    try:
        pose_block.shared_block(problem, ModelFunctions(build_model(problem)))
    finally:
        pose_block._SHARED.get = real
    return seen[0]


def test_pose_block_key_follows_what_the_block_reads():
    problem = load_problem(PROBLEM)
    base = _key(problem)
    assert _key(load_problem(PROBLEM)) == base  # an equal problem read again
    moved = dataclasses.replace(problem, poses=problem.poses[:-1])
    assert _key(moved) == base  # the poses are not part of the block
    other = dataclasses.replace(problem, objective=dataclasses.replace(problem.objective, kind="force"))
    assert _key(other) != base  # the objective is


def test_code_digest_ignores_comments_and_docstrings(tmp_path):
    def module(text):
        path = tmp_path / f"m{len(list(tmp_path.iterdir()))}.py"
        path.write_text(text)
        spec = importlib.util.spec_from_file_location(path.stem, path)
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        return mod

    base = code_digest(module('"""Doc."""\n\ndef f(x):\n    return x + 1\n'))
    assert code_digest(module('"""Other doc."""\n# a comment\n\n\ndef f(x):  # why\n    return x + 1\n')) == base
    assert code_digest(module('"""Doc."""\n\ndef f(x):\n    return x + 2\n')) != base


def test_a_pose_sequence_is_keyed_by_every_value():
    """The poses are digested field by field (one chunk of doubles per field): still every
    value counts, and equal poses read twice give one key."""
    problem = load_problem(PROBLEM)
    poses = problem.poses
    assert len(poses) > 2 and digest(load_problem(PROBLEM)) == digest(problem)
    base = digest(poses)
    first = poses[1]
    nudged = (first.point[0], np.nextafter(first.point[1], np.inf).item(), first.point[2])
    swapped = dataclasses.replace(first, point=first.euler, euler=first.point)
    variants = [
        poses[:1] + (dataclasses.replace(first, point=nudged),) + poses[2:],  # one ulp of one coordinate
        poses[:1] + (swapped,) + poses[2:],  # point and Euler angles exchanged
        poses[::-1],  # the order
        list(poses),  # a list is not a tuple
        poses[:-1],
        poses[:1] + (dataclasses.replace(first, wrench=(1.0,) * 6),) + poses[2:],  # a field None elsewhere
    ]
    keys = [digest(v) for v in variants]
    assert base not in keys and len(set(keys)) == len(keys)
    assert digest(tuple(dataclasses.replace(p) for p in poses)) == base  # equal content, new objects
    one_float, one_int = (dataclasses.replace(first, point=(x, *first.point[1:])) for x in (1.0, 1))
    assert digest((one_float,) + poses[1:]) != digest((one_int,) + poses[1:])  # 1 (an int) is not 1.0
