"""Every registered heuristic implements the protocol and returns a HeuristicRun."""

from __future__ import annotations

import pytest

from uavmilp import uniform_instance
from uavmilp.heuristics import HEURISTICS, Heuristic, HeuristicRun


@pytest.mark.parametrize("name", sorted(HEURISTICS))
def test_registered_heuristics_follow_the_protocol(name):
    h = HEURISTICS[name]
    assert isinstance(h, Heuristic) and h.name == name and h.summary
    assert h.warm_start_max_subareas is None or h.warm_start_max_subareas >= 0
    run = h.run(uniform_instance(2, 12, 6, 1, 1, 1))
    assert isinstance(run, HeuristicRun) and run.schedule.slots == 13 and run.stats is not None
