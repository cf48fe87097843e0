from __future__ import annotations

import dataclasses
import math

import pytest

from uavmilp import InputError, discretize, read_instance
from uavmilp.discretize import distances_m, slots_for


def test_paper_instance_discretizes_conservatively(paper_path):
    phys = read_instance(paper_path)
    inst = discretize(phys)
    assert inst.subareas == 16
    assert inst.charge_slots == 2  # 5 min / 2.5 min
    assert inst.horizon == 193  # 480 min = 192 coverage slots, plus the slot home
    slot_s = phys.slot_min * 60
    # A covering slot: cover power for the whole slot, rounded up.
    assert inst.cover[1] >= phys.cover_power_w * slot_s / 3600
    assert inst.cover[1] - phys.cover_power_w * slot_s / 3600 < 1e-6
    # A move: flight, then hovering out the slot; never less than either part alone.
    d = distances_m(phys)
    fly = d[0, 16] / phys.speed_m_s
    expect = (phys.travel_power_w * fly + phys.cover_power_w * (slot_s - fly)) / 3600
    assert inst.move[0, 16] >= expect and inst.move[0, 16] - expect < 1e-6
    assert inst.battery <= phys.battery_wh


def test_slots_round_up():
    assert slots_for(5.0, 2.5) == 2
    assert slots_for(5.1, 2.5) == 3
    assert slots_for(0.0, 2.5) == 0


def test_move_longer_than_a_slot_says_how_long(data_dir):
    phys = read_instance(data_dir / "bad-physical-slow-move.json")
    with pytest.raises(InputError) as err:
        discretize(phys)
    assert err.value.field == "slot_min"
    # farthest centre (3750, 3750) m from the station at 12 m/s
    minutes = math.hypot(3750, 3750) / 12 / 60
    assert f"{minutes:.2f} min" in str(err.value)


def test_periodic_physical_gives_period(paper_path):
    phys = dataclasses.replace(read_instance(paper_path), mode="periodic", duration_min=60.0)
    inst = discretize(phys)
    assert inst.mode == "periodic" and inst.horizon == 24
