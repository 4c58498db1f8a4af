"""The MuJoCo export of the DH-loop families (casadi_pm/exports/mjcf_loops.py) against our
kinematics, with MuJoCo as the oracle.

For each family's committed optimum (results/<family>/result.json, final design) the model
is written at pose 1 and loaded by MuJoCo.  At its keyframe the platform site is pose 1's
platform point and every equality row (the loops' welds, the Delta's repeated hinges) holds.
Then the actuators are set to the actuator values of the pose farthest from pose 1 (the
largest step of the file) and MuJoCo is stepped, gravity off, for :data:`SIMULATED` s: the
platform must settle at the point and orientation casadi_pm's forward kinematics gives at
that pose (the result's selected mode) to :data:`TOL` of the machine's size, the actuated
joints at their targets, and every equality row closed.

Tolerance: each actuator is a critically damped servo at 60 rad/s (mjcf_dynamics.OMEGA_N),
which leaves (1 + 60 t) exp(-60 t) of a step after t: 9e-15 at 0.6 s.  Measured from pose
1 to every other pose of the committed optima: after 0.6 s the platform point is 6e-15 to
2.3e-13 of the size from ours, the rotation 1e-15 to 3.6e-13 (after 0.1 s: 7e-5 to 3e-3
of the size); during the step the loops open by at most 6e-10 (3-PRS) to 2e-5 (Delta) of
the size and close again.  TOL = 1e-9 leaves room for the solver's and the integrator's
rounding, and a wrong joint axis, sign, ref or closure misses it by orders of magnitude
(flipping the axes of the joints walked backwards fails all five).

``mujoco`` is an optional extra: marked ``needs_mujoco`` (tests/extras.py).
"""

import types
from pathlib import Path

import numpy as np
import pytest

import casadi_pm
from casadi_pm.exports.mjcf import mjcf_text
from casadi_pm.exports.mjcf_loops import loops_mjcf_tree
from casadi_pm.exports.urdf_loops import check_loops
from casadi_pm.results.written_units import angles_in_radians
from extras import optional_module

mujoco = optional_module("mujoco")
pytestmark = pytest.mark.needs_mujoco

ROOT = Path(__file__).resolve().parents[2]
SIMULATED = 0.6  # s after the step
TOL = 1e-9  # of the machine's size (module docstring)
FAMILIES = ["rus_hexapod", "delta", "prs3", "planar_3rrr", "planar_3rpr"]


def _mode(rec):
    m = rec["modes"][rec["selected_mode"]]
    return types.SimpleNamespace(
        joints=m["joints"],
        actuators=m["actuators"],
        jacobian=np.asarray(m["jacobian"]),
        point=np.asarray(m["platform_point"]),
        rotation=np.asarray(m["orientation"]),
        size=float(np.abs(m["joint_centres"]["platform"]).max() + np.abs(m["joint_centres"]["base"]).max()),
    )


@pytest.mark.parametrize("family", FAMILIES)
def test_mujoco_settles_at_our_forward_kinematics(tmp_path, family):
    problem = casadi_pm.load_problem(ROOT / "problems" / f"{family}.yaml")
    # poses.npz put back, angles in radians whatever the file was written in
    result = angles_in_radians(casadi_pm.read_result(ROOT / "results" / family))
    modes = [_mode(pose["final"]) for pose in result["poses"]]
    p = problem.design_vector(result["design"]["final"])
    path = tmp_path / f"{family}.xml"
    root = loops_mjcf_tree(problem, check_loops(problem), modes[0], p, f"problem {family}, final design, pose 1")
    path.write_text(mjcf_text(root))
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    size = modes[0].size
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "platform_point")
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "platform")
    acts = [model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n)] for n in problem.actuators]
    welds = int(np.sum(model.eq_type == mujoco.mjtEq.mjEQ_WELD))
    assert welds == len(problem.mechanism.loops) and model.nu == len(acts)  # one weld closes each loop

    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)
    assert np.max(np.abs(data.site_xpos[site] - modes[0].point)) < 1e-12 * size
    assert np.max(np.abs(data.efc_pos[: data.ne])) < 1e-12 * size  # the loops closed at the written pose

    q0 = np.array([modes[0].actuators[n] for n in problem.actuators])
    steps = [np.max(np.abs(np.array([m.actuators[n] for n in problem.actuators]) - q0)) for m in modes]
    target = modes[int(np.argmax(steps))]
    assert max(steps) > 0
    data.ctrl[:] = [target.actuators[n] for n in problem.actuators]
    for _ in range(int(round(SIMULATED / model.opt.timestep))):
        mujoco.mj_step(model, data)
    assert np.max(np.abs(data.site_xpos[site] - target.point)) < TOL * size
    assert np.max(np.abs(data.xmat[body].reshape(3, 3) - target.rotation)) < TOL
    assert np.max(np.abs(data.qpos[acts] - data.ctrl)) < TOL
    assert np.max(np.abs(data.efc_pos[: data.ne])) < TOL * size
