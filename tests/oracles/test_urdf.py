"""The URDF export (``--export-urdf``, :mod:`casadi_pm.exports.urdf`) loaded back by yourdfpy.

yourdfpy is the oracle of the file: it parses the URDF, builds the tree and computes its
forward kinematics.  The joint values put into it come from casadi_pm's analysis of a second
pose (its actuator values and joint centres, result.poses[1]) and from this file's own
angle formulas (scipy's intrinsic x-y-z Euler angles), never from the export module: with
them, leg 1's ``platform`` link must sit at the analysed platform pose and every loop-closure
pair (``leg<k>_closure``, ``platform_closure<k>``) must coincide, to 1e-9 m and 1e-9 rad.
Two hexapods, the workspace example (metres, strokes and joint cones) and the positioning
hexapod (millimetres: the URDF is in metres; with a payload), and the paper's DH loops.

``yourdfpy`` is in the test extra (pyproject.toml), as scipy and sympy are.
"""

from pathlib import Path

import numpy as np
import pytest
import yaml
import yourdfpy
from scipy.spatial.transform import Rotation

import casadi_pm

ROOT = Path(__file__).resolve().parents[2]
TOL = 1e-9


@pytest.fixture(autouse=True)
def _no_compiles(monkeypatch):
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")  # C is not under test here


def two_poses(name, poses, payload=None):
    data = yaml.safe_load((ROOT / "problems" / f"{name}.yaml").read_text())
    data.pop("workspace", None)
    data["poses"] = poses
    if payload is not None:
        data["payload"] = payload
    return casadi_pm.load_problem(data, name=f"{name}_two")


CASES = {
    "workspace_m": lambda: two_poses(
        "hexapod_workspace",
        [
            {"point": [0.05, -0.03, 1.1], "euler": [0.05, 0.02, -0.03]},
            {"point": [-0.1, 0.08, 1.2], "euler": [-0.1, 0.05, 0.04]},
        ],
    ),
    "positioning_mm": lambda: two_poses(
        "positioning_hexapod",
        [
            {"point": [5, -3, 150], "euler": [2, 1, -3]},
            {"point": [-12, 9, 158], "euler": [-5, 4, 6]},
        ],
        payload={"mass": 2.5, "center_of_mass": [0, 0, 20], "inertia": [[900, 0, 0], [0, 900, 0], [0, 0, 1500]]},
    ),
}
SCALE = {"workspace_m": 1.0, "positioning_mm": 1e-3, "paper_dh": 1.0}


def paper():
    """The paper's DH loops (no strokes, no cones; legs written S-P-S) at a second pose of q."""
    data = yaml.safe_load((ROOT / "problems" / "paper_example.yaml").read_text())
    data["assembly"]["starts"] = 60
    data["poses"].append({"q": [2.25, -2.3, -2.35, -2.5, -2.6, -2.65]})
    return casadi_pm.load_problem(data, name="paper_two")


CASES["paper_dh"] = paper
REVOLUTES = {"workspace_m": 2 + 3, "positioning_mm": 2 + 3, "paper_dh": 3 + 3}  # per leg: U or S, then S


def rot(axis, a):
    return Rotation.from_rotvec(a * np.eye(3)["xyz".index(axis)]).as_matrix()


def configuration(robot, n, mode, s):
    """yourdfpy's joint values holding the platform at ``mode`` (a casadi_pm analysed
    configuration): prismatic = q in metres, the base angles pointing each leg at its platform
    joint centre, the platform S angles turning the leg's end frame onto its closure frame."""
    point, R = np.asarray(mode.platform_point) * s, np.asarray(mode.orientation)
    c = np.asarray(mode.joint_centres.platform) * s
    cfg = {}
    fix = robot.joint_map["platform_on_leg1"].origin[:3, :3]  # platform frame in leg 1's end frame
    for k in range(1, n + 1):
        o = robot.joint_map[f"leg{k}_base_x"].origin
        F, b = o[:3, :3], o[:3, 3]
        d = F.T @ (c[k - 1] - b) / np.linalg.norm(c[k - 1] - b)  # leg direction, leg frame of pose 1
        a2 = np.arcsin(d[0])  # Rx(a1) Ry(a2) e_z = (sin a2, -sin a1 cos a2, cos a1 cos a2)
        a1 = np.arctan2(-d[1], d[2])
        cfg[f"leg{k}_base_x"], cfg[f"leg{k}_base_y"] = a1, a2
        if f"leg{k}_base_z" in robot.joint_map:
            cfg[f"leg{k}_base_z"] = 0.0
        leg = F @ rot("x", a1) @ rot("y", a2)
        target = R @ fix.T if k == 1 else R @ robot.joint_map[f"platform_closure{k}_joint"].origin[:3, :3]
        e = Rotation.from_matrix(leg.T @ target).as_euler("XYZ")
        for ax, v in zip("xyz", e):
            cfg[f"leg{k}_platform_{ax}"] = v
    for name, qk in mode.actuators.items():
        cfg[name] = qk * s
    return cfg, point, R


@pytest.mark.parametrize("case", sorted(CASES))
def test_urdf_loads_back_and_closes_its_loops_at_another_pose(tmp_path, case):
    problem = CASES[case]()
    s = SCALE[case]
    result = casadi_pm.analyze(problem)
    path = casadi_pm.export_urdf(problem, tmp_path / "design.urdf", result=result)
    robot = yourdfpy.URDF.load(str(path), load_meshes=False, build_collision_scene_graph=False)
    n = len(problem.actuators)

    # the tree: base is the root; the platform hangs from leg 1's end; every closure frame is a leaf
    assert robot.base_link == "base"
    joints = {j.name: j for j in robot.robot.joints}
    assert joints["platform_on_leg1"].parent == "leg1_end" and joints["platform_on_leg1"].type == "fixed"
    types = [j.type for j in robot.robot.joints]
    assert types.count("prismatic") == n == 6
    assert types.count("revolute") == 6 * REVOLUTES[case]  # U = two revolutes, S = three
    assert types.count("fixed") == 1 + 2 * (n - 1)
    assert [j.name for j in robot.robot.joints if j.type == "prismatic"] == list(problem.actuators)
    for k in range(2, n + 1):
        assert joints[f"leg{k}_closure_joint"].parent == f"leg{k}_end"
        assert joints[f"platform_closure{k}_joint"].parent == "platform"
    text = path.read_text()
    for k in range(2, n + 1):
        assert f'frame1="leg{k}_closure" frame2="platform_closure{k}"' in text

    # limits: the strokes in metres; the cones' boxes hold pose 2's angles; twists unlimited
    strokes = problem.constraints.stroke or [(-1e3 / s, 1e3 / s)] * n  # none: +-1000 m
    for k, (lo, hi) in enumerate(strokes):
        lim = joints[problem.actuators[k]].limit
        assert abs(lim.lower - lo * s) < 1e-15 and abs(lim.upper - hi * s) < 1e-15
    cones = {(c.side, c.leg) for c in problem.constraints.joint_cones}
    for k in range(1, n + 1):
        assert joints[f"leg{k}_platform_z"].limit.upper == pytest.approx(np.pi, abs=1e-15)
        box = joints[f"leg{k}_base_x"].limit.upper
        assert 0 < box < np.pi / 2 if ("base", k - 1) in cones else box == pytest.approx(np.pi, abs=1e-15)

    # inertia: the payload in SI on the platform when given
    plat = robot.link_map["platform"].inertial
    if problem.payload is not None:
        assert plat.mass == problem.payload.mass
        assert np.abs(plat.inertia - np.asarray(problem.payload.inertia) * s * s).max() < 1e-15
        assert np.abs(plat.origin[:3, 3] - np.asarray(problem.payload.center_of_mass) * s).max() < 1e-15

    # at the analysed pose 1 every joint but the prismatic ones is zero
    for pose in (0, 1):
        mode = result.poses[pose].initial.selected
        cfg, point, R = configuration(robot, n, mode, s)
        if pose == 0:
            assert max(abs(v) for k, v in cfg.items() if joints[k].type == "revolute") < 1e-12
        for k, v in cfg.items():
            lim = joints[k].limit
            assert lim.lower <= v <= lim.upper, (k, v)
        robot.update_cfg(cfg)
        T = robot.get_transform("platform", "base")
        assert np.abs(T[:3, 3] - point).max() < TOL
        assert np.abs(T[:3, :3] - R).max() < TOL
        for k in range(2, n + 1):
            a = robot.get_transform(f"leg{k}_closure", "base")
            b = robot.get_transform(f"platform_closure{k}", "base")
            assert np.abs(a - b).max() < TOL, (pose, k, np.abs(a - b).max())
        # the figure: how far the loops are from closed, against a wrong q (one leg 1 mm longer)
        wrong = dict(cfg)
        wrong[problem.actuators[3]] += 1e-3
        robot.update_cfg(wrong)
        a, b = robot.get_transform("leg4_closure", "base"), robot.get_transform("platform_closure4", "base")
        assert np.abs(a[:3, 3] - b[:3, 3]).max() > 1e-4  # the check can fail


def test_the_cone_boxes_hold_every_direction_of_the_cones(tmp_path):
    """Two revolutes cannot hold a cone: the export gives its x and y revolutes a box that
    must contain it.  Directions on each base cone's boundary (72 around it), turned into the
    U angles by this file's formula, lie inside the box."""
    problem = CASES["workspace_m"]()
    path = casadi_pm.export_urdf(problem, tmp_path / "design.urdf")
    robot = yourdfpy.URDF.load(str(path), load_meshes=False, build_collision_scene_graph=False)
    cones = [c for c in problem.constraints.joint_cones if c.side == "base"]
    assert len(cones) == 6
    widest = 0.0
    for cone in cones:
        j = robot.joint_map[f"leg{cone.leg + 1}_base_x"]
        F = j.origin[:3, :3]
        box = j.limit.upper
        assert robot.joint_map[f"leg{cone.leg + 1}_base_y"].limit.upper == box
        axis = np.asarray(cone.axis, float)
        side = np.cross(axis, [1.0, 0, 0]) if abs(axis[0]) < 0.9 else np.cross(axis, [0, 1.0, 0])
        side /= np.linalg.norm(side)
        for phi in np.linspace(0, 2 * np.pi, 72, endpoint=False):
            turn = Rotation.from_rotvec(phi * axis).as_matrix()
            u = turn @ (np.cos(cone.max_angle) * axis + np.sin(cone.max_angle) * side)
            d = F.T @ u
            a1, a2 = np.arctan2(-d[1], d[2]), np.arcsin(d[0])
            assert max(abs(a1), abs(a2)) <= box + 1e-12
            widest = max(widest, abs(a1), abs(a2))
    assert widest > 0.5  # the cones reach far from the analysed legs: the check is not vacuous


def test_the_platform_cone_boxes_hold_every_direction_of_the_cones(tmp_path):
    """The same for the platform cones: the leg axis v in the leg's closure frame (fixed on the
    platform) is ``Rz(-e) Ry(-d) Rx(-c) e_z`` for the S angles (c, d, e); with e = 0 it is
    (-sin d cos c, sin c, cos c cos d), and the box on c and d holds every v of the cone."""
    problem = CASES["workspace_m"]()
    path = casadi_pm.export_urdf(problem, tmp_path / "design.urdf")
    robot = yourdfpy.URDF.load(str(path), load_meshes=False, build_collision_scene_graph=False)
    cones = [c for c in problem.constraints.joint_cones if c.side == "platform"]
    assert len(cones) == 6
    widest = 0.0
    for cone in cones:
        k = cone.leg + 1
        box = robot.joint_map[f"leg{k}_platform_x"].limit.upper
        assert robot.joint_map[f"leg{k}_platform_y"].limit.upper == box < np.pi / 2
        fix = robot.joint_map["platform_on_leg1"].origin[:3, :3]
        C = fix.T if k == 1 else robot.joint_map[f"platform_closure{k}_joint"].origin[:3, :3]  # in the platform frame
        axis = np.asarray(cone.axis, float)
        side = np.cross(axis, [1.0, 0, 0]) if abs(axis[0]) < 0.9 else np.cross(axis, [0, 1.0, 0])
        side /= np.linalg.norm(side)
        for phi in np.linspace(0, 2 * np.pi, 72, endpoint=False):
            turn = Rotation.from_rotvec(phi * axis).as_matrix()
            v = C.T @ turn @ (np.cos(cone.max_angle) * axis + np.sin(cone.max_angle) * side)
            c, d = np.arcsin(v[1]), np.arctan2(-v[0], v[2])
            assert max(abs(c), abs(d)) <= box + 1e-12
            widest = max(widest, abs(c), abs(d))
    assert widest > 0.5


def test_leg_bodies_sit_at_their_centres_of_mass(tmp_path):
    """``payload.leg_mass: {cylinder, piston}`` (precision/leg_bodies.py): loaded back by yourdfpy at
    the second analysed pose, each leg's cylinder link holds its mass at A + c_1 u and its piston
    link at B - c_2 u (u along the leg; NumPy from the analysed joint centres), with the transverse
    inertia in SI; the file is in millimetres, the URDF in metres."""
    bodies = {"cylinder": {"mass": 0.3, "length": 80}, "piston": {"mass": 0.1, "com": 30, "inertia": 2e-5}}
    problem = two_poses(
        "positioning_hexapod",
        [{"point": [5, -3, 150], "euler": [2, 1, -3]}, {"point": [-12, 9, 158], "euler": [-5, 4, 6]}],
        payload={"mass": 2.5, "leg_mass": bodies},
    )
    result = casadi_pm.analyze(problem)
    path = casadi_pm.export_urdf(problem, tmp_path / "design.urdf", result=result)
    robot = yourdfpy.URDF.load(str(path), load_meshes=False, build_collision_scene_graph=False)
    mode = result.poses[1].initial.selected
    cfg, _, _ = configuration(robot, 6, mode, 1e-3)
    robot.update_cfg(cfg)
    base, plat = mode.joint_centres.base * 1e-3, mode.joint_centres.platform * 1e-3
    u = (plat - base) / np.linalg.norm(plat - base, axis=1)[:, None]
    for k in range(6):
        for link, mass, at in (
            (f"leg{k + 1}_cylinder", 0.3, base[k] + 0.04 * u[k]),
            (f"leg{k + 1}_rod", 0.1, plat[k] - 0.03 * u[k]),
        ):
            inertial = robot.link_map[link].inertial
            frame = robot.get_transform(link, "base") @ inertial.origin
            assert inertial.mass == pytest.approx(mass, rel=1e-15)
            assert np.abs(frame[:3, 3] - at).max() < TOL
        assert robot.link_map[f"leg{k + 1}_rod"].inertial.inertia[0, 0] == pytest.approx(2e-5, rel=1e-12)
        assert robot.link_map[f"leg{k + 1}_cylinder"].inertial.inertia[0, 0] == pytest.approx(0.3 * 0.08**2 / 12)
