"""The constraint records of the typed result (:class:`~.types.Constraints`), re-checked in
NumPy on the analysed configurations, independently of the NLP's CasADi expressions: the
paper's interference rule per actuator pair (:func:`casadi_pm.design.interference.paper_rule_batch`),
the strokes, joint cones (:func:`casadi_pm.design.joint_cones.cone_angles`) and leg
clearance (:func:`casadi_pm.design.clearance.pair_gaps`), vectorised over the poses.
:mod:`.diagnostics` reads these records for the violations; :mod:`.build` puts them in
the result."""

from __future__ import annotations

import math

import numpy as np

from ..design import clearance as _clearance
from ..design import joint_angles as _angles
from ..design import joint_cones as _cones
from ..design.interference import paper_rule_batch
from ..spec.schema import default_pairs
from . import types as T

INTERFERENCE_FORMULATION = "C2: d^2 - d_min^2 (2W - 1) >= 0, W = w(s)w(1-s)w(u)w(1-u), w = smootherstep((x+eps)/eps)"


def interference_settings(problem):
    """(d_min, smoothing) of the problem's interference constraint, (None, None) without one."""
    inter = problem.constraints.interference
    return (inter.d_min if inter else None), (inter.smoothing if inter else None)


def _centres(kin, pa, p):
    """Joint centres (base, platform) of a pose analysis, or None (a singular pose IK did not reach)."""
    frames = _frames(kin, pa, p)
    return None if frames is None else frames[1:]


def constraint_records(problem, kin, per_design) -> T.Constraints:
    """The constraint checks of each analysed design in ``per_design`` ((tag, poses, p),
    initial first): the paper's interference rule, the strokes, joint cones and clearance."""
    d_min, smoothing = interference_settings(problem)
    checks = {tag: _checks(problem, kin, poses, p) for tag, poses, p in per_design}
    records = T.Constraints(
        interference=T.Interference(
            d_min=d_min,
            formulation=INTERFERENCE_FORMULATION,
            smoothing=smoothing,
            initial=checks["initial"],
            final=checks.get("final", []),
        ),
        stroke=[list(s) for s in problem.constraints.stroke] if problem.constraints.stroke else None,
    )
    add_cone_and_clearance(problem, kin, records, per_design)
    return records


def _checks(problem, kin, poses, p) -> list:
    d_min = interference_settings(problem)[0]
    centres = [_centres(kin, pa, p) for pa in poses]
    reached = [k for k, c in enumerate(centres) if c is not None]
    found = interference_checks_for(problem, [centres[k][0] for k in reached], [centres[k][1] for k in reached], d_min)
    out: list = [[] for _ in poses]
    for k, checks in zip(reached, found):
        out[k] = checks
    return out


def interference_checks(problem, base, plat, d_min) -> list:
    """Per pair: the paper's rule evaluated independently in NumPy (one pose)."""
    return interference_checks_for(problem, [base], [plat], d_min)[0]


def interference_checks_for(problem, bases, plats, d_min) -> list:
    """:func:`interference_checks` of many poses (joint centres ``bases[k]``, ``plats[k]``),
    each pair evaluated for all poses at once (:func:`~..design.interference.paper_rule_batch`)."""
    if not bases:
        return []
    base, plat = np.asarray(bases, float), np.asarray(plats, float)  # (poses, legs, 3)
    inter = problem.constraints.interference
    pairs = inter.pairs if inter else default_pairs(base.shape[1])  # never a leg with itself (issue 8)
    rules = [paper_rule_batch(base[:, a], plat[:, a], base[:, b], plat[:, b]) for a, b in pairs]
    out = []
    for k in range(base.shape[0]):
        checks = []
        for (a, b), (d, applies) in zip(pairs, rules):
            dk, ak = float(d[k]), bool(applies[k])
            checks.append(
                T.InterferenceCheck(
                    pair=[a + 1, b + 1],
                    distance=dk,
                    rule_applies=ak,
                    d_min=d_min,
                    satisfied=(not ak) or d_min is None or dk >= d_min - 1e-9,
                )
            )
        out.append(checks)
    return out


# ----------------------------------------------------------------------------- joint cones and leg clearance

CONE_TOL_DEG = 1e-6  # a cone angle within this of its limit is active, beyond it violated
GAP_TOL = 1e-9  # a leg-body gap below clearance - GAP_TOL is a violation


def _frames(kin, pa, p):
    """(rotation, base centres, platform centres) of a pose analysis, or None (no configuration)."""
    if getattr(pa, "singular", None) is not None:
        conf = pa.singular.configuration
        if conf is None:
            return None
    else:
        conf = pa.configuration
    _, rot, _, base, plat = kin.pose(conf.theta, conf.q, p)
    return np.asarray(rot, float), np.asarray(base, float), np.asarray(plat, float)


def _stacked(frames):
    """The poses that have a configuration, stacked: (indices, rot (K, 3, 3), base, plat (K, m, 3))."""
    idx = [k for k, f in enumerate(frames) if f is not None]
    if not idx:
        return idx, None, None, None
    rot, base, plat = (np.array([frames[k][i] for k in idx]) for i in range(3))
    return idx, rot, base, plat


def _per_pose(n, idx, values) -> list:
    out: list = [None] * n
    for k, row in zip(idx, values):
        out[k] = [float(v) for v in row]
    return out


def cone_set(problem, frames) -> T.JointConeSet | None:
    """Every joint cone at every pose of one design, by the NumPy reference; ``frames`` per pose
    (rotation, base, platform centres) or None."""
    cones = problem.constraints.joint_cones
    if not cones:
        return None
    idx, rot, base, plat = _stacked(frames)
    ang = np.degrees(_cones.cone_angles(cones, rot, base, plat)) if idx else np.zeros((0, len(cones)))
    checks = []
    for j, c in enumerate(cones):
        lim = math.degrees(c.max_angle)
        col = ang[:, j]
        w = int(np.argmax(col)) if col.size else 0
        checks.append(
            T.JointConeCheck(
                joint=c.label,
                max_angle_deg=lim,
                worst_angle_deg=float(col[w]) if col.size else float("nan"),
                worst_pose=idx[w] + 1 if idx else 0,
                active_poses=[idx[i] + 1 for i in np.flatnonzero(np.abs(col - lim) <= CONE_TOL_DEG)],
                violated_poses=[idx[i] + 1 for i in np.flatnonzero(col > lim + CONE_TOL_DEG)],
            )
        )
    return T.JointConeSet(joints=checks, angles_deg=_per_pose(len(frames), idx, ang))


def clearance_set(problem, frames) -> T.ClearanceSet | None:
    """The smallest body gap of every listed leg pair at every pose of one design (NumPy reference)."""
    lc = problem.constraints.leg_clearance
    if lc is None:
        return None
    idx, _, base, plat = _stacked(frames)
    per = 4 if lc.split else 1  # body pairs per leg pair, in the order of pair_gaps' columns
    gaps, labels = _clearance.pair_gaps(lc, base, plat) if idx else (np.zeros((0, per * len(lc.pairs))), [])
    band = 2 * _clearance.margin(lc)
    checks, per_pair = [], []
    for n, (k, l) in enumerate(lc.pairs):
        block = gaps[:, per * n : per * (n + 1)]
        names = labels[per * n : per * (n + 1)]
        gap = block.min(axis=1) if block.size else np.zeros(0)
        per_pair.append(gap)
        if gap.size:
            w = int(np.argmin(gap))
            which = names[int(np.argmin(block[w]))]
            smallest, worst, bodies = float(gap[w]), idx[w] + 1, [which[2], which[3]]
        else:
            smallest, worst, bodies = float("nan"), 0, []
        checks.append(
            T.ClearanceCheck(
                pair=[k + 1, l + 1],
                smallest_gap=smallest,
                worst_pose=worst,
                bodies=bodies,
                active_poses=[idx[i] + 1 for i in np.flatnonzero(gap <= lc.clearance + band + GAP_TOL)],
                violated_poses=[idx[i] + 1 for i in np.flatnonzero(gap < lc.clearance - GAP_TOL)],
            )
        )
    table = np.stack(per_pair, axis=1) if per_pair else np.zeros((len(idx), 0))
    return T.ClearanceSet(pairs=checks, gaps=_per_pose(len(frames), idx, table))


def _configuration(pa):
    """The configuration of a pose analysis (a singular pose's if it has one), or None."""
    if getattr(pa, "singular", None) is not None:
        return pa.singular.configuration
    return pa.configuration


def angle_set(problem, joint_values) -> T.JointAngleSet | None:
    """Every designer-named revolute joint of a family at every pose of one design, by the NumPy
    reference; ``joint_values`` per pose a mapping DH joint -> value, or None (no configuration)."""
    limits = problem.constraints.joint_angles
    if not limits:
        return None
    idx = [k for k, v in enumerate(joint_values) if v is not None]
    ang = np.degrees(_angles.joint_angles(limits, [joint_values[k] for k in idx]))
    checks = []
    for j, lim in enumerate(limits):
        lo, hi = math.degrees(lim.lower), math.degrees(lim.upper)
        col = ang[:, j]
        near = (np.abs(col - lo) <= CONE_TOL_DEG) | (np.abs(col - hi) <= CONE_TOL_DEG)
        beyond = (col < lo - CONE_TOL_DEG) | (col > hi + CONE_TOL_DEG)
        checks.append(
            T.JointAngleCheck(
                joint=lim.label,
                dh_joint=lim.joint,
                lower_deg=lo,
                upper_deg=hi,
                smallest_deg=float(col.min()) if col.size else float("nan"),
                largest_deg=float(col.max()) if col.size else float("nan"),
                active_poses=[idx[i] + 1 for i in np.flatnonzero(near)],
                violated_poses=[idx[i] + 1 for i in np.flatnonzero(beyond)],
            )
        )
    return T.JointAngleSet(joints=checks, angles_deg=_per_pose(len(joint_values), idx, ang))


def _joint_values(kin, pa):
    conf = _configuration(pa)
    return None if conf is None else dict(zip(kin.model.unknown_names, np.asarray(conf.theta, float).ravel()))


def add_cone_and_clearance(problem, kin, constraints, per_design) -> None:
    """Fill ``constraints.joint_cones``, ``constraints.leg_clearance`` and ``constraints.joint_angles``
    (typed records) for the designs ``per_design``: [(tag, pose analyses, design)], when the problem has them."""
    cons = problem.constraints
    if cons.joint_angles:
        sets = {tag: angle_set(problem, [_joint_values(kin, pa) for pa in poses]) for tag, poses, _ in per_design}
        initial_angles = sets["initial"]
        assert initial_angles is not None  # the problem has joint angle ranges
        constraints.joint_angles = T.JointAngles(
            formulation=_angles.FORMULATION,
            tolerance_deg=CONE_TOL_DEG,
            initial=initial_angles,
            final=sets.get("final"),
        )
    if not cons.joint_cones and cons.leg_clearance is None:
        return
    frames = {tag: [_frames(kin, pa, np.asarray(p, float)) for pa in poses] for tag, poses, p in per_design}
    if cons.joint_cones:
        cone_sets = {tag: cone_set(problem, f) for tag, f in frames.items()}
        initial_cones = cone_sets["initial"]
        assert initial_cones is not None  # the problem has cones and the initial design has frames
        constraints.joint_cones = T.JointCones(
            formulation=_cones.FORMULATION,
            axes={c.label: "normal" if c.normal else list(c.axis) for c in cons.joint_cones},
            tolerance_deg=CONE_TOL_DEG,
            initial=initial_cones,
            final=cone_sets.get("final"),
        )
    lc = cons.leg_clearance
    if lc is not None:
        clearance_sets = {tag: clearance_set(problem, f) for tag, f in frames.items()}
        initial_gaps = clearance_sets["initial"]
        assert initial_gaps is not None  # the problem has leg clearance and the initial design has frames
        if lc.split:
            bodies = {"cylinder_length": lc.cylinder_length, "cylinder_radius": lc.cylinder_radius}
            bodies["rod_radius"] = lc.rod_radius
        else:
            bodies = {"radius": lc.radius}
        constraints.leg_clearance = T.LegClearance(
            clearance=lc.clearance,
            bodies=bodies,
            smoothing=lc.smoothing,
            formulation=_clearance.FORMULATION,
            active_band=2 * _clearance.margin(lc),
            initial=initial_gaps,
            final=clearance_sets.get("final"),
        )
