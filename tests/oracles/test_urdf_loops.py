"""The joint-by-joint URDF export of DH-loop mechanisms (:mod:`casadi_pm.exports.urdf_loops`:
every family template) loaded back by yourdfpy.

yourdfpy is the oracle of the file: it parses the URDF, builds the tree (mimic joints
included) and computes its forward kinematics.  The file is written at the first pose; the
joint values put into it are casadi_pm's analysis of the second pose (each joint's value
is its DH variable, a length in metres), never the export module's: then the ``platform``
link must sit at the analysed platform pose and every loop-closure pair (``loop<n>_frame1``,
``loop<n>_frame2``) must coincide, to 1e-9 m and 1e-9 rad.
"""

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import yaml
import yourdfpy

import casadi_pm
from casadi_pm.spec.units import LENGTH_UNITS

ROOT = Path(__file__).resolve().parents[2]
NS = "{https://github.com/casadi_pm/urdf}"
TOL = 1e-9
# family -> (loop-closure pairs, mimic joints): one pair per loop closed by the tree; in
# each of the Delta's arms one hinge of the parallelogram (pa2_1 of arm 1, pa1_k of arms 2
# and 3, spec/delta.py) appears in the four-bar loop and in the arm's loop
EXPECTED = {
    "planar_3rpr": (2, 0),
    "planar_3rrr": (2, 0),
    "prs3": (2, 0),
    "delta": (5, 3),
    "rus_hexapod": (5, 0),
}


@pytest.fixture(autouse=True)
def _no_compiles(monkeypatch):
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")  # C is not under test here


@pytest.mark.parametrize("family", sorted(EXPECTED))
def test_loop_closures_hold_at_a_second_pose(tmp_path, family):
    data = yaml.safe_load((ROOT / "problems" / f"{family}.yaml").read_text())
    data["poses"] = data["poses"][:2]
    problem = casadi_pm.load_problem(data, name=f"{family}_two")
    result = casadi_pm.analyze(problem)
    path = casadi_pm.export_urdf(problem, tmp_path / "m.urdf", result=result)
    root = ET.parse(path).getroot()
    pairs = [(e.get("frame1"), e.get("frame2")) for e in root.iter(f"{NS}loop_closure")]
    mimics = [j.get("name") for j in root.iter("joint") if j.find("mimic") is not None]
    assert (len(pairs), len(mimics)) == EXPECTED[family]
    prismatic = {j.get("name") for j in root.iter("joint") if j.get("type") == "prismatic"}
    robot = yourdfpy.URDF.load(str(path), load_meshes=False, build_collision_scene_graph=False)
    mech = problem.mechanism
    # every DH variable is one joint of the tree (the others mimic it)
    assert sorted(robot.actuated_joint_names) == sorted(mech.joints + mech.actuators)
    scale = LENGTH_UNITS[problem.units.length]
    first, second = (result.poses[k].initial.selected for k in (0, 1))
    moved = max(abs(second.actuators[n] - first.actuators[n]) for n in mech.actuators)
    assert moved > 1e-3  # the second pose is not the exported one
    values = {**second.joints, **second.actuators}
    robot.update_cfg({n: values[n] * (scale if n in prismatic else 1.0) for n in robot.actuated_joint_names})
    for a, b in pairs:
        gap = robot.get_transform(a, "base") - robot.get_transform(b, "base")
        assert np.max(np.abs(gap)) < TOL, (a, b)
    t = robot.get_transform("platform", "base")
    point = np.asarray(second.platform_point) + np.asarray(second.orientation) @ np.asarray(problem.platform.point)
    assert np.allclose(t[:3, 3], point * scale, atol=TOL)
    assert np.allclose(t[:3, :3], second.orientation, atol=TOL)
