"""Issue 8: property-based fuzzing of problem files (hypothesis).

Valid problem files (mostly the small tests/tiny_valid.yaml, some of the shipped problems
with ``assembly: {starts: 20}``) are mutated structurally: a scalar replaced by another
type or an extreme number, a key deleted or given twice, a value nested in lists or
mappings, a list shortened or lengthened.  Whatever comes out, ``pm-optimize
--analyze-only`` must end with a documented exit code (0 analysed, 2 bad input, 3
kinematics, 4 environment; 1 cannot occur without a solve but is allowed), one message
and no traceback, within a time bound.  Runs in-process on CasADi's virtual machine
(no C is compiled).  The examples are derandomized (the same every run, so CI is
stable); set CASADI_PM_FUZZ_EXAMPLES=500 and CASADI_PM_FUZZ_RANDOM=1 to explore more.
"""

import contextlib
import copy
import io
import os
import tempfile
import time
from pathlib import Path

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.configuration import set_hypothesis_home_dir

from casadi_pm.cli.optimize import main

# hypothesis keeps caches in ./.hypothesis even without an example database: tests write
# only to temporary folders
_HOME = tempfile.TemporaryDirectory(prefix="casadi_pm_hypothesis_")
set_hypothesis_home_dir(_HOME.name)

ROOT = Path(__file__).resolve().parents[2]
BASES = [ROOT / "tests" / "tiny_valid.yaml"] * 8 + [
    ROOT / "problems" / "paper_example.yaml",
    ROOT / "problems" / "hexapod_workspace.yaml",
]
DOCS = {}
EXIT_CODES = {0, 1, 2, 3, 4}
SECONDS_PER_CASE = 20.0

HOSTILE = [
    None, True, False, "", " ", "abc", "1/0", "d1/0", "9**9**9**9", "sqrt(-1)", "(-8)**(1/3)", "__import__('os')",
    "pi", "d1", "t1", "q1", "x" * 500, "1e999", "-1e999", "nan", "2.2xyz", "\u00e9\u00e8", 0, -1, 1, 2,
    2**31, 2**63, 10**400, -(10**400), 1e308, -1e308, 5e-324, 1e-300, 0.5, float("nan"), float("inf"),
    float("-inf"), [], {}, [1, 2, 3], [[1.5]], {"a": 1}, {"q": [1.5]}, ["A1", "A2"],
]  # fmt: skip


def base(path: Path) -> dict:
    if path not in DOCS:
        doc = yaml.safe_load(path.read_text())
        doc["assembly"] = {**(doc.get("assembly") or {}), "starts": 20}
        DOCS[path] = doc
    return copy.deepcopy(DOCS[path])


def paths(node, prefix=()):
    """Every (path, value) in a YAML tree; paths are tuples of keys and indices."""
    yield prefix, node
    if isinstance(node, dict):
        for k, v in node.items():
            yield from paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from paths(v, prefix + (i,))


def get(doc, path):
    for k in path:
        doc = doc[k]
    return doc


def put(doc, path, value):
    if not path:
        return value
    get(doc, path[:-1])[path[-1]] = value
    return doc


@st.composite
def mutated(draw):
    """(YAML text, mutation kinds) of a structurally mutated problem file."""
    doc = base(draw(st.sampled_from(BASES)))
    kinds, extra = [], ""
    for _ in range(draw(st.integers(1, 3))):
        every = list(paths(doc))
        kind = draw(
            st.sampled_from(["scalar", "scalar", "number", "number", "delete", "duplicate", "nest", "list", "rename"])
        )
        if kind == "number":  # a valid-looking number far from the intended one: reaches the kinematics
            numbers = [p for p, v in every if p and isinstance(v, (int, float)) and not isinstance(v, bool)]
            if numbers:
                where = draw(st.sampled_from(numbers))
                factor = draw(st.sampled_from([0, -1, 1e-12, 1e-3, 0.5, 1.0001, 2, 1e3, 1e12, 1e300]))
                doc = put(doc, where, get(doc, where) * factor)
        elif kind == "scalar":
            leaves = [p for p, v in every if p and not isinstance(v, (dict, list))] or [()]
            where = draw(st.sampled_from(leaves))
            doc = put(doc, where, draw(st.sampled_from(HOSTILE)))
        elif kind == "delete":
            keyed = [p for p, _ in every if p and isinstance(get(doc, p[:-1]), dict)]
            if keyed:
                where = draw(st.sampled_from(keyed))
                del get(doc, where[:-1])[where[-1]]
        elif kind == "duplicate":  # the same top-level key twice in the file
            if isinstance(doc, dict) and doc:
                key = draw(st.sampled_from(sorted(doc, key=str)))
                extra += yaml.safe_dump({key: draw(st.sampled_from([doc[key], *HOSTILE[:8]]))})
        elif kind == "nest":
            where = draw(st.sampled_from([p for p, _ in every]))
            value = get(doc, where) if where else doc
            for _ in range(draw(st.integers(1, 40))):
                value = draw(st.sampled_from([[value], {"x": value}, {"q": value}]))
            doc = put(doc, where, value)
        elif kind == "list":
            lists = [p for p, v in every if isinstance(v, list) and v]
            if lists:
                where = draw(st.sampled_from(lists))
                items = get(doc, where)
                n = draw(st.integers(0, 3 * len(items) + 2))
                put(doc, where, (items * (n // len(items) + 1))[:n] if n else [])
        elif kind == "rename":  # an unknown or misspelt key
            keyed = [p for p, _ in every if p and isinstance(get(doc, p[:-1]), dict)]
            if keyed:
                where = draw(st.sampled_from(keyed))
                parent = get(doc, where[:-1])
                parent[draw(st.sampled_from(["x", "Design", "a", "q", "initial", 7, "pi", "double"]))] = parent.pop(
                    where[-1]
                )
        kinds.append(kind)
    return yaml.safe_dump(doc, allow_unicode=True, sort_keys=False) + extra, tuple(kinds)


@contextlib.contextmanager
def no_compiler():
    old = os.environ.get("CASADI_PM_CODEGEN")
    os.environ["CASADI_PM_CODEGEN"] = "0"
    try:
        yield
    finally:
        if old is None:
            os.environ.pop("CASADI_PM_CODEGEN", None)
        else:
            os.environ["CASADI_PM_CODEGEN"] = old


@settings(
    max_examples=int(os.environ.get("CASADI_PM_FUZZ_EXAMPLES", "60")),
    deadline=None,
    derandomize=not os.environ.get("CASADI_PM_FUZZ_RANDOM"),
    database=None,  # nothing written into the source tree
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much],
)
@given(case=mutated(), plots=st.sampled_from([False, False, False, True]))
def test_mutated_problem_files_end_cleanly(case, plots):
    text, kinds = case
    with tempfile.TemporaryDirectory(prefix="casadi_pm_fuzz_") as tmp, no_compiler():
        path = Path(tmp) / "problem.yaml"
        path.write_text(text, encoding="utf-8")
        out, err = io.StringIO(), io.StringIO()
        t0 = time.perf_counter()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main([str(path), "--analyze-only", "-o", str(Path(tmp) / "out")] + ([] if plots else ["--no-plots"]))
        elapsed = time.perf_counter() - t0
    err = err.getvalue()
    assert code in EXIT_CODES, f"exit {code} for mutations {kinds}:\n{err}\n--- problem file:\n{text[:3000]}"
    assert "Traceback" not in err, err
    assert elapsed < SECONDS_PER_CASE, f"{elapsed:.1f} s for mutations {kinds}"
    if code != 0:
        assert [line for line in err.splitlines() if line.startswith("pm-optimize: ")], err
