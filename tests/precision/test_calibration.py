"""Kinematic calibration (casadi_pm/precision/calibration/): synthetic round trips.

A nominal semi-regular hexapod is perturbed within its tolerances (joint centres 20 um,
leg offsets 10 um); measurements are simulated from the exact inverse kinematics of the
perturbed machine with plain NumPy from the perturbed joint coordinates (nothing of the
calibration code path), with noise; the calibration must recover every identifiable
combination within 3 sigma of its own reported covariance, bring the residual down to the
noise level, and flag, not absorb, the combinations no measurement can see.  Those are
derived analytically below and checked with the NumPy simulation itself.
"""

import numpy as np
import pytest
from scipy.stats import chi2

import casadi_pm
from casadi_pm.model.geometric_errors import error_names
from casadi_pm.precision import calibration as cal
from casadi_pm.precision.calibration.residuals import _Residuals
from casadi_pm.spec.measurements import Measurements
from support import semi_regular_hexapod, zyx_rotation


@pytest.fixture(autouse=True)
def _no_compiled_code(monkeypatch):
    """Nothing here is compiled C (set per test: a module-level setting would leak into
    the other test files of the same process)."""
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")


# the semi-regular layout of casadi_pm/spec/hexapod.py, written out again: (centre deg, side)
LAYOUT = (
    ((0, -1), (-60, 1)),
    ((0, 1), (60, -1)),
    ((120, -1), (60, 1)),
    ((120, 1), (180, -1)),
    ((240, -1), (180, 1)),
    ((240, 1), (300, -1)),
)
NOISE = 1e-6  # 1 um


def circle(radius, spacing, deg, side):
    a = np.radians(deg) + side * spacing / 2
    return np.array([radius * np.cos(a), radius * np.sin(a), 0.0])


BASE = np.array([circle(1.0, 0.3, *b) for b, _ in LAYOUT])
PLAT = np.array([circle(0.5, 0.3, *c) for _, c in LAYOUT])


def leg_lengths(point, euler, db, dc, dp, p_nominal=(0.0, 0.0, 0.0)):
    """Leg lengths of the perturbed machine with its (built) point P at ``point``."""
    r = zyx_rotation(*euler)
    t = np.asarray(point) - r @ (np.asarray(p_nominal) + dp)
    return np.linalg.norm(t + (r @ (PLAT + dc).T).T - (BASE + db), axis=1)


@pytest.fixture(scope="module")
def problem():
    data = semi_regular_hexapod(
        workspace={
            "grid": {"x": [-0.2, 0.2, 3], "y": [-0.2, 0.2, 3], "z": [1.0, 1.3, 2]},
            "orientations": [[0, 0, 0], [0.25, 0, 0], [0, 0.2, 0], [0, 0, 0.2], [-0.25, -0.15, 0.1]],
        }
    )
    return casadi_pm.load_problem(data)


@pytest.fixture(scope="module")
def truth():
    """Deviations within tolerance, in the order of error_names: base, platform, offsets, P (0)."""
    rng = np.random.default_rng(7)
    db, dc = rng.uniform(-2e-5, 2e-5, (6, 3)), rng.uniform(-2e-5, 2e-5, (6, 3))
    off = rng.uniform(-1e-5, 1e-5, 6)
    return db, dc, off, np.zeros(3)


def vector(db, dc, off, dp):
    return np.concatenate([db.ravel(), dc.ravel(), off, dp])


def simulate(problem, truth, kind, n=40, seed=3):
    """Measurements at ``n`` seeded workspace poses: full poses (q, P, angles) with noise on
    all three, or points (q exact, P with noise)."""
    db, dc, off, dp = truth
    rng = np.random.default_rng(seed)
    idx = rng.choice(len(problem.poses), n, replace=False)
    q, pts, eul = [], [], []
    for i in idx:
        pose = problem.poses[i]
        q.append(leg_lengths(pose.point, pose.euler, db, dc, dp) - off)  # length = q + offset
        pts.append(np.array(pose.point))
        eul.append(np.array(pose.euler))
    q, pts, eul = np.array(q), np.array(pts), np.array(eul)
    exact = (q.copy(), pts.copy(), eul.copy())
    if kind == "pose":
        q += rng.normal(0, NOISE, q.shape)
        pts += rng.normal(0, NOISE, pts.shape)
        eul += rng.normal(0, NOISE, eul.shape)  # 1 urad
        sigma = np.tile([NOISE, NOISE, NOISE], (n, 1))
    else:
        pts += rng.normal(0, NOISE, pts.shape)
        sigma = np.tile([NOISE, 0.0, 0.0], (n, 1))
    meas = Measurements(kind, q, pts, eul if kind == "pose" else None, sigma, tuple(range(2, n + 2)), "sim.csv", ())
    return meas, exact


def check_within_3_sigma(res, e_true):
    """Every identifiable combination's error within 3 sigma of the reported covariance,
    per parameter and jointly (chi-square at 99.9 %)."""
    s = res.scale
    v = res.identifiable_basis  # scaled parameters
    z_err = v.T @ ((res.estimate - e_true) / s)
    cov_z = v.T @ (res.covariance / np.outer(s, s)) @ v
    assert np.all(np.abs(z_err) < 3 * np.sqrt(np.diag(cov_z)) + 1e-300)
    err_r = s * (v @ z_err)  # the identifiable part of each parameter's error
    assert np.all(np.abs(err_r) <= 3 * res.std + 1e-15)
    d2 = z_err @ np.linalg.solve(cov_z, z_err)
    assert d2 < chi2.ppf(0.999, res.rank)
    return d2


def test_full_pose_round_trip(problem, truth):
    """Full poses: the leg-length closure with the pose known.  Unidentifiable: the platform
    frame's origin.  P is measured, not the frame: moving the platform point P and every
    platform joint by the same vector in the platform frame leaves every leg length of every
    pose unchanged (t = P - R (P0 + d) and t + R (c_k + d) = P - R P0 + R c_k), 3 directions.
    The base joints are identifiable: the poses are measured in the base frame."""
    meas, (q, pts, eul) = simulate(problem, truth, "pose")
    db, dc, off, dp = truth
    shift = np.array([3e-3, -2e-3, 1e-3])  # the analytic null motion, checked on the simulation itself
    for i in range(5):
        a = leg_lengths(pts[i], eul[i], db, dc, dp)
        b = leg_lengths(pts[i], eul[i], db, dc + shift, dp + shift)
        assert np.max(np.abs(a - b)) < 1e-14
    res = cal.calibrate(problem, meas)
    assert res.converged and res.iterations <= 6
    assert len(res.parameters) == 45 and res.rank == 42
    assert res.singular_values[41] > 1e6 * res.singular_values[42]
    assert [c.recognised for c in res.unidentifiable] == [True] * 3
    assert all("shift of the platform frame" in c.description for c in res.unidentifiable)
    # noise level: the closure residual of the true machine at the noisy measurements
    noise_level = np.sqrt(
        np.mean([(leg_lengths(p, e, db, dc, dp) - (qq + off)) ** 2 for qq, p, e in zip(meas.q, meas.point, meas.euler)])
    )
    assert res.before.rms > 10 * noise_level
    assert res.after.rms < 1.5 * noise_level
    assert 0.6 < res.variance_factor < 1.5  # the stated sigmas are the simulated ones
    e_true = vector(db, dc, off, dp)
    check_within_3_sigma(res, e_true)
    # the estimate has no component along the unidentifiable combinations (left at the drawing)
    for c in res.unidentifiable:
        u = np.array([dict(c.components).get(n, 0.0) for n in res.parameters])
        assert abs(u @ (res.estimate / res.scale)) < 1e-6 * np.linalg.norm(res.estimate / res.scale)


def test_point_round_trip_flags_the_platform_orientation(problem, truth):
    """Points only (direct kinematics inside).  Unidentifiable, besides the frame's origin: its
    orientation.  Rotating every platform joint and P about the platform origin together
    (c_k -> Q c_k, P0 -> Q P0) is compensated by the platform turning by Q^T: same leg lengths,
    same measured point, 3 more directions (6 in all)."""
    meas, (q, pts, eul) = simulate(problem, truth, "point", n=45, seed=5)
    db, dc, off, dp = truth
    qrot = zyx_rotation(0.01, -0.02, 0.015)  # the analytic null motion on the simulation itself
    r = zyx_rotation(*eul[0])
    t = pts[0] - r @ dp
    a = np.linalg.norm(t + (r @ (PLAT + dc).T).T - (BASE + db), axis=1)
    b = np.linalg.norm(t + ((r @ qrot.T) @ (qrot @ (PLAT + dc).T)).T - (BASE + db), axis=1)
    assert np.max(np.abs(a - b)) < 1e-14
    res = cal.calibrate(problem, meas)
    assert res.converged and res.rank == 45 - 6
    kinds = sorted(c.description.split(":")[0] for c in res.unidentifiable)
    assert all(c.recognised for c in res.unidentifiable)
    assert sum("rotation of the platform frame" in k for k in kinds) == 3
    assert sum("shift of the platform frame" in k for k in kinds) == 3
    noise_level = NOISE
    assert res.before.rms > 10 * noise_level
    assert res.after.rms < 1.5 * noise_level
    check_within_3_sigma(res, vector(db, dc, off, dp))


def test_point_jacobian_matches_the_geometric_sensitivity(problem):
    """The implicit-function derivative dP/de of the point residual against the precision
    layer's own ``geometric_sensitivity`` Function (another implementation of the same theorem)."""
    from casadi_pm.precision.sensitivity import geometric_sensitivity_function

    fn, names = geometric_sensitivity_function(problem)
    assert tuple(names) == error_names(problem)
    pose = problem.poses[17]
    q = leg_lengths(pose.point, pose.euler, 0, 0, 0)[None, :]
    meas = Measurements("point", q, np.array([pose.point]), None, None, (1,), "x", ())
    im = cal.IdentificationModel(problem)
    cols = np.arange(len(names))
    _, _, jac, _ = _Residuals(im, meas, cols, np.ones(len(cols)))(np.zeros(len(names)))
    theta = np.array([*pose.point, pose.euler[0], pose.euler[2], pose.euler[1]])  # P0 = 0: P is the origin
    dx_de = np.array(fn(theta, q[0], np.concatenate([problem.design_initial, np.zeros(len(names))]))[0])
    assert np.max(np.abs(jac - dx_de[:3])) < 1e-10 * np.max(np.abs(dx_de[:3]))


def test_fixing_the_platform_point_makes_every_parameter_identifiable(problem, truth):
    meas, _ = simulate(problem, truth, "pose")
    res = cal.calibrate(problem, meas, parameters=["base_joint_*", "platform_joint_*", "leg_offset_*"])
    assert len(res.parameters) == res.rank == 42 and res.unidentifiable == ()
    check_within_3_sigma(res, vector(*truth)[:42])


def test_pose_selection_beats_random_sets(problem):
    """The greedy D-optimal set's O1 is above that of every one of 30 seeded random sets of the
    same size, and above the O1 of measuring every candidate pose (O1 is per measurement)."""
    n = 10
    sel = cal.select_poses(problem, n)
    assert len(set(sel.indices)) == n and sel.rank == 42
    cands = cal.PoseCandidates(problem, "pose")
    assert cands.index(sel.indices)["O1"] == pytest.approx(sel.index["O1"], rel=1e-10)
    rng = np.random.default_rng(11)
    random_o1 = [cands.index(rng.choice(len(problem.poses), n, replace=False))["O1"] for _ in range(30)]
    assert sel.index["O1"] > max(random_o1)
    assert sel.index["O1"] > sel.index_all["O1"]
    # the selected poses' actuator values are the drawing's inverse kinematics
    for k, i in enumerate(sel.indices[:3]):
        pose = problem.poses[i]
        assert np.allclose(sel.q[k], leg_lengths(pose.point, pose.euler, 0, 0, 0), atol=1e-12)


def test_calibrated_problem_file_loads_and_carries_the_estimate(problem, truth, tmp_path):
    """calibrated.yaml: explicit legs = drawing + estimate, the leg offsets in hexapod.offsets,
    P with its deviation, a fixed geometry.  Its leg lengths at the measured poses, recomputed
    here in plain NumPy from the file's numbers, are the measured actuator values (length =
    sign (q + offset)) to the noise level; calibrating it again finds nothing significant."""
    data = semi_regular_hexapod(
        workspace={
            "grid": {"x": [-0.2, 0.2, 3], "y": [-0.2, 0.2, 3], "z": [1.0, 1.3, 2]},
            "orientations": [[0, 0, 0], [0.25, 0, 0], [0, 0.2, 0], [0, 0, 0.2], [-0.25, -0.15, 0.1]],
        }
    )
    meas, _ = simulate(problem, truth, "pose")
    res = casadi_pm.calibrate(data, meas, outdir=tmp_path)
    assert {p.name for p in tmp_path.iterdir()} >= {"calibration.json", "calibration.md", "calibrated.yaml"}
    cal_problem = casadi_pm.load_problem(tmp_path / "calibrated.yaml")
    assert cal_problem.design == () and cal_problem.name == "problem_calibrated"
    est = dict(zip(res.parameters, res.estimate))
    legs = cal_problem.mechanism.legs
    base = np.array([[float(e.value()) for e in leg.base.coords] for leg in legs])
    plat = np.array([[float(e.value()) for e in leg.platform.coords] for leg in legs])
    offsets = np.array([leg.offset for leg in legs])
    signs = np.array([leg.sign for leg in legs])
    for k in range(6):
        q = f"q{k + 1}"
        assert np.allclose(base[k], BASE[k] + [est[f"base_joint_{q}.{a}"] for a in "xyz"], atol=1e-15, rtol=0)
        assert np.allclose(plat[k], PLAT[k] + [est[f"platform_joint_{q}.{a}"] for a in "xyz"], atol=1e-15, rtol=0)
    assert np.array_equal(offsets, [est[f"leg_offset_q{k + 1}"] for k in range(6)])
    p0 = np.array(cal_problem.platform.point)
    assert np.allclose(p0, [est[f"platform_point.{a}"] for a in "xyz"], atol=1e-15)
    # the file's machine at the measured poses, in NumPy: |t + R c_k - b_k| against sign_k (q_k + offset_k)
    gaps = []
    for qm, pm, em in zip(meas.q, meas.point, meas.euler):
        r = zyx_rotation(*em)
        length = np.linalg.norm(pm - r @ p0 + (r @ plat.T).T - base, axis=1)
        gaps.append(length - signs * (qm + offsets))
    gaps = np.array(gaps)
    assert np.sqrt(np.mean(gaps**2)) == pytest.approx(res.after.rms, rel=1e-9)
    assert np.sqrt(np.mean(gaps**2)) < 3 * NOISE and np.max(np.abs(gaps)) < 6 * NOISE
    # the drawing's offsets were zero: without them the file's lengths are off by the offsets
    assert np.sqrt(np.mean((gaps + signs * offsets) ** 2)) > 3 * np.sqrt(np.mean(gaps**2))
    again = cal.calibrate(cal_problem, meas)
    assert again.converged and again.rank == res.rank
    assert np.all(np.abs(again.estimate) < 3 * again.std + 1e-300)
    assert np.max(np.abs(again.estimate)) < 1e-3 * np.min(res.std[res.std > 0])
    assert again.after.rms == pytest.approx(res.after.rms, rel=1e-6)


def test_offsets_key_enters_the_closure_and_the_homotopy(tmp_path):
    """hexapod.offsets: the model's leg length is sign (q + offset) and the certified homotopy
    count uses the same lengths: a machine with offsets o at q - o has the modes of the
    machine without offsets at q (same platform poses)."""
    from casadi_pm.numeric.analysis import Analyzer

    off = np.array([0.01, -0.02, 0.015, 0.0, -0.005, 0.03])
    q = leg_lengths([0.05, -0.02, 1.1], [0.1, 0, 0], 0, 0, 0)
    shifted = semi_regular_hexapod(poses=[{"q": (q - off).tolist()}])
    shifted["hexapod"]["offsets"] = off.tolist()
    a = Analyzer(casadi_pm.load_problem(semi_regular_hexapod(poses=[{"q": q.tolist()}])), codegen=False)
    b = Analyzer(casadi_pm.load_problem(shifted), codegen=False)
    p = np.asarray(a.problem.design_initial, float)
    ma, sa = a.enumerate_modes(q, p)
    mb, sb = b.enumerate_modes(q - off, p)
    assert sa["certified"] and sb["certified"] and len(ma) == len(mb) > 0
    pa = sorted(tuple(np.round(a.kin.pose(c.theta, c.q, p)[0], 9)) for c in ma)
    pb = sorted(tuple(np.round(b.kin.pose(c.theta, c.q, p)[0], 9)) for c in mb)
    assert np.allclose(pa, pb, atol=1e-8)
    # and the model's closure is |t + R c - b| - sign (q + offset): zero at the NumPy pose
    conf = next(c for c in mb if np.allclose(b.kin.pose(c.theta, c.q, p)[0], [0.05, -0.02, 1.1], atol=1e-9))
    assert np.max(np.abs(b.kin.closure_and_jacobian(conf.theta, q - off, p)[0])) < 1e-12


@pytest.mark.parametrize(
    "value, path, message",
    [
        ([0.0] * 5, "hexapod.offsets", "expected a list of 6 numbers, found list"),
        ("0.1", "hexapod.offsets", "expected a list of 6 numbers"),
        ([0, 0, "abc", 0, 0, 0], "hexapod.offsets[2]", "'abc'"),
        ([0, 0, 0, True, 0, 0], "hexapod.offsets[3]", "expected a number"),
        ([0, 0, 0, 0, 0, float("inf")], "hexapod.offsets[5]", "expected a finite number"),
    ],
)
def test_bad_offsets_name_their_key(value, path, message):
    data = semi_regular_hexapod(poses=[{"q": [1.0] * 6}])
    data["hexapod"]["offsets"] = value
    with pytest.raises(casadi_pm.ProblemError) as exc:
        casadi_pm.load_problem(data)
    assert exc.value.path == path and message in str(exc.value)


def test_exact_data_converges_to_the_truth(problem, truth):
    """Without noise the identifiable part of the deviations is recovered to rounding, and the
    residual vanishes (no false 'not converged' at the rounding level)."""
    db, dc, off, dp = truth
    meas, (q, pts, eul) = simulate(problem, truth, "pose", n=12, seed=9)
    exact = Measurements("pose", q, pts, eul, None, meas.lines, "exact.csv", ())
    res = cal.calibrate(problem, exact)
    assert res.converged and res.after.rms < 1e-14
    v = res.identifiable_basis
    err = v.T @ (res.estimate - vector(db, dc, off, dp))
    assert np.max(np.abs(err)) < 1e-11
