"""The figure workers (casadi_pm/output/figure_pool.py): a PNG drawn in a worker process
is byte for byte the one drawn in this process, and a worker's failure reaches the caller
as an OutputError (never lost, never a traceback of the worker)."""

from pathlib import Path

import pytest

from casadi_pm.errors import OutputError
from casadi_pm.output import plots
from casadi_pm.output.figure_pool import FigurePool

HISTORY = {"obj": [3.0, 2.0, 1.5, 1.2], "inf_pr": [1e-1, 1e-3, 1e-8, 1e-14], "inf_du": [1.0, 0.1, 1e-4, 1e-9]}


def test_worker_png_equals_in_process_png(tmp_path):
    plots.plot_history(tmp_path / "here.png", HISTORY, "t")
    with FigurePool(workers=2) as pool:
        assert pool.parallel
        pool.draw(plots.plot_history, tmp_path / "worker.png", HISTORY, "t")
        pool.wait()
    assert (tmp_path / "worker.png").read_bytes() == (tmp_path / "here.png").read_bytes()


@pytest.mark.parametrize("workers", [0, 1])
def test_failure_in_a_figure_is_an_output_error(tmp_path, workers):
    (tmp_path / "a-file").write_text("not a folder")
    with FigurePool(workers=workers) as pool:
        assert pool.parallel == (workers > 0)
        pool.draw(plots.plot_history, tmp_path / "a-file" / "h.png", HISTORY, "t")
        with pytest.raises(OutputError, match="cannot write a figure"):
            pool.wait()


def _standard_streams():
    import os

    return [os.readlink(f"/proc/self/fd/{fd}") for fd in (1, 2)]


@pytest.mark.skipif(not Path("/proc/self/fd/1").exists(), reason="reads /proc")
def test_workers_do_not_hold_the_callers_stdout_and_stderr():
    """Issue 20: an orphaned worker held the caller's stdout, so that a caller reading it to
    the end (subprocess.run(..., capture_output=True)) never returned."""
    with FigurePool(workers=1) as pool:
        fut = pool._executor.submit(_standard_streams)
        streams = fut.result(timeout=60)
    assert streams == ["/dev/null", "/dev/null"]
