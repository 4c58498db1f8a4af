"""result.json's angles in the problem file's angle unit.

Inside, every angle is in radians: the Euler angles of each mode, the crank angles of a
rotary actuator, the revolute joints.  A file written in degrees (``units: {angle: deg}``)
gets them in degrees in result.json, as its lengths are in its length unit: the
:class:`~.types.Result` keeps radians (the report, the plots and Python users read those),
and its ``value_units`` section (:func:`casadi_pm.results.units.value_units`) says per
actuator and per joint what ``to_dict`` writes.  Each Euler angle record of a degree file
carries ``unit: deg`` itself (:class:`~.types.EulerAngles`).

What stays per radian whatever the file says: the Jacobians and the objective (their
columns are per radian of a rotary actuator, their orientation rows radians), the error
bounds and budgets of the orientation rows, and the loads' rotations; ``value_units``
says so in its ``per_radian`` entry.
"""

from __future__ import annotations

import math

DEG = 180.0 / math.pi


def _scales(units: dict, key: str, factor: float = DEG) -> dict:
    """name -> ``factor`` (radians to the written unit) for the names written in degrees."""
    return {n: factor for n, u in (units.get(key) or {}).items() if u == "deg"}


def _convert(values, scales):
    """A name -> value mapping with the names of ``scales`` multiplied (a copy)."""
    if not isinstance(values, dict) or not scales:
        return values
    return {n: v * scales[n] if n in scales and isinstance(v, (int, float)) else v for n, v in values.items()}


def _convert_mode(mode, acts, joints):
    if not isinstance(mode, dict):
        return mode
    out = dict(mode)
    if "actuators" in out:
        out["actuators"] = _convert(out["actuators"], acts)
    if "joints" in out:
        out["joints"] = _convert(out["joints"], joints)
    return out


def _convert_design(record, acts, joints):
    """A pose's record of one design: its modes, or a singular pose's actuators."""
    if not isinstance(record, dict):
        return record
    out = dict(record)
    if isinstance(out.get("modes"), list):
        out["modes"] = [_convert_mode(m, acts, joints) for m in out["modes"]]
    if "actuators" in out:  # a singular pose: the configuration inverse kinematics reached
        out["actuators"] = _convert(out["actuators"], acts)
    return out


def write_angles(out: dict, units: dict, factor: float = DEG) -> dict:
    """The result.json mapping ``out`` (radians) with the actuators and joints that ``units``
    (the ``value_units`` section) writes in degrees converted: every pose's ``q``, every
    mode's ``actuators`` and ``joints``, a singular pose's ``actuators`` and the
    ``constraints.stroke`` rows.  ``out`` is not modified (``factor`` 1/DEG: the way back)."""
    acts, joints = _scales(units, "actuators", factor), _scales(units, "joints", factor)
    if not acts and not joints:
        return out
    order = list((units.get("actuators") or {}).keys())
    factors = [acts.get(n, 1.0) for n in order]
    out = dict(out)
    poses = []
    for pose in out.get("poses") or []:
        pose = dict(pose)
        if isinstance(pose.get("q"), list) and len(pose["q"]) == len(factors):
            pose["q"] = [v * f if isinstance(v, (int, float)) else v for v, f in zip(pose["q"], factors)]
        for tag in ("initial", "final"):
            if tag in pose:
                pose[tag] = _convert_design(pose[tag], acts, joints)
        poses.append(pose)
    if "poses" in out:
        out["poses"] = poses
    cons = out.get("constraints")
    if isinstance(cons, dict) and isinstance(cons.get("stroke"), list) and len(cons["stroke"]) == len(factors):
        out["constraints"] = {
            **cons,
            "stroke": [
                [v * f for v in row] if isinstance(row, list) else row for row, f in zip(cons["stroke"], factors)
            ],
        }
    return out


def _euler_in_radians(x):
    """Every Euler angle record below ``x`` with ``unit: deg`` back in radians (the key dropped)."""
    if isinstance(x, dict):
        if x.get("unit") == "deg" and {"convention", "phi", "psi", "theta"} <= set(x):
            return {k: math.radians(v) if k in ("phi", "psi", "theta") else v for k, v in x.items() if k != "unit"}
        return {k: _euler_in_radians(v) for k, v in x.items()}
    if isinstance(x, list) and x and isinstance(x[0], (dict, list)):
        return [_euler_in_radians(v) for v in x]
    return x


def angles_in_radians(data: dict) -> dict:
    """A result.json mapping (as :func:`json.load` reads it) with every angle in radians, as
    the :class:`~.types.Result` holds them: the inverse of what ``to_dict`` writes for a
    degree file (a file without ``value_units``, written before it existed, is radians)."""
    units = data.get("value_units") or {}
    return _euler_in_radians(write_angles(data, units, 1.0 / DEG))
