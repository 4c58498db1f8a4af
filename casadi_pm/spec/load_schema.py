"""The validated load case of a problem: leg stiffness, payload and leg bodies (read by
:mod:`.loads`), immutable dataclasses as the rest of :mod:`.schema`, which re-exports them."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Tuple

STANDARD_GRAVITY = (0.0, 0.0, -9.81)  # m/s^2, base frame


@dataclass(frozen=True)
class Stiffness:
    """Axial leg stiffness: ``k`` per leg (N per the file's length unit), or ``ea`` per leg
    (E A in N: k_i = E A_i / L_i at each pose)."""

    k: Optional[Tuple[float, ...]] = None
    ea: Optional[Tuple[float, ...]] = None
    given: str = "k"  # "k" or "E, area": what the file wrote (for the report)
    # the axial stiffness of a leg's two joints together (N per length unit), in series with the
    # leg: 1 / k_eff = 1 / k_leg + 1 / k_joint (precision/stiffness.py); None: rigid joints
    joint_k: Optional[Tuple[float, ...]] = None

    @property
    def per_length(self) -> bool:
        return self.ea is not None


@dataclass(frozen=True)
class LegBodies:
    """``payload.leg_mass: {cylinder, piston}``: each leg as two rigid bodies rotating about its
    base joint (precision/leg_bodies.py), one tuple entry per leg.  The cylinder turns with the
    leg about the base joint, its centre of mass ``cylinder_com`` from the base joint centre
    along the leg; the piston slides in it and ends at the platform joint, its centre of mass
    ``piston_com`` from the platform joint centre along the leg.  Inertias are the transverse
    moments about each body's own centre of mass (spin about the leg axis neglected)."""

    cylinder_mass: Tuple[float, ...]  # kg
    cylinder_com: Tuple[float, ...]  # length unit, from the base joint centre
    cylinder_inertia: Tuple[float, ...]  # kg (length unit)^2, transverse, about its centre of mass
    piston_mass: Tuple[float, ...]
    piston_com: Tuple[float, ...]  # length unit, from the platform joint centre
    piston_inertia: Tuple[float, ...]
    given: str = "rods"  # "rods" (uniform slender rods of given lengths) or "com, inertia": for the report

    @property
    def total_mass(self) -> Tuple[float, ...]:
        """kg per leg (cylinder and piston)."""
        return tuple(a + b for a, b in zip(self.cylinder_mass, self.piston_mass))


@dataclass(frozen=True)
class Payload:
    """A rigid payload fixed to the platform; the legs are massless unless ``leg_mass`` (then in
    the statics, the dynamics and the frequencies: precision/leg_masses.py) or ``leg_bodies``
    (the statics and the frequencies: precision/leg_bodies.py)."""

    mass: float  # kg
    center_of_mass: Tuple[float, float, float] = (0.0, 0.0, 0.0)  # platform frame, file length unit
    inertia: Tuple[Tuple[float, ...], ...] = ((0.0,) * 3,) * 3  # kg (length unit)^2 about the CoM, platform frame
    gravity: Tuple[float, float, float] = STANDARD_GRAVITY  # m/s^2, base frame
    # kg per leg, lumped at the midpoint of its joint centres (precision/leg_masses.py); the
    # dynamics only (None: massless legs)
    leg_mass: Optional[Tuple[float, ...]] = None
    # payload.leg_mass written as {cylinder, piston}: each leg two rigid bodies about its base joint
    # (precision/leg_bodies.py); then leg_mass is None
    leg_bodies: Optional[LegBodies] = None

    @property
    def weight(self) -> Tuple[float, float, float]:
        """m g in N, base frame."""
        return tuple(self.mass * g for g in self.gravity)  # type: ignore[return-value]
