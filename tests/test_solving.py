"""The solve layer: one status rule for every method (docs/formats.md)."""

from __future__ import annotations

import json

import pytest

from uavmilp import (
    InputError,
    MilpParams,
    SlottedInstance,
    read_instance,
    schedule_from_dict,
    solve,
    uniform_instance,
    verify,
)
from uavmilp.solving import methods

from .conftest import ROOT

METHODS = methods()

TOO_SMALL = uniform_instance(2, 6, 2, 1, 1, 0)  # a sortie needs 3: no UAV can cover a slot


@pytest.mark.parametrize("method", METHODS)
def test_an_infeasible_instance_is_infeasible_for_every_method(method):
    r = solve(TOO_SMALL, method)
    assert r.status == "infeasible" and r.termination == "infeasible"
    assert r.uavs is None and r.bound is None and not r.verified and "cannot be covered" in r.message
    d = r.to_dict()
    assert d["status"] == "infeasible" and d["uavs"] is None


@pytest.mark.parametrize("method", METHODS)
def test_max_uavs_is_honoured_by_every_method(method):
    capped = uniform_instance(2, 12, 6, 1, 1, 1).with_changes(max_uavs=2)  # the bound is 3
    r = solve(capped, method)
    assert r.status == "infeasible" and "max_uavs" in r.message
    loose = uniform_instance(4, 30, 12, 1, 1, 2).with_changes(max_uavs=7)  # optimum 6; SM needs 8
    r = solve(loose, method)
    if r.status in ("optimal", "feasible"):
        assert r.uavs <= 7
    else:  # a heuristic that needs more says so, and reports no fleet over the cap
        assert r.status == "no_solution" and r.uavs is None and "max_uavs = 7" in r.message


def test_a_rejected_schedule_is_an_error_naming_the_rules(monkeypatch):
    from uavmilp.heuristics import HEURISTICS

    spares = HEURISTICS["spares"]
    real = type(spares).run

    def broken(self, instance, slotted=None):
        out = real(self, instance, slotted)
        kind = out.schedule.kind.copy()
        kind[0, 1:4] = 0  # idle where it should cover
        bad = type(out.schedule)(kind, out.schedule.src, out.schedule.dst, out.schedule.instance)
        return type(out)(bad, out.stats)

    monkeypatch.setattr(type(spares), "run", broken)
    r = solve(uniform_instance(2, 8, 5, 1, 1, 1), "spares")
    assert r.status == "error" and r.uavs is None and not r.verified
    assert "BUG" in r.message and "coverage" in r.message and r.report is not None
    assert r.to_dict()["violations"]


def test_user_warm_start_must_verify():
    inst = uniform_instance(1, 6, 4, 1, 1, 1)
    bad = schedule_from_dict({"format": "uavmilp-schedule/1", "actions": [["idle"] * 7]})
    with pytest.raises(InputError, match="warm_start"):
        solve(inst, "milp", warm_start=bad)
    good = solve(inst, "spares").schedule
    r = solve(inst, "milp", MilpParams(force=True), warm_start=good)
    assert r.status == "optimal" and r.stats.warm_start_method == "user"


def test_unknown_method():
    with pytest.raises(InputError, match="method"):
        solve(TOO_SMALL, "magic")


def test_knife_edge_battery_one_uav_is_optimal():
    # 1 subarea, T = 11, E = 12 - 5e-9, unit energies, Tc = 2: one UAV flies out, covers 10 slots
    # and flies home using 12 = E + 5e-9, within eps = 1.2e-8. No bound may exceed 1.
    inst = SlottedInstance(1, 11, 11.999999995, (0.0, 1.0), ((0.0, 1.0), (1.0, 0.0)), 2, name="edge")
    for method in METHODS:
        r = solve(inst, method)
        assert r.bound is None or r.bound <= 1, method
    r = solve(inst, "milp", MilpParams(force=True))
    assert r.status == "optimal" and r.uavs == 1 and r.bound == 1
    assert verify(inst, r.schedule).ok


def test_result_json_has_the_spec_keys():
    r = solve(uniform_instance(2, 8, 5, 1, 1, 1), "cle")
    d = json.loads(json.dumps(r.to_dict()))
    for key in ("instance", "method", "status", "uavs", "additional_uavs", "bound", "gap", "time_s", "verified"):
        assert key in d
    assert d["cycles"] and d["paper_uavs"] >= 2 and d["termination"] == "completed"


# -- run control: Ctrl-C, time limits (issue 16, items 2 and 3) ------------------------------------------


def _line6():
    from uavmilp.generate import Energies, generate

    return generate("line", n=6, horizon=36, energies=Energies())  # open by one UAV for minutes: [11, 12]


def test_ctrl_c_in_the_middle_of_highs_ends_the_solve_as_interrupted_with_the_best_so_far():
    import _thread
    import threading
    import time

    from uavmilp import Interrupted

    timer = threading.Timer(4.0, _thread.interrupt_main)  # a Ctrl-C, 4 s into the solve (HiGHS is searching)
    timer.start()
    t0 = time.perf_counter()
    with pytest.raises(Interrupted) as caught:
        solve(_line6(), "milp", MilpParams(force=True, threads=1))
    took = time.perf_counter() - t0
    timer.join()
    r = caught.value.result
    assert r.status == "interrupted" and r.termination == "interrupted"
    assert r.verified and r.uavs is not None and r.uavs >= 12 and verify(_line6(), r.schedule).ok
    assert r.bound is not None and 11 <= r.bound <= r.uavs
    assert took < 4.0 + 4.0  # stopped within seconds, not when HiGHS chose to return
    again = solve(uniform_instance(2, 8, 5, 1, 1, 1), "milp", MilpParams(force=True))  # HiGHS works again
    assert again.status == "optimal"


def test_the_time_limit_holds_on_the_two_sided_path():
    import time

    inst = read_instance(ROOT / "instances" / "paper-4x4.json")  # physical: about 1.2 M arcs at step 30
    t0 = time.perf_counter()
    r = solve(inst, "milp", MilpParams(resolution=30.0, force=True, time_limit_s=6.0))
    took = time.perf_counter() - t0
    assert took < 6.0 + 2.0 and r.time_s < 6.0 + 2.0
    assert r.verified and r.bound is not None and r.bound <= r.uavs


def test_warm_start_heuristics_that_would_eat_the_time_limit_are_skipped():
    from uavmilp.generate import Energies, generate

    inst = generate("line", n=2, horizon=150_000, energies=Energies())  # each heuristic: many seconds
    r = solve(inst, "milp", MilpParams(time_limit_s=1.0))
    assert r.time_s < 1.0 + 2.0
    assert r.status in ("no_solution", "feasible", "optimal")


def test_two_solves_in_two_threads_both_finish_within_their_limits_verified():
    """No process-wide state in a solve: HiGHS's threads and output are per run, the clocks per call."""
    import threading

    from uavmilp.generate import Energies, generate

    insts = [generate("line", n=5, horizon=30, energies=Energies()), generate("grid", rows=2, cols=2, horizon=30)]
    params = [MilpParams(force=True, threads=k, time_limit_s=20.0) for k in (1, 2)]
    out: dict[int, object] = {}

    def go(k: int) -> None:
        out[k] = solve(insts[k], "milp", params[k])

    workers = [threading.Thread(target=go, args=(k,)) for k in range(2)]
    for w in workers:
        w.start()
    for w in workers:
        w.join(60)
    assert set(out) == {0, 1}
    for k, r in out.items():
        assert r.verified and verify(insts[k], r.schedule).ok and r.time_s < 20.0 + 2.0
        assert r.bound is not None and r.bound <= r.uavs
