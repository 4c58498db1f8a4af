"""casadi_pm: optimum kinematic design of parallel manipulators with CasADi and IPOPT.

The public API (see :mod:`casadi_pm.api`)::

    import casadi_pm
    problem = casadi_pm.load_problem("problems/paper_example.yaml")
    result = casadi_pm.analyze(problem)
    result = casadi_pm.optimize(problem.with_design(a_1_12=0.1), outdir="out", quiet=True)
    J = casadi_pm.jacobian_at(problem, {"a_1_12": 0.1}, pose=0)
    casadi_pm.export_mjcf(problem, "design.xml", result=result)  # MuJoCo model of the design

    hexapod = casadi_pm.Machine("problems/hexapod_workspace.yaml")  # one design, Functions built once
    q = casadi_pm.ik(hexapod, {"point": [0, 0, 1.1], "euler": [0, 0, 0]})
    state = casadi_pm.fk(hexapod, q)  # PlatformState: P, Euler angles, rotation, q, condition
    J = hexapod.jacobian(state, kind="geometric")  # d(v_P, omega)/dq; kind="euler": d(X..theta)/dq

Layers, one way: ``spec`` (problem files) -> ``model`` (symbolic CasADi) -> ``numeric``
(kinematics, analysis), ``design`` (objective, epigraph, NLP), ``codegen`` (compiled C,
export) -> ``results`` (typed result, report, plots) -> ``api`` -> ``cli``.
"""

import sys
import types
from typing import TYPE_CHECKING

from .errors import (
    AssemblyError,
    CompilerError,
    KinematicsError,
    OutputError,
    PMError,
    ProblemError,
    ResultWarning,
    SetupError,
    SingularPoseError,
)

if TYPE_CHECKING:
    from .api import (
        analyze,
        default_outdir,
        export,
        load_problem,
        optimize,
        pareto,
        search,
    )
    from .calibration_api import calibrate, select_calibration_poses
    from .export_api import export_mjcf, export_urdf
    from .machine import Machine, PlatformState, fk, ik, jacobian_at
    from .output.io import read_result
    from .results.types import Result
    from .spec.schema import Problem

# The API (NumPy, CasADi, SciPy) is imported on first use, not by ``import casadi_pm``: the
# command line installs its Ctrl-C handling before those imports (casadi_pm/startup.py)
_LAZY = {
    "analyze": "api",
    "calibrate": "calibration_api",
    "default_outdir": "api",
    "export": "api",
    "export_mjcf": "export_api",
    "export_urdf": "export_api",
    "jacobian_at": "machine",
    "load_problem": "api",
    "optimize": "api",
    "pareto": "api",
    "fk": "machine",
    "ik": "machine",
    "Machine": "machine",
    "PlatformState": "machine",
    "select_calibration_poses": "calibration_api",
    "Result": "results.types",
    "read_result": "output.io",
    "Problem": "spec.schema",
}


def __getattr__(name):
    import importlib

    if name in _LAZY:
        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    try:  # a submodule used as an attribute (casadi_pm.api.search) before anything imported it
        return importlib.import_module(f".{name}", __name__)
    except ModuleNotFoundError as exc:
        if exc.name != f"{__name__}.{name}":
            raise
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


class _SearchPackage(types.ModuleType):
    """The subpackage ``casadi_pm.search``, callable: ``casadi_pm.search(problem, starts=8)`` is
    :func:`casadi_pm.api.search` (``inspect.signature`` and the docstring test read it through
    ``__wrapped__``).  A function of that name at the top could not stay: importing any of the
    subpackage's modules sets the package's attribute ``search`` to the subpackage."""

    def __call__(self, *args, **kwargs):
        from .api import search

        return search(*args, **kwargs)


class _Package(types.ModuleType):
    """``casadi_pm`` itself: its attribute ``search`` is the subpackage made callable (on first use)."""

    @property
    def search(self):
        import importlib

        package = importlib.import_module(".search", __name__)
        if not isinstance(package, _SearchPackage):
            from .api import search

            package.__class__ = _SearchPackage
            package.__wrapped__ = search  # type: ignore[attr-defined]
        return package

    @search.setter
    def search(self, value) -> None:
        pass  # the import system setting the subpackage: the getter returns it


sys.modules[__name__].__class__ = _Package

__version__ = "0.2.0"
__all__ = [
    "load_problem",
    "analyze",
    "optimize",
    "search",
    "pareto",
    "fk",
    "ik",
    "Machine",
    "PlatformState",
    "export",
    "export_mjcf",
    "export_urdf",
    "jacobian_at",
    "calibrate",
    "select_calibration_poses",
    "default_outdir",
    "Problem",
    "Result",
    "read_result",
    "PMError",
    "ProblemError",
    "ResultWarning",
    "KinematicsError",
    "AssemblyError",
    "SingularPoseError",
    "SetupError",
    "CompilerError",
    "OutputError",
]
