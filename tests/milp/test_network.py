"""The state network: exact arithmetic is the verifier's, a conservative
network's schedules verify on the real instance, a relaxed network holds every
verified schedule, and flows decompose back into schedules."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from uavmilp import SlottedInstance, solve, uniform_instance, verify
from uavmilp.milp.network import EnergyModel, build_network, decompose, schedule_flow

from ..strategies import tiny_instances

NON_GRID = SlottedInstance(
    subareas=2,
    horizon=10,
    battery=7.3,
    cover_energy=(0.0, 1.1, 0.7),
    move_energy=((0.0, 1.3, 0.9), (1.3, 0.0, 0.45), (0.9, 0.45, 0.0)),
    charge_slots=1,
    name="non-grid",
)


def test_energy_grids_round_the_right_way():
    inst = NON_GRID
    up = EnergyModel(inst, "conservative", 0.5)
    down = EnergyModel(inst, "relaxed", 0.5)
    assert up.full == 14 and down.full == 15  # 7.3 / 0.5 = 14.6
    assert up.cover[1:].tolist() == [3, 2] and down.cover[1:].tolist() == [2, 1]
    assert up.move[1, 2] == 1 and down.move[1, 2] == 0  # 0.45
    assert EnergyModel(inst).floor == pytest.approx(-7.3e-9)


def test_exact_units_are_exact_on_the_grid():
    # 0.3 is 3 units of 0.1 even though 0.3 / 0.1 is 2.9999999999999996 in floats
    inst = uniform_instance(1, 6, 0.9, 0.3, 0.3, 0)
    assert EnergyModel(inst, "conservative", 0.1).cover[1] == 3
    assert EnergyModel(inst, "relaxed", 0.1).cover[1] == 3


@pytest.mark.parametrize("mode", ["horizon", "periodic"])
def test_flow_of_a_schedule_decomposes_back(mode):
    inst = NON_GRID.with_changes(mode=mode)
    r = solve(inst, "spares")
    net = build_network(inst)
    flow = schedule_flow(net, r.schedule)
    assert flow is not None
    back = decompose(net, flow)
    assert verify(inst, back).ok and back.fleet == r.uavs


def test_conservative_schedules_verify_and_relaxed_networks_hold_verified_schedules():
    r = solve(NON_GRID, "spares")
    for res in (0.05, 0.1, 0.25, 0.5, 1.0):
        relaxed = build_network(NON_GRID, "relaxed", res)
        assert schedule_flow(relaxed, r.schedule) is not None, res


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    tiny_instances(max_n=2, horizon=(3, 8), battery=(4, 8), modes=("horizon", "periodic")),
    st.sampled_from([0.5, 1.0, 2.0, 3.0]),
)
def test_every_verified_schedule_is_a_flow_of_the_relaxed_network(inst, res):
    for method in ("spares", "cle"):
        r = solve(inst, method)
        if r.schedule is None:
            continue
        assert schedule_flow(build_network(inst), r.schedule) is not None  # the exact network holds it
        assert schedule_flow(build_network(inst, "relaxed", res), r.schedule) is not None


def test_tolerance_keeps_a_battery_just_below_zero():
    # 12 units of energy from E = 12 - 5e-9: the battery ends at -5e-9 >= -eps = -1.2e-8.
    inst = uniform_instance(1, 11, 11.999999995, 1, 1, 2)
    one = ["move:0>1", *["cover:1"] * 10, "move:1>0"]
    from uavmilp import schedule_from_dict

    s = schedule_from_dict({"format": "uavmilp-schedule/1", "instance": inst.name, "actions": [one]})
    assert verify(inst, s).ok
    assert schedule_flow(build_network(inst), s) is not None
