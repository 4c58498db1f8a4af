"""Front end: a problem written as closed loops of DH matrices -> :class:`KinematicModel`."""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..spec.expr import resolve_all
from ..spec.magnitudes import dh_chain_size
from . import dh, screw_jacobian
from .geometric_errors import DH_FIELDS, ErrorSymbols, error_names
from .kinematic_model import ROW_NAMES, KinematicModel, loop_residual


def build(problem, with_errors: bool = False) -> KinematicModel:
    """The model; ``with_errors`` appends the geometric deviations to ``p``
    (:mod:`.geometric_errors`): an additive offset on each DH parameter of each matrix."""
    mech = problem.mechanism
    theta = ca.SX.sym("theta", len(mech.joints))
    q = ca.SX.sym("q", len(mech.actuators))
    p = ca.SX.sym("p", len(problem.design))
    env = {}
    env.update({n: theta[i] for i, n in enumerate(mech.joints)})
    env.update({n: q[i] for i, n in enumerate(mech.actuators)})
    env.update({n: p[i] for i, n in enumerate(problem.design_names)})
    resolve_all(problem.parameters, env)
    err = ErrorSymbols(error_names(problem), with_errors)

    compact, field_jacobians = {}, {}
    unknowns = ca.vertcat(theta, q)
    for name, m in mech.matrices.items():
        fields = [getattr(m, f).build(env) + err.get(f"{name}.{f}") for f in DH_FIELDS]
        compact[name] = dh.dh_compact(*fields)
        field_jacobians[name] = ca.jacobian(ca.vertcat(*fields), unknowns)

    residuals, products, chains = [], [], []
    for loop in mech.loops:
        c, twists = screw_jacobian.loop_twists([compact[m] for m in loop])  # the chain_compact product
        chains.append((loop, (c, twists)))
        residuals.append(loop_residual(c))
        products.append(dh.to_full(c))
    # dF/d(theta, q) by screw theory from the chain's partial products (see screw_jacobian)
    f_unknowns = screw_jacobian.closure_jacobian(chains, field_jacobians, unknowns.numel())
    # a declared loop (equations: planar | spherical | all) keeps its rows; a bare list keeps
    # all six, which frontends.check_closure_rank may reduce to the independent ones
    kinds = mech.loop_equations or ("auto",) * len(mech.loops)
    keep, labels, droppable = [], [], []
    for i, kind in enumerate(kinds):
        for r in range(6) if kind == "auto" else kind:
            keep.append(6 * i + r)
            labels.append(f"loop {i + 1} {ROW_NAMES[r]}")
            droppable.append(kind == "auto")
    closure = ca.vertcat(*residuals)
    if len(keep) < closure.numel():  # all six of every loop: the graph as it was
        closure, f_unknowns = closure[keep], f_unknowns[keep, :]

    def frame(fp):
        return dh.chain_compact([compact[m] for m in mech.loops[fp.loop][: fp.index]])

    pf = frame(mech.platform_frame)
    rot = pf[:, 1:4]
    point = pf[:, 0] + ca.mtimes(rot, ca.DM(problem.platform.point) + err.vector("platform_point"))
    base = ca.vertcat(*(frame(leg.base)[:, 0].T for leg in mech.legs))
    plat = ca.vertcat(*(frame(leg.platform)[:, 0].T for leg in mech.legs))

    # passive prismatic joints (in an s field) are not angles: sample them over the chain's size
    in_s = {n for m in mech.matrices.values() for n in m.s.names}
    periodic = tuple(n not in in_s for n in mech.joints)
    size = _chain_size(problem)
    ranges = tuple((-np.pi, np.pi) if per else (-size, size) for per in periodic)
    p_ext, names = err.extended(p, problem.design_names)
    return KinematicModel(
        name=problem.name,
        unknown_names=mech.joints,
        actuator_names=mech.actuators,
        design_names=names,
        theta=theta,
        q=q,
        p=p_ext,
        closure=closure,
        closure_jacobian=(f_unknowns[:, : theta.numel()], f_unknowns[:, theta.numel() :]),
        loop_products=tuple(products),
        platform_point=point,
        platform_rotation=rot,
        base_centres=base,
        platform_centres=plat,
        euler=problem.platform.euler,
        sample_ranges=ranges,
        periodic=periodic,
        closure_labels=tuple(labels),
        droppable=tuple(droppable),
    )


def _chain_size(problem) -> float:
    """Sum of |s| + |a| over all matrices at the initial design and the largest |q|
    (:func:`casadi_pm.spec.magnitudes.dh_chain_size`, which also sizes the tolerances)."""
    return dh_chain_size(problem)
