"""Every public function and class of the top-level API (casadi_pm.__all__) has a docstring that
documents each of its parameters, in the spirit of python-control's tests/docstrings_test.py.

A parameter counts as documented when its docstring names it as ``name`` (reST literal) or as
an ``Args:`` entry (``name: ...`` at the start of a line); a class's constructor parameters are
looked for in the class's docstring, a dataclass's fields too (its ``Fields:`` section)."""

import dataclasses
import inspect
import re

import pytest

import casadi_pm


def documented(doc: str, name: str) -> bool:
    return f"``{name}``" in doc or re.search(rf"(?m)^\s*{re.escape(name)}( \([^)]*\))?:", doc) is not None


def parameters(fn) -> list:
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):  # a builtin without a signature
        return []
    kinds = (inspect.Parameter.VAR_POSITIONAL, inspect.Parameter.VAR_KEYWORD)
    return [p.name for p in sig.parameters.values() if p.name not in ("self", "cls") and p.kind not in kinds]


def public_objects() -> list:
    out = []
    for name in casadi_pm.__all__:
        obj = getattr(casadi_pm, name)
        obj = getattr(obj, "__wrapped__", obj)  # casadi_pm.search, the subpackage called, is api.search
        out.append((name, obj))
        if inspect.isclass(obj) and not issubclass(obj, BaseException):
            for attr, member in vars(obj).items():
                if not attr.startswith("_") and inspect.isfunction(member):
                    out.append((f"{name}.{attr}", member))
    return out


@pytest.mark.parametrize("name, obj", public_objects(), ids=[n for n, _ in public_objects()])
def test_docstring_documents_every_parameter(name, obj):
    doc = inspect.getdoc(obj) or ""
    assert doc.strip(), f"{name} has no docstring"
    if inspect.isclass(obj):
        if dataclasses.is_dataclass(obj):
            # the generated docstring is the signature: a real one has a Fields section
            assert not doc.startswith(f"{obj.__name__}("), f"{name}: only the generated signature"
            names = [f.name for f in dataclasses.fields(obj)]
        elif issubclass(obj, BaseException):
            names = []  # the message and, where there are more, parameters said in the class text
        else:
            names = parameters(obj.__init__)
    else:
        names = parameters(obj)
    missing = [n for n in names if not documented(doc, n)]
    assert not missing, f"{name}: undocumented parameter(s) {', '.join(missing)}"
