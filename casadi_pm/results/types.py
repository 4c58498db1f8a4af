"""The typed result of an analysis or an optimisation: one tree of dataclasses.

Built only by :mod:`.build`, written only by :mod:`.io` (``result.json``), read by the
report, the plots, the CLI and Python users through attributes.  ``to_dict`` gives the
JSON layout other tools read (keys as documented in the README; ``schema_version``
says which layout).  Fields left ``None`` where a step did not run are omitted from
the JSON unless the layout has always carried them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Dict, List, Optional, Union

import numpy as np

from .box_types import BoxCertificate, BoxSearchRecord  # a box workspace's records
from .record import REPR_WIDTH, Record, _omit_none, brief, to_plain  # noqa: F401  (re-exported: the records' base)

# 1: the untyped layout of casadi_pm 0.1; 2 adds schema_version and keeps every key of 1; 3: the
# modes' arrays in poses.npz beside result.json (output/io.py), to_dict() unchanged but for this number
SCHEMA_VERSION = 3
NO_NLP = "none: analysis only, no NLP was solved"


# ----------------------------------------------------------------------------- per mode and pose


@dataclass(repr=False)
class EulerAngles(Record):
    """The platform's Euler angles (``convention``: ``zyx`` or ``zxz``): phi, psi, theta in
    radians; ``unit`` "deg" (a degree file) writes them in degrees in result.json, with
    ``unit: deg`` beside them (None: radians, the key left out)."""

    convention: str
    phi: float
    psi: float
    theta: float
    unit: Optional[str] = _omit_none()

    def to_dict(self) -> dict:
        out = super().to_dict()
        if self.unit == "deg":
            for k in ("phi", "psi", "theta"):
                out[k] = math.degrees(out[k]) if isinstance(out[k], float) else out[k]
        return out


@dataclass(repr=False)
class JointCentres(Record):
    base: np.ndarray  # (m, 3), fixed frame
    platform: np.ndarray  # (m, 3), fixed frame


@dataclass(repr=False)
class Mode(Record):
    """One verified assembly mode of one design at one pose."""

    joints: Dict[str, float]
    actuators: Dict[str, float]
    platform_point: np.ndarray
    orientation: np.ndarray  # 3x3 rotation of the platform frame
    euler: EulerAngles
    jacobian: np.ndarray  # 6 x m, rows X Y Z phi psi theta
    objective: float  # max |entry| of this mode
    driving_forces: np.ndarray
    closure_residual: float
    loop_product_error: float
    closure_condition: float
    closure_sigma_min: float
    joint_centres: JointCentres
    # assembly-mode classification: sign of det(dq/dx) (dq/dx rows [u_k, (c_k - P) x u_k] of the
    # legs' unit vectors u_k) and its condition number; modes of one sign cannot be reached from
    # the other without crossing a singularity
    assembly_sign: Optional[int] = _omit_none()
    inverse_jacobian_condition: Optional[float] = _omit_none()


@dataclass(repr=False)
class PoseDesign(Record):
    """The modes of one design at one pose and which one is selected."""

    selected_mode: int
    enumeration: dict  # how the modes were found (starts, seed, hits, ... or the IK method)
    modes: List[Mode]

    @property
    def selected(self) -> Mode:
        return self.modes[self.selected_mode]


@dataclass(repr=False)
class PoseFailure(Record):
    """The analysis of a design at a pose failed (e.g. the final design does not assemble)."""

    error: str


@dataclass(repr=False)
class SingularPose(PoseFailure):
    """A platform pose where the design is singular: recorded, not analysed (no Jacobian).

    ``point`` and ``euler`` are the pose the problem asked for; ``actuators`` and
    ``joint_centres`` the configuration inverse kinematics reached there (None if it did
    not converge without the regularity check)."""

    point: np.ndarray
    euler: EulerAngles
    condition: float  # of dF/dtheta at the pose
    sigma_min: float
    actuators: Optional[Dict[str, float]] = None
    joint_centres: Optional[JointCentres] = _omit_none()
    kind: str = "singular"


@dataclass(repr=False)
class Pose(Record):
    q: np.ndarray
    initial: Union[PoseDesign, SingularPose]
    final: Optional[Union[PoseDesign, PoseFailure]] = _omit_none()


# ----------------------------------------------------------------------------- objective, constraints, solver


@dataclass(repr=False)
class WorstPose(Record):
    pose: int  # 1-based
    value: float
    point: np.ndarray
    euler: Optional[EulerAngles] = _omit_none()  # orientation of the platform there


@dataclass(repr=False)
class Objective(Record):
    kind: str
    rows: List[str]
    characteristic_length: float
    load: dict
    initial: float
    final: Optional[float] = None  # None with final_error set when the final design could not be analysed
    final_epigraph_t: Optional[float] = _omit_none()
    active_entries: Optional[List[str]] = _omit_none()
    final_error: Optional[str] = _omit_none()
    worst_pose: Optional[Dict[str, WorstPose]] = _omit_none()

    def to_dict(self) -> dict:
        out = super().to_dict()
        if self.final_epigraph_t is None:  # analysis only: there is no final design
            out.pop("final")
        return out


@dataclass(repr=False)
class InterferenceCheck(Record):
    """The paper's rule for one pair at one pose, evaluated independently in NumPy."""

    pair: List[int]  # 1-based actuator numbers
    distance: float
    rule_applies: bool  # the common normal falls between the joint centres
    d_min: Optional[float]
    satisfied: bool


@dataclass(repr=False)
class Interference(Record):
    d_min: Optional[float]
    formulation: str
    smoothing: Optional[float]
    initial: List[List[InterferenceCheck]]  # per pose, per pair
    final: List[List[InterferenceCheck]]


@dataclass(repr=False)
class JointConeCheck(Record):
    """One passive joint's cone over the poses of one design (angles by the independent NumPy check)."""

    joint: str  # "base 1" .. "platform 6": the side and the 1-based leg
    max_angle_deg: float
    worst_angle_deg: float  # the largest angle between the leg axis and the mounting axis
    worst_pose: int  # 1-based
    active_poses: List[int]  # 1-based poses where the angle is at the limit (within JointCones.tolerance_deg)
    violated_poses: List[int]  # 1-based poses where it exceeds the limit by more than the tolerance


@dataclass(repr=False)
class JointConeSet(Record):
    joints: List[JointConeCheck]
    angles_deg: List[Optional[List[float]]]  # per pose, per joint in the order of joints; None: no configuration


@dataclass(repr=False)
class JointCones(Record):
    formulation: str
    axes: Dict[str, Union[str, List[float]]]  # joint -> "normal" or the unit axis [x, y, z] in its side's frame
    tolerance_deg: float
    initial: JointConeSet
    final: Optional[JointConeSet] = _omit_none()


@dataclass(repr=False)
class ClearanceCheck(Record):
    """One pair of legs over the poses of one design: the smallest surface gap of their bodies
    (segment distances by the independent NumPy check, minus the radii)."""

    pair: List[int]  # 1-based actuator numbers
    smallest_gap: float
    worst_pose: int  # 1-based
    bodies: List[str]  # the closest bodies there: "leg", or "cylinder" / "rod" of each leg
    active_poses: List[int]  # gap within LegClearance.active_band of the clearance
    violated_poses: List[int]  # gap below the clearance


@dataclass(repr=False)
class ClearanceSet(Record):
    pairs: List[ClearanceCheck]
    gaps: List[Optional[List[float]]]  # per pose, per pair in the order of pairs: the smallest body gap


@dataclass(repr=False)
class LegClearance(Record):
    clearance: float
    bodies: Dict[str, float]  # {"radius": r} or {"cylinder_length", "cylinder_radius", "rod_radius"}
    smoothing: float
    formulation: str
    active_band: float  # a pair is active where its gap is below clearance + active_band (2 smoothing)
    initial: ClearanceSet
    final: Optional[ClearanceSet] = _omit_none()


@dataclass(repr=False)
class JointAngleCheck(Record):
    """One revolute joint's range over the poses of one design (a family's designer-named
    joint, ``constraints.joint_limits.elbow`` ...; angles by the independent NumPy check)."""

    joint: str  # "elbow 1", "platform_joint 3", "revolute 2": the name and the 1-based leg
    dh_joint: str  # the template's DH joint variable it is measured from
    lower_deg: float
    upper_deg: float
    smallest_deg: float  # the smallest and largest angle over the poses
    largest_deg: float
    active_poses: List[int]  # 1-based poses where the angle is at a limit (within JointAngles.tolerance_deg)
    violated_poses: List[int]  # 1-based poses where it is beyond a limit by more than the tolerance


@dataclass(repr=False)
class JointAngleSet(Record):
    joints: List[JointAngleCheck]
    angles_deg: List[Optional[List[float]]]  # per pose, per joint in the order of joints; None: no configuration


@dataclass(repr=False)
class JointAngles(Record):
    formulation: str
    tolerance_deg: float
    initial: JointAngleSet
    final: Optional[JointAngleSet] = _omit_none()


@dataclass(repr=False)
class Constraints(Record):
    interference: Interference
    stroke: Optional[List[List[float]]] = _omit_none()
    joint_cones: Optional[JointCones] = _omit_none()  # constraints.joint_cones, when the problem has them
    leg_clearance: Optional[LegClearance] = _omit_none()  # constraints.leg_clearance, when the problem has it
    # a family's designer-named revolute ranges (constraints.joint_limits.elbow ...), when it has them
    joint_angles: Optional[JointAngles] = _omit_none()


@dataclass(repr=False)
class Solver(Record):
    name: str
    status: str
    success: bool
    iterations: int
    wall_s: float  # IPOPT alone
    # from the kinematics' build to the final design's analysis (NLP build, IPOPT, a box's exchange, searches and
    # certificate, the re-analysis); not the file's reading, the checks before it, nor writing the outputs
    total_wall_s: float
    max_constraint_violation: float
    kkt_stationarity: float
    tol: float
    last_iterate: dict
    history: Dict[str, List[float]]
    # the rounds of an exchange solve (design/exchange.py): poses, objective, iterations, status, added
    exchange: Optional[List[dict]] = _omit_none()
    # min_frequency's continuation (design/frequency_start.py): the relaxed solves before this one
    # (min_frequency Hz, status, iterations, carried_on)
    continuation: Optional[List[dict]] = _omit_none()


# ----------------------------------------------------------------------------- accuracy


@dataclass(repr=False)
class AccuracyPose(Record):
    pose: int
    point: np.ndarray
    error_bound: np.ndarray  # per row X Y Z phi psi theta: sum_i |J_ri| dq
    jacobian_condition: float
    inverse_sigma_min: float
    closure_condition: float


@dataclass(repr=False)
class Accuracy(Record):
    actuator_resolution: float
    worst_error_bound: Dict[str, WorstPose]
    jacobian_condition: dict
    closest_to_singularity: dict
    poses: List[AccuracyPose]  # the regular poses (a singular pose has no Jacobian)
    singular_poses: Optional[List[int]] = _omit_none()  # 1-based, left out of the metrics


# ----------------------------------------------------------------------------- precision (tolerances)


@dataclass(repr=False)
class Contributor(Record):
    """One deviation's (or actuator's) term of an axis's worst-case error bound."""

    name: str
    worst_case: float  # |dX_i/de_j| tol_j
    share: float  # of the axis's worst case
    variance_share: float  # of the axis's variance


@dataclass(repr=False)
class PrecisionPose(Record):
    """The first-order error budget at one pose; per axis X Y Z rx ry rz (rx..rz: the small
    rotation vector, rad)."""

    pose: int  # 1-based
    point: np.ndarray
    worst_case: Dict[str, float]  # geometric + actuator
    worst_case_geometric: Dict[str, float]
    worst_case_actuator: Dict[str, float]
    three_sigma: Dict[str, float]


@dataclass(repr=False)
class PrecisionMonteCarlo(Record):
    """The budget at one pose against seeded samples of the exact kinematics (per axis)."""

    pose: int  # 1-based
    samples: int
    seed: int
    failed: int  # samples that did not assemble near the nominal configuration
    std: Dict[str, float]
    linear_sigma: Dict[str, float]
    std_rel_error: Dict[str, float]  # std / linear sigma - 1
    nonlinearity: Dict[str, float]  # rms(exact - linear) / linear sigma, same samples
    mean: Dict[str, float]
    max_abs: Dict[str, float]
    worst_case: Dict[str, float]
    vertex_error: Dict[str, float]  # exact |error| at the worst-case vertex of the tolerance box
    vertex_rel_error: Dict[str, float]


@dataclass(repr=False)
class Precision(Record):
    """Error budget of the geometric tolerances and the actuator resolution over the poses."""

    distribution: str
    actuator_resolution: float
    tolerances: Dict[str, float]  # the non-zero ones, by deviation name
    worst_pose: Dict[str, WorstPose]  # per axis: the pose of the largest worst case
    contributors: Dict[str, List[Contributor]]  # per axis, at its worst pose, largest first
    class_shares: Dict[str, Dict[str, float]]  # per position axis at its worst pose: share per class
    poses: List[PrecisionPose]
    monte_carlo: List[PrecisionMonteCarlo]


# ----------------------------------------------------------------------------- diagnostics


@dataclass(repr=False)
class BoundHit(Record):
    """A design variable on (or within 1e-6 relative of) one of its bounds."""

    name: str
    value: float
    bound: str  # "lower" | "upper"
    limit: float


@dataclass(repr=False)
class Violation(Record):
    """A constraint a configuration violates (checked in NumPy on the typed records)."""

    # "stroke" | "interference" | "joint_limit" | "joint_angle" | "joint_cone" | "clearance" | "closure" | "pose" |
    # "max_deflection" | "max_leg_force" | "min_frequency"
    kind: str
    pose: int  # 1-based
    what: str  # the actuator, the pair "2-3", the joint, the cone "base 2", "closure residual"
    value: float
    limit: float
    message: str


@dataclass(repr=False)
class Diagnostics(Record):
    """What a designer should know about a result beyond its numbers (report.md's warnings)."""

    on_bounds: Dict[str, List[BoundHit]]  # per design ("initial", "final")
    # the initial design: stroke, interference (paper's rule), joint limits, joint cones, leg clearance
    initial_violations: List[Violation]
    singular_poses: List[int]  # 1-based poses recorded as singular
    final_violations: Optional[List[Violation]] = _omit_none()  # the final design, when it was analysed
    last_iterate_violations: Optional[List[Violation]] = _omit_none()  # when IPOPT failed
    # when IPOPT failed: strokes and joint limits the last iterate sits on (IPOPT keeps bounds exactly, so an
    # infeasible stroke shows as a violated pose or closure equation; these name the limits behind it)
    last_iterate_at_limits: Optional[List[Violation]] = _omit_none()
    worse_than_start: Optional[bool] = _omit_none()  # final objective above the initial one
    # per design ("initial", "final"): the strokes and joint limits its configurations sit on (active)
    at_limits: Optional[Dict[str, List[Violation]]] = _omit_none()
    # with tolerances: where the first-order error budget is not to be trusted (Monte Carlo)
    precision_warnings: Optional[List[str]] = _omit_none()
    # what the checks before the solve found (design/cone_reach.py, design/reachability.py,
    # degree-looking angles): printed on stderr then, kept here and in report.md
    before_solve: Optional[List[str]] = _omit_none()


# ----------------------------------------------------------------------------- the result


@dataclass(repr=False)
class Evaluation(Record):
    """How a run was evaluated, as it ran (the paths are chosen in :mod:`casadi_pm.codegen.evaluation`).

    Fields:
        kinematics: the kinematics' path for people (the compiler and flags, or why the VM).
        nlp: the design NLP's, or "none: ..." for an analysis.
        kinematics_path: ``"C"`` (generated C) or ``"VM"`` (CasADi's virtual machine).
        nlp_path: ``"expanded_sx"``, ``"block_c"`` or ``"block_vm"``; absent for an analysis.
    """

    kinematics: str
    nlp: str = NO_NLP
    kinematics_path: Optional[str] = _omit_none()  # absent in results written before it was recorded
    nlp_path: Optional[str] = _omit_none()


@dataclass(repr=False)
class Design(Record):
    initial: Dict[str, float]
    final: Optional[Dict[str, float]] = _omit_none()
    bounds: Optional[Dict[str, List[float]]] = _omit_none()  # name -> [lower, upper]
    # name -> the unit its values are written in ("mm", "deg", "rad"; "" a pure number), results/units.py;
    # absent when the problem's names mix lengths and angles
    units: Optional[Dict[str, str]] = _omit_none()


@dataclass(repr=False)
class Result(Record):
    """The typed result of :func:`casadi_pm.analyze`, :func:`casadi_pm.optimize`,
    :func:`casadi_pm.search` or :func:`casadi_pm.pareto`; ``to_dict()`` is result.json.

    Fields:
        problem: the problem's name.
        source: its file, if it came from one.
        casadi_version: the CasADi that computed it.
        evaluation: how the kinematics and the NLP were evaluated (:class:`Evaluation`).
        design: the design values, initial and final, with bounds and units (:class:`Design`).
        objective: its kind, rows, initial and final values, worst poses (:class:`Objective`).
        poses: per pose, the actuator values and the modes of the initial (and final) design (:class:`Pose`).
        constraints: the independent NumPy checks of strokes, interference, joint cones, clearance.
        solver: IPOPT's status, iterations, times and last iterate (None for an analysis).
        accuracy: per design, error bounds from the actuator resolution (with ``accuracy:``).
        precision: per design, the error budget of the tolerances (with ``tolerances:``).
        loads: per design, stiffness and leg forces (with ``stiffness:`` / ``payload:``).
        dynamics: per design, the trajectory's dynamics (with ``workspace.trajectory.duration``).
        diagnostics: bounds hit, violations, singular poses: report.md's warnings.
        search: a global search's record (:func:`casadi_pm.search`).
        pareto: a Pareto front (:func:`casadi_pm.pareto`).
        workspace_box: the box workspace's exchange rounds and box search
            (:class:`~casadi_pm.results.box_types.BoxSearchRecord`).
        certificate: what the interval certificate proved over the box
            (:class:`~casadi_pm.results.box_types.BoxCertificate`).
        units: the length unit of the problem file (``units.length``), for every label.
        angle_units: the unit the file writes angles in: design values, and in result.json
            the Euler angles, rotary actuators and revolute joints (``value_units``).
        units_note: the units as the report says them.
        actuator_units: the actuators' unit in the kinematics, the Jacobians' and the
            objective's "per" (mm, rad; absent when they differ).
        value_units: the unit result.json writes each actuator and joint in, and what stays
            per radian (:func:`casadi_pm.results.units.value_units`); the attributes of
            this Result are radians whatever it says.
        schema_version: result.json's layout.

    Properties: ``optimized`` (a solve ran), ``converged`` (IPOPT succeeded and the final
    design was re-analysed at every pose).
    """

    problem: str
    source: Optional[str]
    casadi_version: str
    evaluation: Evaluation
    design: Design
    objective: Objective
    poses: List[Pose]
    constraints: Optional[Constraints] = _omit_none()
    solver: Optional[Solver] = _omit_none()
    accuracy: Optional[Dict[str, Accuracy]] = _omit_none()
    precision: Optional[Dict[str, Precision]] = _omit_none()  # per design, with tolerances
    loads: Optional[Dict[str, Record]] = _omit_none()  # per design, with stiffness: / payload: (results/loads.py)
    # per design, with workspace.trajectory.duration (results/dynamics.py): a record, or why there is none
    dynamics: Optional[Dict[str, object]] = _omit_none()
    diagnostics: Optional[Diagnostics] = _omit_none()
    search: Optional[Record] = _omit_none()  # casadi_pm.search.aggregate.SearchSummary of a global search
    pareto: Optional[Record] = _omit_none()  # casadi_pm.output.pareto_report.ParetoFront of a Pareto front
    # a continuous workspace (workspace.box): the rounds of the semi-infinite exchange and the
    # largest entry the box search found (design/box_exchange.py BoxSolve.summary)
    workspace_box: Optional[BoxSearchRecord] = _omit_none()  # results/box_types.py
    # what the interval certificate proved over the box (results/box_types.py BoxCertificate, from
    # casadi_pm/certify/section.py certificate_record); with ``certified`` true, objective.final is its bound
    certificate: Optional[BoxCertificate] = _omit_none()
    units: str = "m"  # the length unit of the problem file (``units.length``), for every label
    angle_units: str = "rad"  # the unit the FILE writes angles in (``units.angle``): design values use it,
    # and result.json's Euler angles, rotary actuators and revolute joints (value_units)
    units_note: str = ""  # "lengths in mm (units.length), angles in deg (units.angle)" for the report
    actuator_units: Optional[str] = _omit_none()  # the actuators' unit (mm, rad); absent when they differ
    # per actuator and joint, the unit result.json writes it in (results/units.py value_units)
    value_units: Optional[Dict[str, object]] = _omit_none()
    schema_version: int = SCHEMA_VERSION

    def to_dict(self) -> dict:
        """The result.json layout (``schema_version`` first), JSON-ready; the actuators and
        joints ``value_units`` writes in degrees converted (results/written_units.py)."""
        from .written_units import write_angles

        out = super().to_dict()
        out = write_angles(out, self.value_units or {})
        return {"schema_version": out.pop("schema_version"), **out}

    def __repr__(self) -> str:
        """``Result('paper_example': optimisation converged (Solve_Succeeded, 23 iterations), 1 pose,
        precision 1.21 -> 0.853)``: the problem, what ran and how it ended, the objective."""
        obj = self.objective
        if self.solver is None:
            run, values = "analysis", f"{obj.initial:.6g}"
        else:
            s = self.solver
            how = "converged" if self.converged else "not converged"
            run = f"optimisation {how} ({s.status}, {s.iterations} iterations)"
            values = f"{obj.initial:.6g} -> " + ("not analysed" if obj.final is None else f"{obj.final:.6g}")
        extra = "".join(f", {name}" for name in ("search", "pareto", "certificate") if getattr(self, name) is not None)
        poses = f"{len(self.poses)} pose{'s' if len(self.poses) != 1 else ''}"
        return f"Result({self.problem!r}: {run}, {poses}, {obj.kind} {values}{extra})"

    @property
    def optimized(self) -> bool:
        return self.solver is not None

    @property
    def converged(self) -> bool:
        """IPOPT succeeded and the final design was re-analysed at every pose."""
        return bool(self.solver and self.solver.success and self.objective.final_error is None)
