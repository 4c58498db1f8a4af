"""Regression against the paper's example (section 4) under the documented reading.

The pins are ours, not the paper's: results/paper_example.md explains why the paper's
0.9645 -> 0.838561 (a = 0.0547014, alpha_16 = -0.722398, alpha_1,12 = 0.804420) is not
reproduced (the paper's optimum does not assemble under our reading).  They were
measured on casadi_pm 0.1 and checked independently: the objective by the NumPy
leg-vector Jacobian (oracles/test_optimize.py), the mode count by 2000 starts.
"""

import numpy as np
import paper_pins
import pytest

# Six real assembly modes at the paper's q and initial design: platform point P of each
# and max |dP/dq| (casadi_pm 0.1, 300 starts, seed 1; the same six with 2000 starts).
PAPER_MODES = [
    ((-2.1520, -0.2742, -0.0109), 2.294555),
    ((1.9775, -0.2652, 0.1136), 2.589521),
    ((1.9892, -0.5303, 0.2331), 1.627735),
    ((2.1338, -0.3590, -0.4141), 2.025154),
    ((-2.3146, -0.2051, -0.0953), 1.475673),
    ((2.2871, -0.1457, -0.0740), 1.381465),
]


def test_six_assembly_modes_at_the_paper_pose(paper_initial, paper_analyzer):
    p, poses = paper_initial
    kin = paper_analyzer.kin
    found = []
    for conf in poses[0].modes:
        point = kin.pose(conf.theta, conf.q, p)[0]
        found.append((point, float(np.max(np.abs(kin.jacobian(conf.theta, conf.q, p)[:3])))))
    assert len(found) == paper_pins.N_MODES
    for point, objective in PAPER_MODES:
        match = [f for f in found if np.max(np.abs(f[0] - point)) < 1e-4]
        assert len(match) == 1, point
        assert match[0][1] == pytest.approx(objective, abs=1e-6)
    selected = poses[0].configuration  # the best-conditioned mode (the documented rule)
    assert np.allclose(kin.pose(selected.theta, selected.q, p)[0], PAPER_MODES[5][0], atol=1e-4)


def test_paper_regression_numbers(paper_run):
    _, result, outcome = paper_run
    assert result.converged and outcome.solution.success
    assert result.objective.initial == pytest.approx(paper_pins.INITIAL_OBJECTIVE, abs=1e-8)
    assert result.objective.final == pytest.approx(paper_pins.FINAL_OBJECTIVE, abs=1e-8)
    fin = result.design.final
    assert fin["a_1_12"] == pytest.approx(paper_pins.FINAL_DESIGN["a_1_12"], abs=1e-6)
    for bound in ("alpha_16", "alpha_1_12"):
        assert fin[bound] == pytest.approx(paper_pins.FINAL_DESIGN[bound], abs=1e-7)
