"""The discretisation the filters share."""

from __future__ import annotations

import numpy as np

from parallel_lqr.manifold_filter import discretize


def test_van_loan_discretisation_of_a_double_integrator_is_the_closed_form():
    a = np.array([[0.0, 1.0], [0.0, 0.0]])
    w = np.diag([0.0, 3.0])
    phi, qd = discretize(a, w, 0.1)
    np.testing.assert_allclose(phi, [[1, 0.1], [0, 1]], atol=1e-14)
    np.testing.assert_allclose(
        qd, 3.0 * np.array([[0.1**3 / 3, 0.1**2 / 2], [0.1**2 / 2, 0.1]]), atol=1e-14
    )
