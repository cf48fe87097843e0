"""Hypothesis: every SM and CLE schedule verifies and its fleet is the one reported."""

from __future__ import annotations

from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from uavmilp import InputError, PhysicalInstance, SlottedInstance, discretize, solve, verify
from uavmilp.bounds import combinatorial_bound


@st.composite
def slotted_instances(draw, max_n=4):
    n = draw(st.integers(1, max_n))
    energy = st.integers(0, 4).map(float)
    move = [[0.0 if i == j else draw(energy) for j in range(n + 1)] for i in range(n + 1)]
    cover = [0.0] + [float(draw(st.integers(1, 3))) for _ in range(n)]
    return SlottedInstance(
        subareas=n,
        horizon=draw(st.integers(2, 40)),
        battery=float(draw(st.integers(4, 40))),
        cover_energy=tuple(cover),
        move_energy=tuple(map(tuple, move)),
        charge_slots=draw(st.integers(0, 4)),
        name="random",
    )


@st.composite
def physical_instances(draw):
    n = draw(st.integers(1, 6))
    side = draw(st.floats(100, 1200))
    pts = tuple((draw(st.floats(0, side)), draw(st.floats(0, side))) for _ in range(n))
    return PhysicalInstance(
        name="random-physical",
        station_m=(0.0, 0.0),
        centres_m=pts,
        cell_radius_m=side / 4,
        battery_wh=draw(st.floats(200, 1500)),
        vehicle_mass_kg=8.5,
        payload_mass_kg=draw(st.floats(0, 2)),
        electronics_power_w=150.0,
        speed_m_s=12.0,
        rotor_area_m2=draw(st.floats(0.2, 0.5)),
        air_density_kg_m3=1.225,
        efficiency=0.5,
        lift_to_drag=3.0,
        slot_min=2.5,
        charge_min=draw(st.sampled_from([0.0, 2.5, 5.0, 10.0])),
        duration_min=draw(st.floats(10, 400)),
    )


def _check(instance, slotted):
    for method in ("sm", "cle"):
        try:
            r = solve(instance, method)
        except InputError:
            assume(False)  # a subarea no UAV can cover: a clear error is the contract
        rep = verify(slotted, r.schedule)
        assert rep.ok, rep.violations[:3]
        assert r.verified and r.uavs == rep.fleet
        bound = combinatorial_bound(slotted)
        assert bound is None or bound <= r.uavs


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(slotted_instances())
def test_slotted_heuristic_schedules_verify(inst):
    _check(inst, inst)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(physical_instances())
def test_physical_heuristic_schedules_verify(phys):
    try:
        slotted = discretize(phys)
    except InputError:
        assume(False)
    _check(phys, slotted)
