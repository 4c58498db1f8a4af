"""A pose the continuation cannot reach is named by its number and the pose it came from,
not only by an intermediate q the user never wrote (trial 11, finding 6: a 3-RRR crank
turned to 90 deg, out of the distal links' reach)."""

import re

import yaml

from casadi_pm.cli.optimize import main

# a new user's 3-RRR XY-theta stage (trial 11), its poses from his own inverse kinematics
STAGE = {
    "name": "micro_3rrr",
    "model": "planar_3rrr",
    "units": {"length": "mm", "angle": "deg"},
    "planar_3rrr": {
        "base": [[f"60*cos(pi/2 + {k}*2*pi/3)", f"60*sin(pi/2 + {k}*2*pi/3)"] for k in range(3)],
        "platform": [[f"20*cos(pi/2 + {k}*2*pi/3)", f"20*sin(pi/2 + {k}*2*pi/3)"] for k in range(3)],
        "proximal": 40,
        "distal": 45,
    },
    "platform": {"point": [0, 0, 0]},
    "poses": [
        {"q": [-21.542, 98.458, 218.458]},  # (0, 0, 0)
        {"q": [-17.363, 93.893, 218.679]},  # (3, 0, 0)
        {"q": [90, 98.458, 218.458]},  # the first crank turned 111.5 deg: out of reach
    ],
    "objective": {"kind": "precision", "rows": ["X", "Y"]},
    "assembly": {"seed": 1, "platform_point": [0, 0, 0]},
}


def test_an_unreachable_pose_is_named_with_the_pose_it_came_from(tmp_path, capsys):
    path = tmp_path / "stage.yaml"
    path.write_text(yaml.safe_dump(STAGE))
    assert main([str(path), "--analyze-only", "--quiet", "-o", str(tmp_path / "out")]) == 3
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert "pose 3 could not be reached from pose 2 by continuation" in err, err
    assert re.search(r"step \d+ of 20 of the way: direct kinematics did not converge", err), err
    assert not (tmp_path / "out" / "result.json").exists()
