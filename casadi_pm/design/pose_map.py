"""A hexapod's closed-form maps over the platform pose, for a fixed design.

For a 6-UPS (SPS, UPU, ...) hexapod everything the design is judged by is a closed-form
function of the platform pose ``x = (X, Y, Z, phi, psi, theta)`` (the platform point and
the problem's Euler angles): the actuator values ``q(x) = sign_k |t + R c_k - b_k| -
offset_k``, their derivative ``A(x) = dq/dx`` (6 x 6), the platform Jacobian
``J(x) = A(x)^-1 = dx/dq`` whose entries are the objective, and the joint-cone cosines.
The DH-chain analysis reaches the same numbers through the closure equations; these maps
are what a continuous workspace needs: worst poses are searched over ``x`` by local
maximisation (design/box_exchange.py) and bounded over boxes of ``x`` by interval
arithmetic (certify/), neither of which can go through a Newton solve.

Each :class:`PoseMap` builds its CasADi Functions once (SX, so they can be walked
instruction by instruction); inputs are always ``(p, x)`` with ``p`` the design vector.
"""

from __future__ import annotations

from functools import cached_property

import casadi as ca
import numpy as np

from ..model.rotations import rotation
from .joint_cones import cone_rows
from .objectives import objective_entries, pose_state
from .reachability import leg_joints


class PoseMap:
    """The closed-form maps of one hexapod problem (``problem.model == "hexapod"``)."""

    def __init__(self, problem):
        if problem.model != "hexapod":
            raise ValueError("closed-form pose maps exist for model: hexapod only")
        self.problem = problem
        self.n_act = len(problem.mechanism.legs)
        self.p = ca.SX.sym("p", len(problem.design))
        self.x = ca.SX.sym("x", 6)
        rot = rotation([self.x[3], self.x[4], self.x[5]], problem.platform.euler)
        b, c = leg_joints(problem)(self.p, self.x[:3], ca.vec(rot))
        self._rot, self._base, self._plat = rot, b, c
        q = [ca.norm_2(c[:, k] - b[:, k]) * leg.sign - leg.offset for k, leg in enumerate(problem.mechanism.legs)]
        self._q = ca.vertcat(*q)
        self._a = ca.jacobian(self._q, self.x)

    def _function(self, name, out, out_name) -> ca.Function:
        return ca.Function(name, [self.p, self.x], [out], ["p", "x"], [out_name])

    @cached_property
    def actuators(self) -> ca.Function:
        """``actuators(p, x) -> q`` (m): the actuator values at pose ``x``."""
        return self._function("pose_actuators", self._q, "q")

    @cached_property
    def inverse_jacobian(self) -> ca.Function:
        """``inverse_jacobian(p, x) -> A`` (m x 6): dq/dx, the inverse of the platform Jacobian."""
        return self._function("pose_inverse_jacobian", self._a, "A")

    @cached_property
    def entries(self) -> ca.Function:
        """``entries(p, x) -> e``: the objective entries (design/objectives.py) of J = A^-1."""
        jac = ca.solve(self._a, ca.SX.eye(self.n_act))
        state = pose_state(self.problem, self._q, self._rot, self.x[3:])
        e = objective_entries(jac, self.problem.objective, self.problem.load, state)
        return self._function("pose_entries", e, "e")

    @cached_property
    def entries_jacobian(self) -> ca.Function:
        """``entries_jacobian(p, x) -> de`` (n_entries x 6): de/dx, for the worst-pose search."""
        e = self.entries(self.p, self.x)
        return self._function("pose_entries_jacobian", ca.jacobian(e, self.x), "de")

    @cached_property
    def cones_jacobian(self) -> ca.Function:
        """``cones_jacobian(p, x) -> dg`` (n_cones x 6): dg/dx, for the worst-pose search."""
        g = self.cones(self.p, self.x)
        return self._function("pose_cones_jacobian", ca.jacobian(g, self.x), "dg")

    @cached_property
    def cones(self) -> ca.Function:
        """``cones(p, x) -> g``: per joint cone, u.n/|u| - cos(max angle) (>= 0 inside)."""
        cones = self.problem.constraints.joint_cones
        rows = cone_rows(cones, self._rot, self._base.T, self._plat.T) if cones else []
        return self._function("pose_cones", ca.vertcat(*rows) if rows else ca.SX(0, 1), "g")

    @cached_property
    def joints(self) -> ca.Function:
        """``joints(p, x) -> (b, c)``: base and platform joint centres (3 x m each)."""
        return ca.Function("pose_joints", [self.p, self.x], [self._base, self._plat], ["p", "x"], ["b", "c"])

    def stroke_slack(self, q) -> np.ndarray:
        """Relative slack of actuator values ``q`` (m x K) in their strokes: min over the
        legs of min(q - lo, hi - q) / (hi - lo) per pose (negative: outside)."""
        lo, hi = np.array(self.problem.constraints.stroke, float).T
        q = np.asarray(q, float)
        return np.min(np.minimum(q - lo[:, None], hi[:, None] - q) / (hi - lo)[:, None], axis=0)


def pose_vector(pose) -> np.ndarray:
    """``x`` of a :class:`~casadi_pm.spec.schema.PlatformPose`: point then Euler angles."""
    return np.concatenate([np.asarray(pose.point, float), np.asarray(pose.euler, float)])
