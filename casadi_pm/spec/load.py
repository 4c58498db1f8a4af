"""Problem files -> a validated :class:`~casadi_pm.spec.schema.Problem`.

The first of the one-way layers (spec -> symbolic model -> numerics / NLP / codegen ->
results).  Reads the YAML (size-capped, UTF-8, safe loader), resolves ``extends``, checks
the one namespace of names, and hands each section to its reader.  Every error names the
full key path, what was expected and what was found; unknown keys are errors.
Expressions are parsed by :mod:`casadi_pm.spec.expr`, never evaluated by Python.
"""

from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path

import yaml

from ..errors import ProblemError
from . import (
    delta,
    dh_loops,
    family_joints,
    hexapod,
    loads,
    magnitudes,
    planar_3rpr,
    planar_3rrr,
    prs3,
    rus_hexapod,
    sections,
    tolerances,
    units,
    workspace,
)
from .checks import found, identifier, mapping, show, type_name, vector
from .schema import EULER_CONVENTIONS, OUTPUT_ROWS, Hexapod, Mechanism, Platform, Problem

MAX_FILE_BYTES = 4 * 1024 * 1024  # a problem file is a page of YAML; refuse /dev/zero and friends
MAX_EXTENDS_DEPTH = 16
COMMON_OPTIONAL = (
    "name",
    "description",
    "design",
    "parameters",
    "assembly",
    "load",
    "objective",
    "constraints",
    "solver",
    "model",
    "workspace",
    "accuracy",
    "search",
    "tolerances",
    "units",
    "stiffness",
    "payload",
)
FRONT_ENDS = {
    "dh_loops": (dh_loops.REQUIRED + ("poses",), COMMON_OPTIONAL),
    "hexapod": (hexapod.REQUIRED + ("poses",), COMMON_OPTIONAL + ("platform",)),
    # family templates: written out as DH loops (spec/planar_3rpr.py, spec/delta.py,
    # spec/rus_hexapod.py, spec/prs3.py, spec/planar_3rrr.py) before anything else is read
    "planar_3rpr": (planar_3rpr.REQUIRED + ("poses",), COMMON_OPTIONAL + ("platform",)),
    "delta": (delta.REQUIRED + ("poses",), COMMON_OPTIONAL + ("platform",)),
    "rus_hexapod": (rus_hexapod.REQUIRED + ("poses",), COMMON_OPTIONAL + ("platform",)),
    "prs3": (prs3.REQUIRED + ("poses",), COMMON_OPTIONAL + ("platform",)),
    "planar_3rrr": (planar_3rrr.REQUIRED + ("poses",), COMMON_OPTIONAL + ("platform",)),
}
TEMPLATES = {
    "planar_3rpr": planar_3rpr.expand,
    "delta": delta.expand,
    "rus_hexapod": rus_hexapod.expand,
    "prs3": prs3.expand,
    "planar_3rrr": planar_3rrr.expand,
}
# every top-level key some problem file may hold (an extended file is checked against it)
SECTIONS = frozenset(k for keys in FRONT_ENDS.values() for group in keys for k in group) | {"extends"}


MAX_NESTING = 32  # a problem file nests 5 levels
MAX_NODES = 20 * workspace.MAX_POSES  # a pose of 6 actuator values is 9 nodes, a waypoint 8
# PyYAML's pure-Python parser reads a few 10 kB/s of nested flow YAML (minutes for a 4 MiB
# file): libyaml parses when PyYAML has it; the Python parser only re-reads a small file
# that libyaml refused, for its clearer messages.
PYTHON_PARSER_MAX_BYTES = 64 * 1024
_FAST_LOADER = getattr(yaml, "CSafeLoader", None)


class _UniqueKeyLoader(yaml.SafeLoader):
    """PyYAML's safe loader, except that a key given twice in one mapping is an error
    (YAML requires unique keys; PyYAML would silently keep the last one)."""


class _FastUniqueKeyLoader(_FAST_LOADER or yaml.SafeLoader):  # type: ignore[misc]
    """The same on libyaml's parser."""


def _construct_mapping(loader, node, deep=False):
    seen: dict = {}
    for key_node, _ in node.value:
        if not isinstance(key_node, yaml.ScalarNode) or key_node.tag == "tag:yaml.org,2002:merge":
            continue  # merge keys (<<) may legitimately be overridden; other keys fail later if unhashable
        key = loader.construct_object(key_node)
        try:
            first = seen.setdefault(key, key_node.start_mark)
        except TypeError:
            continue
        if first is not key_node.start_mark:
            raise yaml.constructor.ConstructorError(
                "while constructing a mapping",
                node.start_mark,
                f"key {show(key)} is given twice (first at line {first.line + 1})",
                key_node.start_mark,
            )
    return yaml.SafeLoader.construct_mapping(loader, node, deep=deep)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)
_FastUniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def _check_structure(text: str, key: str) -> None:
    """Before PyYAML builds anything: at most MAX_NESTING levels and MAX_NODES nodes.

    Building Python objects costs ~20 us a node (a 4 MiB file of small lists: minutes), and
    the pure-Python parser is slower still on deep nesting; libyaml's event parser (when
    PyYAML has it) counts both in milliseconds and stops at the limit.  Its syntax errors
    are left to the loader."""
    if _FAST_LOADER is None:
        return
    depth = nodes = 0
    try:
        for event in yaml.parse(text, Loader=_FAST_LOADER):
            if isinstance(event, (yaml.NodeEvent)):
                nodes += 1
                if nodes > MAX_NODES:
                    raise ProblemError(key, f"the YAML has more than {MAX_NODES} values; is it a problem file?")
            if isinstance(event, yaml.CollectionStartEvent):
                depth += 1
                if depth > MAX_NESTING:
                    line = event.start_mark.line + 1 if event.start_mark else "?"
                    raise ProblemError(key, f"the YAML is nested more than {MAX_NESTING} levels deep (line {line})")
            elif isinstance(event, yaml.CollectionEndEvent):
                depth -= 1
    except yaml.YAMLError as exc:
        if "nesting depth" in str(exc):
            raise ProblemError(key, f"the YAML is nested more than {MAX_NESTING} levels deep") from None


def _read_yaml(path: Path, key: str = ""):
    """Parsed YAML of ``path``; errors are ProblemErrors at ``key``."""
    what = "problem file" if not key else repr(str(path))
    try:
        with open(path, "rb") as fh:
            raw = fh.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise ProblemError(key, f"cannot read {what}: {exc.strerror or exc}") from None
    except ValueError as exc:  # e.g. a NUL character in an extends: name
        raise ProblemError(key, f"cannot read {what}: {exc}") from None
    if len(raw) > MAX_FILE_BYTES:
        raise ProblemError(key, f"{what} is larger than {MAX_FILE_BYTES // 1024 // 1024} MiB; is it a problem file?")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ProblemError(
            key, f"{what} is not UTF-8 text (byte {exc.start}: {show(raw[exc.start : exc.start + 1])})"
        ) from None
    _check_structure(text, key)
    try:
        try:  # SafeLoader subclasses: no Python objects are ever constructed
            return yaml.load(text, Loader=_FastUniqueKeyLoader)  # a SafeLoader subclass
        except yaml.YAMLError:
            if _FAST_LOADER is None or len(raw) > PYTHON_PARSER_MAX_BYTES:
                raise
            return yaml.load(text, Loader=_UniqueKeyLoader)  # SafeLoader subclass; raises again, PyYAML wording
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        if key:  # an extended file may be anything (/etc/shadow): PyYAML's problem quotes its text
            raise ProblemError(
                key, f"{what} is not valid YAML{where}; expected a problem file (run pm-optimize on it to see why)"
            ) from None
        problem = getattr(exc, "problem", None) or str(exc)
        raise ProblemError(key, f"invalid YAML{where}: {problem}") from None
    except RecursionError:
        raise ProblemError(key, "the YAML is nested too deeply") from None
    except ValueError as exc:  # an integer literal beyond Python's 4300-digit conversion limit
        reason = "an integer literal has more than 4300 digits" if "digits" in str(exc) else str(exc)
        raise ProblemError(key, f"invalid YAML: {reason}") from None


def as_dh_loops(data: dict) -> dict:
    """A family file's mapping written out as the DH-loop problem its template makes (the
    angles already in radians, so ``units.angle`` becomes rad: a DH problem has no degree
    fields); the designer-named joint ranges (spec/family_joints.py) are dropped, a DH problem
    has no names for them.  Other mappings are returned as they are."""
    family = data.get("model")
    if family not in TEMPLATES:
        return data
    out = TEMPLATES[family](family_joints.split(data, family)[0])
    if isinstance(out.get("units"), dict):
        out["units"] = {**out["units"], "angle": "rad"}
    return out


def load_problem(path_or_dict, *, name: str | None = None) -> Problem:
    """Read and validate a problem: a YAML file path, or an already-parsed mapping."""
    if isinstance(path_or_dict, Problem):
        return path_or_dict
    if isinstance(path_or_dict, dict):
        return problem_from_dict(path_or_dict, default_name=name or "problem")
    if not isinstance(path_or_dict, (str, Path)):
        raise ProblemError("", f"expected a problem file path or a mapping, found {type_name(path_or_dict)}")
    path = Path(path_or_dict)
    try:
        data = _read_yaml(path)
        data = _resolve_extends(data, path, (path.resolve(),))
        return problem_from_dict(data, source=str(path), default_name=name or path.stem)
    except ProblemError as exc:
        if exc.source is None:
            raise ProblemError(exc.path, exc.message, source=str(path)) from None
        raise


def _resolve_extends(data, path, chain):
    """``extends: other.yaml`` (relative to this file's folder): start from that problem and
    replace its top-level sections by the ones given here."""
    if not isinstance(data, dict) or "extends" not in data:
        return data
    ref = data["extends"]
    if not isinstance(ref, str) or not ref or "\0" in ref:
        raise ProblemError("extends", f"expected a file name, found {found(ref)}")
    try:
        parent = (path.parent / ref).resolve()
    except (RuntimeError, OSError):  # a symbolic link loop (RuntimeError before Python 3.13)
        raise ProblemError("extends", f"{_link_loop(path.parent / ref)}; expected a problem file") from None
    if parent in chain:
        raise ProblemError("extends", f"{show(ref)} extends itself through {' -> '.join(str(c) for c in chain)}")
    if len(chain) > MAX_EXTENDS_DEPTH:
        raise ProblemError("extends", f"more than {MAX_EXTENDS_DEPTH} files extend each other")
    base = _read_yaml(parent, "extends")
    _check_problem_sections(base, parent)
    base = _resolve_extends(base, parent, chain + (parent,))
    merged = dict(base)
    merged.update({k: v for k, v in data.items() if k != "extends"})
    return merged


def _check_problem_sections(data, path) -> None:
    """An extended file is a mapping of problem sections; anything else (``extends:
    /etc/shadow``) is refused by its name and what was expected, never by quoting it."""
    if isinstance(data, dict) and all(isinstance(k, str) and k in SECTIONS for k in data):
        return
    found_ = "a mapping with keys that are not problem sections" if isinstance(data, dict) else type_name(data)
    raise ProblemError(
        "extends",
        f"{str(path)!r} is not a problem file: expected a mapping of problem sections "
        f"({', '.join(sorted(SECTIONS))}), found {found_}",
    )


def _link_loop(path: Path) -> str:
    """``'a.yaml' -> 'b.yaml' -> 'a.yaml' is a loop of symbolic links`` (the links followed
    from ``path`` until one repeats), for the message."""
    seen: list = []
    p = Path(os.path.abspath(path))
    while p not in seen and len(seen) <= MAX_EXTENDS_DEPTH * 4:
        seen.append(p)
        try:
            p = Path(os.path.abspath(p.parent / os.readlink(p)))
        except OSError:  # not a link: the loop is further up, in a folder of the path
            return f"{str(path)!r} cannot be resolved: its path runs through a loop of symbolic links"
    return " -> ".join(repr(str(x)) for x in seen + [p]) + " is a loop of symbolic links"


def problem_from_dict(data, source=None, default_name="problem") -> Problem:
    """Validate an already-parsed problem (the mapping a YAML file holds)."""
    if data is None:
        raise ProblemError("", "the problem file is empty", source=source)
    if not isinstance(data, dict):
        raise ProblemError("", f"expected a mapping of sections, found {type_name(data)}", source=source)
    model = data.get("model", "dh_loops")
    if not isinstance(model, str) or model not in FRONT_ENDS:
        families = ", ".join(TEMPLATES)
        raise ProblemError("model", f"expected dh_loops or hexapod (or a family: {families}), found {show(model)}")
    mapping(data, "", *FRONT_ENDS[model])
    family = model
    angle_limits: tuple = ()
    if model in TEMPLATES:
        data, angle_limits = family_joints.split(data, model)  # the designer's joint names (elbow, ...)
        data, model = TEMPLATES[model](data), "dh_loops"
    name = identifier(data.get("name", default_name), "name")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise ProblemError("description", f"expected a string, found {type_name(description)}")

    design = sections.design(data.get("design", {}) or {})
    dnames = {d.name for d in design}
    params = sections.parameters(data.get("parameters", {}) or {})
    if model == "hexapod":
        joints, actuators = Hexapod.joints, Hexapod.actuators
    else:
        joints, actuators = dh_loops.joint_names(data)

    # one namespace: a name is a design variable, a parameter, a joint or an actuator
    owners: dict = {}
    for section, names in (("design", dnames), ("parameters", params), ("joints", joints), ("actuators", actuators)):
        for n in names:
            if n in owners:
                raise ProblemError(
                    f"{section}.{n}" if section not in ("joints", "actuators") else section,
                    f"{show(n)} is already declared in {owners[n]}; every name must be declared once",
                )
            owners[n] = section
    sections.check_parameter_names(params, set(owners), dnames)

    unit = units.units(data.get("units"), family)
    for d in data.get("design", {}) or {}:  # a degree file's angles are degrees: pi there is a slip
        spec = data["design"][d]
        for key in ("initial", "lower", "upper"):
            units.refuse_pi_in_degrees(spec.get(key), f"design.{d}.{key}", unit)
    if model == "hexapod":
        platform = _platform(data.get("platform", {}) or {}, ())
        mech: Mechanism = hexapod.mechanism(data["hexapod"], dnames | set(params), unit)
    else:
        platform = _platform(data["platform"], ("frame",))
        mech = dh_loops.mechanism(data, owners, joints, actuators)
    poses = workspace.poses(data["poses"], len(actuators), model, unit, family, platform.dof)
    box, times = None, None
    if data.get("workspace") is not None:
        if poses:
            raise ProblemError("workspace", "a workspace (platform poses) cannot be combined with poses")
        poses = workspace.workspace(data["workspace"], model, unit, family, platform.dof)
        if isinstance(data["workspace"], dict) and "box" in data["workspace"]:
            box = workspace.workspace_box(data["workspace"], unit)
        if isinstance(data["workspace"], dict) and "trajectory" in data["workspace"]:
            times = workspace.trajectory_times(data["workspace"]["trajectory"])
    if not poses:
        raise ProblemError("poses", "no poses: give poses (q or platform poses) or a workspace")
    constraints = sections.constraints(data.get("constraints", {}) or {}, len(actuators), joints)
    if angle_limits:
        constraints = replace(constraints, joint_angles=angle_limits)
    if constraints.stroke is not None:
        for k, pose in enumerate(poses):
            for i, (v, (lo, hi)) in enumerate(zip(getattr(pose, "q", ()), constraints.stroke)):
                if not lo <= v <= hi:
                    raise ProblemError(
                        f"poses[{k}].q[{i}]",
                        f"actuator value {v} is outside its stroke [{lo}, {hi}] (constraints.stroke[{i}])",
                    )
    problem = Problem(
        name=name,
        mechanism=mech,
        poses=poses,
        design=design,
        parameters=params,
        platform=platform,
        assembly=sections.assembly(data.get("assembly", {}) or {}),
        load=sections.load(data.get("load", {}) or {}),
        objective=_objective_in_task_space(
            data.get("objective"), platform, sections.objective(data.get("objective", {}) or {}), len(actuators)
        ),
        constraints=constraints,
        solver=sections.solver(data.get("solver", {}) or {}),
        accuracy=sections.accuracy(data.get("accuracy")),
        search=sections.search(data.get("search")),
        tolerances=tolerances.tolerances(
            data.get("tolerances"), mech, len(poses), (data.get("objective") or {}).get("kind", "precision")
        ),
        units=unit,
        workspace_box=box,
        stiffness=loads.stiffness(data.get("stiffness"), len(actuators), model, unit),
        payload=loads.payload(data.get("payload"), unit, len(actuators)),
        trajectory_times=times,
        description=description,
        source=source,
        family=family if family in TEMPLATES else "",
        working_mode=tuple((str(j), int(v)) for j, v in data.get(planar_3rrr.WORKING_MODE_KEY) or ()),
    )
    loads.check(problem)
    workspace.check_box_objective(problem)
    magnitudes.check(problem)  # 1e300 in a length or an angle: refused here, before any numerics
    return problem


def _platform(node, front_end_keys) -> Platform:
    """``platform.point`` and ``platform.euler``; ``frame`` belongs to the DH front end."""
    mapping(node, "platform", front_end_keys, ("point", "euler", "dof"))
    point = magnitudes.lengths(vector(node.get("point", [0, 0, 0]), "platform.point", 3), "platform.point")
    euler = node.get("euler", "zyx")
    if euler not in EULER_CONVENTIONS:
        raise ProblemError("platform.euler", f"expected one of {', '.join(EULER_CONVENTIONS)}, found {show(euler)}")
    return Platform(point, euler, _dof(node["dof"]) if "dof" in node else None)


def _dof(node) -> tuple:
    """``platform.dof``: rows of the platform Jacobian the mechanism moves (x, y, z may be
    written in lower case)."""
    if not isinstance(node, list) or not node:
        raise ProblemError(
            "platform.dof", f"expected a non-empty list out of {', '.join(OUTPUT_ROWS)}, found {show(node)}"
        )
    out = []
    for i, r in enumerate(node):
        r = r.upper() if r in ("x", "y", "z") else r
        if r not in OUTPUT_ROWS:
            raise ProblemError(f"platform.dof[{i}]", f"expected one of {', '.join(OUTPUT_ROWS)}, found {show(node[i])}")
        if r in out:
            raise ProblemError(f"platform.dof[{i}]", f"{show(r)} is listed twice")
        out.append(r)
    return tuple(out)


def _objective_in_task_space(node, platform, objective, n_actuators):
    """With ``platform.dof``: as many degrees of freedom as actuators, the objective's rows
    default to the dof's translations (all of it if it has none) and may not leave it."""
    dof = platform.dof
    if dof is None:
        return objective
    if len(dof) != n_actuators:
        raise ProblemError(
            "platform.dof",
            f"{len(dof)} degrees of freedom for {n_actuators} actuators: a mechanism that is neither "
            f"redundant nor under-actuated moves as many task coordinates as it has actuators",
        )
    if objective.kind not in ("precision", "force"):
        return objective
    given = isinstance(node, dict) and "rows" in node
    if not given and objective.kind == "precision":
        rows = tuple(r for r in dof if r in OUTPUT_ROWS[:3]) or dof
        return replace(objective, rows=rows)
    for i, r in enumerate(objective.rows if given else ()):
        if r not in dof:
            raise ProblemError(
                f"objective.rows[{i}]",
                f"{show(r)} is not a degree of freedom of the platform (platform.dof: {', '.join(dof)})",
            )
    return objective
