"""The one energy tolerance and the slot counts that err the safe way."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from uavmilp.energy import REL_TOL, fits, slots_safe, slots_upper, tolerance


def test_tolerance_is_relative():
    assert tolerance(12.0) == pytest.approx(12e-9) and REL_TOL == 1e-9
    assert fits(-1.1e-8, 12.0) and not fits(-1.3e-8, 12.0)


def test_knife_edge():
    e = 11.999999995  # 10 covers and two moves of 1 cost 12 = E + 5e-9 < E + eps
    assert slots_upper(e - 2, 1.0, e) == 10
    assert slots_safe(e - 2, 1.0, e) == 10
    assert slots_safe(-1.0, 1.0, e) == -1 and slots_upper(-1.0, 1.0, e) == -1


@given(st.floats(0, 1e6), st.floats(1e-3, 1e3), st.floats(1e-3, 1e6))
def test_safe_never_above_upper_and_both_near_the_quotient(budget, per, battery):
    lo, hi = slots_safe(budget, per, battery), slots_upper(budget, per, battery)
    assert lo <= hi <= lo + 1
    assert budget - lo * per >= -tolerance(battery)  # what the safe count promises
