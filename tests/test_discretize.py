from __future__ import annotations

import dataclasses
import math

import pytest

from uavmilp import InputError, discretize, read_instance
from uavmilp.discretize import check_physical_size, distances_m, slots_for
from uavmilp.limits import DEFAULT_LIMITS
from uavmilp.physical import Radio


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


def test_limits_refuse_before_the_distance_matrix_is_built(paper_path):
    phys = read_instance(paper_path)
    many = dataclasses.replace(phys, centres_m=((10.0, 10.0),) * 3000)
    with pytest.raises(InputError) as err:
        discretize(many, DEFAULT_LIMITS)
    assert err.value.field == "subareas_m" and err.value.value == 3000
    long = dataclasses.replace(phys, duration_min=1e6)
    with pytest.raises(InputError) as err:
        discretize(long, DEFAULT_LIMITS)
    assert err.value.field == "duration_min" and err.value.value == 1e6
    assert discretize(long).horizon == 400_001  # without limits only the hard ones apply


def test_derived_values_out_of_range_say_where_they_come_from(paper_path):
    phys = read_instance(paper_path)
    loud = dataclasses.replace(
        phys, radio=Radio(received_power_dbm=100, carrier_hz=1e12, xi_los_db=200, xi_nlos_db=200)
    )
    with pytest.raises(InputError) as err:
        discretize(loud)
    assert err.value.field.startswith("cover_energy") and "derived from the physical fields" in err.value.field


def test_physical_size_check(paper_path, data_dir):
    est = check_physical_size(read_instance(paper_path), DEFAULT_LIMITS)
    assert est is not None and est.subareas == 16 and est.run_slots == 194
    # cannot be discretized at all: that error is the methods' to report, not the guard's
    assert check_physical_size(read_instance(data_dir / "bad-physical-slow-move.json"), DEFAULT_LIMITS) is None


def test_discretize_refuses_what_is_not_physical(paper_path):
    slotted = discretize(read_instance(paper_path))
    with pytest.raises(InputError, match=r"^physical: is a slotted instance already"):
        discretize(slotted)
    with pytest.raises(InputError, match=r"^physical: must be a PhysicalInstance"):
        discretize({"format": "uavmilp-physical/1"})
    with pytest.raises(InputError, match=r"^limits: must be a uavmilp\.Limits"):
        discretize(read_instance(paper_path), {"max_slots": 5})


def test_a_move_longer_than_a_slot_says_so_in_a_sentence(paper_path):
    slow = dataclasses.replace(read_instance(paper_path), speed_m_s=0.5)
    with pytest.raises(InputError) as err:
        discretize(slow)
    assert err.value.field == "slot_min"
    assert err.value.why.startswith("is shorter than the move 0->16: ")
    assert err.value.why.endswith("min, and every move must fit in one slot")
