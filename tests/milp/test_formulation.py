"""Every registered formulation: a verified schedule is a feasible start, and it decodes back."""

from __future__ import annotations

import pytest

from uavmilp import solve, uniform_instance, verify
from uavmilp.milp import FORMULATIONS, Formulation, MilpParams
from uavmilp.milp.formulation import BuildSpec
from uavmilp.progress import Clock, silent


@pytest.mark.parametrize("name", sorted(n for n, f in FORMULATIONS.items() if isinstance(f, Formulation)))
def test_start_is_feasible_and_decodes_to_the_schedule(name):
    f = FORMULATIONS[name]
    assert isinstance(f, Formulation) and f.name == name and f.summary
    inst = uniform_instance(2, 8, 5, 1, 1, 1)
    assert f.unsupported(inst, MilpParams()) is None
    warm = solve(inst, "spares").schedule
    model = f.build(inst, BuildSpec(fleet_bound=3, max_fleet=warm.fleet), silent(), Clock())
    x = model.start(warm)
    assert x is not None and model.matrix.is_feasible(x)
    back = model.decode(x)
    assert verify(inst, back).ok and back.fleet == warm.fleet
    assert model.gives_bounds and model.proves_infeasible


def test_paper_formulation_refuses_periodic_instances():
    why = FORMULATIONS["paper"].unsupported(uniform_instance(1, 4, 4, mode="periodic"), MilpParams())
    assert why is not None and "horizon" in why
