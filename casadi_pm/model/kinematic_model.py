"""The symbolic kinematic model every later layer sees: pure CasADi, no I/O.

A front end (:mod:`.dh_loops`, :mod:`.hexapod`) produces a :class:`KinematicModel`:
unknowns ``theta`` (passive joints), actuators ``q``, design parameters ``p``, the closure
``F(theta, q, p) = 0`` and the outputs (platform point and rotation, leg joint centres).
Analysis, the NLP and code generation use only these fields, through the named
Functions of :mod:`.functions`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Tuple

import casadi as ca

from ..spec.schema import ROW_NAMES as SPEC_ROW_NAMES
from .rotations import gibbs_vector


@dataclass(frozen=True)
class KinematicModel:
    name: str
    unknown_names: Tuple[str, ...]
    actuator_names: Tuple[str, ...]
    design_names: Tuple[str, ...]
    theta: ca.SX  # (n, 1) passive joints
    q: ca.SX  # (m, 1) actuated joints
    p: ca.SX  # (d, 1) design variables
    closure: ca.SX  # (n, 1) F(theta, q, p), zero when assembled
    loop_products: tuple  # full 4x4 products, each == I when assembled (for checking)
    platform_point: ca.SX  # (3, 1) in the fixed frame
    platform_rotation: ca.SX  # (3, 3) direction cosines, the DC submatrix of M (eq. 5)
    base_centres: ca.SX  # (m, 3) joint centre of each leg on the base
    platform_centres: ca.SX  # (m, 3) joint centre of each leg on the platform
    euler: str  # convention of the orientation angles
    sample_ranges: Optional[tuple] = None  # (lo, hi) per unknown for multi-start; None: angles in [-pi, pi]
    periodic: Optional[tuple] = None  # per unknown: an angle (may be wrapped to (-pi, pi]); None: all are
    # (dF/dtheta, dF/dq) when the front end builds them cheaper than ca.jacobian (DH loops: by
    # screw theory, model/screw_jacobian.py); None: differentiated by CasADi
    closure_jacobian: Optional[tuple] = None
    # per closure row: its name (DH loops: "loop 2 t_x"; see ROW_NAMES) and whether the rank
    # check may drop it as redundant (a loop written as a bare list); None: all rows kept
    closure_labels: Optional[Tuple[str, ...]] = None
    droppable: Optional[Tuple[bool, ...]] = None
    # the task coordinates a platform pose prescribes (``platform.dof``, of OUTPUT_ROWS) when
    # the mechanism has fewer than six; None: all six (the pose equations P = P*, R = R*)
    task_dof: Optional[Tuple[str, ...]] = None

    @property
    def n_unknowns(self) -> int:
        return self.theta.numel()

    @property
    def n_actuators(self) -> int:
        return self.q.numel()


ROW_NAMES = SPEC_ROW_NAMES  # the six rows of :func:`loop_residual`, in order


def loop_residual(product3x4):
    """Six scalar closure equations from a compact 3x4 loop product ``[t | R]``.

    ``t = 0`` (3 equations) and the Gibbs (Cayley) rotation vector of ``R`` is zero
    (3 equations, :func:`~casadi_pm.model.rotations.gibbs_vector`).  Near ``R = I`` the
    linearisation is the identity on the six rigid-body motions: the six equations are
    independent and as well conditioned as the loop.  Unlike the bare skew part (zero for
    every half-turn as well) the Gibbs vector vanishes only at ``R = I``; it is undefined
    only at exact half-turns, which Newton and Levenberg-Marquardt are pushed away from.
    Solvers still check the full 4x4 loop product against ``I``.
    """
    return ca.vertcat(product3x4[:, 0], gibbs_vector(product3x4[:, 1:4]))
