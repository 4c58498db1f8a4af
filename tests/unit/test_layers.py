"""The one-way layers of the package: no import cycle, and no room imports a later one.

The order is written once, in the table of docs/internals/layers.md, with what each room owns;
RANK below is that table's ranks (tests/docs/test_docs_layers.py fails when they differ).  Read
from the source with ast, so a lazy import inside a function counts too.

Inside a package split into one concept per module (INNER), the same rule one floor down: a
module imports only the modules listed before it, and none imports its own package (the
``__init__`` that re-exports them), so the package has no cycle hidden behind its re-exports.
"""

import ast
from pathlib import Path

PKG = Path(__file__).resolve().parents[2] / "casadi_pm"
RANK = {
    "errors": 0,
    "atomic": 0,
    "memo": 0,  # the one in-process cache: bounded LRU keyed by a content digest
    "notices": 0,  # lines on stderr: any layer may speak
    "progress": 0,  # progress of long loops (a bar or lines on stderr): any layer may show it
    "startup": 0,  # the CLI's signal handling: standard library only
    "data": 0,
    "spec": 1,
    "model": 2,
    "codegen": 3,
    "numeric": 4,
    "precision": 4.5,  # tolerances: after the kinematics it evaluates, before robust design and the results
    "design": 5,
    "certify": 5.5,  # interval certificates over a pose box: of the closed-form maps of design/pose_map.py
    "results": 6,  # the typed record and how it is computed
    "output": 6.5,  # the record into files and pictures: result.json, report.md, figures, the 3D view
    "exports": 6.5,  # a design for other tools: C, MJCF, URDF
    "search": 7,
    "api": 8,
    "machine": 8,  # fk, ik and both Jacobians of one design (casadi_pm.fk, ...): the API's, over numeric
    "export_api": 8,  # casadi_pm.export_mjcf and export_urdf: the API's, over exports
    "calibration_api": 8,  # casadi_pm.calibrate and select_calibration_poses: the API's, for pm-calibrate
    "result_set": 8,  # the files of a run's result as a set: the API's own writer
    "__init__": 9,
    "cli": 9,  # pm-optimize, the lines it prints of a result, pm-calibrate
    "entry": 10,  # the console scripts: signal handling, then the CLI
}

# The modules of each package split into one concept per module, in their order (a module
# imports only earlier ones); complete: every module of the package is listed.
INNER = {
    "casadi_pm.precision.calibration": [
        "result",  # what a calibration returns
        "model",  # the identification model
        "parameters",  # which deviations, their scales
        "residuals",  # whitened residuals and Jacobian
        "null_space",  # naming what cannot be identified
        "plausibility",  # the fit's warnings
        "identify",  # Gauss-Newton: calibrate()
        "calibrated",  # the calibrated problem mapping
        "select",  # pose selection
    ],
    "casadi_pm.numeric.homotopy": ["study", "tracker", "start_system", "solve"],
    "casadi_pm.cli": ["report", "optimize", "calibrate", "__main__"],
}
# The same order for some modules of a package that holds others too (those not listed are free).
INNER_PARTIAL = {
    "casadi_pm.results": ["constraints", "diagnostics", "build"],  # the typed record's computation
}


def module_name(path: Path) -> str:
    rel = path.relative_to(PKG.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def imports(path: Path) -> set:
    me = module_name(path).split(".")
    package = me if path.name == "__init__.py" else me[:-1]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.startswith("casadi_pm"):
                out.add(target)
                out.update(f"{target}.{a.name}" for a in node.names)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.startswith("casadi_pm"))
    return out


def graph() -> dict:
    modules = {module_name(p): p for p in PKG.rglob("*.py")}
    return {m: {t for t in imports(p) if t in modules and t != m} for m, p in modules.items()}


def room(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def test_no_room_imports_a_later_one():
    bad = [
        (m, t) for m, targets in graph().items() for t in targets if room(m) in RANK and RANK[room(t)] > RANK[room(m)]
    ]
    assert not bad, bad


def test_no_import_cycle():
    g = graph()
    state, cycles = {}, []

    def visit(m, stack):
        state[m] = "active"
        for t in sorted(g[m]):
            if t.startswith(m + ".") or m.startswith(t + "."):
                continue  # a package and its own submodules
            if state.get(t) == "active":
                cycles.append(stack + [t])
            elif t not in state:
                visit(t, stack + [t])
        state[m] = "done"

    for m in sorted(g):
        if m not in state:
            visit(m, [m])
    assert not cycles, cycles


def test_every_module_says_what_it_owns():
    missing = [module_name(p) for p in PKG.rglob("*.py") if ast.get_docstring(ast.parse(p.read_text())) is None]
    assert not missing, missing


def test_inner_packages_list_every_module():
    for package, order in INNER.items():
        folder = PKG.parent.joinpath(*package.split("."))
        found = {p.stem for p in folder.glob("*.py")} - {"__init__"}
        assert found == set(order), (package, sorted(found ^ set(order)))


def test_no_module_imports_a_later_one_of_its_package():
    g = graph()
    bad = []
    for package, order in {**INNER, **INNER_PARTIAL}.items():
        rank = {f"{package}.{name}": k for k, name in enumerate(order)}
        for m, k in rank.items():
            bad += [(m, t) for t in g.get(m, ()) if t in rank and rank[t] > k]
    assert not bad, bad


def _own_package_imports(path: Path) -> list:
    """``from <own package> import name`` where ``name`` is not a module of it: an import of
    the package's ``__init__`` (its re-exports) from inside the package."""
    me = module_name(path).split(".")
    package = me if path.name == "__init__.py" else me[:-1]
    folder = path.parent
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if not isinstance(node, ast.ImportFrom):
            continue
        if node.level:
            base = package[: len(package) - node.level + 1]
            target = base + (node.module.split(".") if node.module else [])
        else:
            target = (node.module or "").split(".")
        if target != package or path.name == "__init__.py":
            continue
        out += [a.name for a in node.names if not (folder / f"{a.name}.py").exists() and not (folder / a.name).is_dir()]
    return out


def test_no_module_imports_its_own_package():
    bad = {}
    for package in {**INNER, **INNER_PARTIAL}:
        folder = PKG.parent.joinpath(*package.split("."))
        for path in folder.glob("*.py"):
            names = _own_package_imports(path)
            if names:
                bad[module_name(path)] = names
    assert not bad, bad
