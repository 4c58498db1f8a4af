"""``pm-optimize --export-urdf FILE.urdf``: the file written, the design it holds, the refusals."""

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import yaml

from casadi_pm.cli.optimize import main

ROOT = Path(__file__).resolve().parents[2]
HEXAPOD = ROOT / "problems" / "hexapod_workspace.yaml"


@pytest.fixture(autouse=True)
def _no_compiles(monkeypatch):
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")


def one_pose(tmp_path) -> Path:
    path = tmp_path / "hexapod_one.yaml"
    path.write_text(
        f"extends: {HEXAPOD}\nworkspace: null\nposes:\n  - {{point: [0.05, -0.03, 1.1], euler: [0.05, 0, 0]}}\n"
    )
    return path


def test_analyze_only_writes_the_initial_design(tmp_path, capsys):
    urdf = tmp_path / "models" / "design.urdf"
    args = [str(one_pose(tmp_path)), "--analyze-only", "-o", str(tmp_path / "out"), "--no-plots"]
    assert main([*args, "--export-urdf", str(urdf)]) == 0
    assert f"wrote URDF {urdf} (initial design" in capsys.readouterr().out
    r = json.loads((tmp_path / "out" / "result.json").read_text())
    mode = r["poses"][0]["initial"]["modes"][r["poses"][0]["initial"]["selected_mode"]]
    robot = ET.parse(urdf).getroot()
    assert robot.tag == "robot" and robot.get("name") == "hexapod_workspace"
    joints = {j.get("name"): j for j in robot.iter("joint")}
    # the prismatic joint k starts at offset_k on leg k's axis: offset + q = the analysed leg length
    for k, (name, q) in enumerate(mode["actuators"].items(), start=1):
        j = joints[name]
        assert j.get("type") == "prismatic" and j.find("parent").get("link") == f"leg{k}_cylinder"
        offset = float(j.find("origin").get("xyz").split()[2])
        b = np.array(mode["joint_centres"]["base"][k - 1])
        c = np.array(mode["joint_centres"]["platform"][k - 1])
        assert abs(offset + q - np.linalg.norm(c - b)) < 1e-12
    assert "initial design, pose 1" in urdf.read_text()


@pytest.mark.parametrize("name", ["planar_3rpr", "planar_3rrr", "delta", "prs3", "rus_hexapod"])
def test_family_templates_are_refused_before_any_work(tmp_path, capsys, name):
    """Every family template (the lower-mobility ones and the 6-dof 6-RUS) is refused with a
    one-line reason and exit 2 before the analysis: no result.json, no report, no URDF."""
    urdf = tmp_path / "paper.urdf"
    problem = ROOT / "problems" / f"{name}.yaml"
    code = main([str(problem), "--analyze-only", "-o", str(tmp_path / "out"), "--export-urdf", str(urdf)])
    assert code == 2
    err = capsys.readouterr().err
    errors = [line for line in err.splitlines() if line.startswith("pm-optimize:")]
    assert len(errors) == 1 and "Traceback" not in err
    assert f"--export-urdf: cannot export a model: {name} mechanism to URDF: its legs are " in errors[0]
    assert not urdf.exists() and not (tmp_path / "out" / "result.json").exists()
    assert not (tmp_path / "out" / "report.md").exists()


def test_a_lower_mobility_dh_problem_is_refused_before_any_work(tmp_path, capsys):
    """A lower-mobility mechanism written as DH loops (the 3-RPR template written out) is
    refused by its platform.dof."""
    from casadi_pm.spec import planar_3rpr

    data = planar_3rpr.expand(yaml.safe_load((ROOT / "problems" / "planar_3rpr.yaml").read_text()))
    problem = tmp_path / "dh_3rpr.yaml"
    problem.write_text(yaml.safe_dump(data))
    urdf = tmp_path / "m.urdf"
    code = main([str(problem), "--analyze-only", "-o", str(tmp_path / "out"), "--export-urdf", str(urdf)])
    assert code == 2
    err = capsys.readouterr().err
    assert "--export-urdf: cannot export a lower-mobility mechanism (platform.dof: X, Y, phi)" in err
    assert not urdf.exists() and not (tmp_path / "out" / "result.json").exists()


def test_a_file_casadi_pm_did_not_write_is_kept_unless_force(tmp_path, capsys):
    urdf = tmp_path / "mine.urdf"
    urdf.write_text("<robot name='mine'/>\n")
    args = [str(one_pose(tmp_path)), "--analyze-only", "-o", str(tmp_path / "out"), "--no-plots"]
    args += ["--export-urdf", str(urdf)]
    assert main(args) == 4
    err = capsys.readouterr().err
    assert "exists and was not written by casadi_pm" in err and "--force" in err
    assert urdf.read_text() == "<robot name='mine'/>\n"
    assert main([*args, "--force"]) == 0
    first = urdf.read_text()
    assert main(args) == 0  # ours now: replaced without --force
    assert urdf.read_text() == first


def test_not_with_a_search_or_a_pareto_front(tmp_path, capsys):
    base = [str(one_pose(tmp_path)), "-o", str(tmp_path / "out"), "--export-urdf", str(tmp_path / "x.urdf")]
    assert main([*base, "--starts", "2"]) == 2
    assert "--export-urdf: not available with a global search" in capsys.readouterr().err
    assert main([*base, "--pareto", "precision,workspace"]) == 2
    assert "--export-urdf" in capsys.readouterr().err
    assert not (tmp_path / "x.urdf").exists()


def test_an_actuator_named_like_a_link_of_the_export_exits_2(tmp_path, capsys):
    """Pinocchio finds a frame by its name: every name in the file is used once."""
    path = tmp_path / "clash.yaml"
    text = (ROOT / "problems" / "paper_example.yaml").read_text().replace("s_14", "leg1_rod")
    path.write_text(text.replace("starts: 300", "starts: 60"))
    urdf = tmp_path / "clash.urdf"
    args = [str(path), "--analyze-only", "-o", str(tmp_path / "out"), "--no-plots", "--export-urdf", str(urdf)]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "actuators: cannot export to URDF: the name 'leg1_rod' of an actuator is also a link" in err
    assert "Traceback" not in err and not urdf.exists()
