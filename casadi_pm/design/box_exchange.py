"""Semi-infinite design over a continuous workspace box (``workspace.box``).

A designer's requirement is a region, not a grid: every pose x = (X, Y, Z, phi, psi,
theta) with lo <= x <= hi.  The min-max optimum over a region is set by a handful of
active poses, so the design is found by exchange (a cutting-plane method for
semi-infinite programs), with the usual design NLP on a finite pose set S:

1. S starts as the box's centre and corners (spec/workspace.py ``box_start_poses``);
2. solve the min-max NLP on S (:func:`.optimize.optimize_design`, itself by the subset
   exchange of design/exchange.py when S is large), warm from the previous design;
3. at the new design, look for the worst poses of the whole box (:class:`BoxSearch`):
   ``samples`` scrambled Sobol poses evaluated in one batched call of the closed-form maps
   (design/pose_map.py), then local maximisation (projected BFGS within the box,
   design/box_minimize.py, exact gradients; finite differences for the leg clearance's
   segment distances) from the worst
   samples, for the objective entries, the strokes, the joint cones, the leg clearance and
   the load constraints (max_leg_force, max_deflection, min_frequency: design/box_loads.py,
   forward-difference gradients);
   the interference rule is checked on the samples and the maximisers (its rows switch on
   and off with where the common normal falls, no local search of its own);
4. add the poses that beat S's objective by more than ``rtol`` (relative) or violate a
   constraint (violations first, at most :data:`MAX_ADDED_PER_ROUND`), and go back to 2;
5. stop when none is found: no pose the search finds beats S by more than ``rtol``.

The search is evidence, not a proof (a maximum the samples miss and no local search
reaches stays unseen); the interval certificate (casadi_pm/certify) is the proof, of the
objective and the geometric constraints only: the load constraints are met at the pose set
and checked by the search alone (``checked_at_found_poses_only`` in the summary).  A
near-singular pose needs no separate test: the entries of J = A^-1 grow without bound
there, so it is the objective's worst pose and the search finds it as such.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, List, Optional, Tuple

import numpy as np

from ..errors import SingularPoseError
from ..model.rotations import rotation_from_euler
from ..notices import notice
from ..spec.schema import PlatformPose
from ..spec.workspace import check_box_objective
from .box_loads import load_components, load_kinds
from .box_minimize import minimize_unit_box
from .exchange import VIOLATION_RTOL, frame_margins
from .pose_map import PoseMap, pose_vector
from .sobol import Sobol

if TYPE_CHECKING:
    from ..numeric.analysis import Analyzer
    from ..spec.schema import Problem
    from .optimize import DesignOutcome

MAX_ADDED_PER_ROUND = 8  # poses added per round, the worst first
REFINED_PER_KIND = 4  # local maximisations per round and kind, from the worst samples
SAME_POSE = 1e-3  # two poses closer than this (in box widths, max norm) are one


@dataclass
class BoxCandidate:
    """A pose the search found: what it is worst for, its value there (an entry's |value|,
    or a constraint's relative slack, negative when violated) and the pose."""

    kind: str  # "entry" or a constraint kind (stroke, joint_cone, leg_clearance, interference)
    value: float
    x: np.ndarray

    def violates(self) -> bool:
        return self.kind != "entry" and self.value < -VIOLATION_RTOL


@dataclass
class BoxRound:
    """One round: the pose set solved, the objective over it before and after, the largest
    entry the box search found at the new design, and what was added."""

    round: int
    poses: int
    objective_start: Optional[float]
    objective: Optional[float]
    iterations: int
    status: str
    largest_found: Optional[float] = None
    largest_pose: Optional[List[float]] = None
    worst_slack: dict = field(default_factory=dict)  # per constraint kind, the smallest slack found
    added: int = 0
    violating: int = 0
    wall_s: float = 0.0

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


class BoxSearch:
    """The worst poses of a box for a design (module docstring, step 3); Functions built once.
    ``engine``: a Dask engine (search/cluster.py) whose workers run the local maximisations
    (design/box_workers.py); None: this process."""

    def __init__(self, problem, engine=None):
        box = problem.workspace_box
        self.problem = problem
        self.lo, self.hi = np.array(box.lo, float), np.array(box.hi, float)
        self.free = np.flatnonzero(self.hi > self.lo)
        self.maps = PoseMap(problem)
        self.n = box.samples
        self._entries = self.maps.entries.map(self.n)
        self._joints = self.maps.joints.map(self.n)
        self._q = self.maps.actuators.map(self.n)
        self.load_kinds = load_kinds(problem)
        self._a = self.maps.inverse_jacobian.map(self.n) if self.load_kinds else None
        # design/sobol.py: scipy.stats.qmc's construction without importing scipy.stats (1.45 s)
        self._sobol = Sobol(len(self.free), scramble=True, seed=0) if self.free.size else None
        self._dask = None
        if engine is not None:
            from .box_workers import DaskRefiner

            self._dask = DaskRefiner(engine, problem, type(self))

    # ------------------------------------------------------------------ evaluation

    def _x(self, u) -> np.ndarray:
        """Poses (K, 6) from unit coordinates of the free axes (K, n_free)."""
        x = np.tile((self.lo + self.hi) / 2, (len(u), 1))
        x[:, self.free] = self.lo[self.free] + u * (self.hi - self.lo)[self.free]
        return x

    def samples(self) -> np.ndarray:
        """The next ``samples`` points of one scrambled Sobol sequence (a new set each round)."""
        if self._sobol is None:
            return ((self.lo + self.hi) / 2)[None, :]
        return self._x(self._sobol.random(self.n))

    def evaluate(self, design, xs) -> tuple:
        """(largest |entry| per pose (K,), constraint slacks {kind: (K,)}) at poses ``xs``."""
        xs = np.asarray(xs, float)
        k, n = len(xs), self.n
        chunks = -(-k // n)
        pad = np.vstack([xs, np.repeat(xs[-1:], chunks * n - k, axis=0)])  # the mapped Functions take n poses
        ent, q, b, c, a = [], [], [], [], []
        for i in range(chunks):
            chunk = pad[i * n : (i + 1) * n].T
            ent.append(np.abs(np.asarray(self._entries(design, chunk))).max(axis=0))
            q.append(np.asarray(self._q(design, chunk)))
            bj, cj = self._joints(design, chunk)
            b.append(np.asarray(bj))
            c.append(np.asarray(cj))
            if self._a is not None:
                a.append(np.asarray(self._a(design, chunk)))
        m = self.maps.n_act
        entries = np.concatenate(ent)[:k]
        qs = np.hstack(q)[:, :k].T
        base = np.hstack(b)[:, : k * m].T.reshape(k, m, 3)
        plat = np.hstack(c)[:, : k * m].T.reshape(k, m, 3)
        rot = np.array([rotation_from_euler(x[3:], self.problem.platform.euler) for x in xs])
        slack = frame_margins(self.problem, qs, rot, base, plat)
        if a:  # the load constraints (design/box_loads.py), the smallest component per pose
            inv = np.hstack(a)[:, : k * 6].reshape(m, k, 6).transpose(1, 0, 2)
            comps = load_components(self.problem, qs, inv, rot, xs[:, 3:], base, plat, xs[:, :3])
            slack.update({kind: v.min(axis=1) for kind, v in comps.items()})
        return entries, slack

    # ------------------------------------------------------------------ local maximisation

    def _refine(self, fun_grad, x0) -> np.ndarray:
        """Minimise ``fun_grad(x) -> (f, df/dx)`` over the box from ``x0`` (design/box_minimize.py's
        projected BFGS in unit coordinates of the free axes, so mm and rad weigh alike)."""
        if not self.free.size:
            return x0
        width = (self.hi - self.lo)[self.free]

        def f(u):
            x = self._x(u[None, :])[0]
            val, grad = fun_grad(x)
            return float(val), np.asarray(grad, float).ravel()[self.free] * width

        u0 = (x0[self.free] - self.lo[self.free]) / width
        return self._x(np.clip(minimize_unit_box(f, u0), 0, 1)[None, :])[0]

    # kinds with a local search
    REFINED_KINDS = (
        "entry",
        "stroke",
        "joint_cone",
        "leg_clearance",
        "max_leg_force",
        "max_deflection",
        "min_frequency",
    )

    def refine(self, kind: str, design, x0) -> np.ndarray:
        """The local maximiser for ``kind`` (REFINED_KINDS) from ``x0`` at ``design``."""
        method = {
            "entry": self._refine_entry,
            "stroke": self._refine_stroke,
            "joint_cone": self._refine_cone,
            "leg_clearance": self._refine_clearance,
        }.get(kind)
        if method is None:  # a load constraint (design/box_loads.py)
            return self._refine_load(kind, np.asarray(design, float), np.asarray(x0, float))
        return method(np.asarray(design, float), np.asarray(x0, float))

    def _refine_entry(self, design, x0) -> np.ndarray:
        i = int(np.argmax(np.abs(np.asarray(self.maps.entries(design, x0)).ravel())))

        def fun_grad(x):
            e = float(self.maps.entries(design, x)[i])
            de = np.asarray(self.maps.entries_jacobian(design, x))[i]
            return -0.5 * e * e, -e * de

        return self._refine(fun_grad, x0)

    def _refine_stroke(self, design, x0) -> np.ndarray:
        lo, hi = np.array(self.problem.constraints.stroke, float).T
        q = np.asarray(self.maps.actuators(design, x0)).ravel()
        slack = np.concatenate([(q - lo), (hi - q)]) / np.concatenate([hi - lo, hi - lo])
        j = int(np.argmin(slack))
        leg, sign = j % len(lo), (1.0 if j < len(lo) else -1.0)

        def fun_grad(x):
            qx = float(self.maps.actuators(design, x)[leg])
            row = np.asarray(self.maps.inverse_jacobian(design, x))[leg]
            return sign * qx / (hi[leg] - lo[leg]), sign * row / (hi[leg] - lo[leg])

        return self._refine(fun_grad, x0)

    def _refine_cone(self, design, x0) -> np.ndarray:
        j = int(np.argmin(np.asarray(self.maps.cones(design, x0)).ravel()))

        def fun_grad(x):
            return float(self.maps.cones(design, x)[j]), np.asarray(self.maps.cones_jacobian(design, x))[j]

        return self._refine(fun_grad, x0)

    def _refine_clearance(self, design, x0) -> np.ndarray:
        """The gap of the pair nearest to touching at ``x0``, minimised with forward-difference
        gradients (the segment distance has no CasADi form here), the pose and its 1 + n_free
        steps evaluated in one batched call (scipy's own differences made one call per step:
        1.23 s of a 6.3 s box exchange on the H-811 box, measured)."""
        from .clearance import pair_gaps

        lc = self.problem.constraints.leg_clearance
        k = 1 + self.free.size
        if not hasattr(self, "_joints_fd"):
            self._joints_fd = self.maps.joints.map(k)
        steps = 1e-7 * (self.hi - self.lo)[self.free]  # relative to the box's widths: mm and rad alike

        def gaps(xs):
            b, c = (np.asarray(v) for v in self._joints_fd(design, xs.T))
            m = self.maps.n_act
            return pair_gaps(lc, b.T.reshape(k, m, 3), c.T.reshape(k, m, 3))[0]

        def poses(x):
            xs = np.tile(x, (k, 1))
            xs[np.arange(1, k), self.free] += steps
            return xs

        row = int(np.argmin(gaps(poses(x0))[0]))

        def fun_grad(x):
            g = gaps(poses(x))[:, row]
            grad = np.zeros(6)
            grad[self.free] = (g[1:] - g[0]) / steps
            return g[0], grad

        return self._refine(fun_grad, x0)

    def _load_steps(self, design, kind: str):
        """(poses(x), slacks(xs), steps) of a load constraint's forward differences: the pose and
        its n_free steps, 1 + n_free poses in one batched call of maps of that width
        (design/box_loads.py), and the steps (1e-7 of the box's widths)."""
        k = 1 + self.free.size
        if not hasattr(self, "_fd_maps"):
            maps = self.maps
            self._fd_maps = (maps.actuators.map(k), maps.inverse_jacobian.map(k), maps.joints.map(k))
        q_map, a_map, j_map = self._fd_maps
        steps = 1e-7 * (self.hi - self.lo)[self.free]
        m = self.maps.n_act

        def slacks(xs):
            q = np.asarray(q_map(design, xs.T)).T
            a = np.asarray(a_map(design, xs.T)).reshape(m, k, 6).transpose(1, 0, 2)
            b, c = (np.asarray(v).T.reshape(k, m, 3) for v in j_map(design, xs.T))
            rot = np.array([rotation_from_euler(x[3:], self.problem.platform.euler) for x in xs])
            return load_components(self.problem, q, a, rot, xs[:, 3:], b, c, xs[:, :3])[kind]

        def poses(x):
            xs = np.tile(x, (k, 1))
            xs[np.arange(1, k), self.free] += steps
            return xs

        return poses, slacks, steps

    def _refine_load(self, kind: str, design, x0) -> np.ndarray:
        """The component (leg or axis) of ``kind`` nearest to violated at ``x0``, its slack
        minimised over the box with forward-difference gradients (the load model is a NumPy
        batch over CasADi maps, without an x-derivative of its own)."""
        poses, slacks, steps = self._load_steps(design, kind)
        first = slacks(poses(x0))[0]
        if not np.all(np.isfinite(first)):  # a singular pose: nothing to follow
            return x0
        col = int(np.argmin(first))

        def fun_grad(x):
            s = slacks(poses(x))[:, col]
            grad = np.zeros(6)
            grad[self.free] = (s[1:] - s[0]) / steps
            if not np.all(np.isfinite(grad)):  # a step onto a singular pose (slack -inf): stop here
                grad[:] = 0.0
            return s[0], grad

        return self._refine(fun_grad, x0)

    def smallest_singular_value(self, design, poses=()) -> float:
        """The smallest singular value of A = dq/dx over a fresh batch of samples and the
        ``poses`` (k x 6: the pose set, whose own minimum report.md shows) at ``design``: a
        sampled value (evidence of the distance to a singularity), not a bound."""
        xs = self.samples()
        extra = np.asarray(poses, float).reshape(-1, 6)
        if len(extra):  # the pose set first, in batches of the mapped function's width
            return min(self.smallest_singular_value(design), _sigma_min(self.maps, design, extra))
        if self._a is None:
            self._a = self.maps.inverse_jacobian.map(self.n)
        pad = np.vstack([xs, np.repeat(xs[-1:], self.n - len(xs), axis=0)])
        a = np.asarray(self._a(np.asarray(design, float), pad.T))  # 6 x (6 n), one 6 x 6 block per pose
        blocks = a.reshape(6, self.n, 6).transpose(1, 0, 2)[: len(xs)]
        return float(np.linalg.svd(blocks, compute_uv=False)[:, -1].min())

    def worst(self, design, objective: float, rtol: float) -> tuple:
        """(at most MAX_ADDED_PER_ROUND candidates to add, worst first; the largest entry found
        and its pose; the smallest slack found per constraint kind) at ``design`` over the box."""
        design = np.asarray(design, float)
        xs = self.samples()
        ent, slack = self.evaluate(design, xs)
        starts = [("entry", xs[i]) for i in np.argsort(-ent)[:REFINED_PER_KIND]]
        for kind, s in slack.items():
            if kind in self.REFINED_KINDS:
                starts += [(kind, xs[i]) for i in np.argsort(s)[:REFINED_PER_KIND]]
        if self._dask is not None:
            refined = self._dask.refine_all(design, starts)
        else:
            from .box_workers import refine_all

            refined = refine_all(self, design, starts)
        pts, ent_r, slack_r = xs, ent, slack
        if refined:  # only the maximisers are new: the samples' values are kept
            ent_new, slack_new = self.evaluate(design, np.array(refined))
            pts = np.vstack([xs, np.array(refined)])
            ent_r = np.concatenate([ent, ent_new])
            slack_r = {kind: np.concatenate([slack[kind], slack_new[kind]]) for kind in slack}
        found = []
        for i in np.flatnonzero(ent_r > objective * (1 + rtol)):
            found.append(BoxCandidate("entry", float(ent_r[i]), pts[i]))
        for kind, s in slack_r.items():
            for i in np.flatnonzero(s < -VIOLATION_RTOL):
                found.append(BoxCandidate(kind, float(s[i]), pts[i]))
        top = int(np.argmax(ent_r))
        worst_slack = {kind: float(np.min(s)) for kind, s in slack_r.items()}
        return _ranked(found, self.lo, self.hi, MAX_ADDED_PER_ROUND), (float(ent_r[top]), pts[top]), worst_slack


def _ranked(found: List[BoxCandidate], lo, hi, limit: int) -> List[BoxCandidate]:
    """At most ``limit``: violations first (largest first), then entries (largest first),
    one per place."""
    order = sorted(found, key=lambda c: (0, c.value) if c.violates() else (1, -c.value))
    width = np.where(hi > lo, hi - lo, 1.0)
    kept: List[BoxCandidate] = []
    for c in order:
        if len(kept) == limit:
            break
        if not kept or np.min(np.max(np.abs(np.array([k.x for k in kept]) - c.x) / width, axis=1)) > SAME_POSE:
            kept.append(c)
    return kept


def _sigma_min(maps, design, xs) -> float:
    """The smallest singular value of A = dq/dx over the poses ``xs`` (k x 6)."""
    a = np.asarray(maps.inverse_jacobian(np.asarray(design, float), xs.T), float)  # 6 x 6k (mapped columns)
    blocks = a.reshape(6, len(xs), 6).transpose(1, 0, 2)
    return float(np.linalg.svd(blocks, compute_uv=False)[:, -1].min())


@dataclass
class BoxSolve:
    """What :func:`solve_box` hands back: the last round's problem (its poses: the final pose
    set), analyzer, the start design analysed on that set, the last outcome and the rounds."""

    problem: Problem
    analyzer: Analyzer
    initial: list
    outcome: DesignOutcome
    rounds: List[BoxRound]
    converged: bool
    stop_reason: str
    largest_found: Optional[float]
    largest_pose: Optional[List[float]]
    min_singular_value: Optional[float] = None  # BoxSearch.smallest_singular_value at the final design
    certificate: Optional[dict] = None  # casadi_pm/certify/section.py, set by the caller

    def summary(self) -> dict:
        """The ``workspace_box`` section of result.json."""
        return _summary(
            self.problem,
            self.converged,
            self.stop_reason,
            self.largest_found,
            self.largest_pose,
            self.min_singular_value,
            rounds=[r.to_dict() for r in self.rounds],
            certificate=self.certificate,
        )


def _summary(problem, converged, stop_reason, largest_found, largest_pose, min_singular_value, **more) -> dict:
    """The fields of a ``workspace_box`` section shared by a solve and an analysis."""
    box = problem.workspace_box
    return {
        "checked_at_found_poses_only": load_kinds(problem),
        "lo": list(box.lo),
        "hi": list(box.hi),
        "samples_per_round": box.samples,
        "rtol": box.rtol,
        "converged": converged,
        "stop_reason": stop_reason,
        "final_poses": problem.n_poses,
        "largest_found": largest_found,
        "largest_pose": largest_pose,
        "min_singular_value": min_singular_value,
        **more,
    }


def _with_poses(problem, xs, design):
    poses = tuple(PlatformPose(tuple(map(float, x[:3])), tuple(map(float, x[3:]))) for x in xs)
    lo = np.array([d.lower for d in problem.design], float)
    hi = np.array([d.upper for d in problem.design], float)
    return dataclasses.replace(problem, poses=poses).with_design(list(np.clip(design, lo, hi)))


def solve_box(problem, analyzer, quiet=False, max_iter=None, engine=None) -> BoxSolve:
    """The semi-infinite exchange over ``problem.workspace_box`` (module docstring);
    ``engine``: the Dask engine of the local maximisations (design/box_workers.py)."""
    from ..numeric.analysis import Analyzer
    from .optimize import optimize_design

    box = problem.workspace_box
    check_box_objective(problem)  # a Problem built in Python may not have been through the file's check
    search = BoxSearch(problem, engine)
    xs = [pose_vector(p) for p in problem.poses]
    design = np.asarray(problem.design_initial, float)
    rounds: List[BoxRound] = []
    converged, reason = False, f"{box.max_rounds} rounds without convergence"
    current, an, outcome = problem, analyzer, None
    largest: Tuple[Optional[float], Optional[List[float]]] = (None, None)
    solved: list = []
    for r in range(1, box.max_rounds + 1):
        t0 = time.perf_counter()
        candidate = _with_poses(problem, xs, design)
        candidate_an = Analyzer(candidate, model=analyzer.model)
        try:
            start = candidate_an.analyze_design(np.asarray(candidate.design_initial, float))
        except SingularPoseError as exc:
            if outcome is None:  # the box's own start poses: the file's box is to be changed
                raise
            # a pose the box search added is singular at the last design: the design has a
            # singularity inside the box, so the exchange cannot go on from it; the last
            # round's design and pose set are the result, said as not converged
            reason = (
                f"round {r}: a pose the box search added is singular at the last design (a singularity "
                f"inside the box; the largest entry found there {largest[0]:.4g}): "
                + str(exc).split("Move this pose")[0].strip()
            )
            notice(f"box round {r}: stopped: {reason}")
            break
        current, an = candidate, candidate_an
        outcome = optimize_design(current, an, start, quiet=quiet, max_iter=max_iter)
        solved.append(outcome.solution)
        start_obj = float(search.evaluate(design, np.array(xs))[0].max())
        rec = BoxRound(r, len(xs), start_obj, outcome.objective, outcome.solution.iterations, outcome.solution.status)
        rounds.append(rec)
        if not outcome.solution.success or outcome.objective is None:
            reason = f"round {r}: the solve on {len(xs)} poses stopped ({outcome.solution.status})"
            rec.wall_s = time.perf_counter() - t0
            notice(f"box round {r}: {len(xs)} poses, IPOPT stopped: {outcome.solution.status}")
            break
        design = np.asarray(outcome.design, float)
        found, (top, top_x), worst_slack = search.worst(design, outcome.objective, box.rtol)
        largest = (top, [float(v) for v in top_x])
        rec.largest_found, rec.largest_pose, rec.worst_slack = top, largest[1], worst_slack
        added = found
        rec.added, rec.violating = len(added), sum(c.violates() for c in added)
        rec.wall_s = time.perf_counter() - t0
        notice(_round_line(rec, search.n, box.rtol))
        if not added:
            converged, reason = True, f"no pose of the box found beats the pose set by more than {box.rtol:g}"
            break
        xs += [c.x for c in added]
    assert outcome is not None
    # the file's start design on the final pose set: the report's "initial" is the file's
    # design (each round's problem started from the round before's), judged on the same poses
    final = dataclasses.replace(problem, poses=current.poses)
    an = Analyzer(final, model=analyzer.model)
    initial = an.analyze_design(np.asarray(problem.design_initial, float))
    on_set = np.array([pose_vector(p) for p in final.poses])  # the final pose set's own poses too
    sigma = search.smallest_singular_value(design, on_set) if converged else None
    return BoxSolve(final, an, initial, _over_rounds(outcome, solved), rounds, converged, reason, *largest, sigma)


def _over_rounds(outcome, solved: list):
    """The last round's outcome with IPOPT's iterations, wall and history summed over every
    round (``solved``: each round's NLPSolution)."""
    history = {key: [v for sol in solved for v in sol.history.get(key, [])] for key in outcome.solution.history}
    solution = dataclasses.replace(
        outcome.solution,
        iterations=sum(sol.iterations for sol in solved),
        wall_s=sum(sol.wall_s for sol in solved),
        history=history,
    )
    return dataclasses.replace(outcome, solution=solution)


def _round_line(rec: BoxRound, samples: int, rtol: float) -> str:
    line = (
        f"box round {rec.round}: {rec.poses} poses solved ({rec.iterations} iterations), objective "
        f"{rec.objective_start:.6g} -> {rec.objective:.6g}; the box search ({samples} samples and local maxima) "
        f"finds {rec.largest_found:.6g}"
    )
    if not rec.added:
        return line + f" (within {rtol:g} of the objective, no constraint violated): done"
    above = rec.added - rec.violating
    why = ", ".join(
        t
        for t in (f"{rec.violating} violating a constraint" if rec.violating else "", f"{above} above" if above else "")
        if t
    )
    return line + f"; {rec.added} poses added ({why})"


def box_analysis(problem, design, engine=None) -> dict:
    """The ``workspace_box`` section for a fixed design (``--analyze-only``): what one box
    search finds at ``design`` over the whole box, beyond the pose set analysed (its local
    maximisations on ``engine``'s workers, if given)."""
    box = problem.workspace_box
    check_box_objective(problem)
    search = BoxSearch(problem, engine)
    design = np.asarray(design, float)
    on_set = float(search.evaluate(design, np.array([pose_vector(p) for p in problem.poses]))[0].max())
    found, (top, top_x), worst_slack = search.worst(design, on_set, box.rtol)
    beyond = [c for c in found if c.violates()]
    reason = (
        f"analysis only: one box search at this design; the pose set's largest entry {on_set:.6g}, "
        f"the box's largest found {top:.6g}"
        + (f"; {len(beyond)} pose(s) found violating a constraint" if beyond else "; no constraint violation found")
    )
    notice(f"box search at the analysed design: {reason.split(': ', 1)[1]}")
    return _summary(
        problem,
        None,
        reason,
        top,
        [float(v) for v in top_x],
        search.smallest_singular_value(design, np.array([pose_vector(p) for p in problem.poses])),
        worst_slack=worst_slack,
        violations_found=[{"kind": c.kind, "slack": c.value, "pose": [float(v) for v in c.x]} for c in beyond],
        rounds=[],
    )
