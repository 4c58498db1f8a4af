"""``objective: {kind: dynamic_force}`` minimises the largest |leg force| of the inverse dynamics
along a timed trajectory (casadi_pm/design/objectives.py; precision/dynamics.py), checked against
the plain NumPy Newton-Euler and virtual work of tests/oracles/test_dynamics.py."""

import numpy as np
import pytest

import casadi_pm
from casadi_pm.errors import ProblemError
from tests.oracles.test_dynamic_forces import _design, _numpy_forces
from tests.support import solve


def _dynamic(unit="m"):
    data = _design(unit)
    data["objective"] = {"kind": "dynamic_force"}
    return data


def test_initial_value_is_the_numpy_newton_euler_maximum():
    """At the initial design the objective is max |f| over every sample and leg of the NumPy
    Newton-Euler + virtual-work forces, and each pose's value is its own sample's max |f|."""
    data = _dynamic()
    result = casadi_pm.analyze(casadi_pm.load_problem(data))
    ref = np.abs(_numpy_forces(data, result, "initial"))
    assert result.objective.initial == pytest.approx(ref.max(), rel=1e-9)
    per_pose = [p.initial.selected.objective for p in result.poses]
    assert per_pose == pytest.approx(ref.max(axis=1), rel=1e-9)
    static = np.abs(result.dynamics["initial"].static_leg_forces).max()
    assert ref.max() > 1.5 * static  # the dynamic force, not the static one, is minimised


def test_optimum_lowers_the_dynamic_force_in_m_and_mm():
    """The optimum lowers the worst dynamic leg force; its reported value is the NumPy
    recomputation at the final design, and metres and millimetres reach the same optimum."""
    finals = {}
    for unit in ("m", "mm"):
        data = _dynamic(unit)
        result, _ = solve(casadi_pm.load_problem(data))
        assert result.solver.success
        ref0 = np.abs(_numpy_forces(data, result, "initial")).max()
        ref = np.abs(_numpy_forces(data, result, "final")).max()
        assert result.objective.final == pytest.approx(ref, rel=1e-9)
        assert result.objective.final_epigraph_t == pytest.approx(ref, rel=1e-6)
        assert ref < 0.97 * ref0
        finals[unit] = (ref, result.design.final["r"] / {"m": 1.0, "mm": 1000.0}[unit], result.design.final["sb"])
    assert finals["mm"] == pytest.approx(finals["m"], rel=1e-5)


@pytest.mark.parametrize("drop", ["duration", "payload"])
def test_needs_a_timed_trajectory_and_a_payload(drop):
    data = _dynamic()
    if drop == "duration":
        del data["workspace"]["trajectory"]["duration"]
    else:
        del data["payload"]
    with pytest.raises(ProblemError, match=r"objective\.kind: dynamic_force"):
        casadi_pm.load_problem(data)


def test_leg_masses_in_mm():
    """With leg masses (their share rides on each pose as its motion, scaled in the dimensionless
    NLP): the objective at both designs is the report's worst dynamic force (the dynamics section's
    own path from the analysed accelerations), the optimum lowers it, and the NumPy payload +
    midpoint model agrees with the final forces to the differences' O(h^2) at the interior samples."""
    from tests.oracles.test_leg_masses import LEG_MASS, _numpy_leg_forces

    data = _dynamic("mm")
    data["payload"] = {**data["payload"], "leg_mass": LEG_MASS}
    result, _ = solve(casadi_pm.load_problem(data))
    assert result.solver.success
    for tag, value in (("initial", result.objective.initial), ("final", result.objective.final)):
        assert value == pytest.approx(np.abs(result.dynamics[tag].leg_forces).max(), rel=1e-9)
    assert result.objective.final < 0.97 * result.objective.initial
    ref = _numpy_forces(data, result, "final")[1:-1] + _numpy_leg_forces(data, result, "final")
    assert np.abs(result.dynamics["final"].leg_forces[1:-1] - ref).max() < 1e-2 * result.objective.final
