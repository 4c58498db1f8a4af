"""The tutorial (docs/tutorial.md) runs as written: its marked commands are run in order in a
temporary folder holding the clone's problem file and a link to the test's environment, and
every line of the output it shows is printed by them (``...`` lines are elisions; a time in
seconds may differ)."""

import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
TUTORIAL = ROOT / "docs" / "tutorial.md"


def marked_blocks(text: str) -> list:
    """[(kind, code)] of the fenced blocks right after a ``<!-- test: KIND -->`` line, in order."""
    return re.findall(r"<!-- test: (\w+) -->\n```\w*\n(.*?)```", text, re.S)


# what may differ between runs: a duration "(1.655 s)", a number at rounding level "7.77e-16"
VARIES = re.compile(r"\(\d+\.\d+ s\)|\d\.\d+e[+-]\d\d")


def shown_line_pattern(line: str) -> re.Pattern:
    """A shown output line as a pattern in which each part that :data:`VARIES` matches any such part."""
    parts = VARIES.split(line)
    wild = [r"\([0-9.]+ s\)" if m.startswith("(") else r"[0-9.]+e[+-][0-9]+" for m in VARIES.findall(line)]
    return re.compile("".join(re.escape(p) + (wild[k] if k < len(wild) else "") for k, p in enumerate(parts)))


def test_tutorial_blocks_are_found():
    kinds = [kind for kind, _ in marked_blocks(TUTORIAL.read_text())]
    assert kinds == ["run", "output", "run", "output", "python"]


def test_tutorial_runs_as_written(tmp_path):
    (tmp_path / "problems").mkdir()
    (tmp_path / "problems" / "positioning_hexapod.yaml").write_text(
        (ROOT / "problems" / "positioning_hexapod.yaml").read_text()
    )
    # the tutorial's .venv/bin/pm-optimize is this test's environment
    (tmp_path / ".venv").symlink_to(Path(sys.executable).parent.parent, target_is_directory=True)
    env = dict(os.environ, COLUMNS="200")
    last = None
    for kind, code in marked_blocks(TUTORIAL.read_text()):
        if kind == "run":
            last = subprocess.run(
                ["bash", "-euo", "pipefail", "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True
            )
            assert last.returncode == 0, (code, last.stdout, last.stderr)
        elif kind == "output":
            printed = (last.stdout + last.stderr).splitlines()
            for line in code.splitlines():
                if line.strip() == "...":
                    continue
                pattern = shown_line_pattern(line)
                assert any(pattern.fullmatch(p) for p in printed), (line, last.stdout, last.stderr)
        elif kind == "python":
            run = subprocess.run(
                [sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300
            )
            assert run.returncode == 0, run.stderr
            assert "0.88761" in run.stdout, run.stdout  # the objective the CLI printed above
    assert (tmp_path / "out" / "design" / "view.html").is_file()
