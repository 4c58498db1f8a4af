"""``pm-optimize --export-urdf FILE.urdf``: the file written, the design it holds, the refusals."""

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import yaml

from casadi_pm import read_result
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
    r = read_result(tmp_path / "out")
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


def test_a_family_is_exported_joint_by_joint(tmp_path, capsys):
    """A family template (here the planar 3-RRR at one pose) is written one link per DH
    matrix with its loop closures (tests/oracles/test_urdf_loops.py loads them back)."""
    problem = tmp_path / "rrr_one.yaml"
    problem.write_text(f"extends: {ROOT / 'problems' / 'planar_3rrr.yaml'}\nposes:\n  - q: [-41.14, 78.86, -161.14]\n")
    urdf = tmp_path / "rrr.urdf"
    code = main([str(problem), "--analyze-only", "-o", str(tmp_path / "out"), "--no-plots", "--export-urdf", str(urdf)])
    assert code == 0, capsys.readouterr().err
    robot = ET.parse(urdf).getroot()
    closures = [e for e in robot if e.tag.endswith("loop_closure")]
    assert [(e.get("frame1"), e.get("frame2")) for e in closures] == [
        ("loop1_frame1", "loop1_frame2"),
        ("loop2_frame1", "loop2_frame2"),
    ]
    joints = {j.get("name"): j.get("type") for j in robot.iter("joint")}
    assert all(joints[n] == "continuous" for n in ("q_1", "q_2", "q_3", "e_1", "p_3"))


def test_a_field_that_is_not_a_joint_value_is_refused_before_any_work(tmp_path, capsys):
    """A DH field holding twice a joint variable has no URDF joint value: refused, exit 2,
    before the analysis (no result.json)."""
    from casadi_pm.spec import planar_3rpr

    data = planar_3rpr.expand(yaml.safe_load((ROOT / "problems" / "planar_3rpr.yaml").read_text()))
    data["matrices"]["M_1_A"]["theta"] = "2*theta_A1"
    problem = tmp_path / "dh_3rpr.yaml"
    problem.write_text(yaml.safe_dump(data))
    urdf = tmp_path / "m.urdf"
    code = main([str(problem), "--analyze-only", "-o", str(tmp_path / "out"), "--export-urdf", str(urdf)])
    assert code == 2
    err = capsys.readouterr().err
    assert "matrices.M_1_A.theta: cannot export to URDF: the joint variable enters with the factor 2, not +-1" in err
    assert "Traceback" not in err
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
