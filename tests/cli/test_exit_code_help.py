"""``pm-optimize --help`` names every exit code of the README's table (a new user found 70
missing from --help, trial 11)."""

import re
from pathlib import Path

import pytest

from casadi_pm.cli.optimize import main

README = Path(__file__).resolve().parents[2] / "README.md"


def test_help_names_every_exit_code_of_the_readme(capsys):
    table = README.read_text().split("[start:exit-codes]")[1].split("[end:exit-codes]")[0]
    codes = re.findall(r"^\| (\d+) \|", table, flags=re.M)
    assert sorted(map(int, codes)) == [0, 1, 2, 3, 4, 70, 130]
    with pytest.raises(SystemExit):
        main(["--help"])
    text = " ".join(capsys.readouterr().out.split())  # argparse wraps the epilog
    epilog = text.split("exit codes:")[1]
    for code in codes:
        assert re.search(rf"\b{code} [a-z]", epilog), f"exit code {code} is not in --help: {epilog}"
