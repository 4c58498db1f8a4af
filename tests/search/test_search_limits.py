"""Issue 20: the number of search starts has one cap, search.starts <= 100000 of the problem
file, on every path (--starts, the file, casadi_pm.api.search), checked before a start design
is made (--starts 1000000000 allocated 22.4 GiB of Sobol points and died with MemoryError)."""

import tracemalloc

import pytest
import yaml

import casadi_pm
from casadi_pm.cli import optimize as cli
from casadi_pm.errors import ProblemError
from casadi_pm.spec.sections import MAX_SEARCH_STARTS


@pytest.mark.parametrize("starts", [MAX_SEARCH_STARTS + 1, 10**9])
def test_cli_starts_above_the_cap_is_bad_input(tiny_mapping, tmp_path, capsys, starts):
    path = tmp_path / "p.yaml"
    path.write_text(yaml.safe_dump(tiny_mapping))
    tracemalloc.start()
    try:
        rc = cli.main([str(path), "--starts", str(starts), "--workers", "1", "--no-plots", "-o", str(tmp_path / "o")])
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert rc == 2
    err = capsys.readouterr().err
    assert f"search.starts: expected at most {MAX_SEARCH_STARTS} starts, found {starts}" in err
    assert peak < 200 * 2**20  # refused before the starts were drawn (10**9 of them: 22 GiB)


@pytest.mark.parametrize("starts", [MAX_SEARCH_STARTS + 1, 10**9])
def test_file_and_api_share_the_cap(tiny_mapping, starts):
    with pytest.raises(ProblemError, match=f"search.starts: expected at most {MAX_SEARCH_STARTS}"):
        casadi_pm.load_problem({**tiny_mapping, "search": {"starts": starts}})
    problem = casadi_pm.load_problem(tiny_mapping)
    with pytest.raises(ProblemError) as info:
        casadi_pm.api.search(problem, starts=starts, workers=1)
    assert info.value.path == "search.starts" and str(MAX_SEARCH_STARTS) in info.value.message
