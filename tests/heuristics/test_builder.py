"""The cycle builder: cycles to verified hand-off schedules (Theorem 2 in slots)."""

from __future__ import annotations

import pytest

from uavmilp import SlottedInstance, uniform_instance
from uavmilp.heuristics.builder import build_cycles, dividing_dwell, max_dwell


def test_builder_fleet_is_theorem2_in_slots():
    inst = uniform_instance(3, 60, 30, 1, 1, 2)
    d = max_dwell(inst, [1, 2, 3])
    assert d == (30 - 4) // 3
    built = build_cycles(inst, [[1, 2, 3]])
    assert built.report.ok
    assert built.cycles[0].rows == 3 + -(-(3 + 1 + 2) // d)


def test_builder_rejects_non_partition():
    inst = uniform_instance(3, 10, 30)
    with pytest.raises(ValueError, match="cycles"):
        build_cycles(inst, [[1, 2]])


def test_lower_dwell_when_first_wave_runs_out():
    # Subarea 2 costs much more to cover, so the first UAV at level 2 (which
    # covers D + 1 slots) runs dry with the steady dwell; the builder lowers it.
    inst = uniform_instance(2, 40, 36, 1, 1, 0).with_changes(cover_energy=(0.0, 1.0, 10.0))
    built = build_cycles(inst, [[1, 2]])
    assert built.report.ok
    assert built.cycles[0].dwell_slots < max_dwell(inst, [1, 2])
    assert built.notes


def test_cycle_that_cannot_run_in_slots_is_split():
    # E = 6 with zero move energies: the first UAV at the last level covers
    # D + 3 slots and runs dry even at dwell 1, so the cycle runs subarea by subarea.
    inst = SlottedInstance(4, 17, 6.0, (0.0, 1.0, 2.0, 1.0, 1.0), [[0.0] * 5] * 5, 0, name="split")
    built = build_cycles(inst, [[4, 3, 2, 1]])
    assert built.report.ok and built.split == (0,)
    assert [c.subareas for c in built.cycles] == [(4,), (3,), (2,), (1,)]
    assert any("run alone" in note for note in built.notes)


def test_dividing_dwell():
    assert dividing_dwell(12, 5) == 4 and dividing_dwell(7, 6) == 1 and dividing_dwell(10, 10) == 10


def test_max_dwell_within_the_tolerance():
    # path 0 -> 1 -> 0 costs 2, D covers cost D: E = 12 - 5e-9 still holds D = 10 within eps
    inst = uniform_instance(1, 20, 11.999999995, 1, 1, 0)
    assert max_dwell(inst, [1]) == 10
