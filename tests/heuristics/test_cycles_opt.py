from __future__ import annotations

import itertools

import pytest
from hypothesis import HealthCheck, assume, given, settings

from uavmilp import SlottedInstance, solve, uniform_instance, verify
from uavmilp.heuristics import HeuristicFailed
from uavmilp.heuristics.builder import build_cycles

from ..strategies import slotted_instances, tiny_instances


def set_partitions(items):
    if not items:
        yield []
        return
    first, rest = items[0], items[1:]
    for part in set_partitions(rest):
        for i in range(len(part)):
            yield [*part[:i], [first, *part[i]], *part[i + 1 :]]
        yield [[first], *part]


def brute_force(inst):
    """Fewest UAVs over every partition into cycles and every visiting order,
    each cycle's cost being the verified fleet of its own schedule."""
    memo = {}

    def block_cost(block):
        key = frozenset(block)
        if key not in memo:
            best = None
            for order in itertools.permutations(block):
                others = [[j] for j in range(1, inst.subareas + 1) if j not in block]
                try:
                    built = build_cycles(inst, [list(order), *others])
                except HeuristicFailed:
                    continue
                rows = built.cycles[0].rows
                best = rows if best is None else min(best, rows)
            memo[key] = best
        return memo[key]

    best = None
    for part in set_partitions(list(range(1, inst.subareas + 1))):
        costs = [block_cost(b) for b in part]
        if None in costs:
            continue
        total = sum(costs)
        best = total if best is None else min(best, total)
    return best


CASES = [
    uniform_instance(4, 30, 12, 1, 1, 1),
    uniform_instance(5, 40, 20, 1, 1, 2),
    uniform_instance(6, 30, 30, 1, 2, 3),
    SlottedInstance(
        subareas=5,
        horizon=36,
        battery=24.0,
        cover_energy=(0.0, 1.0, 1.0, 2.0, 1.0, 1.5),
        move_energy=tuple(tuple(0.0 if i == j else float(1 + abs(i - j) % 3) for j in range(6)) for i in range(6)),
        charge_slots=2,
        name="matrix-5",
    ),
]


@pytest.mark.parametrize("inst", CASES, ids=lambda i: i.name)
def test_equals_brute_force_and_beats_cle(inst):
    r = solve(inst, "cycles-opt")
    assert r.verified and verify(inst, r.schedule).ok
    assert r.uavs == brute_force(inst)
    assert r.uavs <= solve(inst, "cle").uavs
    assert r.stats.optimal_among == "all cycle partitions"


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(slotted_instances(max_n=5))
def test_never_worse_than_cle(inst):
    cle = solve(inst, "cle")
    assume(cle.verified)
    r = solve(inst, "cycles-opt")
    assert r.verified and r.uavs <= cle.uavs


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow])
@given(tiny_instances(max_n=4, horizon=(4, 24), battery=(6, 16), modes=("periodic",)))
def test_periodic_schedules_verify(inst):
    cle = solve(inst, "cle")
    assume(cle.verified)
    r = solve(inst, "cycles-opt")
    assert r.verified and verify(inst, r.schedule).ok
    assert r.uavs <= cle.uavs
