"""pm-calibrate on a family (model: planar_3rrr, a degree file): measurements of a built machine
simulated by the NumPy oracle (tests/planar_3rrr_oracle.py) with proximal links 0.1 mm longer
than drawn; the crank angles written in degrees as in poses[].q; the calibrated file is the
template's DH loops and loads."""

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from planar_3rrr_oracle import pose

import casadi_pm
from casadi_pm.calibration_api import calibrate

PROBLEM = Path(__file__).resolve().parents[2] / "problems" / "planar_3rrr.yaml"
ANGLES = (math.pi / 2, 7 * math.pi / 6, 11 * math.pi / 6)
BASE = [[250 * math.cos(a), 250 * math.sin(a)] for a in ANGLES]
PLATFORM = [[60 * math.cos(a), 60 * math.sin(a)] for a in ANGLES]
DEVIATION = 0.1  # mm on every proximal link


def test_a_longer_proximal_link_is_identified_from_oracle_measurements(tmp_path):
    data = yaml.safe_load(PROBLEM.read_text())
    rng = np.random.default_rng(5)
    qs = [p["q"] for p in data["poses"]]
    qs += [[v + rng.uniform(-3, 3) for v in q] for q in qs for _ in range(2)]  # deg
    nominal = casadi_pm.analyze(casadi_pm.load_problem({**data, "poses": [{"q": q} for q in qs]}))
    rows = []
    for q, rec in zip(qs, nominal.poses):
        m = rec.initial.selected
        guess = (m.platform_point[0], m.platform_point[1], m.euler.phi)
        x, y, phi = pose(BASE, PLATFORM, 170.0 + DEVIATION, 150.0, np.radians(q), guess)
        rows.append([*q, x, y, 0.0, phi, 0.0, 0.0])
    csv = tmp_path / "measured.csv"
    csv.write_text("q_1,q_2,q_3,x,y,z,phi,psi,theta\n" + "\n".join(",".join(f"{v:.15g}" for v in r) for r in rows))
    result = calibrate(str(PROBLEM), str(csv), parameters="R1_A.a,W2_E.a,W3_E.a", outdir=tmp_path / "out")
    est = dict(zip(result.parameters, result.estimate))
    # leg 1's proximal link is R1_A.a; legs 2 and 3 are walked back: their W<k>_E.a is -proximal
    assert est["R1_A.a"] == pytest.approx(DEVIATION, abs=1e-7)
    assert est["W2_E.a"] == pytest.approx(-DEVIATION, abs=1e-7)
    assert est["W3_E.a"] == pytest.approx(-DEVIATION, abs=1e-7)
    calibrated = yaml.safe_load((tmp_path / "out" / "calibrated.yaml").read_text())
    assert calibrated["model"] == "dh_loops" and calibrated["units"]["angle"] == "rad"
    problem = casadi_pm.load_problem(calibrated)
    assert np.allclose(problem.poses[0].q, np.radians(qs[0]))
