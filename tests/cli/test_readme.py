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
