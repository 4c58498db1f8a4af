"""Interval matrix products and inverses (certify/interval_linalg.py) against NumPy on sampled
matrices of the interval matrices."""

import numpy as np

from casadi_pm.certify import interval_linalg as il


def _sample(m, r, rng, k):
    return m + r * rng.uniform(-1, 1, (k, *m.shape))


def test_products_enclose_sampled_products():
    rng = np.random.default_rng(11)
    am, bm = rng.normal(size=(5, 6, 6)), rng.normal(size=(5, 6, 6))
    ar, br = 0.1 * rng.uniform(size=(5, 6, 6)), 0.1 * rng.uniform(size=(5, 6, 6))
    cm, cr = il.matmul(am, ar, bm, br)
    pm, pr = il.point_matmul(am[0], bm, br)
    for a, b in zip(_sample(am, ar, rng, 200), _sample(bm, br, rng, 200)):
        assert np.all(np.abs(a @ b - cm) <= cr)
        assert np.all(np.abs(am[0] @ b - pm) <= pr)


def test_inverse_encloses_sampled_inverses_and_proves_regularity():
    rng = np.random.default_rng(5)
    am = np.eye(6) * 3 + rng.normal(size=(4, 6, 6))
    ar = np.full((4, 6, 6), 1e-3)
    regular, beta, c, jm, jr = il.inverse(am, ar)
    assert regular.all() and np.all(beta < 1)
    for a in _sample(am, ar, rng, 200):
        assert np.all(np.abs(np.linalg.inv(a) - jm) <= jr)
    # the refined enclosure is tight for a narrow box: radius about |A^-1| |dA| |A^-1|
    estimate = np.abs(c) @ ar @ np.abs(c)
    assert np.all(jr <= 3 * estimate + 1e-12)


def test_a_box_containing_a_singular_matrix_is_not_proved_regular():
    singular = np.diag([1.0, 2.0, 3.0, 4.0, 5.0, 0.0])
    regular, beta, _, _, jr = il.inverse(singular[None] + 0.01, np.full((1, 6, 6), 0.02))
    assert not regular[0] and beta[0] >= 1 and np.all(np.isinf(jr))
    assert not il.inverse(singular[None], np.zeros((1, 6, 6)))[0][0]


def test_product_radii_cover_the_exact_rounding_and_radius_terms():
    """In exact rational arithmetic: the computed radius of <Am, Ar> <Bm, Br> is at least Rump's
    radius |Am| Br + Ar (|Bm| + Br) plus the midpoint's own error |Am Bm - cm| (the fused
    products of il.matmul and il.point_matmul round their radius terms upward)."""
    from fractions import Fraction

    rng = np.random.default_rng(5)
    am, bm = rng.normal(size=(2, 6, 6)) * 1e3, rng.normal(size=(2, 6, 6))
    ar, br = 1e-20 * rng.uniform(size=(2, 6, 6)), 1e-18 * rng.uniform(size=(2, 6, 6))
    # the stacked path of il._mm: (box, k, rows, cols) by (box, 1, cols, cols)
    cm, cr = il.matmul(am[:, None], ar[:, None], bm[:, None], br[:, None])
    pm, pr = il.point_matmul(am[0], bm, br)

    def exact(a_m, a_r, b_m, b_r, i, j):
        mid = sum(Fraction(a_m[i, k]) * Fraction(b_m[k, j]) for k in range(6))
        rad = sum(
            abs(Fraction(a_m[i, k])) * Fraction(b_r[k, j])
            + Fraction(a_r[i, k]) * (abs(Fraction(b_m[k, j])) + Fraction(b_r[k, j]))
            for k in range(6)
        )
        return mid, rad

    for b in range(2):
        for i in range(6):
            for j in range(6):
                mid, rad = exact(am[b], ar[b], bm[b], br[b], i, j)
                assert abs(mid - Fraction(cm[b, 0, i, j])) + rad <= Fraction(cr[b, 0, i, j])
                mid, rad = exact(am[0], np.zeros((6, 6)), bm[b], br[b], i, j)
                assert abs(mid - Fraction(pm[b, i, j])) + rad <= Fraction(pr[b, i, j])


def test_stacked_products_of_every_broadcast_layout_equal_numpy_matmul():
    # il._mm's per-box products (the right factor one matrix per box; an outer product of
    # two stacks) against NumPy's broadcast matmul, and the enclosure over random points
    rng = np.random.default_rng(5)
    layouts = [
        ((6, 1, 3, 6), (1, 6, 6, 6)),  # entry_hessian's W J D_k times J D_l
        ((2, 1, 3, 1, 4, 5), (1, 3, 1, 2, 5, 6)),
        ((6, 6, 3, 6), (1, 1, 6, 6)),
        ((1, 6, 6), (21, 6, 6)),
        ((3, 6, 6), (3, 6, 6)),
    ]
    for sa, sb in layouts:
        a, b = rng.normal(size=(4, *sa)), rng.normal(size=(4, *sb))
        np.testing.assert_allclose(il._mm(a, b), a @ b, rtol=1e-13, atol=1e-13)
        ar, br = 0.01 * np.abs(rng.normal(size=a.shape)), 0.01 * np.abs(rng.normal(size=b.shape))
        cm, cr = il.matmul(a, ar, b, br)
        for _ in range(20):
            pa = a + ar * rng.uniform(-1, 1, a.shape)
            pb = b + br * rng.uniform(-1, 1, b.shape)
            assert np.all(np.abs(pa @ pb - cm) <= cr)
