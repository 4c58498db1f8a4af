"""The calibrated problem file's mapping (calibrated.yaml): the drawing plus the identified
deviations, a fixed geometry (hexapod: explicit legs, offsets and the platform point; DH
loops: each field ``+ (deviation)``, the design variables as parameters)."""

from __future__ import annotations

import numpy as np

from ...model.geometric_errors import DH_FIELDS
from .model import IdentificationModel, nominal_geometry
from .result import CalibrationResult


def calibrated_mapping(problem, raw: dict, result: CalibrationResult) -> dict:
    """The problem mapping of the calibrated machine, a fixed geometry (the search dropped).

    Hexapod: explicit ``legs:`` with the identified joint coordinates (a ``semi_regular``
    layout becomes explicit legs), ``offsets`` the drawing's plus the identified leg offsets,
    ``platform.point`` with its deviation; design variables evaluated at their initial values
    and dropped with the parameters.  DH loops: each DH field with a deviation becomes
    ``<drawing's expression> + deviation``; the design variables become parameters with their
    initial values (the fields are expressions of them)."""
    im = IdentificationModel(problem)
    e = np.zeros(len(im.names))
    for n, v in zip(result.parameters, result.estimate):
        e[im.names.index(n)] = v
    dropped = ("extends", "design", "parameters", "search")
    data = {k: v for k, v in raw.items() if k not in dropped}
    data["name"] = f"{problem.name}_calibrated"
    data["description"] = (
        f"{problem.name} with the geometric deviations identified by pm-calibrate from {result.n_measurements} "
        f"{'full-pose' if result.kind == 'pose' else 'point'} measurements (rank {result.rank} of "
        f"{len(result.parameters)} parameters)."
    )
    dev = {n: float(v) for n, v in zip(im.names, e)}  # plain floats: YAML cannot write NumPy's
    platform = dict(raw.get("platform") or {})
    if im.kind == "dh_loops":
        data = {k: v for k, v in data.items() if k not in ("matrices", "platform")}
        fixed = {d.name: float(d.initial) for d in problem.design}
        data["parameters"] = {**fixed, **(raw.get("parameters") or {})}  # the fixed design first: it is used
        data["matrices"] = {
            m: {f: _plus(fields.get(f, 0), dev[f"{m}.{f}"]) for f in DH_FIELDS if f in fields or dev[f"{m}.{f}"] != 0.0}
            for m, fields in (raw.get("matrices") or {}).items()
        }
        base_point = [float(v) for v in problem.platform.point]
        platform["point"] = [v + dev[f"platform_point.{a}"] for v, a in zip(base_point, "xyz")]
        data["platform"] = platform
        return _ordered(data, raw)
    base, plat, point = nominal_geometry(im, e)
    mech = problem.mechanism
    hexapod = {
        "leg_type": (raw.get("hexapod") or {}).get("leg_type", mech.legs[0].type),
        "signs": [int(leg.sign) for leg in mech.legs],
        # leg length = sign (q + offset): the identified offset deviation adds to the drawing's
        "offsets": [float(leg.offset) + dev[f"leg_offset_{k}"] for leg, k in zip(mech.legs, mech.actuators)],
        "legs": [
            {"base": [float(v) for v in base[k]], "platform": [float(v) for v in plat[k]], "type": leg.type}
            for k, leg in enumerate(mech.legs)
        ],
    }
    data["hexapod"] = hexapod
    platform["point"] = [float(v) for v in point]
    data["platform"] = platform
    return data


def _plus(value, deviation: float):
    """A DH field of the file plus its identified deviation: a number stays a number, an
    expression gets ``+ (deviation)`` (repr: read back exactly)."""
    if deviation == 0.0:
        return value
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value) + deviation
    return f"{value} + ({deviation!r})"


def _ordered(data: dict, raw: dict) -> dict:
    """``data`` with its keys in the order of the original file (new ones where they were)."""
    order = [k for k in raw if k in data] + [k for k in data if k not in raw]
    if "parameters" in data and "parameters" not in raw:
        order.remove("parameters")
        order.insert(order.index("matrices") if "matrices" in order else len(order), "parameters")
    return {k: data[k] for k in order}
