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


def _estimate_before_the_heuristics_declared_their_sizes(instance):
    """(rows, cells) by the formula limits.estimate_size hard-coded up to 0.2, kept as the reference."""
    import math

    tc, periodic = instance.charge_slots, instance.mode == "periodic"
    run = run_slots(instance.horizon, instance.mode)
    spare = instance.battery - instance.move[0, 1:] - instance.move[1:, 0]
    dwell = [max(1, math.floor(float(s) / float(c) + 1e-9)) if s >= 0 else 1 for s, c in zip(spare, instance.cover[1:])]
    rows = sum(1 + min(-(-(tc + 2) // d), -(-run // d)) for d in dwell)
    cells = rows * run

    def first_block(period, d):
        count = -(-period // d)
        base, extra = divmod(period, count)
        return base + 1 if extra else base

    distinct = {first_block(instance.horizon, d) if periodic else d for d in dwell}
    if len(distinct) > 1:
        cells += sum(distinct) * ((4 * instance.horizon if periodic else instance.horizon) + tc + 3)
    return rows, cells


@pytest.mark.parametrize("mode", ["horizon", "periodic"])
@pytest.mark.parametrize(
    "n, horizon, battery, cover, move, tc",
    [
        (2, 24, 10, 1, 1, 1),  # uniform, short
        (3, 200, 10, 1, 1, 50),  # long charge
        (2, 1000, 1e6, [1, 2], 1, 3),  # per-subarea cover: the spares table counts
        (4, 97, 300, [1, 3, 7, 2], 2, 5),  # four distinct dwells, a prime period
        (3, 60, 5, [1, 1, 1], 3, 0),  # a sortie that cannot be flown counts 1 slot
        (3, 12, 40, [2, 5, 5], 1, 2),  # dwells larger than the period
    ],
)
def test_estimate_is_the_formula_of_before(mode, n, horizon, battery, cover, move, tc):
    """Each heuristic declares its own size now; the guard's numbers are those of before."""
    import numpy as np

    from uavmilp import SlottedInstance

    cover_energy = np.array([0.0, *cover], dtype=float) if isinstance(cover, list) else np.full(n + 1, float(cover))
    move_energy = np.full((n + 1, n + 1), float(move))
    np.fill_diagonal(move_energy, 0.0)
    move_energy[0, 1:] += np.arange(n)  # subareas at different distances from the station
    inst = SlottedInstance(n, horizon, battery, cover_energy, move_energy, tc, mode)
    est = estimate_size(inst)
    assert (est.rows, est.cells) == _estimate_before_the_heuristics_declared_their_sizes(inst)
    assert est.run_slots == run_slots(horizon, mode) and est.timeline_slots == est.run_slots + tc
    assert est.matrix_entries == (n + 1) ** 2 and est.slots == inst.slots


def test_the_size_guard_asks_the_registry_without_loading_scipy():
    """Every read runs the guard, which imports the heuristics: that must stay cheap."""
    import subprocess
    import sys

    code = (
        "import sys; from uavmilp import uniform_instance; from uavmilp.limits import check_size;"
        "check_size(uniform_instance(2, 24, 10));"
        "print('uavmilp.heuristics' in sys.modules, 'scipy.optimize' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["True", "False"]
