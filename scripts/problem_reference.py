"""The problem-file reference, docs/reference/problem-file.md, generated from the spec layer.

Every section reader of ``casadi_pm/spec`` declares the keys it accepts by one call of
:func:`casadi_pm.spec.checks.mapping` (``mapping(node, path, required, optional)``); that call is
what refuses an unknown key.  This script records those calls while it loads the shipped problem
files (``problems/``, ``tests/problems/``) and the variants of :data:`VARIANTS`, which between
them must reach every ``mapping`` call site of the spec layer (found by ``ast``; a site none of
them reaches stops the script, naming it).  Each key is described in ``docs/reference/keys.yaml``;
a declared key without a description, or a description of a key no reader declares, stops the
script too.  So the page lists exactly the keys the loader accepts.

    python scripts/problem_reference.py           # rewrite docs/reference/problem-file.md
    python scripts/problem_reference.py --check   # exit 1 if the committed page differs

``tests/docs/test_problem_reference.py`` runs the check.
"""

from __future__ import annotations

import argparse
import ast
import copy
import re
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
SPEC = ROOT / "casadi_pm" / "spec"
PAGE = ROOT / "docs" / "reference" / "problem-file.md"
KEYS = ROOT / "docs" / "reference" / "keys.yaml"
# a path segment under these sections is a name the file chooses
NAMED = {"design": "<variable>", "matrices": "<matrix>"}


def _variant(base: str, **sections) -> tuple:
    """A shipped problem with some top-level sections replaced (``None`` removes one)."""
    return base, sections


# The shipped files reach every reader but these (each adds the forms its comment names).
VARIANTS = (
    # a leg body as a cylinder and a rod; joint cones given per leg
    _variant(
        "problems/hexapod_workspace.yaml",
        constraints={
            "stroke": [[0.9, 1.9]] * 6,
            "joint_cones": {"base": [{"max_angle_deg": 40, "axis": "normal"}] * 6},
            "leg_clearance": {"cylinder": {"length": 0.5, "radius": 0.03}, "rod": {"radius": 0.02}, "clearance": 0.01},
        },
    ),
    # the joints' axial compliance in series with the legs (stiffness.joints)
    _variant("problems/hexapod_payload.yaml", stiffness={"leg": {"k": 2.0e7}, "joints": {"k": 5.0e7}}),
    # legs as cylinder and piston bodies (payload.leg_mass as a mapping: a rod and a given body)
    _variant(
        "problems/hexapod_payload.yaml",
        payload={
            "mass": 300,
            "leg_mass": {"cylinder": {"mass": 8, "length": 600}, "piston": {"mass": 4, "com": 250, "inertia": 0.1}},
        },
    ),
    # a search section (no shipped file has one: the command line's --starts is the usual way)
    _variant("problems/paper_example.yaml", search={"starts": 4, "seed": 1, "modes_per_start": 2, "workers": 1}),
)


def mapping_sites() -> set:
    """(file, first line, last line) of every ``mapping(...)`` call in the spec layer."""
    sites = set()
    for path in sorted(SPEC.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "mapping":
                sites.add((path.name, node.lineno, node.end_lineno))
    return sites


def record() -> tuple:
    """Load every fixture with ``mapping`` recorded: ({path: {key: statuses}}, sites reached)."""
    sys.path.insert(0, str(ROOT))
    import importlib

    from casadi_pm.spec import checks
    from casadi_pm.spec.load import load_problem, problem_from_dict

    modules = [importlib.import_module(f"casadi_pm.spec.{f.stem}") for f in sorted(SPEC.glob("*.py"))]
    modules = [m for m in modules if getattr(m, "mapping", None) is checks.mapping]
    calls, reached, model = [], set(), ["?"]
    original = checks.mapping

    def recording(node, path, required=(), optional=()):
        frame = sys._getframe(1)
        reached.add((Path(frame.f_code.co_filename).name, frame.f_lineno))
        if path == "" and isinstance(node, dict):  # the whole file, extends resolved: its front end
            model[0] = node.get("model", "dh_loops")
        if isinstance(node, dict):
            calls.append((path, tuple(required), tuple(optional), model[0]))
        return original(node, path, required, optional)

    for m in modules:
        m.mapping = recording
    try:
        files = sorted((ROOT / "problems").glob("*.yaml")) + sorted((ROOT / "tests" / "problems").glob("*.yaml"))
        for f in files:
            load_problem(f)
        for base, sections in VARIANTS:
            data = yaml.safe_load((ROOT / base).read_text())
            data.pop("extends", None)
            for key, value in sections.items():
                if value is None:
                    data.pop(key, None)
                else:
                    data[key] = copy.deepcopy(value)
            problem_from_dict(data, source=base)
    finally:
        for m in modules:
            m.mapping = original
    return calls, reached


def normalise(path: str) -> str:
    path = re.sub(r"\[\d+\]", "[i]", path)
    parts = path.split(".") if path else []
    for i in range(len(parts) - 1):
        head = re.sub(r"\[i\]$", "", parts[i])
        if head in NAMED and i == 0:
            parts[i + 1] = NAMED[head] + parts[i + 1][len(re.sub(r"\[i\]$", "", parts[i + 1])) :]
    return ".".join(parts)


def key_table(calls) -> tuple:
    """({normalised path: {key: {model: 'required' | 'optional'}}}, {path: models seen there}); keys in
    declaration order."""
    table: dict = {}
    models: dict = {}
    for path, required, optional, model in calls:
        keys = table.setdefault(normalise(path), {})
        models.setdefault(normalise(path), set()).add(model)
        for status, names in (("required", required), ("optional", optional)):
            for k in names:
                keys.setdefault(k, {})[model] = status
    return table, models


def status_text(by_model: dict, models: set) -> str:
    """'required', 'optional', or per front end where they differ (a key one front end lacks)."""
    seen = set(by_model.values())
    if len(seen) == 1 and set(by_model) == models:
        return seen.pop()
    return ", ".join(f"{status} ({model})" for model, status in sorted(by_model.items()))


def render(table: dict, models: dict, described: dict) -> str:
    intro = described.get("intro", "").rstrip() + "\n"
    sections = described.get("sections", {})
    top_order = list(table.get("", {}))
    order = sorted(table, key=lambda p: (p != "", top_order.index(p.split(".")[0].split("[")[0]) if p else 0, p))
    out = [
        "<!-- generated by scripts/problem_reference.py from casadi_pm/spec and docs/reference/keys.yaml:"
        " do not edit -->",
        "# Problem-file reference",
        "",
        intro,
    ]
    for path in order:
        about = sections[path]
        title = "Top level" if path == "" else f"`{path}`"
        out += [f"## {title}" if path.count(".") == 0 else f"### {title}", ""]
        if about.get("_"):
            out += [about["_"].strip(), ""]
        out += ["| key | | description |", "|---|---|---|"]
        for key, by_model in table[path].items():
            text = " ".join(str(about[key]).split())
            out.append(f"| `{key}` | {status_text(by_model, models[path])} | {text} |")
        out.append("")
    return "\n".join(out).rstrip() + "\n"


def check_descriptions(table: dict, described: dict) -> list:
    sections = described.get("sections", {})
    problems = []
    for path, keys in table.items():
        about = sections.get(path)
        if about is None:
            problems.append(f"{KEYS.name}: no section {path!r} (its keys: {', '.join(keys)})")
            continue
        problems += [f"{KEYS.name}: {path or '(top level)'}.{k} has no description" for k in keys if k not in about]
        problems += [
            f"{KEYS.name}: {path or '(top level)'}.{k} is described but no reader declares it"
            for k in about
            if k != "_" and k not in keys
        ]
    problems += [
        f"{KEYS.name}: section {p!r} is described but no reader declares it" for p in sections if p not in table
    ]
    return problems


def generate() -> str:
    calls, reached = record()
    missed = [
        f"casadi_pm/spec/{f}:{a}"
        for f, a, b in sorted(mapping_sites())
        if not any(r[0] == f and a <= r[1] <= b for r in reached)
    ]
    if missed:
        raise SystemExit(f"no fixture reaches these mapping() calls (add a VARIANTS entry): {', '.join(missed)}")
    table, models = key_table(calls)
    described = yaml.safe_load(KEYS.read_text())
    problems = check_descriptions(table, described)
    if problems:
        raise SystemExit("\n".join(problems))
    return render(table, models, described)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="exit 1 if the committed page differs")
    args = parser.parse_args(argv)
    text = generate()
    if args.check:
        if PAGE.read_text() != text:
            print(f"{PAGE.relative_to(ROOT)} is out of date: run python scripts/problem_reference.py", file=sys.stderr)
            return 1
        return 0
    PAGE.write_text(text)
    print(f"wrote {PAGE.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
