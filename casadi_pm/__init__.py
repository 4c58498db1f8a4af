"""casadi_pm: optimum kinematic design of parallel manipulators with CasADi and IPOPT.

The public API (see :mod:`casadi_pm.api`)::

    import casadi_pm
    problem = casadi_pm.load_problem("problems/paper_example.yaml")
    result = casadi_pm.analyze(problem)
    result = casadi_pm.optimize(problem.with_design(a_1_12=0.1), outdir="out", quiet=True)
    J = casadi_pm.jacobian_at(problem, {"a_1_12": 0.1}, pose=0)
    casadi_pm.export_mjcf(problem, "design.xml", result=result)  # MuJoCo model of the design

Layers, one way: ``spec`` (problem files) -> ``model`` (symbolic CasADi) -> ``numeric``
(kinematics, analysis), ``design`` (objective, epigraph, NLP), ``codegen`` (compiled C,
export) -> ``results`` (typed result, report, plots) -> ``api`` -> ``cli``.
"""

from typing import TYPE_CHECKING

from .errors import (
    AssemblyError,
    CompilerError,
    KinematicsError,
    OutputError,
    PMError,
    ProblemError,
    SetupError,
    SingularPoseError,
)

if TYPE_CHECKING:
    from .api import (
        analyze,
        calibrate,
        default_outdir,
        export,
        export_mjcf,
        jacobian_at,
        load_problem,
        optimize,
        select_calibration_poses,
    )
    from .results.types import Result
    from .spec.schema import Problem

# The API (NumPy, CasADi, SciPy) is imported on first use, not by ``import casadi_pm``: the
# command line installs its Ctrl-C handling before those imports (casadi_pm/startup.py)
_LAZY = {
    "analyze": "api",
    "calibrate": "api",
    "default_outdir": "api",
    "export": "api",
    "export_mjcf": "api",
    "jacobian_at": "api",
    "load_problem": "api",
    "optimize": "api",
    "select_calibration_poses": "api",
    "Result": "results.types",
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


__version__ = "0.2.0"
__all__ = [
    "load_problem",
    "analyze",
    "optimize",
    "export",
    "export_mjcf",
    "jacobian_at",
    "calibrate",
    "select_calibration_poses",
    "default_outdir",
    "Problem",
    "Result",
    "PMError",
    "ProblemError",
    "KinematicsError",
    "AssemblyError",
    "SingularPoseError",
    "SetupError",
    "CompilerError",
    "OutputError",
]
