"""Lower-mobility closures in the DH front end (model/frontends.check_closure_rank) and
the task space ``platform.dof``: what is accepted, what is refused and how it is said."""

import pytest

import casadi_pm
from casadi_pm.errors import ProblemError
from casadi_pm.model import build_model
from casadi_pm.spec import planar_3rpr

TRIANGLE = {"base": [[0, 0], [10, 0], [3, 10]], "platform": [[0, 0], [4, 0], [2, 2]]}


def rpr(**extra):
    data = {"model": "planar_3rpr", "planar_3rpr": dict(TRIANGLE), "poses": [{"q": [7.0, 5.0, 5.0]}]}
    data.update(extra)
    return data


def as_dh(data, equations=None):
    """The template's DH-loop problem, its loops bare lists (None) or declared."""
    out = planar_3rpr.expand(data)
    bare = [loop["matrices"] for loop in out["loops"]]
    out["loops"] = bare if equations is None else [{"matrices": m, "equations": equations} for m in bare]
    return out


def test_declared_planar_loops_keep_their_rows():
    model = build_model(casadi_pm.load_problem(rpr()))
    assert model.closure_labels == tuple(f"loop {i} {r}" for i in (1, 2) for r in ("t_x", "t_y", "g_z"))
    assert model.closure_jacobian[0].shape == (6, 6)


def test_rows_declared_by_name_are_the_planar_ones():
    data = as_dh(rpr())
    data["loops"] = [{"matrices": m, "equations": ["g_z", "t_x", "t_y"]} for m in data["loops"]]
    model = build_model(casadi_pm.load_problem(data))
    assert model.closure_labels == tuple(f"loop {i} {r}" for i in (1, 2) for r in ("t_x", "t_y", "g_z"))


def test_bare_loops_are_reduced_to_six_independent_rows():
    model = build_model(casadi_pm.load_problem(as_dh(rpr())))
    assert model.closure.numel() == 6 and len(model.closure_labels) == 6
    # z, and the rotations about x and y, of a planar loop are identically zero: never chosen
    assert all(lab.endswith(("t_x", "t_y", "g_z")) for lab in model.closure_labels)


def test_all_equations_declared_on_a_planar_loop_is_refused_with_what_was_found():
    with pytest.raises(ProblemError) as err:
        build_model(casadi_pm.load_problem(as_dh(rpr(), "all")))
    msg = str(err.value)
    assert "12 closure equations but 6 passive joints" in msg
    assert "generic rank 6 (loop 1: rank 3 of 6, loop 2: rank 3 of 6)" in msg


def test_spherical_rows_of_a_planar_loop_are_dependent():
    """g_x and g_y of a planar loop are zero: declared spherical, the loops have rank 2 of 6."""
    with pytest.raises(ProblemError, match=r"rank-deficient: generic rank 2 for 6 unknowns"):
        build_model(casadi_pm.load_problem(as_dh(rpr(), "spherical")))


def test_a_dropped_constant_row_must_vanish():
    """A planar loop lifted by a constant s never closes: its z row, dropped as redundant, says so."""
    data = as_dh(rpr())
    data["matrices"]["M_1_ax"]["s"] = 0.25
    with pytest.raises(ProblemError, match=r"loops\[0\]: loop 1 t_z is 0.25 whatever the joints"):
        build_model(casadi_pm.load_problem(data))


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (
            {"loops": [{"matrices": ["M_1_ax"], "equations": "planar"}]},
            "loops[0].matrices: expected a list of at least 2",
        ),
        (
            {"loops": [{"matrices": ["M_1_ax", "M_1_ay"], "equations": "flat"}]},
            "loops[0].equations: expected one of planar, spherical, all or a list of t_x, t_y, t_z, g_x, g_y, g_z, "
            "found 'flat'",
        ),
        ({"loops": [{"equations": "planar"}]}, "loops[0].matrices: required key is missing"),
        (
            {"loops": [{"matrices": ["M_1_ax", "M_1_ay"], "equations": ["t_x", "r_z"]}]},
            "loops[0].equations[1]: expected one of t_x, t_y, t_z, g_x, g_y, g_z, found 'r_z'",
        ),
        (
            {"loops": [{"matrices": ["M_1_ax", "M_1_ay"], "equations": ["t_x", "t_x"]}]},
            "loops[0].equations[1]: 't_x' is listed twice",
        ),
    ],
)
def test_loop_declaration_errors_name_the_key(edit, message):
    data = as_dh(rpr())
    data.update(edit)
    with pytest.raises(ProblemError) as err:
        casadi_pm.load_problem(data)
    assert str(err.value).startswith(message)


def test_dof_sets_the_default_objective_rows():
    problem = casadi_pm.load_problem(rpr())
    assert problem.platform.dof == ("X", "Y", "phi")
    assert problem.objective.rows == ("X", "Y")
    with_phi = casadi_pm.load_problem(rpr(objective={"rows": ["X", "phi"], "characteristic_length": 2.0}))
    assert with_phi.objective.rows == ("X", "phi")


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        ({"objective": {"rows": ["X", "Z"]}}, "objective.rows[1]: 'Z' is not a degree of freedom of the platform"),
        ({"platform": {"dof": ["x", "y"]}}, "platform.dof: 2 degrees of freedom for 3 actuators"),
        ({"platform": {"dof": ["x", "y", "yaw"]}}, "platform.dof[2]: expected one of X, Y, Z, phi, psi, theta"),
        ({"platform": {"dof": ["x", "X", "phi"]}}, "platform.dof[1]: 'X' is listed twice"),
        ({"platform": {"euler": "zxz"}}, "platform.euler: a planar platform turns about z only"),
        (
            {"planar_3rpr": {"base": [[0, 0], [1, 0]], "platform": [[0, 0]] * 3}},
            "planar_3rpr.base: expected a list of 3 points",
        ),
        ({"planar_3rpr": {**TRIANGLE, "actuators": ["r1", "r2", "3r"]}}, "planar_3rpr.actuators[2]"),
        ({"joints": ["a"]}, "joints: unknown key"),
    ],
)
def test_task_space_and_template_errors_name_the_key(edit, message):
    with pytest.raises(ProblemError) as err:
        casadi_pm.load_problem(rpr(**edit))
    assert str(err.value).startswith(message)
