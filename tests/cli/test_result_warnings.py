"""The result's warnings reach a Python caller as casadi_pm.ResultWarning (warnings.warn) and
the command line once, as its own lines, without a Python warning repeating them."""

import warnings
from pathlib import Path

import pytest

import casadi_pm
from casadi_pm.cli.optimize import main

ROOT = Path(__file__).resolve().parents[2]
PLANAR = ROOT / "problems" / "planar_3rpr.yaml"  # its optimum holds platform_radius on the upper bound 4.8
BOUND = "Design variables that ended on their bounds (final design): platform_radius = 4.8"


def test_api_warns_of_the_bound_and_of_no_convergence():
    with pytest.warns(casadi_pm.ResultWarning) as seen:
        result = casadi_pm.optimize(PLANAR, quiet=True, plots=False)
    bound = result.design.bounds["platform_radius"][1]
    assert abs(result.design.final["platform_radius"] - bound) < 1e-6  # the record agrees: on the bound
    texts = [str(w.message) for w in seen]
    assert [t for t in texts if t.startswith(BOUND)] and all("**" not in t for t in texts)
    assert all(w.filename == __file__ for w in seen)  # pointed at the caller's line
    with warnings.catch_warnings():  # one iteration: not converged, and "error" makes it raise
        warnings.simplefilter("error", casadi_pm.ResultWarning)
        with pytest.raises(casadi_pm.ResultWarning, match="IPOPT did not converge"):
            casadi_pm.optimize(PLANAR, quiet=True, plots=False, max_iter=1)


def test_cli_says_each_warning_once(tmp_path, capsys):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert main([str(PLANAR), "-o", str(tmp_path / "out"), "--quiet", "--no-plots"]) == 0
    out = capsys.readouterr()
    lines = (out.out + out.err).splitlines()
    assert sum(BOUND in line for line in lines) == 1
    assert [line for line in lines if BOUND in line][0].startswith("warning: ")
    assert not [w for w in caught if issubclass(w.category, casadi_pm.ResultWarning)]
