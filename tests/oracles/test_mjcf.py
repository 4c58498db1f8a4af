"""The MuJoCo export (``--export-mjcf``, :mod:`casadi_pm.exports.mjcf`) against our kinematics.

MuJoCo is the oracle: its model of the design is loaded, its own constraint rows and site
positions at the keyframe are read, and with the actuator lengths of a second pose set on
its position actuators (a step) it is stepped for one simulated second; the platform's
path is compared at every step with our direct kinematics (continuation from the analysed
configuration) at those lengths: it must be there to 1e-6 of the machine's size well
within the second, and the loops (MuJoCo's rod-tip and platform-joint sites) must stay
closed to 1e-6 of the size all the way.  Two front ends: the paper's DH loops (with and
without an offset between the prismatic DH variable and the leg length) and UPS hexapods
with strokes and declared leg bodies, of three sizes: the workspace example (1 m base
radius), an H-811-class one (70 mm base, 50 mm platform radius, 85 mm high, 8 mm leg
capsules) and a big one (5 m base radius).

``mujoco`` is an optional extra (``.[mujoco]``): every test here is marked ``needs_mujoco``,
skipped with the reason where it is missing (tests/extras.py); CI installs it and runs with
``--require-extras``, so there a missing package fails rather than skipping.
"""

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import yaml

import casadi_pm
from casadi_pm.errors import ProblemError
from casadi_pm.numeric.analysis import Analyzer
from extras import optional_module

mujoco = optional_module("mujoco")
pytestmark = pytest.mark.needs_mujoco

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "problems" / "paper_example.yaml"
HEXAPOD = ROOT / "problems" / "hexapod_workspace.yaml"
SIMULATED = 1.0  # s of simulated time after the step
SETTLE_BY = 0.5  # s: measured 0.26-0.27 s on every case (issue 20: was 1.2 s to over 300 s)


@pytest.fixture(autouse=True)
def _no_compiles(monkeypatch):
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")  # C is not under test here


def paper(offset=0.0):
    """The paper's example; with ``offset`` the DH prismatic variable of leg 1 reads
    ``length - offset`` (A_14's s is ``s_14 + offset``, the pose's q1 lowered to match)."""
    data = yaml.safe_load(PAPER.read_text())
    data["assembly"]["starts"] = 60
    if offset:
        data["matrices"]["A_14"]["s"] = f"s_14 + {offset}"
        data["poses"][0]["q"][0] -= offset
    return casadi_pm.load_problem(data, name="paper_example")


def hexapod():
    """The UPS hexapod of the workspace example (strokes, design variables) at two platform poses."""
    data = yaml.safe_load(HEXAPOD.read_text())
    data.pop("workspace")
    data["poses"] = [
        {"point": [0.05, -0.03, 1.1], "euler": [0.05, 0.02, -0.03]},
        {"point": [-0.1, 0.08, 1.2], "euler": [-0.1, 0.05, 0.04]},
    ]
    return casadi_pm.load_problem(data, name="hexapod_two_poses")


def scaled_hexapod(base_radius, platform_radius, height, leg_radius, name):
    """A UPS hexapod of the workspace example's layout at another size: two poses about
    ``height``, strokes [height/2, 2 height], one capsule of ``leg_radius`` per leg."""
    data = yaml.safe_load(HEXAPOD.read_text())
    data.pop("workspace")
    data["name"] = name
    r = base_radius
    data["design"]["platform_radius"] = {"initial": platform_radius, "lower": 0.3 * r, "upper": 0.8 * r}
    data["hexapod"]["layout"]["base_radius"] = r
    data["poses"] = [
        {"point": [0.05 * r, -0.03 * r, height], "euler": [0.05, 0.02, -0.03]},
        {"point": [-0.1 * r + 0.06 * height, 0.08 * r, 1.06 * height], "euler": [-0.1, 0.05, 0.04]},
    ]
    cons = data["constraints"]
    cons.pop("joint_cones")
    cons["interference"] = {"d_min": 0.05 * r}
    cons["stroke"] = [[0.5 * height, 2 * height]] * 6
    cons["leg_clearance"] = {"radius": leg_radius, "clearance": 0.0, "pairs": "all"}
    return casadi_pm.load_problem(data, name=name)


CASES = {
    "paper": paper,
    "paper_offset": lambda: paper(0.1),
    "hexapod": hexapod,
    "h811_class": lambda: scaled_hexapod(0.07, 0.05, 0.085, 0.008, "h811_class"),
    "big_hexapod": lambda: scaled_hexapod(5.0, 3.0, 5.5, 0.1, "big_hexapod"),
}
KEYFRAME_CASES = ["paper", "paper_offset", "hexapod"]


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """(problem, result, MjModel, xml path) per case, built once."""
    cache = {}

    def get(case):
        if case not in cache:
            mp = pytest.MonkeyPatch()
            mp.setenv("CASADI_PM_CODEGEN", "0")
            try:
                problem = CASES[case]()
                result = casadi_pm.analyze(problem)
                path = casadi_pm.export_mjcf(problem, tmp_path_factory.mktemp(case) / "design.xml", result=result)
            finally:
                mp.undo()
            cache[case] = problem, result, mujoco.MjModel.from_xml_path(str(path)), path
        return cache[case]

    return get


def equality_violation(model, data) -> float:
    rows = data.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
    assert rows.sum() == 3 * model.neq  # every connect is active: 3 rows each
    return float(np.max(np.abs(data.efc_pos[rows])))


def site_gaps(model, data, names) -> np.ndarray:
    """|rod tip - platform joint| per leg, from MuJoCo's site positions (not its constraint rows)."""
    return np.array(
        [np.linalg.norm(data.site(f"leg_{n}_tip").xpos - data.site(f"platform_joint_{n}").xpos) for n in names]
    )


@pytest.mark.parametrize("case", KEYFRAME_CASES)
def test_keyframe_is_the_analysed_pose_and_closes_the_loops(exported, case):
    problem, result, model, _ = exported(case)
    mode = result.poses[0].initial.selected
    names = list(mode.actuators)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("analysed").id)
    mujoco.mj_forward(model, data)
    violation = equality_violation(model, data)
    print(f"{case}: keyframe equality violation {violation:.2e}, site gaps {site_gaps(model, data, names).max():.2e}")
    assert violation < 1e-9
    assert site_gaps(model, data, names).max() < 1e-9
    # the bodies are where our analysis put them: joint centres, platform point and orientation
    base = np.array([data.site(f"base_joint_{n}").xpos for n in names])
    tips = np.array([data.site(f"platform_joint_{n}").xpos for n in names])
    assert np.abs(base - mode.joint_centres.base).max() < 1e-12
    assert np.abs(tips - mode.joint_centres.platform).max() < 1e-12
    assert np.abs(data.body("platform").xpos - mode.platform_point).max() < 1e-12
    assert np.abs(data.body("platform").xmat.reshape(3, 3) - mode.orientation).max() < 1e-12
    # the slides read our actuator values, and so do the actuators and the keyframe's ctrl
    slides = np.array([data.joint(n).qpos[0] for n in names])
    assert np.abs(slides - list(mode.actuators.values())).max() < 1e-15
    assert np.abs(data.actuator_length - slides).max() < 1e-15
    assert np.abs(data.ctrl - slides).max() == 0
    if case == "paper_offset":  # leg 1's slide reads 0.1 less than its length: the offset is exported
        assert abs(np.linalg.norm(tips[0] - base[0]) - slides[0] - 0.1) < 1e-12


def machine_size(model, data, names) -> float:
    """The mean leg length (joint centre to joint centre) at the keyframe, from MuJoCo's sites."""
    return float(
        np.mean([np.linalg.norm(data.site(f"leg_{n}_tip").xpos - data.site(f"base_joint_{n}").xpos) for n in names])
    )


@pytest.mark.parametrize("case", sorted(CASES))
def test_a_step_settles_fast_on_our_direct_kinematics_with_the_loops_closed(exported, case):
    """Issue 20: the step to another pose's actuator values settles on our direct kinematics'
    pose to 1e-6 of the machine's size in well under a second of simulated time, and the
    loops stay closed to 1e-6 of the size at every step of the motion, at any size."""
    problem, result, model, _ = exported(case)
    mode = result.poses[0].initial.selected
    analyzer = Analyzer(problem, codegen=False)
    m, p = analyzer.model, np.asarray(problem.design_initial, float)
    theta = np.array([mode.joints[k] for k in m.unknown_names])
    q = np.array([mode.actuators[k] for k in m.actuator_names])
    if len(result.poses) > 1:  # the actuator lengths of the second pose (solved by inverse kinematics)
        q2 = np.asarray(result.poses[1].q, float)
    else:
        q2 = q + np.array([0.15, -0.1, 0.125, -0.05, 0.075, -0.15])  # up to 6 % of the size
    conf = analyzer.kin.continuation(q2, p, theta, q)  # our FK, in the analysed assembly mode
    point, rotation = analyzer.kin.pose(conf.theta, conf.q, p)[:2]

    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("analysed").id)
    mujoco.mj_forward(model, data)
    names = m.actuator_names
    size = machine_size(model, data, names)
    assert np.linalg.norm(point - mode.platform_point) > 0.02 * size  # a pose worth moving to
    tips = [model.site(f"leg_{n}_tip").id for n in names]
    joints = [model.site(f"platform_joint_{n}").id for n in names]
    platform = model.body("platform").id
    data.ctrl[:] = q2
    steps = round(SIMULATED / model.opt.timestep)
    pose_error, loop_error = np.empty(steps), np.empty(steps)
    for i in range(steps):
        mujoco.mj_step(model, data)
        # the platform's distance from our pose: its point, and its rotation error times the size
        pose_error[i] = max(
            np.linalg.norm(data.xpos[platform] - point),
            size * np.abs(data.xmat[platform].reshape(3, 3) - rotation).max(),
        )
        loop_error[i] = np.linalg.norm(data.site_xpos[tips] - data.site_xpos[joints], axis=1).max()
    far = np.nonzero(pose_error > 1e-6 * size)[0]
    settled_at = (far[-1] + 1) * model.opt.timestep if far.size else 0.0
    slides = np.array([data.joint(n).qpos[0] for n in names])
    print(
        f"{case}: size {size:.4g}, step {np.abs(q2 - q).max() / size:.3f} of it; within 1e-6 of the size after "
        f"{settled_at:.3f} s; final error {pose_error[-1] / size:.1e}, max loop error {loop_error.max() / size:.1e} "
        f"of the size; |qvel| {np.abs(data.qvel).max():.1e}"
    )
    assert settled_at < SETTLE_BY
    assert loop_error.max() < 1e-6 * size
    assert equality_violation(model, data) < 1e-9 * size and np.abs(slides - q2).max() < 1e-9 * size
    assert np.abs(data.qvel).max() < 1e-6 * size  # settled, not passing by


def constrained_slide_inertia(model, data) -> np.ndarray:
    """The inertia the closed mechanism puts on the slides (6x6, armature included), from
    MuJoCo's mass matrix and equality-constraint Jacobian at the keyframe: the loops' velocity
    null space parameterised by the slide velocities (a UPS hexapod: no other free motion)."""
    mujoco.mj_resetDataKeyframe(model, data, model.key("analysed").id)
    mujoco.mj_forward(model, data)
    jc = data.efc_J.reshape(data.nefc, model.nv)[data.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY]
    mass = np.zeros((model.nv, model.nv))
    for i in range(model.nv):
        unit, column = np.eye(model.nv)[i].copy(), np.zeros(model.nv)
        mujoco.mj_mulM(model, data, column, unit)
        mass[:, i] = column
    slides = np.nonzero(model.jnt_type[model.dof_jntid] == mujoco.mjtJoint.mjJNT_SLIDE)[0]
    others = np.setdiff1d(np.arange(model.nv), slides)
    null = np.zeros((model.nv, slides.size))
    null[slides] = np.eye(slides.size)
    null[others] = -np.linalg.solve(jc[:, others], jc[:, slides])
    assert np.abs(jc @ null).max() < 1e-12
    return null.T @ mass @ null


@pytest.mark.parametrize("case", ["hexapod", "h811_class", "big_hexapod"])
def test_every_servo_mode_is_critically_damped_at_the_chosen_frequency(exported, case):
    """The gains are scaled to the machine: with MuJoCo's own constrained inertia of the
    slides (not our estimate of it), every mode of kp, the damping and that inertia is
    damped at 1 to 1.05 of critical and has a natural frequency of OMEGA_N to 1.05 OMEGA_N,
    at every size."""
    from casadi_pm.exports.mjcf_dynamics import ARMATURE_RATIO, OMEGA_N

    _, _, model, _ = exported(case)
    inertia = constrained_slide_inertia(model, mujoco.MjData(model))
    slides = model.jnt_type[model.dof_jntid] == mujoco.mjtJoint.mjJNT_SLIDE
    kp, damping = model.actuator_gainprm[:, 0], model.dof_damping[slides]
    armature = model.dof_armature[slides]
    assert np.ptp(kp) == np.ptp(damping) == np.ptp(armature) == 0
    modes = np.linalg.eigvalsh(inertia)
    ratio = damping[0] / (2 * np.sqrt(kp[0] * modes))
    omega = np.sqrt(kp[0] / modes)
    mechanism = np.linalg.eigvalsh(inertia - np.diag(armature)).max()
    print(
        f"{case}: damping ratios {ratio.min():.4f}-{ratio.max():.4f}, natural frequencies {omega.min():.2f}-"
        f"{omega.max():.2f} rad/s; armature / largest mechanism inertia {armature[0] / mechanism:.2f}"
    )
    assert ratio.min() > 1 - 1e-9 and ratio.max() < 1.05
    assert omega.min() > OMEGA_N * (1 - 1e-9) and omega.max() < 1.05 * OMEGA_N
    assert armature[0] / mechanism > ARMATURE_RATIO * (1 - 1e-9)  # our estimate bounds MuJoCo's from above


def test_bodies_are_the_declared_leg_bodies_with_masses(tmp_path, exported):
    """Issue 20: the legs are the capsules of constraints.leg_clearance (radius, or cylinder
    and rod), not 2 % of the leg length; every moving body has the mass of its solid shape."""
    from casadi_pm.exports.mjcf_dynamics import DENSITY

    problem, _, model, _ = exported("h811_class")
    for name in problem.mechanism.actuators:
        for part in ("cylinder", "rod"):
            g = model.geom(f"leg_{name}_{part}")
            assert g.type == mujoco.mjtGeom.mjGEOM_CAPSULE and g.size[0] == 0.008
    # the platform: a disc of (joint circle + leg radius) and a leg diameter thick, solid aluminium
    disc = model.geom("platform")
    volume = np.pi * disc.size[0] ** 2 * 2 * disc.size[1]
    assert disc.size[1] == 0.008 and abs(model.body("platform").mass - DENSITY * volume) < 1e-12 * DENSITY * volume
    assert (model.body_mass[1:] > 0).all()

    data = yaml.safe_load(HEXAPOD.read_text())
    data.pop("workspace")
    data["poses"] = [{"point": [0.05, -0.03, 1.1], "euler": [0.05, 0.02, -0.03]}]
    data["constraints"]["leg_clearance"] = {
        "cylinder": {"length": 0.7, "radius": 0.03},
        "rod": {"radius": 0.015},
        "clearance": 0.0,
        "pairs": [[1, 2]],
    }
    split = casadi_pm.load_problem(data, name="split_legs")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("CASADI_PM_CODEGEN", "0")
        split_model = mujoco.MjModel.from_xml_path(str(casadi_pm.export_mjcf(split, tmp_path / "split.xml")))
    for name in split.mechanism.actuators:
        cyl, rod = split_model.geom(f"leg_{name}_cylinder"), split_model.geom(f"leg_{name}_rod")
        assert cyl.size[0] == 0.03 and abs(2 * cyl.size[1] - 0.7) < 1e-12  # capsule: radius, half length
        assert rod.size[0] == 0.015


def test_slides_carry_the_strokes(exported):
    problem, _, model, path = exported("hexapod")
    for k, name in enumerate(problem.mechanism.actuators):
        j, a = model.joint(name), model.actuator(name)
        assert model.jnt_type[j.id] == mujoco.mjtJoint.mjJNT_SLIDE and model.jnt_limited[j.id]
        assert np.array_equal(model.jnt_range[j.id], problem.constraints.stroke[k])
        assert np.array_equal(model.actuator_ctrlrange[a.id], problem.constraints.stroke[k])
        # UPS: a universal joint (two hinges) at the base
        assert model.joint(f"leg_{name}_u1").type == mujoco.mjtJoint.mjJNT_HINGE
    _, _, paper_model, paper_path = exported("paper")
    assert not paper_model.jnt_limited.any()  # the paper gives no stroke: unlimited, and the file says so
    assert "no constraints.stroke" in paper_path.read_text()
    assert ET.parse(path).getroot().tag == "mujoco"


def test_refuses_legs_that_are_not_lines_between_their_joints(tmp_path):
    data = yaml.safe_load(PAPER.read_text())
    data["assembly"]["starts"] = 60
    # leg 2 from the base frame's origin (the end of loop 1) instead of its U joint: a line whose
    # length is not its actuator
    data["legs"][1]["base"] = {"loop": 1, "after": "A_1_12"}
    problem = casadi_pm.load_problem(data, name="paper_example")
    with pytest.raises(ProblemError, match=r"cannot export to MuJoCo: the length of leg 2 \(between its joint"):
        casadi_pm.export_mjcf(problem, tmp_path / "x.xml")
    assert not (tmp_path / "x.xml").exists()
