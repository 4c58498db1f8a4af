"""Issue 20, terminal and file hygiene: what an error message prints never carries the
contents of a file that is not a problem file, nor a raw control character, and an
``extends:`` that cannot be followed is bad input (exit 2), not an internal error.

Every run is on CasADi's virtual machine (``CASADI_PM_CODEGEN=0``) and stops at loading.
"""

from pathlib import Path

import pytest

import casadi_pm
from casadi_pm.cli.optimize import main
from casadi_pm.errors import KinematicsError, ProblemError

ROOT = Path(__file__).resolve().parents[2]
TINY = ROOT / "tests" / "tiny_valid.yaml"
SECRET = "$6$s3cr3tSalt$hashOfThePassword"


@pytest.fixture(autouse=True)
def no_compiler(monkeypatch):
    monkeypatch.setenv("CASADI_PM_CODEGEN", "0")


def run(path, tmp_path, capsys):
    code = main([str(path), "--analyze-only", "-o", str(tmp_path / "out")])
    err = capsys.readouterr().err
    lines = [line for line in err.strip().splitlines() if line.startswith("pm-optimize:")]
    assert len(lines) == 1 and "Traceback" not in err, err
    return code, err


@pytest.mark.parametrize(
    "content, expected",
    [
        # /etc/shadow's lines end in ':::', so YAML reads the first line as a mapping key
        (f"adm1n:{SECRET}:19000:0:99999:7:::\n", "is not a problem file: expected a mapping of problem sections"),
        (f"adm1n:{SECRET}:19000:0:99999:7:::\nd43mon:*:19000:0:99999:7:::\n", "is not a problem file"),
        (f'adm1n: "\\q{SECRET}"\n', "is not valid YAML at line 1, column 10; expected a problem file"),
        (f"- *{SECRET[3:9]}\n", "is not valid YAML"),  # PyYAML: found undefined alias 's3cr3t'
        (f"{SECRET}\n", "is not a problem file: expected a mapping of problem sections .*, found str"),
    ],
    ids=["shadow-line", "shadow-two-lines", "bad-escape", "undefined-alias", "plain-text"],
)
def test_extends_of_a_file_that_is_not_a_problem_never_echoes_it(tmp_path, capsys, content, expected):
    secret_file = tmp_path / "shadow"
    secret_file.write_text(content)
    path = tmp_path / "p.yaml"
    path.write_text(f"extends: {secret_file}\n")
    code, err = run(path, tmp_path, capsys)
    assert code == 2
    assert f"extends: '{secret_file}' " in err
    assert "s3cr3t" not in err and "adm1n" not in err and "d43mon" not in err, err
    with pytest.raises(ProblemError, match=expected) as info:
        casadi_pm.load_problem(path)
    assert "s3cr3t" not in str(info.value)


def test_extends_symlink_loop_is_bad_input_naming_the_loop(tmp_path, capsys):
    (tmp_path / "a.yaml").symlink_to(tmp_path / "b.yaml")
    (tmp_path / "b.yaml").symlink_to(tmp_path / "a.yaml")
    path = tmp_path / "p.yaml"
    path.write_text("extends: a.yaml\n")
    code, err = run(path, tmp_path, capsys)
    assert code == 2, err
    a, b = tmp_path / "a.yaml", tmp_path / "b.yaml"
    assert f"extends: '{a}' -> '{b}' -> '{a}' is a loop of symbolic links" in err


@pytest.mark.parametrize(
    "key, shown",
    [("bad\x1b[31mkey", "bad\\x1b[31mkey"), ("x\rfake", "x\\rfake"), ("evil\u202etxt", "evil\\u202etxt")],
    ids=["esc", "carriage-return", "bidi-override"],
)
def test_control_characters_of_a_key_are_escaped(tmp_path, capsys, key, shown):
    """A YAML double-quoted key may hold ESC (``\\e``): it reached the terminal raw."""
    escaped = key.encode("unicode_escape").decode().replace("\\x1b", "\\e")
    path = tmp_path / "p.yaml"
    path.write_text(f'extends: {TINY}\n"{escaped}": 1\n')
    code, err = run(path, tmp_path, capsys)
    assert code == 2
    assert f"{shown}: unknown key" in err
    assert all(c.isprintable() or c == "\n" for c in err), repr(err)


def test_every_casadi_pm_error_escapes_control_characters():
    """The base class does it, so the Python API's messages are safe to print too; the
    lines of a multi-line message (a compiler's output) stay lines."""
    exc = KinematicsError("pose 1:\n\x1b]0;owned\x07 no assembly")
    assert str(exc) == "pose 1:\n\\x1b]0;owned\\x07 no assembly"
    exc = ProblemError("matrices.a\nb", "expected a number")
    assert str(exc) == "matrices.a\\nb: expected a number"
