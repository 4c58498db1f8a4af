"""``accuracy.actuator_resolution`` of a family whose actuators are angles follows the
file's angle unit: a new user's 0.1 (a 0.1 deg encoder step in a degree file) was read
as 0.1 rad, and the report's error bound was 57x too large (trial 11, finding 1)."""

import math
from pathlib import Path

import pytest
import yaml

from casadi_pm import load_problem

PROBLEMS = Path(__file__).resolve().parents[2] / "problems"


def _with_resolution(tmp_path, name, resolution, angle=None):
    data = yaml.safe_load((PROBLEMS / f"{name}.yaml").read_text())
    data["accuracy"] = {"actuator_resolution": resolution}
    if angle is not None:
        data["units"] = {**(data.get("units") or {}), "angle": angle}
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return load_problem(path)


@pytest.mark.parametrize("name", ["rus_hexapod", "planar_3rrr"])
def test_a_degree_files_resolution_is_read_in_degrees(tmp_path, name):
    problem = _with_resolution(tmp_path, name, 0.1)
    assert problem.units.angle == "deg"
    assert problem.accuracy.actuator_resolution == pytest.approx(math.radians(0.1), rel=1e-15)


def test_a_length_actuators_resolution_is_not_turned(tmp_path):
    """The 3-PRS's actuators are sliders: its resolution is a length, whatever the angle unit."""
    problem = _with_resolution(tmp_path, "prs3", 0.001, angle="deg")
    assert problem.accuracy.actuator_resolution == 0.001
