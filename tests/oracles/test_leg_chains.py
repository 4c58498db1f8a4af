"""The legs' chains the 3D view draws (casadi_pm/model/chains.py) against the families'
independent NumPy oracles, at every pose of the committed results' final designs: the
6-RUS's elbows are the oracle's crank tips, the 3-RRR's its circle intersections, the
3-PRS's its sliders, the Delta's its elbows with the parallelogram's two rods parallel;
every chain starts at the leg's fixed joint (motor, rail foot, base pivot) and ends at the
platform joint the oracle's own forward kinematics places."""

import math
from pathlib import Path

import numpy as np
import planar_3rrr_oracle as rrr
import prs3_oracle as prs
import pytest
import yaml
from delta_oracle import GAMMA, sphere_centres, three_spheres
from planar_3rpr_oracle import numpy_pose
from rus_hexapod_oracle import crank_tips, fk, geometry

import casadi_pm
from casadi_pm.model.chains import leg_chains
from casadi_pm.results.written_units import angles_in_radians
from casadi_pm.spec.expr import parse

ROOT = Path(__file__).resolve().parents[2]
TOL = 1e-9  # relative to the machine's size: the oracles' Newton stops at 1e-12 residuals


def _chains_at_optimum(family):
    """(problem file dict, final design, [(q, mode dict, leg polylines, extra polylines)])."""
    problem = casadi_pm.load_problem(ROOT / "problems" / f"{family}.yaml")
    # poses.npz put back, angles in radians whatever the file was written in
    result = angles_in_radians(casadi_pm.read_result(ROOT / "results" / family))
    chains, mech = leg_chains(problem), problem.mechanism
    design = result["design"]["final"]
    p = problem.design_vector(design)
    out = []
    for pose in result["poses"]:
        rec = pose["final"]
        mode = rec["modes"][rec["selected_mode"]]
        theta = [mode["joints"][n] for n in mech.joints]
        q = [mode["actuators"][n] for n in mech.actuators]
        pts = chains.points_at([theta], [q], [p])[0]
        legs, extras = chains.polylines(pts, 1e-12 * max(1.0, np.abs(pts).max()))
        out.append((np.asarray(q), mode, legs, extras))
    assert out
    return yaml.safe_load((ROOT / "problems" / f"{family}.yaml").read_text()), design, out


def _close(a, b, size):
    return np.max(np.abs(np.asarray(a, float) - np.asarray(b, float))) < TOL * size


def test_rus_hexapod_chain_is_motor_crank_tip_platform_joint():
    spec, d, poses = _chains_at_optimum("rus_hexapod")
    s = spec["rus_hexapod"]
    geo = geometry(
        d["base_radius"],
        d["platform_radius"],
        s["crank"],
        d["rod"],
        math.radians(s["base_half_angle"]),
        math.radians(s["platform_half_angle"]),
        math.radians(s["crank_beta"]),
    )
    size = d["rod"]
    for q, mode, legs, extras in poses:
        t, r = fk(geo, q, mode["platform_point"], mode["orientation"])
        tips, joints = crank_tips(geo, q), t + geo[2] @ r.T
        assert len(legs) == 6 and not extras
        for k, line in enumerate(legs):
            assert line.shape == (3, 3)  # motor, crank tip (the elbow), spherical joint
            assert _close(line[0], geo[0][k], size)
            assert _close(line[1], tips[k], size)
            assert _close(line[2], joints[k], size)
            assert abs(np.linalg.norm(line[2] - line[1]) - d["rod"]) < TOL * size


def _points(rows):
    return np.array([[float(parse(str(v), "x").build({})) if isinstance(v, str) else v for v in r] for r in rows])


def test_planar_3rrr_elbows_are_the_circle_intersections():
    spec, d, poses = _chains_at_optimum("planar_3rrr")
    s = spec["planar_3rrr"]
    base, plat = _points(s["base"]), _points(s["platform"])
    for q, mode, legs, _ in poses:
        guess = (mode["platform_point"][0], mode["platform_point"][1], mode["euler"]["phi"])
        pose = rrr.pose(base, plat, d["proximal"], d["distal"], q, guess)
        b = rrr.platform_points(plat, pose)
        for k, line in enumerate(legs):
            assert line.shape == (3, 3) and np.all(np.abs(line[:, 2]) < 1e-9)
            assert _close(line[0, :2], base[k], 250)
            assert _close(line[1, :2], rrr.elbows(base, d["proximal"], q)[k], 250)
            crossings = rrr.circle_intersections(base[k], d["proximal"], b[k], d["distal"])
            assert min(np.max(np.abs(line[1, :2] - c)) for c in crossings) < TOL * 250
            assert _close(line[2, :2], b[k], 250)


def test_prs3_chain_is_rail_foot_slider_spherical_joint():
    spec, d, poses = _chains_at_optimum("prs3")
    s = spec["prs3"]
    geo = prs.geometry(d["base_radius"], s["platform_radius"], d["rod"], math.radians(s["rail_angle"]))
    for q, mode, legs, _ in poses:
        guess = list(mode["platform_point"]) + [mode["euler"][a] for a in ("phi", "psi", "theta")]
        pose = prs.forward_kinematics(geo, q, guess)
        joints = prs.platform_points(geo, pose)
        for k, line in enumerate(legs):
            assert line.shape == (3, 3)
            assert _close(line[0], geo[0][k], d["rod"])
            assert _close(line[1], geo[0][k] + q[k] * geo[1][k], d["rod"])
            assert _close(line[2], joints[k], d["rod"])


def test_delta_chain_is_crank_and_parallelogram():
    spec, d, poses = _chains_at_optimum("delta")
    s = spec["delta"]
    u = np.column_stack([np.cos(GAMMA), np.sin(GAMMA), np.zeros(3)])
    a = np.column_stack([-np.sin(GAMMA), np.cos(GAMMA), np.zeros(3)])
    for q, mode, legs, extras in poses:
        centres = sphere_centres(q, d["base_radius"], s["platform_radius"], s["crank"])
        t = min(three_spheres(centres, d["rod"]), key=lambda x: np.linalg.norm(x - mode["platform_point"]))
        assert len(legs) == 3 and len(extras) == 3
        for k, (line, other) in enumerate(zip(legs, extras)):
            # motor, elbow, a rod's top, its foot, the lower bar's centre on the platform
            assert line.shape == (5, 3) and other.shape == (4, 3)
            assert _close(line[0], d["base_radius"] * u[k], 1)
            assert _close(line[1], centres[k] + s["platform_radius"] * u[k], 1)
            assert _close(line[4], t + s["platform_radius"] * u[k], 1)
            # the extra polyline runs from one end of rod 1 along a bar, down or up the other
            # rod and back along the other bar to rod 1's other end
            assert {tuple(np.round(x, 12)) for x in (other[0], other[3])} == {
                tuple(np.round(x, 12)) for x in (line[2], line[3])
            }
            rod1, rod2 = line[3] - line[2], other[2] - other[1]
            assert abs(np.linalg.norm(rod1) - d["rod"]) < TOL and abs(np.linalg.norm(rod2) - d["rod"]) < TOL
            assert np.linalg.norm(np.cross(rod1, rod2)) < TOL  # the two rods parallel
            foot2 = other[1] if abs(other[1][2] - line[3][2]) < TOL else other[2]  # rod 2's end on the lower bar
            bar = foot2 - line[3]
            assert abs(abs(bar @ a[k]) - s["rod_spacing"]) < TOL and np.linalg.norm(np.cross(bar, a[k])) < TOL
            assert _close((foot2 + line[3]) / 2, line[4], 1)  # the lower bar's centre is P_k


def test_planar_3rpr_chain_is_the_prismatic_leg():
    spec, d, poses = _chains_at_optimum("planar_3rpr")
    env = {**d, **spec.get("parameters", {})}
    s = spec["planar_3rpr"]

    def pts(rows):
        return np.array([[float(parse(v, "x").build(env)) for v in r] for r in rows])

    base, plat = pts(s["base"]), pts(s["platform"])
    for q, mode, legs, _ in poses:
        guess = (mode["platform_point"][0], mode["platform_point"][1], mode["euler"]["phi"])
        x, y, phi = numpy_pose(np.asarray(q) ** 2, guess, base, plat)
        rot = np.array([[np.cos(phi), -np.sin(phi)], [np.sin(phi), np.cos(phi)]])
        for k, line in enumerate(legs):
            assert line.shape == (2, 3)  # the revolute at A_k, the one at B_k: a straight leg
            assert _close(line[0, :2], base[k], 10)
            assert _close(line[1, :2], np.array([x, y]) + rot @ plat[k], 10)
            assert abs(np.linalg.norm(line[1] - line[0]) - q[k]) < TOL * 10


@pytest.mark.parametrize("family", ["paper_example", "rus_hexapod", "delta"])
def test_each_chain_ends_at_the_platform_joint_centre_of_the_result(family):
    _, _, poses = _chains_at_optimum(family)
    for _, mode, legs, _ in poses:
        plat = np.asarray(mode["joint_centres"]["platform"], float)
        size = max(1.0, np.abs(plat).max())
        assert all(_close(line[-1], plat[k], size) for k, line in enumerate(legs))
