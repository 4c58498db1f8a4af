"""The design NLP's derivatives assembled from one pose block, against CasADi's own
symbolic derivatives of the whole mapped NLP, and the iterates of every path."""

import dataclasses
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from casadi_pm.codegen import cache, evaluation
from casadi_pm.codegen.cache import find_compiler
from casadi_pm.design import nlp as nlp_module
from casadi_pm.design import pose_block
from casadi_pm.memo import Memo
from casadi_pm.numeric.analysis import Analyzer
from casadi_pm.spec import load_problem

ROOT = Path(__file__).resolve().parents[2]
N_POSES = 6  # above EXPAND_MAX_POSES: the assembled path


@pytest.fixture(scope="module")
def workspace6():
    """The shipped workspace problem cut to its first six poses, analysed once."""
    full = load_problem(ROOT / "problems" / "hexapod_workspace.yaml")
    problem = dataclasses.replace(full, poses=full.poses[:N_POSES])
    an = Analyzer(problem)
    p0 = np.asarray(problem.design_initial)
    confs = [pa.configuration for pa in an.analyze_design(p0)]
    sens = [an.kin.sensitivity(c.theta, c.q, p0) for c in confs]
    return problem, an, p0, confs, sens


def make_nlp(workspace6, codegen):
    problem, an, p0, confs, sens = workspace6
    nlp = nlp_module.DesignNLP(problem, an.functions, codegen=codegen)
    return nlp, nlp.pack(p0, confs, sens)


def test_assembled_derivatives_equal_casadi_symbolic(workspace6):
    nlp, x0 = make_nlp(workspace6, codegen=False)
    assert nlp.assembled and nlp.K > evaluation.EXPAND_MAX_POSES
    # CasADi's own derivatives of the same mapped constraints (SX block, differentiated whole)
    jac_ref = ca.Function("jac_ref", [nlp.x], [ca.jacobian(nlp.g, nlp.x)]).expand()
    lam = ca.MX.sym("lam", nlp.g.numel())
    hess_ref = ca.Function(
        "hess_ref", [nlp.x, lam], [ca.triu(ca.hessian(nlp.t + ca.dot(lam, nlp.g), nlp.x)[0])]
    ).expand()
    rng = np.random.default_rng(7)
    for _ in range(3):
        x = x0 + rng.normal(0, 1e-2, x0.size)
        lam_g = rng.normal(0, 1, nlp.g.numel())
        j_ours, j_ref = nlp.jac_g(x, np.zeros(0))[1], jac_ref(x)
        h_ours, h_ref = nlp.hess_lag(x, np.zeros(0), 1.0, lam_g), hess_ref(x, lam_g)
        for ours, ref in ((j_ours, j_ref), (h_ours, h_ref)):
            assert ours.shape == ref.shape
            # every structural nonzero of CasADi's is one of ours; ours add no numerical nonzero
            assert ref.sparsity().is_subset(ours.sparsity())
            assert np.allclose(np.asarray(ca.densify(ours)), np.asarray(ca.densify(ref)), rtol=1e-12, atol=1e-12)
    # and the pattern is the block-arrow one: no coupling between two poses' own variables
    sp = nlp.jac_g.sparsity_out(1)
    rows, cols = (np.asarray(v) for v in sp.get_triplet())
    nd, nz, ng = nlp.nd, nlp.nz, nlp.block.ng
    own = (cols >= nd) & (cols < nd + nlp.K * nz)
    assert np.all((rows[own] // ng) == ((cols[own] - nd) // nz))


def test_assembled_and_expanded_paths_give_the_same_iterates(workspace6, monkeypatch):
    nlp, x0 = make_nlp(workspace6, codegen=False)
    assembled = nlp.solve(x0, quiet=True)
    monkeypatch.setattr(evaluation, "EXPAND_MAX_POSES", N_POSES)
    expanded_nlp, _ = make_nlp(workspace6, codegen=False)
    assert not expanded_nlp.assembled
    expanded = expanded_nlp.solve(x0, quiet=True)
    assert assembled.success and expanded.success
    assert assembled.iterations == expanded.iterations
    assert np.allclose(assembled.history["obj"], expanded.history["obj"], rtol=1e-9, atol=1e-12)
    assert np.allclose(assembled.x, expanded.x, atol=1e-9)
    assert assembled.kkt_stationarity < 1e-8


@pytest.mark.skipif(find_compiler() is None, reason="no C compiler on this machine")
def test_compiled_and_vm_blocks_give_the_same_iterates(workspace6):
    vm_nlp, x0 = make_nlp(workspace6, codegen=False)
    c_nlp, _ = make_nlp(workspace6, codegen=True)
    assert c_nlp.backend.startswith("generated C") and vm_nlp.backend.startswith("CasADi virtual machine")
    a, b = c_nlp.solve(x0, quiet=True), vm_nlp.solve(x0, quiet=True)
    assert a.iterations == b.iterations and a.status == b.status
    assert np.allclose(a.history["obj"], b.history["obj"], rtol=1e-10, atol=1e-12)
    assert np.allclose(a.x, b.x, atol=1e-10)


@pytest.mark.skipif(find_compiler() is None, reason="no C compiler on this machine")
def test_a_warm_build_differentiates_nothing(workspace6, monkeypatch):
    """Once the pose block's library is cached, building the NLP again finds it by the
    block's constraints: its Jacobian and Hessian are never built symbolically."""
    first, x0 = make_nlp(workspace6, codegen=True)
    assert first.backend.startswith("generated C")

    def refuse(self):
        raise AssertionError("the pose block was differentiated although its library is cached")

    monkeypatch.setattr(pose_block.PoseBlock, "jacobian", property(refuse))
    monkeypatch.setattr(pose_block.PoseBlock, "hessian", property(refuse))
    monkeypatch.setattr(cache, "_memo", Memo("compiled_library", 64, "test"))  # a later run: found on disk
    monkeypatch.setattr(pose_block, "_SHARED", Memo("pose_block", 8, "test"))  # ... its pose block built again
    again, _ = make_nlp(workspace6, codegen=True)
    assert again.backend == first.backend
    assert np.array_equal(
        np.asarray(again.jac_g(x0, np.zeros(0))[1].nonzeros()), first.jac_g(x0, np.zeros(0))[1].nonzeros()
    )
