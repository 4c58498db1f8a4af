"""The epigraph's barrier does not lift t (DesignNLP.mu_init).

With IPOPT's default first barrier parameter mu = 0.1, the 2 N epigraph rows
t -+ e_j >= 0 hold t near max|e| + 2 N mu on the central path: an orientation workspace
of 27 poses (N = 486 entries) lifted t from 1.10 to about 97 before mu fell, 729 poses to
2557 (80 iterations and a wandering solve).  The rule starts mu at a tenth of t0 / (2 N):
the iterates' t stays near the start's and the optimum is the same."""

import itertools

import numpy as np
import yaml

import casadi_pm
from casadi_pm.spec import problem_from_dict


def _orientation_problem():
    with open("problems/hexapod_workspace.yaml") as fh:
        data = yaml.safe_load(fh)
    ors = [[a, b, 0] for a, b in itertools.product([-0.15, 0, 0.15], repeat=2)] + [[0, 0, 0.15], [0, 0, -0.15]]
    data["workspace"] = {"grid": {"x": [0, 0, 1], "y": [0, 0, 1], "z": [1.15, 1.15, 1]}, "orientations": ors}
    for key in ("joint_cones", "leg_clearance"):
        data["constraints"].pop(key, None)
    data["name"] = "orientations_11"
    return problem_from_dict(data)


def test_epigraph_t_stays_near_the_start_and_converges():
    problem = _orientation_problem()
    result = casadi_pm.optimize(problem, quiet=True, plots=False)
    assert result.converged, result.solver.status
    t = np.asarray(result.solver.history["obj"])
    t0 = t[0]
    # default mu: t rises to about 0.1 * 2 * 11 poses * 18 entries = 40 (the old code: 39.8, from t0 = 1.02)
    assert t.max() <= 1.5 * t0, (t0, t.max())
    assert result.objective.final < result.objective.initial
    assert result.solver.iterations <= 40
