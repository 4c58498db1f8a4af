"""The homotopy behind the DH front end: the paper's five-loop model (section 2.1) is
recognised as six distance legs, its modes come from the 40-path homotopy mapped back to
the 30 joint angles, and they are exactly the modes a 1500-start multi-start finds."""

from pathlib import Path

import numpy as np
import pytest
import yaml

import casadi_pm
from casadi_pm.model import build_model
from casadi_pm.numeric.distance_legs import DistanceLegs
from support import paper_centres

TESTS = Path(__file__).resolve().parents[1]
PAPER = TESTS.parent / "problems" / "paper_example.yaml"


@pytest.mark.parametrize("design", [None, (0.2, -0.5, 1.2)])
def test_paper_legs_are_detected_with_their_centres(paper_problem, paper_analyzer, design):
    p = np.asarray(design or paper_problem.design_initial, float)
    geo, why = paper_analyzer.distance_legs.geometry(p)
    assert geo is not None, why
    base, plat = paper_centres(*p)
    assert np.allclose(geo.base, base, atol=1e-12)
    assert np.allclose(geo.platform, plat, atol=1e-12)
    q = np.asarray(paper_problem.poses[0].q)
    assert np.allclose(paper_analyzer.distance_legs.lengths(geo, q, p), np.abs(q), atol=1e-12)  # |s| of the prismatic


def test_a_leg_that_is_not_a_distance_constraint_is_refused():
    """An offset a = 0.05 on A_11 moves leg 1's base centre with theta_11 (an R-S-like leg)."""
    data = yaml.safe_load(PAPER.read_text())
    data["matrices"]["A_11"]["a"] = 0.05
    problem = casadi_pm.load_problem(data)
    geo, why = DistanceLegs(problem, build_model(problem)).geometry(problem.design_initial)
    assert geo is None and "base joint centre of leg 1" in why
    tiny = casadi_pm.load_problem(TESTS / "tiny_valid.yaml")
    geo, why = DistanceLegs(tiny, build_model(tiny)).geometry(tiny.design_initial)
    assert geo is None and "6 legs" in why


def pose_key(an, conf, p):
    point, rot = an.kin.pose(conf.theta, conf.q, p)[:2]
    return np.concatenate([point, rot.ravel()])


def test_dh_homotopy_modes_equal_the_multistart_modes(paper_problem, paper_analyzer):
    an = paper_analyzer
    p = np.asarray(paper_problem.design_initial)
    q = np.asarray(paper_problem.poses[0].q)
    modes, stats = an.enumerate_modes(q, p, seed=1)
    assert stats["method"] == "homotopy" and stats["certified"] is True
    assert (stats["complex"], stats["real"], stats["infinity"], stats["failed_paths"]) == (40, 6, 0, 0)
    assert stats["no_polish"] == 0 and stats["singular"] == 0
    for conf in modes:  # each mode is a configuration of the 30-joint model, checked on its own closure
        assert conf.theta.shape == (30,) and np.array_equal(conf.q, q)
        assert conf.residual < 1e-10 and conf.loop_error < 1e-10
    reference, _ = an.kin.enumerate_modes(q, p, starts=1500, seed=11)  # the independent path
    assert len(reference) == len(modes) == 6
    found = [pose_key(an, c, p) for c in modes]
    for conf in reference:
        key = pose_key(an, conf, p)
        assert sum(np.max(np.abs(key - f)) < 1e-8 for f in found) == 1


# The paper's reported optimum (section 4: a_1,12 = 0.0547014, alpha_16 = -0.722398,
# alpha_1,12 = 0.804420, its own literals); results/paper_example.md states that it does not
# assemble at the paper's q under our reading.  Asserted here by two paths.
PAPER_REPORTED_OPTIMUM = (0.0547014, -0.722398, 0.804420)


def test_the_papers_reported_optimum_does_not_assemble(paper_problem, paper_analyzer):
    from oracles.test_homotopy import multistart_real_solutions  # the NumPy multi-start, no casadi_pm

    p = np.asarray(PAPER_REPORTED_OPTIMUM)
    q = np.asarray(paper_problem.poses[0].q)
    modes, stats = paper_analyzer.enumerate_modes(q, p, seed=1)
    assert stats["method"] == "homotopy" and stats["certified"] is True
    assert (stats["complex"], stats["real"], len(modes)) == (40, 0, 0)
    base, plat = paper_centres(*p)  # the leg centres by the independent NumPy geometry
    assert multistart_real_solutions(base, plat, np.abs(q), n_starts=1000, seed=3) == []
    # the same multi-start is not blind: at the paper's initial design it finds the six modes
    base0, plat0 = paper_centres(*paper_problem.design_initial)
    assert len(multistart_real_solutions(base0, plat0, np.abs(q), n_starts=1000, seed=3)) == 6
