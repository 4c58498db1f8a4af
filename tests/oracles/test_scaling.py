"""Scale-free numerics (casadi_pm/design/scaling.py): the same problem written in metres and
in millimetres gives the same design, scaled, in (nearly) the same IPOPT iterations.

The reference for every comparison is the other unit's own solve: a design variable that
is a length must come out 1000 times larger in millimetres, an angle equal, the objective
(dX/dq, a ratio of lengths) equal.  The millimetre files are the metre files with every
length multiplied by 1000 (checked here number by number, so a typo cannot make the test
pass or fail for the wrong reason).
"""

import copy
from pathlib import Path

import numpy as np
import paper_pins
import pytest
import yaml

import casadi_pm
from casadi_pm.design import scaling
from casadi_pm.numeric.analysis import Analyzer
from tests.support import solve

ROOT = Path(__file__).resolve().parents[2]
H811_M, H811_MM = ROOT / "tests/problems/h811_m.yaml", ROOT / "tests/problems/h811_mm.yaml"
PAPER = ROOT / "problems/paper_example.yaml"


def _small(data):
    """The CI copy of the 189-pose H-811 workspace: a 2 x 2 x 2 grid times 3 orientations."""
    data = copy.deepcopy(data)
    for k in "xyz":
        data["workspace"]["grid"][k][2] = 2
    ors = data["workspace"]["orientations"]
    data["workspace"]["orientations"] = [ors[0], ors[2], ors[5]]
    return data


def _lengths_times(data, factor):
    """The H-811 mapping with every length multiplied by ``factor`` (angles unchanged)."""
    d = copy.deepcopy(data)
    pr = d["design"]["platform_radius"]
    d["design"]["platform_radius"] = {k: v * factor for k, v in pr.items()}
    d["hexapod"]["layout"]["base_radius"] *= factor
    d["platform"]["point"] = [v * factor for v in d["platform"]["point"]]
    d["workspace"]["grid"] = {k: [lo * factor, hi * factor, n] for k, (lo, hi, n) in d["workspace"]["grid"].items()}
    c = d["constraints"]
    c["stroke"] = [[lo * factor, hi * factor] for lo, hi in c["stroke"]]
    c["interference"]["d_min"] *= factor
    c["leg_clearance"] = {
        k: (v * factor if k in ("radius", "clearance", "smoothing") else v) for k, v in c["leg_clearance"].items()
    }
    d["accuracy"]["actuator_resolution"] *= factor
    return d


def _numbers(node):
    if isinstance(node, dict):
        return [x for k in sorted(node) if k not in ("name", "description") for x in _numbers(node[k])]
    if isinstance(node, list):
        return [x for v in node for x in _numbers(v)]
    return [node]


def test_millimetre_file_is_the_metre_file_times_1000():
    metres, millimetres = yaml.safe_load(H811_M.read_text()), yaml.safe_load(H811_MM.read_text())
    expected = _numbers(_lengths_times(metres, 1000.0))
    found = _numbers(millimetres)
    assert len(expected) == len(found)
    for e, f in zip(expected, found):
        assert f == pytest.approx(e, rel=1e-12) if isinstance(e, float) else f == e


def test_dimensions_follow_where_names_enter():
    paper = casadi_pm.load_problem(PAPER)
    dims = scaling.dimensions(paper)
    assert dims["a_1_12"] == dims["a_3_12"] == 1  # an a field, and a parameter equal to it
    assert dims["alpha_16"] == dims["alpha_1_12"] == dims["alpha_36"] == 0
    assert all(dims[j] == 0 for j in paper.joints) and all(dims[q] == 1 for q in paper.actuators)
    as_hexapod = casadi_pm.load_problem(ROOT / "tests/problems/paper_as_hexapod.yaml")
    dims = scaling.dimensions(as_hexapod)  # alpha_16 inside sin() of a joint coordinate: an angle
    assert (dims["a_1_12"], dims["alpha_16"], dims["alpha_1_12"]) == (1, 0, 0)


def test_mixed_dimension_is_refused_and_said_once(capsys):
    data = yaml.safe_load(PAPER.read_text())
    data["matrices"]["A_16"]["s"] = "0.5 + alpha_16"  # alpha_16 now a length and an angle
    problem = casadi_pm.load_problem(data)
    with pytest.raises(scaling.MixedDimension, match="alpha_16"):
        scaling.dimensions(problem)
    scaling._said.clear()
    for _ in range(2):
        assert scaling.reduction(problem, None, None, length=1000.0) is None
    err = capsys.readouterr().err
    assert err.count("solved unscaled") == 1 and "alpha_16" in err


def test_scaled_problems_of_metres_and_millimetres_coincide():
    """The dimensionless problems of the two files are the same problem: their NLPs agree at the start, bit for bit."""
    import casadi as ca

    from casadi_pm.design.nlp import DesignNLP

    out = []
    for path in (H811_M, H811_MM):
        problem = casadi_pm.load_problem(_small(yaml.safe_load(path.read_text())))
        an = Analyzer(problem)
        confs = [pa.configuration for pa in an.analyze_design(np.asarray(problem.design_initial, float))]
        scaled = scaling.ScaledDesign.of(problem, an.kin, confs[0])
        assert scaled.scaling.length == (0.1 if path == H811_M else 100.0)
        nlp = DesignNLP(scaled.problem, scaled.functions, codegen=False)
        x0 = nlp.pack(*scaled.start(problem, problem.design_initial, confs))
        g = np.asarray(ca.Function("g", [nlp.x], [nlp.g])(x0)).ravel()
        out.append((x0, nlp.lbx, nlp.ubx, g, nlp.lbg, nlp.ubg))
    # the same bits: the file's numbers have their decimal point moved (0.07 -> 0.7 <- 70) and the
    # start is solved again in the dimensionless problem from 9 decimals (scaling.ScaledDesign.start)
    for a, b in zip(*out):
        assert np.array_equal(a, b)


@pytest.fixture(scope="module")
def h811_solves():
    out = {}
    for path in (H811_M, H811_MM):
        problem = casadi_pm.load_problem(_small(yaml.safe_load(path.read_text())))
        result, outcome = solve(problem)
        out[path] = problem, result, outcome
    return out


def test_hexapod_in_metres_and_millimetres_gives_the_same_design(h811_solves):
    (pm, rm, om), (_, rmm, omm) = h811_solves[H811_M], h811_solves[H811_MM]
    assert om.solution.success and omm.solution.success
    scale = np.array([1000.0, 1.0, 1.0])  # platform_radius is a length, the spacings angles
    assert np.allclose(omm.design, om.design * scale, rtol=1e-6, atol=0)
    assert omm.objective == pytest.approx(om.objective, rel=1e-6)
    assert rmm.objective.initial == pytest.approx(rm.objective.initial, rel=1e-12)
    assert omm.solution.t == pytest.approx(om.solution.t, rel=1e-6)
    it_m, it_mm = om.solution.iterations, omm.solution.iterations
    assert abs(it_m - it_mm) <= 0.1 * max(it_m, it_mm), (it_m, it_mm)
    # the solved poses mapped back: actuators are lengths, joints x/y/z lengths, angles equal
    units = np.array([1000.0] * 3 + [1.0] * 3)  # pose_x, pose_y, pose_z; yaw, pitch, roll
    for k in (0, pm.n_poses - 1):
        assert np.allclose(omm.solution.qs[k], 1000 * om.solution.qs[k], rtol=1e-6)
        assert np.allclose(omm.solution.thetas[k], om.solution.thetas[k] * units, rtol=1e-6, atol=1e-9)


def _paper_times(factor):
    """The paper's example with every length (s and a fields, a_1_12, q, d_min) times ``factor``."""

    def times(v):  # as the number would be written in the file (2200, not 2.2 * 1000 = 2200.0000000000005)
        return round(v * factor, 9)

    d = yaml.safe_load(PAPER.read_text())
    d["name"] = "paper_example_scaled"
    d["design"]["a_1_12"] = {k: times(v) for k, v in d["design"]["a_1_12"].items()}
    for m in d["matrices"].values():
        if isinstance(m.get("s"), (int, float)):
            m["s"] = times(m["s"])
    d["poses"] = [{"q": [times(v) for v in pose["q"]]} for pose in d["poses"]]
    d["constraints"]["interference"]["d_min"] = times(d["constraints"]["interference"]["d_min"])
    return d


def test_paper_example_in_millimetres_gives_the_same_optimum():
    _, metres = solve(casadi_pm.load_problem(_paper_times(1.0)))
    _, millimetres = solve(casadi_pm.load_problem(_paper_times(1000.0)))
    assert metres.solution.success and millimetres.solution.success
    assert metres.objective == pytest.approx(paper_pins.FINAL_OBJECTIVE, abs=1e-9)
    assert np.allclose(millimetres.design, metres.design * [1000.0, 1.0, 1.0], rtol=1e-6)
    assert millimetres.objective == pytest.approx(metres.objective, rel=1e-6)
    it_m, it_mm = metres.solution.iterations, millimetres.solution.iterations
    assert abs(it_m - it_mm) <= 0.1 * max(it_m, it_mm), (it_m, it_mm)


@pytest.mark.parametrize(
    "objective, load",
    [
        ({"kind": "precision", "rows": ["X", "Y", "Z", "phi"], "characteristic_length": 50.0}, None),
        ({"kind": "force"}, {"force": [300.0, -40.0, 2000.0], "moment": [0.0, 15000.0, -800.0]}),
    ],
)
def test_objective_of_the_dimensionless_problem_maps_back(objective, load):
    """The initial objective analysed in the dimensionless problem, times the reduction's factor,
    is the objective analysed in the file's units (orientation rows with their characteristic
    length; driving forces of a load in N and N mm)."""
    data = _small(yaml.safe_load(H811_MM.read_text()))
    data["objective"] = objective
    if load:
        data["load"] = load
    problem = casadi_pm.load_problem(data)
    reduced = scaling.reduction(problem, None, None, length=70.0)
    assert reduced.length == 100.0 and reduced.force == (1000.0 if load else 1.0)
    scaled = reduced.apply(problem)
    original = casadi_pm.analyze(problem, plots=False).objective.initial
    dimensionless = casadi_pm.analyze(scaled, plots=False).objective.initial
    assert dimensionless * reduced.objective_factor == pytest.approx(original, rel=1e-9)
    assert dimensionless != pytest.approx(original, rel=1e-3) or not load  # forces really were scaled
