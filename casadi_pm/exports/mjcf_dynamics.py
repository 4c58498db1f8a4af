"""The inertia, servo gains and solver settings of the MuJoCo export (:mod:`.mjcf`), scaled to
the machine so that a step of the actuator targets settles in a fixed, short simulated time
with the leg loops closed throughout, whatever the machine's size.

The problem has no inertia data, so the bodies get the mass of solid aluminium
(:data:`DENSITY`, per cubic length unit of the problem: kg/m^3 when lengths are in
metres) in the shapes drawn: the legs' capsules of the declared leg bodies
(``constraints.leg_clearance``: one ``radius`` from joint centre to joint centre, or a
``cylinder`` of its length and radius from the base joint and a ``rod`` to the platform
joint; else half the interference ``d_min``; else 2 % of the mean leg length) and the
platform a disc through its joint centres, as thick as a leg body's diameter.  The
timing below depends on none of those numbers: every gain is scaled by the masses.

Servo (per slide, a ``position`` actuator plus the slide's damping): the actuator's
reflected inertia (the slide's ``armature``: the motor and screw of a real leg) is
:data:`ARMATURE_RATIO` times the largest inertia the platform and the legs put on one
actuator at the analysed pose (the largest eigenvalue of ``J^T M J``, J = dX/dq, M the
platform's 6x6 inertia about P plus each leg's mass at its tip), so every mode of the
coupled mechanism has an inertia within 1/ARMATURE_RATIO of the heaviest one, m.  Then
``kp = m wn^2`` and the damping ``2 sqrt(kp m)``: critically damped at :data:`OMEGA_N`
for the heaviest mode, over-damped by at most sqrt(1 + 1/ARMATURE_RATIO) for the others.
A critically damped step leaves ``(1 + wn t) exp(-wn t)`` of itself: 1e-6 at wn t = 16.7,
0.28 s at wn = 60 rad/s.  The passive joints are undamped (a leg with a ball joint at both
ends may spin about its own axis; nothing excites it: |qvel| ends below 1e-11).

Loop closure: MuJoCo's equality constraints are soft: a connect violated by r is driven by
``a = (1 - d) a0 - d (b v + k r)``, k = 1/(d^2 tc^2) (``solref="tc 1"``, ``solimp`` d),
with the softness (1 - d)/d scaled by MuJoCo's estimate of the constraint's inverse inertia
(large for light legs carrying a heavy platform).  Hence d = 0.9999 (MuJoCo's largest)
and tc = 2 timesteps (its smallest; a smaller one is clamped), and the loop error is
largest just after a step, when the acceleration is (proportional to the step and to tc^2).
Measured on steps to another pose's actuator values of 1-15 % of the size (size = mean
leg length; the four machines below): at 0.5 ms the loops opened by 1-9e-5 of the size with
the implicitfast integrator, and about as much with Euler: both integrate the damping
implicitly after the constraint forces were solved for, which breaks the loops.  RK4
(explicit) at 0.2 ms: up to 2e-7; at :data:`TIMESTEP` = 0.1 ms: 3e-9 to 6e-8 (a step of
50 % of the size: 4e-8), with the platform within 1e-6 of the size of our direct
kinematics' pose after 0.26-0.30 s, alike on an H-811-class hexapod (0.09 m legs), the
paper's example, the 1 m workspace hexapod and a 5 m one (tests/oracles/test_mjcf.py).
The cost: 10,000 RK4 steps per simulated second, 2-4 s of wall time on a shared core.  The
Newton solver converges in one iteration while no stroke limit is hit (the equality rows
alone make a linear problem); its iteration limit and tolerance are a guard for the limits.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from ..errors import KinematicsError

DENSITY = 2700.0  # solid aluminium, mass per cubic length unit (kg/m^3 in metres)
OMEGA_N = 60.0  # rad/s: natural frequency of the heaviest servo mode (critically damped)
ARMATURE_RATIO = 10.0  # reflected actuator inertia / largest mechanism inertia on one actuator
TIMESTEP = 1e-4  # s: the loop error goes with the square of it (module docstring)
INTEGRATOR = "RK4"  # explicit: Euler and implicit(fast) integrate the damping implicitly, which opens the loops
LOOP_TIMECONST = 2 * TIMESTEP  # MuJoCo's smallest (solref timeconst >= 2 timesteps)
LOOP_IMPEDANCE = 0.9999  # MuJoCo's largest solimp d
SOLVER_ITERATIONS = 200
SOLVER_TOLERANCE = 1e-14
DEFAULT_RADIUS_FRACTION = 0.02  # leg radius / mean leg length when the problem declares no body


@dataclass(frozen=True)
class LegBody:
    """The declared body of every leg: a cylinder of ``cylinder_radius`` from the base joint
    (``cylinder_length`` long, or, if None, one capsule of that radius to the platform joint)
    and a rod of ``rod_radius`` to the platform joint."""

    cylinder_radius: float
    rod_radius: float
    cylinder_length: Optional[float] = None  # None: one capsule from joint to joint
    source: str = ""  # where the radii come from, for the file's comment

    @property
    def largest_radius(self) -> float:
        return max(self.cylinder_radius, self.rod_radius)

    def segments(self, length: float):
        """((z0, z1, radius) of the cylinder part, (z0, z1, radius) of the rod part) along a
        leg of ``length`` at the analysed pose, z from the base joint centre.  One capsule is
        drawn as two overlapping halves (the rod half slides in the cylinder half); a split
        body's rod starts halfway into the cylinder, so its hidden part covers extensions of
        up to half the cylinder's length."""
        if self.cylinder_length is None:
            return (0.0, 0.55 * length, self.cylinder_radius), (0.45 * length, length, self.rod_radius)
        cyl = self.cylinder_length
        return (0.0, cyl, self.cylinder_radius), (0.5 * min(cyl, length), length, self.rod_radius)


def leg_body(constraints, mean_length: float) -> LegBody:
    """The leg body declared by the problem's ``constraints`` (see the module docstring)."""
    lc = getattr(constraints, "leg_clearance", None)
    if lc is not None and lc.radius is not None:
        return LegBody(lc.radius, lc.radius, None, "constraints.leg_clearance.radius")
    if lc is not None:
        return LegBody(lc.cylinder_radius, lc.rod_radius, lc.cylinder_length, "constraints.leg_clearance cylinder/rod")
    inter = getattr(constraints, "interference", None)
    if inter is not None and inter.d_min:
        return LegBody(0.5 * inter.d_min, 0.5 * inter.d_min, None, "half constraints.interference.d_min")
    r = DEFAULT_RADIUS_FRACTION * mean_length
    return LegBody(r, r, None, f"no leg body in the problem: {DEFAULT_RADIUS_FRACTION:g} of the mean leg length")


def capsule_mass(z0: float, z1: float, radius: float) -> float:
    return DENSITY * np.pi * radius**2 * (abs(z1 - z0) + 4.0 / 3.0 * radius)


@dataclass(frozen=True)
class Disc:
    """A solid disc (base or platform) in the frame of the points it was fitted to."""

    centre: np.ndarray
    normal: np.ndarray  # unit
    radius: float
    thickness: float

    @property
    def mass(self) -> float:
        return DENSITY * np.pi * self.radius**2 * self.thickness

    def inertia(self, rotation) -> np.ndarray:
        """Inertia (3x3, about the centre) in the frame where the disc's frame has ``rotation``."""
        n = np.asarray(rotation, float) @ self.normal
        axial = 0.5 * self.mass * self.radius**2
        transverse = self.mass * (3 * self.radius**2 + self.thickness**2) / 12.0
        return transverse * np.eye(3) + (axial - transverse) * np.outer(n, n)


def fitted_disc(points, leg_radius: float) -> Disc:
    """The disc through ``points`` (best-fitting plane) reaching ``leg_radius`` beyond the
    farthest, as thick as a leg body's diameter."""
    pts = np.asarray(points, float)
    centre = pts.mean(axis=0)
    normal = np.linalg.svd(pts - centre)[2][-1]
    radius = float(np.max(np.linalg.norm(pts - centre, axis=1)))
    return Disc(centre, normal, radius + leg_radius, 2 * leg_radius)


def _skew(v) -> np.ndarray:
    x, y, z = v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


@dataclass(frozen=True)
class Servo:
    armature: float  # reflected actuator inertia of each slide
    kp: float  # position gain (force per unit of q)
    damping: float  # slide damping (force per unit of dq/dt)
    heaviest: float  # the largest mechanism inertia on one actuator (before the armature)


def servo(pose, body: LegBody, platform: Disc) -> Servo:
    """Gains of the slides (module docstring) at the analysed ``pose`` (a
    :class:`~casadi_pm.exports.mjcf.Pose`: platform point and rotation, legs with their
    joint centres and signs), for legs of ``body`` and the ``platform`` disc (platform frame)."""
    point, rot = np.asarray(pose.point, float), np.asarray(pose.rotation, float)

    def twist_to_velocity(x):  # velocity of the platform's point x from its twist (v_P, omega)
        return np.hstack([np.eye(3), -_skew(np.asarray(x, float) - point)])

    dq_dtwist = np.array(
        [leg.sign * (leg.tip - leg.base) / leg.length @ twist_to_velocity(leg.tip) for leg in pose.legs]
    )
    try:
        dtwist_dq = np.linalg.inv(dq_dtwist)
    except np.linalg.LinAlgError:
        raise KinematicsError(
            "the analysed pose is singular (dq/dX has no inverse): no servo gains to export"
        ) from None
    a_c = twist_to_velocity(point + rot @ platform.centre)
    inertia6 = platform.mass * a_c.T @ a_c
    inertia6[3:, 3:] += platform.inertia(rot)
    for leg in pose.legs:  # each leg's mass at its tip: an upper bound of its share
        a_t = twist_to_velocity(leg.tip)
        inertia6 += sum(capsule_mass(*part) for part in body.segments(leg.length)) * a_t.T @ a_t
    heaviest = float(np.max(np.linalg.eigvalsh(dtwist_dq.T @ inertia6 @ dtwist_dq)))
    armature = ARMATURE_RATIO * heaviest
    mass = armature + heaviest
    kp = mass * OMEGA_N**2
    damping = 2.0 * np.sqrt(kp * mass)
    return Servo(armature, kp, damping, heaviest)
