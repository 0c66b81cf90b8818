"""The PBH stabilizability test and the not-stabilizable error it leads to."""

from __future__ import annotations

import pytest

from parallel_lqr import NotStabilizableError
from parallel_lqr.fixed_point import tangent_linearization
from parallel_lqr.lqr import FixedPointLQR
from parallel_lqr.preload import holding_equilibrium
from parallel_lqr.stabilizability import stabilizability


def test_minimum_norm_action_at_upright_is_refused_with_the_package_error(five_bar):
    eq = holding_equilibrium(five_bar, "upright", preload=0.0)
    a, b, _ = tangent_linearization(five_bar, eq.x, eq.u)
    report = stabilizability(a, b)
    assert not report.stabilizable and report.uncontrollable.real.max() > 1.0
    with pytest.raises(NotStabilizableError, match="preload") as info:
        FixedPointLQR(five_bar, eq)
    assert info.value.modes.size == 1
