"""Forward kinematics of 6-6 Gough-Stewart platforms by parameter homotopy
(casadi_pm.numeric.homotopy), checked against computations that do not use it.

Independent checks used here (none goes through the module's Study formulation):
* complex solutions: converted to (t, R) by an own quaternion formula and put into the
  original leg equations (t + R c - b).(t + R c - b) = L^2, with R^T R = I, det R = 1;
* real solutions: leg residuals |t + R c - b| - L computed here;
* completeness of the real solutions: a vectorised NumPy Levenberg-Marquardt from
  thousands of random poses, polished by scipy.optimize.least_squares;
* structure: complex conjugation (real input), the mirror symmetry of planar platforms,
  the 12 real modes of the octahedral 3-3 case counted by exact resultants in
  tests/test_mode_count.py;
* the assembly-mode helper against a finite-difference Jacobian (scipy.linalg.expm).
"""

from __future__ import annotations

import ast
import runpy
from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

from casadi_pm.numeric import homotopy as H
from casadi_pm.numeric.homotopy import study as HS

ROOT = Path(__file__).resolve().parents[2]
N_RANDOM = 20


# ---------------------------------------------------------------------------------------
# independent helpers


def leg_residuals(b, c, L, t, R):
    d = t + c @ R.T - b
    return np.linalg.norm(d, axis=1) - L


def quat_to_matrix(e):
    """e v e~ / (e.e) for a (complex) quaternion e: own formula, not the module's."""
    w, x, y, z = e
    n = w * w + x * x + y * y + z * z
    return (
        np.array(
            [
                [w * w + x * x - y * y - z * z, 2 * (x * y - w * z), 2 * (x * z + w * y)],
                [2 * (x * y + w * z), w * w - x * x + y * y - z * z, 2 * (y * z - w * x)],
                [2 * (x * z - w * y), 2 * (y * z + w * x), w * w - x * x - y * y + z * z],
            ]
        )
        / n
    )


def random_platform(seed):
    rng = np.random.default_rng(1000 + seed)
    b = rng.normal(size=(6, 3))
    c = rng.normal(size=(6, 3))
    R = Rotation.random(random_state=rng).as_matrix()
    t = rng.normal(size=3)
    return b, c, np.linalg.norm(t + c @ R.T - b, axis=1), t, R


def hexapod_like(seed):
    """Joints near two circles, paired, slightly non-planar: many real modes."""
    rng = np.random.default_rng(seed)
    ab = np.repeat([0, 2 * np.pi / 3, 4 * np.pi / 3], 2) + np.tile([-0.3, 0.3], 3) + rng.normal(0, 0.05, 6)
    ap = np.roll(np.repeat([np.pi / 3, np.pi, 5 * np.pi / 3], 2) + np.tile([-0.3, 0.3], 3) + rng.normal(0, 0.05, 6), 1)
    b = np.c_[np.cos(ab), np.sin(ab), rng.normal(0, 0.02, 6)]
    c = 0.5 * np.c_[np.cos(ap), np.sin(ap), rng.normal(0, 0.02, 6)]
    R = Rotation.from_rotvec(rng.normal(0, 0.3, 3)).as_matrix()
    t = np.array([0, 0, 1.0]) + rng.normal(0, 0.2, 3)
    return b, c, np.linalg.norm(t + c @ R.T - b, axis=1), t, R


def has_pose(poses, t, R, tol=1e-8):
    return any(np.abs(ti - t).max() + np.abs(Ri - R).max() < tol for ti, Ri in poses)


def _rodrigues(w):
    th = np.linalg.norm(w, axis=-1)[:, None, None]
    K = np.zeros(w.shape[:-1] + (3, 3))
    K[:, 0, 1], K[:, 0, 2], K[:, 1, 2] = -w[:, 2], w[:, 1], -w[:, 0]
    K = K - np.swapaxes(K, 1, 2)
    safe = np.where(th > 1e-12, th, 1.0)
    s = np.where(th > 1e-12, np.sin(th) / safe, 1.0)
    c = np.where(th > 1e-12, (1 - np.cos(th)) / safe**2, 0.5)
    return np.eye(3) + s * K + c * (K @ K)


def multistart_real_solutions(b, c, L, n_starts=3000, seed=0, iterations=60):
    """Real solutions by Levenberg-Marquardt from random poses (vectorised over the
    starts), each candidate polished by scipy.optimize.least_squares on the leg
    equations with a Cayley rotation; returns the distinct (t, R)."""
    rng = np.random.default_rng(seed)
    reach = np.linalg.norm(b, axis=1).max() + np.linalg.norm(c, axis=1).max() + L.max()
    t = rng.uniform(-1, 1, (n_starts, 3)) * reach
    R = Rotation.random(n_starts, random_state=rng).as_matrix()
    lam = np.full(n_starts, 1e-2)

    def resid(t, R):
        rc = np.einsum("nij,kj->nki", R, c)
        d = t[:, None, :] + rc - b
        ln = np.linalg.norm(d, axis=-1)
        return ln - L, rc, d / ln[..., None]

    r, rc, u = resid(t, R)
    cost = (r * r).sum(1)
    with np.errstate(all="ignore"):
        for _ in range(iterations):
            J = np.concatenate([u, np.cross(rc, u)], -1)
            A = np.einsum("nki,nkj->nij", J, J)
            g = np.einsum("nki,nk->ni", J, r)
            D = np.diagonal(A, axis1=1, axis2=2)[:, None, :] * np.eye(6) + 1e-12 * np.eye(6)
            dx = -np.linalg.solve(A + lam[:, None, None] * D, g[..., None])[..., 0]
            tn, Rn = t + dx[:, :3], _rodrigues(dx[:, 3:]) @ R
            rn, rcn, un = resid(tn, Rn)
            cn = (rn * rn).sum(1)
            acc = cn < cost
            t[acc], R[acc], r[acc], rc[acc], u[acc], cost[acc] = tn[acc], Rn[acc], rn[acc], rcn[acc], un[acc], cn[acc]
            lam = np.clip(np.where(acc, lam * 0.3, lam * 10), 1e-12, 1e8)
    cand = np.nonzero(np.abs(r).max(1) < 1e-7)[0]

    def cayley(q):
        K = np.array([[0, -q[2], q[1]], [q[2], 0, -q[0]], [-q[1], q[0], 0]])
        return ((1 - q @ q) * np.eye(3) + 2 * np.outer(q, q) + 2 * K) / (1 + q @ q)

    found = []
    for i in cand:
        if any(np.abs(t[i] - ft).max() + np.abs(R[i] - fR).max() < 1e-4 for ft, fR in found):
            continue
        R0 = R[i]  # polish in a chart around R0: R = cayley(q) R0, q = 0 at the start
        sol = least_squares(
            lambda z, R0=R0: leg_residuals(b, c, L, z[:3], cayley(z[3:]) @ R0),
            np.r_[t[i], 0.0, 0.0, 0.0],
            method="lm",
            xtol=1e-15,
            ftol=1e-15,
            gtol=1e-15,
        )
        tt, RR = sol.x[:3], cayley(sol.x[3:]) @ R0
        new = all(np.abs(tt - ft).max() + np.abs(RR - fR).max() > 1e-7 for ft, fR in found)
        if new and np.abs(leg_residuals(b, c, L, tt, RR)).max() < 1e-10:
            found.append((tt, RR))
    return found


def check_complex_solutions(res, b, c, L, tol=1e-9):
    """Every reported complex solution solves the original (complex) leg equations."""
    assert res.study.shape == (res.n_complex, 8)
    for x, tc, Rc in zip(res.study, res.t_complex, res.R_complex):
        e, g = x[:4], x[4:]
        R = quat_to_matrix(e)
        assert np.abs(R - Rc).max() < 1e-8 * (1 + np.abs(R).max())
        size = 1 + np.abs(R).max() + np.abs(tc).max()
        assert np.abs(R.T @ R - np.eye(3)).max() < tol * size**2
        assert abs(np.linalg.det(R) - 1) < tol * size**3
        d = tc + c @ R.T - b
        assert np.abs(np.sum(d * d, 1) - L**2).max() < tol * size**2
        assert abs(e @ g) < tol * size  # Study quadric
    # distinct
    k = np.concatenate([res.t_complex, res.R_complex.reshape(-1, 9)], 1)
    dist = np.linalg.norm(k[:, None] - k[None], axis=-1) + np.eye(len(k)) * 1e9
    assert dist.min() > 1e-6


def check_real_solutions(res, b, c, L):
    assert res.t_real.shape == (res.n_real, 3) and res.R_real.shape == (res.n_real, 3, 3)
    for t, R, r in zip(res.t_real, res.R_real, res.residual_real):
        assert np.abs(R.T @ R - np.eye(3)).max() < 1e-12
        assert abs(np.linalg.det(R) - 1) < 1e-12
        own = np.abs(leg_residuals(b, c, L, t, R)).max()
        assert own < 1e-10
        assert abs(own - r) < 1e-13


# ---------------------------------------------------------------------------------------
# module rules, start system


def test_module_imports_only_numpy_and_stdlib():
    """Every module of the homotopy package imports NumPy, the standard library and its own
    sibling modules only (no other casadi_pm module: it runs without CasADi), but for
    casadi_pm.memo, the package's one cache, itself of the standard library only."""
    folder = ROOT / "casadi_pm" / "numeric" / "homotopy"
    own = {p.stem for p in folder.glob("*.py")} - {"__init__"}
    files = sorted(folder.glob("*.py"))
    assert len(files) > 1, files
    names = set()
    for path in files:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom):
                if node.level == 3 and node.module == "memo":  # casadi_pm.memo: checked below
                    continue
                if node.level:
                    assert node.level == 1, f"{path.name}: only the package's own modules (no other casadi_pm module)"
                    assert node.module in own, f"{path.name}: from .{node.module}"
                    continue
                names.add(node.module.split(".")[0])
    stdlib = {"__future__", "contextlib", "json", "time", "typing", "warnings", "dataclasses", "pathlib"}
    assert names <= stdlib | {"numpy"}, names
    memo = ROOT / "casadi_pm" / "memo.py"  # what the homotopy takes from casadi_pm: no CasADi, no sibling
    for node in ast.walk(ast.parse(memo.read_text())):
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            assert not getattr(node, "level", 0), "memo.py imports no casadi_pm module"
            for a in node.names if isinstance(node, ast.Import) else [node]:
                top = (a.name if isinstance(node, ast.Import) else node.module).split(".")[0]
                assert top not in ("casadi", "casadi_pm"), f"memo.py imports {top}"


@pytest.fixture(scope="module")
def start():
    assert H.DEFAULT_START_SYSTEM.exists()
    return H.StartSystem.load(H.DEFAULT_START_SYSTEM)


def test_start_system_solutions_are_40_distinct_solutions(start):
    b, c, ell = start.params
    assert start.solutions.shape == (40, 8) and np.iscomplexobj(b) and np.abs(b.imag).max() > 0.1
    poses = []
    for x in start.solutions:
        e, g = x[:4], x[4:]
        R = quat_to_matrix(e)
        # t = 2 vec(g e~) / (e.e), written out
        ge = -g[0] * e[1:] + e[0] * g[1:] - np.cross(g[1:], e[1:])
        t = 2 * ge / (e @ e)
        size = 1 + np.abs(R).max() + np.abs(t).max()
        d = t + c @ R.T - b
        assert np.abs(np.sum(d * d, 1) - ell).max() < 1e-10 * size**2
        assert np.abs(R.T @ R - np.eye(3)).max() < 1e-10 * size**2
        assert abs(e @ g) < 1e-10 * np.linalg.norm(x) ** 2
        assert abs(start.chart @ x - 1) < 1e-12
        poses.append(np.r_[t, R.ravel()])
    poses = np.array(poses)
    dist = np.linalg.norm(poses[:, None] - poses[None], axis=-1) + np.eye(40) * 1e9
    assert dist.min() > 1e-3
    assert start.residuals().max() < 1e-12


def test_monodromy_loops_find_no_new_solution(start):
    """Two loops through random complex platforms map the 40 onto themselves."""
    rng = np.random.default_rng(5)
    keys = HS._pose_keys(start.solutions)
    for _ in range(2):
        x = H.monodromy_loop(start.solutions, start.params, start.chart, rng)
        assert len(x) == 40
        k = HS._pose_keys(x)
        d = np.linalg.norm(k[:, None] - keys[None], axis=-1)
        match = d.argmin(1)
        assert np.all(d.min(1) < 1e-8 * (1 + np.linalg.norm(k, axis=1)))
        assert len(set(match)) == 40  # a permutation: nothing new, nothing lost


def test_script_regenerates_the_shipped_start_system(tmp_path, start):
    """The script's monodromy (without the slow total-degree check) gives the same
    platform and the same 40 solutions."""
    mod = runpy.run_path(str(ROOT / "scripts" / "make_start_system.py"))
    out = tmp_path / "start.npz"
    assert mod["main"](["--out", str(out), "--skip-total-degree", "--quiet"]) == 0
    new = H.StartSystem.load(out)
    for a, b in zip(new.params, start.params):
        assert np.allclose(a, b, rtol=0, atol=1e-14)
    assert len(HS._merge(list(start.solutions), new.solutions)) == 40


# ---------------------------------------------------------------------------------------
# 20 random general platforms


@pytest.fixture(scope="module")
def random_results():
    out = []
    for seed in range(N_RANDOM):
        b, c, L, t, R = random_platform(seed)
        out.append((b, c, L, t, R, H.solve_distance_fk(b, c, L, seed=seed)))
    return out


@pytest.mark.parametrize("i", range(N_RANDOM))
def test_random_platform_has_40_solutions(random_results, i):
    b, c, L, t, R, res = random_results[i]
    assert res.certified, res.summary()
    assert res.n_complex == 40 and res.n_infinity == res.n_singular == res.n_failed == 0
    check_complex_solutions(res, b, c, L)
    check_real_solutions(res, b, c, L)
    assert res.n_real % 2 == 0  # the others are conjugate pairs
    assert has_pose(res.poses, t, R)
    assert np.all(np.abs(res.det_sign) == 1) and np.all(res.condition >= 1)


def test_multistart_never_finds_a_missed_real_solution(random_results):
    """Three of the 20 (those with the most real modes) and a hexapod-like platform."""
    cases = sorted(random_results, key=lambda r: -r[-1].n_real)[:3]
    b, c, L, t, R = hexapod_like(3)
    cases.append((b, c, L, t, R, H.solve_distance_fk(b, c, L, seed=3)))
    found_total = real_total = 0
    for b, c, L, t, R, res in cases:
        ms = multistart_real_solutions(b, c, L, n_starts=3000, seed=1)
        assert has_pose(ms, t, R, 1e-6)  # the multistart works
        for tm, Rm in ms:
            assert has_pose(res.poses, tm, Rm, 1e-6), "a real solution the homotopy missed"
        found_total += len(ms)
        real_total += res.n_real
    assert found_total >= 0.5 * real_total  # the multistart is a meaningful search


# ---------------------------------------------------------------------------------------
# special geometry


def test_planar_platform_mirror_pairs():
    rng = np.random.default_rng(7)
    b = np.c_[rng.normal(size=(6, 2)), np.zeros(6)]
    c = np.c_[rng.normal(size=(6, 2)), np.zeros(6)]
    R = Rotation.random(random_state=rng).as_matrix()
    t = rng.normal(size=3)
    L = np.linalg.norm(t + c @ R.T - b, axis=1)
    res = H.solve_distance_fk(b, c, L, seed=0)
    assert res.certified, res.summary()
    assert res.n_complex == 40  # measured here; every one has its mirror image below
    check_complex_solutions(res, b, c, L)
    check_real_solutions(res, b, c, L)
    assert has_pose(res.poses, t, R)
    S = np.diag([1.0, 1.0, -1.0])  # reflection in the base plane, platform plane z = 0
    k = np.concatenate([res.t_complex, res.R_complex.reshape(-1, 9)], 1)
    for tc, Rc in zip(res.t_complex, res.R_complex):
        m = np.r_[S @ tc, (S @ Rc @ S).ravel()]
        assert np.linalg.norm(k - m, axis=1).min() < 1e-8 * (1 + np.linalg.norm(m))
    # a real pose above the base has its mirror below
    assert all(has_pose(res.poses, S @ tr, S @ Rr @ S, 1e-8) for tr, Rr in res.poses)


def octahedral():
    """The octahedral 3-3 of tests/test_mode_count.py (legs share joints in pairs):
    12 real of at most 16 solutions there, by exact resultants.  Same numbers; its
    rotation is Rz(phi) Ry(theta) Rx(psi) with (phi, psi, theta) as listed."""
    legs = [(0, 0), (1, 0), (1, 1), (2, 1), (2, 2), (0, 2)]
    base = [np.array([np.cos(a), np.sin(a), 0.0]) for a in np.radians([90, 210, 330])]
    plat = [0.638 * np.array([np.cos(a), np.sin(a), 0.0]) for a in np.radians(np.array([30, 150, 270]) - 22.0)]
    phi, psi, theta = -0.593, -0.285, -0.095
    R = Rotation.from_euler("ZYX", [phi, theta, psi]).as_matrix()  # Rz(phi) Ry(theta) Rx(psi)
    t = np.array([0.115, -0.193, 0.657])
    b = np.array([base[i] for i, _ in legs])
    c = np.array([plat[j] for _, j in legs])
    return b, c, np.linalg.norm(t + c @ R.T - b, axis=1), t, R


def test_octahedral_3_3_has_16_finite_solutions():
    b, c, L, t, R = octahedral()
    res = H.solve_distance_fk(b, c, L, seed=0)
    assert res.n_complex == 16 and res.n_infinity == 24, res.summary()
    assert res.certified and "infinity" in res.message  # fewer finite, explained
    assert res.n_real == 12  # the exact-resultant count of tests/test_mode_count.py
    check_complex_solutions(res, b, c, L)
    check_real_solutions(res, b, c, L)
    assert has_pose(res.poses, t, R)
    ms = multistart_real_solutions(b, c, L, n_starts=2000, seed=2)
    assert len(ms) == 12 and all(has_pose(res.poses, tm, Rm, 1e-6) for tm, Rm in ms)


def test_shared_joints_still_general():
    """Two legs sharing a platform joint (or a base joint): still 40 solutions."""
    for seed, which in [(11, "platform"), (12, "base")]:
        b, c, L, t, R = random_platform(seed)
        if which == "platform":
            c[1] = c[0]
        else:
            b[1] = b[0]
        L = np.linalg.norm(t + c @ R.T - b, axis=1)
        res = H.solve_distance_fk(b, c, L, seed=seed)
        assert res.certified and res.n_complex == 40, res.summary()
        check_real_solutions(res, b, c, L)
        assert has_pose(res.poses, t, R)


def test_identical_legs_are_reported_not_certified():
    """Two identical legs: five constraints, a curve of solutions; no crash, no claim."""
    b, c, L, t, R = random_platform(13)
    b[1], c[1] = b[0], c[0]
    L = np.linalg.norm(t + c @ R.T - b, axis=1)
    res = H.solve_distance_fk(b, c, L, seed=0)
    assert not res.certified and res.message
    assert res.n_complex + res.n_infinity + res.n_singular + res.n_failed == 40
    assert res.n_singular > 0
    check_real_solutions(res, b, c, L)


def test_doubly_shared_joints_no_crash():
    """Two pairs of shared base joints and two of shared platform joints: fewer finite
    solutions, the others at infinity; reported consistently."""
    b, c, L, t, R = random_platform(14)
    b[1] = b[0]
    c[2] = c[0]
    b[3] = b[2]
    c[4] = c[3]
    L = np.linalg.norm(t + c @ R.T - b, axis=1)
    res = H.solve_distance_fk(b, c, L, seed=0)
    assert res.n_complex + res.n_infinity + res.n_singular + res.n_failed == 40
    assert 0 < res.n_complex < 40, res.summary()
    check_complex_solutions(res, b, c, L)
    check_real_solutions(res, b, c, L)
    assert has_pose(res.poses, t, R)


# ---------------------------------------------------------------------------------------
# API details


def test_units_do_not_matter():
    b, c, L, _, _ = random_platform(3)
    r1 = H.solve_distance_fk(b, c, L, seed=1)
    r2 = H.solve_distance_fk(1000 * b + [5.0, -3.0, 2.0], 1000 * c, 1000 * L, seed=2)
    assert r1.certified and r2.certified and r1.n_real == r2.n_real
    for tr, Rr in r1.poses:
        assert has_pose(r2.poses, 1000 * tr + [5.0, -3.0, 2.0], Rr, 1e-6)
    assert np.all(r2.residual_real < 1e-9)  # absolute, in the input's (1000x) unit


def test_determinant_sign_and_condition():
    b, c, L, _, _ = random_platform(4)
    res = H.solve_distance_fk(b, c, L, seed=4)
    assert res.n_real >= 2
    for tr, Rr, sign, cond in zip(res.t_real, res.R_real, res.det_sign, res.condition):
        # finite differences of the leg lengths in (dt, omega), R -> expm([omega]) R
        h = 1e-6
        J = np.zeros((6, 6))
        for j in range(6):
            d = np.zeros(6)
            d[j] = h
            W = np.array([[0, -d[5], d[4]], [d[5], 0, -d[3]], [-d[4], d[3], 0]])
            qp = np.linalg.norm(tr + d[:3] + c @ (expm(W) @ Rr).T - b, axis=1)
            qm = np.linalg.norm(tr - d[:3] + c @ (expm(-W) @ Rr).T - b, axis=1)
            J[:, j] = (qp - qm) / (2 * h)
        assert sign == np.sign(np.linalg.det(J))
        assert abs(cond - np.linalg.cond(J)) < 1e-5 * cond
        assert H.platform_determinant_sign(b, c, tr, Rr) == (sign, pytest.approx(cond))
        # another platform reference point: same pose, same sign
        shift = np.array([0.3, -0.2, 0.5])
        assert H.platform_determinant_sign(b, c - shift, tr + Rr @ shift, Rr)[0] == sign


def test_bad_input_is_refused():
    b, c, L, _, _ = random_platform(0)
    with pytest.raises(ValueError):
        H.solve_distance_fk(b[:5], c, L)
    with pytest.raises(ValueError):
        H.solve_distance_fk(b, c, -L)
    with pytest.raises(ValueError):
        H.solve_distance_fk(b, c, np.r_[L[:5], np.nan])
