"""The designer-named joint ranges of the 3-RRR and 3-PRS families (spec/family_joints.py,
design/joint_angles.py) and the 3-PRS's spherical-joint cone, against the joint angles
computed in NumPy from the oracles' geometry (tests/planar_3rrr_oracle.py,
tests/prs3_oracle.py) at the poses the tool found."""

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from planar_3rrr_oracle import elbows
from planar_3rrr_oracle import platform_points as rrr_points
from prs3_oracle import geometry
from prs3_oracle import platform_points as prs_points
from rus_hexapod_oracle import euler_zyx

import casadi_pm
from casadi_pm.errors import ProblemError

PROBLEMS = Path(__file__).resolve().parents[2] / "problems"
RRR_ANGLES = (math.pi / 2, 7 * math.pi / 6, 11 * math.pi / 6)
RRR_BASE = np.array([[250 * math.cos(a), 250 * math.sin(a)] for a in RRR_ANGLES])
RRR_PLATFORM = np.array([[60 * math.cos(a), 60 * math.sin(a)] for a in RRR_ANGLES])
RAIL_DEG = 10.0  # a leaning rail: the revolute's zero is along the rail, not the base's z


def shipped(name, **edits):
    data = yaml.safe_load((PROBLEMS / f"{name}.yaml").read_text())
    data.update(edits)
    return data


def signed(u, v):
    """The signed angle (deg) from the planar vector u to v."""
    return math.degrees(math.atan2(u[0] * v[1] - u[1] * v[0], u @ v))


def rrr_oracle_angles(problem, result):
    """Per pose: the three elbows, then the three platform joints (deg), from the oracle's geometry."""
    out = []
    for k, rec in enumerate(result.poses):
        m = rec.initial.selected
        pose = (m.platform_point[0], m.platform_point[1], m.euler.phi)
        c = elbows(RRR_BASE, 170.0, np.asarray(problem.poses[k].q))
        b = rrr_points(RRR_PLATFORM, pose)
        elbow = [signed(c[i] - RRR_BASE[i], b[i] - c[i]) for i in range(3)]
        joint = [signed(b[i] - c[i], np.asarray(pose[:2]) - b[i]) for i in range(3)]
        out.append(elbow + joint)
    return np.array(out)


@pytest.fixture(scope="module")
def rrr():
    data = shipped("planar_3rrr", constraints={"joint_limits": {"elbow": [-115, -20], "platform_joint": [-150, 150]}})
    problem = casadi_pm.load_problem(data)
    return problem, casadi_pm.analyze(problem)


def test_3rrr_elbow_and_platform_joint_angles_are_the_oracles(rrr):
    problem, result = rrr
    reported = np.array(result.constraints.joint_angles.initial.angles_deg)
    assert reported.shape == (5, 6)
    assert np.allclose(reported, rrr_oracle_angles(problem, result), atol=1e-7)
    assert [c.joint for c in result.constraints.joint_angles.initial.joints][:3] == ["elbow 1", "elbow 2", "elbow 3"]


def test_3rrr_elbow_beyond_its_range_is_a_violation(rrr):
    """The start's elbow 1 reaches -118.16 deg at pose 5 (oracle): beyond -115, a violation
    with that value; every other joint is inside."""
    problem, result = rrr
    oracle = rrr_oracle_angles(problem, result)
    found = [v for v in result.diagnostics.initial_violations if v.kind == "joint_angle"]
    expected = {(k + 1, f"elbow {i + 1}") for k in range(5) for i in range(3) if oracle[k, i] < -115}
    assert expected and {(v.pose, v.what) for v in found} == expected
    for v in found:
        assert v.limit == -115 and v.value == pytest.approx(oracle[v.pose - 1, int(v.what[-1]) - 1], abs=1e-7)


def test_prs3_revolute_and_spherical_cone_against_the_oracle():
    """A 3-PRS on rails leaning 10 deg outwards: the rod's angle from its rail (positive towards
    the base's axis) and the spherical joint's angle from the platform normal, from the oracle's
    joint positions."""
    prs3 = dict(shipped("prs3")["prs3"], rail_angle=RAIL_DEG)
    cons = {
        "joint_limits": {"revolute": [[0, 90], [0, 90], [0, 56]]},
        "joint_cones": {"platform": {"max_angle_deg": 50}},
    }
    problem = casadi_pm.load_problem(shipped("prs3", prs3=prs3, constraints=cons))
    result = casadi_pm.analyze(problem)
    rail = math.radians(RAIL_DEG)
    b, d, a, p, rod = geometry(170.0, 80.0, 150.0, rail)
    x2 = math.cos(rail) * b / 170.0 - math.sin(rail) * np.array([0.0, 0.0, 1.0])  # outwards, across the rail
    revolute, cone = [], []
    for k, rec in enumerate(result.poses):
        m = rec.initial.selected
        e = m.euler
        tip = prs_points((b, d, a, p, rod), (*m.platform_point, e.phi, e.psi, e.theta))
        u = tip - (b + np.asarray(problem.poses[k].q)[:, None] * d)
        n = euler_zyx(e.phi, e.psi, e.theta) @ np.array([0.0, 0.0, 1.0])
        revolute.append([math.degrees(math.atan2(-u[i] @ x2[i], u[i] @ d[i])) for i in range(3)])
        cone.append([math.degrees(math.atan2(np.linalg.norm(np.cross(u[i], n)), u[i] @ n)) for i in range(3)])
    assert np.allclose(result.constraints.joint_angles.initial.angles_deg, revolute, atol=1e-7)
    assert np.allclose(result.constraints.joint_cones.initial.angles_deg, cone, atol=1e-7)
    limit = [90, 90, 56]
    expected = {
        ("joint_angle", f"revolute {i + 1}", k + 1) for k in range(5) for i in range(3) if revolute[k][i] > limit[i]
    }
    expected_cones = {("joint_cone", f"platform {i + 1}", k + 1) for k in range(5) for i in range(3) if cone[k][i] > 50}
    assert expected and expected_cones  # both kinds are exercised
    found = {(v.kind, v.what, v.pose) for v in result.diagnostics.initial_violations}
    assert found == expected | expected_cones


def test_prs3_revolute_lower_limit_is_enforced_by_the_nlp():
    """Unconstrained, the optimum stands the rods nearly along the rails (5.7 deg at pose 1,
    base_radius 110, rod 300: the shipped result); with revolute >= 20 deg the optimum keeps
    every rod at 20 deg or more, some exactly at 20 (active), checked from the oracle."""
    problem = casadi_pm.load_problem(shipped("prs3", constraints={"joint_limits": {"revolute": [20, 60]}}))
    result = casadi_pm.optimize(problem, quiet=True)
    assert result.solver.success
    final = result.constraints.joint_angles.final
    smallest = min(c.smallest_deg for c in final.joints)
    assert smallest == pytest.approx(20.0, abs=1e-5)
    assert not [v for v in result.diagnostics.final_violations if v.kind == "joint_angle"]
    assert [v for v in result.diagnostics.at_limits["final"] if v.kind == "joint_angle"]
    geo = geometry(result.design.final["base_radius"], 80.0, result.design.final["rod"])
    b, d = geo[0], geo[1]
    for k, rec in enumerate(result.poses):
        m = rec.final.selected
        e = m.euler
        u = prs_points(geo, (*m.platform_point, e.phi, e.psi, e.theta)) - (
            b + np.asarray(problem.poses[k].q)[:, None] * d
        )
        lean = [math.degrees(math.atan2(-u[i] @ (b[i] / np.linalg.norm(b[i])), u[i][2])) for i in range(3)]
        assert np.allclose(lean, final.angles_deg[k], atol=1e-6)
        assert min(lean) >= 20 - 1e-5


@pytest.mark.parametrize(
    ("name", "cons", "message"),
    [
        ("planar_3rrr", {"joint_limits": {"knee": [0, 1]}}, "constraints.joint_limits.knee: 'knee' is not a joint"),
        ("planar_3rrr", {"joint_limits": {"elbow": [0, 360]}}, "constraints.joint_limits.elbow: expected [min, max]"),
        (
            "planar_3rrr",
            {"joint_limits": {"elbow": [[0, 90], [0, 90], [10, 5]]}},
            "constraints.joint_limits.elbow[2]: min 10",
        ),
        ("planar_3rrr", {"joint_cones": {"base": {"max_angle_deg": 30}}}, "constraints.joint_cones: the joints of a"),
        ("prs3", {"joint_cones": {"base": {"max_angle_deg": 30}}}, "constraints.joint_cones.base: the base joint"),
        ("prs3", {"joint_limits": {"elbow": [0, 30]}}, "constraints.joint_limits.elbow: 'elbow' is not a joint of the"),
    ],
)
def test_bad_joint_limits_name_the_key(name, cons, message):
    with pytest.raises(ProblemError) as err:
        casadi_pm.load_problem(shipped(name, constraints=cons))
    assert str(err.value).startswith(message)


def test_platform_joint_needs_numeric_platform_points():
    data = shipped("planar_3rrr", constraints={"joint_limits": {"platform_joint": [-90, 90]}})
    data["design"]["radius"] = {"initial": 60, "lower": 40, "upper": 80}
    data["planar_3rrr"]["platform"][0] = ["radius*cos(pi/2)", "radius*sin(pi/2)"]
    with pytest.raises(ProblemError) as err:
        casadi_pm.load_problem(data)
    assert "planar_3rrr.platform[0] must be numbers; it uses radius" in str(err.value)
