"""Issue 8, in-process: a hostile environment and hostile values give the documented exit
code and one clear line on stderr, never a traceback; the Python API raises the project's
named exceptions with the same messages; the output folder never holds a mix of two runs
and nothing of the user's is deleted or overwritten unasked.

Every run here is on CasADi's virtual machine (``CASADI_PM_CODEGEN=0``): nothing compiles.
"""

import errno
import json
import os
import re
import stat
import time
from pathlib import Path

import pytest
import yaml

import casadi_pm
from casadi_pm import api, result_set
from casadi_pm.cli.optimize import main
from casadi_pm.errors import OutputError, PMError, ProblemError
from casadi_pm.output.outputs import MANIFEST

ROOT = Path(__file__).resolve().parents[2]
TINY = ROOT / "tests" / "tiny_valid.yaml"
HEXAPOD = ROOT / "problems" / "hexapod_workspace.yaml"


@pytest.fixture(autouse=True)
def no_compiler(monkeypatch):
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")


def tiny_file(tmp_path, extra="", name="tiny.yaml"):
    path = tmp_path / name
    starts = "" if "assembly:" in extra else "assembly: {starts: 20}\n"
    path.write_text(f"extends: {TINY}\n{starts}{extra}")
    return path


def one_error_line(err):
    lines = [line for line in err.strip().splitlines() if line.startswith("pm-optimize:")]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


def snapshot(folder: Path) -> dict:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.is_file()}


def leftovers(parent: Path) -> list:
    return [p.name for p in parent.iterdir() if ".tmp-" in p.name]


# ----------------------------------------------------------------------------- numbers and sizes


def test_tiny_valid_optimises(tmp_path, capsys):
    """It used to end in numpy.linalg.LinAlgError: the default interference pairs of one
    actuator paired its leg with itself (parallel legs, a singular solve)."""
    assert main([str(tiny_file(tmp_path)), "-o", str(tmp_path / "out"), "--quiet", "--no-plots"]) == 0
    out = capsys.readouterr().out
    assert "IPOPT: Solve_Succeeded" in out
    r = json.loads((tmp_path / "out" / "result.json").read_text())
    assert r["constraints"]["interference"]["initial"] == [[]]  # one leg: no pair to check


@pytest.mark.parametrize(
    "extra, match",
    [
        (
            "assembly: {starts: 1e300}\n",
            "assembly.starts: expected an integer of magnitude at most 2\\*\\*53, found 1e\\+300",
        ),
        (f"assembly: {{starts: 1{'0' * 400}}}\n", "assembly.starts: expected a finite number, found an integer of"),
        ("parameters: {w: 1/0}\n", "parameters.w: '1/0' cannot be evaluated: division by zero"),
        (
            "parameters: {w: 9**9**9**9}\n",
            "parameters.w: '9\\*\\*9\\*\\*9\\*\\*9' cannot be evaluated: the result overflows",
        ),
        ("parameters: {w: t1 + 1}\n", "parameters.w: 't1 \\+ 1' uses joint variable 't1'"),
        ("loops: [[[A1]]]\n", "loops\\[0\\]: expected a list of at least 2 matrix names, found \\[\\['A1'\\]\\]"),
        ("solver: {max_wall_time: 0}\n", "solver.max_wall_time: expected a positive number"),
        ("constraints: {interference: {d_min: 0.1}}\n", "constraints.interference: with 1 actuator"),
    ],
)
def test_hostile_values_exit_2_with_the_key_path(tmp_path, capsys, extra, match):
    path = tiny_file(tmp_path, extra)
    assert main([str(path), "--analyze-only", "-o", str(tmp_path / "out")]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert line.startswith(f"pm-optimize: error in problem file: {path}: ")
    assert re.search(match, line), line
    assert not (tmp_path / "out" / "result.json").exists()


def test_expression_failing_at_model_build_names_file_and_key(tmp_path, capsys):
    path = tmp_path / "p.yaml"
    path.write_text(TINY.read_text().replace("s: 0.2, alpha: pi/3", "s: 0.2 + 0/(d1 - 0.3), alpha: pi/3"))
    assert main([str(path), "--analyze-only", "-o", str(tmp_path / "out")]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert f"{path}: matrices.A3.s: '0.2 + 0/(d1 - 0.3)' cannot be evaluated with d1 = 0.3: division by zero" in line


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda d: d / "latin1.yaml", "is not UTF-8 text \\(byte"),
        (lambda d: Path("/dev/zero"), "larger than 4 MiB"),
        (lambda d: d / "deep.yaml", "nested more than 32 levels deep"),
        (lambda d: d / "grid.yaml", "1000000000 poses; at most [0-9]+ are supported"),
    ],
    ids=["latin1", "dev-zero", "deep", "grid-1000^3"],
)
def test_hostile_files_exit_2_quickly(tmp_path, capsys, make, match):
    (tmp_path / "latin1.yaml").write_bytes(b"description: caf\xe9\n" + TINY.read_bytes())
    (tmp_path / "deep.yaml").write_text("a: " + "[" * 900 + "]" * 900 + "\n")
    (tmp_path / "grid.yaml").write_text(
        f"extends: {HEXAPOD}\nworkspace: {{grid: {{x: [0, 1, 1000], y: [0, 1, 1000], z: [1, 2, 1000]}}}}\n"
    )
    t0 = time.perf_counter()
    assert main([str(make(tmp_path)), "--analyze-only", "-o", str(tmp_path / "out")]) == 2
    assert time.perf_counter() - t0 < 10
    assert re.search(match, one_error_line(capsys.readouterr().err))


@pytest.mark.parametrize("value", ["-5", "abc", "1" + "0" * 400])
def test_bad_max_iter_is_refused_by_the_parser(value, capsys):
    with pytest.raises(SystemExit) as exc:
        main([str(TINY), "--max-iter", value])
    assert exc.value.code == 2 and "non-negative integer" in capsys.readouterr().err


def test_max_iter_0_evaluates_the_start_and_says_why_it_stopped(tmp_path, capsys):
    code = main([str(tiny_file(tmp_path)), "-o", str(tmp_path / "out"), "--quiet", "--no-plots", "--max-iter", "0"])
    assert code == 1
    line = one_error_line(capsys.readouterr().err)
    assert "Maximum_Iterations_Exceeded" in line and "iteration limit 0" in line
    assert json.loads((tmp_path / "out" / "result.json").read_text())["solver"]["iterations"] == 0


def test_wall_time_limit_stops_an_infeasible_solve_and_says_so_under_quiet(tmp_path, capsys):
    """Stroke limits [1.2, 1.2001] made IPOPT run 11 minutes before declaring infeasibility,
    silently with --quiet (those strokes are now refused before the solve, so an impossible leg
    distance stands in for them); solver.max_wall_time stops it and stderr says what stopped it."""
    path = tmp_path / "narrow.yaml"
    path.write_text(
        f"extends: {HEXAPOD}\n"
        "workspace: {grid: {x: [-0.2, 0.2, 2], y: [-0.2, 0.2, 2], z: [1.0, 1.3, 2]}, euler: [0, 0, 0]}\n"
        "constraints:\n  leg_clearance: {radius: 0.6, clearance: 0.01, pairs: all}\n"  # legs too fat to pass
        "assembly: {starts: 20}\nsolver: {max_wall_time: 0.2}\n"
    )
    t0 = time.perf_counter()
    code = main([str(path), "-o", str(tmp_path / "out"), "--quiet", "--no-plots"])
    assert time.perf_counter() - t0 < 30
    captured = capsys.readouterr()
    assert code == 1
    line = one_error_line(captured.err)
    assert "Maximum_WallTime_Exceeded" in line and "solver.max_wall_time = 0.2 s" in line
    assert json.loads((tmp_path / "out" / "result.json").read_text())["solver"]["status"] == "Maximum_WallTime_Exceeded"


# ----------------------------------------------------------------------------- the Python API


@pytest.mark.parametrize("problem", [None, 42, 10**400, 3.5, ["a"], b"x.yaml"])
def test_api_refuses_what_is_not_a_problem(problem):
    with pytest.raises(ProblemError, match="expected a problem file path or a mapping"):
        casadi_pm.analyze(problem)


def test_api_takes_a_mapping_and_names_errors_in_it():
    data = yaml.safe_load(TINY.read_text())
    data["assembly"] = {"starts": 20}
    assert casadi_pm.analyze(data).objective.initial > 0
    with pytest.raises(ProblemError, match="required key is missing"):
        casadi_pm.analyze({})
    data["parameters"] = {"w": "1/0"}
    with pytest.raises(ProblemError, match="parameters.w: '1/0' cannot be evaluated"):
        casadi_pm.analyze(data)


@pytest.mark.parametrize(
    "call, kind, match",
    [
        (lambda p, f: casadi_pm.optimize(p, outdir=f), OutputError, "cannot write to"),
        (lambda p, f: casadi_pm.optimize(p, max_iter="5"), ProblemError, "max_iter: expected a non-negative integer"),
        (lambda p, f: casadi_pm.optimize(p, max_iter=10**400), ProblemError, "max_iter"),
        (lambda p, f: casadi_pm.optimize(p, max_iter=-1), ProblemError, "max_iter"),
        (lambda p, f: casadi_pm.export(p, f.parent / "c", design=[0.1, 0.2]), ProblemError, "expected 1 design"),
        (lambda p, f: casadi_pm.export(p, f.parent / "c", design=["x"]), ProblemError, "design.d1"),
        (lambda p, f: casadi_pm.analyze(p, design=[10**400]), ProblemError, "design.d1: expected a finite"),
        (lambda p, f: casadi_pm.analyze(p, design=5), ProblemError, "expected a mapping name -> value"),
        (lambda p, f: casadi_pm.analyze(p, outdir=42), ProblemError, "outdir: expected a folder path"),
        (lambda p, f: casadi_pm.jacobian_at(p, pose=10**400), ProblemError, "pose: expected a pose index"),
        (lambda p, f: casadi_pm.jacobian_at(p, pose="x"), ProblemError, "pose: expected a pose index"),
    ],
)
def test_api_raises_named_exceptions(tmp_path, call, kind, match):
    problem = casadi_pm.load_problem(tiny_file(tmp_path))
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    with pytest.raises(kind, match=match) as info:
        call(problem, blocker)
    assert isinstance(info.value, PMError)


def test_api_and_cli_say_the_same(tmp_path, capsys):
    path = tiny_file(tmp_path)
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    with pytest.raises(OutputError) as info:
        casadi_pm.optimize(path, outdir=blocker, quiet=True)
    assert main([str(path), "-o", str(blocker), "--quiet"]) == 4
    assert one_error_line(capsys.readouterr().err) == f"pm-optimize: error: {info.value}"


# ----------------------------------------------------------------------------- the output set


def run_into(tmp_path, out, *extra):
    return main([str(tiny_file(tmp_path)), "--analyze-only", "-o", str(out), *extra])


def test_a_failing_write_leaves_the_previous_set_untouched(tmp_path, capsys, monkeypatch):
    """A full disk half-way used to leave a new PNG beside an old result.json."""
    out = tmp_path / "out"
    assert run_into(tmp_path, out) == 0
    before = snapshot(out)
    assert {"result.json", "report.md", "designs.png", MANIFEST} <= set(before)
    capsys.readouterr()

    def full_disk(path, content, **kw):  # result_set's first own write is result.json (view.html is view3d's)
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(result_set, "write_atomic", full_disk)
    assert run_into(tmp_path, out) == 4
    line = one_error_line(capsys.readouterr().err)
    assert f"cannot write {str(out / 'result.json')!r}: No space left on device" in line  # the real name
    assert snapshot(out) == before and not leftovers(tmp_path)


def test_a_kill_while_writing_leaves_the_previous_set_untouched(tmp_path, capsys, monkeypatch):
    out = tmp_path / "out"
    assert run_into(tmp_path, out) == 0
    before = snapshot(out)

    def killed(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr("casadi_pm.output.report.render", killed)
    assert run_into(tmp_path, out) == 130
    assert one_error_line(capsys.readouterr().err) == "pm-optimize: interrupted"
    assert snapshot(out) == before and not leftovers(tmp_path)


def test_an_only_ours_folder_is_replaced_whole(tmp_path):
    out = tmp_path / "out"
    assert run_into(tmp_path, out) == 0
    assert "designs.png" in snapshot(out)
    assert run_into(tmp_path, out, "--no-plots") == 0
    assert set(snapshot(out)) == {"result.json", "poses.npz", "report.md", MANIFEST}  # no stale PNG beside the new json
    manifest = json.loads((out / MANIFEST).read_text())
    assert manifest["complete"] and manifest["kinds"]["results"] == ["poses.npz", "report.md", "result.json"]
    assert not leftovers(tmp_path)


def test_user_files_in_the_output_folder_are_kept(tmp_path):
    out = tmp_path / "out"
    assert run_into(tmp_path, out) == 0
    (out / "notes.txt").write_text("mine")
    (out / "sub").mkdir()
    (out / "sub" / "data.csv").write_text("1,2")
    assert run_into(tmp_path, out, "--no-plots") == 0
    files = snapshot(out)
    assert files["notes.txt"] == b"mine" and (out / "sub" / "data.csv").read_text() == "1,2"
    assert "designs.png" not in files and "result.json" in files  # ours replaced, our stale ones removed
    assert not leftovers(tmp_path) and not [p for p in out.iterdir() if ".tmp-" in p.name]


def test_a_forged_manifest_cannot_delete_outside_the_folder(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    victim = tmp_path / "victim.txt"
    victim.write_text("keep")
    (out / "user.txt").write_text("keep")
    (out / MANIFEST).write_text(json.dumps({"kinds": {"results": ["../victim.txt", "user.txt/.."]}}))
    assert run_into(tmp_path, out, "--no-plots") == 0
    assert victim.read_text() == "keep" and (out / "user.txt").read_text() == "keep"


def test_outputs_honour_the_umask(tmp_path):
    old = os.umask(0o027)
    try:
        assert run_into(tmp_path, tmp_path / "new") == 0
        existing = tmp_path / "existing"
        existing.mkdir()
        existing.chmod(0o711)
        assert run_into(tmp_path, existing, "--no-plots") == 0
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "new").stat().st_mode) == 0o750
    for p in (tmp_path / "new").iterdir():
        assert stat.S_IMODE(p.stat().st_mode) == 0o640, p.name
    assert stat.S_IMODE(existing.stat().st_mode) == 0o711  # a folder that existed keeps its mode


def test_unwritable_output_is_found_before_any_work(tmp_path, capsys, monkeypatch):
    def no_work(*args, **kwargs):
        raise AssertionError("the analysis started before the output folder was checked")

    monkeypatch.setattr(api, "Analyzer", no_work)
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main([str(tiny_file(tmp_path)), "--analyze-only", "-o", str(blocker / "x")]) == 4
    assert "cannot write to" in one_error_line(capsys.readouterr().err)


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders; run as a normal user")
def test_read_only_output_folder_is_found_before_any_work(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(api, "Analyzer", lambda *a, **k: pytest.fail("analysis before the check"))
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        assert main([str(tiny_file(tmp_path)), "--analyze-only", "-o", str(ro)]) == 4
    finally:
        ro.chmod(0o755)
    assert "cannot write to" in one_error_line(capsys.readouterr().err)


# ----------------------------------------------------------------------------- the C export folder


def test_export_refuses_a_folder_of_the_users_before_any_work(tmp_path, capsys, monkeypatch):
    folder = tmp_path / "c"
    folder.mkdir()
    (folder / "Makefile").write_text("my own\n")
    (folder / "example.c").write_text("int main(void) { return 0; }\n")
    real = api.Analyzer
    monkeypatch.setattr(api, "Analyzer", lambda *a, **k: pytest.fail("analysis before the check"))
    args = [str(tiny_file(tmp_path)), "--analyze-only", "-o", str(tmp_path / "out"), "--export-c", str(folder)]
    assert main(args) == 4
    line = one_error_line(capsys.readouterr().err)
    assert "refusing to write the C export" in line and "Makefile" in line and "--force" in line
    assert (folder / "Makefile").read_text() == "my own\n"
    monkeypatch.setattr(api, "Analyzer", real)
    (folder / "notes.txt").write_text("keep")
    assert main(args + ["--force"]) == 0
    assert "pm_example" in (folder / "Makefile").read_text() and (folder / "notes.txt").read_text() == "keep"


def test_export_rewrites_its_own_folder_after_make(tmp_path, capsys):
    folder = tmp_path / "c"
    args = [str(tiny_file(tmp_path)), "--analyze-only", "--no-plots", "-o", str(tmp_path / "o"), "--export-c"]
    assert main(args + [str(folder)]) == 0
    for built in ("pm_example", "pm_generated.o"):  # what `make` leaves: derived from our files
        (folder / built).write_text("")
    assert main(args + [str(folder)]) == 0, capsys.readouterr().err
    assert json.loads((folder / MANIFEST).read_text())["kinds"]["c-export"] == sorted(
        ["Makefile", "casadi_pm_export.c", "casadi_pm_export.h", "example.c", "pm_generated.c", "pm_generated.h"]
    )


def test_api_export_refuses_unless_forced(tmp_path):
    folder = tmp_path / "c"
    folder.mkdir()
    (folder / "Makefile").write_text("mine")
    problem = casadi_pm.load_problem(tiny_file(tmp_path))
    with pytest.raises(OutputError, match="refusing"):
        casadi_pm.export(problem, folder)
    assert casadi_pm.export(problem, folder, force=True) == folder
    assert (folder / "Makefile").read_text() != "mine"


def test_stdout_that_cannot_be_written_is_reported_as_such(tmp_path, capsys, monkeypatch):
    """It used to say 'cannot write the output' although result.json had been written."""

    class Full:
        def write(self, text):
            raise OSError(errno.ENOSPC, "No space left on device")

        def flush(self):
            raise OSError(errno.ENOSPC, "No space left on device")

    out = tmp_path / "out"
    monkeypatch.setattr("sys.stdout", Full())
    code = main([str(tiny_file(tmp_path)), "--analyze-only", "--no-plots", "-o", str(out)])
    monkeypatch.undo()
    assert code == 4
    line = one_error_line(capsys.readouterr().err)
    expected = "pm-optimize: error: cannot write to standard output: No space left on device"
    assert line == f"{expected} (the results were written to {out})"
    assert (out / "result.json").exists()


def test_results_and_export_may_share_a_folder(tmp_path):
    folder = tmp_path / "both"
    args = [str(tiny_file(tmp_path)), "--analyze-only", "--no-plots", "-o", str(folder), "--export-c", str(folder)]
    assert main(args) == 0 and main(args) == 0
    kinds = json.loads((folder / MANIFEST).read_text())["kinds"]
    assert kinds["results"] == ["poses.npz", "report.md", "result.json"] and "Makefile" in kinds["c-export"]
    assert set(snapshot(folder)) == set(kinds["results"]) | set(kinds["c-export"]) | {MANIFEST}


def test_a_symlinked_output_folder_stays_a_symlink(tmp_path):
    real = tmp_path / "real"
    real.mkdir()
    link = tmp_path / "link"
    link.symlink_to(real)
    assert run_into(tmp_path, link, "--no-plots") == 0 and run_into(tmp_path, link, "--no-plots") == 0
    assert link.is_symlink() and (real / "result.json").exists()


def test_swap_without_an_atomic_exchange(tmp_path, monkeypatch):
    """Where renameat2 is missing (old kernels, some file systems) two renames swap the set."""
    from casadi_pm.output import outputs

    monkeypatch.setattr(outputs, "_renameat2_exchange", lambda a, b: False)
    out = tmp_path / "out"
    assert run_into(tmp_path, out) == 0 and run_into(tmp_path, out, "--no-plots") == 0
    assert set(snapshot(out)) == {"result.json", "poses.npz", "report.md", MANIFEST} and not leftovers(tmp_path)


def test_staging_left_by_a_killed_run_is_swept_later(tmp_path):
    """SIGKILL or SIGTERM while writing leaves the output folder as it was and a staging
    folder beside it; the next run removes such debris once it is an hour old."""
    old, fresh = tmp_path / ".out.tmp-killed01", tmp_path / ".out.tmp-running1"
    for folder in (old, fresh):
        folder.mkdir()
        (folder / "designs.png").write_bytes(b"partial")
    os.utime(old, (time.time() - 7200, time.time() - 7200))
    assert run_into(tmp_path, tmp_path / "out", "--no-plots") == 0
    assert not old.exists() and fresh.exists()
