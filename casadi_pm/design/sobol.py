"""Scrambled Sobol points in NumPy, for the box search's samples (design/box_exchange.py).

``scipy.stats.qmc.Sobol`` would do, but importing it imports all of ``scipy.stats``
(``qmc`` is one of its submodules, so the package's ``__init__`` runs first): measured 1.45 s
of a 3.81 s box exchange on this project's 2-core machine, more than the exchange's own solve.
This is the same construction for the few dimensions of a pose box: Sobol's sequence with the
direction numbers of Joe and Kuo (``new-joe-kuo-6.21201``, the table scipy uses; the tests
compare the unscrambled points with scipy's), in Gray-code order, scrambled by a random
linear matrix scramble and a digital shift (Owen's LMS + shift, as scipy's ``scramble=True``),
which keeps every (t, m, s)-net property of the sequence: each block of 2^m points from the
start has exactly one point in each elementary interval of volume 2^-m it would have
unscrambled, and 2^m points balance every 1-D projection over the 2^m equal cells.
"""

from __future__ import annotations

import numpy as np

BITS = 30  # binary digits per coordinate (scipy's default); at most 2^30 points
# Joe & Kuo's primitive polynomials (degree s, coefficients a) and initial direction numbers m
# for dimensions 2.. (dimension 1 is the van der Corput sequence)
_JOE_KUO = (
    (1, 0, (1,)),
    (2, 1, (1, 3)),
    (3, 1, (1, 3, 1)),
    (3, 2, (1, 1, 1)),
    (4, 1, (1, 1, 3, 3)),
    (4, 4, (1, 3, 5, 13)),
    (5, 2, (1, 1, 5, 5, 17)),
    (5, 4, (1, 1, 5, 5, 5)),
    (5, 7, (1, 1, 7, 11, 19)),
)
MAX_DIMENSION = 1 + len(_JOE_KUO)


def direction_numbers(dim: int) -> np.ndarray:
    """``v`` (dim, BITS) as integers: ``v[d, j]`` is the j-th direction number of dimension d
    scaled by 2^BITS (bit ``BITS - 1 - j`` and below)."""
    if not 1 <= dim <= MAX_DIMENSION:
        raise ValueError(f"sobol: 1 .. {MAX_DIMENSION} dimensions, got {dim}")
    v = np.zeros((dim, BITS), np.uint64)
    v[0] = [1 << (BITS - 1 - j) for j in range(BITS)]
    for d in range(1, dim):
        s, a, m = _JOE_KUO[d - 1]
        mm = list(m)
        for j in range(s, BITS):  # m_j = 2 a_1 m_{j-1} ^ ... ^ 2^{s-1} a_{s-1} m_{j-s+1} ^ 2^s m_{j-s} ^ m_{j-s}
            new = mm[j - s] ^ (mm[j - s] << s)
            for k in range(1, s):
                if (a >> (s - 1 - k)) & 1:
                    new ^= mm[j - k] << k
            mm.append(new)
        v[d] = [mm[j] << (BITS - 1 - j) for j in range(BITS)]
    return v


class Sobol:
    """Successive points of one (scrambled) Sobol sequence in ``[0, 1)^dim``: ``random(n)``
    gives the next ``n``, as scipy's ``qmc.Sobol(dim, scramble=..., seed=...).random(n)``
    (the same points unscrambled; scrambled, another draw of the same scramble)."""

    def __init__(self, dim: int, scramble: bool = True, seed=None):
        v = direction_numbers(dim)
        self.dim = dim
        shift = np.zeros(dim, np.uint64)
        if scramble:
            rng = np.random.default_rng(seed)
            # linear matrix scramble: each dimension's digits times a random lower-triangular
            # binary matrix with unit diagonal (row i: digit i from the top, BITS - 1 - i as a bit)
            ltm = np.tril(rng.integers(0, 2, (dim, BITS, BITS), dtype=np.uint64), -1)
            ltm[:, np.arange(BITS), np.arange(BITS)] = 1
            place = np.arange(BITS - 1, -1, -1, dtype=np.uint64)  # digit i (from the top) is bit BITS-1-i
            bits = (v[:, :, None] >> place) & np.uint64(1)  # (d, j, digit)
            digits = (bits @ ltm.transpose(0, 2, 1)) & np.uint64(1)  # (d, j, digit): L times each number's digits
            v = (digits << place).sum(axis=2, dtype=np.uint64)
            shift = (rng.integers(0, 2, (dim, BITS), dtype=np.uint64) << place).sum(axis=1, dtype=np.uint64)
        self._v = v
        self._state = shift.copy()  # the point of index 0 (Gray code 0): the shift itself
        self._index = 0

    def random(self, n: int) -> np.ndarray:
        """The next ``n`` points, (n, dim)."""
        n = int(n)
        if self._index + n > 2**BITS:
            raise ValueError(f"sobol: at most 2^{BITS} points")
        out = np.empty((n, self.dim), np.uint64)
        state = self._state
        for i in range(n):
            k = self._index + i
            if k > 0:  # Gray-code order: point k flips the direction number of k's lowest set bit
                state = state ^ self._v[:, (k & -k).bit_length() - 1]
            out[i] = state
        self._state = state
        self._index += n
        return out.astype(float) / 2.0**BITS
