"""result.json's angles follow the problem file's angle unit (results/written_units.py): the
same 6-RUS workspace written in degrees and in radians, analysed, gives the same radians
inside, and the degree file's result.json has every Euler angle, crank angle, revolute joint
and stroke bound equal to the radian file's times 180/pi; angles_in_radians reads it back."""

import math

import numpy as np
import pytest

import casadi_pm
from casadi_pm.results.written_units import angles_in_radians

DEG_SECTION = {"base_radius": 150.0, "platform_radius": 100.0, "crank": 40.0, "rod": 200.0}
DEG_ANGLES = {"base_half_angle": 12.0, "platform_half_angle": 35.0, "crank_beta": 10.0}
POSES_DEG = [
    {"point": [5.0, -4.0, 190.0], "euler": [4.0, -3.0, 2.0]},
    {"point": [-8.0, 6.0, 196.0], "euler": [0, 5, 0]},
]
STROKE_DEG = [[-60.0, 60.0]] * 6


def problem(degrees: bool) -> dict:
    f = (lambda v: v) if degrees else math.radians
    return {
        "name": "rus_units",
        "model": "rus_hexapod",
        "units": {"length": "mm", "angle": "deg" if degrees else "rad"},
        "rus_hexapod": {**DEG_SECTION, **{k: f(v) for k, v in DEG_ANGLES.items()}},
        "poses": [{"point": p["point"], "euler": [f(v) for v in p["euler"]]} for p in POSES_DEG],
        "constraints": {"stroke": [[f(lo), f(hi)] for lo, hi in STROKE_DEG]},
    }


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    out = {}
    for tag, degrees in (("deg", True), ("rad", False)):
        folder = tmp_path_factory.mktemp(tag)
        casadi_pm.analyze(casadi_pm.load_problem(problem(degrees)), outdir=folder, plots=False, view=False)
        out[tag] = casadi_pm.read_result(folder)  # result.json with poses.npz put back
    return out


def modes(result):
    return [m for pose in result["poses"] for m in pose["initial"]["modes"]]


def test_the_degree_files_angles_are_the_radian_files_times_180_over_pi(written):
    deg, rad = written["deg"], written["rad"]
    k = 180 / math.pi
    assert deg["value_units"]["euler"] == "deg" and set(deg["value_units"]["actuators"].values()) == {"deg"}
    assert set(deg["value_units"]["joints"].values()) == {"deg"} and "in deg" in deg["units_note"]
    assert rad["value_units"]["euler"] == "rad" and "unit" not in modes(rad)[0]["euler"]
    for a, b in zip(deg["poses"], rad["poses"]):
        assert np.allclose(a["q"], np.multiply(b["q"], k), rtol=1e-12, atol=1e-12)
    for a, b in zip(modes(deg), modes(rad)):
        assert a["euler"]["unit"] == "deg"
        for e in ("phi", "psi", "theta"):
            assert a["euler"][e] == pytest.approx(b["euler"][e] * k, rel=1e-12, abs=1e-12)
        for group in ("actuators", "joints"):
            assert a[group].keys() == b[group].keys()
            assert np.allclose(list(a[group].values()), np.multiply(list(b[group].values()), k), rtol=1e-12)
        assert np.allclose(a["platform_point"], b["platform_point"], atol=1e-9)  # lengths: as they are
        assert np.allclose(a["jacobian"], b["jacobian"], rtol=1e-9, atol=1e-9)  # per radian in both
    worst_deg, worst_rad = deg["objective"]["worst_pose"]["initial"], rad["objective"]["worst_pose"]["initial"]
    assert worst_deg["euler"]["phi"] == pytest.approx(worst_rad["euler"]["phi"] * k, rel=1e-12, abs=1e-12)
    assert np.allclose(deg["constraints"]["stroke"], STROKE_DEG, rtol=1e-12)
    assert np.allclose(rad["constraints"]["stroke"], np.radians(STROKE_DEG), rtol=1e-12)


def test_the_degree_files_euler_angles_are_the_poses_as_written(written):
    for pose, mode in zip(POSES_DEG, (p["initial"]["modes"][0] for p in written["deg"]["poses"])):
        e = mode["euler"]
        assert np.allclose([e["phi"], e["psi"], e["theta"]], pose["euler"], atol=1e-9)


def test_angles_in_radians_reads_the_degree_file_back_as_the_radian_one(written):
    back, rad = angles_in_radians(written["deg"]), written["rad"]
    for a, b in zip(modes(back), modes(rad)):
        assert "unit" not in a["euler"]
        assert np.allclose(
            [a["euler"][e] for e in ("phi", "psi", "theta")],
            [b["euler"][e] for e in ("phi", "psi", "theta")],
            atol=1e-14,
        )
        assert np.allclose(list(a["joints"].values()), list(b["joints"].values()), atol=1e-14)
    assert np.allclose(back["constraints"]["stroke"], rad["constraints"]["stroke"], atol=1e-15)
    assert angles_in_radians(rad)["poses"] == rad["poses"]  # radians already: unchanged


def test_the_report_reads_the_crank_angles_in_degrees(written, tmp_path):
    folder = tmp_path / "out"
    casadi_pm.analyze(casadi_pm.load_problem(problem(True)), outdir=folder, plots=False, view=False)
    report = (folder / "report.md").read_text()
    q = written["deg"]["poses"][0]["q"]
    assert f"q = ({', '.join(f'{v:.6g}' for v in q)}) deg" in report
    assert "Stroke limits: [-60, 60]" in report
