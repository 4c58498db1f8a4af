"""The 6-RUS (model: rus_hexapod) and the MJCF export from the command line: after the
analysis the model is written joint by joint (casadi_pm/exports/mjcf_loops.py): the six
crank hinges are the actuators (their ``ref`` the analysed crank angles, radians), five
welds close the five loops, and the report is written.  MuJoCo's own check of the model
(that it settles at our kinematics) is tests/oracles/test_mjcf_loops.py."""

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from casadi_pm.cli.optimize import main

ROOT = Path(__file__).resolve().parents[2]
Q_DEG = [1.15, -3.54, -2.51, 1.09, 5.94, 4.63]


@pytest.fixture(autouse=True)
def _no_compiles(monkeypatch):
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")


def test_the_cranks_are_exported_as_hinges_and_the_loops_as_welds(tmp_path, capsys):
    problem = tmp_path / "rus_one.yaml"
    problem.write_text(f"extends: {ROOT / 'problems' / 'rus_hexapod.yaml'}\nposes:\n  - q: {Q_DEG}\n")
    out, model = tmp_path / "out", tmp_path / "m.xml"
    code = main([str(problem), "--analyze-only", "-o", str(out), "--no-plots", "--quiet", "--export-mjcf", str(model)])
    err = capsys.readouterr().err
    assert code == 0 and "Traceback" not in err, err
    root = ET.parse(model).getroot()
    joints = {j.get("name"): j for j in root.iter("joint")}
    for k, q in enumerate(Q_DEG, start=1):
        crank = joints[f"q_{k}"]
        assert crank.get("type") == "hinge" and abs(float(crank.get("ref")) - math.radians(q)) < 1e-12
    assert len(root.findall("equality/weld")) == 5
    assert [a.get("joint") for a in root.findall("actuator/position")] == [f"q_{k}" for k in range(1, 7)]
    assert "Pose 1: q = (1.15, -3.54, -2.51, 1.09, 5.94, 4.63) deg" in (out / "report.md").read_text()  # as written
