"""A design at a serial singularity is said (output/report_warnings.py): a new user's Delta
(trial 13) optimised over a task-space grid put two arms exactly stretched at workspace
corners (dX/dq loses rank there, which the precision objective rewards) and reported
Solve_Succeeded without a word; re-analysed at its printed design it did not reach them."""

import numpy as np
import yaml

import casadi_pm
from casadi_pm.cli.optimize import main
from casadi_pm.output.report_warnings import SERIAL_CONDITION

# trial 13's pick-and-place Delta, as the user wrote it (mm)
DELTA = {
    "name": "delta_pick",
    "model": "delta",
    "units": {"length": "mm"},
    "design": {
        "base_radius": {"initial": 150, "lower": 80, "upper": 250},
        "crank": {"initial": 250, "lower": 150, "upper": 350},
        "rod": {"initial": 600, "lower": 400, "upper": 900},
    },
    "delta": {"base_radius": "base_radius", "platform_radius": 40, "crank": "crank", "rod": "rod", "rod_spacing": 50},
    "platform": {"point": [0, 0, 0]},
    "poses": [],
    "workspace": {"grid": {"x": [-70, 70, 3], "y": [-70, 70, 3], "z": [-650, -450, 3]}},
}


def test_a_stretched_arm_at_the_optimum_is_said(tmp_path, capsys):
    path = tmp_path / "delta_pick.yaml"
    path.write_text(yaml.safe_dump(DELTA))
    out = tmp_path / "out"
    assert main([str(path), "--no-plots", "--quiet", "-o", str(out)]) == 0
    err = capsys.readouterr().out  # the summary and its warnings go to stdout
    assert "The final design is at a serial singularity at pose" in err, err
    assert "serial singularity" in (out / "report.md").read_text()
    # independently: the smallest singular value of the final Jacobians, from result.json
    result = casadi_pm.read_result(out)
    conds = []
    for pose in result["poses"]:
        mode = pose["final"]["modes"][pose["final"]["selected_mode"]]
        sv = np.linalg.svd(np.asarray(mode["jacobian"], float), compute_uv=False)
        conds.append(sv[0] / sv[-1])
    flagged = [k + 1 for k, c in enumerate(conds) if c > SERIAL_CONDITION]
    assert flagged and all(f"pose {k} (cond" in err for k in flagged)
    assert sorted(conds)[len(conds) // 2] < 1e4  # the other poses are well-conditioned: only the corners
