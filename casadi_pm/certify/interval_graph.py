"""Interval evaluation of a CasADi SX Function over many boxes at once.

A certificate over a box of poses needs enclosures ``[f](X) ⊇ {f(x) : x in X}`` of the
closed-form pose maps (design/pose_map.py). This module walks the SX algorithm of a
Function ``f(p, x)`` (``n_instructions``, ``instruction_id/input/output/constant``) with the
design ``p`` fixed to exact numbers and the pose ``x`` ranging over boxes, and evaluates it
in interval arithmetic on NumPy arrays, one row per box: every instruction is one
vectorised operation over the boxes, and instructions of one kind at one depth of the graph
are done together (level scheduling), so a batch of boxes costs about as many NumPy calls as
the graph has levels, not instructions.

Why not codac's AnalyticFunction (measured, codac 2.1.2): its expressions are trees, not
graphs, so a shared subexpression is evaluated once per use. ``e = e + e`` ten times costs
0.8 ms instead of microseconds, the 217-instruction actuator map took 0.66 ms per box
(2.4 ms centred), and converting the 474-instruction ``A = dq/dx`` crashed the process
(segmentation fault). The SX graphs here share heavily (A is a reverse-mode derivative).

Rounding: every result is widened outward. ``+ - * /`` and ``sqrt`` are correctly rounded in
IEEE 754, so one ulp outward (``v -+ (|v| 2^-52 + 2^-1074)``, at least an ulp) encloses the
exact result. ``sin``, ``cos``, ``exp``, ``log``, ``atan`` come from NumPy / the C library,
not correctly rounded: measured against mpmath here at most 0.505 ulp (a test checks the
platform stays below half the allowance); their endpoint values are widened by
``TRANSCENDENTAL_ULPS`` = 8 ulp. Extremes inside an interval (``cos`` at multiples of pi, ...)
are found with a test that errs towards including them. The design's numbers enter as
exact degenerate intervals; the constants CasADi holds in the graph are taken as exact
(they are the model's own floats). A NaN (0 * inf and the like) becomes the whole line.

Nothing here reaches ``eval``/``exec``: the graph is read through CasADi's instruction API
and an unsupported operation raises a ``ValueError`` naming it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

TRANSCENDENTAL_ULPS = 8
_INF = np.inf
_OP_NAMES = {getattr(ca, n): n for n in dir(ca) if n.startswith("OP_")}


_EPS = 2.0**-52  # |v| * _EPS >= ulp(v) for every normal v
_TINY = 2.0**-1074  # the smallest subnormal: a step below (above) 0 and the subnormals


def _down(v):
    """A float <= v - ulp(v): below the exact result of a correctly rounded operation that gave v.
    (|v| 2^-52 >= ulp(v), so v minus it, rounded to nearest, is at most v - ulp(v).) Cheaper
    than ``nextafter`` by 7x (measured: 73 vs 529 us for 40 x 1024 values)."""
    return v - (np.abs(v) * _EPS + _TINY)


def _up(v):
    return v + (np.abs(v) * _EPS + _TINY)


def _widen(lo, hi, ulps=TRANSCENDENTAL_ULPS):
    return lo - ulps * np.spacing(np.abs(lo)), hi + ulps * np.spacing(np.abs(hi))


def _add(al, ah, bl, bh):
    return _down(al + bl), _up(ah + bh)


def _sub(al, ah, bl, bh):
    return _down(al - bh), _up(ah - bl)


def _mul(al, ah, bl, bh):
    p = [u * v for u in (al, ah) for v in (bl, bh)]  # 0 * inf = NaN: the whole line at the end
    lo = np.minimum(np.minimum(p[0], p[1]), np.minimum(p[2], p[3]))
    hi = np.maximum(np.maximum(p[0], p[1]), np.maximum(p[2], p[3]))
    return _down(lo), _up(hi)


def _div(al, ah, bl, bh):
    zero = (bl <= 0) & (bh >= 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        p = [u / v for u in (al, ah) for v in (bl, bh)]
    lo = np.minimum(np.minimum(p[0], p[1]), np.minimum(p[2], p[3]))
    hi = np.maximum(np.maximum(p[0], p[1]), np.maximum(p[2], p[3]))
    return np.where(zero, -_INF, _down(lo)), np.where(zero, _INF, _up(hi))


def _inv(al, ah):
    one = np.ones_like(al)
    return _div(one, one, al, ah)


def _neg(al, ah):
    return -ah, -al


def _twice(al, ah):
    return 2.0 * al, 2.0 * ah  # exact (scaling by 2)


def _abs_bounds(al, ah):
    lo = np.where(al > 0, al, np.where(ah < 0, -ah, 0.0))
    hi = np.maximum(np.abs(al), np.abs(ah))
    return lo, hi


def _sq(al, ah):
    lo, hi = _abs_bounds(al, ah)
    return _down(lo * lo), _up(hi * hi)


def _sqrt(al, ah):
    with np.errstate(invalid="ignore"):
        return _down(np.sqrt(np.maximum(al, 0.0))).clip(0.0), _up(np.sqrt(ah))


def _fabs(al, ah):
    return _abs_bounds(al, ah)


def _fmin(al, ah, bl, bh):
    return np.minimum(al, bl), np.minimum(ah, bh)


def _fmax(al, ah, bl, bh):
    return np.maximum(al, bl), np.maximum(ah, bh)


def _contains_point(al, ah, period, phase):
    """True where [al, ah] may contain phase + k * period for an integer k (errs to True)."""
    with np.errstate(invalid="ignore"):
        k_lo = np.ceil((al - phase) / period - 1e-9)
        k_hi = np.floor((ah - phase) / period + 1e-9)
    return ~(k_lo > k_hi)  # NaN (infinite bounds) counts as containing


def _cos(al, ah):
    with np.errstate(invalid="ignore"):
        ca_, cb = np.cos(al), np.cos(ah)
    lo, hi = _widen(np.minimum(ca_, cb), np.maximum(ca_, cb))
    wide = ~(ah - al < 2 * math.pi)
    hi = np.where(_contains_point(al, ah, 2 * math.pi, 0.0) | wide, 1.0, np.minimum(hi, 1.0))
    lo = np.where(_contains_point(al, ah, 2 * math.pi, math.pi) | wide, -1.0, np.maximum(lo, -1.0))
    return lo, hi


def _sin(al, ah):
    with np.errstate(invalid="ignore"):
        sa, sb = np.sin(al), np.sin(ah)
    lo, hi = _widen(np.minimum(sa, sb), np.maximum(sa, sb))
    wide = ~(ah - al < 2 * math.pi)
    hi = np.where(_contains_point(al, ah, 2 * math.pi, math.pi / 2) | wide, 1.0, np.minimum(hi, 1.0))
    lo = np.where(_contains_point(al, ah, 2 * math.pi, -math.pi / 2) | wide, -1.0, np.maximum(lo, -1.0))
    return lo, hi


def _monotone(fun, domain_lo=-_INF):
    def apply(al, ah):
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            lo, hi = _widen(fun(np.maximum(al, domain_lo)), fun(ah))
        return lo, hi

    return apply


_UNARY = {
    ca.OP_NEG: _neg,
    ca.OP_TWICE: _twice,
    ca.OP_SQ: _sq,
    ca.OP_SQRT: _sqrt,
    ca.OP_INV: _inv,
    ca.OP_FABS: _fabs,
    ca.OP_SIN: _sin,
    ca.OP_COS: _cos,
    ca.OP_EXP: _monotone(np.exp),
    ca.OP_LOG: _monotone(np.log, 0.0),
    ca.OP_ATAN: _monotone(np.arctan),
}
_BINARY = {
    ca.OP_ADD: _add,
    ca.OP_SUB: _sub,
    ca.OP_MUL: _mul,
    ca.OP_DIV: _div,
    ca.OP_FMIN: _fmin,
    ca.OP_FMAX: _fmax,
}
SUPPORTED_OPS = sorted(_OP_NAMES[op] for op in (*_UNARY, *_BINARY, ca.OP_CONST, ca.OP_INPUT, ca.OP_OUTPUT))


@dataclass(frozen=True)
class _Group:
    """Instructions of one operation at one depth: results go to slots ``start:stop``."""

    op: int
    start: int
    stop: int
    args: tuple  # one slot-index array per operand
    scale: object = None  # (c, rho), each (k, 1): the constant factors, when each is constant * value


def _group(op, start, stop, args, finite, const_lo, const_hi) -> _Group:
    if op == ca.OP_MUL and all(a in finite or b in finite for a, b in zip(*args)):
        first_const = np.array([a in finite for a in args[0]])
        value = np.where(first_const, args[1], args[0])
        factor = np.where(first_const, args[0], args[1])
        mid, rel = _mid_rel(const_lo[factor], const_hi[factor])
        return _Group(op, start, stop, (value,), (mid, rel))
    return _Group(op, start, stop, args)


def _mid_rel(lo, hi):
    """``(c, rho)`` with ``[lo, hi] ⊆ c [1 - rho, 1 + rho]`` (``lo, hi`` of one sign, or both 0),
    ``rho`` raised by 2 ulp for the rounding of the product and of the widening in :func:`_scale`."""
    c = 0.5 * lo + 0.5 * hi
    with np.errstate(invalid="ignore", divide="ignore"):
        rho = np.where(c == 0, 0.0, _up(np.maximum(c - lo, hi - c)) / np.abs(c))
    return c, _up(rho) + 2 * _EPS


def _scale(scale, al, ah):
    """``[c (1 - rho), c (1 + rho)] * [al, ah]``: for a constant of one sign the product's lower
    end is ``c a - rho |c a|`` at one end of ``[al, ah]`` (that map is monotone in a), so a
    relative widening of the point product's ends (the constant's radius is the outward
    rounding of a folded constant: a few ulp). Measured 3x cheaper than the general product
    on the 456 such instructions of the dA map."""
    c, rho = scale
    pl, ph = c * al, c * ah
    lo, hi = np.minimum(pl, ph), np.maximum(pl, ph)
    return lo - (np.abs(lo) * rho + _TINY), hi + (np.abs(hi) * rho + _TINY)


class IntervalGraph:
    """Interval extension of ``f(p, x)`` for fixed ``p``: ``enclose(lo, hi)`` over boxes of ``x``.

    ``f`` is an SX Function whose first input is the design (bound to ``p``, exact) and whose
    second input is the pose; every output is returned dense (structural zeros are ``[0, 0]``).
    """

    def __init__(self, f: ca.Function, p):
        if not f.is_a("SXFunction"):
            raise ValueError(f"interval graph: {f.name()} is not an SX Function (walkable instruction by instruction)")
        if f.n_in() != 2:
            raise ValueError(f"interval graph: {f.name()} must take (p, x), it takes {f.n_in()} inputs")
        p = np.asarray(p, float).ravel()
        if p.size != f.nnz_in(0):
            raise ValueError(f"interval graph: {f.name()} takes {f.nnz_in(0)} design values, got {p.size}")
        self.name = f.name()
        self.n_x = f.nnz_in(1)
        self._shapes = [f.size_out(i) for i in range(f.n_out())]
        self._dense = [np.array(f.sparsity_out(i).find(), int) for i in range(f.n_out())]
        self._compile(f, p)

    def _compile(self, f, p):
        slot_of_work: dict = {}
        const_val: list = []  # values known before any box: constants and design numbers
        level: list = []  # per slot, 0 for constants / inputs
        x_slots = {}
        ops = []  # (op, out_slot, arg_slots)
        outputs: list = [{} for _ in range(f.n_out())]
        n_slots = 0
        for k in range(f.n_instructions()):
            op = f.instruction_id(k)
            i_in, i_out = f.instruction_input(k), f.instruction_output(k)
            if op == ca.OP_OUTPUT:
                outputs[i_out[0]][i_out[1]] = slot_of_work[i_in[0]]
                continue
            slot = n_slots
            n_slots += 1
            if op == ca.OP_CONST:
                const_val.append((slot, float(f.instruction_constant(k))))
                level.append(0)
            elif op == ca.OP_INPUT:
                if i_in[0] == 0:
                    const_val.append((slot, float(p[i_in[1]])))
                else:
                    x_slots[slot] = i_in[1]
                level.append(0)
            elif op in _UNARY or op in _BINARY:
                arity = 1 if op in _UNARY else 2
                args = tuple(slot_of_work[w] for w in i_in[:arity])
                ops.append((op, slot, args))
                level.append(1 + max(level[a] for a in args))
            else:
                name = _OP_NAMES.get(op, str(op))
                raise ValueError(
                    f"interval graph: {f.name()} uses {name}, which has no interval extension here "
                    f"(supported: {', '.join(SUPPORTED_OPS)})"
                )
            slot_of_work[i_out[0]] = slot
        # constant folding: a slot depending on no pose value is evaluated once, here
        depends = np.zeros(n_slots, bool)
        depends[list(x_slots)] = True
        lo0 = np.zeros((n_slots, 1))
        hi0 = np.zeros((n_slots, 1))
        for slot, v in const_val:
            lo0[slot] = hi0[slot] = v
        varying = []
        for op, slot, args in ops:
            if any(depends[a] for a in args):
                depends[slot] = True
                varying.append((op, slot, args))
            else:
                lo0[slot], hi0[slot] = _apply(op, [(lo0[a], hi0[a]) for a in args])
        groups: dict = {}
        finite_const = {  # constants that scale a value: finite, and either exactly 0 or of one sign
            s
            for s in np.flatnonzero(~depends)
            if np.isfinite(lo0[s, 0])
            and np.isfinite(hi0[s, 0])
            and (lo0[s, 0] > 0 or hi0[s, 0] < 0 or lo0[s, 0] == hi0[s, 0] == 0)
        }
        for op, slot, args in varying:
            scaled = op == ca.OP_MUL and any(a in finite_const for a in args)
            groups.setdefault((level[slot], op, scaled), []).append((slot, args))
        # slots renumbered: constants, pose inputs, then each group's results side by side
        const = np.flatnonzero(~depends)
        order = [*const, *x_slots]
        for key in sorted(groups, key=lambda kv: kv[0]):
            order += [s for s, _ in groups[key]]
        new = np.empty(n_slots, int)
        new[order] = np.arange(len(order))
        self._n_slots = len(order)
        self._n_const = len(const)
        self._const_lo, self._const_hi = lo0[const], hi0[const]
        self._x_index = np.array(list(x_slots.values()), int)
        finite = {new[s] for s in finite_const}
        self._groups = []
        at = len(const) + len(x_slots)
        for key in sorted(groups, key=lambda kv: kv[0]):
            items = groups[key]
            args = tuple(np.array([new[a[i]] for _, a in items]) for i in range(len(items[0][1])))
            self._groups.append(_group(key[1], at, at + len(items), args, finite, self._const_lo, self._const_hi))
            at += len(items)
        self._outputs = [np.array([new[out[j]] for j in range(len(out))], int) for out in outputs]

    @property
    def n_levels(self) -> int:
        return len(self._groups)

    def enclose(self, lo, hi) -> list:
        """Enclosures over the boxes ``[lo[b], hi[b]]`` (each ``(n_boxes, n_x)``): per output a
        pair ``(out_lo, out_hi)`` of shape ``(n_boxes, rows, cols)`` (``(n_boxes, rows)`` for
        column vectors)."""
        lo = np.atleast_2d(np.asarray(lo, float))
        hi = np.atleast_2d(np.asarray(hi, float))
        if lo.shape != hi.shape or lo.shape[1] != self.n_x:
            raise ValueError(f"interval graph {self.name}: boxes must be (n, {self.n_x}), got {lo.shape}, {hi.shape}")
        n = lo.shape[0]
        wl = np.empty((self._n_slots, n))
        wh = np.empty((self._n_slots, n))
        nc, nx = self._n_const, len(self._x_index)
        wl[:nc], wh[:nc] = self._const_lo, self._const_hi
        wl[nc : nc + nx], wh[nc : nc + nx] = lo.T[self._x_index], hi.T[self._x_index]
        for g in self._groups:
            if g.scale is not None:  # a constant times a value
                a = g.args[0]
                wl[g.start : g.stop], wh[g.start : g.stop] = _scale(g.scale, wl[a], wh[a])
            else:
                wl[g.start : g.stop], wh[g.start : g.stop] = _apply(g.op, [(wl[a], wh[a]) for a in g.args])
        result = []
        for (rows, cols), slots, dense in zip(self._shapes, self._outputs, self._dense):
            out_lo = np.zeros((n, rows * cols))
            out_hi = np.zeros((n, rows * cols))
            v_lo, v_hi = wl[slots], wh[slots]  # copies
            bad = np.isnan(v_lo) | np.isnan(v_hi)
            if bad.any():
                v_lo[bad], v_hi[bad] = -_INF, _INF
            out_lo[:, dense] = v_lo.T
            out_hi[:, dense] = v_hi.T
            shape = (n, rows) if cols == 1 else (n, cols, rows)
            out_lo, out_hi = out_lo.reshape(shape), out_hi.reshape(shape)
            if cols != 1:  # CasADi stores column-major
                out_lo, out_hi = out_lo.transpose(0, 2, 1), out_hi.transpose(0, 2, 1)
            result.append((out_lo, out_hi))
        return result


def _apply(op, operands):
    if op in _UNARY:
        return _UNARY[op](*operands[0])
    (al, ah), (bl, bh) = operands
    return _BINARY[op](al, ah, bl, bh)
