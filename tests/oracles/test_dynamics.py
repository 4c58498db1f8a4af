"""Inverse dynamics along a timed trajectory (casadi_pm/precision/dynamics.py) against
independent numbers: a plain NumPy Newton-Euler and virtual work from the leg unit vectors and
lever arms, the static forces at rest and at constant velocity, and the truncation error of the
second-order differences on a trajectory of known acceleration."""

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

import casadi_pm
from casadi_pm.cli import optimize as cli
from casadi_pm.errors import ProblemError
from casadi_pm.precision.dynamics import time_derivatives
from support import loaded_hexapod
from tests.support import zyx_rotation

G = np.array([0.0, 0.0, -9.81])
EXAMPLE = Path(__file__).resolve().parents[2] / "problems" / "hexapod_motion.yaml"


def _problem(points, euler, duration, unit="m", load=(120.0, -80.0, -300.0), **extra):
    s = {"m": 1.0, "mm": 1000.0}[unit]
    data = loaded_hexapod("moving", unit, s)
    data["platform"]["euler"] = "zyx"
    data["load"] = {"force": list(load)}
    data["poses"] = []
    data["workspace"] = {
        "trajectory": {
            "points": [[float(v) * s for v in p] for p in points],
            "euler": [[float(v) for v in e] for e in euler],
            "samples": len(points),
            "duration": duration,
        }
    }
    data.update(extra)
    return data


def _manoeuvre(n, duration=1.2):
    """Surge, sway, heave and three rotations, smooth in time: one waypoint per sample (m, rad)."""
    t = np.linspace(0.0, duration, n)
    w = 2 * np.pi / duration
    points = np.stack([0.08 * np.sin(w * t), 0.03 * np.sin(2 * w * t), 1.1 + 0.05 * (1 - np.cos(w * t))], axis=1)
    euler = np.stack([0.25 * np.sin(w * t), 0.2 * np.sin(w * t + 0.4), -0.15 * np.cos(2 * w * t)], axis=1)
    return t, points, euler


def _numpy_newton_euler(data, mode, vel_acc):
    """SI NumPy from the joint centres only: legs supply W = sum f_i (u_i, r_i x u_i) at P, and
    W = (m (a_C - g) - F_load, I alpha + omega x I omega + c x m (a_C - g)), c = R (CoM - P)."""
    s = {"m": 1.0, "mm": 1e-3}[data["units"]["length"]]
    acc, omega, alpha = vel_acc
    base, plat = mode.joint_centres.base * s, mode.joint_centres.platform * s
    point, rot = np.asarray(mode.platform_point) * s, np.asarray(mode.orientation)
    u = (plat - base) / np.linalg.norm(plat - base, axis=1)[:, None]
    a = np.hstack([u, np.cross(plat - point, u)])  # row i: (u_i, r_i x u_i)
    pay = data["payload"]
    c = rot @ ((np.array(pay["center_of_mass"]) - np.array(data["platform"]["point"])) * s)
    a_c = acc * s + np.cross(alpha, c) + np.cross(omega, np.cross(omega, c))
    xx, yy, zz, xy, xz, yz = pay["inertia"]
    inertia = rot @ np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]) @ rot.T
    force = pay["mass"] * (a_c - G)
    moment = inertia @ alpha + np.cross(omega, inertia @ omega) + np.cross(c, force)
    wrench = np.concatenate([force - np.array(data["load"]["force"]), moment])
    return np.linalg.solve(a.T, wrench), moment / s  # N, and the moment in N per file length unit


def _modes(result, tag="initial"):
    return [getattr(p, tag).selected for p in result.poses]


@pytest.mark.parametrize("unit", ["m", "mm"])
def test_leg_forces_against_numpy_newton_euler(unit):
    """A 3-D manoeuvre with every Euler angle moving, a payload off P with products of inertia
    and a load force: every sample's dynamic leg forces equal the NumPy Newton-Euler + virtual
    work (fed the module's accelerations) to 1e-9, in metres and in mm; the angular velocity
    and acceleration agree with vee(R' R^T) of the commanded rotations (NumPy) to the differences' O(h^2)."""
    t, points, euler = _manoeuvre(41)
    data = _problem(points, euler, float(t[-1]), unit)
    result = casadi_pm.analyze(casadi_pm.load_problem(data))
    rec = result.dynamics["initial"]
    assert rec.times == pytest.approx(t, abs=1e-12)
    for k, mode in enumerate(_modes(result)):
        f, moment = _numpy_newton_euler(
            data, mode, (rec.acceleration[k], rec.angular_velocity[k], rec.angular_acceleration[k])
        )
        assert np.allclose(rec.leg_forces[k], f, rtol=1e-9, atol=1e-9 * np.abs(f).max())
        assert np.allclose(rec.wrench[k, 3:], moment, rtol=1e-9, atol=1e-9 * np.abs(moment).max())
    rots = np.array([zyx_rotation(*e) for e in euler])  # the commanded orientations, in NumPy
    assert np.allclose(rots, [m.orientation for m in _modes(result)], atol=1e-12)
    h = t[1] - t[0]
    omegas = np.zeros((len(t), 3))
    for k in range(1, len(t) - 1):  # central difference of R: omega = vee(R' R^T) + O(h^2)
        skew = (rots[k + 1] - rots[k - 1]) / (2 * h) @ rots[k].T
        omegas[k] = np.array([skew[2, 1] - skew[1, 2], skew[0, 2] - skew[2, 0], skew[1, 0] - skew[0, 1]]) / 2
    err_w = np.abs(rec.angular_velocity[1:-1] - omegas[1:-1]).max() / np.abs(omegas).max()
    alphas = (omegas[3:-1] - omegas[1:-3]) / (2 * h)  # at samples 2 .. n-3
    err_a = np.abs(rec.angular_acceleration[2:-2] - alphas).max() / np.abs(alphas).max()
    assert err_w < 6e-3 and err_a < 5e-2, (err_w, err_a)  # measured 2.8e-3, 2.7e-2 (both O(h^2))
    worst = [leg.worst_dynamic_force for leg in rec.legs]
    assert worst == pytest.approx([rec.leg_forces[np.argmax(np.abs(c)), i] for i, c in enumerate(rec.leg_forces.T)])
    leg = rec.legs[0]
    assert leg.worst_dynamic_time == pytest.approx(t[leg.worst_dynamic_sample - 1])
    assert leg.worst_dynamic_point == pytest.approx(points[leg.worst_dynamic_sample - 1] * {"m": 1, "mm": 1e3}[unit])


def test_still_trajectory_gives_the_static_forces():
    """A trajectory that stays still: zero velocity and acceleration, and the dynamic leg forces
    equal the static ones of "Precision under load" (results/loads.py) at the same pose."""
    point, e = [0.03, -0.02, 1.12], [0.05, -0.04, 0.03]
    data = _problem([point] * 6, [e] * 6, 2.0)
    result = casadi_pm.analyze(casadi_pm.load_problem(data))
    rec = result.dynamics["initial"]
    for arr in (rec.velocity, rec.acceleration, rec.angular_velocity, rec.angular_acceleration):
        assert np.abs(arr).max() < 1e-12
    static = result.loads["initial"].leg_forces
    assert np.allclose(rec.leg_forces, static, rtol=1e-10, atol=1e-10 * np.abs(static).max())
    f, _ = _numpy_newton_euler(data, _modes(result)[0], (np.zeros(3), np.zeros(3), np.zeros(3)))
    assert np.allclose(rec.leg_forces[0], f, rtol=1e-9)


def test_constant_velocity_line_gives_the_static_forces():
    """A straight line at constant speed, fixed orientation: P's velocity is the chord over the
    duration, no acceleration, and the dynamic forces are the static ones (Newton's first law)."""
    a, b, e = np.array([-0.06, 0.04, 1.05]), np.array([0.07, -0.02, 1.17]), [0.02, 0.03, -0.01]
    data = _problem([a + (b - a) * s for s in np.linspace(0, 1, 9)], [e] * 9, 0.8, "mm")
    result = casadi_pm.analyze(casadi_pm.load_problem(data))
    rec = result.dynamics["initial"]
    assert rec.velocity == pytest.approx(np.tile((b - a) * 1000 / 0.8, (9, 1)), rel=1e-9)
    assert np.abs(rec.acceleration).max() < 1e-6  # mm/s^2: rounding of the sampled mm positions
    assert np.abs(rec.angular_velocity).max() < 1e-12
    static = rec.static_leg_forces
    assert np.allclose(rec.leg_forces, static, rtol=1e-9, atol=1e-9 * np.abs(static).max())
    assert np.allclose(static, result.loads["initial"].leg_forces, rtol=1e-12)


def _sine_errors(n, amplitude=0.08, w=2 * np.pi / 1.5):
    t = np.linspace(0.0, 1.5, n)
    x = amplitude * np.sin(w * t)
    points = np.stack([x, np.zeros(n), np.full(n, 1.1)], axis=1)
    euler = np.stack([np.zeros(n), 0.05 * np.sin(w * t), np.zeros(n)], axis=1)
    rec = casadi_pm.analyze(casadi_pm.load_problem(_problem(points, euler, 1.5))).dynamics["initial"]
    return t, rec, amplitude * w * np.cos(w * t), -amplitude * w**2 * np.sin(w * t)


def test_sine_accelerations_to_the_second_order_truncation():
    """x(t) = A sin(w t): the second difference's truncation error is h^2/12 |x''''| <= h^2/12 A w^4
    inside and 11/12 h^2 A w^4 at the ends (one-sided, four points); the first difference's
    h^2/6 A w^3 inside and h^2/3 A w^3 at the ends.  Halving h divides the error by ~4 (order 2)."""
    amplitude, w = 0.08, 2 * np.pi / 1.5
    errs = []
    for n in (31, 61):
        t, rec, v, a = _sine_errors(n, amplitude, w)
        h = t[1] - t[0]
        err_a, err_v = np.abs(rec.acceleration[:, 0] - a), np.abs(rec.velocity[:, 0] - v)
        assert err_a[1:-1].max() <= h**2 / 12 * amplitude * w**4 * (1 + 1e-6)
        assert err_a[[0, -1]].max() <= 11 / 12 * h**2 * amplitude * w**4 * (1 + 1e-6)
        assert err_v[1:-1].max() <= h**2 / 6 * amplitude * w**3 * (1 + 1e-6)
        assert err_v[[0, -1]].max() <= h**2 / 3 * amplitude * w**3 * (1 + 1e-6)
        # roll psi alone (zyx: R = Rz(phi) Ry(theta) Rx(psi), phi = theta = 0): omega = (psi', 0, 0)
        psi_dd = -0.05 * w**2 * np.sin(w * t)
        assert np.abs(rec.angular_acceleration[1:-1, 0] - psi_dd[1:-1]).max() <= h**2 / 12 * 0.05 * w**4 * (1 + 1e-6)
        assert np.abs(rec.angular_velocity[:, 1:]).max() < 1e-12
        errs.append(err_a[1:-1].max())
        peak = next(p for p in rec.peaks if p.quantity == "acceleration")
        assert peak.value == pytest.approx(np.abs(rec.acceleration[:, 0]).max())
    assert 3.5 < errs[0] / errs[1] < 4.5


def test_time_derivatives_of_a_cubic_are_exact():
    """Second-order differences are exact on a quadratic (x' inside and at the ends) and x'' on
    a quadratic too; on a cubic x' inside errs by h^2/6 x''' exactly."""
    t = np.linspace(0.5, 1.5, 7)
    h = t[1] - t[0]
    d1, d2 = time_derivatives(t, (3 * t**2 - t + 2)[:, None])
    assert d1[:, 0] == pytest.approx(6 * t - 1, abs=1e-10)
    assert d2[:, 0] == pytest.approx(np.full(7, 6.0), abs=1e-8)
    d1, _ = time_derivatives(t, (t**3)[:, None])
    assert d1[1:-1, 0] == pytest.approx(3 * t[1:-1] ** 2 + h**2, abs=1e-10)
    with pytest.raises(ValueError):
        time_derivatives(t[:3], np.zeros((3, 1)))


@pytest.mark.parametrize(
    "edit, path",
    [
        ({"duration": -1.0}, r"workspace\.trajectory\.duration"),
        ({"duration": "soon"}, r"workspace\.trajectory\.duration"),
        ({"duration": 1e6}, r"workspace\.trajectory\.duration: expected a duration"),
        ({"samples": 3, "points": [[0, 0, 1.1]] * 3, "euler": [[0, 0, 0]] * 3}, r"workspace\.trajectory\.samples"),
        ({"speed": 2.0}, r"workspace\.trajectory"),
    ],
    ids=["negative", "string", "too-long", "three-samples", "unknown-key"],
)
def test_bad_timing_names_the_key_path(edit, path):
    t, points, euler = _manoeuvre(5)
    data = _problem(points, euler, 1.0)
    data["workspace"]["trajectory"].update(edit)
    with pytest.raises(ProblemError, match=path):
        casadi_pm.load_problem(data)


def test_untimed_trajectory_has_no_dynamics():
    t, points, euler = _manoeuvre(5)
    data = _problem(points, euler, 1.0)
    del data["workspace"]["trajectory"]["duration"]
    result = casadi_pm.analyze(casadi_pm.load_problem(data))
    assert result.dynamics is None
    assert "dynamics" not in result.to_dict()


def test_example_cli_writes_the_section_and_bad_input_exits_2(tmp_path):
    """The shipped example analysed by the CLI: result.json's dynamics section and report.md's
    table; the same file with a negative duration exits with 2 naming the key path."""
    out = tmp_path / "out"
    assert cli.main([str(EXAMPLE), "--analyze-only", "--no-plots", "-o", str(out)]) == 0
    dyn = json.loads((out / "result.json").read_text())["dynamics"]["initial"]
    assert len(dyn["times"]) == 31 and len(dyn["leg_forces"][0]) == 6
    report = (out / "report.md").read_text()
    assert "## Dynamics along the trajectory" in report and "worst dynamic force (N)" in report
    data = yaml.safe_load(EXAMPLE.read_text())
    data["workspace"]["trajectory"]["duration"] = -1.5
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(data))
    assert cli.main([str(bad), "--analyze-only", "--no-plots", "-o", str(tmp_path / "bad")]) == 2


def test_max_leg_force_bounds_the_dynamic_forces_too():
    """A limit between the worst static and the worst dynamic force: with a timed trajectory it
    bounds the dynamic forces too, so the start violates it at exactly the samples and legs whose
    NumPy Newton-Euler force is beyond it, and the report says so."""
    from casadi_pm.output.dynamics_report import report_lines

    t, points, euler = _manoeuvre(21)
    data = _problem(points, euler, float(t[-1]))
    rec = casadi_pm.analyze(casadi_pm.load_problem(data)).dynamics["initial"]
    static, dynamic = np.abs(rec.static_leg_forces).max(), np.abs(rec.leg_forces).max()
    assert dynamic > 1.05 * static
    limit = float((static + dynamic) / 2)
    data["constraints"] = {"max_leg_force": limit}
    result = casadi_pm.analyze(casadi_pm.load_problem(data))
    found = sorted((v.pose, v.what) for v in result.diagnostics.initial_violations if v.kind == "max_leg_force")
    beyond = []
    for k, mode in enumerate(_modes(result)):
        f, _ = _numpy_newton_euler(
            data, mode, (rec.acceleration[k], rec.angular_velocity[k], rec.angular_acceleration[k])
        )
        beyond += [(k + 1, f"q{i + 1}") for i in np.nonzero(np.abs(f) > limit)[0]]
    assert found and found == sorted(beyond)
    line = next(x for x in report_lines(result) if "max_leg_force" in x)
    assert "the static and the dynamic forces" in line and f"{dynamic:.4g} N is BEYOND it" in line


def test_more_samples_than_waypoints_is_said(capsys):
    """Three waypoints sampled 12 times: the corners' accelerations are artefacts of the
    sampling; the load says so once (one waypoint per sample: nothing said)."""
    coarse = _problem([[0, 0, 1.1], [0, 0, 1.2], [0, 0, 1.1]], [[0, 0, 0]] * 3, 2.0)
    coarse["workspace"]["trajectory"]["samples"] = 12
    casadi_pm.load_problem(coarse)
    assert "12 samples on 3 waypoints" in capsys.readouterr().err
    casadi_pm.load_problem(_problem([[0, 0, 1.1 + 0.01 * k] for k in range(6)], [[0, 0, 0]] * 6, 2.0))
    assert "waypoints" not in capsys.readouterr().err
