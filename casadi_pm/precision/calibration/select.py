"""Pose selection: the N workspace poses that maximise the observability index O1 of Borm
and Menq (1991) over the identifiable singular values of the stacked identification
Jacobian at the drawing (D-optimal: greedy addition, then exchange passes); hexapods only."""

from __future__ import annotations

import math
from typing import Dict, List, Sequence

import numpy as np

from ...errors import ProblemError
from ...model.frontends import initial_guess
from ...model.rotations import rotation
from ...progress import Progress
from .model import MAX_CONDITION, IdentificationModel, _blocks
from .parameters import reference_scales, select_columns
from .result import SV_THRESHOLD, PoseSelection


def _model_name(problem, kind: str) -> str:
    """``dh_loops``, or ``prs3 (a template of DH loops)`` for a family file."""
    family = getattr(problem, "family", "")
    return f"model: {family} (a template of DH loops)" if family else kind


def _candidate_jacobians(im: IdentificationModel, kind: str, cols, scale):
    """Per usable platform pose: its identification Jacobian block at the drawing (unit weights)."""
    problem = im.problem
    if im.kind != "hexapod":
        raise ProblemError(
            "--select-poses",
            f"pose selection chooses among platform poses, which only model: hexapod has; this problem is "
            f"{_model_name(problem, im.kind)} (its poses are actuator values): measure around them and run "
            "pm-calibrate on the file",
        )
    if not problem.platform_poses:
        raise ProblemError("poses", "pose selection needs platform poses (poses with point/euler, or a workspace)")
    poses = problem.poses
    n = len(poses)
    e0 = np.zeros(len(im.names))
    conv = problem.platform.euler
    theta = np.array([initial_guess(problem, p.point, rotation(p.euler, conv)) for p in poses])
    meas0 = np.hstack([np.zeros((n, im.na)), [p.point for p in poses], [p.euler for p in poses]])
    # with q = 0 the residual is length_k - sign_k offset_k, so sign_k r_k = sign_k length_k - offset_k,
    # the q_k of length_k = sign_k (q_k + offset_k) on the drawing
    r0 = im.leg_residuals(n)(meas0.T, im.p_ext(e0))[0].T
    signs = np.array([leg.sign for leg in problem.mechanism.legs])
    q = r0 * signs
    meas = meas0.copy()
    meas[:, : im.na] = q
    skipped = []
    ok = np.ones(n, bool)
    stroke = problem.constraints.stroke
    if stroke is not None:
        lo, hi = np.array(stroke).T
        out = np.any((q < lo - 1e-12) | (q > hi + 1e-12), axis=1)
        for i in np.flatnonzero(out):
            skipped.append(f"pose {i + 1}: an actuator outside its stroke")
        ok &= ~out
    parts = im.point_parts(n)(theta.T, q.T, im.p_ext(e0))
    cond = np.linalg.cond(_blocks(parts[1], n))
    sing = ~(cond < MAX_CONDITION)
    for i in np.flatnonzero(sing & ok):
        skipped.append(f"pose {i + 1}: singular (condition {cond[i]:.3g})")
    ok &= ~sing
    if kind == "pose":
        jac = _blocks(im.leg_residuals(n)(meas.T, im.p_ext(e0))[1], n)
    else:
        f_th, f_e = _blocks(parts[1], n), _blocks(parts[2], n)
        g_th, g_e = _blocks(parts[5], n)[:, :3], _blocks(parts[6], n)[:, :3]  # the point rows
        jac = g_e - g_th @ np.linalg.solve(f_th, f_e)
    jac = jac[:, :, cols] * scale
    return np.flatnonzero(ok), jac, q, skipped


def _index(blocks: np.ndarray, basis: np.ndarray, n_meas: int) -> Dict[str, float]:
    a = (blocks @ basis).reshape(-1, basis.shape[1])
    s = np.linalg.svd(a, compute_uv=False)
    r = basis.shape[1]
    if s.size < r or s[r - 1] <= 0:
        return {"O1": 0.0, "O3_smallest_sv": 0.0, "condition": math.inf}
    s = s[:r]
    return {
        "O1": float(np.exp(np.mean(np.log(s))) / math.sqrt(n_meas)),
        "O3_smallest_sv": float(s[-1]),
        "condition": float(s[0] / s[-1]),
    }


class PoseCandidates:
    """The identification Jacobian blocks of every usable platform pose of a problem, at the
    drawing, and the subspace identifiable from all of them: compares pose sets cheaply."""

    def __init__(self, problem, kind: str = "pose", parameters=None, threshold: float = SV_THRESHOLD):
        if kind not in ("pose", "point"):
            raise ProblemError("kind", f"expected pose or point, found {kind!r}")
        self.kind = kind
        im = IdentificationModel(problem)
        cols = select_columns(problem, parameters)
        scale = reference_scales(problem, [im.names[i] for i in cols])
        self.usable, self.jac, self.q, self.skipped = _candidate_jacobians(im, kind, cols, scale)
        if self.usable.size == 0:
            raise ProblemError("poses", "no usable candidate pose: " + "; ".join(self.skipped[:3]))
        self.basis = _identifiable_basis(self.jac[self.usable], threshold)

    @property
    def rank(self) -> int:
        return int(self.basis.shape[1])

    def index(self, indices: Sequence[int]) -> Dict[str, float]:
        """O1, O3 (smallest singular value) and the condition of measuring the poses ``indices``
        (0-based into the problem's poses), in the subspace identifiable from all of them."""
        idx = [int(i) for i in indices]
        return _index(self.jac[idx], self.basis, len(idx))


def observability(problem, kind: str, indices: Sequence[int], parameters=None, threshold=SV_THRESHOLD):
    """O1, O3 and the condition of measuring ``problem``'s poses ``indices`` (0-based)."""
    return PoseCandidates(problem, kind, parameters, threshold).index(indices)


def _identifiable_basis(blocks, threshold) -> np.ndarray:
    _, s, vt = np.linalg.svd(blocks.reshape(-1, blocks.shape[2]), full_matrices=False)
    r = int(np.sum(s > threshold * s[0]))
    return vt[:r].T


def select_poses(
    problem, n: int, kind: str = "pose", parameters=None, threshold: float = SV_THRESHOLD, passes: int = 5
) -> PoseSelection:
    """The ``n`` platform poses of ``problem`` maximising O1 (D-optimal in the identifiable subspace)."""
    cands = PoseCandidates(problem, kind, parameters, threshold)
    usable, jac, q, skipped, basis = cands.usable, cands.jac, cands.q, cands.skipped, cands.basis
    r = basis.shape[1]
    rows = jac.shape[1]
    need = -(-r // rows)
    if not need <= n <= usable.size:
        raise ProblemError(
            "--select-poses",
            f"expected N between {need} (the {r} identifiable combinations need {r} equations, {rows} per pose) "
            f"and {usable.size} (the usable poses), found {n}",
        )
    info = np.einsum("kij,kil->kjl", jac[usable] @ basis, jac[usable] @ basis)  # per pose A^T A, (c, r, r)
    ridge = 1e-9 * np.trace(info.sum(axis=0)) / r * np.eye(r)  # lets the first poses (rank < r) be compared

    def logdet(mat):
        sign, val = np.linalg.slogdet(mat + ridge)
        return val if sign > 0 else -np.inf

    chosen: List[int] = list(range(n)) if n == usable.size else []  # every usable pose: nothing to choose
    total = info.sum(axis=0) if chosen else np.zeros((r, r))
    exchanges = passes if n < usable.size else 0
    # a step: one pose chosen, then one chosen pose offered for exchange (at most `passes` rounds of n)
    with Progress("calibration pose selection", n - len(chosen) + exchanges * n, "step", bound=True) as prog:
        for _ in range(n - len(chosen)):
            best = max((i for i in range(usable.size) if i not in chosen), key=lambda i: logdet(total + info[i]))
            chosen.append(best)
            total += info[best]
            prog.step()
        # exchange: swap a chosen pose for an unchosen one while it raises det (none left when every
        # usable pose is chosen)
        for _ in range(exchanges):
            improved = False
            for j in range(n):
                current = logdet(total)
                base = total - info[chosen[j]]
                cand = max((i for i in range(usable.size) if i not in chosen), key=lambda i: logdet(base + info[i]))
                if logdet(base + info[cand]) > current + 1e-12 * abs(current):
                    total = base + info[cand]
                    chosen[j] = cand
                    improved = True
                prog.step()
            if not improved:
                break
    idx = tuple(int(usable[i]) for i in chosen)
    poses = problem.poses
    return PoseSelection(
        kind=kind,
        indices=idx,
        points=np.array([poses[i].point for i in idx]),
        euler=np.array([poses[i].euler for i in idx]),
        q=q[list(idx)],
        index=_index(jac[list(idx)], basis, n),
        index_all=_index(jac[usable], basis, usable.size),
        rank=r,
        n_candidates=int(usable.size),
        skipped=tuple(skipped),
    )
