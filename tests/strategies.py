"""Hypothesis strategies shared by the tests: small random slotted instances."""

from __future__ import annotations

from hypothesis import strategies as st

from uavmilp import SlottedInstance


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
