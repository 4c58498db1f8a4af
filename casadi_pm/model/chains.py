"""The legs as their real chains: the points the 3D view draws each leg through.

A leg of a parallel manipulator is not always a line from its base joint to its platform
joint: a 6-RUS leg is a crank and a rod, a 3-RRR leg bends at its elbow, a 3-PRS leg is a
rail and a rod, a Delta arm is a crank and a parallelogram.  :func:`leg_chains` builds, once
per model, the named CasADi Function ``leg_chain_points(theta, q, p) -> points`` (3 x K, the
fixed frame) and says which columns make up each leg's polyline and each extra polyline.

DH loops (``model: dh_loops`` and every family template): the frames before and after each
matrix, identified along each loop and where a loop starts at the base (as in
:mod:`casadi_pm.exports.urdf_loops`), form a graph whose edges are the matrices.  A frame's
place in the fixed frame is the product of the matrices along a shortest path from the base
(a matrix walked backwards enters inverted: on the closed mechanism every path gives the
same frame).  Leg k's chain is a shortest path from the base through the frame of the
leg's base joint centre (``legs[k].base``) to that of its platform joint centre
(``legs[k].platform``), drawn from the last frame up to the base joint centre's whose
origin no joint variable moves (a motor's axis, the foot of a rail or of a crank: not the
spokes from the base's centre): the origin of each frame along it, and where a matrix
``Rot_z(theta) Trans_z(s) Trans_x(a) Rot_x(alpha)`` has both an ``s`` and an ``a``, the
corner ``Trans_z(s)`` between them.  The last point of a chain is the leg's platform joint
centre.  A loop that meets neither the base frame nor the platform frame (the Delta's
parallelograms) is drawn as an extra polyline through its matrices that no leg's chain
holds (the second rod and the two bars).

Hexapod front end (``model: hexapod``): each leg is the line of its two joint centres.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, List, Optional, Tuple

import casadi as ca
import numpy as np

from ..memo import Memo
from ..spec.expr import resolve_all
from . import dh, hexapod

_CHAINS: Memo = Memo("leg_chains", 8, "one small Function per mechanism (a run draws one or two)")


@dataclass(frozen=True)
class LegChains:
    """The chain Function and its columns: ``legs[k]`` the columns of leg k's polyline (base
    side first, its platform joint centre last), ``extras`` those of the extra polylines."""

    function: ca.Function  # leg_chain_points(theta, q, p) -> points (3, K)
    legs: Tuple[Tuple[int, ...], ...]
    extras: Tuple[Tuple[int, ...], ...]

    def points(self, theta, q, p) -> np.ndarray:
        """All columns (3, K) at one configuration."""
        return np.asarray(self.function(theta, q, p), float)

    def points_at(self, thetas, qs, ps) -> np.ndarray:
        """(n, 3, K) at n configurations (rows of ``thetas``, ``qs``, ``ps``), by the mapped
        Function (built once per n)."""
        thetas, qs, ps = (np.atleast_2d(np.asarray(x, float)) for x in (thetas, qs, ps))
        n = thetas.shape[0]
        if n == 0:
            return np.zeros((0, 3, self.function.size1_out(0)))
        fn = _MAPS.get((self.function, n), lambda: self.function.map(n))
        out = np.asarray(fn(thetas.T, qs.T, ps.T), float)  # (3, K * n), configuration by configuration
        k = self.function.size2_out(0)
        return out.reshape(3, n, k).transpose(1, 0, 2)

    def polylines(self, pts: np.ndarray, tol: float) -> Tuple[List[np.ndarray], List[np.ndarray]]:
        """(leg polylines, extra polylines) of the columns ``pts`` (3, K): each an (m, 3) array
        without a point repeated next to itself (within ``tol``)."""

        def line(cols):
            out: List[np.ndarray] = []
            for c in cols:
                x = pts[:, c]
                if not out or np.linalg.norm(x - out[-1]) > tol:
                    out.append(x)
            return np.array(out)

        return [line(c) for c in self.legs], [line(c) for c in self.extras]


_MAPS: Memo = Memo("leg_chain_map", 8, "the mapped chain Function per pose count (a run asks for one or two)")


def union_find():
    """(find, union) of a fresh disjoint-set forest (path halving): the classes of DH frames
    that are one frame (the URDF and MJCF loop trees use it too)."""
    parent: Dict = {}

    def find(x):
        parent.setdefault(x, x)
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    def union(a, b):
        parent[find(a)] = find(b)

    return find, union


def leg_chains(problem) -> LegChains:
    """The :class:`LegChains` of ``problem`` (module docstring), built once per mechanism."""
    mech = problem.mechanism
    parts = (mech, problem.parameters, tuple(problem.design_names), problem.platform)
    return _CHAINS.get(parts, lambda: _build(problem), owner=problem)


def _build(problem) -> LegChains:
    if problem.mechanism.kind == "hexapod":
        m = hexapod.build(problem)
        n = m.n_actuators
        cols = [m.base_centres[k, :].T for k in range(n)] + [m.platform_centres[k, :].T for k in range(n)]
        fn = ca.Function("leg_chain_points", [m.theta, m.q, m.p], [ca.horzcat(*cols)], ["theta", "q", "p"], ["points"])
        return LegChains(fn, tuple((k, n + k) for k in range(n)), ())
    return _dh_chains(problem)


def _inverse(fields):
    """The inverse of ``Rot_z(theta) Trans_z(s) Trans_x(a) Rot_x(alpha)`` as the product of two
    DH matrices, ``Trans_x(-a) Rot_x(-alpha)`` then ``Rot_z(-theta) Trans_z(-s)`` (each pair
    commutes): the origin it moves to depends on ``theta`` only through ``a`` and ``s``, so a
    point no joint moves is seen to be fixed (the test of :func:`_dh_chains`), where
    ``[-R^T t | R^T]`` would leave a ``cos^2 + sin^2`` in it."""
    theta, s, a, alpha = fields
    return dh.compact_product(dh.dh_compact(0, 0, -a, -alpha), dh.dh_compact(-theta, -s, 0, 0))


def _dh_chains(problem) -> LegChains:
    mech = problem.mechanism
    theta = ca.SX.sym("theta", len(mech.joints))
    q = ca.SX.sym("q", len(mech.actuators))
    p = ca.SX.sym("p", len(problem.design))
    env = {n: theta[i] for i, n in enumerate(mech.joints)}
    env.update({n: q[i] for i, n in enumerate(mech.actuators)})
    env.update({n: p[i] for i, n in enumerate(problem.design_names)})
    resolve_all(problem.parameters, env)
    unknowns = ca.vertcat(theta, q)
    compact, fields_of = {}, {}
    for name, m in mech.matrices.items():
        fields = [getattr(m, f).build(env) for f in ("theta", "s", "a", "alpha")]
        compact[name], fields_of[name] = dh.dh_compact(*fields), fields

    # the frame graph: classes of ("before", m) / ("after", m), the base among them
    find, union = union_find()
    for loop in mech.loops:
        for i, m in enumerate(loop):
            union(("before", m), ("after", loop[i - 1]))
    starts = {mech.platform_frame.loop} | {fp.loop for leg in mech.legs for fp in (leg.base, leg.platform)}
    for li in sorted(starts):
        union(("before", mech.loops[li][0]), "base")
    edges: Dict = {}  # frame class -> [(matrix, forward, the class at its other end)]
    for name in mech.matrices:
        b, a = find(("before", name)), find(("after", name))
        edges.setdefault(b, []).append((name, True, a))
        edges.setdefault(a, []).append((name, False, b))

    def frame_of(fp):
        return find(("after", mech.loops[fp.loop][fp.index - 1]))

    def shortest(src, dst) -> Optional[List[Tuple[str, bool]]]:
        prev: Dict = {src: None}
        frontier = [src]
        while frontier and dst not in prev:
            nxt = []
            for c in frontier:
                for m, fwd, other in edges.get(c, []):
                    if other not in prev:
                        prev[other] = (c, m, fwd)
                        nxt.append(other)
            frontier = nxt
        if dst not in prev:
            return None
        out = []
        c = dst
        while prev[c] is not None:
            c0, m, fwd = prev[c]
            out.append((m, fwd))
            c = c0
        return out[::-1]

    base = find("base")
    world: Dict = {base: ca.horzcat(ca.DM.zeros(3, 1), ca.DM.eye(3))}
    frontier = [base]
    while frontier:  # breadth first: each class placed along a shortest path from the base
        nxt = []
        for c in frontier:
            for m, fwd, other in edges.get(c, []):
                if other not in world:
                    step = compact[m] if fwd else _inverse(fields_of[m])
                    world[other] = dh.compact_product(world[c], step)
                    nxt.append(other)
        frontier = nxt

    columns: List = []

    def walk(start, path) -> Tuple[int, ...]:
        """The columns of the polyline from class ``start`` along ``path``."""
        cols = [len(columns)]
        columns.append(world[start][:, 0])
        c = start
        for m, fwd in path:
            other = find(("after", m)) if fwd else find(("before", m))
            before = c if fwd else other
            _, s, a, _ = fields_of[m]
            corner = world[before][:, 0] + world[before][:, 3] * s  # Trans_z(s): z of the frame before
            if not (ca.SX(s).is_zero() or ca.SX(a).is_zero()):
                cols.append(len(columns))
                columns.append(corner)
            cols.append(len(columns))
            columns.append(world[other][:, 0])
            c = other
        return tuple(cols)

    legs, used = [], set()
    for k, leg in enumerate(mech.legs):
        b, e = frame_of(leg.base), frame_of(leg.platform)
        first, second = shortest(base, b), shortest(b, e)
        if first is None or second is None:  # a leg off the base's graph: its own frames only
            path, start = second or [], b
        else:
            path, start = first + second, base
            c = base
            for i, (m, fwd) in enumerate(first):  # from the last fixed point up to the base joint centre
                c = find(("after", m)) if fwd else find(("before", m))
                if not ca.depends_on(world[c][:, 0], unknowns):
                    start, path = c, (first + second)[i + 1 :]
        used |= {m for m, _ in path}
        legs.append(walk(start, path))
    pf = frame_of(mech.platform_frame)
    extras = []
    for loop in mech.loops:
        classes = {find(("before", m)) for m in loop}
        if base in classes or pf in classes:
            continue
        own = [m for m in loop if m not in used]
        if own and find(("before", own[0])) in world:
            extras.append(walk(find(("before", own[0])), [(m, True) for m in own]))
            used |= set(own)
    fn = ca.Function(
        "leg_chain_points", [theta, q, p], [ca.horzcat(*columns)], ["theta", "q", "p"], ["points"], {"cse": True}
    )
    return LegChains(fn, tuple(legs), tuple(extras))
