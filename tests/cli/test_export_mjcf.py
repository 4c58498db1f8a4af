"""``pm-optimize --export-mjcf FILE.xml``: the file written, the design it holds, the exit codes."""

import os
import stat
from pathlib import Path

import numpy as np
import pytest

from casadi_pm import read_result
from casadi_pm.cli.optimize import main
from extras import optional_module

mujoco = optional_module("mujoco")  # loading the written model: tests marked needs_mujoco

ROOT = Path(__file__).resolve().parents[2]
HEXAPOD = ROOT / "problems" / "hexapod_workspace.yaml"
PAPER = ROOT / "problems" / "paper_example.yaml"


@pytest.fixture(autouse=True)
def _no_compiles(monkeypatch):
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")


def two_poses(tmp_path) -> Path:
    path = tmp_path / "hexapod_two.yaml"
    path.write_text(
        f"extends: {HEXAPOD}\nworkspace: null\n"
        "poses:\n  - {point: [0.05, -0.03, 1.1], euler: [0.05, 0.02, -0.03]}\n"
        "  - {point: [-0.1, 0.08, 1.2], euler: [-0.1, 0.05, 0.04]}\n"
    )
    return path


def keyframe_ctrl(xml: Path) -> np.ndarray:
    model = mujoco.MjModel.from_xml_path(str(xml))
    return model.key("analysed").ctrl.copy()


@pytest.mark.needs_mujoco
def test_analyze_only_writes_the_initial_design(tmp_path, capsys):
    xml = tmp_path / "models" / "design.xml"
    code = main(
        [str(two_poses(tmp_path)), "--analyze-only", "-o", str(tmp_path / "out"), "--no-plots"]
        + ["--export-mjcf", str(xml)]
    )
    assert code == 0
    assert f"wrote MuJoCo model {xml} (initial design" in capsys.readouterr().out
    r = read_result(tmp_path / "out")
    q = list(r["poses"][0]["initial"]["modes"][r["poses"][0]["initial"]["selected_mode"]]["actuators"].values())
    assert np.abs(keyframe_ctrl(xml) - q).max() < 1e-15
    assert "initial design, pose 1" in xml.read_text()


@pytest.mark.needs_mujoco
def test_optimisation_writes_the_final_design(tmp_path, capsys):
    xml = tmp_path / "design.xml"
    code = main(
        [str(two_poses(tmp_path)), "-o", str(tmp_path / "out"), "--quiet", "--no-plots", "--max-iter", "3"]
        + ["--export-mjcf", str(xml)]
    )
    assert code in (0, 1)  # three iterations: converged or not, the final design is analysed and exported
    assert "(final design" in capsys.readouterr().out
    r = read_result(tmp_path / "out")
    final = r["poses"][0]["final"]
    q = list(final["modes"][final["selected_mode"]]["actuators"].values())
    initial = r["poses"][0]["initial"]
    assert np.abs(keyframe_ctrl(xml) - q).max() < 1e-15
    assert np.abs(np.subtract(q, list(initial["modes"][initial["selected_mode"]]["actuators"].values()))).max() > 0
    assert "final design, pose 1" in xml.read_text()


def test_unwritable_file_exits_4_before_any_work(tmp_path, capsys):
    (tmp_path / "taken").mkdir()
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    for target in (tmp_path / "taken", blocker / "design.xml"):
        code = main([str(PAPER), "--analyze-only", "-o", str(tmp_path / "out"), "--export-mjcf", str(target)])
        assert code == 4
        err = capsys.readouterr().err
        assert "cannot write" in err and "Traceback" not in err
        assert not (tmp_path / "out" / "result.json").exists()  # refused before the analysis


def test_mechanism_that_cannot_be_exported_exits_2(tmp_path, capsys):
    path = tmp_path / "odd.yaml"
    # leg 2 drawn from the base frame's origin: its length is not its actuator
    text = PAPER.read_text().replace("{base: {loop: 1, after: A_1_10}", "{base: {loop: 1, after: A_1_12}")
    path.write_text(text.replace("starts: 300", "starts: 60"))
    xml = tmp_path / "odd.xml"
    assert (
        main([str(path), "--analyze-only", "-o", str(tmp_path / "out"), "--no-plots", "--export-mjcf", str(xml)]) == 2
    )
    err = capsys.readouterr().err
    assert "cannot export to MuJoCo" in err and "Traceback" not in err
    assert not xml.exists()


def test_a_file_casadi_pm_did_not_write_is_kept_unless_force(tmp_path, capsys):
    """A user's file is never replaced by surprise (as --export-c treats a user's folder);
    a model written by casadi_pm is replaced; --force replaces anything."""
    xml = tmp_path / "mine.xml"
    xml.write_text("<my>notes</my>\n")
    args = [str(PAPER), "--analyze-only", "-o", str(tmp_path / "out"), "--no-plots", "--export-mjcf", str(xml)]
    assert main(args) == 4
    err = capsys.readouterr().err
    assert "exists and was not written by casadi_pm" in err and "--force" in err and "Traceback" not in err
    assert xml.read_text() == "<my>notes</my>\n" and not (tmp_path / "out" / "result.json").exists()
    assert main([*args, "--force"]) == 0
    first = xml.read_text()
    assert first.startswith("<mujoco model=")
    assert main(args) == 0  # ours now: replaced without --force
    assert xml.read_text() == first


@pytest.mark.parametrize("target, code, says", [("", 2, "expected a file path"), ("a-file/x.xml", 4, "is a file")])
def test_bad_mjcf_targets(tmp_path, capsys, target, code, says):
    (tmp_path / "a-file").write_text("x")
    path = str(tmp_path / target) if target else ""
    assert main([str(PAPER), "--analyze-only", "-o", str(tmp_path / "out"), "--export-mjcf", path]) == code
    err = capsys.readouterr().err
    assert says in err and "Traceback" not in err


@pytest.mark.parametrize("kind", ["fifo", "link_to_device", "link_to_file", "dangling_link"])
def test_a_path_that_is_not_a_regular_file_is_refused_even_with_force(tmp_path, capsys, kind):
    """Issue 20: ``--export-mjcf /dev/null --force`` as root replaced the device node with a
    regular file (the write renames a temp file over the path).  Only a regular file or a new
    path is written; checked here on a fifo and links in a tmp folder, /dev untouched."""
    target = tmp_path / "model.xml"
    (tmp_path / "notes.xml").write_text("<my>notes</my>\n")
    if kind == "fifo":
        os.mkfifo(target)
    else:
        os.symlink({"link_to_device": "/dev/null", "link_to_file": tmp_path / "notes.xml"}.get(kind, "gone"), target)
    args = [str(PAPER), "--analyze-only", "-o", str(tmp_path / "out"), "--no-plots", "--export-mjcf", str(target)]
    assert main([*args, "--force"]) == 4
    err = capsys.readouterr().err
    assert "not a regular file" in err and "Traceback" not in err
    assert ("a named pipe (fifo)" if kind == "fifo" else "a symbolic link") in err
    assert stat.S_ISFIFO(os.lstat(target).st_mode) if kind == "fifo" else target.is_symlink()
    assert (tmp_path / "notes.xml").read_text() == "<my>notes</my>\n"
    assert not (tmp_path / "out" / "result.json").exists()  # refused before the analysis


def test_special_kind_names_devices_without_touching_them():
    from casadi_pm.atomic import special_kind

    assert special_kind("/dev/null") == "a character device"  # only lstat: nothing is written to /dev
    assert special_kind(ROOT / "README.md") is None and special_kind(ROOT / "no-such-file") is None


def test_the_api_refuses_a_path_that_became_special_during_the_analysis(tmp_path, monkeypatch):
    """The CLI checks before the analysis; the write checks again (the path may change meanwhile)."""
    import casadi_pm
    from casadi_pm.errors import OutputError
    from casadi_pm.exports import mjcf

    problem = casadi_pm.load_problem(PAPER)
    result = casadi_pm.analyze(problem)
    target = tmp_path / "model.xml"
    os.mkfifo(target)
    with pytest.raises(OutputError, match="it is a named pipe"):
        mjcf.write_mjcf(target, problem, _functions(problem), result)
    assert stat.S_ISFIFO(os.lstat(target).st_mode)


def _functions(problem):
    from casadi_pm.model import ModelFunctions, build_model

    return ModelFunctions(build_model(problem))


@pytest.mark.parametrize("bad", ["x", 3, {"poses": []}])
def test_export_mjcf_refuses_a_result_that_is_not_a_result(tmp_path, bad):
    """Issue 20: ``export_mjcf(result="x")`` raised AttributeError."""
    import casadi_pm
    from casadi_pm.errors import ProblemError

    problem = casadi_pm.load_problem(PAPER)
    with pytest.raises(ProblemError, match=r"result: expected a casadi_pm Result \(from analyze or optimize\)"):
        casadi_pm.export_mjcf(problem, tmp_path / "x.xml", result=bad)
    assert not (tmp_path / "x.xml").exists()


def test_export_mjcf_refuses_the_result_of_another_problem(tmp_path):
    import casadi_pm
    from casadi_pm.errors import ProblemError

    problem = casadi_pm.load_problem(PAPER)
    other = casadi_pm.analyze(casadi_pm.load_problem(ROOT / "tests" / "tiny_valid.yaml"))
    with pytest.raises(ProblemError, match="is the result of problem"):
        casadi_pm.export_mjcf(problem, tmp_path / "x.xml", result=other)
