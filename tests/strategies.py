"""Hypothesis strategies shared by the tests: small random slotted instances."""

from __future__ import annotations

from hypothesis import strategies as st

from uavmilp import PhysicalInstance, SlottedInstance


@st.composite
def tiny_instances(draw, max_n=2, horizon=(2, 7), battery=(3, 7), modes=("horizon",)):
    """Integer energies: moves 0..2, covers 1..2, Tc 0..2."""
    n = draw(st.integers(1, max_n))
    e = [[0.0 if i == j else float(draw(st.integers(0, 2))) for j in range(n + 1)] for i in range(n + 1)]
    return SlottedInstance(
        subareas=n,
        horizon=draw(st.integers(*horizon)),
        battery=float(draw(st.integers(*battery))),
        cover_energy=(0.0, *(float(draw(st.integers(1, 2))) for _ in range(n))),
        move_energy=e,
        charge_slots=draw(st.integers(0, 2)),
        mode=draw(st.sampled_from(modes)),
        name="hyp",
    )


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
