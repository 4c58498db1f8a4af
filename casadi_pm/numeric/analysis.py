"""Kinematic analysis of a design at every pose of a problem: assembly modes and the
selected configuration per pose.

Mode selection rule (documented in the README): at the first pose, if
``assembly.platform_point`` is given, the mode whose platform point is nearest to it;
otherwise the best-conditioned mode (smallest condition number of dF/dtheta, i.e. the
one farthest from a singularity).  At later poses, the mode reached by continuation in q
from the previous pose's selected mode.  When a configuration is tracked (the optimiser's
solution), it is polished by Newton and reported as the one mode of that pose: the
optimiser followed it, so enumerating the others again (300 starts a pose) is not needed.

Actuator poses are solved by direct kinematics (modes enumerated), platform poses by
inverse kinematics (one configuration, the one reached from the guess or the tracked one).

Singular poses: a platform pose where dF/dtheta is near-singular (condition above
``assembly.max_condition``) has no platform Jacobian.  By default (``singular="raise"``,
the optimiser's start and its tracked final design) it is a :class:`SingularPoseError`
that names the pose by its platform point and Euler angles.  With
``singular="record"`` (the analysis of a workspace) it is recorded on its
:class:`PoseAnalysis` (:class:`SingularPoseInfo`: the condition, and the configuration
inverse kinematics reached there without the regularity check) and the other poses are
analysed; asking such a pose for its ``configuration`` raises the same named error.

Enumerating the assembly modes at an actuator pose (:meth:`Analyzer.enumerate_modes`):

* a hexapod, and a DH-loop model whose legs are distance constraints between a base
  point and a platform point (detected numerically per design, :mod:`.distance_legs`;
  the paper's example is one, and the 6-RUS, whose base points its cranks move): the
  40-path homotopy of :mod:`.homotopy` gives every solution; each real one is mapped to
  the model's joints, polished by Newton on the model's closure with q fixed, checked
  (residual, loop products, regularity, the pose it reaches) and deduplicated.  The
  record says ``method: homotopy``, the path counts, and ``certified`` (the homotopy's
  certificate, and every real solution mapped);
* the planar families (``planar_3rpr``, ``planar_3rrr``: at fixed crank angles a 3-RPR with
  the elbows as base points): every solution of the 3-RPR's polynomial (:mod:`.planar_fk`,
  6 complex), each real one mapped, polished and checked the same way; ``method:
  polynomial``, ``certified`` when the 6 solutions were found and every real one mapped;
* any other model: the seeded multi-start, in batches of ``assembly.starts`` starts,
  until no new mode appeared in the last ``max(200, 5 x modes found)`` starts
  (:func:`multistart_should_stop`) or ``MULTISTART_CAP`` = 5000 starts (or one batch, if
  ``assembly.starts`` is larger) have run.  The record says ``method: multi-start``,
  ``starts`` (used), ``stopped_by`` and ``certified: false``: a mode no start reached
  cannot be excluded.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from functools import cached_property
from typing import Optional, Sequence

import numpy as np

from ..errors import AssemblyError, SingularPoseError
from ..model import ModelFunctions, build_model
from ..model.frontends import initial_configuration, initial_guess
from ..model.rotations import rotation_from_euler
from ..progress import Progress
from ..spec.schema import PlatformPose
from . import planar_modes, working_mode
from .delta_modes import hanging_modes, level_modes
from .distance_legs import DistanceLegs
from .homotopy import solve_distance_fk
from .kinematics import Configuration, Kinematics, poses_match, wrap
from .planar_fk import solve_planar_fk

# adaptive multi-start (models outside the distance class): stop once no new mode appeared in
# the last max(MULTISTART_WINDOW, MULTISTART_FACTOR * found) starts, or at MULTISTART_CAP starts.
# The window grows with the count because a mechanism with many modes reaches each one less often.
MULTISTART_WINDOW = 200
MULTISTART_FACTOR = 5
MULTISTART_CAP = 5000
# families whose forward kinematics has no polynomial or homotopy formulation here: said in the record
UNCERTIFIED_FAMILIES = {
    "prs3": "casadi_pm has no polynomial or homotopy formulation of the 3-PRS forward kinematics: the modes are "
    "the multi-start's, and a mode no start reached is not excluded",
}
MAPPED_POSE_TOL = 1e-8  # a mapped homotopy pose and the polished configuration's pose agree to this


def quiet_window(found: int) -> int:
    """Starts without a new mode that end the adaptive multi-start, with ``found`` modes known."""
    return max(MULTISTART_WINDOW, MULTISTART_FACTOR * found)


def multistart_should_stop(new_mode_starts: Sequence[int], used: int, cap: float = MULTISTART_CAP) -> bool:
    """The adaptive rule after ``used`` starts, ``new_mode_starts`` the 0-based indices of the
    starts that found a new mode: stop at the cap, or when the last of them is at least
    ``quiet_window(found)`` starts back."""
    last = max(new_mode_starts) + 1 if len(new_mode_starts) else 0
    return used >= cap or used - last >= quiet_window(len(new_mode_starts))


def multistart_stopping_point(new_mode: Sequence[bool], cap: int = MULTISTART_CAP) -> Optional[int]:
    """Number of starts the rule uses on a sequence of per-start events (True: that start
    found a new mode), applied start by start; None if the sequence ends first.  The
    analysis applies the same rule only at the end of each batch: it stops at the first
    batch boundary where the rule holds for the modes found so far, never before this
    point rounded up to a whole batch (a mode found in that rounding extends the run)."""
    found = []
    for i, new in enumerate(new_mode):
        if new:
            found.append(i)
        if multistart_should_stop(found, i + 1, cap):
            return i + 1
    return None


@dataclass
class SingularPoseInfo:
    """A platform pose found singular: what to tell the user, and what IK reached there."""

    pose: int  # 0-based
    point: np.ndarray
    euler: np.ndarray  # the requested Euler angles (rad, the problem's convention)
    condition: float
    sigma_min: float
    message: str
    configuration: Optional[Configuration] = None  # reached without the regularity check, if any


@dataclass
class PoseAnalysis:
    q: np.ndarray
    modes: list  # of Configuration
    selected: int
    enumeration: dict
    singular: Optional[SingularPoseInfo] = None  # set (and modes empty) for a recorded singular pose

    @property
    def configuration(self):
        if self.singular is not None:
            raise SingularPoseError(
                self.singular.message, condition=self.singular.condition, sigma_min=self.singular.sigma_min
            )
        return self.modes[self.selected]


def describe_platform_pose(k, point, euler, convention) -> str:
    """``pose 3 at P = (0, 0, 1.2), Euler zyx (phi, psi, theta) = (90, 0, 0) deg``: a pose as the user gave it."""
    pt = ", ".join(f"{v:.6g}" for v in np.asarray(point, float))
    deg = ", ".join(f"{math.degrees(v):.6g}" for v in np.asarray(euler, float))
    return f"pose {k + 1} at P = ({pt}), Euler {convention} (phi, psi, theta) = ({deg}) deg"


class Analyzer:
    """One problem's model, its named Functions and its kinematics, built once."""

    def __init__(self, problem, model=None, codegen=True):
        self.problem = problem
        self.model = model or build_model(problem)
        self.functions = ModelFunctions(self.model)
        self.kin = Kinematics(
            self.functions,
            max_condition=problem.assembly.max_condition,
            codegen=codegen,
            platform_offset=problem.platform.point,
        )

    # ----------------------------------------------------------------- modes

    def _same_pose(self, c1, c2, p):
        return poses_match(self.kin.placement(c1.theta, c1.q, p), self.kin.placement(c2.theta, c2.q, p))

    def _index_of(self, modes, conf, p):
        for i, c in enumerate(modes):
            if self._same_pose(c, conf, p):
                return i
        modes.append(conf)  # the enumeration missed it: keep it, it is a verified mode
        return len(modes) - 1

    def analyze_design(self, design, tracked=None, singular="raise") -> list:
        """A :class:`PoseAnalysis` per pose; ``tracked`` = one configuration per pose to follow
        (theta for actuator poses, (theta, q) for platform poses).  ``singular``: "raise"
        (a singular pose is a :class:`SingularPoseError` naming it) or "record" (platform
        poses only: recorded on its :class:`PoseAnalysis`, the others analysed; a tracked
        analysis always raises)."""
        if singular not in ("raise", "record"):
            raise ValueError(f"singular must be 'raise' or 'record', not {singular!r}")
        p = np.asarray(design, float)
        if isinstance(self.problem.poses[0], PlatformPose):
            return self._analyze_platform_poses(p, tracked, record=singular == "record" and tracked is None)
        return self._analyze_actuator_poses(p, tracked)

    def _analyze_actuator_poses(self, p, tracked):
        a = self.problem.assembly
        out: list = []
        what = "direct kinematics" if tracked is not None else "assembly modes"
        with Progress(f"analysis ({what})", len(self.problem.poses), "pose") as prog:
            for k, pose in enumerate(self.problem.poses):
                out.append(self._actuator_pose(k, pose, p, tracked, a, out))
                prog.step()
        return out

    def _actuator_pose(self, k, pose, p, tracked, a, out) -> PoseAnalysis:
        """Pose ``k``'s analysis, ``out`` the poses before it (continuation from the last)."""
        q = np.asarray(pose.q, float)
        try:
            if tracked is not None:
                conf = self.kin.solve_fk(q, p, tracked[k])
                working_mode.check(self.problem, self.model, conf, k + 1, "the optimiser's configuration")
                return PoseAnalysis(q, [conf], 0, {"method": "tracked from the optimiser's solution"})
            modes, stats = self.enumerate_modes(q, p, seed=a.seed + k)
            if k == 0:
                if not modes:
                    how = (
                        f"among the {stats['complex']} complex solutions of the forward kinematics"
                        if "complex" in stats
                        else f"with {stats['starts']} starts (seed {a.seed})"
                    )
                    raise AssemblyError(
                        f"pose 1: no assembly mode found at q = {q.tolist()} {how}; check the dimensions"
                    )
                sel = self.first_selection(modes, p)
            else:
                prev = out[-1].configuration
                try:
                    conf = self.kin.continuation(q, p, prev.theta, prev.q, steps=20)
                except AssemblyError as exc:  # its q is a point on the way, which the user never wrote
                    raise AssemblyError(
                        f"pose {k + 1} could not be reached from pose {k} by continuation of the direct "
                        f"kinematics (q from {np.round(prev.q, 6).tolist()} to {np.round(q, 6).tolist()}, "
                        f"angles in rad, lengths in the file's unit): {exc}"
                    ) from None
                working_mode.check(self.problem, self.model, conf, k + 1, f"by continuation in q from pose {k}")
                sel = self._index_of(modes, conf, p)
        except SingularPoseError as exc:  # name the pose; the user gave q here, so q names it too
            raise SingularPoseError(f"pose {k + 1}: {exc}", condition=exc.condition, sigma_min=exc.sigma_min) from None
        return PoseAnalysis(q, modes, sel, stats)

    def enumerate_modes(self, q, p, seed=0):
        """(modes, stats) at actuator values ``q``: every real assembly mode.

        Where every leg is a distance constraint between a base and a platform point (the
        hexapod front end, and DH models that :mod:`.distance_legs` recognises), all 40
        complex solutions come from the homotopy of :mod:`.homotopy` and the count is
        certified (with probability one) when its paths all end well and every real one
        maps back to the model; each real one is polished by Newton on the model's
        closure, checked and deduplicated.  Elsewhere the adaptive multi-start of
        :meth:`multistart_modes` runs, which certifies nothing."""
        if self.problem.model == "hexapod":
            zero = np.zeros(self.model.n_unknowns)  # t = 0, R = I: the platform centres in the platform frame
            _, _, _, base, plat_local = self.kin.pose(zero, q, p)
            legs = self.problem.mechanism.legs  # leg length = sign_k (q_k + offset_k)
            lengths = np.array([leg.sign * (qk + leg.offset) for leg, qk in zip(legs, q)])

            point = np.asarray(self.problem.platform.point, float)

            def hexapod_guesses(origins, rotations):
                return [initial_guess(self.problem, o + rot @ point, rot) for o, rot in zip(origins, rotations)]

            return self._homotopy_modes(q, p, seed, base, plat_local, lengths, hexapod_guesses, {})
        planar = planar_modes.geometry(self.problem, q, p)
        if planar is not None:
            return self._planar_modes(q, p, seed, planar)
        geo, why = self.distance_legs.geometry(p) if self.distance_legs is not None else (None, "")
        if geo is None:
            modes, stats = self.multistart_modes(q, p, seed)
            if self.problem.family in UNCERTIFIED_FAMILIES:
                stats["not_certified"] = UNCERTIFIED_FAMILIES[self.problem.family]
            return modes, ({**stats, "homotopy_not_used": why} if why else stats)
        legs = self.distance_legs
        assert legs is not None  # a geometry came from it

        def dh_guesses(origins, rotations):
            closure = self.kin.evaluators["closure_newton"]
            return legs.joint_values(closure, q, p, origins, rotations, seed=seed)

        lengths = legs.lengths(geo, q, p)
        extra = {"distance_legs": geo.description}
        return self._homotopy_modes(q, p, seed, legs.bases(geo, q, p), geo.platform, lengths, dh_guesses, extra)

    def _planar_modes(self, q, p, seed, planar):
        """Modes of a planar family from every solution of its 3-RPR polynomial
        (:mod:`.planar_fk`, :mod:`.planar_modes`), mapped to the model like the homotopy's."""
        base, plat, sq = planar
        res = solve_planar_fk(base, plat, sq, seed=seed)
        stats = {
            "method": "polynomial",
            "polynomial": "3-RPR" + (" at the elbows" if self.problem.family == "planar_3rrr" else ""),
            "complex": res.n_complex,
            "real": res.n_real,
            "certified": bool(res.certified),
            "message": res.message,
            "singular": 0,
            "no_polish": 0,
        }
        origins = [np.array([x, y, 0.0]) for x, y, _ in res.poses_real]
        rotations = [rotation_from_euler((phi, 0.0, 0.0), "zyx") for _, _, phi in res.poses_real]
        legs = self.distance_legs
        assert legs is not None  # a planar family is a DH-loop model

        def guesses(o, r):
            return legs.joint_values(self.kin.evaluators["closure_newton"], q, p, o, r, seed=seed)

        modes, stats = self._mapped_modes(q, p, origins, rotations, guesses, stats)
        if stats["certified"]:
            return modes, stats
        # a degenerate pose (e.g. base and platform triangles similar at equal lengths: roots where
        # the elimination's det M vanishes) or a real solution the model did not reach: the count is
        # not proven, so the multi-start looks too and its modes are merged (said in the record)
        extra, ms = self.multistart_modes(q, p, seed)
        added = [c for c in extra if not any(self._same_pose(c, m, p) for m in modes)]
        stats.update(multistart=ms, multistart_added=len(added))
        return modes + added, stats

    @cached_property
    def distance_legs(self) -> Optional[DistanceLegs]:
        """Detection of distance-constraint legs for a DH-loop model (None for other front ends)."""
        return DistanceLegs(self.problem, self.model) if self.problem.model == "dh_loops" else None

    def _homotopy_modes(self, q, p, seed, base, plat_local, lengths, guesses, extra):
        """Modes from the homotopy on (base, platform, lengths); ``guesses(origins, rotations)``
        gives the model's unknowns near each real platform frame (None where it cannot).
        Everything here is the platform frame (its origin ``t``, rotation ``R``), never the
        point P: P is where the error is measured and must not change which modes exist."""
        stats = {
            "method": "homotopy",
            **extra,
            "complex": 0,
            "real": 0,
            "infinity": 0,
            "singular_paths": 0,
            "failed_paths": 0,
            "certified": False,
            "singular": 0,
            "no_polish": 0,
        }
        if np.any(lengths <= 0):  # q = sign * leg length: a leg of non-positive length
            return [], {**stats, "message": "a leg length sign_k q_k is not positive"}
        res = solve_distance_fk(base, plat_local, lengths, seed=seed)
        stats.update(
            complex=res.n_complex,
            real=res.n_real,
            infinity=res.n_infinity,
            singular_paths=res.n_singular,
            failed_paths=res.n_failed,
            certified=bool(res.certified),
            message=res.message,
        )
        return self._mapped_modes(q, p, res.t_real, res.R_real, guesses, stats)

    def _mapped_modes(self, q, p, origins, rotations, guesses, stats):
        """The model's configurations at the real platform frames (``origins``, ``rotations``)
        of a solver that found every solution: each mapped to joint values (``guesses``),
        polished by Newton, checked and deduplicated; ``stats["certified"]`` kept only when
        every real one maps."""
        modes: list = []
        for target, rot, theta0 in zip(origins, rotations, guesses(origins, rotations)):
            if theta0 is None:  # no joint values reach this pose: the model is not the distance problem here
                stats["no_polish"] += 1
                continue
            try:
                conf = self.kin.solve_fk(q, p, wrap(theta0, self.model.periodic))
            except SingularPoseError:
                stats["singular"] += 1
                continue
            except AssemblyError:
                stats["no_polish"] += 1
                continue
            if not poses_match(self.kin.placement(conf.theta, q, p), (target, rot), MAPPED_POSE_TOL):
                stats["no_polish"] += 1  # Newton slid to another assembly: the map failed for this one
                continue
            if not any(self._same_pose(conf, c, p) for c in modes):
                modes.append(conf)
        # a real solution the model cannot reproduce leaves the count unproven (a singular one is
        # a real assembly the analysis refuses, counted in "singular", and does not)
        stats["certified"] = bool(stats["certified"] and stats["no_polish"] == 0)
        return modes, stats

    def multistart_modes(self, q, p, seed=0, batch=None, cap=None):
        """(modes, stats) by the adaptive multi-start: batches of ``batch`` starts
        (default ``assembly.starts``) until :func:`multistart_should_stop` (cap default
        ``max(MULTISTART_CAP, batch)``).  The first batch is the seeded multi-start of
        :meth:`~.kinematics.Kinematics.enumerate_modes` with ``seed``; later batches use
        seeds derived from (seed, batch number)."""
        batch = int(batch or self.problem.assembly.starts)
        cap = int(cap or max(MULTISTART_CAP, batch))
        modes: list = []
        hits: list = []
        first: list = []
        used = converged = n_batches = 0
        rejected = {"singular": 0, "no_polish": 0}
        while True:
            size = min(batch, cap - used)
            bseed = seed if n_batches == 0 else int(np.random.SeedSequence([seed, n_batches]).generate_state(1)[0])
            found, st = self.kin.enumerate_modes(q, p, starts=size, seed=bseed)
            for conf, h, f in zip(found, st["hits"], st["first_start"]):
                for i, known in enumerate(modes):
                    if self._same_pose(conf, known, p):
                        hits[i] += h
                        break
                else:
                    modes.append(conf)
                    hits.append(h)
                    first.append(used + f)
            used += size
            n_batches += 1
            converged += st["converged"]
            for k in rejected:
                rejected[k] += st[k]
            if multistart_should_stop(first, used, cap):
                break
        order = np.argsort(-np.asarray(hits), kind="stable")
        stats = {
            "method": "multi-start",
            "certified": False,
            "starts": used,
            "batches": n_batches,
            "seed": seed,
            "converged": converged,
            "hits": [int(hits[i]) for i in order],
            "first_start": [int(first[i]) for i in order],
            "stopped_by": "no new mode" if multistart_should_stop(first, used, cap=math.inf) else "cap",
            "stopping_rule": f"no new mode in the last max({MULTISTART_WINDOW}, {MULTISTART_FACTOR} x found) "
            f"starts, at most {cap}",
            **rejected,
        }
        return [modes[i] for i in order], stats

    def _analyze_platform_poses(self, p, tracked, record=False):
        out = []
        poses = self.problem.poses
        rots = [rotation_from_euler(pose.euler, self.model.euler) for pose in poses]
        if tracked is not None:
            starts = [(np.asarray(th, float), np.asarray(q, float)) for th, q in tracked]
        else:
            starts = [initial_configuration(self.problem, pose.point, rot, p) for pose, rot in zip(poses, rots)]
        with Progress("analysis (inverse kinematics)", len(poses), "pose") as prog:
            # every pose in one batch; a pose it does not answer (or a singular one) goes the per-pose way
            batch = self.kin.solve_ik_batch(
                [pose.point for pose in poses], rots, p, [s[0] for s in starts], [s[1] for s in starts]
            )
            for k, pose in enumerate(poses):
                out.append(self._platform_pose(k, pose, p, rots[k], starts[k], batch[k], record))
                prog.step()
        if out and all(pa.singular is not None for pa in out):
            first = out[0].singular
            assert first is not None  # every pose is
            raise SingularPoseError(
                f"every pose is singular; the first: {first.message}",
                condition=first.condition,
                sigma_min=first.sigma_min,
            )
        return out

    def _platform_pose(self, k, pose, p, rot, start, solved, record) -> PoseAnalysis:
        """Pose ``k`` by inverse kinematics (``solved``: the batch's configuration, or None)."""
        theta0, q0 = start
        how = {"method": "inverse kinematics", "target_point": pose.point}
        try:
            conf = solved or self.kin.solve_ik(pose.point, rot, p, theta0, q0)
            working_mode.check(self.problem, self.model, conf, k + 1, "by inverse kinematics")
            working_mode.check_rus(self.problem, self.kin, conf, p, k + 1, "by inverse kinematics")
        except SingularPoseError as exc:
            info = self._singular_info(k, pose, exc, (pose.point, rot, p, theta0, q0), reached=record)
            if not record:
                raise SingularPoseError(info.message, condition=info.condition, sigma_min=info.sigma_min) from None
            q = info.configuration.q if info.configuration is not None else np.full(self.model.n_actuators, np.nan)
            return PoseAnalysis(q, [], -1, how, singular=info)
        return PoseAnalysis(conf.q, [conf], 0, how)

    def _singular_info(self, k, pose, exc, ik_args, reached) -> SingularPoseInfo:
        """The named record of a singular platform pose; with ``reached``, IK is solved
        again without the regularity check to report the configuration there."""
        where = describe_platform_pose(k, pose.point, pose.euler, self.model.euler)
        cond = math.inf if exc.condition is None else float(exc.condition)
        smin = 0.0 if exc.sigma_min is None else float(exc.sigma_min)
        message = (
            f"{where} is singular: the closure Jacobian dF/dtheta is near-singular there (condition "
            f"{cond:.3g}, smallest singular value {smin:.3g}, above "
            f"assembly.max_condition = {self.kin.max_condition:.3g}), so the platform derivatives are not "
            f"defined.  Move this pose or remove it from the workspace, or raise assembly.max_condition; "
            f"--analyze-only (casadi_pm.analyze) analyses the other poses and records this one."
        )
        conf = None
        if reached:
            lenient = copy.copy(self.kin)  # shares the evaluated Functions; only the check differs
            lenient.max_condition = math.inf
            try:
                conf = lenient.solve_ik(*ik_args)
            except AssemblyError:
                conf = None
        return SingularPoseInfo(
            pose=k,
            point=np.asarray(pose.point, float),
            euler=np.asarray(pose.euler, float),
            condition=cond,
            sigma_min=smin,
            message=message,
            configuration=conf,
        )

    def first_selection(self, modes, p) -> int:
        """The first pose's mode among ``modes``: nearest ``assembly.platform_point`` if given,
        else the best-conditioned (smallest condition number of dF/dtheta); only among the
        modes of a named working mode (planar_3rrr.elbows, numeric/working_mode.py: an
        AssemblyError if none is); for a Delta only among the modes with the platform level,
        and without a point among those hanging below the base (numeric/delta_modes.py)."""
        candidates = working_mode.candidates(self.problem, self.model, modes)  # planar_3rrr.elbows
        if not candidates:
            working_mode.refuse_none(self.problem, self.model, modes, modes[0].q)
        target = self.problem.assembly.platform_point
        if getattr(self.problem, "family", "") == "delta":  # never a crossed parallelogram (numeric/delta_modes.py)
            candidates = level_modes(self.kin, modes, p, modes[0].q)
            if target is None:  # and hanging below the base, as a Delta robot does
                candidates = hanging_modes(self.kin, modes, p, candidates)
        if target is None:
            return min(candidates, key=lambda i: modes[i].condition)
        return min(candidates, key=lambda i: np.linalg.norm(self.kin.pose(modes[i].theta, modes[i].q, p)[0] - target))
