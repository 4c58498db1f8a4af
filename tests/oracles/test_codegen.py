"""Generated C against CasADi's virtual machine, the compile cache, and the C export."""

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from casadi_pm import api
from casadi_pm.codegen import cache
from casadi_pm.numeric.kinematics import Kinematics

TESTS = Path(__file__).resolve().parents[1]
needs_cc = pytest.mark.skipif(cache.find_compiler() is None, reason="no C compiler on this machine")


@needs_cc
def test_generated_kinematics_equal_virtual_machine(paper_analyzer, paper_initial):
    p, poses = paper_initial
    kin_c = paper_analyzer.kin
    assert kin_c.backend.startswith("generated C")
    kin_vm = Kinematics(paper_analyzer.functions, codegen=False)
    conf = poses[0].configuration
    rng = np.random.default_rng(5)
    for _ in range(5):
        th = rng.uniform(-np.pi, np.pi, conf.theta.size)
        q = conf.q + rng.normal(0, 0.1, conf.q.size)
        pd = p + rng.normal(0, 0.05, p.size)
        for name in ("closure_newton", "platform_pose", "platform_jacobian", "loop_products"):
            for a, b in zip(kin_c.num[name](th, q, pd), kin_vm.num[name](th, q, pd)):
                assert np.allclose(a, b, rtol=1e-12, atol=1e-12), name
        # FK Newton from a nearby start (where it converges) must agree too
        th0 = conf.theta + rng.normal(0, 0.01, conf.theta.size)
        a, b = kin_c.num["fk_newton"](th0, conf.q, p), kin_vm.num["fk_newton"](th0, conf.q, p)
        assert np.allclose(a[0], b[0], rtol=1e-12, atol=1e-12) and a[1][0, 0] < 1e-12


@needs_cc
@pytest.mark.skipif(shutil.which("make") is None, reason="make not installed")
def test_exported_c_matches_python(tmp_path, paper_problem, paper_analyzer, paper_initial):
    p, poses = paper_initial
    out = api.export(paper_problem, tmp_path / "export")
    header = (out / "casadi_pm_export.h").read_text()  # the units the numbers below are in, stated
    assert "* m, the problem file's length unit" in header and "in RADIANS" in header
    env = dict(os.environ, CFLAGS="-O0")  # the numbers, not the optimiser, are under test: -O2 costs ~10 s here
    subprocess.run(["make", "-s"], cwd=out, check=True, env=env, capture_output=True)
    conf = poses[0].configuration
    kin = paper_analyzer.kin
    for dq in (np.zeros(6), np.array([0.05, -0.03, 0.02, 0.04, -0.05, 0.01])):
        q = conf.q + dq
        run = subprocess.run(
            [str(out / "pm_example"), *(f"{v:.17g}" for v in q)], capture_output=True, text=True, check=True
        )
        rows = {}
        for line in run.stdout.splitlines():
            key, *vals = line.split()
            rows.setdefault(key, []).append([float(v) for v in vals])
        ref = kin.continuation(q, p, conf.theta, conf.q, steps=5) if dq.any() else conf
        point, rot, eul = kin.pose(ref.theta, ref.q, p)[:3]
        assert rows["residual"][0][0] < 1e-12
        assert np.allclose(rows["point"][0], point, atol=1e-12)
        assert np.allclose(rows["euler"][0], eul, atol=1e-12)
        assert np.allclose(np.array(rows["rotation"]), rot, atol=1e-12)
        assert np.allclose(np.array(rows["jacobian"]), kin.jacobian(ref.theta, ref.q, p), atol=1e-11)
