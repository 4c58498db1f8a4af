"""The closure Jacobian of DH loops by screw theory, instead of differentiating the chain.

A loop's product ``P = A_1 ... A_m`` moves, when one DH parameter of ``A_i`` changes, by
a twist whose axis is read off the partial products ``P_{i-1} = A_1 ... A_{i-1}`` and
``P_i`` (``A = Rot_z(theta) Trans_z(s) Trans_x(a) Rot_x(alpha)``, :mod:`.dh`):

* theta_i: a rotation about z_{i-1} (the third column of R_{i-1}) through t_{i-1};
* s_i:     a translation along z_{i-1};
* a_i:     a translation along x_i (the first column of R_i);
* alpha_i: a rotation about x_i through t_i.

A rotation about the unit axis u through o moves the loop's end by dt = u x (t - o),
dR = [u]x R; a translation along u by dt = u.  The closure rows of the loop are
``(t, g(R))`` (:func:`~.kinematic_model.loop_residual`, g the Gibbs vector), so their
derivative along a twist is ``(dt, M(R) u)`` with the 3x3 ``M = dg(exp([w]x) R)/dw`` at
w = 0, built once per loop.  Each column then costs a cross product and a 3x3 product:
differentiating the chain repeats the chain's products for every joint (the paper's F
and 30 x 30 dF/dtheta: 12.8k SX instructions by ``ca.jacobian``, 3.8k this way).  The
chain rule through the fields (``theta = q_1 + pi/2``, ``a = 2 * r``) is applied with the
fields' own Jacobian.
"""

from __future__ import annotations

import casadi as ca

from . import dh


def _cross(u, v):
    return ca.vertcat(u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])


def _skew(w):
    return ca.vertcat(
        ca.horzcat(0, -w[2], w[1]),
        ca.horzcat(w[2], 0, -w[0]),
        ca.horzcat(-w[1], w[0], 0),
    )


def gibbs_rate(rot):
    """M(R): d g(exp([w]x) R) / dw at w = 0 (3 x 3), g the Gibbs vector."""
    w = ca.SX.sym("w", 3)
    d_rot = ca.mtimes(_skew(w), rot)
    vee = ca.vertcat(d_rot[2, 1] - d_rot[1, 2], d_rot[0, 2] - d_rot[2, 0], d_rot[1, 0] - d_rot[0, 1])
    denom = 1 + rot[0, 0] + rot[1, 1] + rot[2, 2]
    numer = ca.vertcat(rot[2, 1] - rot[1, 2], rot[0, 2] - rot[2, 0], rot[1, 0] - rot[0, 1])
    trace = d_rot[0, 0] + d_rot[1, 1] + d_rot[2, 2]
    dg = 2 * vee / denom - 2 * numer * trace / denom**2  # linear in w: its Jacobian has no w left
    return ca.jacobian(dg, w)


def loop_twists(compacts):
    """(end product, twists) of one loop: the product of its compact 3x4 matrices, built in
    the order of :func:`.dh.chain_compact` (so the closure can use the same SX nodes), and
    for each matrix the twists of its fields in :data:`~.geometric_errors.DH_FIELDS` order
    (theta, s, a, alpha): ``(u, o)`` is a rotation about u through o, ``(u, None)`` a
    translation along u."""
    z_prev, t_prev = ca.SX(ca.DM([0, 0, 1])), ca.SX(3, 1)  # the loop's own frame before A_1
    cur, twists = None, []
    for c in compacts:
        cur = c if cur is None else dh.compact_product(cur, c)
        x_cur, t_cur = cur[:, 1], cur[:, 0]
        twists.append(((z_prev, t_prev), (z_prev, None), (x_cur, None), (x_cur, t_cur)))
        z_prev, t_prev = cur[:, 3], t_cur
    return cur, twists


def closure_jacobian(chains, field_jacobians, n_variables):
    """dF/dv of the loops' closure rows (F = vertcat of (t, g(R)) per loop).

    ``chains``: per loop ``(matrix names, (end, twists))`` with (end, twists) from
    :func:`loop_twists`; ``field_jacobians``: {matrix name: d(theta, s, a, alpha)/dv}
    (4 x n_variables, sparse: only the fields that depend on v contribute)."""
    blocks = []
    for names, (end, twists) in chains:
        t_end, rate = end[:, 0], gibbs_rate(end[:, 1:4])
        cols = [ca.SX(6, 1) for _ in range(n_variables)]
        for name, tw in zip(names, twists):
            jac = field_jacobians[name]
            for f, v in zip(*jac.sparsity().get_triplet()):
                u, o = tw[f]
                if o is None:
                    effect = ca.vertcat(u, ca.SX(3, 1))
                else:
                    effect = ca.vertcat(_cross(u, t_end - o), ca.mtimes(rate, u))
                cols[v] = cols[v] + jac[f, v] * effect
        blocks.append(ca.horzcat(*cols))
    return ca.sparsify(ca.vertcat(*blocks))  # constant zeros (e.g. z x t has no z row) are not entries
