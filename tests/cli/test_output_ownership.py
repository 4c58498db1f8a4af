"""Issue 20: only files casadi_pm wrote are replaced in an output folder (README, "The
files of a run are one set"): the user's own report.md is refused before any work (exit 4,
the files named, --force to replace them), a symlinked folder is resolved and its
target's files get the same rule, and search.md / search.png belong to the run's set.

Every run here is on CasADi's virtual machine (``CASADI_PM_CODEGEN=0``): nothing compiles.
"""

import importlib
import json
import os
from pathlib import Path

import pytest

import casadi_pm
from casadi_pm import api
from casadi_pm.cli.optimize import main
from casadi_pm.errors import OutputError
from casadi_pm.output.outputs import MANIFEST

TINY = Path(__file__).resolve().parents[1] / "tiny_valid.yaml"
USERS = {"report.md": "my own report\n", "result.json": '{"mine": true}\n', "notes.txt": "keep\n"}


@pytest.fixture(autouse=True)
def no_compiler(monkeypatch):
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")


@pytest.fixture
def tiny(tmp_path):
    path = tmp_path / "tiny.yaml"
    path.write_text(f"extends: {TINY}\nassembly: {{starts: 20}}\n")
    return path


def users_folder(folder: Path) -> Path:
    folder.mkdir()
    for name, text in USERS.items():
        (folder / name).write_text(text)
    return folder


def untouched(folder: Path) -> bool:
    return {n: (folder / n).read_text() for n in USERS} == USERS and not (folder / MANIFEST).exists()


def no_work(monkeypatch):
    monkeypatch.setattr(api, "Analyzer", lambda *a, **k: pytest.fail("the analysis started before the check"))


def the_error(err: str) -> str:
    lines = [line for line in err.strip().splitlines() if line.startswith("pm-optimize:")]
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def test_the_users_own_report_and_result_are_refused_before_any_work(tmp_path, tiny, capsys, monkeypatch):
    out = users_folder(tmp_path / "mine")
    no_work(monkeypatch)
    assert main([str(tiny), "--analyze-only", "--no-plots", "-o", str(out)]) == 4
    line = the_error(capsys.readouterr().err)
    assert f"refusing to write the outputs into {str(out)!r}: it holds report.md, result.json," in line
    assert "notes.txt" not in line and "choose another output folder" in line and "--force" in line
    assert untouched(out)
    monkeypatch.undo()
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")
    assert main([str(tiny), "--analyze-only", "--no-plots", "-o", str(out), "--force"]) == 0  # asked for
    assert json.loads((out / "result.json").read_text())["problem"] == "tiny"
    assert (out / "notes.txt").read_text() == "keep\n"  # a file of another name is never touched
    assert json.loads((out / MANIFEST).read_text())["kinds"]["results"] == ["poses.npz", "report.md", "result.json"]
    assert main([str(tiny), "--analyze-only", "--no-plots", "-o", str(out)]) == 0  # ours now: no --force


def test_an_optimisation_with_plots_is_refused_for_a_users_figure(tmp_path, tiny, capsys, monkeypatch):
    out = tmp_path / "figs"
    out.mkdir()
    (out / "history.png").write_bytes(b"my own plot")
    no_work(monkeypatch)
    assert main([str(tiny), "--max-iter", "0", "-o", str(out)]) == 4
    assert "it holds history.png, which casadi_pm did not write" in the_error(capsys.readouterr().err)
    assert (out / "history.png").read_bytes() == b"my own plot"


def test_the_api_raises_for_the_users_files_unless_forced(tmp_path, tiny, monkeypatch):
    out = users_folder(tmp_path / "mine")
    no_work(monkeypatch)
    for call in (casadi_pm.analyze, casadi_pm.optimize):
        with pytest.raises(OutputError, match=r"it holds report\.md, result\.json.*force=True"):
            call(tiny, outdir=out, plots=False)
    assert untouched(out)
    monkeypatch.undo()
    casadi_pm.analyze(tiny, outdir=out, plots=False, force=True)
    assert (out / "report.md").read_text() != USERS["report.md"]


def test_a_symlinked_output_folder_is_resolved_and_its_targets_files_kept(tmp_path, tiny, capsys, monkeypatch):
    real = users_folder(tmp_path / "real")
    link = tmp_path / "link"
    link.symlink_to(real)
    no_work(monkeypatch)
    assert main([str(tiny), "--analyze-only", "--no-plots", "-o", str(link)]) == 4
    line = the_error(capsys.readouterr().err)
    assert f"refusing to write the outputs into {str(link)!r} (a link to {str(real)!r}): it holds report.md" in line
    assert untouched(real) and link.is_symlink()
    monkeypatch.undo()
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")
    for name in ("report.md", "result.json"):
        (real / name).unlink()
    assert main([str(tiny), "--analyze-only", "--no-plots", "-o", str(link)]) == 0
    assert link.is_symlink() and os.readlink(link) == str(real)
    assert (real / "result.json").exists() and (real / "notes.txt").read_text() == "keep\n"


def test_search_files_are_part_of_the_set(tmp_path, tiny):
    """They used to be written beside the set: a later plain run left the old search.md
    next to the new result.json.  Now the manifest lists them and that run removes them."""
    out = tmp_path / "out"
    api.search(tiny, starts=1, workers=1, max_iter=0, outdir=out, plots=False)
    listed = json.loads((out / MANIFEST).read_text())["kinds"]["results"]
    assert listed == ["poses.npz", "report.md", "result.json", "search.md"]
    assert "Global design search" in (out / "search.md").read_text()
    (out / "notes.txt").write_text("keep")  # a user's file: the set is moved file by file
    casadi_pm.analyze(tiny, outdir=out, plots=False)
    names = [MANIFEST, "notes.txt", "poses.npz", "report.md", "result.json"]
    assert sorted(p.name for p in out.iterdir()) == sorted(names)
    assert "search" not in json.loads((out / "result.json").read_text())


def test_search_files_of_the_user_are_refused_before_the_search(tmp_path, tiny, monkeypatch):
    out = tmp_path / "out"
    out.mkdir()
    (out / "search.md").write_text("my notes on searching")
    monkeypatch.setattr(importlib.import_module("casadi_pm.search"), "search", lambda *a, **k: pytest.fail("searched"))
    with pytest.raises(OutputError, match=r"it holds search\.md, which casadi_pm did not write"):
        api.search(tiny, starts=1, workers=1, max_iter=0, outdir=out, plots=False)
    assert (out / "search.md").read_text() == "my notes on searching"
