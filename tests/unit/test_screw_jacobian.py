"""The closure Jacobian by screw theory (model/screw_jacobian.py) against CasADi's own
differentiation of the chain, an independent path: values, sparsity and size."""

from pathlib import Path

import casadi as ca
import numpy as np

from casadi_pm.model import dh, screw_jacobian
from casadi_pm.model.frontends import build_model
from casadi_pm.model.kinematic_model import loop_residual
from casadi_pm.spec import load_problem

ROOT = Path(__file__).resolve().parents[2]


def _relative(a, b):
    a, b = np.array(ca.DM(a)), np.array(ca.DM(b))
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def test_every_field_kind_against_casadi_differentiation():
    """Two loops whose theta, s, a and alpha fields are nonlinear in the variables (the
    front end only puts joints in theta and s; the twists of a and alpha are checked here)."""
    v = ca.SX.sym("v", 5)
    rng = np.random.default_rng(3)
    fields, loops = {}, []
    for k in range(2):
        names = []
        for i in range(7):
            c = rng.uniform(-1, 1, 4)
            j = rng.integers(0, 5, 4)
            name = f"A{k}{i}"
            fields[name] = [
                c[0] + v[j[0]] + 0.3 * v[j[1]] ** 2,  # theta
                c[1] * ca.sin(v[j[1]]),  # s
                c[2] + v[j[2]] * v[j[3]],  # a
                c[3] + 0.7 * v[j[3]],  # alpha
            ]
            names.append(name)
        loops.append(names)
    compact = {n: dh.dh_compact(*f) for n, f in fields.items()}
    chains, residuals = [], []
    for names in loops:
        end, twists = screw_jacobian.loop_twists([compact[n] for n in names])
        chains.append((names, (end, twists)))
        residuals.append(loop_residual(end))
    d_fields = {n: ca.jacobian(ca.vertcat(*f), v) for n, f in fields.items()}
    screw = screw_jacobian.closure_jacobian(chains, d_fields, 5)
    ad = ca.jacobian(ca.vertcat(*residuals), v)
    f = ca.Function("f", [v], [screw, ad])
    for _ in range(10):
        a, b = f(rng.uniform(-1, 1, 5))
        assert _relative(a, b) < 1e-12


def _paper_model(with_errors):
    return build_model(load_problem(ROOT / "problems" / "paper_example.yaml"), with_errors=with_errors)


def test_paper_model_closure_jacobian_equals_casadi_differentiation():
    for with_errors in (False, True):
        m = _paper_model(with_errors)
        f_theta, f_q = m.closure_jacobian
        ad_theta, ad_q = ca.jacobian(m.closure, m.theta), ca.jacobian(m.closure, m.q)
        # every entry CasADi finds is one here (a few more may be structurally present and
        # numerically zero: sums of products that cancel at every value)
        for mine, theirs in ((f_theta, ad_theta), (f_q, ad_q)):
            rows, cols = theirs.sparsity().get_triplet()
            assert all(mine.sparsity().has_nz(r, c) for r, c in zip(rows, cols))
        fn = ca.Function("f", [m.theta, m.q, m.p], [f_theta, f_q, ad_theta, ad_q])
        rng = np.random.default_rng(int(with_errors))
        for _ in range(10):
            th = rng.uniform(-np.pi, np.pi, m.theta.numel())
            q = rng.uniform(-1, 1, m.q.numel())
            p = rng.uniform(-0.5, 0.5, m.p.numel())
            a_th, a_q, b_th, b_q = fn(th, q, p)
            assert _relative(a_th, b_th) < 1e-11
            assert _relative(a_q, b_q) < 1e-11


def test_paper_newton_evaluation_is_smaller_than_differentiating_the_chain():
    """What the screw form is for: F and dF/dtheta of the paper's 5 loops in 3.8k SX
    instructions against 12.8k by ca.jacobian (measured when it was introduced)."""
    m = _paper_model(False)
    screw = ca.Function("screw", [m.theta, m.q, m.p], [m.closure, m.closure_jacobian[0]])
    ad = ca.Function("ad", [m.theta, m.q, m.p], [m.closure, ca.jacobian(m.closure, m.theta)])
    assert screw.n_instructions() < 0.5 * ad.n_instructions()
