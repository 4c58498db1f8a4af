"""A Pareto point's *feasible* verdict covers every constraint of the problem, max_deflection,
max_leg_force and min_frequency included (search/pareto_checks.py), against the single
solve's diagnostics (``analyze`` of the same design: results/diagnostics.py with the loads
and frequencies of results/loads.py), and pareto.md shows the load numbers per point with
units; the frequencies also against ``scipy.linalg.eigh`` of that design's K and M."""

from pathlib import Path

import numpy as np
import pytest
import yaml

import casadi_pm
from casadi_pm.search.pareto_checks import excess, point_checks, worst_violation
from casadi_pm.search.tasks import analyzer_for

SMALL = Path(__file__).resolve().parents[1] / "problems" / "pareto_small.yaml"


@pytest.fixture(autouse=True)
def no_compile(monkeypatch):
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")


def _loaded(tmp_path, **constraints):
    data = yaml.safe_load(SMALL.read_text())
    data["extends"] = str(SMALL.parent / data["extends"])
    data["stiffness"] = {"leg": {"E": 2.1e11, "area": 1.0e-4}}
    data["payload"] = {"mass": 50.0, "center_of_mass": [0.0, 0.0, 0.1], "inertia": [1, 1, 1.5, 0, 0, 0]}
    data.setdefault("constraints", {}).update(constraints)
    path = tmp_path / "problem.yaml"
    path.write_text(yaml.safe_dump(data))
    return casadi_pm.load_problem(path)


def test_the_point_checks_are_the_single_solves_diagnostics(tmp_path):
    """At the initial design, limits every pose breaks: the same violations (kind, pose, what)
    as analyze's diagnostics, the worst named, and the frequency, force and deflection as the
    analysis's loads section."""
    free = _loaded(tmp_path)
    ref = casadi_pm.analyze(free).loads["initial"]
    f1 = ref.first_frequency_hz
    force = float(np.max(np.abs(ref.leg_forces)))
    defl = float(np.max(np.abs(ref.deflection[:, :3])))
    # min_frequency 10 % above the lowest: only some poses break it; the force limit at half the worst
    problem = _loaded(tmp_path, min_frequency=1.1 * f1, max_leg_force=0.5 * force, max_deflection=2 * defl)
    result = casadi_pm.analyze(problem)
    expect = {(v.kind, v.pose, v.what) for v in result.diagnostics.initial_violations}
    assert {k for k, _, _ in expect} == {"min_frequency", "max_leg_force"}
    analyzer = analyzer_for(problem)
    p = np.asarray(problem.design_initial, float)
    checks = point_checks(problem, analyzer.kin, analyzer.analyze_design(p), p)
    assert {(v.kind, v.pose, v.what) for v in checks.violations} == expect
    assert checks.first_frequency_hz == pytest.approx(f1, rel=1e-9)
    assert checks.worst_leg_force == pytest.approx(force, rel=1e-9)
    assert checks.worst_deflection == pytest.approx(defl, rel=1e-9)
    # the worst: the force at half its limit is 100 % beyond, the frequency at most 10 % below
    worst = max(checks.violations, key=excess)
    assert worst.kind == "max_leg_force" and excess(worst) == pytest.approx(1.0, rel=1e-6)
    assert worst_violation(checks.violations).startswith("max_leg_force: ")


def test_a_front_under_a_frequency_bound_is_feasible_and_tabled(tmp_path):
    """3 points of precision / compliance with min_frequency just below the start's lowest:
    every point feasible by the re-checks, its first frequency at or above the bound by
    scipy.linalg.eigh of K and M at its design, and pareto.md's columns with units."""
    import scipy.linalg

    from casadi_pm.output.pareto_report import render_markdown
    from tests.oracles.test_stiffness import _virtual_work, modes

    free = _loaded(tmp_path)
    f_start = casadi_pm.analyze(free).loads["initial"].first_frequency_hz
    problem = _loaded(tmp_path, min_frequency=0.98 * f_start)
    res = casadi_pm.api.pareto(problem, "precision,compliance", 3)
    pts = res.pareto.points
    assert all(p.success for p in pts)
    # what tests/oracles/test_stiffness.py's NumPy virtual work reads (K and M do not depend on the load)
    data = {
        "units": {"length": "m"},
        "platform": {"point": [0, 0, 0]},
        "load": {"force": [0, 0, 0]},
        "stiffness": {"leg": {"E": 2.1e11, "area": 1.0e-4}},
        "payload": {"mass": 50.0, "center_of_mass": [0.0, 0.0, 0.1], "inertia": [1, 1, 1.5, 0, 0, 0]},
    }
    for p in pts:
        assert p.violations == [] and p.worst_violation is None
        design = {d.name: min(max(p.design[d.name], d.lower), d.upper) for d in problem.design}
        again = casadi_pm.analyze(problem.with_design(design))
        lowest = min(
            np.sqrt(scipy.linalg.eigh(k, m, eigvals_only=True)[0]) / (2 * np.pi)
            for k, m in (_virtual_work(data, mode)[2:] for mode in modes(again))
        )
        assert p.first_frequency_hz == pytest.approx(lowest, rel=1e-7)
        assert p.first_frequency_hz >= 0.98 * f_start * (1 - 1e-7)
    md = render_markdown(res.pareto, problem)
    assert "f1 [Hz]" in md and "worst static leg force [N]" in md and "worst deflection [m]" in md
    assert "min_frequency" in md and "max |d(X,Y,Z)/dq_i|" in md
    assert "worst dynamic leg force" not in md  # no timed trajectory here
