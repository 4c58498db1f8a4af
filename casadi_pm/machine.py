"""One design of a problem as a machine to move, for notebooks and scripts: direct
kinematics (:func:`fk`), inverse kinematics (:func:`ik`) and both platform Jacobians.

    machine = casadi_pm.Machine(problem)                       # the initial design
    q = casadi_pm.ik(machine, {"point": [0, 0, 1.1], "euler": [0, 0, 0]})
    state = casadi_pm.fk(machine, q)                           # the pose back (assembly-mode rule)
    J = machine.jacobian(state, kind="geometric")              # 6 x m: (v_P, omega) per unit dq

A :class:`Machine` holds one :class:`~casadi_pm.numeric.analysis.Analyzer`: the model's
named CasADi Functions are built (and compiled) once per machine and every call reuses
them; :func:`fk` and :func:`ik` given a problem build a machine for that call only.  The
two Jacobians (:data:`JACOBIAN_KINDS`):

* ``euler``: d(X, Y, Z, phi, psi, theta)/dq, the rows of the objective and of result.json
  (P's velocity and the rates of the problem's Euler angles, in its convention and order);
* ``geometric``: d(v_P, omega)/dq, P's velocity and the platform's angular velocity, both
  in the fixed frame (Pinocchio's ``LOCAL_WORLD_ALIGNED`` frame Jacobian at P): the Euler
  rows mapped by :func:`~casadi_pm.model.rotations.angular_velocity_map`.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, replace
from functools import cached_property
from typing import Any, Mapping, Optional, Sequence, Union

import numpy as np

from .errors import AssemblyError, ProblemError
from .model.frontends import initial_configuration
from .model.rotations import angular_velocity_map, rotation_from_euler
from .numeric.analysis import Analyzer
from .numeric.kinematics import Configuration
from .spec import load_problem
from .spec.schema import ActuatorPose, PlatformPose, Problem

JACOBIAN_KINDS = ("euler", "geometric")
PathLike = Union[str, "os.PathLike[str]"]
# what the API takes as a problem: a Problem, a problem file's path or its parsed mapping
ProblemLike = Union[Problem, PathLike, Mapping[str, Any]]
# design values: a mapping name -> value (the others keep their initial values), a sequence in
# declaration order, or None (the initial design)
DesignValues = Union[Mapping[str, float], Sequence[float], None]


def _vector(values) -> str:
    return "(" + ", ".join(f"{v:.6g}" for v in np.asarray(values, float).ravel()) + ")"


@dataclass(frozen=True, repr=False)
class PlatformState:
    """A solved configuration of a machine: where the platform is and what holds it there.

    Fields:
        point: P in the fixed frame, shape (3,).
        euler: the platform's Euler angles (phi, psi, theta) in rad, in ``convention``, shape (3,).
        rotation: the platform frame's rotation matrix, shape (3, 3).
        q: the actuator values, shape (m,).
        theta: the passive joints (the model's unknowns), shape (n,).
        convention: the problem's Euler convention (``zyx`` or ``zxz``).
        condition: condition number of the closure Jacobian dF/dtheta (distance from a singularity).
        modes: how many assembly modes direct kinematics found at ``q`` (None after inverse kinematics).
    """

    point: np.ndarray
    euler: np.ndarray
    rotation: np.ndarray
    q: np.ndarray
    theta: np.ndarray
    convention: str
    condition: float
    modes: Optional[int] = None

    def __repr__(self) -> str:
        found = "" if self.modes is None else f", 1 of {self.modes} modes"
        return (
            f"PlatformState(P={_vector(self.point)}, euler {self.convention}={_vector(self.euler)} rad, "
            f"q={_vector(self.q)}, condition {self.condition:.3g}{found})"
        )


PoseLike = Union[int, dict, PlatformPose, PlatformState]


class Machine:
    """One design of a problem, its kinematics built once: :meth:`fk`, :meth:`ik`, :meth:`jacobian`.

    Args:
        problem: a :class:`~casadi_pm.spec.schema.Problem`, a problem file path or a parsed mapping.
        design: design values, a mapping name -> value (the others keep their initial
            values), a sequence in declaration order, or None (the problem's initial design).
        codegen: evaluate the hot Functions as generated C where a compiler is found (else
            on CasADi's virtual machine).
    """

    def __init__(self, problem: ProblemLike, design: DesignValues = None, codegen: bool = True):
        self.problem: Problem = problem if isinstance(problem, Problem) else load_problem(problem)
        self.design = np.asarray(self.problem.design_vector(design), float)
        self.codegen = codegen

    def __repr__(self) -> str:
        values = ", ".join(f"{n}={v:.6g}" for n, v in zip(self.problem.design_names, self.design))
        return (
            f"Machine({self.problem.name!r}, {self.problem.model}, {len(self.problem.actuators)} actuators, {values})"
        )

    @cached_property
    def analyzer(self) -> Analyzer:
        """The problem's model, its named Functions and its kinematics (built on first use)."""
        return Analyzer(self.problem, codegen=self.codegen)

    # ---------------------------------------------------------------- arguments

    def actuators(self, q: Any) -> np.ndarray:
        """``q`` as m finite actuator values, or a ProblemError naming what was given."""
        names = self.problem.actuators
        want = f"expected {len(names)} actuator values ({', '.join(names)})"
        try:
            arr = np.asarray(q, dtype=float)
        except (TypeError, ValueError):
            raise ProblemError("q", f"{want}, found {type(q).__name__} {q!r:.60}") from None
        if arr.shape != (len(names),):
            raise ProblemError("q", f"{want}, found an array of shape {arr.shape}")
        if not np.isfinite(arr).all():
            raise ProblemError("q", f"{want}, found a non-finite value in {_vector(arr)}")
        return arr

    def target(self, pose: Any) -> tuple:
        """(point (3,), rotation (3, 3)) of a platform pose ``pose``: a :class:`PlatformState`, a
        :class:`~casadi_pm.spec.schema.PlatformPose`, an index into the problem's platform
        poses, or a mapping ``{point: [...], euler: [...]}`` read as a pose of the problem file
        (its angle unit: degrees in a file with ``units: {angle: deg}``)."""
        if isinstance(pose, PlatformState):
            return np.asarray(pose.point, float), np.asarray(pose.rotation, float)
        if isinstance(pose, (int, np.integer)) and not isinstance(pose, bool):
            poses = self.problem.poses
            if not 0 <= pose < len(poses):
                raise ProblemError("pose", f"expected a pose index 0..{len(poses) - 1}, found {pose}")
            pose = poses[int(pose)]
            if isinstance(pose, ActuatorPose):
                raise ProblemError("pose", "the problem's poses are actuator values (q); give a platform pose")
        elif isinstance(pose, dict):
            from .spec import workspace

            try:
                pose = workspace.poses(
                    [pose], len(self.problem.actuators), self.problem.model, self.problem.units, self.problem.family
                )[0]
            except ProblemError as exc:  # the argument, not the file's poses[0], is what was malformed
                path = "pose" + exc.path[len("poses[0]") :] if exc.path.startswith("poses[0]") else exc.path
                raise ProblemError(path, exc.message) from None
            if not isinstance(pose, PlatformPose):
                raise ProblemError(
                    "pose", "expected a platform pose {point: [...], euler: [...]}, found actuator values"
                )
        if not isinstance(pose, PlatformPose):
            raise ProblemError(
                "pose",
                "expected a platform pose: a mapping {point: [...], euler: [...]}, a PlatformState, a PlatformPose "
                f"or a pose index, found {type(pose).__name__} {pose!r:.60}",
            )
        return np.asarray(pose.point, float), rotation_from_euler(pose.euler, self.problem.platform.euler)

    # ---------------------------------------------------------------- kinematics

    def state(self, conf: Configuration, modes: Optional[int] = None) -> PlatformState:
        """The :class:`PlatformState` of a solved configuration ``conf`` (``modes``: how many were found)."""
        point, rot, euler = self.analyzer.kin.pose(conf.theta, conf.q, self.design)[:3]
        return PlatformState(
            point=point,
            euler=euler,
            rotation=np.asarray(rot, float),
            q=np.asarray(conf.q, float),
            theta=np.asarray(conf.theta, float),
            convention=self.problem.platform.euler,
            condition=float(conf.condition),
            modes=modes,
        )

    def modes(self, q: Any) -> list:
        """Every assembly mode found at actuator values ``q``, as :class:`PlatformState` s
        (the hexapod's by the 40-path homotopy, other models' by the seeded multi-start)."""
        q = self.actuators(q)
        found, _ = self.analyzer.enumerate_modes(q, self.design, seed=self.problem.assembly.seed)
        return [self.state(c, len(found)) for c in found]

    def fk(self, q: Any, near: Optional[PoseLike] = None) -> PlatformState:
        """Direct kinematics at actuator values ``q``: the assembly mode nearest the pose
        ``near`` (any form :meth:`target` reads), or without it the problem's first-pose rule
        (nearest ``assembly.platform_point`` if given, else the best-conditioned mode).
        AssemblyError where no mode exists."""
        q = self.actuators(q)
        found, _ = self.analyzer.enumerate_modes(q, self.design, seed=self.problem.assembly.seed)
        if not found:
            raise AssemblyError(f"direct kinematics: no assembly mode at q = {_vector(q)}; the legs cannot close")
        if near is None:
            selected = found[self.analyzer.first_selection(found, self.design)]
        else:
            point, rot = self.target(near)
            poses = [self.analyzer.kin.pose(c.theta, c.q, self.design)[:2] for c in found]
            off = [max(np.max(np.abs(pt - point)), np.max(np.abs(r - rot))) for pt, r in poses]
            selected = found[int(np.argmin(off))]
        return self.state(selected, len(found))

    def ik(self, pose: Any) -> np.ndarray:
        """Inverse kinematics: the actuator values (m,) holding P at a platform pose ``pose`` (any
        form :meth:`target` reads).  AssemblyError where the legs cannot reach it, SingularPoseError
        at a singular pose."""
        return self.ik_state(pose).q

    def ik_state(self, pose: Any) -> PlatformState:
        """:meth:`ik` at ``pose`` with the whole configuration (passive joints, condition): a PlatformState."""
        point, rot = self.target(pose)
        theta0, q0 = initial_configuration(self.problem, point, rot, self.design)
        conf = self.analyzer.kin.solve_ik(point, rot, self.design, theta0, q0)
        return self.state(conf)

    def jacobian(self, state: Any, kind: str = "euler") -> np.ndarray:
        """The 6 x m platform Jacobian at a solved configuration ``state`` (a
        :class:`PlatformState` from :meth:`fk` or :meth:`ik_state`); ``kind`` (:data:`JACOBIAN_KINDS`):
        ``euler`` d(X, Y, Z, phi, psi, theta)/dq, ``geometric`` d(v_P, omega)/dq (omega in the
        fixed frame).  At the convention's own singularity (zyx: theta = +-90 deg) the Euler
        rows are infinite and the geometric ones are refused with them."""
        if kind not in JACOBIAN_KINDS:
            raise ProblemError("kind", f"expected one of {', '.join(JACOBIAN_KINDS)}, found {kind!r:.60}")
        if not isinstance(state, PlatformState):
            raise ProblemError("state", f"expected a PlatformState (from fk or ik_state), found {type(state).__name__}")
        jac = np.asarray(self.analyzer.kin.jacobian(state.theta, state.q, self.design), float)
        return geometric_jacobian(jac, state.euler, state.convention) if kind == "geometric" else jac


def geometric_jacobian(euler_jacobian: np.ndarray, euler: Any, convention: str) -> np.ndarray:
    """The geometric rows (v_P, omega) of a 6 x m Jacobian whose rows are (X, Y, Z, phi, psi,
    theta): the orientation rows multiplied by the Euler-rate map at ``euler``."""
    out = np.array(euler_jacobian, float)
    out[3:] = angular_velocity_map(np.asarray(euler, float), convention) @ out[3:]
    return out


def as_machine(machine: Any, design: Any = None) -> Machine:
    """``machine`` itself (a :class:`Machine`, then ``design`` must be None), or a machine of a
    problem (a Problem, a path or a mapping) at ``design``."""
    if isinstance(machine, Machine):
        if design is not None:
            raise ProblemError("design", "a Machine has its design; build another Machine for other values")
        return machine
    return Machine(machine, design)


def fk(
    machine: Union[Machine, ProblemLike], q: Any, design: DesignValues = None, near: Optional[PoseLike] = None
) -> PlatformState:
    """Direct kinematics: the platform pose reached at actuator values ``q``.

    Args:
        machine: a :class:`Machine` (its Functions reused) or a problem (a Problem, a path or a
            mapping; a machine is built for this call).
        q: the m actuator values, a sequence or an array of shape (m,).
        design: the design values of a problem (see :class:`Machine`); None with a Machine.
        near: a platform pose (see :meth:`Machine.target`): the assembly mode nearest it is
            returned; None: the problem's first-pose rule.

    Returns:
        A :class:`PlatformState` (P, Euler angles, rotation, q, passive joints, condition).
    """
    return as_machine(machine, design).fk(q, near=near)


def ik(machine: Union[Machine, ProblemLike], pose: PoseLike, design: DesignValues = None) -> np.ndarray:
    """Inverse kinematics: the actuator values holding the platform at ``pose``.

    Args:
        machine: a :class:`Machine` (its Functions reused) or a problem (a Problem, a path or a
            mapping; a machine is built for this call).
        pose: a platform pose: a mapping ``{point: [...], euler: [...]}`` (in the problem
            file's units), a :class:`PlatformState`, a PlatformPose or an index into the
            problem's platform poses.
        design: the design values of a problem (see :class:`Machine`); None with a Machine.

    Returns:
        The m actuator values, an array of shape (m,).
    """
    return as_machine(machine, design).ik(pose)


def _as_pose(problem: Problem, pose: Any) -> Union[ActuatorPose, PlatformPose]:
    if isinstance(pose, (int, np.integer)) and not isinstance(pose, bool):
        if not 0 <= pose < problem.n_poses:
            raise ProblemError("pose", f"expected a pose index 0..{problem.n_poses - 1}, found {pose}")
        return problem.poses[int(pose)]
    if isinstance(pose, (ActuatorPose, PlatformPose)):
        return pose
    if isinstance(pose, dict):
        from .spec import workspace

        return workspace.poses([pose], len(problem.actuators), problem.model, problem.units)[0]
    raise ProblemError(
        "pose",
        f"expected a pose index, a mapping {{q: [...]}} or {{point: [...], euler: [...]}}, found {type(pose).__name__}",
    )


def jacobian_at(problem: ProblemLike, design: DesignValues = None, pose: Any = 0, kind: str = "euler") -> np.ndarray:
    """The 6 x m platform Jacobian of the selected mode at one pose of one design.

    Args:
        problem: a Problem, a problem file path or a parsed mapping.
        design: a mapping name -> value (others keep their initial values), a sequence, or
            None (the initial design).
        pose: an index into the problem's poses, a mapping ``{q: [...]}`` or
            ``{point: [...], euler: [...]}``; the mode is chosen by the first-pose rule.
        kind: ``euler``, d(X, Y, Z, phi, psi, theta)/dq (the objective's rows), or
            ``geometric``, d(v_P, omega)/dq with omega the angular velocity in the fixed frame.

    Returns:
        The Jacobian, an array of shape (6, m).
    """
    if kind not in JACOBIAN_KINDS:
        raise ProblemError("kind", f"expected one of {', '.join(JACOBIAN_KINDS)}, found {kind!r:.60}")
    problem = problem if isinstance(problem, Problem) else load_problem(problem)
    p = np.asarray(problem.design_vector(design), float)
    one = replace(problem, poses=(_as_pose(problem, pose),))
    analyzer = Analyzer(one)
    conf = analyzer.analyze_design(p)[0].configuration
    jac = np.asarray(analyzer.kin.jacobian(conf.theta, conf.q, p), float)
    if kind == "euler":
        return jac
    euler = analyzer.kin.pose(conf.theta, conf.q, p)[2]
    return geometric_jacobian(jac, euler, problem.platform.euler)
