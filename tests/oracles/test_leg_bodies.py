"""``payload.leg_mass: {cylinder, piston}`` (casadi_pm/precision/leg_bodies.py): each leg two rigid
bodies turning about its base joint, against plain NumPy that knows only where the bodies are: the
mass matrix from the kinetic energy 0.5 v^T M v of the bodies' centres (and the legs' rotation)
by central differences of their positions along random platform twists, the legs' weight by
virtual work (differences of their potential energy), the natural frequencies by
scipy.linalg.eigh(K, M + M_legs)."""

import numpy as np
import pytest
import scipy.linalg

import casadi_pm
from casadi_pm.errors import ProblemError
from tests.oracles.test_stiffness import G, _hexapod, _random_poses, _virtual_work, modes

# per leg: the cylinder a uniform rod (m, l), the piston by its centre of mass and inertia
CYL_MASS = [7.0, 8.0, 7.5, 8.5, 6.5, 9.0]  # kg
CYL_LENGTH = [0.55, 0.6, 0.58, 0.62, 0.5, 0.57]  # m
PIS_MASS = [3.0, 3.5, 2.5, 4.0, 3.2, 2.8]
PIS_COM = [0.2, 0.22, 0.18, 0.25, 0.21, 0.19]  # m from the platform joint
PIS_INERTIA = [0.05, 0.06, 0.04, 0.07, 0.055, 0.045]  # kg m^2, transverse about its centre of mass


def _bodies(scale):
    """The file's leg_mass mapping in a file of ``scale`` length units per metre."""
    return {
        "cylinder": {"mass": CYL_MASS, "length": [v * scale for v in CYL_LENGTH]},
        "piston": {"mass": PIS_MASS, "com": [v * scale for v in PIS_COM], "inertia": PIS_INERTIA},
    }


def _rotvec(w):
    """exp([w]x) by Rodrigues."""
    t = np.linalg.norm(w)
    if t == 0:
        return np.eye(3)
    k = w / t
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(t) * kx + (1 - np.cos(t)) * kx @ kx


class Legs:
    """NumPy, SI: the legs' bodies at a pose moved by h times the twist (v, w) of P."""

    def __init__(self, data, mode):
        s = {"m": 1.0, "mm": 1e-3}[data["units"]["length"]]
        self.base = mode.joint_centres.base * s
        plat = mode.joint_centres.platform * s
        self.point = np.asarray(mode.platform_point) * s
        self.rot = np.asarray(mode.orientation)
        self.local = (plat - self.point) @ self.rot  # R^T (B - P), row by row
        self.c1 = np.array(CYL_LENGTH) / 2
        self.i1 = np.array(CYL_MASS) * np.array(CYL_LENGTH) ** 2 / 12

    def bodies(self, twist, h):
        """(x_1, x_2, u) (each m x 3) at the pose moved by h twist."""
        p = self.point + h * twist[:3]
        rot = _rotvec(h * twist[3:]) @ self.rot
        b = p + self.local @ rot.T
        d = b - self.base
        u = d / np.linalg.norm(d, axis=1)[:, None]
        return self.base + self.c1[:, None] * u, b - np.array(PIS_COM)[:, None] * u, u

    def kinetic(self, twist, h=1e-6):
        """The legs' kinetic energy at the twist (central differences of the positions)."""
        (x1p, x2p, up), (x1m, x2m, um) = self.bodies(twist, h), self.bodies(twist, -h)
        v1, v2, du = (x1p - x1m) / (2 * h), (x2p - x2m) / (2 * h), (up - um) / (2 * h)
        u = self.bodies(twist, 0.0)[2]
        omega = np.cross(u, du)  # the leg's angular velocity across its axis
        spin = (self.i1 + np.array(PIS_INERTIA)) * np.sum(omega**2, axis=1)
        return 0.5 * np.sum(
            np.array(CYL_MASS) * np.sum(v1**2, axis=1) + np.array(PIS_MASS) * np.sum(v2**2, axis=1) + spin
        )

    def mass_matrix(self):
        """M_legs by polarisation of the kinetic energy: M_ii = 2 T(e_i), M_ij = T(e_i + e_j) - T(e_i) - T(e_j)."""
        eye = np.eye(6)
        t = [self.kinetic(e) for e in eye]
        m = np.diag(2 * np.array(t))
        for i in range(6):
            for j in range(i):
                m[i, j] = m[j, i] = self.kinetic(eye[i] + eye[j]) - t[i] - t[j]
        return m

    def potential(self, twist, h):
        x1, x2, _ = self.bodies(twist, h)
        return -float(np.sum(np.array(CYL_MASS)[:, None] * x1 @ G + np.array(PIS_MASS)[:, None] * x2 @ G))

    def weight_wrench(self, h=1e-6):
        """The wrench at P doing the legs' weights' virtual work: -dV along each unit twist."""
        return np.array([-(self.potential(e, h) - self.potential(e, -h)) / (2 * h) for e in np.eye(6)])


@pytest.mark.parametrize("unit", ["m", "mm"])
def test_leg_bodies_against_numpy(unit):
    """Random poses: the static leg forces and deflections grow by the legs' weight (virtual work
    of the bodies' potential energy), and the natural frequencies are scipy.linalg.eigh(K, M +
    M_legs) with M_legs from the bodies' kinetic energy on unit twists; metres and millimetres."""
    scale = {"m": 1.0, "mm": 1000.0}[unit]
    data = _hexapod(unit, scale, poses=_random_poses(np.random.default_rng(31), 4, scale))
    data["payload"] = {**data["payload"], "inertia": [40, 40, 60, 0, 0, 0]}
    massless = casadi_pm.analyze(casadi_pm.load_problem(data)).loads["initial"]
    data["payload"] = {**data["payload"], "leg_mass": _bodies(scale)}
    result = casadi_pm.analyze(casadi_pm.load_problem(data))
    rec = result.loads["initial"]
    units = np.array([scale, scale, scale, 1, 1, 1])
    for k, mode in enumerate(modes(result)):
        legs = Legs(data, mode)
        f_p, _, stiff, mass = _virtual_work(data, mode)
        plat = mode.joint_centres.platform / scale
        u = (plat - legs.base) / np.linalg.norm(plat - legs.base, axis=1)[:, None]
        arms = np.hstack([u, np.cross(plat - legs.point, u)])
        f_legs = -np.linalg.solve(arms.T, legs.weight_wrench())
        assert np.abs(f_legs).max() > 20.0  # N: the legs' weight is not negligible
        assert rec.leg_forces[k] == pytest.approx(massless.leg_forces[k] + f_legs, rel=1e-7, abs=1e-6)
        dx = np.linalg.solve(stiff, legs.weight_wrench())  # C w_legs
        assert rec.deflection[k] == pytest.approx(massless.deflection[k] + dx * units, rel=1e-6, abs=1e-12 * scale)
        m_legs = legs.mass_matrix()
        hz = np.sqrt(scipy.linalg.eigh(stiff, mass + m_legs, eigvals_only=True)) / (2 * np.pi)
        assert rec.first_frequencies_hz[k] == pytest.approx(hz[0], rel=1e-6)
        assert hz[0] < massless.first_frequencies_hz[k]
    assert rec.payload["leg_bodies"]["given"] == "com, inertia and rods"


def test_leg_bodies_mass_matrix_is_the_kinetic_energy_on_random_twists():
    """The mass matrix the model adds, 0.5 v^T M_legs v, is the bodies' kinetic energy by
    differences on random twists (not the unit ones the polarisation above used)."""
    from casadi_pm.precision.stiffness import load_model

    data = _hexapod("m", 1.0, poses=_random_poses(np.random.default_rng(7), 2))
    data["payload"] = {**data["payload"], "leg_mass": _bodies(1.0)}
    problem = casadi_pm.load_problem(data)
    result = casadi_pm.analyze(problem)
    rng = np.random.default_rng(3)
    for mode in modes(result):
        legs = Legs(data, mode)
        ours = np.asarray(
            load_model(problem).legs_static(mode.joint_centres.platform, mode.platform_point, mode.joint_centres.base)[
                1
            ]
        )
        for _ in range(5):
            v = rng.normal(size=6)
            assert 0.5 * v @ ours @ v == pytest.approx(legs.kinetic(v), rel=1e-7)


def test_min_frequency_with_leg_bodies_binds_in_mm():
    """The NLP's frequency rows carry the bodies (through the design's base and platform joints, in
    the dimensionless NLP of a mm file): min_frequency 1 % below the start's first frequency of the
    bodied model binds at the compliance optimum within 1e-5 by NumPy's eigh(K, M + M_legs)."""
    from tests.oracles.test_frequency import _design_problem, _to_mm
    from tests.support import solve

    data = _to_mm(_design_problem())
    data["payload"] = {**data["payload"], "leg_mass": _bodies(1000.0)}

    def first(mode):
        _, _, stiff, mass = _virtual_work(data, mode)
        return np.sqrt(scipy.linalg.eigh(stiff, mass + Legs(data, mode).mass_matrix(), eigvals_only=True)[0]) / (
            2 * np.pi
        )

    start = casadi_pm.analyze(casadi_pm.load_problem(data))
    f_min = 0.99 * min(first(m) for m in modes(start))
    result, _ = solve(casadi_pm.load_problem({**data, "constraints": {"min_frequency": f_min}}))
    assert result.solver.success
    assert f_min * (1 - 1e-8) <= min(first(m) for m in modes(result, "final")) <= f_min * (1 + 1e-5)


@pytest.mark.parametrize(
    "leg_mass, path",
    [
        ({}, "payload.leg_mass"),
        ({"cylinder": {"mass": 5.0}}, "payload.leg_mass.cylinder"),
        ({"cylinder": {"mass": 5.0, "length": 0.5, "com": 0.2}}, "payload.leg_mass.cylinder"),
        ({"piston": {"mass": 5.0, "com": -0.1, "inertia": 0.1}}, "payload.leg_mass.piston.com"),
        ({"piston": {"mass": 5.0, "com": 0.1, "inertia": [0.1, 0.2]}}, "payload.leg_mass.piston.inertia"),
        ({"rod": {"mass": 5.0}}, "payload.leg_mass.rod"),
        ({"cylinder": {"mass": -1.0, "length": 0.5}}, "payload.leg_mass.cylinder.mass"),
    ],
)
def test_bad_leg_bodies_name_the_key(leg_mass, path):
    data = _hexapod(poses=[{"point": [0, 0, 1.1]}])
    data["payload"] = {**data["payload"], "leg_mass": leg_mass}
    with pytest.raises(ProblemError) as err:
        casadi_pm.load_problem(data)
    assert err.value.path.startswith(path)
    assert "\n" not in str(err.value)


def test_leg_bodies_refused_on_a_timed_trajectory():
    """The dynamics along a timed trajectory have the midpoint masses only: the bodies are refused
    there with the key and what to write instead."""
    from tests.oracles.test_dynamics import _manoeuvre, _problem

    t, points, euler = _manoeuvre(8)
    data = _problem(points, euler, float(t[-1]))
    data["payload"] = {**data["payload"], "leg_mass": _bodies(1.0)}
    with pytest.raises(ProblemError) as err:
        casadi_pm.load_problem(data)
    assert err.value.path == "payload.leg_mass"
    assert "give leg_mass as kg per leg" in str(err.value)
