"""What the heuristics declare to the size guard (uavmilp.heuristics.size)."""

from __future__ import annotations

from uavmilp import uniform_instance
from uavmilp.heuristics import HEURISTICS, size
from uavmilp.limits import run_slots


def test_relief_rows_by_hand():
    # battery 10, moves 1 + 1: D = 8 cover slots per sortie; Tc + 2 = 52 slots away: 1 + ceil(52 / 8) = 8 rows
    inst = uniform_instance(2, 200, 10, 1, 1, 50)
    assert size.direct_dwells(inst) == [8, 8]
    assert size.relief_rows(inst, 201) == 16
    assert size.relief_cells(inst, 201) == 16 * 201
    assert size.relief_rows(inst, 4) == 2 * (1 + 1)  # never more than one row per relief


def test_every_registered_heuristic_declares_at_least_its_schedule():
    inst = uniform_instance(3, 40, 12, 1, 1, 4, mode="periodic")
    floor = size.relief_cells(inst, run_slots(inst.horizon, inst.mode))
    assert all(h.estimate_cells(inst) >= floor for h in HEURISTICS.values())
    name, cells = size.heaviest(inst)
    assert name == "sm" and cells == floor  # equal dwells: no spares table, and ties go to the first


def test_heaviest_reads_the_registry_at_every_call(monkeypatch):
    inst = uniform_instance(2, 24, 10)

    class Big:
        def estimate_cells(self, instance):
            return 7 * 10**9

    monkeypatch.setitem(HEURISTICS, "big", Big())
    assert size.heaviest(inst) == ("big", 7 * 10**9)
