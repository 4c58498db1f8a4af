"""The objective axis of search.png / pareto.md names the unit the value is in: a rotary
actuator's derivative is per radian whatever the file's angle unit (the kinematics take
radians).  A new user's 3-RRR in degrees read "[mm/deg]" over values in mm/rad (trial 11)."""

from pathlib import Path

from casadi_pm import load_problem
from casadi_pm.search.aggregate import objective_label

PROBLEMS = Path(__file__).resolve().parents[2] / "problems"


def test_rotary_actuators_in_a_degree_file_are_per_radian():
    problem = load_problem(PROBLEMS / "planar_3rrr.yaml")
    assert problem.units.angle == "deg" and problem.units.length == "mm"
    assert objective_label(problem) == "objective: max |dX/dq| [mm/rad]"


def test_sliders_are_per_length():
    assert objective_label(load_problem(PROBLEMS / "prs3.yaml")) == "objective: max |dX/dq| [mm/mm]"
