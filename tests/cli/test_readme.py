"""The README's Python API example runs as written, and prints the numbers it promises."""

import re
import subprocess
import sys
from pathlib import Path

import paper_pins

ROOT = Path(__file__).resolve().parents[2]


def readme_python_block() -> str:
    text = (ROOT / "README.md").read_text()
    section = text[text.index("## Python API") :]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def test_readme_api_example_runs(tmp_path):
    script = tmp_path / "example.py"
    # the example's paths are relative to a clone: run it from the repository root; it writes nothing
    script.write_text(readme_python_block())
    # the environment carries the session's private compile cache (tests/conftest.py)
    before = _tree(ROOT / "pm_results")
    run = subprocess.run([sys.executable, str(script)], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    out = run.stdout
    # the paper's initial design (the pin: tests/paper_pins.py)
    assert f"initial objective {paper_pins.INITIAL_OBJECTIVE:.7f}, {paper_pins.N_MODES} modes" in out
    # from a_1_12 = 0.15 the optimiser reaches the same local optimum as from the paper's start
    assert f"Solve_Succeeded {paper_pins.FINAL_OBJECTIVE:.6f}" in out, out
    assert "(6, 6)" in out
    # nothing written into the clone: the README's set-up command may have made pm_results/
    # before the suite (it is run first on a fresh machine), so compare what is there
    assert _tree(ROOT / "pm_results") == before


def _tree(folder):
    """Every file under ``folder`` with its size and modification time (empty: no folder)."""
    if not folder.exists():
        return {}
    return {str(p.relative_to(folder)): (p.stat().st_size, p.stat().st_mtime_ns) for p in folder.rglob("*")}


def test_readme_is_a_newcomers_page():
    """About 100 lines: what it is, the two set-up commands, one picture, where to read on; the long
    parts live in docs/ (a path outside the clone, as the paper's folder was, is not named)."""
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 120
    assert "../shared" not in text and "shared/paper" not in text
    # the two set-up commands, as .ci/run and a new user run them (tests/cli/test_readme.py runs the API block)
    assert (
        "    python3 -m venv .venv && .venv/bin/pip install . && .venv/bin/pm-optimize problems/paper_example.yaml\n"
        in text
    )
    assert (
        "    python3 -m venv .venv && .venv/bin/pip install '.[test,mujoco]' && .venv/bin/python -m pytest -q\n" in text
    )
    pictures = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
    assert len(pictures) == 1 and (ROOT / pictures[0]).is_file(), pictures
    named = set(re.findall(r"`((?:docs|results|problems)/[^`*]+?)`", text))
    missing = [p for p in named if not (ROOT / p).exists()]
    assert named and not missing, missing


def test_readme_exit_code_table_is_the_clis():
    """The exit-code table (README.md, included by docs/reference/cli.md) gives the codes cli.py returns."""
    from casadi_pm.cli import optimize as cli

    text = (ROOT / "README.md").read_text()
    table = text[text.index("[start:exit-codes]") : text.index("[end:exit-codes]")]
    codes = {int(c) for c in re.findall(r"^\| (\d+) \|", table, re.M)}
    declared = {v for k, v in vars(cli).items() if k.startswith("EXIT_") and isinstance(v, int)}
    assert codes == declared
    assert '--8<-- "README.md:exit-codes"' in (ROOT / "docs" / "reference" / "cli.md").read_text()


def test_no_page_names_a_folder_outside_the_clone():
    """The paper is cited by its title: README, docs and the problem files name no ../shared path."""
    pages = [
        ROOT / "README.md",
        ROOT / "CHANGELOG.md",
        *(ROOT / "docs").rglob("*.md"),
        *(ROOT / "problems").glob("*.yaml"),
    ]
    named = [str(p.relative_to(ROOT)) for p in pages if "../shared" in p.read_text() or "shared/paper" in p.read_text()]
    assert not named, named
