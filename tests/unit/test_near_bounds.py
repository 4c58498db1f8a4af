"""A final design value near a bound (within 1 % of its range) but not on it is named in
report.md (the trial's micro-hexapod ended at 119.897 of 120 without a word)."""

import re
from pathlib import Path

import yaml

import casadi_pm
from casadi_pm.output import report

TINY = Path(__file__).resolve().parents[1] / "tiny_valid.yaml"


def _optimum(upper):
    data = yaml.safe_load(TINY.read_text())
    data["design"]["d1"]["upper"] = upper
    return casadi_pm.optimize(data)


def test_a_value_just_below_an_inactive_bound_is_named_with_its_share():
    free = _optimum(1.0)
    d = free.design.final["d1"]
    assert 0.1 < d < 0.99  # an interior optimum of the tiny problem
    lo = 0.1
    hi = d + 0.004 * (d + 0.004 * 1.0 - lo)  # ~0.4 % of the range above the optimum: inactive
    near = _optimum(hi)
    assert abs(near.design.final["d1"] - d) < 1e-6  # the bound does not hold it
    lines = [w for w in report.warnings(near) if "near a bound" in w]
    assert len(lines) == 1, report.warnings(near)
    share = float(re.search(r"\(([0-9.]+)% of the range below its upper bound", lines[0]).group(1))
    expected = (hi - near.design.final["d1"]) / (hi - lo) * 100
    assert abs(share - expected) <= 0.005 + 1e-9  # printed to 2 decimals of a percent
    assert not [w for w in report.warnings(free) if "near a bound" in w]
