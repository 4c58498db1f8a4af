"""design/sobol.py (the box search's samples without importing scipy.stats) against scipy's
``qmc.Sobol``: the same points unscrambled, and a scramble that keeps the sequence's nets."""

import warnings

import numpy as np
import pytest

from casadi_pm.design.sobol import MAX_DIMENSION, Sobol


def _scipy(dim, n):
    from scipy.stats import qmc

    with warnings.catch_warnings():  # n not a power of 2
        warnings.simplefilter("ignore")
        return qmc.Sobol(dim, scramble=False).random(n)


def test_unscrambled_points_are_scipys():
    ours = Sobol(MAX_DIMENSION, scramble=False)
    got = np.vstack([ours.random(300), ours.random(724)])  # continued across calls
    assert np.array_equal(got, _scipy(MAX_DIMENSION, 1024))


def _counts(x, k, l, m_k, m_l):
    """Points per elementary interval of 2^-m_k by 2^-m_l in the projection on (k, l)."""
    cell = (x[:, k] * 2**m_k).astype(int) * 2**m_l + (x[:, l] * 2**m_l).astype(int)
    return np.bincount(cell, minlength=2 ** (m_k + m_l))


def test_the_scramble_keeps_the_nets_of_the_sequence():
    plain = _scipy(6, 1024)
    scrambled = Sobol(6, seed=0).random(1024)
    assert np.all((scrambled >= 0) & (scrambled < 1))
    assert not np.allclose(scrambled, plain)
    for k in range(6):  # every 1-D projection: one point in each of 1024 cells
        assert np.all(np.bincount((scrambled[:, k] * 1024).astype(int), minlength=1024) == 1)
    for k in range(6):
        for l in range(k + 1, 6):
            for m_k in (3, 5, 7):
                # the largest count per elementary interval (2^t for a (t, 10, 2)-net) is kept
                assert _counts(scrambled, k, l, m_k, 10 - m_k).max() == _counts(plain, k, l, m_k, 10 - m_k).max()


def test_a_seed_gives_one_sequence():
    a, b, c = Sobol(3, seed=7), Sobol(3, seed=7), Sobol(3, seed=8)
    assert np.array_equal(a.random(64), b.random(64))
    assert np.array_equal(a.random(10), b.random(10))
    assert not np.array_equal(Sobol(3, seed=7).random(64), c.random(64))


def test_dimensions_beyond_the_table_are_refused():
    with pytest.raises(ValueError, match="dimensions"):
        Sobol(MAX_DIMENSION + 1)
