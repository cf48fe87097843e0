"""The size guard: estimates before allocation, and policy limits a caller can raise."""

from __future__ import annotations

import pytest

from uavmilp import InputError, Limits, uniform_instance
from uavmilp.limits import check_int, check_real, check_shape, check_size, estimate_size, run_slots


def test_run_slots():
    assert run_slots(24, "horizon") == 25
    assert run_slots(10, "periodic") > 10 * 10  # periodic heuristics run many periods


def test_estimate_grows_with_the_instance():
    small = estimate_size(uniform_instance(2, 24, 10))
    big = estimate_size(uniform_instance(20, 240, 10))
    assert big.cells > small.cells and big.rows > small.rows and big.memory_bytes > small.memory_bytes


def test_policy_limits_refuse_and_can_be_raised():
    inst = uniform_instance(50, 400, 10)
    with pytest.raises(InputError, match="--max-subareas"):
        check_size(inst, Limits(max_subareas=10))
    check_size(inst, Limits(max_subareas=100))  # raised: accepted
    with pytest.raises(InputError) as err:
        check_shape(5, 10**6, 0, "horizon", Limits(max_slots=1000))
    assert err.value.field == "horizon" and "--max-slots" in str(err.value)


def test_limits_validate_themselves():
    with pytest.raises(InputError, match=r"limits\.max_slots"):
        Limits(max_slots=0)


def test_number_checks():
    assert check_int("n", 5, minimum=1) == 5
    for bad in (True, 5.0, "5", 0):
        with pytest.raises(InputError):
            check_int("n", bad, minimum=1)
    assert check_real("x", 10**400 // 10**399, 0.0, 100.0) == 10.0
    with pytest.raises(InputError):
        check_real("x", 10**400, 0.0, 1e15)  # compared before conversion: no OverflowError
