"""Helpers shared by the tests: the independent NumPy leg geometry, and one optimisation
entry point that also returns the solver outcome (NLP, multipliers) for KKT checks."""

import time

import numpy as np

from casadi_pm.design.optimize import optimize_design
from casadi_pm.numeric.analysis import Analyzer
from casadi_pm.results import build


def position_jacobian(base, plat, point, q):
    """dP/dq from the joint centres alone: invert dq_k = sign(q_k) u_k . (dP + w x r_k)."""
    base, plat, point = np.asarray(base), np.asarray(plat), np.asarray(point)
    rows = []
    for k in range(len(base)):
        u = (plat[k] - base[k]) / np.linalg.norm(plat[k] - base[k])
        rows.append(np.sign(q[k]) * np.concatenate([u, np.cross(plat[k] - point, u)]))
    return np.linalg.inv(np.array(rows))[:3]  # first rows of dq -> (dP, omega)


def solve(problem, analyzer=None, **options):
    """(typed result, design outcome) of optimising ``problem`` quietly."""
    analyzer = analyzer or Analyzer(problem)
    t0 = time.perf_counter()
    initial = analyzer.analyze_design(np.asarray(problem.design_initial, float))
    outcome = optimize_design(problem, analyzer, initial, quiet=True, **options)
    return build.optimization_result(problem, analyzer, initial, outcome, time.perf_counter() - t0), outcome


def mode_position_jacobian(mode):
    """dP/dq of a result mode from its joint centres alone."""
    return position_jacobian(
        mode.joint_centres.base,
        mode.joint_centres.platform,
        mode.platform_point,
        np.array(list(mode.actuators.values())),
    )


def semi_regular_hexapod(**sections):
    """A problem mapping: the semi-regular 6-6 hexapod (base radius 1, spacings 0.3) whose
    platform radius is the design variable r, with ``sections`` added or replaced."""
    data = {
        "model": "hexapod",
        "design": {"r": {"initial": 0.5, "lower": 0.3, "upper": 0.8}},
        "hexapod": {
            "layout": {
                "kind": "semi_regular",
                "base_radius": 1.0,
                "platform_radius": "r",
                "base_spacing": 0.3,
                "platform_spacing": 0.3,
            }
        },
        "platform": {"euler": "zyx"},
        "poses": [],
    }
    data.update(sections)
    return data


def paper_centres(a, alpha_16, alpha_1_12):
    """Joint centres of the paper's legs from the closed forms in problems/paper_example.yaml's
    header (base frame 1; platform frame o7), not from the DH chains."""
    b = np.array([0, alpha_1_12, 2 * np.pi / 3, alpha_1_12 + 2 * np.pi / 3, 4 * np.pi / 3, alpha_1_12 + 4 * np.pi / 3])
    offset = np.array([0, a, 0, a, 0, a])  # a_1,12 = a_3,12 = a_5,12, the others zero
    base = np.column_stack([-offset, np.sin(b), np.cos(b)])
    c = (
        np.array([0, alpha_16, -2 * np.pi / 3, alpha_16 - 2 * np.pi / 3, -4 * np.pi / 3, alpha_16 - 4 * np.pi / 3])
        - alpha_16
    )
    plat = 0.5 * np.column_stack([np.zeros(6), np.sin(c), -np.cos(c)])
    return base, plat


def edited_csv(source, tmp_path, edit, row: int):
    """A copy of the measurement CSV ``source`` with ``edit(fields, header, k)`` applied to
    every data row k (1-based; comments and blank lines kept); returns (path, the 1-based
    file line of data row ``row``)."""
    out, header, k, line = [], None, 0, None
    for n, text in enumerate(source.read_text().splitlines(), start=1):
        if text.startswith("#") or not text.strip():
            out.append(text)
        elif header is None:
            header = text.split(",")
            out.append(text)
        else:
            k += 1
            fields = text.split(",")
            edit(fields, header, k)
            line = n if k == row else line
            out.append(",".join(fields))
    path = tmp_path / "m.csv"
    path.write_text("\n".join(out) + "\n")
    return path, line


def zyx_rotation(phi, psi, theta):
    cz, sz, cy, sy, cx, sx = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi)
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    return rz @ ry @ rx


def numpy_max_entry(base, plat_local, x):
    """max |dP/dq| of a hexapod at pose x = (X, Y, Z, phi, psi, theta) (zyx) in plain NumPy:
    ``base`` the base joints (fixed frame), ``plat_local`` the platform joints (platform
    frame); the rows X, Y, Z of the inverse of dq = [u_k, r_k x u_k] (dP, dw)."""
    rot = zyx_rotation(*x[3:])
    r = plat_local @ rot.T
    legs = x[:3] + r - base
    u = legs / np.linalg.norm(legs, axis=1)[:, None]
    return float(np.max(np.abs(np.linalg.inv(np.hstack([u, np.cross(r, u)]))[:3])))


def loaded_hexapod(name: str, unit: str = "m", s: float = 1.0) -> dict:
    """The semi-regular hexapod with a 250 kg payload (products of inertia included) and a
    static load that the load-case oracles share (tests/oracles/test_stiffness.py,
    test_dynamics.py), its lengths times ``s`` in the file's ``unit``; no stiffness, poses
    or workspace (each test adds its own)."""
    return {
        "name": name,
        "model": "hexapod",
        "units": {"length": unit},
        "hexapod": {
            "leg_type": "UPS",
            "layout": {
                "kind": "semi_regular",
                "base_radius": 0.8 * s,
                "platform_radius": 0.5 * s,
                "base_spacing": 0.35,
                "platform_spacing": 0.4,
            },
        },
        "platform": {"point": [0.02 * s, -0.01 * s, 0.05 * s]},
        "payload": {
            "mass": 250.0,
            "center_of_mass": [0.05 * s, 0.03 * s, 0.25 * s],
            "inertia": [40.0, 45.0, 60.0, 2.0, -1.5, 0.5],
        },
        "load": {"force": [120.0, -80.0, -300.0]},
    }
