"""The problem-file reference (docs/reference/problem-file.md) is the one scripts/problem_reference.py
generates from the loader's declared keys: a key added to casadi_pm/spec without its page fails here."""

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def generator():
    spec = importlib.util.spec_from_file_location("problem_reference", ROOT / "scripts" / "problem_reference.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_committed_reference_is_the_generated_one():
    gen = generator()
    assert (ROOT / "docs" / "reference" / "problem-file.md").read_text() == gen.generate(), (
        "docs/reference/problem-file.md is stale: run python scripts/problem_reference.py"
    )


def test_every_declared_key_is_listed_with_the_loaders_status():
    """Independent of the generator's table: keys read off the loader's own refusals."""
    import yaml

    from casadi_pm.errors import ProblemError
    from casadi_pm.spec.load import problem_from_dict

    data = yaml.safe_load((ROOT / "problems" / "hexapod_workspace.yaml").read_text())
    data["solver"] = {"no_such_key": 1}
    with pytest.raises(ProblemError) as err:
        problem_from_dict(data)
    # "allowed here: exchange, max_iter, ..." is the loader's list of the section's keys
    allowed = str(err.value).split("allowed here: ")[1].strip().rstrip(")").split(", ")
    page = (ROOT / "docs" / "reference" / "problem-file.md").read_text()
    section = page[page.index("## `solver`") :].split("\n## ")[0]
    listed = [line.split("`")[1] for line in section.splitlines() if line.startswith("| `")]
    assert sorted(listed) == sorted(allowed)


def test_a_key_without_description_is_refused():
    gen = generator()
    table = {"solver": {"max_iter": {"dh_loops": "optional"}, "tol": {"dh_loops": "optional"}}}
    described = {"sections": {"solver": {"max_iter": "x", "gone": "y"}}}
    problems = gen.check_descriptions(table, described)
    assert any("solver.tol has no description" in p for p in problems), problems
    assert any("solver.gone is described but no reader declares it" in p for p in problems), problems
