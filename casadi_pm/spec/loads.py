"""``stiffness:`` and ``payload:`` of a problem file: what the platform carries and how stiff
its legs are (precision under load, :mod:`casadi_pm.precision.stiffness`).

    stiffness:
      leg: {k: 2.0e7}                    # N/m, one value for every leg or a list of one per leg
      # leg: {E: 210e9, area: 1.2e-4}    # Pa and m^2 (each a number or a list): k_i = E A / L_i
      joints: {k: 5.0e8}                 # optional, N/m: a leg's two joints together along its axis,
                                         #   in series with it: 1 / k_eff = 1 / k_leg + 1 / k_joints
    payload:
      mass: 300                          # kg
      center_of_mass: [0, 0, 150]        # platform frame, the file's length unit
      inertia: [40, 40, 60, 0, 0, 0]     # kg m^2 about the CoM, platform frame: [Ixx, Iyy, Izz,
                                         #   Ixy, Ixz, Iyz] or a 3 x 3 matrix
      gravity: [0, 0, -9.81]             # m/s^2 in the base frame (the default)
      leg_mass: 12                       # optional, kg per leg (or a list): a point mass at the
                                         #   midpoint of its joint centres: its weight in the
                                         #   static forces, its inertia in the dynamics and the
                                         #   natural frequencies (precision/leg_masses.py)
      # leg_mass:                        # or each leg two rigid bodies about its base joint
      #   cylinder: {mass: 8, length: 600}   # uniform slender rod from the base joint (length unit)
      #   piston: {mass: 4, length: 500}     # uniform slender rod ending at the platform joint
      #   # or per body {mass, com, inertia}: com from the body's joint along the leg (length
      #   # unit), inertia kg m^2 transverse about its centre of mass (precision/leg_bodies.py)

Units: forces are newtons and masses kilograms whatever the file's length unit; every
quantity written per metre is SI as written (k in N/m, E in Pa, area in m^2, inertia in
kg m^2, gravity in m/s^2) and converted here, once, into the file's length unit (k in N
per length unit, inertia in kg (length unit)^2); E A is a force (N) and needs no
conversion, so k_i = E A / L_i with L_i the leg length in the file's unit is N per length
unit too.  The centre of mass is a position: the file's length unit.  Everything casadi_pm
computes from these is then in N, the file's length unit and rad (natural frequencies in
Hz, converted back to SI where they are formed).

E and area need the leg length at each pose: the actuator value of a hexapod leg (leg
length = sign (q + offset)).  A ``dh_loops`` actuator is not known to be a leg length (a
revolute actuator, or a prismatic joint that is not the whole leg), so there E and area
are refused: give ``k``.
"""

from __future__ import annotations

import math
from typing import Optional

from ..errors import ProblemError
from . import magnitudes
from .checks import found, mapping, number, show, vector
from .load_schema import STANDARD_GRAVITY, LegBodies, Payload, Stiffness
from .units import LENGTH_UNITS, Units

# the largest magnitude of a mass, stiffness, E, area, inertia or acceleration as written: beyond
# it products such as the payload's moment overflow (every physical one is far below)
MAX_QUANTITY = 1e20


def _bounded(value: float, path: str) -> float:
    if not abs(value) <= MAX_QUANTITY:
        raise ProblemError(path, f"{value:g} is out of any meaningful range (at most {MAX_QUANTITY:g} in magnitude)")
    return value


def _per_leg(value, path, n_act, positive=True) -> tuple:
    """A number for every leg, or a list of one per leg, each finite and > 0."""
    if isinstance(value, list):
        if len(value) != n_act:
            raise ProblemError(path, f"expected one number per leg ({n_act}) or one for all, found {found(value)}")
        return tuple(
            _bounded(number(v, f"{path}[{i}]", positive=positive), f"{path}[{i}]") for i, v in enumerate(value)
        )
    return (_bounded(number(value, path, positive=positive), path),) * n_act


# what a parallel manipulator's legs have, as written in SI: outside it, a unit slip is likely
# (said once on stderr, not refused: a flexure stage or a giant platform may be outside)
K_PLAUSIBLE = (1e4, 1e11)  # N/m: 10 N/mm .. 1e8 N/mm
E_PLAUSIBLE = (1e8, 1e12)  # Pa: polymers to steels and beyond
AREA_PLAUSIBLE = (1e-8, 1e-1)  # m^2: 0.01 mm^2 .. 0.1 m^2


def _plausible(values, path: str, bounds: tuple, unit: str, slip: str) -> None:
    lo, hi = bounds
    odd = [v for v in values if not lo <= v <= hi]
    if odd:
        from ..notices import notice

        notice(
            f"warning: {path}: {odd[0]:g} {unit} is outside what a parallel manipulator's legs have "
            f"({lo:g} .. {hi:g} {unit}); values here are SI as written ({slip}?)"
        )


def stiffness(node, n_act: int, model: str, unit: Units) -> Optional[Stiffness]:
    """``stiffness: {leg: {k} | {E, area}, joints: {k}}``, or None when absent."""
    if node is None:
        return None
    mapping(node, "stiffness", ("leg",), ("joints",))
    metres = LENGTH_UNITS[unit.length]
    joint_k = None
    if node.get("joints") is not None:
        path = "stiffness.joints"
        mapping(node["joints"], path, ("k",))
        joint_k = _per_leg(node["joints"]["k"], f"{path}.k", n_act)
        _plausible(joint_k, f"{path}.k", K_PLAUSIBLE, "N/m", "a joint of N/mm written as N/m is 1000 times too soft")
        joint_k = tuple(v * metres for v in joint_k)
    leg = node["leg"]
    path = "stiffness.leg"
    mapping(leg, path, (), ("k", "E", "area"))
    if ("k" in leg) == ("E" in leg or "area" in leg):
        raise ProblemError(path, "give either k (N/m) or E (Pa) and area (m^2), found " + show(sorted(leg)))
    if "k" in leg:  # N/m -> N per length unit
        k = _per_leg(leg["k"], f"{path}.k", n_act)
        _plausible(k, f"{path}.k", K_PLAUSIBLE, "N/m", "a leg of N/mm written as N/m is 1000 times too soft")
        return Stiffness(k=tuple(v * metres for v in k), joint_k=joint_k)
    for key in ("E", "area"):
        if key not in leg:
            raise ProblemError(f"{path}.{key}", "required key is missing (E and area go together)")
    if model != "hexapod":
        raise ProblemError(
            path,
            "E and area give k = E A / L with L the leg length, which is the actuator value of a hexapod leg "
            "(model: hexapod); a dh_loops actuator is not known to be a leg length (revolute, or not the whole "
            "leg): give k (N/m) per leg",
        )
    e_mod, area = _per_leg(leg["E"], f"{path}.E", n_act), _per_leg(leg["area"], f"{path}.area", n_act)
    _plausible(e_mod, f"{path}.E", E_PLAUSIBLE, "Pa", "E in MPa or GPa written as Pa")
    _plausible(area, f"{path}.area", AREA_PLAUSIBLE, "m^2", "an area in mm^2 written as m^2 is 1e6 times too large")
    return Stiffness(ea=tuple(e * a for e, a in zip(e_mod, area)), given="E, area", joint_k=joint_k)


def _inertia(value, path, metres) -> tuple:
    """3 x 3 or [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] in kg m^2 -> 3 x 3 in kg (length unit)^2;
    symmetric and positive semidefinite (principal moments >= 0, triangle inequality)."""
    if isinstance(value, list) and len(value) == 3 and all(isinstance(r, list) for r in value):
        rows = [vector(r, f"{path}[{i}]", 3) for i, r in enumerate(value)]
        for i in range(3):
            for j in range(i):
                if not math.isclose(rows[i][j], rows[j][i], rel_tol=1e-9, abs_tol=1e-12):
                    raise ProblemError(
                        f"{path}[{i}][{j}]", f"the inertia matrix must be symmetric: {rows[i][j]} != {rows[j][i]}"
                    )
    elif isinstance(value, list) and len(value) == 6:
        xx, yy, zz, xy, xz, yz = vector(value, path, 6)
        rows = [(xx, xy, xz), (xy, yy, yz), (xz, yz, zz)]
    else:
        raise ProblemError(
            path, f"expected a 3 x 3 matrix or [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] (kg m^2), found {found(value)}"
        )
    from numpy.linalg import eigvalsh  # principal moments: >= 0 and each at most the sum of the others

    for i, r in enumerate(rows):
        for j, v in enumerate(r):
            _bounded(v, f"{path}[{i}][{j}]" if isinstance(value[0], list) else path)
    principal = eigvalsh(rows)
    scale = max(abs(float(principal[-1])), 1e-300)
    if principal[0] < -1e-9 * scale or principal[2] > principal[0] + principal[1] + 1e-9 * scale:
        raise ProblemError(
            path,
            f"not the inertia of a body: principal moments {', '.join(f'{v:.6g}' for v in principal)} kg m^2 "
            "(each must be >= 0 and at most the sum of the other two)",
        )
    return tuple(tuple(v / metres**2 for v in r) for r in rows)


def payload(node, unit: Units, n_act: int = 0) -> Optional[Payload]:
    """``payload: {mass, center_of_mass, inertia, gravity, leg_mass}`` (mass required), or None."""
    if node is None:
        return None
    mapping(node, "payload", ("mass",), ("center_of_mass", "inertia", "gravity", "leg_mass"))
    legs, bodies = None, None
    if isinstance(node.get("leg_mass"), dict):
        bodies = leg_bodies(node["leg_mass"], "payload.leg_mass", n_act, LENGTH_UNITS[unit.length])
    elif node.get("leg_mass") is not None:
        legs = _per_leg(node["leg_mass"], "payload.leg_mass", n_act)
    mass = _bounded(number(node["mass"], "payload.mass", positive=True), "payload.mass")
    com = magnitudes.lengths(
        vector(node.get("center_of_mass", [0, 0, 0]), "payload.center_of_mass", 3), "payload.center_of_mass"
    )
    inertia = _inertia(node["inertia"], "payload.inertia", LENGTH_UNITS[unit.length]) if "inertia" in node else None
    gravity = vector(node.get("gravity", list(STANDARD_GRAVITY)), "payload.gravity", 3)
    for i, g in enumerate(gravity):
        _bounded(g, f"payload.gravity[{i}]")
    return Payload(mass, com, inertia or Payload.inertia, gravity, legs, bodies)


# what each body of ``payload.leg_mass: {cylinder, piston}`` may say: a uniform slender rod, or its
# centre of mass and transverse inertia as given
BODY_FORMS = (("mass", "length"), ("mass", "com", "inertia"))


def leg_bodies(node, path: str, n_act: int, metres: float) -> LegBodies:
    """``{cylinder: {...}, piston: {...}}`` (either may be left out: a massless part), each
    ``{mass, length}`` (a uniform slender rod: centre of mass at length / 2 from its joint,
    transverse inertia m length^2 / 12) or ``{mass, com, inertia}`` (com from its joint along the
    leg in the length unit, inertia in kg m^2 about its centre of mass); each value one or per leg."""
    mapping(node, path, (), ("cylinder", "piston"))
    if not node:
        raise ProblemError(
            path, "give cylinder: {mass, length} and/or piston: {mass, length} (or {mass, com, inertia})"
        )
    parts, forms = {}, set()
    for part in ("cylinder", "piston"):
        sub = node.get(part)
        if sub is None:
            parts[part] = ((0.0,) * n_act,) * 3
            continue
        where = f"{path}.{part}"
        mapping(sub, where, ("mass",), ("length", "com", "inertia"))
        keys = tuple(k for k in ("mass", "length", "com", "inertia") if k in sub)
        if keys not in BODY_FORMS:
            raise ProblemError(
                where,
                f"give {{mass, length}} (a uniform slender rod) or {{mass, com, inertia}}, found {show(sorted(sub))}",
            )
        mass = _per_leg(sub["mass"], f"{where}.mass", n_act)
        if "length" in sub:
            length = _per_leg(sub["length"], f"{where}.length", n_act)
            com = tuple(v / 2 for v in length)
            inertia = tuple(m * v**2 / 12 for m, v in zip(mass, length))
            forms.add("rods")
        else:
            com = _nonnegative(sub["com"], f"{where}.com", n_act)
            inertia = tuple(v / metres**2 for v in _nonnegative(sub["inertia"], f"{where}.inertia", n_act))
            forms.add("com, inertia")
        parts[part] = (mass, com, inertia)
    (cm, cc, ci), (pm, pc, pi) = parts["cylinder"], parts["piston"]
    return LegBodies(cm, cc, ci, pm, pc, pi, given=" and ".join(sorted(forms)))


def _nonnegative(value, path: str, n_act: int) -> tuple:
    out = _per_leg(value, path, n_act, positive=False)
    for i, v in enumerate(out):
        if v < 0:
            raise ProblemError(path if not isinstance(value, list) else f"{path}[{i}]", f"expected >= 0, found {v:g}")
    return out


def check(problem) -> None:
    """What the objective and the constraints need from these sections, and where a leg
    stiffness cannot be axial (a revolute DH actuator)."""
    c, o = problem.constraints, problem.objective
    if problem.stiffness is not None and problem.model == "dh_loops":
        for name in problem.actuators:
            for mat in problem.mechanism.matrices.values():
                if name in mat.theta.names:
                    raise ProblemError(
                        "stiffness.leg",
                        f"actuator {name} is revolute (in the theta of {mat.name}): an axial leg stiffness "
                        "(N/m) does not apply to it",
                    )
    needs_k = [("objective.kind", o.kind == "compliance"), ("constraints.max_deflection", c.max_deflection is not None)]
    for path, used in needs_k:
        if used and problem.stiffness is None:
            raise ProblemError(path, "a deflection needs the legs' stiffness: add stiffness: {leg: {k: N/m}}")
    wrench = problem.payload is not None or any(problem.load.force) or any(problem.load.moment)
    needs_w = needs_k + [("constraints.max_leg_force", c.max_leg_force is not None)]
    for path, used in needs_w:
        if used and not wrench:
            raise ProblemError(path, "there is nothing to carry: add payload: {mass, ...} or a non-zero load")
    if o.kind == "dynamic_force":  # precision/dynamics.py: the samples' Newton-Euler wrenches
        if problem.trajectory_times is None:
            raise ProblemError(
                "objective.kind",
                "dynamic_force minimises the leg forces along a timed trajectory: give workspace.trajectory "
                "with duration",
            )
        if problem.payload is None:
            raise ProblemError("objective.kind", "dynamic_force needs the moving mass: add payload: {mass, ...}")
    if c.min_frequency is not None:
        path = "constraints.min_frequency"
        if problem.stiffness is None:
            raise ProblemError(path, "a natural frequency needs the legs' stiffness: add stiffness: {leg: {k: N/m}}")
        if problem.payload is None:
            raise ProblemError(path, "a natural frequency needs the moving mass: add payload: {mass, inertia, ...}")
        if len(problem.actuators) != 6:
            raise ProblemError(
                path,
                f"the frequency rows need six actuators (a square twist Jacobian), found {len(problem.actuators)}",
            )
    pay = problem.payload
    if pay is not None and (pay.leg_mass is not None or pay.leg_bodies is not None):
        path = "payload.leg_mass"
        if problem.model != "hexapod":
            raise ProblemError(path, "a leg mass sits between a leg's joint centres: a hexapod's (model: hexapod)")
    if pay is not None and pay.leg_bodies is not None and problem.trajectory_times is not None:
        raise ProblemError(
            "payload.leg_mass",
            "legs as cylinder and piston bodies are modelled in the statics and the natural frequencies, not yet in "
            "the dynamics of a timed trajectory (workspace.trajectory.duration): give leg_mass as kg per leg (the "
            "midpoint point mass), or drop the duration",
        )
