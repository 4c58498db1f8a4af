"""Linear solves with the closure Jacobian dF/dtheta through its loop structure, as SX.

A closure written as loops (6 equations each) has a bordered block-diagonal Jacobian: the
rows of loop i touch a few joints every loop shares and joints of its own.  For the paper's
mechanism (5 loops, 30 joints) each loop has 5 own joints and all share 5.  Instead of a
QR of the whole 30 x 30 matrix, each loop's 6 x 5 own-joint block A_i is factorised by
Householder reflections, A_i = Q_i [R_i; 0]; the last column w_i of Q_i is orthogonal to
A_i, so w_i^T (row block of loop i) is one equation in the shared joints alone (the last
row of Q_i^T times the loop's rows); the 5 such equations are solved by Householder QR, and
each loop's own joints follow from R_i.  One Newton step costs ~3.1k SX operations
(against ~40k for a dense Householder QR of 30 x 30, ~19k flops for a dense LU).

Mathematically this is a Householder QR of dF/dtheta with its columns ordered own joints
first, shared joints last (the reflections of an own column only mix the rows of its
loop), so it is as backward stable as the dense QR.  It is singular exactly when
dF/dtheta is: each A_i is a set of columns of dF/dtheta (zero outside loop i), so a
rank-deficient A_i makes dF/dtheta singular, and the shared system is the trailing block
of the triangular factor, no better conditioned than dF/dtheta itself and no worse.  A
(near-)singular matrix therefore gives a tiny diagonal of R and a huge or non-finite step,
as the dense QR in generated C does (CasADi's QR node on the virtual machine raises
instead); nothing pivots, nothing is dropped.

:func:`detect` reads the structure from the sparsity alone; :func:`solve_expr` writes the
solve as an unrolled SX expression (the generated C is straight-line code with every
structural zero removed).  A matrix without the structure is either small enough for an
unrolled dense Householder QR (``"householder"``, e.g. the 6 x 6 hexapod closure: 476
operations, half the time of CasADi's QR node in generated C) or left to CasADi's sparse
QR (``"dense"``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Tuple

import casadi as ca

ROWS_PER_LOOP = 6  # closure equations per loop: translation and the Gibbs rotation vector
# largest dense system written as unrolled SX (a Householder QR of n x n is ~4n^3/3 operations)
MAX_UNROLLED = 16


@dataclass(frozen=True)
class Structure:
    """How to solve with one sparsity pattern of dF/dtheta.

    ``kind``: ``"structured"`` (per-block elimination of own columns, then the shared
    system), ``"householder"`` (one unrolled dense Householder QR) or ``"dense"`` (CasADi's
    QR node).  ``blocks``: per row block (its rows, its own columns); ``shared``: the columns
    of more than one block.  ``reason`` says why this kind was chosen.
    """

    kind: str
    n: int
    blocks: Tuple[Tuple[Tuple[int, ...], Tuple[int, ...]], ...]
    shared: Tuple[int, ...]
    reason: str

    @property
    def flops(self) -> int:
        """Rough operation count of one factorisation and one right-hand side."""
        if self.kind != "structured":
            return householder_flops(self.n, self.n, 1)
        ns = len(self.shared)
        total = householder_flops(ns, ns, 1)
        for rows, own in self.blocks:
            m, no = len(rows), len(own)
            reflect = sum(4 * (m - j) for j in range(no))  # one vector through the reflectors
            total += householder_flops(m, no, 0)  # the own-joint block
            total += (m - no) * (reflect + 2 * m * (ns + 1))  # null vectors, their equations
            total += 2 * m * ns + reflect + no * no  # residual, Q^T, back-substitution
        return total


def householder_flops(m: int, n: int, k: int) -> int:
    """Householder QR of an m x n block, applied to k more columns, plus back-substitution."""
    total = 0
    for j in range(n):
        rows = m - j
        total += 3 * rows + 4 + 4 * rows * (n - j - 1 + k)
    return total + n * n * k


def detect(sparsity: ca.Sparsity, rows_per_block: int = ROWS_PER_LOOP) -> Structure:
    """The structure of a square Jacobian pattern: row blocks of ``rows_per_block`` rows
    (one loop each), the columns used by more than one block (shared) and each block's
    own columns.  ``"structured"`` when there are several blocks, every block has at most
    as many own columns as rows, and both the shared system and the blocks are small
    enough to unroll; a single block (or a pattern without blocks) of at most
    :data:`MAX_UNROLLED` columns is ``"householder"``; anything else ``"dense"``."""
    n1, n = sparsity.size1(), sparsity.size2()
    if n1 != n:
        return Structure("dense", n, (), (), f"not square ({n1} x {n})")
    rows, cols = (list(v) for v in sparsity.get_triplet())
    used: list = [set() for _ in range(n)]
    for r, c in zip(rows, cols):
        used[c].add(r // rows_per_block)
    small = n <= MAX_UNROLLED
    one = Structure("householder", n, ((tuple(range(n)), tuple(range(n))),), (), "")
    if any(not u for u in used):
        return Structure("dense", n, (), (), "a column of dF/dtheta is structurally zero (singular)")
    why: Optional[str]
    if n % rows_per_block:
        why = f"{n} equations are not loops of {rows_per_block}"
        return _replace(one, why) if small else Structure("dense", n, (), (), why)
    nb = n // rows_per_block
    if nb == 1:
        why = "one loop: no shared/own split"
        return _replace(one, why) if small else Structure("dense", n, (), (), why)
    shared = tuple(c for c in range(n) if len(used[c]) > 1)
    own = [tuple(c for c in range(n) if used[c] == {b}) for b in range(nb)]
    blocks = tuple((tuple(range(b * rows_per_block, (b + 1) * rows_per_block)), own[b]) for b in range(nb))
    why = None
    if any(len(o) > rows_per_block for o in own):
        why = "a loop has more own joints than equations (structurally singular)"
    elif len(shared) > MAX_UNROLLED:
        why = f"{len(shared)} shared joints: too many to unroll"
    if why is None:
        cand = Structure("structured", n, blocks, shared, f"{nb} loops, {len(shared)} shared joints")
        dense_cost = householder_flops(n, n, 1)
        if cand.flops < dense_cost / 2:
            return cand
        why = f"no gain: {cand.flops} flops structured against {dense_cost} dense"
    return _replace(one, why) if small else Structure("dense", n, (), (), why)


def _replace(s: Structure, reason: str) -> Structure:
    return Structure(s.kind, s.n, s.blocks, s.shared, reason)


# ----------------------------------------------------------------------------- SX algebra
# Dense SX matrices whose structural zeros are constant zeros: SX folds every operation
# with them away, so the expressions (and the generated C) keep only the true work, while
# the Python side stays a few matrix operations per reflector.


def _house(x):
    """Householder reflector ``H = I - beta v v^T`` with ``H x = -sign(x_0) |x| e_0`` for the
    SX column ``x``.  The sign choice makes ``v_0 = x_0 + sign(x_0) |x|`` free of
    cancellation (copysign: no branch; either sign of a zero works).  Returns (v, beta,
    R diagonal entry).  A zero ``x`` gives beta = inf, hence a non-finite solution, as the
    dense QR's zero pivot does."""
    x0 = x[0]
    tail = x[1 : x.numel()] if x.numel() > 1 else ca.SX(0, 1)  # (a 1 x 1 SX sliced [1:] is not empty)
    sigma = ca.sumsqr(tail) if tail.numel() else ca.SX(0)
    norm = ca.sqrt(x0 * x0 + sigma)
    s = ca.copysign(norm, x0)
    v0 = x0 + s
    beta = 2 / (v0 * v0 + sigma)  # 2 / v^T v; the numerator 2 keeps SX from folding beta * t into divisions
    return ca.vertcat(v0, tail), beta, -s


def _apply(v, beta, m):
    """``H m`` for the reflector (v, beta) and the SX matrix ``m`` (as many rows as v)."""
    return m - ca.mtimes(v, beta * ca.mtimes(v.T, m))


def _qr(a, ncols, others=()):
    """Householder QR of the first ``ncols`` columns of the SX matrix ``a``: returns (a with
    R on top and zeros below, the reflections applied to its other columns; ``others`` with
    the reflections applied; the reflectors [(v, beta)], reflector j acting on rows j...)."""
    a = ca.SX(a)
    others = [ca.SX(b) for b in others]
    m, width = a.shape
    reflectors = []
    for j in range(ncols):
        v, beta, r = _house(a[j:, j])
        if j + 1 < width:
            a[j:, j + 1 :] = _apply(v, beta, a[j:, j + 1 :])
        for b in others:
            if b.size2():
                b[j:, :] = _apply(v, beta, b[j:, :])
        a[j, j] = r
        if j + 1 < m:
            a[j + 1 :, j] = ca.SX.zeros(m - j - 1, 1)
        reflectors.append((v, beta))
    return a, others, reflectors


def _back_substitute(r, b):
    """Solve the upper-triangular ``r[:n, :n] x = b[:n, :]`` (n = columns of r) for all of b's columns."""
    n, k = r.size2(), b.size2()
    x = ca.SX.zeros(n, k)
    for i in reversed(range(n)):
        acc = b[i, :] - ca.mtimes(r[i, i + 1 : n], x[i + 1 :, :]) if i + 1 < n else b[i, :]
        # one reciprocal for several right-hand sides (2 / (2 r): SX would fold 1 / r back into divisions)
        x[i, :] = acc * (2 / (2 * r[i, i])) if k > 1 else acc / r[i, i]
    return x


def _dense(mat):
    return ca.densify(ca.SX(mat))  # structural zeros become constant zeros, which SX folds away


def householder_solve(a: ca.SX, b: ca.SX) -> ca.SX:
    """``a^-1 b`` for a square SX matrix by an unrolled Householder QR (no pivoting needed:
    orthogonal reductions are backward stable for any column order)."""
    r, (qtb,), _ = _qr(_dense(a), a.size2(), [_dense(b)])
    return _back_substitute(r, qtb)


def _structured(structure, a, b):
    """Per loop i with own block A_i (m_i x n_i), shared block B_i and right-hand side F_i:
    A_i = Q_i [R_i; 0].  The last m_i - n_i columns W_i of Q_i span the left null space of
    A_i, so W_i^T B_i x_s = W_i^T F_i are equations in the shared unknowns x_s alone (W_i is
    Q_i applied to unit vectors: Q_i^T B_i itself is never formed).  The stacked equations
    are solved by Householder QR; then R_i x_i = (Q_i^T (F_i - B_i x_s))[:n_i]."""
    a, b = _dense(a), _dense(b)
    n, k = structure.n, b.size2()
    shared = list(structure.shared)
    ns = len(shared)
    reduced_a, reduced_b, kept = [], [], []
    for rows, own in structure.blocks:
        rows, own = list(rows), list(own)
        m, no = len(rows), len(own)
        b_sh, rhs = a[rows, shared], b[rows, :]
        r_own, _, reflectors = _qr(a[rows, own], no)
        w = ca.SX.eye(m)[:, no:]  # W = Q [0; I] = H_0 H_1 ... H_{no-1} [0; I]
        for j in reversed(range(no)):
            v, beta = reflectors[j]
            w[j:, :] = _apply(v, beta, w[j:, :])
        reduced_a.append(ca.mtimes(w.T, b_sh))
        reduced_b.append(ca.mtimes(w.T, rhs))
        kept.append((own, r_own, b_sh, rhs, reflectors))
    x = ca.SX.zeros(n, k)
    x_shared = ca.SX.zeros(ns, k)
    if ns:
        r_red, (f_red,), _ = _qr(ca.vertcat(*reduced_a), ns, [ca.vertcat(*reduced_b)])
        x_shared = _back_substitute(r_red, f_red)
        x[shared, :] = x_shared
    for own, r_own, b_sh, rhs, reflectors in kept:
        res = rhs - ca.mtimes(b_sh, x_shared) if ns else rhs
        for j, (v, beta) in enumerate(reflectors):  # Q^T res = H_{no-1} ... H_0 res
            res[j:, :] = _apply(v, beta, res[j:, :])
        x[own, :] = _back_substitute(r_own[: len(own), :], res)
    return x


def solve_expr(structure: Structure, a, b):
    """``a^-1 b`` as an expression following ``structure`` (``a`` and ``b`` SX, or MX for
    ``"dense"``)."""
    if structure.kind == "dense":
        return ca.solve(a, b, "qr")
    if structure.kind == "householder":
        return householder_solve(a, b)
    return _structured(structure, a, b)


def solve_function(
    name: str, structure: Structure, a_sparsity: ca.Sparsity, b_sparsity: ca.Sparsity, negate: bool = False
) -> ca.Function:
    """``name(a_nonzeros, b_nonzeros) -> x = a^-1 b`` (``-a^-1 b`` with ``negate``), both
    inputs dense columns of the nonzeros of matrices with the given sparsities (so the
    Function can be called from NumPy and from MX alike).  SX unless ``structure`` is
    ``"dense"``."""
    sym = ca.MX.sym if structure.kind == "dense" else ca.SX.sym
    a_nz, b_nz = sym("a_nonzeros", a_sparsity.nnz()), sym("b_nonzeros", b_sparsity.nnz())
    a = ca.sparsity_cast(a_nz, a_sparsity)
    b = ca.densify(ca.sparsity_cast(-b_nz if negate else b_nz, b_sparsity))  # negate the few nonzeros of b
    x = solve_expr(structure, a, b)
    return ca.Function(name, [a_nz, b_nz], [x], ["a_nonzeros", "b_nonzeros"], ["x"])


def nonzeros(x):
    """The nonzeros of an MX or SX matrix as a dense column (the input layout of :func:`solve_function`)."""
    return ca.sparsity_cast(x, ca.Sparsity.dense(x.nnz(), 1))
