"""Issue 20, huge numbers: the magnitude rule of casadi_pm/spec/magnitudes.py (lengths at
most 1e9, angles at most 1e3 rad, expressions at the initial design and at each design
bound; a tolerance at most the machine's size, or pi rad for an angle), joint cone axes of
any scale, and the Monte Carlo's sample count and lost machines."""

import json
import math
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml

import casadi_pm
from casadi_pm.cli.optimize import main
from casadi_pm.errors import ProblemError
from support import semi_regular_hexapod

ROOT = Path(__file__).resolve().parents[2]
TINY = ROOT / "tests" / "tiny_valid.yaml"
PAPER = ROOT / "problems" / "paper_example.yaml"
# the tiny DH problem's lengths, read off tests/tiny_valid.yaml: s of A1, A3, A6, a of A2
# (d1 = 0.3), A5, A7, and the actuator s of A4 at its pose q1 = 1.5
TINY_SIZE = 1 + 0.3 + 0.2 + 1.5 + 0.2 + 0.4 + 0.5
OUT_OF_RANGE = "out of any meaningful range for"


@pytest.fixture(autouse=True)
def no_compiler(monkeypatch):
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")


def tiny(**sections):
    data = yaml.safe_load(TINY.read_text())
    data["assembly"] = {"starts": 20}
    data.update(sections)
    return data


def refused(data, match):
    with pytest.raises(ProblemError, match=match) as info:
        casadi_pm.load_problem(data)
    return str(info.value)


# ----------------------------------------------------------------------------- lengths and angles


def test_huge_platform_point_exits_2_before_any_numerics(tmp_path, capsys):
    """It exited 3 after NumPy's 'overflow encountered in matmul' RuntimeWarnings."""
    path = tmp_path / "p.yaml"
    path.write_text(f"extends: {TINY}\nplatform: {{frame: {{loop: 1, after: A4}}, point: [0, 0, 1e300]}}\n")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        code = main([str(path), "--analyze-only", "-o", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2, err
    assert f"{path}: platform.point[2]: 1e+300 is {OUT_OF_RANGE} a length; every length" in err
    assert "at most 1e+09" in err and "at most 1000 rad" in err
    assert not [w for w in caught if issubclass(w.category, RuntimeWarning)]
    assert not (tmp_path / "out").exists()


def test_huge_angle_parameter_of_the_paper_example_is_refused_at_load():
    """u_2 (an angle added to theta_11 in A_21) at 1e300 used to end in 'no assembly mode found'."""
    data = yaml.safe_load(PAPER.read_text())
    data["parameters"]["u_2"] = 1e300
    text = refused(data, r"matrices\.A_21\.theta: 'theta_11 \+ u_2' is 1e\+300 with u_2 = 1e\+300 \(parameters\.u_2\)")
    assert f"{OUT_OF_RANGE} an angle (rad)" in text


@pytest.mark.parametrize(
    "edit, match",
    [
        (lambda d: d["design"]["d1"].update(upper=1e300), r"design\.d1\.upper: 1e\+300 is out of .* a length"),
        (
            lambda d: (d["design"]["d1"].update(upper=1e5), d["matrices"]["A2"].update(a="1e5*d1")),
            r"matrices\.A2\.a: '1e5\*d1' is 1e\+10 with d1 = 1e\+05 at design\.d1\.upper = 100000, out",
        ),
        (
            lambda d: d["matrices"]["A3"].update(alpha="d1*1e4"),
            r"matrices\.A3\.alpha: 'd1\*1e4' is 3e\+03 with d1 = 0\.3, out",
        ),
        (lambda d: d["matrices"]["A1"].update(theta="t1 + 2e3"), r"matrices\.A1\.theta: 't1 \+ 2e3' is 2e\+03, out of"),
        (lambda d: d["matrices"]["A6"].update(s=1.5e9), r"matrices\.A6\.s: '1500000000\.0' is 1\.5e\+09, out of"),
        (lambda d: d.update(poses=[{"q": [1e300]}]), r"poses\[0\]\.q\[0\]: 1e\+300 is out of .* a length"),
        (lambda d: d.update(assembly={"platform_point": [0, 2e9, 0]}), r"assembly\.platform_point\[1\]: 2e\+09 is"),
    ],
    ids=["design-bound", "length-at-bound", "angle-at-initial", "theta-constant", "s-constant", "pose-q", "assembly"],
)
def test_dh_values_out_of_range_name_their_key(edit, match):
    data = tiny()
    edit(data)
    assert "every length of the geometry must be at most 1e+09" in refused(data, match)


def test_the_limits_themselves_are_accepted():
    data = tiny(platform={"frame": {"loop": 1, "after": "A4"}, "point": [1e9, -1e9, 0]})
    data["matrices"]["A3"]["alpha"] = 1e3
    casadi_pm.load_problem(data)
    data["matrices"]["A1"]["theta"] = "0.1 + 0*1/t1"  # undefined at t1 = 0, a configuration value: not checked
    casadi_pm.load_problem(data)
    data["matrices"]["A3"]["alpha"] = 1.000001e3
    refused(data, r"matrices\.A3\.alpha: '1000\.001' is 1e\+03, out of .* an angle")


@pytest.mark.parametrize(
    "sections, match",
    [
        ({"poses": [{"point": [0, 0, 1e300]}]}, r"poses\[0\]\.point\[2\]: 1e\+300 is out of .* a length"),
        ({"poses": [{"point": [0, 0, 1], "euler": [0, 5e3, 0]}]}, r"poses\[0\]\.euler\[1\]: 5e\+03 is .* an angle"),
        (
            {"workspace": {"grid": {"x": [0, 1e300, 2], "y": [0, 0, 1], "z": [1, 1, 1]}}},
            r"workspace\.grid\.x\[1\]: 1e\+300 is out of",
        ),
        (
            {"workspace": {"grid": {"x": [0, 0, 1], "y": [0, 0, 1], "z": [1, 1, 1]}, "orientations": [[0, 0, -1e4]]}},
            r"workspace\.orientations\[0\]\[2\]: -1e\+04 is out of .* an angle",
        ),
        (
            {"workspace": {"trajectory": {"points": [[0, 0, 1], [0, 0, 1e12]], "samples": 2}}},
            r"workspace\.trajectory\.points\[1\]\[2\]: 1e\+12 is",
        ),
    ],
    ids=["point", "euler", "grid", "orientations", "trajectory"],
)
def test_hexapod_poses_out_of_range_name_their_key(sections, match):
    poses = [] if "workspace" in sections else [{"point": [0, 0, 1.2]}]
    refused(semi_regular_hexapod(**{"poses": poses, **sections}), match)


@pytest.mark.parametrize(
    "layout_key, value, match",
    [
        ("base_radius", "1e300", r"hexapod\.layout\.base_radius: '1e300' is 1e\+300, out of .* a length"),
        ("platform_spacing", "r*1e4", r"hexapod\.layout\.platform_spacing: 'r\*1e4' is 5e\+03 with r = 0\.5, out"),
    ],
)
def test_hexapod_layout_out_of_range(layout_key, value, match):
    data = semi_regular_hexapod(poses=[{"point": [0, 0, 1.2]}])
    data["hexapod"]["layout"][layout_key] = value
    refused(data, match)


def test_hexapod_offsets_and_leg_coordinates_out_of_range():
    data = semi_regular_hexapod(poses=[{"point": [0, 0, 1.2]}])
    data["hexapod"]["offsets"] = [0, 0, 0, 1e300, 0, 0]
    refused(data, r"hexapod\.offsets\[3\]: 1e\+300 is out of .* a length")
    angles = [math.radians(60 * k) for k in range(6)]
    legs = [
        {"base": [math.cos(a), math.sin(a), 0], "platform": [0.5 * math.cos(a), 0.5 * math.sin(a), 0]} for a in angles
    ]
    legs[4]["platform"][1] = "r*4e9"
    data = semi_regular_hexapod(poses=[{"point": [0, 0, 1.2]}])
    data["hexapod"] = {"legs": legs}
    refused(data, r"hexapod\.legs\[4\]\.platform\[1\]: 'r\*4e9' is 2e\+09 with r = 0\.5, out of .* a length")


# ----------------------------------------------------------------------------- tolerances


def test_tolerance_beyond_the_machine_exits_2(tmp_path, capsys):
    """1e300 used to exit 70 (an internal error) inside the Monte Carlo."""
    path = tmp_path / "p.yaml"
    path.write_text(f"extends: {TINY}\nassembly: {{starts: 20}}\ntolerances: {{classes: {{dh_s: 1e300}}}}\n")
    code = main([str(path), "--analyze-only", "-o", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2, err
    assert f"tolerances.classes.dh_s: a tolerance of 1e+300 is beyond the machine's size ({TINY_SIZE:.3g}" in err


def test_tolerance_limits_are_the_machine_size_and_half_a_turn():
    near = {"monte_carlo": False}
    casadi_pm.load_problem(tiny(tolerances={"classes": {"dh_a": TINY_SIZE * 0.999}, **near}))
    refused(tiny(tolerances={"classes": {"dh_a": TINY_SIZE * 1.001}, **near}), r"tolerances\.classes\.dh_a: .* beyond")
    refused(
        tiny(tolerances={"parameters": {"A4.s": TINY_SIZE * 1.001}, **near}),
        r"tolerances\.parameters\.A4\.s: .* beyond",
    )
    casadi_pm.load_problem(tiny(tolerances={"classes": {"dh_alpha": 3.14}, **near}))
    refused(
        tiny(tolerances={"classes": {"dh_alpha": 3.15}, **near}), r"dh_alpha: a tolerance of 3\.15 rad is beyond half"
    )
    # the hexapod: base radius 1 (the farthest joint centre) plus the platform at 1.2
    hexapod = semi_regular_hexapod(poses=[{"point": [0, 0, 1.2]}])
    casadi_pm.load_problem({**hexapod, "tolerances": {"classes": {"joint_centres": 2.19}, **near}})
    refused({**hexapod, "tolerances": {"classes": {"joint_centres": 2.21}, **near}}, r"machine's size \(2\.2: ")


@pytest.mark.parametrize("samples, ok", [(1, False), (2, True), (0, True)])
def test_monte_carlo_needs_two_samples(samples, ok):
    """One sample gave std nan (ddof=1)."""
    data = tiny(tolerances={"classes": {"dh_s": 1e-4}, "monte_carlo": {"samples": samples}})
    if ok:
        assert casadi_pm.load_problem(data).tolerances.monte_carlo.samples == samples
    else:
        refused(
            data, r"tolerances\.monte_carlo\.samples: expected 0 \(no Monte Carlo\) or 2\.\.1000000 samples, found 1"
        )


def test_a_monte_carlo_that_lost_most_machines_says_so(tmp_path):
    """DH alpha tolerances of 1 rad: most perturbed machines do not assemble near the nominal
    configuration.  It still said 'trust the Monte Carlo figures'."""
    data = tiny(tolerances={"classes": {"dh_alpha": 1.0}, "monte_carlo": {"samples": 100, "seed": 0}})
    result = casadi_pm.analyze(data, outdir=tmp_path)
    mc = result.precision["initial"].monte_carlo[0]
    drawn = mc.samples + mc.failed
    assert drawn == 100 and mc.failed > 0.1 * drawn  # the premise: more than 10 % lost
    lines = result.diagnostics.precision_warnings
    lost = f"{mc.failed} of 100 Monte Carlo machines ({100 * mc.failed / 100:.3g} %, more than 10 %)"
    assert any(lost in line and f"over the {mc.samples} that did only" in line for line in lines), lines
    assert not any("trust the Monte Carlo" in line for line in lines), lines
    js = json.loads((tmp_path / "result.json").read_text())
    assert any(lost in line for line in js["diagnostics"]["precision_warnings"])
    report = (tmp_path / "report.md").read_text()
    assert (
        f"100 seeded samples (seed 0) of the exact kinematics, {mc.failed} did not assemble (more than 10 %" in report
    )
    assert f"every figure below is over the {mc.samples} machines that assembled only" in report


# ----------------------------------------------------------------------------- joint cone axes


@pytest.mark.parametrize("axis", [[1e200, 0, 0], [1e-200, 0, 0], [3e200, -4e200, 0], [1e308, 1e308, 1e308], [2, 0, 0]])
def test_cone_axis_of_any_scale_is_the_same_direction(axis):
    """[1e200, 0, 0] was stored as [0, 0, 0] (its squared norm overflows): no angle, no violation."""

    def cone_axis(a):
        data = semi_regular_hexapod(
            poses=[{"point": [0, 0, 1.2]}], constraints={"joint_cones": {"base": {"max_angle_deg": 40, "axis": a}}}
        )
        return np.array(casadi_pm.load_problem(data).constraints.joint_cones[0].axis)

    unit = [v / max(map(abs, axis)) for v in axis]  # exact scaling first, then NumPy's norm
    want = np.array(unit) / np.linalg.norm(unit)
    got = cone_axis(axis)
    assert np.allclose(got, want, rtol=0, atol=1e-15) and math.isclose(np.linalg.norm(got), 1.0, rel_tol=1e-15)


def test_zero_cone_axis_is_refused():
    data = semi_regular_hexapod(
        poses=[{"point": [0, 0, 1.2]}], constraints={"joint_cones": {"base": {"max_angle_deg": 40, "axis": [0, 0, 0]}}}
    )
    refused(data, r"constraints\.joint_cones\.base\.axis: expected a non-zero direction")
