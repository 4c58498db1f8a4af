"""Readers of the sections both front ends share: design, parameters and the options."""

from __future__ import annotations

import math
from typing import Any, Dict

from ..errors import ProblemError
from . import expr as _expr
from . import magnitudes
from .checks import identifier, interval, mapping, number, show, type_name, vector
from .schema import (
    DEFLECTION_ROWS,
    OUTPUT_ROWS,
    Accuracy,
    Assembly,
    Constraints,
    DesignVariable,
    Interference,
    JointCone,
    JointLimit,
    LegClearance,
    Load,
    Objective,
    Search,
    Solver,
    all_pairs,
    default_pairs,
)
from .units import refuse_pi_in_degrees


def design(node) -> tuple:
    if not isinstance(node, dict):
        raise ProblemError("design", f"expected a mapping of design variables, found {type_name(node)}")
    out = []
    for name, spec in node.items():
        path = f"design.{name}"
        identifier(name, path)
        mapping(spec, path, ("initial",), ("lower", "upper"))
        init = number(spec["initial"], f"{path}.initial")
        lo = number(spec["lower"], f"{path}.lower") if "lower" in spec else -math.inf
        hi = number(spec["upper"], f"{path}.upper") if "upper" in spec else math.inf
        for key, v in (("initial", init), ("lower", lo), ("upper", hi)):
            if math.isfinite(v):  # a design variable is a length or an angle: at most the larger limit
                magnitudes.length(v, f"{path}.{key}")
        if lo > hi:
            raise ProblemError(path, f"lower bound {lo} is above upper bound {hi}")
        if not lo <= init <= hi:
            raise ProblemError(f"{path}.initial", f"initial value {init} is outside [{lo}, {hi}]")
        out.append(DesignVariable(name, init, lo, hi))
    return tuple(out)


def parameters(node) -> dict:
    if not isinstance(node, dict):
        raise ProblemError("parameters", f"expected a mapping name -> expression, found {type_name(node)}")
    out = {}
    for name, value in node.items():
        identifier(name, f"parameters.{name}")
        out[name] = _expr.parse(value, f"parameters.{name}")
    return out


def check_parameter_names(params, declared, design_names) -> None:
    """Parameters may use design variables and other parameters (no cycles), never joints:
    they are evaluated before any joint value is known."""
    state: dict = {}

    def visit(n, stack):
        if state.get(n) == "done":
            return
        if state.get(n) == "active":
            cycle = " -> ".join(stack + [n])
            raise ProblemError(f"parameters.{n}", f"parameters refer to each other in a cycle: {cycle}")
        state[n] = "active"
        for m in sorted(params[n].names):
            if m in params:
                visit(m, stack + [n])
        state[n] = "done"

    for n, e in params.items():
        for m in sorted(e.names):
            if m not in declared:
                raise ProblemError(f"parameters.{n}", f"{show(e.text)} uses undefined name {show(m)}")
            if m not in params and m not in design_names:
                raise ProblemError(
                    f"parameters.{n}",
                    f"{show(e.text)} uses joint variable {show(m)}; parameters may use "
                    f"design variables and other parameters only",
                )
        visit(n, [])


def assembly(node) -> Assembly:
    mapping(node, "assembly", (), ("seed", "starts", "platform_point", "max_condition"))
    kw = {}
    if "seed" in node:
        kw["seed"] = number(node["seed"], "assembly.seed", integer=True)
        if kw["seed"] < 0:  # NumPy's generators take seeds >= 0
            raise ProblemError("assembly.seed", f"expected a non-negative integer, found {kw['seed']}")
    if "starts" in node:
        kw["starts"] = number(node["starts"], "assembly.starts", positive=True, integer=True)
        if kw["starts"] > 100_000:
            raise ProblemError("assembly.starts", f"expected at most 100000 starts, found {kw['starts']}")
    if "platform_point" in node:
        kw["platform_point"] = magnitudes.lengths(
            vector(node["platform_point"], "assembly.platform_point", 3), "assembly.platform_point"
        )
    if "max_condition" in node:
        kw["max_condition"] = number(node["max_condition"], "assembly.max_condition", positive=True)
    return Assembly(**kw)


def load(node) -> Load:
    mapping(node, "load", (), ("force", "moment"))
    return Load(
        vector(node.get("force", [0, 0, 0]), "load.force", 3), vector(node.get("moment", [0, 0, 0]), "load.moment", 3)
    )


def objective(node) -> Objective:
    mapping(node, "objective", (), ("kind", "rows", "characteristic_length"))
    kind = node.get("kind", "precision")
    if kind not in OBJECTIVE_KINDS:  # robust: casadi_pm/design/robust.py; compliance: precision/stiffness.py
        raise ProblemError(
            "objective.kind", f"expected precision, force, robust, compliance or dynamic_force, found {show(kind)}"
        )
    allowed = DEFLECTION_ROWS if kind == "compliance" else OUTPUT_ROWS
    default = list(Objective.rows)
    if kind == "compliance" and "characteristic_length" in node:  # rotations count, as lengths
        default = list(DEFLECTION_ROWS)
    rows = node.get("rows", default)
    if not isinstance(rows, list) or not rows:
        raise ProblemError(
            "objective.rows", f"expected a non-empty list out of {', '.join(allowed)}, found {show(rows)}"
        )
    for i, r in enumerate(rows):
        if r not in allowed:
            raise ProblemError(f"objective.rows[{i}]", f"expected one of {', '.join(allowed)}, found {show(r)}")
        if r in rows[:i]:  # each row once: a repeated one would only multiply the NLP's constraints
            raise ProblemError(f"objective.rows[{i}]", f"{show(r)} is listed twice")
        if kind == "compliance" and r in DEFLECTION_ROWS[3:] and "characteristic_length" not in node:
            raise ProblemError(
                f"objective.rows[{i}]",
                f"a rotation row ({r}, rad) is compared with translations through objective.characteristic_length: "
                "give it (a length)",
            )
    length = number(node.get("characteristic_length", 1.0), "objective.characteristic_length", positive=True)
    return Objective(kind, tuple(rows), length)


OBJECTIVE_KINDS = ("precision", "force", "robust", "compliance", "dynamic_force")


def _interference(sub, n_act) -> Interference:
    mapping(sub, "constraints.interference", ("d_min",), ("pairs", "smoothing"))
    d_min = number(sub["d_min"], "constraints.interference.d_min", positive=True)
    if "pairs" not in sub:  # consecutive legs; never a leg with itself (one leg: nothing to check)
        pairs = [[k + 1, l + 1] for k, l in default_pairs(n_act)]
        if not pairs:
            raise ProblemError(
                "constraints.interference",
                f"with {n_act} actuator there is no pair of legs that could interfere; remove interference",
            )
    else:
        pairs = sub["pairs"]
    out = list(_pairs(pairs, "constraints.interference.pairs", n_act))
    smoothing = number(
        sub.get("smoothing", Interference.smoothing), "constraints.interference.smoothing", positive=True
    )
    return Interference(d_min, tuple(out), smoothing)


def _cone(node, path, side, leg) -> JointCone:
    mapping(node, path, ("max_angle_deg",), ("axis",))
    refuse_pi_in_degrees(node["max_angle_deg"], f"{path}.max_angle_deg", None)
    deg = number(node["max_angle_deg"], f"{path}.max_angle_deg", positive=True)
    if not deg < 180:
        raise ProblemError(f"{path}.max_angle_deg", f"expected a cone half-angle in (0, 180) degrees, found {deg:g}")
    axis = node.get("axis", "normal")
    if axis == "normal":
        return JointCone(side, leg, math.radians(deg))
    if not isinstance(axis, list):
        raise ProblemError(f"{path}.axis", f"expected normal or a direction [x, y, z], found {show(axis)}")
    v = vector(axis, f"{path}.axis", 3)  # finite numbers
    biggest = max(abs(x) for x in v)
    if not biggest > 0:
        raise ProblemError(f"{path}.axis", f"expected a non-zero direction, found {show(axis)}")
    # scaled by the largest component first: the norm of [1e200, 0, 0] would overflow to inf
    # (and [1e-200, 0, 0] underflow to 0), leaving an axis [0, 0, 0] that no leg can violate
    scaled = [x / biggest for x in v]
    norm = math.hypot(*scaled)
    unit = (scaled[0] / norm, scaled[1] / norm, scaled[2] / norm)
    return JointCone(side, leg, math.radians(deg), unit, False)


def _joint_cones(node, n_act) -> tuple:
    """``{base: CONE, platform: CONE}`` (either optional); CONE is ``{max_angle_deg, axis}`` for
    every leg's joint on that side, or a list of one per leg."""
    mapping(node, "constraints.joint_cones", (), ("base", "platform"))
    if not any(node.get(side) is not None for side in ("base", "platform")):
        raise ProblemError("constraints.joint_cones", "give base, platform or both: {max_angle_deg, axis}")
    out = []
    for side in ("base", "platform"):
        sub, path = node.get(side), f"constraints.joint_cones.{side}"
        if sub is None:
            continue
        if isinstance(sub, list):
            if len(sub) != n_act:
                raise ProblemError(path, f"expected one {{max_angle_deg, axis}} per leg ({n_act}), found {show(sub)}")
            out += [_cone(c, f"{path}[{k}]", side, k) for k, c in enumerate(sub)]
        else:
            cone = _cone(sub, path, side, 0)
            out += [JointCone(side, k, cone.max_angle, cone.axis, cone.normal) for k in range(n_act)]
    return tuple(out)


def _pairs(value, path, n_act) -> tuple:
    """``all`` or a list of 1-based ``[k, l]`` actuator pairs -> 0-based pairs."""
    if value == "all":
        return all_pairs(n_act)
    if not isinstance(value, list) or not value:
        raise ProblemError(path, f"expected all or a list of [k, l] actuator pairs, found {show(value)}")
    out: list = []
    for i, p in enumerate(value):
        pp = f"{path}[{i}]"
        if not isinstance(p, list) or len(p) != 2:
            raise ProblemError(pp, f"expected [k, l] with actuator numbers 1..{n_act}, found {show(p)}")
        k, l = (number(v, f"{pp}[{j}]", integer=True) for j, v in enumerate(p))
        if not (1 <= k <= n_act and 1 <= l <= n_act) or k == l:
            raise ProblemError(pp, f"expected two different actuator numbers 1..{n_act}, found {show(p)}")
        if (k - 1, l - 1) in out or (l - 1, k - 1) in out:
            raise ProblemError(pp, f"the pair {show(p)} is listed twice")
        out.append((k - 1, l - 1))
    return tuple(out)


# default smoothing of the leg-clearance distance: this fraction of the smallest required axis
# distance (two radii plus the clearance); see casadi_pm.design.clearance for what it costs
CLEARANCE_SMOOTHING_FRACTION = 0.02


def _leg_clearance(node, n_act) -> LegClearance:
    path = "constraints.leg_clearance"
    mapping(node, path, ("clearance",), ("radius", "cylinder", "rod", "pairs", "smoothing"))
    if n_act < 2:
        raise ProblemError(path, f"with {n_act} actuator there is no pair of legs; remove leg_clearance")
    clearance = number(node["clearance"], f"{path}.clearance")
    if clearance < 0:
        raise ProblemError(f"{path}.clearance", f"expected a distance >= 0, found {clearance:g}")
    if ("radius" in node) == ("cylinder" in node or "rod" in node):
        raise ProblemError(path, "give exactly one of radius (one capsule per leg) or cylinder and rod")
    if "radius" in node:
        kw = {"radius": number(node["radius"], f"{path}.radius", positive=True)}
        smallest = kw["radius"]
    else:
        for key in ("cylinder", "rod"):
            if key not in node:
                raise ProblemError(f"{path}.{key}", "required key is missing (cylinder and rod go together)")
        cyl = mapping(node["cylinder"], f"{path}.cylinder", ("length", "radius"))
        rod = mapping(node["rod"], f"{path}.rod", ("radius",))
        kw = {
            "cylinder_length": number(cyl["length"], f"{path}.cylinder.length", positive=True),
            "cylinder_radius": number(cyl["radius"], f"{path}.cylinder.radius", positive=True),
            "rod_radius": number(rod["radius"], f"{path}.rod.radius", positive=True),
        }
        smallest = min(kw["cylinder_radius"], kw["rod_radius"])
    pairs = _pairs(node.get("pairs", "all"), f"{path}.pairs", n_act)
    if "smoothing" in node:
        smoothing = number(node["smoothing"], f"{path}.smoothing", positive=True)
    else:
        smoothing = CLEARANCE_SMOOTHING_FRACTION * (2 * smallest + clearance)
    return LegClearance(clearance, pairs, smoothing, **kw)


def constraints(node, n_act, joints) -> Constraints:
    mapping(
        node,
        "constraints",
        (),
        (
            "interference",
            "stroke",
            "joint_limits",
            "joint_cones",
            "leg_clearance",
            "max_deflection",
            "max_leg_force",
            "min_frequency",
        ),
    )
    inter = _interference(node["interference"], n_act) if node.get("interference") is not None else None
    stroke = None
    if node.get("stroke") is not None:
        sub = node["stroke"]
        if not isinstance(sub, list) or len(sub) != n_act:
            raise ProblemError("constraints.stroke", f"expected a list of {n_act} [min, max] pairs, found {show(sub)}")
        stroke = tuple(interval(p, f"constraints.stroke[{i}]") for i, p in enumerate(sub))
    limits = []
    jl = node.get("joint_limits", {}) or {}
    if not isinstance(jl, dict):
        raise ProblemError("constraints.joint_limits", f"expected a mapping joint -> [min, max], found {show(jl)}")
    for name, p in jl.items():
        path = f"constraints.joint_limits.{name}"
        if name not in joints:
            raise ProblemError(path, f"{show(name)} is not a passive joint (declared under joints)")
        limits.append(JointLimit(name, *interval(p, path)))
    cones = _joint_cones(node["joint_cones"], n_act) if node.get("joint_cones") is not None else ()
    clear = _leg_clearance(node["leg_clearance"], n_act) if node.get("leg_clearance") is not None else None
    under_load: Dict[str, Any] = {  # a length (the file's unit) and a force (N): precision/stiffness.py
        key: magnitudes.length(number(node[key], f"constraints.{key}", positive=True), f"constraints.{key}")
        for key in ("max_deflection", "max_leg_force")
        if node.get(key) is not None
    }
    if node.get("min_frequency") is not None:  # Hz (precision/frequency.py)
        f_min = number(node["min_frequency"], "constraints.min_frequency", positive=True)
        if f_min > MAX_FREQUENCY:
            raise ProblemError(
                "constraints.min_frequency", f"expected a frequency in Hz of at most {MAX_FREQUENCY:g}, found {f_min:g}"
            )
        under_load["min_frequency"] = f_min
    return Constraints(inter, stroke, tuple(limits), cones, clear, **under_load)


MAX_FREQUENCY = 1e6  # Hz: constraints.min_frequency (a platform's first mode is at most kHz)
EXCHANGE_MODES = ("auto", "always", "never")
MAX_SOLVER_ITER = 2**31 - 1  # IPOPT's iteration counter is a C int


def solver(node) -> Solver:
    mapping(
        node, "solver", (), ("max_iter", "tol", "print_level", "max_wall_time", "exchange", "frequency_continuation")
    )
    kw = {}
    if "max_iter" in node:
        kw["max_iter"] = number(node["max_iter"], "solver.max_iter", positive=True, integer=True)
        if kw["max_iter"] > MAX_SOLVER_ITER:
            raise ProblemError("solver.max_iter", f"expected at most {MAX_SOLVER_ITER}, found {kw['max_iter']}")
    if "tol" in node:
        kw["tol"] = number(node["tol"], "solver.tol", positive=True)
    if "print_level" in node:
        kw["print_level"] = number(node["print_level"], "solver.print_level", integer=True)
        if not 0 <= kw["print_level"] <= 12:  # IPOPT's range
            raise ProblemError("solver.print_level", f"expected an integer 0..12, found {kw['print_level']}")
    if "max_wall_time" in node:  # seconds; IPOPT stops with Maximum_WallTime_Exceeded
        kw["max_wall_time"] = number(node["max_wall_time"], "solver.max_wall_time", positive=True)
    if "exchange" in node:  # the active-pose solve for many poses (casadi_pm/design/exchange.py)
        if node["exchange"] not in EXCHANGE_MODES:
            raise ProblemError(
                "solver.exchange", f"expected one of {', '.join(EXCHANGE_MODES)}, found {show(node['exchange'])}"
            )
        kw["exchange"] = node["exchange"]
    if "frequency_continuation" in node:  # design/frequency_start.py
        if not isinstance(node["frequency_continuation"], bool):
            raise ProblemError(
                "solver.frequency_continuation",
                f"expected true or false, found {show(node['frequency_continuation'])}",
            )
        kw["frequency_continuation"] = node["frequency_continuation"]
    return Solver(**kw)


def accuracy(node):
    if node is None:
        return None
    mapping(node, "accuracy", ("actuator_resolution",))
    return Accuracy(number(node["actuator_resolution"], "accuracy.actuator_resolution", positive=True))


MAX_SEARCH_STARTS = 100_000


def search(node):
    """``search: {starts, seed, modes_per_start, workers, mlsl}`` (all optional), or None when absent."""
    if node is None:
        return None
    mapping(node, "search", (), ("starts", "seed", "modes_per_start", "workers", "mlsl"))
    kw = {}
    if "starts" in node:
        kw["starts"] = number(node["starts"], "search.starts", positive=True, integer=True)
        if kw["starts"] > MAX_SEARCH_STARTS:
            raise ProblemError("search.starts", f"expected at most {MAX_SEARCH_STARTS} starts, found {kw['starts']}")
    if "seed" in node:
        kw["seed"] = number(node["seed"], "search.seed", integer=True)
        if not 0 <= kw["seed"] < 2**32:
            raise ProblemError("search.seed", f"expected a non-negative integer below 2**32, found {kw['seed']}")
    for key in ("modes_per_start", "workers"):
        if key in node:
            kw[key] = number(node[key], f"search.{key}", positive=True, integer=True)
    kw = {k: int(v) for k, v in kw.items()}
    if "mlsl" in node:  # multi-level single linkage on the starts (casadi_pm/search/mlsl.py)
        if not isinstance(node["mlsl"], bool):
            raise ProblemError("search.mlsl", f"expected true or false, found {show(node['mlsl'])}")
        kw["mlsl"] = node["mlsl"]
    return Search(**kw)
