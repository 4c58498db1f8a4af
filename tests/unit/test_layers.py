"""The one-way layers of the package: no import cycle, and no room imports a later one.

The order is written once, in the table of docs/internals/layers.md, with what each room owns;
RANK below is that table's ranks (tests/docs/test_docs_layers.py fails when they differ).  Read
from the source with ast, so a lazy import inside a function counts too.
"""

import ast
from pathlib import Path

PKG = Path(__file__).resolve().parents[2] / "casadi_pm"
RANK = {
    "errors": 0,
    "atomic": 0,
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
    "results": 6,
    "search": 7,
    "api": 8,
    "result_set": 8,  # the files of a run's result as a set: the API's own writer
    "__init__": 9,
    "cli": 9,
    "calibrate_cli": 9,
    "entry": 10,  # the console scripts: signal handling, then the CLI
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
