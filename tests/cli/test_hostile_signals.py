"""Issue 8, in a real process: Ctrl-C (SIGINT) while the problem file is read, while the
compiler runs and while IPOPT iterates gives exit 130 and one line, and nothing is
written; standard output on a full device gives exit 4 and a correct message.

Each test starts ``python -m casadi_pm.cli.optimize`` and sends the signal only once the process
has shown it reached the stage (it opened the FIFO it reads, the stand-in compiler
started, IPOPT printed its iteration header).
"""

import contextlib
import os
import select
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
TINY = ROOT / "tests" / "tiny_valid.yaml"
HEXAPOD = ROOT / "problems" / "hexapod_workspace.yaml"
CLI = [sys.executable, "-m", "casadi_pm.cli.optimize"]


def env(tmp_path, **extra):
    out = dict(os.environ, PYTHONUNBUFFERED="1", CASADI_PM_CODEGEN="0", CASADI_PM_CACHE=str(tmp_path / "cache"))
    out.update(extra)
    return out


def interrupted(proc, timeout=60):
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=timeout)
    return proc.returncode, out, err


def our_lines(err):
    assert "Traceback" not in err, err
    return [line for line in err.splitlines() if line.startswith("pm-optimize:")]


def wait_for_output(proc, needle, timeout):
    """Read proc.stdout until ``needle`` appears; everything read so far."""
    seen, end = "", time.monotonic() + timeout
    fd = proc.stdout.fileno()
    while needle not in seen:
        left = end - time.monotonic()
        if left <= 0 or proc.poll() is not None:
            proc.kill()
            pytest.fail(f"{needle!r} not seen in time; stdout so far:\n{seen[-2000:]}\nstderr:\n{proc.stderr.read()}")
        ready, _, _ = select.select([fd], [], [], min(left, 0.5))
        if ready:
            chunk = os.read(fd, 65536).decode(errors="replace")
            seen += chunk
    return seen


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs named pipes")
def test_ctrl_c_while_reading_the_problem_file(tmp_path):
    fifo = tmp_path / "problem.yaml"
    os.mkfifo(fifo)
    proc = subprocess.Popen(
        [*CLI, str(fifo), "--analyze-only", "-o", str(tmp_path / "out")],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env(tmp_path),
    )
    end = time.monotonic() + 60
    while True:  # opening the write end succeeds once the CLI has opened the read end
        try:
            writer = os.open(fifo, os.O_WRONLY | os.O_NONBLOCK)
            break
        except OSError:
            if time.monotonic() > end or proc.poll() is not None:
                proc.kill()
                pytest.fail("the CLI never opened the problem file")
            time.sleep(0.02)
    try:
        os.write(writer, b"design:\n")  # part of a file: the reader waits for the rest
        time.sleep(0.2)
        code, _, err = interrupted(proc)
    finally:
        os.close(writer)
    assert code == 130, err
    assert our_lines(err) == ["pm-optimize: interrupted"]
    assert not (tmp_path / "out").exists()


def gone_within(pid, seconds):
    """True once process ``pid`` is dead (gone, or a zombie waiting to be reaped), polled
    for up to ``seconds``: on a loaded machine the kill took longer than the fixed 0.2 s
    this test used to allow."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return True
        with contextlib.suppress(OSError):  # Linux: a zombie is dead, only not yet reaped
            if Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] == "Z":
                return True
        time.sleep(0.05)
    return False


def test_ctrl_c_while_compiling(tmp_path):
    """A stand-in compiler that sleeps: the CLI stops, the compiler (in its own session)
    is killed with its children, no library is left in the cache."""
    marker = tmp_path / "compiling"
    fake = tmp_path / "slowcc"
    fake.write_text(
        '#!/bin/sh\nif [ "$1" = "--version" ]; then echo "slowcc 1.0"; exit 0; fi\n'
        f'echo $$ > "{marker}.tmp" && mv "{marker}.tmp" "{marker}"\nexec sleep 120\n'
    )
    fake.chmod(fake.stat().st_mode | stat.S_IXUSR)
    problem = tmp_path / "p.yaml"
    problem.write_text(f"extends: {TINY}\nassembly: {{starts: 5}}\n")
    proc = subprocess.Popen(
        [*CLI, str(problem), "--analyze-only", "-o", str(tmp_path / "out")],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env(tmp_path, CASADI_PM_CODEGEN="1", CC=str(fake)),
    )
    end = time.monotonic() + 60
    while not marker.exists():
        if time.monotonic() > end or proc.poll() is not None:
            proc.kill()
            pytest.fail(f"the compiler was never started: {proc.communicate()}")
        time.sleep(0.02)
    compiler_pid = int(marker.read_text())
    code, _, err = interrupted(proc)
    assert code == 130, err
    assert our_lines(err) == ["pm-optimize: interrupted"]
    assert gone_within(compiler_pid, 10.0), f"the compiler {compiler_pid} still runs 10 s after the CLI stopped"
    assert not list((tmp_path / "cache").rglob("*.so")) and not (tmp_path / "out" / "result.json").exists()


def test_ctrl_c_while_ipopt_iterates(tmp_path):
    """CasADi catches the KeyboardInterrupt inside IPOPT and returns a status: the CLI still
    stops with exit 130, and no result of the interrupted solve is written."""
    problem = tmp_path / "narrow.yaml"
    problem.write_text(
        f"extends: {HEXAPOD}\n"
        "workspace: {grid: {x: [-0.2, 0.2, 2], y: [-0.2, 0.2, 2], z: [1.0, 1.3, 2]}, euler: [0, 0, 0]}\n"
        "constraints:\n  leg_clearance: {radius: 0.6, clearance: 0.01, pairs: all}\n"  # legs too fat to pass
        "assembly: {starts: 20}\nsolver: {max_wall_time: 120, print_level: 5}\n"
    )
    proc = subprocess.Popen(
        [*CLI, str(problem), "-o", str(tmp_path / "out"), "--no-plots"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=env(tmp_path),
    )
    wait_for_output(proc, "iter    objective", timeout=90)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    err = err.decode(errors="replace")
    assert proc.returncode == 130, err
    lines = our_lines(err)
    assert len(lines) == 1 and lines[0].startswith("pm-optimize: interrupted (during the IPOPT solve"), err
    assert not (tmp_path / "out" / "result.json").exists()


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs /dev/full")
def test_stdout_on_a_full_device(tmp_path):
    """It said 'cannot write the output' although result.json had been written; and the
    interpreter's flush at exit must not add a traceback."""
    out = tmp_path / "out"
    with open("/dev/full", "w") as full:
        run = subprocess.run(
            [*CLI, str(TINY), "--analyze-only", "--no-plots", "-o", str(out)],
            stdout=full,
            stderr=subprocess.PIPE,
            text=True,
            env=env(tmp_path),
            timeout=120,
        )
    assert run.returncode == 4, run.stderr
    lines = our_lines(run.stderr)
    assert lines == [
        f"pm-optimize: error: cannot write to standard output: No space left on device "
        f"(the results were written to {out})"
    ]
    assert "Exception ignored" not in run.stderr
    assert (out / "result.json").exists()


def _children(pid):
    """Pids of the live (not zombie) processes whose parent is ``pid``."""
    out = []
    for status in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = status.read_text().rsplit(")", 1)[1].split()
        except OSError:  # gone meanwhile
            continue
        if int(fields[1]) == pid and fields[0] != "Z":
            out.append(int(status.parent.name))
    return out


def _alive(pid):
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _poll(condition, timeout, what):
    end = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > end:
            pytest.fail(f"{what}: not within {timeout} s")
        time.sleep(0.05)


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM])
def test_figure_workers_die_with_the_main_process(tmp_path, sig):
    """Issue 20: a SIGTERM or SIGKILL of the main process left its two figure workers alive
    (600 s later), holding the caller's stdout so that reading it to the end never returned.
    The main process is held in a stand-in compiler (after the pool started) and killed."""
    marker = tmp_path / "compiling"
    fake = tmp_path / "slowcc"
    fake.write_text(
        '#!/bin/sh\nif [ "$1" = "--version" ]; then echo "slowcc 1.0"; exit 0; fi\n'
        f'echo $$ > "{marker}.tmp" && mv "{marker}.tmp" "{marker}"\nexec sleep 60\n'
    )
    fake.chmod(fake.stat().st_mode | stat.S_IXUSR)
    proc = subprocess.Popen(
        [*CLI, str(TINY), "--analyze-only", "-o", str(tmp_path / "out")],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=env(tmp_path, CASADI_PM_CODEGEN="1", CC=str(fake), CASADI_PM_FIGURE_WORKERS="2"),
    )
    workers = []
    try:
        _poll(lambda: marker.exists() or proc.poll() is not None, 60, "the compiler start")
        assert proc.poll() is None, proc.communicate()
        workers = [c for c in _children(proc.pid) if c != int(marker.read_text())]
        assert workers  # sh or sleep is the compiler; the others are the figure pool's forks
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=20)  # returns only once nobody holds the pipes
        _poll(lambda: not any(_alive(w) for w in workers), 10, "the figure workers' end")
        if sig == signal.SIGTERM:  # handled: the run's cleanup, one line
            assert proc.returncode == 130, err
            assert our_lines(err.decode()) == ["pm-optimize: interrupted (by SIGTERM)"]
    finally:
        if proc.poll() is None:
            proc.kill()
        for pid in workers + ([int(marker.read_text())] if marker.exists() else []):  # a failed test's leftovers
            if _alive(pid):
                with contextlib.suppress(ProcessLookupError):
                    os.kill(pid, signal.SIGKILL)


@pytest.mark.skipif(not Path("/proc/self/maps").exists(), reason="reads /proc")
def test_ctrl_c_while_importing(tmp_path):
    """Issue 20: a Ctrl-C in the first fraction of a second (NumPy, CasADi being imported)
    gave a KeyboardInterrupt traceback and rc -2.  The signal is sent once NumPy's library
    shows in the process's memory map."""
    proc = subprocess.Popen(
        [*CLI, str(TINY), "--analyze-only", "--no-plots", "-o", str(tmp_path / "out")],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env(tmp_path),
    )

    def importing():
        try:
            return "numpy" in Path(f"/proc/{proc.pid}/maps").read_text() or proc.poll() is not None
        except OSError:
            return True

    _poll(importing, 30, "numpy's import")
    code, _, err = interrupted(proc)
    assert code == 130, err
    assert our_lines(err) == ["pm-optimize: interrupted"]


def test_ctrl_c_after_the_results_were_written(tmp_path):
    """Issue 20: a Ctrl-C right after "wrote ..." (the interpreter shutting down) gave a
    traceback and rc -2.  A site hook (the first atexit handler, hence the last to run)
    holds the shutdown until the signal came."""
    site = tmp_path / "site"
    site.mkdir()
    (site / "sitecustomize.py").write_text(
        "import atexit, os, time\n"
        "def _hold():\n"
        "    os.write(2, b'shutting down\\n')\n"
        "    time.sleep(30)\n"
        "atexit.register(_hold)\n"
    )
    proc = subprocess.Popen(
        [*CLI, str(TINY), "--analyze-only", "--no-plots", "-o", str(tmp_path / "out")],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=env(tmp_path, PYTHONPATH=os.pathsep.join([str(site), os.environ.get("PYTHONPATH", "")])),
    )
    seen, end = b"", time.monotonic() + 90
    while b"shutting down" not in seen:  # stderr: the hook's line, after run() returned
        if time.monotonic() > end or proc.poll() is not None:
            proc.kill()
            pytest.fail(f"the shutdown was not reached: {seen.decode(errors='replace')}")
        ready, _, _ = select.select([proc.stderr], [], [], 0.5)
        if ready:
            seen += os.read(proc.stderr.fileno(), 65536)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=20)
    err = (seen + err).decode(errors="replace")
    assert "wrote " in out.decode()
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "Exception ignored" not in err, err
    assert [line for line in err.splitlines() if line.startswith("pm-optimize:")] == ["pm-optimize: interrupted"], err
