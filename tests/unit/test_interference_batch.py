"""The paper's interference rule vectorised over pairs (paper_rule_batch) against the
scalar statement of section 3 (paper_rule), general and parallel axes."""

import numpy as np

from casadi_pm.design.interference import paper_rule, paper_rule_batch


def test_batch_equals_the_scalar_rule():
    rng = np.random.default_rng(0)
    k = 2000
    b1, c1, b2, c2 = (rng.normal(0, 1, (k, 3)) for _ in range(4))
    c2[:20] = b2[:20] + (c1[:20] - b1[:20]) * 0.7  # parallel axes: the scalar branch of its own
    c2[20:30] = b2[20:30] - (c1[20:30] - b1[20:30]) * 1.3  # antiparallel
    d, applies = paper_rule_batch(b1, c1, b2, c2)
    ref = [paper_rule(*rows) for rows in zip(b1, c1, b2, c2)]
    assert np.allclose(d, [r[0] for r in ref], rtol=1e-12, atol=1e-14)
    assert np.array_equal(applies, [r[1] for r in ref])
    assert 0 < applies.sum() < k  # both outcomes occur
