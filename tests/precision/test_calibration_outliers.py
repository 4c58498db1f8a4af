"""One outlier row in the shipped example (casadi_pm/precision/calibration/): the fit
converges (exit 0, the row named), the estimate is the generalised least-squares fit with
the weights of the estimate held fixed, computed here again independently (plain NumPy
leg lengths, finite-difference noise propagation and Jacobian, NumPy's lstsq); and of the rows
the 6-robust-sigma rule flags, the warning names the one most likely wrong and says which
of the others are only pulled off by it."""

from pathlib import Path

import numpy as np
import pytest

import casadi_pm
from casadi_pm.cli.calibrate import main
from casadi_pm.spec.measurements import read_measurements
from support import edited_csv

ROOT = Path(__file__).resolve().parents[2]
PROBLEM = ROOT / "problems" / "hexapod_calibration.yaml"
CSV = ROOT / "problems" / "hexapod_calibration_measurements.csv"


@pytest.fixture(autouse=True)
def _no_compiled_code(monkeypatch):
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")


def with_outlier(tmp_path, column, delta, row=1):
    """The shipped CSV with ``delta`` added to ``column`` of data row ``row``; (path, its file line)."""

    def shift(fields, header, k):
        if k == row:
            fields[header.index(column)] = repr(float(fields[header.index(column)]) + delta)

    return edited_csv(CSV, tmp_path, shift, row)


# problems/hexapod_calibration.yaml written out again: the semi-regular layout of
# casadi_pm/spec/hexapod.py, (centre in degrees, side) per leg, radii 0.5 / 0.3, spacings 0.4 / 0.3
LAYOUT = (((0, -1), (-60, 1)), ((0, 1), (60, -1)), ((120, -1), (60, 1)))
LAYOUT += (((120, 1), (180, -1)), ((240, -1), (180, 1)), ((240, 1), (300, -1)))


def circle(radius, spacing, deg, side):
    a = np.radians(deg) + side * spacing / 2
    return np.array([radius * np.cos(a), radius * np.sin(a), 0.0])


BASE = np.array([circle(0.5, 0.4, *b) for b, _ in LAYOUT])
PLAT = np.array([circle(0.3, 0.3, *c) for _, c in LAYOUT])
POINT = np.array([0.0, 0.0, 0.05])


def rot_zyx(euler):
    """(n, 3, 3) R = Rz(phi) Ry(theta) Rx(psi) of (n, 3) angles (phi, psi, theta), the zyx convention."""
    phi, psi, theta = euler.T
    one, zero = np.ones_like(phi), np.zeros_like(phi)
    cz, sz, cy, sy, cx, sx = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi)
    rz = np.stack([cz, -sz, zero, sz, cz, zero, zero, zero, one], -1).reshape(-1, 3, 3)
    ry = np.stack([cy, zero, sy, zero, one, zero, -sy, zero, cy], -1).reshape(-1, 3, 3)
    rx = np.stack([one, zero, zero, zero, cx, -sx, zero, sx, cx], -1).reshape(-1, 3, 3)
    return rz @ ry @ rx


def leg_residuals(rows, e):
    """(n, 6) leg lengths of the deviated machine at the measured poses minus (q + offset),
    rows ``(q1..q6, x, y, z, phi, psi, theta)``; ``e`` in the order of error_names."""
    q, point, euler = rows[:, :6], rows[:, 6:9], rows[:, 9:12]
    db, dc, off, dp = e[:18].reshape(6, 3), e[18:36].reshape(6, 3), e[36:42], e[42:45]
    r = rot_zyx(euler)
    t = point - r @ (POINT + dp)
    joints = t[:, None, :] + np.einsum("nij,kj->nki", r, PLAT + dc) - (BASE + db)
    return np.linalg.norm(joints, axis=2) - (q + off)


def central_difference(f, x, h):
    return np.stack([(f(x + h * u) - f(x - h * u)) / (2 * h) for u in np.eye(x.size)], axis=-1)


def whitening(rows, sigma, e):
    """(n, 6, 6) per row the Cholesky factor of its residual covariance A diag(sigma^2) A^T,
    A the residual's derivative in the measured values (central differences)."""
    a = np.stack(
        [(leg_residuals(rows + 1e-7 * u, e) - leg_residuals(rows - 1e-7 * u, e)) / 2e-7 for u in np.eye(12)], -1
    )
    var = np.concatenate([sigma[:, [2] * 6], sigma[:, [0] * 3], sigma[:, [1] * 3]], axis=1) ** 2
    return np.linalg.cholesky((a * var[:, None, :]) @ np.swapaxes(a, 1, 2))


def fixed_weight_fit(rows, chol, scale, iterations=4):
    """Gauss-Newton from the drawing on the residuals whitened by ``chol`` (held fixed), with a
    central-difference Jacobian and minimum-norm steps (numpy's lstsq)."""

    def whitened(z):
        return np.linalg.solve(chol, leg_residuals(rows, z * scale)[:, :, None]).ravel()

    z = np.zeros(scale.size)
    for _ in range(iterations):
        step = np.linalg.lstsq(central_difference(whitened, z, 1e-3), -whitened(z), rcond=1e-8)[0]
        z = z + step
    return z


def test_one_outlier_converges_to_the_fixed_weight_fit(tmp_path, capsys):
    """+0.1 mm on q3 of the first row (100 times sigma_q): "did not converge" before (the
    cost's rounding hid the last steps' decrease, and re-weighting at every trial point made
    the step no descent direction); now exit 0, the row named, and the estimate is the fit
    with the weights of the estimate held fixed (an independent least-squares solve from the
    drawing reproduces it to 1e-5 of its standard deviation)."""
    path, line = with_outlier(tmp_path, "q3", 1e-4)
    assert main([str(PROBLEM), str(path), "-o", str(tmp_path / "out")]) == 0
    err = capsys.readouterr().err
    assert "did not converge" not in err and f"line {line}" in err
    res = casadi_pm.calibrate(PROBLEM, path)
    assert res.converged and res.outliers[0][0] == line
    problem = casadi_pm.load_problem(PROBLEM)
    meas = read_measurements(path, problem.actuators, problem.platform.euler)
    rows = np.hstack([meas.q, meas.point, meas.euler])
    z_fit = fixed_weight_fit(rows, whitening(rows, meas.sigma, res.estimate), res.scale)
    basis = res.identifiable_basis  # the fit's null directions (the platform frame's shift) are arbitrary
    gap = (basis @ (basis.T @ (z_fit - res.estimate / res.scale))) * res.scale
    assert np.max(np.abs(gap) / res.std) < 1e-5
    # and the estimate is not the drawing: the check compares two fits, not two zeros
    assert np.max(np.abs(res.estimate) / res.std) > 3


def test_the_most_likely_outlier_is_named_and_the_rows_it_pulls_off_are_said_to_follow(tmp_path):
    """1 mm on one actuator reading: the 6-robust-sigma rule flags 13 rows, 12 of them clean;
    the warning names the bad row as the most likely and says the 12 follow from it, which
    a real refit without the bad row (not the linearised one the warning uses) confirms."""
    path, line = with_outlier(tmp_path, "q3", 1e-3, row=7)
    res = casadi_pm.calibrate(PROBLEM, path)
    assert res.converged and len(res.outliers) > 5 and res.outliers[0][0] == line
    (words,) = [w for w in res.warnings if "far off the fit" in w]
    assert f"line {line} ({res.outliers[0][1]:.3g} x) is the most likely outlier" in words
    others = [other for other, _ in res.outliers[1:]]
    assert f"{len(others) - 10} more follow from it" in words and "still off" not in words
    assert all(f"line {other} " in words for other in others[:10])
    kept = [text for n, text in enumerate(path.read_text().splitlines(), start=1) if n != line]
    path.write_text("\n".join(kept) + "\n")
    assert casadi_pm.calibrate(PROBLEM, path).outliers == ()
