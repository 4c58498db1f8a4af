"""Every Sphinx role in the package's source (``:func:`x```, ``:class:`~.types.Result```, ...)
names an object that exists, so a docstring cannot point at a function that was renamed or
moved.  mkdocstrings does not resolve these roles (docs/hooks.py only tidies how they render),
and most modules are not rendered at all, so ``mkdocs build --strict`` cannot check them: this
test does, over every module.

A target resolves as Sphinx would find it: ``~`` dropped; an absolute dotted name imported
(``casadi_pm.api.search``, ``numpy.linalg.eigh``) or a builtin (``TypeError``); a name
relative to the module, its package or its class; or, with a leading dot or as a last
resort, any object of the package whose dotted name ends with it (``.types.Result`` is
``casadi_pm.results.types.Result``)."""

import builtins
import contextlib
import dataclasses
import importlib
import inspect
import pkgutil
import re
from pathlib import Path

import casadi_pm

ROLE = re.compile(r":(func|class|mod|meth|attr|data|exc|obj):`([^`]+)`")
PACKAGE = Path(casadi_pm.__file__).parent


def module_names() -> list:
    names = ["casadi_pm"]
    for info in pkgutil.walk_packages([str(PACKAGE)], prefix="casadi_pm."):
        if not info.name.endswith("__main__"):  # importing it would run the command
            names.append(info.name)
    return sorted(names)


def members(obj) -> set:
    """Names an object carries: attributes, a class's annotations and dataclass fields, and
    what its __init__ assigns to ``self`` (read from its source)."""
    names = set(dir(obj))
    if inspect.isclass(obj):
        for klass in obj.__mro__:
            names |= set(getattr(klass, "__annotations__", {}))
            with contextlib.suppress(OSError, TypeError):  # a class without source (a builtin)
                names |= set(re.findall(r"self\.(\w+)\s*(?::[^=\n]*)?=", inspect.getsource(klass)))
        if dataclasses.is_dataclass(obj):
            names |= {f.name for f in dataclasses.fields(obj)}
    return names


def index(modules: dict) -> set:
    """Every dotted name of the package: modules, their globals, the members of their classes."""
    out = set(modules)
    for name, module in modules.items():
        for attr, value in vars(module).items():
            out.add(f"{name}.{attr}")
            if inspect.isclass(value):
                out |= {f"{name}.{attr}.{m}" for m in members(value)}
    return out


def absolute(target: str):
    """The object of a dotted name by import and attribute access, or None."""
    parts = target.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        for i, part in enumerate(parts[cut:]):
            owner = obj
            obj = getattr(obj, part, None)
            if obj is None:
                # an instance attribute or a field without a default: known to the class only
                return True if inspect.isclass(owner) and part in members(owner) and i == len(parts[cut:]) - 1 else None
        return obj
    return None


def resolves(target: str, module: str, names: set) -> bool:
    target = target.lstrip("~").removesuffix("()")
    if target.startswith("."):
        tail = target.lstrip(".")
        return any(n == tail or n.endswith("." + tail) for n in names)
    if hasattr(builtins, target) or absolute(target) is not None:
        return True
    scopes = [module]
    while "." in scopes[-1]:
        scopes.append(scopes[-1].rsplit(".", 1)[0])
    if any(f"{scope}.{target}" in names for scope in scopes):
        return True
    return any(n.endswith("." + target) for n in names)  # a method of the class the docstring is in


def test_every_role_names_an_existing_object():
    modules = {name: importlib.import_module(name) for name in module_names()}
    names = index(modules)
    checked, unresolved = 0, []
    for name, module in modules.items():
        path = Path(module.__file__)
        for lineno, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            for role, target in ROLE.findall(line):
                checked += 1
                if not resolves(target, name, names):
                    unresolved.append(f"{path.relative_to(PACKAGE.parent)}:{lineno}: :{role}:`{target}`")
    assert checked > 500, checked  # the package writes several hundred
    assert not unresolved, f"{len(unresolved)} of {checked} roles name nothing:\n" + "\n".join(unresolved)
