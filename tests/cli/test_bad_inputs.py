"""Every malformed problem file gives its exact message and exit code 2 (no traceback)."""

from pathlib import Path

import pytest

from casadi_pm.cli.optimize import main

BAD = Path(__file__).resolve().parents[1] / "bad_inputs"
ALLOWED_TOP = (
    "accuracy, actuators, assembly, constraints, description, design, joints, legs, load, loops, "
    "matrices, model, name, objective, parameters, payload, platform, poses, search, solver, stiffness, tolerances, "
    "units, workspace"
)

CASES = {
    "unknown_top_key": f"pose: unknown key; allowed here: {ALLOWED_TOP}",
    "unknown_matrix_key": "matrices.A5.d: unknown key; allowed here: a, alpha, s, theta",
    "undefined_name": "matrices.A6.alpha: '-pi/4 + beta' uses undefined name 'beta'",
    "forbidden_call": "matrices.A7.alpha: in \"__import__('os').system('true')\": only one-argument calls of "
    "cos, sin, sqrt, tan are allowed",
    "joint_in_no_loop": "joints[6]: joint variable 't8' appears in no matrix of any loop",
    "undefined_matrix": "loops[0][6]: undefined matrix 'A8'; declare it under matrices",
    "initial_outside_bounds": "design.d1.initial: initial value 2.0 is outside [0.1, 1.0]",
    "wrong_q_length": "poses[0].q: expected a list of 1 numbers, found list [1.5, 2.0]",
    "joint_in_alpha": "matrices.A5.alpha: joint variable 't5' may appear only in theta or s, not in alpha",
    "yaml_syntax": "<top level>: invalid YAML at line 2, column 26: mapping values are not allowed here",
    "missing_required": "legs: required key is missing",
    "bad_identifier": "joints[5]: expected an identifier (letters, digits, _; not starting with a digit; at most 64 "
    "characters), found '7t'",
    "problem_name_not_identifier": "name: expected an identifier (letters, digits, _; not starting with a digit; "
    "at most 64 characters), found 'my-robot'",
    "c_keyword_name": "joints[5]: 'double' is a C keyword or reserved prefix and could not appear in generated C; "
    "rename it",
    "loop_out_of_range": "platform.frame.loop: expected a loop number 1..1, found 2",
    "bad_expression": "design.d1.initial: cannot parse expression '0.3 +': invalid syntax",
    "duplicate_name": "actuators: 't1' is already declared in joints; every name must be declared once",
    "hexapod_legs_and_layout": "hexapod: give exactly one of legs (six explicit legs) or layout (semi_regular)",
    "workspace_needs_hexapod": "workspace: a workspace of platform poses needs model: hexapod or a family of "
    "rus_hexapod, delta, planar_3rpr, planar_3rrr, prs3",
    "hexapod_offsets_length": "hexapod.offsets: expected a list of 6 numbers, found list [0.01, 0.02, 0.0]",
    "joint_cone_angle": "constraints.joint_cones.base.max_angle_deg: expected a cone half-angle in (0, 180) degrees, "
    "found 200",
    "huge_angle_parameter": "matrices.A1.theta: 't1 + u' is 1e+300 with u = 1e+300 (parameters.u), out of any "
    "meaningful range for an angle (rad); every length of the geometry must be at most 1e+09 and every angle at "
    "most 1000 rad in magnitude (expressions at the initial design and at each design bound, joint variables at 0)",
    "stiffness_e_area_dh": "stiffness.leg: E and area give k = E A / L with L the leg length, which is the actuator "
    "value of a hexapod leg (model: hexapod); a dh_loops actuator is not known to be a leg length (revolute, or not "
    "the whole leg): give k (N/m) per leg",
    "payload_inertia_asymmetric": "payload.inertia[1][0]: the inertia matrix must be symmetric: 0.2 != 0.1",
    "compliance_without_stiffness": "objective.kind: a deflection needs the legs' stiffness: add stiffness: "
    "{leg: {k: N/m}}",
    "dynamic_force_untimed": "objective.kind: dynamic_force minimises the leg forces along a timed trajectory: "
    "give workspace.trajectory with duration",
    "rus_hexapod_missing_rod": "rus_hexapod.rod: required key is missing",
    "prs3_missing_rod": "prs3.rod: required key is missing",
    "delta_stroke_in_degrees": "constraints.stroke[0][0]: crank angle -30 rad is beyond 2 pi (6.2832); it looks "
    "like degrees: write it in radians (-0.523599)",
    "delta_joint_cones": "constraints.joint_cones: not available for model: delta: the joint cones would be "
    "measured on the motor-to-platform line of each arm, which is no body (the rods hang from the elbows), and the "
    "Delta's passive joints are hinges",
    "planar_3rrr_short_base": "planar_3rrr.base: expected a list of 3 points [x, y], found [[0, 0], [1, 0]]",
    "rank_deficient": "joints: the closure is rank-deficient: generic rank 5 for 6 unknowns; "
    "joints t7, t5, t3 cannot be determined independently",
}


def test_every_file_has_a_case():
    assert sorted(p.stem for p in BAD.glob("*.yaml")) == sorted(CASES)


@pytest.mark.parametrize("name", sorted(CASES))
def test_bad_input(name, tmp_path, capsys):
    path = BAD / f"{name}.yaml"
    code = main([str(path), "--analyze-only", "-o", str(tmp_path)])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert err == f"pm-optimize: error in problem file: {path}: {CASES[name]}"
    assert "Traceback" not in err
    assert not (tmp_path / "result.json").exists()


def test_missing_file(tmp_path, capsys):
    assert main([str(tmp_path / "nope.yaml"), "--analyze-only"]) == 2
    assert "cannot read problem file" in capsys.readouterr().err
