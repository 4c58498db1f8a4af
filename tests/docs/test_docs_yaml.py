"""The YAML examples of the workspace and constraints how-to pages are valid problem sections: each
replaces its sections of the tutorial's problem, which then loads without an error or a warning."""

import copy
import re
import warnings
from pathlib import Path

import pytest
import yaml

from casadi_pm.spec import load_problem

ROOT = Path(__file__).resolve().parents[2]
PAGES = ("docs/howto/workspace.md", "docs/howto/constraints.md")


def examples():
    out = []
    for page in PAGES:
        for block in re.findall(r"```yaml\n(.*?)```", (ROOT / page).read_text(), re.S):
            out += [(page, k, doc) for k, doc in enumerate(yaml.safe_load_all(block))]
    return out


def test_the_pages_have_examples():
    assert {page for page, _, _ in examples()} == set(PAGES)


@pytest.mark.parametrize(("page", "k", "sections"), examples(), ids=lambda v: v if isinstance(v, str) else None)
def test_example_loads(page, k, sections, capfd):
    data = copy.deepcopy(yaml.safe_load((ROOT / "problems" / "positioning_hexapod.yaml").read_text()))
    data.update(sections)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        problem = load_problem(data)
    assert problem.poses, (page, k)
    assert "warning" not in capfd.readouterr().err, (page, k)
