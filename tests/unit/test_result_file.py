"""result.json + poses.npz (casadi_pm/output/io.py): read back, they are ``Result.to_dict()``
as JSON reads it (the independent path: json.dumps of the typed record's to_dict)."""

import copy
import json
import zipfile
from pathlib import Path

import numpy as np
import pytest

import casadi_pm
from casadi_pm.output.io import MODE_COLUMNS, POSES_FILE, write_result

PAPER = Path(__file__).resolve().parents[2] / "problems" / "paper_example.yaml"


@pytest.fixture(scope="module")
def analysed():
    return casadi_pm.analyze(casadi_pm.load_problem(PAPER))


def as_json(result) -> dict:
    return json.loads(json.dumps(result.to_dict()))


def test_the_files_read_back_are_the_record(analysed, tmp_path):
    write_result(tmp_path, analysed)
    written = json.loads((tmp_path / "result.json").read_text())
    modes = written["poses"][0]["initial"]["modes"]
    assert written["schema_version"] == 3 and len(modes) == len(analysed.poses[0].initial.modes) > 1
    assert written["pose_arrays"]["file"] == POSES_FILE and written["pose_arrays"]["rows"] == len(modes)
    assert set(written["pose_arrays"]["columns"]) == set(MODE_COLUMNS)
    assert not set(MODE_COLUMNS) & set(modes[0]) and [m["row"] for m in modes] == list(range(len(modes)))
    with np.load(tmp_path / POSES_FILE) as z:  # the arrays themselves, bit for bit
        for j, mode in enumerate(analysed.poses[0].initial.modes):
            assert np.array_equal(z["jacobian"][j], mode.jacobian)
            assert np.array_equal(z["joint_centres"][j], [mode.joint_centres.base, mode.joint_centres.platform])
            assert list(z["actuators"][j]) == list(mode.actuators.values())
    assert casadi_pm.read_result(tmp_path) == as_json(analysed)
    assert casadi_pm.read_result(tmp_path / "result.json") == as_json(analysed)


def test_the_same_result_gives_the_same_bytes(analysed, tmp_path):
    write_result(tmp_path / "a", analysed)
    write_result(tmp_path / "b", analysed)
    for name in ("result.json", POSES_FILE):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()
    assert zipfile.ZipFile(tmp_path / "a" / POSES_FILE).testzip() is None


def test_non_finite_values_and_ragged_fields_survive(analysed, tmp_path):
    result = copy.deepcopy(analysed)
    modes = result.poses[0].initial.modes
    modes[0].driving_forces = np.array([np.inf, -np.inf, np.nan] + [1.5] * (len(modes[0].driving_forces) - 3))
    modes[1].jacobian = modes[1].jacobian[:3]  # another shape: the column stays in result.json
    name = next(iter(modes[2].joints))
    modes[2].joints = {**modes[2].joints, "extra": 1.0}  # other keys: that column stays too
    write_result(tmp_path, result)
    written = json.loads((tmp_path / "result.json").read_text())
    columns = written["pose_arrays"]["columns"]
    assert "jacobian" not in columns and "joints" not in columns and "driving_forces" in columns
    assert written["poses"][0]["initial"]["modes"][1]["jacobian"] == modes[1].jacobian.tolist()
    back = casadi_pm.read_result(tmp_path)
    assert back == as_json(result)
    assert back["poses"][0]["initial"]["modes"][0]["driving_forces"][:3] == ["inf", "-inf", "nan"]
    assert back["poses"][0]["initial"]["modes"][2]["joints"][name] == modes[2].joints[name]


def test_a_schema_2_file_is_read_as_it_is(tmp_path):
    old = {"schema_version": 2, "poses": [{"q": [1.0], "initial": {"modes": [{"jacobian": [[1.0]]}]}}]}
    (tmp_path / "result.json").write_text(json.dumps(old))
    assert casadi_pm.read_result(tmp_path) == old
