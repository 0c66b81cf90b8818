"""The LQR weights Q and R: per-joint gains and the up-front check of bad weights."""

from __future__ import annotations

import numpy as np
import pytest

from parallel_lqr import ControllerError
from parallel_lqr.lqr import FixedPointLQR
from parallel_lqr.preload import holding_equilibrium
from parallel_lqr.weights import weights


def test_per_joint_weights_and_bad_weights(five_bar):
    q, r = weights(five_bar, k_q={"q1": 5.0}, k_v=1.0, k_u={"q5": 3.0})
    assert q[0, 0] == 5.0 and q[1, 1] == 0.0 and q[4, 4] == 1.0
    assert r[0, 0] == 1.0 and r[1, 1] == 3.0
    with pytest.raises(ControllerError, match="unknown joint.*'q9'"):
        weights(five_bar, k_q={"q9": 1.0})
    eq = holding_equilibrium(five_bar, "home")
    with pytest.raises(ControllerError, match="Q must be a 8x8 matrix"):
        FixedPointLQR(five_bar, eq, Q=np.eye(3))
    with pytest.raises(ControllerError, match="R must be positive definite"):
        FixedPointLQR(five_bar, eq, R=np.zeros((2, 2)))
    with pytest.raises(ControllerError, match="Q must be a symmetric matrix"):
        FixedPointLQR(five_bar, eq, Q=np.triu(np.ones((8, 8))))
