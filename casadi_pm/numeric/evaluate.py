"""Calling CasADi Functions on NumPy arrays without DM round trips.

Converting a DM to NumPy goes element by element through Python; for the batched
closure Jacobians of the mode enumeration that costs more than the evaluation itself.
:class:`NumericFunction` binds persistent NumPy buffers to the Function once
(``Function.buffer``) and scatters sparse outputs into dense arrays with precomputed
indices.
"""

from __future__ import annotations

import numpy as np


class NumericFunction:
    def __init__(self, function):
        self.function = function
        self.name = function.name()
        self._buf, self._trigger = function.buffer()
        self._args = []
        for i in range(function.n_in()):
            sp = function.sparsity_in(i)
            if not sp.is_dense():
                raise ValueError(f"{self.name}: input {function.name_in(i)} must be dense")
            a = np.zeros(sp.nnz())
            self._buf.set_arg(i, a.data)  # a memoryview of a
            self._args.append(a)
        self._res, self._scatter = [], []
        for i in range(function.n_out()):
            sp = function.sparsity_out(i)
            r = np.zeros(sp.nnz())
            self._buf.set_res(i, r.data)
            self._res.append(r)
            rows, cols = sp.get_triplet()
            self._scatter.append((sp.size1(), sp.size2(), np.asarray(rows, int), np.asarray(cols, int), sp.is_dense()))

    def __call__(self, *args):
        for a, v in zip(self._args, args):
            a[:] = np.ravel(np.asarray(v, float), order="F")
        self._trigger()
        out = []
        for r, (n1, n2, rows, cols, dense) in zip(self._res, self._scatter):
            if dense:
                m = r.reshape((n2, n1)).T.copy()
            else:
                m = np.zeros((n1, n2))
                m[rows, cols] = r
            out.append(m)
        return out
