"""Cutting a periodic schedule out of a long P-periodic horizon run."""

from __future__ import annotations

import pytest

from uavmilp import uniform_instance, verify
from uavmilp.heuristics import HeuristicFailed, spares
from uavmilp.heuristics.periodic import periodize
from uavmilp.schedule import Schedule


def test_a_periodic_pattern_is_cut_and_verifies():
    inst = uniform_instance(3, 10, 7, 1, 1, 1, mode="periodic")
    p = spares.plan(inst)
    schedule = periodize(inst, lambda long: spares.build(long, p))
    assert schedule.mode == "periodic" and schedule.slots == 10
    assert sorted(schedule.successor) == list(range(schedule.rows))
    rep = verify(inst, schedule)
    assert rep.ok, rep.violations[:3]
    assert rep.fleet == spares.uniform_fleet(3, 5, 1)


def test_a_pattern_that_never_repeats_is_a_failure_not_a_crash():
    inst = uniform_instance(1, 4, 4, 1, 1, 0, mode="periodic")

    def growing(long):
        import numpy as np

        kind = np.zeros((long.slots, long.slots), dtype=np.int8)
        for m in range(long.slots):  # row m moves only in slot m: every period looks different
            kind[m, m] = 3
        src = np.zeros_like(kind, dtype=np.int32)
        dst = np.zeros_like(kind, dtype=np.int32)
        dst[np.arange(long.slots), np.arange(long.slots)] = 1
        return Schedule(kind, src, dst, long.name)

    with pytest.raises(HeuristicFailed, match="periodic"):
        periodize(inst, growing)
