"""Scale-free numerics: the design NLP is solved on the problem made dimensionless.

IPOPT is not unit-invariant: its absolute tolerances (``tol``, ``constr_viol_tol``), the
barrier's start and the bound push all compare numbers of the problem's own size, so the
same hexapod written in millimetres converged in other iterations than in metres, or
not at all.  This module is a reduction in the style of cvxpy's: an explicit step,
applied before the solve and inverted after it,

    problem  --apply-->  dimensionless problem  --DesignNLP + IPOPT-->  solution
    solution in the problem's units  <--invert--  solution of the dimensionless NLP

Lengths are divided by the **characteristic length** L of the mechanism: the mean distance
of the base joint centres from their centroid (the base radius) at the first pose's
analysed initial configuration (the mean leg length there when the base joints coincide),
rounded to a power of ten.  Rounding keeps a file in metres and the same file in
millimetres exactly 1000 apart in L, and leaves a mechanism of unit size (the shipped
problems: base radius 1) exactly as it was: for them L = 1 and nothing is changed.
Forces (``objective.kind: force``, or a Pareto point's force bound) are divided by the load's size, the largest of
|force| and |moment| / (the file's L), also a power of ten; moments by that size times L.

Why the whole problem and not only the NLP's rows: the NLP's variables and constraint
rows mix lengths and angles (passive joints of either kind, D = dtheta/dq, the closure's
translation rows, clearance and interference rows, the robust design's adjoint); knowing
the dimension of every row would repeat the model in a second place.  Scaling the
problem's numbers instead builds the same model of a mechanism of size ~1, so every row
is dimensionless by construction, whichever front end and constraint produced it.  The
analysis before and after the solve (and so every reported number: objective, constraint
values, poses) stays in the file's units; only the IPOPT solve sees the scaled problem.

Which names are lengths is read from where they enter the mechanism (:func:`dimensions`):
hexapod joint coordinates and circle radii, and DH ``s`` and ``a`` fields, are lengths;
circle spacings and DH ``theta`` and ``alpha`` fields are angles, and so is any name inside
``sin``, ``cos`` or ``tan`` (``0.5*sin(alpha_16)``: alpha_16 is an angle); a parameter passes
its dimension to the names it is written in.  Hexapod pose_x/y/z and leg actuators are
lengths, its three Euler angles angles.  A name found both as a length and as an angle, or
actuators of both kinds (the objective's entries would have mixed units), cannot be scaled:
the NLP is then solved unscaled, said once on stderr.  Also scaled: poses, design bounds,
strokes, joint limits, offsets, the platform point, interference d_min, leg-clearance
radii, lengths and smoothing, the characteristic length of orientation rows, the
actuator resolution and length tolerances (robust design).  Angles, cones and the
interference smoothing (a fraction of the leg) are unchanged.

Mapped back (:meth:`Scaling.solution`): design, joints, actuators, the epigraph t and its
history.  ``x``, ``lam_g``, ``lam_x``, ``max_violation`` and ``kkt_stationarity`` stay those
of the NLP that was solved (``outcome.nlp``): dimensionless, like IPOPT's own report.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from decimal import Decimal
from typing import Any, Dict, Optional, Tuple

import numpy as np

from ..errors import KinematicsError
from ..model.functions import ModelFunctions
from ..notices import notice
from ..precision.stiffness import uses_loads
from ..spec.expr import Expr
from ..spec.schema import (
    HEXAPOD_UNKNOWNS,
    Accuracy,
    ActuatorPose,
    CartesianPoint,
    CirclePoint,
    DHLoops,
    Problem,
)
from ..spec.tolerances import classes_of

LENGTH, ANGLE = 1, 0  # exponents of the length unit
TRIG = ("sin", "cos", "tan")
LENGTH_TOLERANCE_CLASSES: Tuple[str, ...] = (
    "base_joints",
    "platform_joints",
    "joint_centres",
    "leg_offsets",
    "platform_point",
)
LENGTH_TOLERANCE_CLASSES += ("dh_s", "dh_a")

_said: set = set()
# decimals of the dimensionless start kept before it is solved again (ScaledDesign.start)
START_DECIMALS = 9
# significant digits of the dimensionless workspace poses (_pose_coordinate)
POSE_DIGITS = 10


def _say_once(message: str) -> None:
    if message not in _said:
        _said.add(message)
        notice(message)


def decades(value: float) -> int:
    """The power of ten nearest ``value`` (> 0), as its exponent."""
    return round(math.log10(value))


def shifted(value: float, places: int) -> float:
    """``value * 10**places`` by moving the decimal point of its shortest decimal form: the
    numbers of a file in metres and of the same file in millimetres become the same double
    (0.07 / 0.1 = 0.7000000000000001 but 70 / 100 = 0.7)."""
    value = float(value)
    if places == 0 or not math.isfinite(value):
        return value
    return float(Decimal(repr(value)).scaleb(places))


def _pose_coordinate(value: float) -> float:
    """A dimensionless pose coordinate kept to :data:`POSE_DIGITS` significant digits: a
    workspace grid's inner points are computed (0.0785 + 0.013 / 2 = 0.08499999999999999 m
    but 78.5 + 13 / 2 = 85.0 mm), and the 189-pose H-811 workspace measured 300 against
    150 iterations from poses one rounding apart.  Moves a pose by at most 5e-11 L."""
    return float(f"{value:.{POSE_DIGITS}g}")


# ----------------------------------------------------------------------------- dimensions


class MixedDimension(Exception):
    """A name found both as a length and as an angle (the message says where)."""


def _uses(tree, ctx, out):
    """(name, exponent) for every name of ``tree`` read in a context of exponent ``ctx``."""
    kind = tree[0]
    if kind == "name":
        out.append((tree[1], ctx))
    elif kind == "call":
        _uses(tree[2], ANGLE if tree[1] in TRIG else ctx, out)
    elif kind == "un":
        _uses(tree[2], ctx, out)
    elif kind == "bin":
        _uses(tree[2], ctx, out)
        _uses(tree[3], ANGLE if tree[1] == "**" else ctx, out)  # an exponent is a pure number


def _fields(problem):
    """(Expr, exponent) of every field of the mechanism."""
    mech = problem.mechanism
    if isinstance(mech, DHLoops):
        for m in mech.matrices.values():
            yield from ((m.theta, ANGLE), (m.s, LENGTH), (m.a, LENGTH), (m.alpha, ANGLE))
        return
    for leg in mech.legs:
        for point in (leg.base, leg.platform):
            if isinstance(point, CirclePoint):
                yield from ((point.radius, LENGTH), (point.spacing, ANGLE))
            else:
                yield from ((c, LENGTH) for c in point.coords)


def dimensions(problem) -> Dict[str, int]:
    """Length exponent (1 length, 0 angle) of every design variable, parameter, joint and
    actuator; a name the mechanism never reads is taken as a pure number.  Raises
    :class:`MixedDimension` for a name read as both."""
    found: Dict[str, int] = {}
    where: Dict[str, str] = {}
    if problem.model == "hexapod":
        found.update({n: LENGTH if n in HEXAPOD_UNKNOWNS[:3] else ANGLE for n in problem.joints})
        found.update(dict.fromkeys(problem.actuators, LENGTH))
        where.update(dict.fromkeys((*problem.joints, *problem.actuators), "the hexapod's unknowns"))
    pending: list = []
    for expr, ctx in _fields(problem):
        _uses(expr.tree, ctx, pending)
        where.update({n: expr.path or expr.text for n, _ in pending if n not in where})
    while pending:
        name, ctx = pending.pop()
        if name in found:
            if found[name] != ctx:
                kinds = ("an angle", "a length")
                raise MixedDimension(
                    f"{name!r} is read as {kinds[found[name]]} and as {kinds[ctx]} (at {where.get(name, '?')})"
                )
            continue
        found[name] = ctx
        if name in problem.parameters:
            expr = problem.parameters[name]
            inner: list = []
            _uses(expr.tree, ctx, inner)
            where.update({n: f"parameters.{name}" for n, _ in inner if n not in where})
            pending += inner
    names = (*problem.design_names, *problem.parameters, *problem.joints, *problem.actuators)
    return {n: found.get(n, ANGLE) for n in names}


# ----------------------------------------------------------------------------- the reduction


def _substituted(tree, factors):
    kind = tree[0]
    if kind == "name":
        f = factors.get(tree[1], 1.0)
        return tree if f == 1.0 else ("bin", "*", ("num", f), tree)
    if kind in ("un", "call"):
        return (kind, tree[1], _substituted(tree[2], factors))
    if kind == "bin":
        return ("bin", tree[1], _substituted(tree[2], factors), _substituted(tree[3], factors))
    return tree


@dataclass(frozen=True)
class Scaling:
    """Lengths divided by ``length``, forces by ``force``; ``exponents`` per name."""

    length_decades: int  # L = 10**length_decades
    force_decades: int
    exponents: Dict[str, int]
    objective_factor: float  # t of the problem = t of the dimensionless NLP x this
    # a Pareto point's bounds (constraints.objective_bounds): their entries in the problem's units
    # = those of the dimensionless NLP x these (one per bound)
    bound_factors: Tuple[float, ...] = ()
    # deflections (stiffness:, payload:) are multiplied by 10**deflection_decades / L, so that the
    # compliance objective's entries are near 1 (see _loads)
    deflection_decades: int = 0

    @property
    def length(self) -> float:
        return 10.0**self.length_decades

    @property
    def force(self) -> float:
        return 10.0**self.force_decades

    def describe(self) -> str:
        forces = f", forces / {self.force:g}" if self.force_decades else ""
        if self.deflection_decades:
            forces += f", deflections x {10.0**self.deflection_decades:g} / {self.length:g}"
        return f"lengths / {self.length:g}{forces}, casadi_pm/design/scaling.py"

    def down(self, value: float, exponent: int = LENGTH) -> float:
        """A number of the file in units of L**exponent."""
        return shifted(value, -self.length_decades * exponent)

    def factor(self, name: str) -> float:
        return self.length ** self.exponents[name]

    def factors(self, names) -> np.ndarray:
        return np.array([self.factor(n) for n in names], float)

    def _expr(self, expr: Expr, exponent: int) -> Expr:
        """``expr`` of the dimensionless names, in units of L**exponent."""
        tree: tuple
        if expr.tree[0] == "num":  # a constant: its decimal point moved
            tree = ("num", self.down(expr.tree[1], exponent))
        elif expr.tree[0] == "name" and self.exponents.get(expr.tree[1]) == exponent:  # the scaled name itself
            tree = expr.tree
        else:
            tree = _substituted(expr.tree, {n: self.factor(n) for n in expr.names if n in self.exponents})
            if exponent:
                tree = ("bin", "/", tree, ("num", self.length**exponent))
        return Expr(f"({expr.text}) scaled", tree, expr.path)

    def _point(self, point):
        if isinstance(point, CirclePoint):
            return replace(point, radius=self._expr(point.radius, LENGTH), spacing=self._expr(point.spacing, ANGLE))
        return CartesianPoint(tuple(self._expr(c, LENGTH) for c in point.coords))

    def _mechanism(self, mech, q_exp):
        if isinstance(mech, DHLoops):
            matrices = {
                name: replace(
                    m,
                    theta=self._expr(m.theta, ANGLE),
                    s=self._expr(m.s, LENGTH),
                    a=self._expr(m.a, LENGTH),
                    alpha=self._expr(m.alpha, ANGLE),
                )
                for name, m in mech.matrices.items()
            }
            return replace(mech, matrices=matrices)
        legs = tuple(
            replace(
                leg, base=self._point(leg.base), platform=self._point(leg.platform), offset=self.down(leg.offset, q_exp)
            )
            for leg in mech.legs
        )
        return replace(mech, legs=legs)

    def apply(self, problem: Problem) -> Problem:
        """The dimensionless problem (see the module docstring for what is scaled)."""
        down, ex = self.down, self.exponents
        q_exps = [ex[n] for n in problem.actuators]
        q_exp = q_exps[0] if q_exps else LENGTH  # one for all: see reduction()
        poses = tuple(
            ActuatorPose(tuple(down(v, e) for v, e in zip(p.q, q_exps)))
            if isinstance(p, ActuatorPose)
            else replace(
                p,
                point=tuple(_pose_coordinate(down(v)) for v in p.point),
                wrench=self._wrench(p.wrench),
                # a_P in m/s^2 stays; Omega is per length unit (precision/leg_masses.py)
                motion=p.motion and p.motion[:3] + tuple(shifted(v, self.length_decades) for v in p.motion[3:]),
            )
            for p in problem.poses
        )
        design = tuple(
            replace(d, initial=down(d.initial, e), lower=down(d.lower, e), upper=down(d.upper, e))
            for d, e in ((d, ex[d.name]) for d in problem.design)
        )
        parameters = {n: self._expr(e, self.exponents[n]) for n, e in problem.parameters.items()}
        c = problem.constraints
        cons = replace(
            c,
            interference=c.interference and replace(c.interference, d_min=down(c.interference.d_min)),
            stroke=c.stroke and tuple((down(lo, e), down(hi, e)) for (lo, hi), e in zip(c.stroke, q_exps)),
            joint_limits=tuple(
                replace(j, lower=down(j.lower, ex[j.name]), upper=down(j.upper, ex[j.name])) for j in c.joint_limits
            ),
            leg_clearance=c.leg_clearance and self._clearance(c.leg_clearance),
            objective_bounds=tuple(
                replace(
                    b,
                    bound=b.bound / bf,
                    # e2 <= a + c t  ->  e2' <= a / bf + c (of / bf) t'
                    slope=b.slope * self.objective_factor / bf,
                )
                for b, bf in zip(c.objective_bounds, self.bound_factors)
            ),
            max_deflection=c.max_deflection
            and shifted(c.max_deflection, self.deflection_decades - self.length_decades),
            max_leg_force=c.max_leg_force and shifted(c.max_leg_force, -self.force_decades),
            # omega^2 of the dimensionless load case is L / 10**kd times its own (precision/frequency.py)
            min_frequency=c.min_frequency and c.min_frequency * math.sqrt(self.length / 10.0**self.deflection_decades),
        )
        accuracy = problem.accuracy or Accuracy()  # the default resolution is in the file's units
        tol = problem.tolerances
        if tol is not None:
            tol = replace(
                tol,
                classes={k: down(v, int(k in LENGTH_TOLERANCE_CLASSES)) for k, v in tol.classes.items()},
                parameters={
                    k: down(v, int(classes_of(k)[0] in LENGTH_TOLERANCE_CLASSES)) for k, v in tol.parameters.items()
                },
            )
        assembly = problem.assembly
        if assembly.platform_point is not None:
            assembly = replace(assembly, platform_point=tuple(down(v) for v in assembly.platform_point))
        return replace(
            problem,
            mechanism=self._mechanism(problem.mechanism, q_exp),
            poses=poses,
            design=design,
            parameters=parameters,
            platform=replace(problem.platform, point=tuple(down(v) for v in problem.platform.point)),
            assembly=assembly,
            load=replace(
                problem.load,
                force=tuple(shifted(v, -self.force_decades) for v in problem.load.force),
                moment=tuple(shifted(v, -self.force_decades - self.length_decades) for v in problem.load.moment),
            ),
            objective=replace(problem.objective, characteristic_length=down(problem.objective.characteristic_length)),
            constraints=cons,
            accuracy=replace(accuracy, actuator_resolution=down(accuracy.actuator_resolution, q_exp)),
            tolerances=tol,
            **self._loads(problem),
        )

    def _loads(self, problem) -> dict:
        """The load case made dimensionless: forces / 10**kf, deflections x 10**kd / L, so
        k' = k L / (10**kf 10**kd), E A' = E A / (10**kf 10**kd), mass' = mass / 10**kf (g stays),
        inertia' = inertia / (10**kf L^2); the limits accordingly."""
        kl, kf, kd = self.length_decades, self.force_decades, self.deflection_decades
        st, pay = problem.stiffness, problem.payload
        if st is not None:
            st = replace(
                st,
                k=st.k and tuple(shifted(v, kl - kf - kd) for v in st.k),
                ea=st.ea and tuple(shifted(v, -kf - kd) for v in st.ea),
                joint_k=st.joint_k and tuple(shifted(v, kl - kf - kd) for v in st.joint_k),
            )
        if pay is not None:
            pay = replace(
                pay,
                mass=shifted(pay.mass, -kf),
                center_of_mass=tuple(self.down(v) for v in pay.center_of_mass),
                inertia=tuple(tuple(shifted(v, -kf - 2 * kl) for v in row) for row in pay.inertia),
                leg_mass=pay.leg_mass and tuple(shifted(v, -kf) for v in pay.leg_mass),
                leg_bodies=pay.leg_bodies and self._leg_bodies(pay.leg_bodies),
            )
        return {"stiffness": st, "payload": pay}

    def _leg_bodies(self, b):
        """Legs as bodies (precision/leg_bodies.py) made dimensionless: masses / 10**kf, centre of
        mass distances / L, inertias / (10**kf L^2), as the payload's."""
        kf, kl = self.force_decades, self.length_decades
        return replace(
            b,
            cylinder_mass=tuple(shifted(v, -kf) for v in b.cylinder_mass),
            cylinder_com=tuple(self.down(v) for v in b.cylinder_com),
            cylinder_inertia=tuple(shifted(v, -kf - 2 * kl) for v in b.cylinder_inertia),
            piston_mass=tuple(shifted(v, -kf) for v in b.piston_mass),
            piston_com=tuple(self.down(v) for v in b.piston_com),
            piston_inertia=tuple(shifted(v, -kf - 2 * kl) for v in b.piston_inertia),
        )

    def _wrench(self, w):
        """A trajectory sample's wrench (precision/dynamics.py) as the load: forces / 10**kf,
        moments / (10**kf L)."""
        if w is None:
            return None
        kf, kl = self.force_decades, self.length_decades
        return tuple(shifted(v, -kf) for v in w[:3]) + tuple(shifted(v, -kf - kl) for v in w[3:])

    def _clearance(self, lc):
        def down(v):
            return None if v is None else self.down(v)

        return replace(
            lc,
            clearance=down(lc.clearance),
            smoothing=down(lc.smoothing),
            radius=down(lc.radius),
            cylinder_length=down(lc.cylinder_length),
            cylinder_radius=down(lc.cylinder_radius),
            rod_radius=down(lc.rod_radius),
        )

    def solution(self, problem, sol):
        """``sol`` of the dimensionless NLP with design, joints, actuators, t and the
        objective's history in the units of ``problem``."""
        pf, tf, qf = self.factors(problem.design_names), self.factors(problem.joints), self.factors(problem.actuators)
        history = dict(sol.history)
        history["obj"] = [v * self.objective_factor for v in history.get("obj", [])]
        return replace(
            sol,
            design=np.asarray(sol.design) * pf,
            thetas=[np.asarray(th) * tf for th in sol.thetas],
            qs=[np.asarray(q) * qf for q in sol.qs],
            t=sol.t * self.objective_factor,
            history=history,
        )


def characteristic_length(kin, configuration, design) -> Optional[float]:
    """The base radius at ``configuration`` (the mean leg length if the base joints
    coincide), unrounded; None for a mechanism of no size."""
    _, _, _, base, plat = (np.asarray(v, float) for v in kin.pose(configuration.theta, configuration.q, design))
    radius = float(np.mean(np.linalg.norm(base - base.mean(axis=0), axis=1)))
    if radius > 0 and math.isfinite(radius):
        return radius
    legs = float(np.mean(np.linalg.norm(plat - base, axis=1)))
    return legs if legs > 0 and math.isfinite(legs) else None


def _robust_weight_scale(problem) -> float:
    """The largest tolerance or resolution (design/robust.py divides the bounds by it)."""
    from ..precision.budget import ErrorBudget

    budget = ErrorBudget(problem)
    return float(np.max(np.concatenate([budget.tol[budget.tol > 0], budget.res])))


def reduction(problem, kin, first_configuration, length=None) -> Optional[Scaling]:
    """The scaling of ``problem`` (None when it would change nothing, or when the problem's
    names cannot be given one dimension each: said once on stderr).  ``length``: the
    unrounded characteristic length if known, else measured at ``first_configuration``."""
    raw = length or characteristic_length(kin, first_configuration, np.asarray(problem.design_initial, float))
    if raw is None:
        return None
    k_length = decades(raw)
    L, k_force = 10.0**k_length, 0
    kind = problem.objective.kind
    bound_kinds = [b.objective.kind for b in problem.constraints.objective_bounds]
    if "force" in (kind, *bound_kinds):
        size = max(np.linalg.norm(problem.load.force), np.linalg.norm(problem.load.moment) / L)
        k_force = decades(float(size)) if size > 0 else 0
    k_deflection = 0
    if uses_loads(problem):
        k_force, k_deflection = _load_decades(problem, L)
    if k_length == 0 and k_force == 0 and k_deflection == 0:
        return None
    try:
        exponents = dimensions(problem)
    except MixedDimension as exc:
        _say_once(f"the design NLP is solved unscaled (in the file's units): {exc}")
        return None
    q_exp = {exponents[n] for n in problem.actuators}
    if len(q_exp) > 1:
        _say_once(
            "the design NLP is solved unscaled (in the file's units): the actuators are lengths and angles "
            "at once, so the objective's entries have no common unit"
        )
        return None
    e_q = q_exp.pop() if q_exp else LENGTH

    def factor(of_kind):  # dX/dq and F_i = -w . dX/dq: see the module docstring; deflections: x 10**kd / L
        if of_kind == "compliance":  # (Scaling._loads; forces are scaled for a load case too)
            return L / 10.0**k_deflection
        # a dynamic leg force J_t^T W - J^T load: scaled as a driving force (W as the load, _wrench)
        return L ** (LENGTH - e_q) * (10.0**k_force if of_kind in ("force", "dynamic_force") else 1.0)

    bound_factors = tuple(factor(k) for k in bound_kinds)
    scaling = Scaling(k_length, k_force, exponents, factor(kind), bound_factors, k_deflection)
    if kind == "robust":  # t = bound / (largest weight): the weight's unit may not be L's
        objective_factor = L * _robust_weight_scale(scaling.apply(problem)) / _robust_weight_scale(problem)
        scaling = replace(scaling, objective_factor=objective_factor)
    return scaling


def _load_decades(problem, L) -> tuple:
    """(kf, kd) of a load case: forces over the largest of |m g|, |load.force|, |load.moment| / L,
    and deflections over L / (that force / the mean leg stiffness, E A / L for E and area)."""
    weight = np.linalg.norm(problem.payload.weight) if problem.payload is not None else 0.0
    size = max(weight, np.linalg.norm(problem.load.force), np.linalg.norm(problem.load.moment) / L)
    if not size > 0:
        return 0, 0
    st = problem.stiffness
    if st is None:
        return decades(size), 0
    k = float(np.mean(st.k)) if st.k is not None else float(np.mean(st.ea)) / L
    return decades(size), decades(L / (size / k))


@dataclass
class ScaledDesign:
    """The pieces :func:`casadi_pm.design.optimize.optimize_design` needs to solve on the
    dimensionless problem: its problem, its analyser (model Functions and kinematics), and
    the start mapped into it."""

    scaling: Scaling
    problem: Problem
    analyzer: Any  # casadi_pm.numeric.analysis.Analyzer of the dimensionless problem

    @property
    def functions(self) -> ModelFunctions:
        return self.analyzer.functions

    @classmethod
    def of(cls, problem, kin, first_configuration, codegen=True) -> Optional[ScaledDesign]:
        from ..numeric.analysis import Analyzer

        scaling = reduction(problem, kin, first_configuration)
        if scaling is None:
            return None
        scaled = scaling.apply(problem)
        return cls(scaling, scaled, Analyzer(scaled, codegen=codegen))

    def divided(self, original, design, configurations):
        """(design, configurations) of ``original``'s units divided by theirs: the
        dimensionless values, not solved again."""
        s = self.scaling
        p = np.array([s.down(v, s.exponents[n]) for v, n in zip(design, original.design_names)])
        tf, qf = s.factors(original.joints), s.factors(original.actuators)
        plain = [
            replace(c, theta=np.asarray(c.theta, float) / tf, q=np.asarray(c.q, float) / qf) for c in configurations
        ]
        return p, plain

    def start(self, original, design, configurations):
        """(design, configurations, sensitivities) of the start in the dimensionless problem.

        The analysed configurations, divided by their units, are rounded to
        :data:`START_DECIMALS` decimals and solved again in the dimensionless problem: the
        same problem in metres and in millimetres then starts IPOPT from the same bits (the
        two analyses agree only to rounding, and IPOPT's path can turn on 1e-15: measured on
        the H-811 workspace, 113 against 86 iterations from starts 3e-15 apart)."""
        p, plain = self.divided(original, design, configurations)
        rounded = [(np.round(c.theta, START_DECIMALS), np.round(c.q, START_DECIMALS)) for c in plain]
        tracked = rounded if original.platform_poses else [th for th, _ in rounded]
        try:
            confs = [pa.configuration for pa in self.analyzer.analyze_design(p, tracked=tracked)]
        except KinematicsError as exc:
            _say_once(f"the rounded start did not solve again in the dimensionless problem ({exc}); started unrounded")
            confs = plain
        sens = [self.analyzer.kin.sensitivity(c.theta, c.q, p) for c in confs]
        return p, confs, sens
