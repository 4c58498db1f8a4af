"""A box workspace refuses the load constraints (casadi_pm/spec/loads.py): the message says why
(neither the box search nor the certificate evaluates the load case) and what to do (a grid over
the box's own ranges, which the message spells out), with the constraint's key path."""

from pathlib import Path

import pytest
import yaml

import casadi_pm
from casadi_pm.errors import ProblemError

SHIPPED = Path(__file__).resolve().parents[2] / "problems" / "hexapod_workspace.yaml"


@pytest.mark.parametrize("key, value", [("max_deflection", 1e-4), ("max_leg_force", 900.0), ("min_frequency", 20.0)])
def test_box_refuses_load_limits_and_says_what_to_do(key, value):
    data = yaml.safe_load(SHIPPED.read_text())
    data["workspace"] = {"box": {"x": [-0.2, 0.2], "y": [-0.1, 0.15], "z": [1.0, 1.3]}}
    data["stiffness"] = {"leg": {"k": 2e7}}
    data["payload"] = {"mass": 100.0, "inertia": [5, 5, 8, 0, 0, 0]}
    data["constraints"] = {**data.get("constraints", {}), key: value}
    with pytest.raises(ProblemError) as err:
        casadi_pm.load_problem(data)
    assert err.value.path == f"constraints.{key}"
    text = str(err.value)
    assert "neither evaluates stiffness, payload or frequencies" in text
    assert "workspace: {grid: {x: [-0.2, 0.2, 5], y: [-0.1, 0.15, 5], z: [1, 1.3, 5]}}" in text
    assert "\n" not in text
