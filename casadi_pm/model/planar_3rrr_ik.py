"""The planar 3-RRR's inverse kinematics in closed form, as the initial configuration of a
platform pose.

A ``model: planar_3rrr`` problem (:mod:`casadi_pm.spec.planar_3rrr`) moves its platform in
the plane: a platform pose prescribes X, Y and phi (``platform.dof: [X, Y, phi]``; z and
the tilts are refused where the pose is read, :mod:`casadi_pm.spec.workspace`).  At a pose
the platform points are B_k = t + R(phi) b_k; leg k's elbow C_k is where the circle about
A_k (radius ``proximal``) meets the one about B_k (radius ``distal``), on the working
mode's branch :data:`ELBOW`; then the template's joints are the links' absolute angles
apart: q_k = angle(C_k - A_k) (the crank angle is absolute), e_k = angle(B_k - C_k) - q_k,
p_k = phi - angle(B_k - C_k) (:mod:`casadi_pm.spec.planar_3rrr`'s DH chain).  Base and
platform points and the link lengths are read from the template's DH matrices at the
design.

The working mode (:data:`ELBOW`): every elbow to the left of its leg's line A_k -> B_k,
(B_k - A_k) x (C_k - A_k) > 0 (z component), the branch the shipped problems/planar_3rrr.yaml
is analysed in (its first crank pose, (-33.2, 74.15, -165.11) deg, is this branch's inverse
kinematics at its first platform point (20, 10, 0) mm).  ELBOW = -1 puts every elbow right
of its line: another assembly of the same pose.  A named working mode
(``planar_3rrr.elbows``, numeric/working_mode.py) picks each leg's branch instead: ``+`` (crank
x distal link > 0) is right of A_k -> B_k, ``-`` left.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import AssemblyError
from .dh_chase import DHChain, platform_frame

ELBOW = 1  # every leg's elbow left of A_k -> B_k (module docstring)


class RRRGeometry(DHChain):
    """The 3-RRR template at one design: base and platform points, link lengths."""

    def points(self) -> tuple:
        """(A (3, 2) in the base frame, b (3, 2) in the platform frame)."""
        f = self.field
        a = [(f("R1_ax", "a"), f("R1_ay", "a"))] + [(-f(f"W{k}_ay", "a"), -f(f"W{k}_A", "a")) for k in (2, 3)]
        b = [(-f("R1_P", "a"), -f("R1_B", "a"))] + [(f(f"W{k}_x", "a"), f(f"W{k}_P", "a")) for k in (2, 3)]
        return np.array(a), np.array(b)

    def lengths(self) -> tuple:
        """(proximal, distal)."""
        return self.field("R1_A", "a"), self.field("R1_E", "a")

    def actuator(self, k) -> str:
        (name,) = self.matrices["R1_A" if k == 1 else f"W{k}_A"].theta.names & self.variables
        return name

    def configuration(self, point, rot, elbows=(ELBOW,) * 3) -> tuple:
        """(theta, q) of the platform pose (point, rot) with leg k's elbow on branch
        ``elbows[k - 1]`` (+1 left of A_k -> B_k); AssemblyError naming the leg whose links
        cannot reach."""
        tp = platform_frame(point, rot, self.platform_point)
        base, plat = self.points()
        proximal, distal = self.lengths()
        phi = math.atan2(tp[1, 0], tp[0, 0])
        values: dict = {}
        q = np.zeros(3)
        for k in range(1, 4):
            a = base[k - 1]
            b = tp[:2, :2] @ plat[k - 1] + tp[:2, 3]
            d = float(np.linalg.norm(b - a))
            along = (proximal**2 - distal**2 + d * d) / (2 * d) if d > 0 else math.inf
            h2 = proximal**2 - along**2
            if not h2 >= 0:
                raise AssemblyError(
                    f"planar_3rrr inverse kinematics: leg {k}'s links ({proximal:.6g}, {distal:.6g}) cannot reach "
                    f"its platform point {np.array2string(b, precision=6)} from its base point "
                    f"{np.array2string(a, precision=6)} ({d:.6g} apart): the pose is beyond this design's reach"
                )
            e = (b - a) / d
            left = np.array([-e[1], e[0]])
            c = a + along * e + elbows[k - 1] * math.sqrt(h2) * left
            q[k - 1] = math.atan2(c[1] - a[1], c[0] - a[0])
            delta = math.atan2(b[1] - c[1], b[0] - c[0])
            values[self.actuator(k)] = q[k - 1]
            values[f"e_{k}"] = math.remainder(delta - q[k - 1], 2 * math.pi)
            values[f"p_{k}"] = math.remainder(phi - delta, 2 * math.pi)
        return self.theta(values), q


def initial_configuration(problem, point, rot, design) -> tuple:
    """(theta, q) of the working mode at the platform pose (point, rot): the named one
    (``planar_3rrr.elbows``: + right of A_k -> B_k, so the branch is minus the sign) or
    :data:`ELBOW` on every leg."""
    named = dict(getattr(problem, "working_mode", None) or ())
    elbows = tuple(-named[f"e_{k}"] for k in (1, 2, 3)) if named else (ELBOW,) * 3
    return RRRGeometry(problem, design).configuration(point, rot, elbows)
