from __future__ import annotations

from hypothesis import HealthCheck, given, settings

from uavmilp import MilpParams, solve, solve_milp, uniform_instance
from uavmilp.bounds import combinatorial_bound, uav_cover_capacity

from .exhaustive import min_fleet
from .strategies import tiny_instances


def test_cover_capacity_by_hand():
    # sorties of at most 3 covers, 2 slots away between: 10 slots -> 1-3, 6-8 = 6;
    # 11 slots -> 1-3, 6-8, 11 = 7
    assert uav_cover_capacity(10, 3, 2) == 6
    assert uav_cover_capacity(11, 3, 2) == 7
    assert uav_cover_capacity(2, 3, 2) == 2
    assert uav_cover_capacity(5, 0, 2) == 0


def test_bound_on_target_instance_is_the_optimum():
    assert combinatorial_bound(uniform_instance(4, 12, 10, 1, 1, 2)) == 6


def test_no_sortie_means_no_bound():
    assert combinatorial_bound(uniform_instance(1, 5, 2, 1, 1, 0)) is None


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(tiny_instances(horizon=(2, 8), battery=(3, 8), modes=("horizon", "periodic")))
def test_bounds_never_exceed_a_verified_fleet(inst):
    cheap = combinatorial_bound(inst)
    fleets = []
    for method in ("spares", "sm", "cle"):
        r = solve(inst, method)
        if r.schedule is None:
            continue
        assert r.verified
        fleets.append(r.uavs)
    exact = solve_milp(inst, MilpParams(force=True))
    if exact.status == "optimal":
        fleets.append(exact.uavs)
        lp = None if exact.stats is None else exact.stats.lp_bound
        assert lp is None or lp <= exact.uavs
        assert exact.bound <= exact.uavs
    if inst.mode == "horizon":
        best = min_fleet(inst, limit=5)
        if best is not None:
            fleets.append(best)
            assert exact.uavs == best
    if cheap is not None:
        assert all(cheap <= f for f in fleets)
    else:
        assert not fleets


def test_continuous_bound_is_below_the_slotted_one(paper_path):
    import dataclasses

    from uavmilp import discretize, read_instance
    from uavmilp.bounds import continuous_bound

    paper = read_instance(paper_path)
    for battery in (440, 880, 1320):
        phys = dataclasses.replace(paper, battery_wh=battery)
        cont, slotted = continuous_bound(phys), combinatorial_bound(discretize(phys))
        assert cont is not None and 16 <= cont <= slotted
    assert continuous_bound(paper) == 18 and combinatorial_bound(discretize(paper)) == 19
    assert continuous_bound(dataclasses.replace(paper, mode="periodic")) is None
