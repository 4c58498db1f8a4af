"""Precision under load (casadi_pm/precision/stiffness.py) against independent numbers: the
cubic configuration's textbook stiffness, a plain NumPy virtual-work computation from the
leg unit vectors and moment arms, scipy's generalised eigensolver, and the compliance
objective's optimum re-checked in NumPy."""

import itertools
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

import casadi_pm
from casadi_pm.errors import ProblemError
from casadi_pm.precision.stiffness import load_model
from support import loaded_hexapod
from tests.support import solve

G = np.array([0.0, 0.0, -9.81])


def cube_legs(hc):
    """The cubic configuration: six legs along the six edges of a cube (space diagonal
    vertical, centre at the origin) that touch neither end of that diagonal; base joints at the
    three lower middle vertices, platform joints at the three upper ones.  ``hc`` is the
    height between the two joint planes (the edge is sqrt(3) hc)."""
    a = np.sqrt(3) * hc
    corners = [np.array(v, float) * a - a / 2 for v in itertools.product((0, 1), repeat=3)]
    d, z = np.ones(3) / np.sqrt(3), np.array([0.0, 0.0, 1.0])
    v = np.cross(d, z)
    vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    turn = np.eye(3) + vx + vx @ vx / (1 + d @ z)  # the diagonal onto z
    corners = [turn @ c for c in corners]
    legs = []
    for i, j in itertools.combinations(range(8), 2):
        edge = np.isclose(np.linalg.norm(corners[i] - corners[j]), a)
        if edge and max(abs(corners[i][2]), abs(corners[j][2])) < a / 2:  # not at a diagonal's end
            lo, hi = sorted((corners[i], corners[j]), key=lambda c: c[2])
            legs.append((lo, hi))
    assert len(legs) == 6
    return sorted(legs, key=lambda bp: np.arctan2(*(bp[0] + bp[1])[1::-1]))


def modes(result, tag="initial"):
    return [getattr(p, tag).selected for p in result.poses]


def loads_of(problem, ms):
    return load_model(problem).batch(
        [m.jacobian for m in ms],
        [list(m.actuators.values()) for m in ms],
        [m.orientation for m in ms],
        [[m.euler.phi, m.euler.psi, m.euler.theta] for m in ms],
    )


@pytest.mark.parametrize("stiffness", [{"k": 1.0}, {"E": 2.0, "area": "0.5*sqrt(3)*0.3"}])
def test_cubic_configuration(stiffness):
    """K = diag(2, 2, 2, 3/2 Hc^2, 3/2 Hc^2, 6 Hc^2) k at the cube's centre: T. Dehaeze, "Cubic
    configuration for the Stewart platform",
    https://tdehaeze.github.io/stewart-simscape/cubic-configuration.html (unit leg stiffness;
    Hc the height of the cube between the joint planes).  The E A / L form with E = 2 and
    A = sqrt(3) Hc / 2 gives k = 1 too: every leg is an edge, L = sqrt(3) Hc."""
    hc = 0.3
    legs = [{"base": b.tolist(), "platform": p.tolist()} for b, p in cube_legs(hc)]
    problem = casadi_pm.load_problem(
        {
            "name": "cube",
            "model": "hexapod",
            "hexapod": {"leg_type": "SPS", "legs": legs},
            "poses": [{"point": [0, 0, 0]}],
            "stiffness": {"leg": stiffness},
            "payload": {"mass": 1.0},
        }
    )
    result = casadi_pm.analyze(problem)
    k = loads_of(problem, modes(result)).stiffness[0]
    expected = np.diag([2, 2, 2, 1.5 * hc**2, 1.5 * hc**2, 6 * hc**2])
    assert np.max(np.abs(k[:3, :3] - expected[:3, :3])) < 1e-9
    assert np.max(np.abs(k[3:, 3:] - expected[3:, 3:])) < 1e-9
    assert np.max(np.abs(k[:3, 3:])) < 1e-9  # decoupled at the cube's centre
    rec = result.loads["initial"]
    assert [a.stiffness_min for a in rec.axes] == pytest.approx(np.diag(expected), abs=1e-9)
    assert rec.translational_eigenvalues_min == pytest.approx(2.0, abs=1e-9)


def _hexapod(unit="m", scale=1.0, **extra):
    problem = loaded_hexapod("loaded", unit, scale)
    problem["stiffness"] = {"leg": {"E": 2.1e11, "area": [1.2e-4, 1.1e-4, 1.3e-4, 1.2e-4, 1.0e-4, 1.25e-4]}}
    problem.update(extra)
    return problem


def _random_poses(rng, n, scale=1.0):
    out = []
    for _ in range(n):
        point = [rng.uniform(-0.1, 0.1) * scale, rng.uniform(-0.1, 0.1) * scale, rng.uniform(1.0, 1.2) * scale]
        out.append({"point": point, "euler": rng.uniform(-0.12, 0.12, 3).tolist()})
    return out


def _virtual_work(problem_dict, mode, scale=1.0):
    """NumPy from the joint centres only (SI: metres, N, kg): the leg unit vectors u_i and moment
    arms r_i x u_i about P give dq = A (dP, w); equilibrium A^T f = -w; dq = -f / k; (dP, w) = A^-1 dq."""
    s = {"m": 1.0, "mm": 1e-3}[problem_dict["units"]["length"]]
    base, plat = mode.joint_centres.base * s, mode.joint_centres.platform * s
    point, rot = np.asarray(mode.platform_point) * s, np.asarray(mode.orientation)
    legs = plat - base
    length = np.linalg.norm(legs, axis=1)
    u = legs / length[:, None]
    a = np.hstack([u, np.cross(plat - point, u)])
    pay = problem_dict["payload"]
    arm = rot @ ((np.array(pay["center_of_mass"]) - np.array(problem_dict["platform"]["point"])) * s)
    weight = pay["mass"] * G
    wrench = np.concatenate([weight + np.array(problem_dict["load"]["force"]), np.cross(arm, weight)])
    f = -np.linalg.solve(a.T, wrench)
    leg = problem_dict["stiffness"]["leg"]
    k = leg["E"] * np.array(leg["area"]) / length  # N/m
    dx = np.linalg.solve(a, -f / k)
    xx, yy, zz, xy, xz, yz = pay["inertia"]
    inertia = rot @ np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]) @ rot.T
    cx = np.array([[0, -arm[2], arm[1]], [arm[2], 0, -arm[0]], [-arm[1], arm[0], 0]])
    m = pay["mass"]
    mass = np.block([[m * np.eye(3), -m * cx], [m * cx, inertia - m * cx @ cx]])
    stiff = a.T @ np.diag(k) @ a
    return f, dx, stiff, mass


@pytest.mark.parametrize("unit", ["m", "mm"])
def test_deflection_leg_forces_and_frequencies_against_numpy(unit):
    """Random poses of a loaded hexapod (payload off P, a load force, E A / L legs): the leg
    forces, the deflection (dP in the file's unit, w in rad) and every natural frequency agree
    with the NumPy virtual work and scipy.linalg.eigh(K, M) in SI, in metres and in mm."""
    scale = {"m": 1.0, "mm": 1000.0}[unit]
    rng = np.random.default_rng(7)
    data = _hexapod(unit, scale, poses=_random_poses(rng, 6, scale))
    problem = casadi_pm.load_problem(data)
    result = casadi_pm.analyze(problem)
    rec = result.loads["initial"]
    firsts = []
    for k, mode in enumerate(modes(result)):
        f, dx, stiff, mass = _virtual_work(data, mode)
        assert np.allclose(rec.leg_forces[k], f, rtol=1e-9, atol=1e-9 * np.abs(f).max())
        dx_file = np.concatenate([dx[:3] * scale, dx[3:]])
        assert np.allclose(rec.deflection[k], dx_file, rtol=1e-8, atol=1e-9 * np.abs(dx_file).max())
        omega2 = scipy.linalg.eigh(stiff, mass, eigvals_only=True)
        hz = np.sqrt(omega2) / (2 * np.pi)
        ours = loads_of(problem, [mode]).frequencies[0]
        assert ours == pytest.approx(hz, rel=1e-8)
        firsts.append(hz[0])
    assert rec.first_frequencies_hz == pytest.approx(firsts, rel=1e-8)
    assert rec.first_frequency_hz == pytest.approx(min(firsts), rel=1e-8)
    worst = int(np.argmax([np.abs(lf).max() for lf in rec.leg_forces]))
    assert max(abs(leg.worst_force) for leg in rec.legs) == pytest.approx(np.abs(rec.leg_forces[worst]).max())


def test_compliance_optimum_and_leg_force_limit():
    """min max |dP| over 3 poses with a leg-force limit 3 % below the start's worst: the optimum
    deflects less than the start, keeps every leg force within the limit (NumPy re-check), and
    its reported objective is the NumPy max |dP| at the final design."""
    rng = np.random.default_rng(3)
    data = _hexapod(poses=_random_poses(rng, 3))
    data["hexapod"]["layout"].update({"platform_radius": "r", "base_spacing": "sb", "platform_spacing": "sp"})
    data["design"] = {
        "r": {"initial": 0.5, "lower": 0.3, "upper": 0.7},
        "sb": {"initial": 0.35, "lower": 0.15, "upper": 1.2},
        "sp": {"initial": 0.4, "lower": 0.15, "upper": 1.2},
    }
    data["objective"] = {"kind": "compliance"}
    start = casadi_pm.analyze(casadi_pm.load_problem(data))
    worst_force = max(abs(leg.worst_force) for leg in start.loads["initial"].legs)
    data["constraints"] = {"max_leg_force": 0.97 * worst_force}
    problem = casadi_pm.load_problem(data)
    result, _ = solve(problem)
    assert result.solver.success
    assert result.objective.final < 0.98 * result.objective.initial
    assert any(v.kind == "max_leg_force" for v in result.diagnostics.initial_violations)
    assert not [v for v in result.diagnostics.final_violations if v.kind.startswith("max_")]
    numpy_dx, numpy_f = [], []
    for mode in modes(result, "final"):
        f, dx, _, _ = _virtual_work(data, mode)
        numpy_dx.append(np.abs(dx[:3]).max())
        numpy_f.append(np.abs(f).max())
    assert result.objective.final == pytest.approx(max(numpy_dx), rel=1e-9)
    assert result.objective.initial == pytest.approx(
        max(np.abs(_virtual_work(data, m)[1][:3]).max() for m in modes(result)), rel=1e-9
    )
    assert max(numpy_f) <= 0.97 * worst_force * (1 + 1e-6)


@pytest.mark.parametrize(
    "patch, path",
    [
        ({"stiffness": {"leg": {"k": [1.0, 2.0]}}}, "stiffness.leg.k"),
        ({"stiffness": {"leg": {"E": 2e11}}}, "stiffness.leg.area"),
        ({"stiffness": {"leg": {"k": 1.0, "E": 2e11, "area": 1e-4}}}, "stiffness.leg"),
        ({"stiffness": {"leg": {"k": -1.0}}}, "stiffness.leg.k"),
        ({"payload": {"mass": 0}}, "payload.mass"),
        ({"payload": {"mass": 1, "inertia": [1, 1, 5, 0, 0, 0]}}, "payload.inertia"),
        ({"payload": {"mass": 1, "centre": [0, 0, 0]}}, "payload.centre"),
        ({"objective": {"kind": "compliance", "rows": ["X", "rx"]}}, "objective.rows[1]"),
        ({"constraints": {"max_deflection": -1}}, "constraints.max_deflection"),
        ({"stiffness": None, "constraints": {"max_deflection": 0.1}}, "constraints.max_deflection"),
        (
            {"payload": None, "load": {"force": [0, 0, 0]}, "constraints": {"max_leg_force": 10}},
            "constraints.max_leg_force",
        ),
    ],
)
def test_bad_inputs_name_the_key(patch, path):
    data = _hexapod(poses=[{"point": [0, 0, 1.1]}])
    data.update(patch)
    data = {k: v for k, v in data.items() if v is not None}
    with pytest.raises(ProblemError) as err:
        casadi_pm.load_problem(data)
    assert err.value.path == path


def test_units_converted_once():
    """k in N/m and inertia in kg m^2 as written, E A a force: the mm file holds k in N/mm and
    inertia in kg mm^2, and its result is the metre file's with lengths x 1000."""
    pm = casadi_pm.load_problem(_hexapod("m", 1.0, poses=[{"point": [0, 0, 1.1]}]))
    pmm = casadi_pm.load_problem(_hexapod("mm", 1000.0, poses=[{"point": [0, 0, 1100]}]))
    assert pmm.payload.inertia[0][0] == pytest.approx(pm.payload.inertia[0][0] * 1e6)
    assert pmm.stiffness.ea == pm.stiffness.ea
    km = casadi_pm.load_problem(
        {**_hexapod("m", 1.0, poses=[{"point": [0, 0, 1.1]}]), "stiffness": {"leg": {"k": 2e7}}}
    )
    kmm = casadi_pm.load_problem(
        {**_hexapod("mm", 1000.0, poses=[{"point": [0, 0, 1100]}]), "stiffness": {"leg": {"k": 2e7}}}
    )
    assert kmm.stiffness.k[0] == pytest.approx(2e4) and km.stiffness.k[0] == pytest.approx(2e7)
    a, b = (casadi_pm.analyze(p).loads["initial"] for p in (km, kmm))
    assert b.deflection[0, :3] == pytest.approx(a.deflection[0, :3] * 1000, rel=1e-9)
    assert b.deflection[0, 3:] == pytest.approx(a.deflection[0, 3:], rel=1e-9)
    assert b.leg_forces[0] == pytest.approx(a.leg_forces[0], rel=1e-9)
    assert b.first_frequency_hz == pytest.approx(a.first_frequency_hz, rel=1e-9)


def test_exchange_margins_of_the_load_constraints():
    """The exchange solve adds poses by constraint_margins: the two load constraints' relative
    slacks there are 1 - max|dP| / max_deflection and 1 - max|f| / max_leg_force (NumPy)."""
    from casadi_pm.design.exchange import constraint_margins
    from casadi_pm.numeric.analysis import Analyzer

    rng = np.random.default_rng(11)
    data = _hexapod(poses=_random_poses(rng, 4), constraints={"max_deflection": 2e-5, "max_leg_force": 900.0})
    problem = casadi_pm.load_problem(data)
    analyzer = Analyzer(problem)
    p = np.asarray(problem.design_initial, float)
    poses = analyzer.analyze_design(p)
    margins = constraint_margins(problem, analyzer, poses, p)
    result = casadi_pm.analyze(problem)
    ref = [_virtual_work(data, m) for m in modes(result)]
    assert margins["max_deflection"] == pytest.approx([1 - np.abs(dx[:3]).max() / 2e-5 for _, dx, _, _ in ref])
    assert margins["max_leg_force"] == pytest.approx([1 - np.abs(f).max() / 900.0 for f, _, _, _ in ref])


def test_load_moment_and_driving_forces():
    """Without a payload the static leg forces are model/statics.py's driving forces -J^T (F, M)
    (the file's moment conjugate to the Euler angles); the deflection is the NumPy one with the
    physical moment E^-T M, E = dw/d(euler) by central differences of the model's rotation."""
    from casadi_pm.model.rotations import rotation_from_euler

    rng = np.random.default_rng(5)
    data = _hexapod(poses=_random_poses(rng, 3), load={"force": [50.0, 20.0, -400.0], "moment": [30.0, -15.0, 25.0]})
    data.pop("payload")
    problem = casadi_pm.load_problem(data)
    result = casadi_pm.analyze(problem)
    rec = result.loads["initial"]
    assert rec.first_frequency_hz is None  # no mass: no frequencies
    for k, mode in enumerate(modes(result)):
        assert rec.leg_forces[k] == pytest.approx(mode.driving_forces, rel=1e-9, abs=1e-9)
        e = np.array([mode.euler.phi, mode.euler.psi, mode.euler.theta])
        rot, h = rotation_from_euler(e, "zyx"), 1e-6
        rates = []
        for j in range(3):
            step = np.eye(3)[j] * h
            d = (rotation_from_euler(e + step, "zyx") - rotation_from_euler(e - step, "zyx")) / (2 * h) @ rot.T
            rates.append([d[2, 1], d[0, 2], d[1, 0]])
        moment = np.linalg.solve(np.array(rates), np.array(data["load"]["moment"]))  # E^-T M: rates rows are E^T
        base, plat = mode.joint_centres.base, mode.joint_centres.platform
        length = np.linalg.norm(plat - base, axis=1)
        u = (plat - base) / length[:, None]
        a = np.hstack([u, np.cross(plat - mode.platform_point, u)])
        f = -np.linalg.solve(a.T, np.concatenate([data["load"]["force"], moment]))
        assert rec.leg_forces[k] == pytest.approx(f, rel=1e-7)
        leg = data["stiffness"]["leg"]
        dx = np.linalg.solve(a, -f * length / (leg["E"] * np.array(leg["area"])))
        assert rec.deflection[k] == pytest.approx(dx, rel=1e-7, abs=1e-7 * np.abs(dx).max())


def test_compliance_rows_with_rotations():
    """With characteristic_length the compliance entries are dX, dY, dZ and L rx, L ry, L rz."""
    data = _hexapod(poses=[{"point": [0.05, 0.0, 1.1], "euler": [0.1, 0.05, 0.0]}])
    data["objective"] = {"kind": "compliance", "characteristic_length": 0.5}
    problem = casadi_pm.load_problem(data)
    assert problem.objective.rows == ("X", "Y", "Z", "rx", "ry", "rz")
    result = casadi_pm.analyze(problem)
    dx = result.loads["initial"].deflection[0]
    assert result.objective.initial == pytest.approx(np.abs(np.concatenate([dx[:3], 0.5 * dx[3:]])).max(), rel=1e-12)


def test_refusals_of_the_front_ends():
    """A box workspace with the compliance objective (a load constraint there is accepted:
    tests/oracles/test_box_loads.py), and an axial stiffness on a revolute DH actuator."""
    import yaml

    data = _hexapod(poses=[], workspace={"box": {"x": [-0.05, 0.05], "y": [0, 0], "z": [1.0, 1.1]}})
    data["constraints"] = {"max_leg_force": 900.0}
    assert casadi_pm.load_problem(data).constraints.max_leg_force == 900.0
    data["objective"] = {"kind": "compliance"}
    with pytest.raises(ProblemError) as err:
        casadi_pm.load_problem(data)
    assert err.value.path == "objective.kind"
    dh = yaml.safe_load((Path(__file__).parents[1] / "tiny_valid.yaml").read_text())
    dh["matrices"]["A4"] = {"theta": "q1", "s": 0.3, "alpha": "pi/2"}
    dh["stiffness"] = {"leg": {"k": 1.0e7}}
    with pytest.raises(ProblemError) as err:
        casadi_pm.load_problem(dh)
    assert err.value.path == "stiffness.leg" and "q1 is revolute" in err.value.message


def test_payload_wrench():
    """The payload's wrench at P: m g, and R (CoM - P) x m g in the base frame."""
    data = _hexapod(poses=[{"point": [0.02, -0.03, 1.1], "euler": [0.2, -0.1, 0.15]}])
    result = casadi_pm.analyze(casadi_pm.load_problem(data))
    mode = modes(result)[0]
    pay = data["payload"]
    arm = mode.orientation @ (np.array(pay["center_of_mass"]) - np.array(data["platform"]["point"]))
    weight = pay["mass"] * G
    expected = np.concatenate([weight, np.cross(arm, weight)])
    assert result.loads["initial"].wrench[0] == pytest.approx(expected, rel=1e-12, abs=1e-9)


def test_fewer_legs_than_six():
    """A one-actuator DH mechanism: C is singular (K = C^+ has rank 1), no natural frequencies,
    and the deflection is still J_t k^-1 J_t^T w."""
    import yaml

    dh = yaml.safe_load((Path(__file__).parents[1] / "tiny_valid.yaml").read_text())
    dh.update({"stiffness": {"leg": {"k": 2.0e7}}, "payload": {"mass": 10.0}, "objective": {"kind": "compliance"}})
    problem = casadi_pm.load_problem(dh)
    result = casadi_pm.analyze(problem)
    rec = result.loads["initial"]
    assert rec.first_frequency_hz is None
    out = loads_of(problem, modes(result))
    jt, w = np.asarray(load_model(problem).pose_loads(*_inputs(modes(result)[0]))[3]), out.wrench[0]
    assert rec.deflection[0] == pytest.approx(jt @ jt.T @ w / 2.0e7, rel=1e-9)
    assert np.linalg.matrix_rank(out.stiffness[0], tol=1e-6 * np.abs(out.stiffness[0]).max()) == 1
    assert result.objective.initial == pytest.approx(np.abs(rec.deflection[0, :3]).max(), rel=1e-12)


def _inputs(mode):
    return (
        mode.jacobian,
        list(mode.actuators.values()),
        mode.orientation,
        [mode.euler.phi, mode.euler.psi, mode.euler.theta],
    )


@pytest.mark.parametrize(
    "patch, path",
    [
        ({"payload": {"mass": 1e300}}, "payload.mass"),
        ({"payload": {"mass": 1, "center_of_mass": [0, 0, 1e12]}}, "payload.center_of_mass[2]"),
        ({"stiffness": {"leg": {"E": 1e300, "area": 1e-4}}}, "stiffness.leg.E"),
        ({"payload": {"mass": 1, "gravity": [0, 0, -1e30]}}, "payload.gravity[2]"),
    ],
)
def test_huge_quantities_refused(patch, path):
    data = _hexapod(poses=[{"point": [0, 0, 1.1]}])
    data.update(patch)
    with pytest.raises(ProblemError) as err:
        casadi_pm.load_problem(data)
    assert err.value.path == path


def test_precision_objective_with_a_leg_force_limit_in_mm():
    """The load case scales forces in the dimensionless NLP; the precision objective's epigraph t
    is not a force, so it comes back as the recomputed objective, and the limit holds (NumPy)."""
    rng = np.random.default_rng(3)
    data = _hexapod("mm", 1000.0, poses=_random_poses(rng, 3, 1000.0))
    data["hexapod"]["layout"].update({"platform_radius": "r"})
    data["design"] = {"r": {"initial": 500.0, "lower": 300.0, "upper": 700.0}}
    start = casadi_pm.analyze(casadi_pm.load_problem(data))
    limit = 0.99 * max(abs(leg.worst_force) for leg in start.loads["initial"].legs)
    data["constraints"] = {"max_leg_force": limit}
    result, _ = solve(casadi_pm.load_problem(data))
    assert result.solver.success
    assert result.objective.final_epigraph_t == pytest.approx(result.objective.final, rel=1e-6)
    assert max(np.abs(_virtual_work(data, m)[0]).max() for m in modes(result, "final")) <= limit * (1 + 1e-6)


@pytest.mark.parametrize(
    "leg, key",
    [({"k": 3.0e4 / 1e3}, "stiffness.leg.k"), ({"E": 2.1e11, "area": 150.0}, "stiffness.leg.area")],
    ids=["k in N/mm as N/m", "area in mm^2 as m^2"],
)
def test_a_stiffness_unit_slip_is_said_once_at_load(leg, key, capsys):
    import yaml

    data = yaml.safe_load((Path(__file__).parents[2] / "problems" / "hexapod_payload.yaml").read_text())
    data["stiffness"] = {"leg": leg}
    casadi_pm.load_problem(data)
    err = capsys.readouterr().err
    assert f"warning: {key}:" in err and "SI as written" in err
    data["stiffness"] = {"leg": {"E": 2.1e11, "area": 1.2e-4}}  # the shipped legs: nothing said
    casadi_pm.load_problem(data)
    assert "warning" not in capsys.readouterr().err
