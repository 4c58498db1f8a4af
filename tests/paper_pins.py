"""The one pin of the paper's example (section 4) under our reading; every test that
checks these numbers reads them from here.

They are ours, not the paper's (results/paper_example.md says why the paper's
0.9645 -> 0.838561 is not reproduced): measured on casadi_pm 0.1 and checked by
independent paths: the objective by the NumPy leg-vector Jacobian
(tests/oracles/test_optimize.py), the six modes by the 40-path homotopy and a
NumPy multi-start (tests/oracles/test_homotopy_dh.py), the optimum's KKT conditions
from IPOPT's multipliers (tests/oracles/test_optimize.py).
"""

import numpy as np

INITIAL_OBJECTIVE = 1.381465308  # max |dP/dq| of mode 5, the selected one, at the initial design
FINAL_OBJECTIVE = 1.203152575  # the local optimum from the paper's start
N_MODES = 6  # real assembly modes at the paper's q and initial design (of 40 complex)
FINAL_DESIGN = {
    "a_1_12": 0.1764076,
    "alpha_16": -np.pi / 12,  # at its bound
    "alpha_1_12": 2 * np.pi / 3 - np.pi / 12,  # at its bound
}
