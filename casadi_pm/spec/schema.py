"""The validated problem: immutable dataclasses, one per section of a problem file.

A problem is a mechanism (one of two front ends: :class:`DHLoops` or :class:`Hexapod`),
design variables and parameters, and poses of one of two kinds (:class:`ActuatorPose`:
given actuator values, solved by direct kinematics; :class:`PlatformPose`: a platform
position and orientation, solved by inverse kinematics).  Nothing here builds CasADi
expressions; :mod:`casadi_pm.model` does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Dict, Optional, Tuple, Union

from ..errors import ProblemError
from .checks import number, show
from .expr import Expr

# the load case's records (spec/loads.py reads them) live in load_schema.py; re-exported here
from .load_schema import STANDARD_GRAVITY, LegBodies, Payload, Stiffness  # noqa: F401
from .tolerances import Tolerances
from .units import Units

# Rows of the platform Jacobian: position of P, then the Euler angles in the paper's order
OUTPUT_ROWS = ("X", "Y", "Z", "phi", "psi", "theta")
# which of a loop's six closure rows (t_x, t_y, t_z, g_x, g_y, g_z: the translation and the
# Gibbs vector of the loop product, model/kinematic_model.py) a declared loop keeps: a planar
# loop (every joint axis along z, every translation in the xy-plane of the loop's first
# frame) moves in the plane, a spherical loop (every axis through one point) only rotates
LOOP_EQUATIONS = {"planar": (0, 1, 5), "spherical": (3, 4, 5), "all": (0, 1, 2, 3, 4, 5)}
ROW_NAMES = ("t_x", "t_y", "t_z", "g_x", "g_y", "g_z")  # the six, in order; a loop may list its own
# Rows of a deflection (objective.kind compliance): P's translation, then the small rotation vector
DEFLECTION_ROWS = ("X", "Y", "Z", "rx", "ry", "rz")
EULER_CONVENTIONS = ("zyx", "zxz")
DH_FIELDS = ("theta", "s", "a", "alpha")
HEXAPOD_UNKNOWNS = ("pose_x", "pose_y", "pose_z", "pose_yaw", "pose_pitch", "pose_roll")
LEG_TYPES = ("UPS", "SPS", "SPU", "UPU")

Vector3 = Tuple[float, ...]  # three numbers (the spec checks the length; built as tuple(...) from lists)


@dataclass(frozen=True)
class DesignVariable:
    name: str
    initial: float
    lower: float = -math.inf
    upper: float = math.inf


# ----------------------------------------------------------------------------- front end 1: DH loops


@dataclass(frozen=True)
class DHMatrix:
    """One Denavit-Hartenberg matrix; each field is an :class:`~casadi_pm.spec.expr.Expr`."""

    name: str
    theta: Expr
    s: Expr
    a: Expr
    alpha: Expr


@dataclass(frozen=True)
class FramePoint:
    """Origin of the frame reached after the first ``index`` matrices of loop ``loop`` (0-based)."""

    loop: int
    index: int  # number of matrices multiplied, 1..len(loop)
    label: str


@dataclass(frozen=True)
class Leg:
    base: FramePoint
    platform: FramePoint


@dataclass(frozen=True)
class DHLoops:
    """Closed loops of DH matrices whose products are the identity (the paper's model)."""

    joints: Tuple[str, ...]  # passive joint variables, the closure's unknowns
    actuators: Tuple[str, ...]  # actuated joint variables q1..qn in order
    matrices: Dict[str, DHMatrix]
    loops: Tuple[Tuple[str, ...], ...]
    platform_frame: FramePoint  # the loop prefix whose product is the platform frame M
    legs: Tuple[Leg, ...]  # one per actuator
    # per loop: "auto" (a bare list: all six equations, or the independent ones found by a
    # rank-revealing factorisation when they are redundant) or the declared rows (indices
    # into ROW_NAMES, from LOOP_EQUATIONS or listed)
    loop_equations: Tuple[Union[str, Tuple[int, ...]], ...] = ()
    kind: str = "dh_loops"


# ----------------------------------------------------------------------------- front end 2: hexapod


@dataclass(frozen=True)
class CartesianPoint:
    """A joint centre given by its three coordinates (expressions of design variables)."""

    coords: Tuple[Expr, ...]  # three


@dataclass(frozen=True)
class CirclePoint:
    """A joint centre of the semi-regular layout: on a circle of ``radius`` in the z = 0
    plane at ``centre_deg + side * spacing / 2`` (a pair about ``centre_deg``)."""

    radius: Expr
    spacing: Expr
    centre_deg: float
    side: int  # -1 or +1: which joint of the pair


JointPoint = Union[CartesianPoint, CirclePoint]


@dataclass(frozen=True)
class HexapodLeg:
    base: JointPoint  # fixed frame
    platform: JointPoint  # platform frame
    type: str
    sign: float  # leg length = sign * (q + offset)
    offset: float = 0.0  # the actuator reading at zero leg length, times -1 (``hexapod.offsets``)


@dataclass(frozen=True)
class Hexapod:
    """Six legs by joint coordinates; each constrains the distance of its two joint centres."""

    legs: Tuple[HexapodLeg, ...]
    joints: Tuple[str, ...] = HEXAPOD_UNKNOWNS
    actuators: Tuple[str, ...] = tuple(f"q{i + 1}" for i in range(6))
    kind: str = "hexapod"


Mechanism = Union[DHLoops, Hexapod]


# ----------------------------------------------------------------------------- poses


@dataclass(frozen=True)
class ActuatorPose:
    """Given actuator values q; the platform pose follows by direct kinematics."""

    q: Tuple[float, ...]

    def actuator_bounds(self, stroke):
        """q is data: fixed by equal bounds in the NLP."""
        return self.q, self.q


@dataclass(frozen=True)
class PlatformPose:
    """A platform pose (P and Euler angles); the actuators follow by inverse kinematics."""

    point: Vector3
    euler: Vector3 = (0.0, 0.0, 0.0)
    # a timed trajectory's sample: the wrench (N, N length unit, base frame, at P) the legs supply to
    # move the payload through it, set by design/optimize.py when the NLP bounds the dynamic leg
    # forces (precision/dynamics.py: with_sample_wrenches); None elsewhere
    wrench: Optional[Tuple[float, ...]] = None
    # with payload.leg_mass as well: the sample's a_P (m/s^2) and Omega (3 x 3, column-major) of
    # precision/leg_masses.py, for the legs' share of the wrench (it depends on the design)
    motion: Optional[Tuple[float, ...]] = None

    def actuator_bounds(self, stroke):
        """q is free in the NLP, within the strokes."""
        return tuple(lo for lo, _ in stroke), tuple(hi for _, hi in stroke)


Pose = Union[ActuatorPose, PlatformPose]


# ----------------------------------------------------------------------------- options


@dataclass(frozen=True)
class Platform:
    point: Vector3 = (0.0, 0.0, 0.0)  # P in the platform frame
    euler: str = "zyx"
    # the task space of a lower-mobility mechanism: the OUTPUT_ROWS it moves (a planar one
    # [X, Y, phi] with zyx angles, a Delta [X, Y, Z]); None: all six.  objective.rows
    # default to it and may not leave it.
    dof: Optional[Tuple[str, ...]] = None


@dataclass(frozen=True)
class Assembly:
    seed: int = 0
    starts: int = 300
    platform_point: Optional[Vector3] = None
    max_condition: float = 1e8


@dataclass(frozen=True)
class Load:
    force: Vector3 = (0.0, 0.0, 0.0)
    moment: Vector3 = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Objective:
    # precision | force | robust (worst-case error bound of the tolerances) | compliance (deflection
    # under the payload and load, precision/stiffness.py; its rows are DEFLECTION_ROWS)
    kind: str = "precision"
    rows: Tuple[str, ...] = ("X", "Y", "Z")
    characteristic_length: float = 1.0


@dataclass(frozen=True)
class Interference:
    d_min: float
    pairs: Tuple[Tuple[int, int], ...]  # 0-based actuator indices
    smoothing: float = 0.02


def default_pairs(n_act: int) -> Tuple[Tuple[int, int], ...]:
    """Consecutive legs (0-based), closing the ring: (0, 1), (1, 2), ..., (n-1, 0).  Never a
    leg with itself and never a pair twice: one leg has no pair, two legs have one."""
    if n_act < 2:
        return ()
    if n_act == 2:
        return ((0, 1),)
    return tuple((k, (k + 1) % n_act) for k in range(n_act))


@dataclass(frozen=True)
class JointLimit:
    name: str
    lower: float
    upper: float


@dataclass(frozen=True)
class JointCone:
    """The cone of motion of one passive joint (``constraints.joint_cones``): the angle between
    the leg axis (from the base joint centre towards the platform joint centre) and the joint's
    mounting axis is at most ``max_angle`` (rad).  ``axis`` is a unit vector in the base frame
    (side "base") or in the platform frame (side "platform"), rotated with the platform."""

    side: str  # "base" | "platform"
    leg: int  # 0-based actuator index
    max_angle: float  # rad, in (0, pi)
    axis: Vector3 = (0.0, 0.0, 1.0)  # unit; (0, 0, 1) is the frame's normal
    normal: bool = True  # axis given as "normal" (for the report)

    @property
    def label(self) -> str:
        return f"{self.side} {self.leg + 1}"


@dataclass(frozen=True)
class JointAngleLimit:
    """The angle range of one revolute joint of a family template, by the designer's name
    (``constraints.joint_limits.elbow`` of a ``planar_3rrr``, ``.revolute`` of a ``prs3``; see
    :mod:`casadi_pm.spec.family_joints`): the joint's angle ``sign * joint + offset`` (rad, the
    DH joint variable ``joint`` turned into the family's convention), taken modulo 2 pi about
    the range's middle, lies in [lower, upper] (rad, ``0 < upper - lower < 2 pi``)."""

    name: str  # the designer's key: elbow, platform_joint, revolute
    leg: int  # 0-based
    joint: str  # the DH joint variable the template wrote
    sign: float  # +1 or -1
    offset: float  # rad
    lower: float  # rad
    upper: float  # rad

    @property
    def label(self) -> str:
        return f"{self.name} {self.leg + 1}"


@dataclass(frozen=True)
class LegClearance:
    """Leg bodies as capsules (``constraints.leg_clearance``): every listed pair of legs keeps its
    bodies at least ``clearance`` apart, surface to surface.  Either one capsule per leg of
    ``radius`` from joint centre to joint centre, or a cylinder of ``cylinder_length`` and
    ``cylinder_radius`` from the base joint centre along the leg and a rod of ``rod_radius`` from
    the cylinder's end to the platform joint centre (the rod part inside the cylinder is hidden)."""

    clearance: float
    pairs: Tuple[Tuple[int, int], ...]  # 0-based actuator indices
    smoothing: float  # length, see casadi_pm.design.clearance
    radius: Optional[float] = None
    cylinder_length: Optional[float] = None
    cylinder_radius: Optional[float] = None
    rod_radius: Optional[float] = None

    @property
    def split(self) -> bool:
        return self.radius is None


def all_pairs(n_act: int) -> Tuple[Tuple[int, int], ...]:
    """Every pair of different legs (0-based), k < l."""
    return tuple((k, l) for k in range(n_act) for l in range(k + 1, n_act))


@dataclass(frozen=True)
class ObjectiveBound:
    """The epsilon constraint of a Pareto front's point (design/pareto.py): max |e_j| <= bound
    over every pose, for the entries e_j of ``objective`` (another objective kind than the one
    minimised).  Not read from a problem file: :func:`casadi_pm.api.pareto` sets it."""

    objective: Objective
    bound: float
    # normal boundary intersection (design/nbi.py): max |e_j| <= bound + slope * t, t the
    # minimised objective's epigraph variable; 0: the epsilon constraint
    slope: float = 0.0


@dataclass(frozen=True)
class Constraints:
    interference: Optional[Interference] = None
    stroke: Optional[Tuple[Tuple[float, float], ...]] = None  # (lo, hi) per actuator
    joint_limits: Tuple[JointLimit, ...] = ()
    joint_cones: Tuple[JointCone, ...] = ()
    leg_clearance: Optional[LegClearance] = None
    joint_angles: Tuple[JointAngleLimit, ...] = ()  # a family's revolute ranges (spec/family_joints.py)
    # a Pareto point's epsilon constraints, one per bounded objective (design/pareto.py; 2 for 3 objectives)
    objective_bounds: Tuple[ObjectiveBound, ...] = ()
    # precision under load (precision/stiffness.py): |translation of P under the payload and load|
    # per axis at every pose (file length unit), |static leg force| at every pose (N)
    max_deflection: Optional[float] = None
    max_leg_force: Optional[float] = None
    # the first natural frequency of the payload on the legs at every pose (Hz; precision/frequency.py)
    min_frequency: Optional[float] = None


@dataclass(frozen=True)
class Solver:
    max_iter: int = 300
    tol: float = 1e-10
    print_level: int = 5
    max_wall_time: float = 600.0  # seconds of IPOPT wall time (ipopt.max_wall_time)
    # the exchange (active-pose) solve of design/exchange.py: auto (above EXCHANGE_MIN_POSES poses), always, never
    exchange: str = "auto"
    # min_frequency from a start below it: the bound raised from the start's frequency in
    # warm-started steps (design/frequency_start.py); false solves the file's bound at once
    frequency_continuation: bool = True


@dataclass(frozen=True)
class Search:
    """Global design search settings (``search:``; see :mod:`casadi_pm.search`)."""

    starts: int = 8  # start 0 is the file's initial design, the others scrambled Sobol points
    seed: int = 0
    modes_per_start: Optional[int] = None  # None: every assembly mode at the first pose
    workers: Optional[int] = None  # None: one worker process per core
    mlsl: bool = True  # multi-level single linkage: best starts first, near starts skipped (search/mlsl.py)


@dataclass(frozen=True)
class WorkspaceBox:
    """A continuous workspace: every pose x = (X, Y, Z, phi, psi, theta) with lo <= x <= hi
    (lengths in the file's unit, angles in rad), designed by semi-infinite exchange
    (design/box_exchange.py): ``samples`` Sobol poses per round, stop when no pose of the box
    beats the pose set by more than ``rtol`` (relative), at most ``max_rounds`` rounds; then
    the final design is certified over the box within ``certify_seconds`` / ``certify_boxes``."""

    lo: Tuple[float, ...]
    hi: Tuple[float, ...]
    samples: int = 1024
    rtol: float = 1e-3
    max_rounds: int = 12
    # the interval certificate of the final design over the box (casadi_pm/certify): its
    # budget; 0 seconds: none
    certify_seconds: float = 60.0
    certify_boxes: int = 200_000
    # the certified accuracy map over (x, y) (certify/region_map.py): cells per axis (0: none),
    # the relative gap each cell is refined to, and its budget
    map_cells: int = 8
    map_rtol: float = 0.05
    map_seconds: float = 10.0


@dataclass(frozen=True)
class Accuracy:
    """Accuracy and singularity report settings."""

    actuator_resolution: float = 1e-5


# ----------------------------------------------------------------------------- the problem


@dataclass(frozen=True)
class Problem:
    """A validated problem (:func:`casadi_pm.load_problem`): the mechanism, its poses and
    everything the problem file says; immutable (``with_design`` gives a modified copy).

    Fields:
        name: the problem's name.
        description: its text.
        source: the file it came from (None for a mapping).
        mechanism: the DH loops or the hexapod's legs (``model`` says which).
        poses: all actuator poses (q) or all platform poses (point, Euler angles).
        design: the design variables (name, initial value, bounds).
        parameters: dependent quantities, name -> expression.
        platform: the point P in the platform frame and the Euler convention.
        assembly: how assembly modes are enumerated and selected.
        load: the force and moment on the platform (the force objective and the driving forces).
        objective: its kind (precision, force, robust, compliance), rows and characteristic length.
        constraints: strokes, interference, joint limits and cones, leg clearance, bounds under load.
        solver: IPOPT's options.
        accuracy: the actuator resolution (``accuracy:``), or None.
        search: the global search's settings (``search:``), or None.
        tolerances: the geometric tolerances (``tolerances:``), or None.
        stiffness: the legs' stiffness (``stiffness:``), or None.
        payload: the rigid payload on the platform (``payload:``), or None.
        units: the units the file writes lengths and angles in.
        workspace_box: a continuous workspace (its current pose set is ``poses``).
        trajectory_times: the time of each pose of a timed trajectory.
        family: the family template the file used (``model: delta``, ``prs3``, ...; the
            mechanism is then its DH loops), "" for a file written as dh_loops or hexapod.
        working_mode: (joint, sign) pairs: the sign of sin(joint) every pose's mode keeps
            (``planar_3rrr.elbows``; numeric/working_mode.py); empty: no working mode named.
    """

    name: str
    mechanism: Mechanism
    poses: Tuple[Pose, ...]  # all of one kind
    design: Tuple[DesignVariable, ...] = ()
    parameters: Dict[str, Expr] = field(default_factory=dict)  # name -> Expr (dependent quantities)
    platform: Platform = field(default_factory=Platform)
    assembly: Assembly = field(default_factory=Assembly)
    load: Load = field(default_factory=Load)
    objective: Objective = field(default_factory=Objective)
    constraints: Constraints = field(default_factory=Constraints)
    solver: Solver = field(default_factory=Solver)
    accuracy: Optional[Accuracy] = None
    search: Optional[Search] = None
    tolerances: Optional[Tolerances] = None  # geometric tolerances (spec/tolerances.py)
    units: Units = field(default_factory=Units)  # what the file's lengths and angles are written in
    workspace_box: Optional[WorkspaceBox] = None  # a continuous workspace; poses are then its current pose set
    stiffness: Optional[Stiffness] = None  # leg stiffness (spec/loads.py)
    payload: Optional[Payload] = None  # the rigid payload on the platform (spec/loads.py)
    # workspace.trajectory.duration: the time (s) of each pose, evenly spaced (precision/dynamics.py)
    trajectory_times: Optional[Tuple[float, ...]] = None
    description: str = ""
    source: Optional[str] = None
    # the family template the file used (model: delta, prs3, ...; its mechanism is then DH
    # loops), "" for a file written as dh_loops or hexapod
    family: str = ""
    working_mode: Tuple[Tuple[str, int], ...] = ()  # (joint, sign of sin(joint)) a family's elbows keep

    def __repr__(self) -> str:
        kind = "platform pose" if self.poses and self.platform_poses else "actuator pose"
        kind += "s" if len(self.poses) != 1 else ""
        box = ", a workspace box" if self.workspace_box is not None else ""
        return (
            f"Problem({self.name!r}: {self.model}, {len(self.actuators)} actuators, {len(self.poses)} {kind}, "
            f"{len(self.design)} design variables{box}, objective {self.objective.kind})"
        )

    @property
    def model(self) -> str:
        """Which front end: ``dh_loops`` or ``hexapod``."""
        return self.mechanism.kind

    @property
    def joints(self) -> Tuple[str, ...]:
        return self.mechanism.joints

    @property
    def actuators(self) -> Tuple[str, ...]:
        return self.mechanism.actuators

    @property
    def n_poses(self) -> int:
        return len(self.poses)

    @property
    def platform_poses(self) -> bool:
        """True when the poses are platform poses (a workspace), solved by inverse kinematics."""
        return isinstance(self.poses[0], PlatformPose)

    @property
    def design_names(self) -> Tuple[str, ...]:
        return tuple(d.name for d in self.design)

    @property
    def design_initial(self) -> Tuple[float, ...]:
        return tuple(d.initial for d in self.design)

    def design_vector(self, values=None) -> Tuple[float, ...]:
        """Design values in declaration order from ``values``: a mapping name -> value (missing
        names keep their initial value), a sequence in declaration order, or None (initial).
        Anything else, or a value that is not a finite number, is a ProblemError."""
        if values is None:
            return self.design_initial
        if isinstance(values, dict):
            unknown = sorted(map(str, set(values) - set(self.design_names)))
            if unknown:
                raise ProblemError(
                    "design",
                    f"unknown design variable(s) {', '.join(map(show, unknown))}; "
                    f"declared: {', '.join(self.design_names) or 'none'}",
                )
            raw = [(d.name, values.get(d.name, d.initial)) for d in self.design]
        else:
            if isinstance(values, (str, bytes)) or not hasattr(values, "__len__") or not hasattr(values, "__iter__"):
                raise ProblemError(
                    "design",
                    f"expected a mapping name -> value or a sequence of {len(self.design)} numbers, "
                    f"found {type(values).__name__} {show(values)}",
                )
            if len(values) != len(self.design):
                raise ProblemError(
                    "design",
                    f"expected {len(self.design)} design values ({', '.join(self.design_names)}), found {len(values)}",
                )
            raw = [(d.name, v) for d, v in zip(self.design, values)]
        out = []
        for name, v in raw:
            if hasattr(v, "item") and getattr(v, "ndim", None) == 0:  # a NumPy scalar
                v = v.item()
            out.append(number(v, f"design.{name}"))
        return tuple(out)

    def with_design(self, values=None, **named) -> Problem:
        """The same problem starting from other design values, checked against the bounds:
        ``values`` (a mapping or a sequence, as :meth:`design_vector`) and/or by name,
        ``problem.with_design(a_1_12=0.2)``."""
        merged = dict(values) if isinstance(values, dict) else {}
        merged.update(named)
        vec = self.design_vector(merged if merged or values is None else values)
        design = []
        for d, v in zip(self.design, vec):
            if not d.lower <= v <= d.upper:
                raise ProblemError(f"design.{d.name}.initial", f"initial value {v} is outside [{d.lower}, {d.upper}]")
            design.append(replace(d, initial=v))
        return replace(self, design=tuple(design))
