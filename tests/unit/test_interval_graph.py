"""The interval evaluation of SX graphs (certify/interval_graph.py) against CasADi's own point
evaluation: enclosures over random boxes contain the values at sampled poses, and a degenerate
box encloses the point value within a few ulp."""

from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from casadi_pm.api import load_problem
from casadi_pm.certify.interval_graph import IntervalGraph
from casadi_pm.design.pose_map import PoseMap

ROOT = Path(__file__).resolve().parents[2]


def _outputs(f, p, x):
    """CasADi's point values of every output, shaped as IntervalGraph returns them."""
    out = f(p, x)
    out = out if isinstance(out, (list, tuple)) else [out]
    return [np.asarray(v).ravel() if np.asarray(v).shape[1] == 1 else np.asarray(v) for v in out]


def _check_contains(f, p, lo, hi, samples, rng):
    graph = IntervalGraph(f, p)
    enclosures = graph.enclose(lo, hi)
    for b in range(lo.shape[0]):
        for _ in range(samples):
            x = lo[b] + rng.uniform(0, 1, lo.shape[1]) * (hi[b] - lo[b])
            for (e_lo, e_hi), value in zip(enclosures, _outputs(f, p, x)):
                assert np.all(e_lo[b] <= value) and np.all(value <= e_hi[b])
    return graph


@pytest.mark.parametrize("path", ["problems/hexapod_workspace.yaml", "tests/problems/h811_mm.yaml"])
def test_pose_maps_are_enclosed_over_random_boxes(path):
    problem = load_problem(ROOT / path)
    maps = PoseMap(problem)
    p = np.asarray(problem.design_initial, float)
    a = maps.inverse_jacobian(maps.p, maps.x)
    f = ca.Function(
        "maps",
        [maps.p, maps.x],
        [maps.actuators(maps.p, maps.x), a, maps.cones(maps.p, maps.x), ca.jacobian(a, maps.x)],
    )
    rng = np.random.default_rng(7)
    length = 1.0 if "workspace" in path else 80.0
    centre = np.array([0, 0, 1.15 * length, 0, 0, 0])
    spread = np.array([0.2 * length] * 3 + [0.1] * 3)
    lo = centre + rng.uniform(-1, 1, (12, 6)) * spread
    width = rng.uniform(0, 1, (12, 6)) * np.array([0.05 * length] * 3 + [0.05] * 3)
    _check_contains(f, p, lo, lo + width, 20, rng)
    # degenerate boxes: the point value, up to outward rounding
    graph = IntervalGraph(f, p)
    for (e_lo, e_hi), value in zip(graph.enclose(lo, lo), _outputs(f, p, lo[0])):
        assert np.all(e_lo[0] <= value) and np.all(value <= e_hi[0])
        np.testing.assert_allclose(e_lo[0], value, rtol=1e-12, atol=1e-12 * np.abs(value).max())
        np.testing.assert_allclose(e_hi[0], value, rtol=1e-12, atol=1e-12 * np.abs(value).max())


def test_every_operation_is_enclosed_including_zero_and_extremes():
    """Each supported operation on boxes that straddle zero, pi/2, pi (sin and cos extremes)."""
    p = ca.SX.sym("p", 1)
    x = ca.SX.sym("x", 3)
    a, b, c = x[0], x[1], x[2]
    exprs = [
        a + b,
        a - b * p[0],
        a * b,
        a / (c + 3),
        -a,
        2 * a,
        a**2,
        ca.sqrt(c + 3),
        1 / (c + 3),
        ca.fabs(a),
        ca.sin(3 * a),
        ca.cos(3 * b),
        ca.exp(a),
        ca.log(c + 3),
        ca.atan(b),
        ca.fmin(a, b),
        ca.fmax(a, b),
    ]
    f = ca.Function("ops", [p, x], [ca.vertcat(*exprs)])
    rng = np.random.default_rng(3)
    lo = rng.uniform(-2, 2, (40, 3))
    hi = lo + rng.uniform(0, 2, (40, 3))
    graph = _check_contains(f, np.array([0.7]), lo, hi, 30, rng)
    # sin(3a) over a box containing a = pi/6 reaches 1; cos(3b) over b around pi/3 reaches -1
    ((e_lo, e_hi),) = graph.enclose(np.array([[0.4, 0.9, 0]]), np.array([[0.6, 1.2, 0]]))
    assert e_hi[0, 10] == 1.0 and e_lo[0, 11] == -1.0
    # division by a box containing zero: the whole line
    g = ca.Function("div", [p, x], [a / b])
    ((d_lo, d_hi),) = IntervalGraph(g, np.array([0.0])).enclose(np.array([[1, -1, 0]]), np.array([[2, 1, 0]]))
    assert d_lo[0, 0] == -np.inf and d_hi[0, 0] == np.inf


def test_an_unsupported_operation_is_named():
    p = ca.SX.sym("p", 1)
    x = ca.SX.sym("x", 2)
    f = ca.Function("atan2_map", [p, x], [ca.atan2(x[0], x[1])])
    with pytest.raises(ValueError, match="atan2_map uses OP_ATAN2"):
        IntervalGraph(f, np.array([0.0]))


def test_an_mx_function_is_refused():
    p = ca.MX.sym("p", 1)
    x = ca.MX.sym("x", 2)
    with pytest.raises(ValueError, match="not an SX Function"):
        IntervalGraph(ca.Function("mx_map", [p, x], [x * p]), np.array([1.0]))


def test_the_c_library_meets_the_error_the_enclosures_allow():
    """sin, cos, exp, log, atan are widened by TRANSCENDENTAL_ULPS ulp: on this platform
    their error (against mpmath at 120 bits) must stay well inside that."""
    mpmath = pytest.importorskip("mpmath")
    from casadi_pm.certify.interval_graph import TRANSCENDENTAL_ULPS

    mpmath.mp.prec = 120
    rng = np.random.default_rng(2)
    x = np.concatenate([rng.uniform(-4, 4, 300), rng.uniform(-1e-3, 1e-3, 100)])
    for f, exact, args in [
        (np.sin, mpmath.sin, x),
        (np.cos, mpmath.cos, x),
        (np.exp, mpmath.exp, x),
        (np.log, mpmath.log, np.abs(x) + 1e-3),
        (np.arctan, mpmath.atan, x),
    ]:
        values = f(args)
        worst = max(
            abs(float((mpmath.mpf(float(v)) - exact(mpmath.mpf(float(a)))) / mpmath.mpf(float(np.spacing(abs(v))))))
            for a, v in zip(args, values)
        )
        assert worst < TRANSCENDENTAL_ULPS / 2, f"{f.__name__}: {worst:.2f} ulp"
