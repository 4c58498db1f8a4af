"""A model whose closure Jacobian has no usable loop structure (block_solve picks the dense
QR solve, which has no SX form) still builds every hot Function: flattening leaves such a
Function as calls.  Found by review: the flattening expanded it unconditionally."""

import casadi as ca
import numpy as np

from casadi_pm.model.frontends import build_model
from casadi_pm.model.functions import HOT, ModelFunctions
from casadi_pm.spec.load import problem_from_dict


def _dense_problem():
    """Three loops sharing twelve joints (more shared joints than the structured solve takes)."""
    rng = np.random.default_rng(1)
    shared, n_loops, own = 12, 3, 2
    joints = [f"s{i}" for i in range(shared)] + [f"o{k}_{j}" for k in range(n_loops) for j in range(own)]
    mats, loops = {}, []
    for k in range(n_loops):
        names = []
        for i in rng.permutation(shared):
            a, alpha = round(float(rng.uniform(0.2, 1)), 3), round(float(rng.uniform(-1.5, 1.5)), 3)
            mats[f"S{k}_{i}"] = {"theta": f"s{i}", "a": a, "alpha": alpha}
            names.append(f"S{k}_{i}")
        for j in range(own):
            mats[f"O{k}{j}"] = {"theta": f"o{k}_{j}", "s": round(float(rng.uniform(0.2, 1)), 3), "alpha": 0.7}
            names.append(f"O{k}{j}")
        loops.append(names)
    mats["Q"] = {"s": "q1", "alpha": 0.3}
    loops[0].insert(3, "Q")
    return problem_from_dict(
        {
            "design": {"d1": {"initial": 0.3, "lower": 0.1, "upper": 1.0}},
            "joints": joints,
            "actuators": ["q1"],
            "matrices": mats,
            "loops": loops,
            "platform": {"frame": {"loop": 1, "after": "S0_1"}},
            "legs": [{"base": {"loop": 1, "after": "S0_0"}, "platform": {"loop": 1, "after": "S0_1"}}],
            "poses": [{"q": [1.0]}],
        }
    )


def test_dense_closure_structure_builds_every_hot_function():
    model = build_model(_dense_problem())
    fns = ModelFunctions(model)
    assert fns.closure_structure.kind == "dense"
    hot = {f.name(): f for f in fns.hot()}
    assert set(hot) == set(HOT)
    # dtheta/dq of the platform Jacobian against a NumPy solve of the closure's own Jacobians
    rng = np.random.default_rng(2)
    th, q, p = rng.uniform(-1, 1, model.n_unknowns), np.array([1.0]), np.array([0.3])
    parts = ca.Function(
        "parts",
        [model.theta, model.q, model.p],
        [ca.jacobian(model.closure, model.theta), ca.jacobian(model.closure, model.q)],
    )
    f_th, f_q = (np.asarray(v) for v in parts(th, q, p))
    dth = np.asarray(hot["platform_jacobian"](th, q, p)[1])
    assert np.allclose(dth, -np.linalg.solve(f_th, f_q), rtol=1e-9, atol=1e-12)
