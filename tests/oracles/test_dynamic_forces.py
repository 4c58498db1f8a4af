"""``constraints.max_leg_force`` on a timed trajectory bounds the dynamic leg forces as NLP rows
(casadi_pm/precision/dynamics.py: the samples' wrenches on the poses; stiffness.py: the rows),
checked against the plain NumPy Newton-Euler and virtual work of tests/oracles/test_dynamics.py."""

import numpy as np
import pytest

import casadi_pm
from tests.oracles.test_dynamics import _manoeuvre, _modes, _numpy_newton_euler, _problem
from tests.support import solve


def _design(unit="m"):
    t, points, euler = _manoeuvre(21)
    data = _problem(points, euler, float(t[-1]), unit)
    s = {"m": 1.0, "mm": 1000.0}[unit]
    data["hexapod"]["layout"].update({"platform_radius": "r", "base_spacing": "sb"})
    data["design"] = {
        "r": {"initial": 0.5 * s, "lower": 0.3 * s, "upper": 0.7 * s},
        "sb": {"initial": 0.35, "lower": 0.15, "upper": 1.2},
    }
    data["stiffness"] = {"leg": {"k": 2e7}}
    data["objective"] = {"kind": "compliance"}
    return data


def _numpy_forces(data, result, tag):
    """(K, m) the NumPy Newton-Euler leg forces of every sample, fed the result's accelerations."""
    rec = result.dynamics[tag]
    return np.array(
        [
            _numpy_newton_euler(data, m, (rec.acceleration[k], rec.angular_velocity[k], rec.angular_acceleration[k]))[0]
            for k, m in enumerate(_modes(result, tag))
        ]
    )


def test_sample_wrenches_are_the_reported_ones():
    """The wrench each pose carries into the NLP (computed from the commanded samples) is
    the report's Newton-Euler wrench of the analysed poses, and J_t^T W - J^T load at the start is
    the NumPy Newton-Euler force of every sample (a limit far away: the poses carry wrenches
    only when the NLP bounds the dynamic forces)."""
    data = _design()
    data["constraints"] = {"max_leg_force": 1e5}
    from casadi_pm.precision.dynamics import with_sample_wrenches

    problem = casadi_pm.load_problem(data)
    result = casadi_pm.analyze(problem)
    rec = result.dynamics["initial"]
    carried = np.array([p.wrench for p in with_sample_wrenches(problem).poses])
    assert np.allclose(carried, rec.wrench, rtol=1e-9, atol=1e-9 * np.abs(rec.wrench).max())
    from casadi_pm.precision.stiffness import load_model

    ms = _modes(result)
    out = load_model(problem).batch(
        [m.jacobian for m in ms],
        [list(m.actuators.values()) for m in ms],
        [m.orientation for m in ms],
        [[m.euler.phi, m.euler.psi, m.euler.theta] for m in ms],
        carried,
    )
    ref = _numpy_forces(data, result, "initial")
    assert np.allclose(out.dynamic_leg_forces, ref, rtol=1e-9, atol=1e-9 * np.abs(ref).max())


@pytest.mark.parametrize("unit", ["m", "mm"])
def test_dynamic_leg_force_limit_binds_at_the_optimum(unit):
    """The compliance optimum along a 1.2 s manoeuvre needs 2505 N in its worst leg (static: 872
    N); with max_leg_force 4 % below that the optimum keeps every static and every dynamic force
    (NumPy Newton-Euler) within the limit and reaches it (within 1e-6), at a larger deflection;
    the same in millimetres (forces and moments of the wrenches scaled in the dimensionless NLP)."""
    data = _design(unit)
    free, _ = solve(casadi_pm.load_problem(data))
    assert free.solver.success
    worst_free = np.abs(_numpy_forces(data, free, "final")).max()
    static_free = np.abs(free.dynamics["final"].static_leg_forces).max()
    assert worst_free > 2 * static_free  # the dynamic force is what a limit can bind
    limit = 0.96 * float(worst_free)
    data["constraints"] = {"max_leg_force": limit}
    result, _ = solve(casadi_pm.load_problem(data))
    assert result.solver.success
    dynamic = np.abs(_numpy_forces(data, result, "final")).max()
    assert limit * (1 - 1e-6) <= dynamic <= limit * (1 + 1e-6)
    assert np.abs(result.dynamics["final"].static_leg_forces).max() <= limit
    assert not [v for v in result.diagnostics.final_violations if v.kind == "max_leg_force"]
    assert result.objective.final > free.objective.final * (1 + 1e-6)


def test_exchange_margin_is_the_larger_of_static_and_dynamic():
    """The exchange's slack of max_leg_force on a timed trajectory: 1 - max(|static|, |dynamic|) /
    limit per sample (NumPy)."""
    from casadi_pm.design.exchange import constraint_margins
    from casadi_pm.numeric.analysis import Analyzer
    from casadi_pm.precision.dynamics import with_sample_wrenches

    data = _design()
    data["constraints"] = {"max_leg_force": 2000.0}
    problem = with_sample_wrenches(casadi_pm.load_problem(data))  # as optimize_design gives it the exchange
    analyzer = Analyzer(problem)
    p = np.asarray(problem.design_initial, float)
    margins = constraint_margins(problem, analyzer, analyzer.analyze_design(p), p)
    result = casadi_pm.analyze(problem)
    static = np.abs(result.dynamics["initial"].static_leg_forces).max(axis=1)
    dynamic = np.abs(_numpy_forces(data, result, "initial")).max(axis=1)
    assert margins["max_leg_force"] == pytest.approx(1 - np.maximum(static, dynamic) / 2000.0, rel=1e-9)


def test_start_notice_counts_the_dynamic_violations():
    """The before-the-solve notice checks the dynamic forces too: a limit between the start's worst
    static and worst dynamic force is violated at the samples where NumPy Newton-Euler exceeds it."""
    from casadi_pm.numeric.analysis import Analyzer
    from casadi_pm.results.start_check import start_violations

    data = _design()
    probe = casadi_pm.analyze(casadi_pm.load_problem(data))
    static = np.abs(probe.dynamics["initial"].static_leg_forces).max()
    dynamic = _numpy_forces(data, probe, "initial")
    limit = float((static + np.abs(dynamic).max()) / 2)
    data["constraints"] = {"max_leg_force": limit}
    problem = casadi_pm.load_problem(data)
    analyzer = Analyzer(problem)
    p = np.asarray(problem.design_initial, float)
    found = start_violations(problem, analyzer, analyzer.analyze_design(p), p)
    poses = sorted({v.pose for v in found if v.kind == "max_leg_force"})
    assert poses and poses == [k + 1 for k in np.nonzero(np.abs(dynamic).max(axis=1) > limit)[0]]
