"""Both MILP formulations against an independent exhaustive search, closed
forms and the heuristics; statuses, limits and failures of the solve steps."""

from __future__ import annotations

import math
import re

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from uavmilp import (
    InputError,
    MilpParams,
    SlottedInstance,
    read_instance,
    solve,
    solve_milp,
    uniform_instance,
    verify,
)
from uavmilp.milp import paper
from uavmilp.milp.params import available_cores

from ..conftest import ROOT
from ..exhaustive import closed_form_single_subarea, min_fleet
from ..strategies import tiny_instances

NON_UNIFORM = SlottedInstance(
    subareas=2,
    horizon=8,
    battery=6.0,
    cover_energy=(0.0, 1.0, 1.5),
    move_energy=((0.0, 1.0, 2.0), (1.0, 0.0, 0.5), (2.0, 0.5, 0.0)),
    charge_slots=1,
    name="non-uniform-2",
)

TINY = [
    uniform_instance(1, 8, 4, 1, 1, 0),
    uniform_instance(1, 10, 5, 1, 1, 2),
    uniform_instance(2, 6, 4, 1, 1, 0),
    uniform_instance(2, 8, 5, 1, 1, 1),
    uniform_instance(3, 6, 5, 1, 1, 1),
    NON_UNIFORM,
]


def _check_against_heuristics(inst, r):
    assert r.verified
    assert verify(inst, r.schedule).ok
    for method in ("cle", "sm"):
        h = solve(inst, method)
        assert r.uavs <= h.uavs


FORMULATIONS = ("paper", "aggregated")


@pytest.mark.parametrize("formulation", FORMULATIONS)
@pytest.mark.parametrize("inst", TINY, ids=lambda i: i.name)
def test_milp_equals_exhaustive_search(inst, formulation):
    # force: solve the model even where a heuristic already meets the bound
    cle = solve(inst, "cle").schedule
    r = solve_milp(inst, MilpParams(formulation=formulation, force=True), warm_start=cle)
    assert r.status == "optimal"
    assert r.uavs == min_fleet(inst, limit=7)
    assert r.bound == r.uavs and r.gap == 0
    assert r.stats.warm_start_accepted is True and r.stats.warm_start_method == "user"
    _check_against_heuristics(inst, r)


def test_shortcut_when_a_heuristic_meets_the_bound():
    r = solve_milp(uniform_instance(4, 12, 10, 1, 1, 2))
    assert r.status == "optimal" and r.uavs == 6 and r.certified
    assert "without a MILP solve" in r.message and r.stats is None and r.termination == "bound_met"


@pytest.mark.parametrize("formulation", FORMULATIONS)
@pytest.mark.parametrize(("horizon", "battery", "tc"), [(6, 4, 0), (9, 4, 1), (10, 6, 3), (3, 3, 0)])
def test_single_subarea_closed_form(horizon, battery, tc, formulation):
    inst = uniform_instance(1, horizon, battery, 1, 1, tc)
    r = solve_milp(inst, MilpParams(formulation=formulation, force=True))
    assert r.status == "optimal" and r.uavs == closed_form_single_subarea(inst)


def test_horizon_within_one_battery_needs_n():
    inst = uniform_instance(3, 5, 10, 1, 1, 2)  # L = 4 <= D = 8
    r = solve_milp(inst)
    assert r.status == "optimal" and r.uavs == 3


def test_symmetry_breakers_and_warm_start_do_not_change_the_optimum():
    inst = uniform_instance(2, 8, 5, 1, 1, 1)
    base = solve_milp(inst, MilpParams(formulation="paper", force=True)).uavs
    assert solve_milp(inst, MilpParams(formulation="paper", symmetry=False, force=True)).uavs == base
    assert solve_milp(inst, MilpParams(formulation="paper", warm_start=False)).uavs == base


def test_spent_time_with_incumbent_is_feasible_with_bound():
    # A clock whose budget is already spent: no machine is fast enough to search,
    # so the verified warm start (CLE: 8 UAVs; the optimum is 6) stands with the proven bound.
    from uavmilp.progress import Clock

    inst = uniform_instance(4, 12, 10, 1, 1, 2)
    cle = solve(inst, "cle").schedule
    r = solve_milp(inst, MilpParams(formulation="paper", time_limit_s=1e-9), warm_start=cle, clock=Clock(1e-9))
    assert r.status == "feasible" and r.termination == "time_limit"
    assert r.verified and r.uavs == 8 and r.bound == 6
    assert r.gap == pytest.approx(0.25)


def test_spent_time_without_incumbent_is_no_solution():
    from uavmilp.progress import Clock

    inst = uniform_instance(4, 12, 10, 1, 1, 2)
    r = solve_milp(inst, MilpParams(formulation="paper", time_limit_s=1e-9, warm_start=False), clock=Clock(1e-9))
    assert r.status == "no_solution" and r.uavs is None and not r.verified and r.bound == 6


@pytest.mark.parametrize("formulation", FORMULATIONS)
def test_infeasible_by_fleet_cap(formulation):
    r = solve_milp(uniform_instance(1, 8, 4, 1, 1, 0).with_changes(max_uavs=1), MilpParams(formulation=formulation))
    assert r.status == "infeasible" and r.uavs is None and "max_uavs" in r.message


def test_infeasible_battery():
    r = solve_milp(uniform_instance(2, 6, 2, 1, 1, 0))
    assert r.status == "infeasible"


def test_verifier_catches_a_broken_decoding(monkeypatch):
    real = paper.decode

    def drop_a_cover(instance, values, uavs):
        values = dict(values)
        key = next(k for k, v in values.items() if k[0] == "z" and v > 0.5)
        values[key] = 0.0
        return real(instance, values, uavs)

    monkeypatch.setattr(paper, "decode", drop_a_cover)
    r = solve_milp(uniform_instance(1, 6, 4, 1, 1, 0), MilpParams(formulation="paper", force=True))
    assert r.status == "error" and "BUG" in r.message and "coverage" in r.message
    assert not r.verified and r.uavs is None and not r.report.ok


def test_solver_failure_keeps_the_verified_warm_start(monkeypatch):
    from uavmilp.milp import highs

    def boom(*a, **k):
        raise RuntimeError("solver exploded")

    monkeypatch.setattr(highs, "solve_mip", boom)
    monkeypatch.setattr("uavmilp.milp.solve.solve_mip", boom)
    inst = uniform_instance(2, 8, 5, 1, 1, 1)
    r = solve_milp(inst, MilpParams(force=True))
    assert r.status in ("feasible", "optimal") and r.verified and "exploded" in r.message
    assert r.termination == "solver_error"
    r = solve_milp(inst, MilpParams(force=True, warm_start=False))
    assert r.status == "error" and r.uavs is None and "exploded" in r.message


def test_small_instances_in_repo_solve_optimally():
    from pathlib import Path

    for path in sorted((Path(__file__).parent.parent.parent / "instances").glob("tiny-*.json")):
        inst = read_instance(path)
        r = solve_milp(inst, MilpParams(force=True))
        assert r.status == "optimal", path
        _check_against_heuristics(inst, r)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(tiny_instances())
def test_random_tiny_instances(inst):
    exact = min_fleet(inst, limit=6)
    r = solve_milp(inst, MilpParams(force=True))
    if exact is None:
        assert r.status in ("infeasible", "optimal")
        if r.status == "optimal":
            assert r.uavs > 6
        return
    assert r.status == "optimal" and r.uavs == exact
    assert verify(inst, r.schedule).ok
    for method in ("cle", "sm"):
        h = solve(inst, method)
        assert h.uavs is None or r.uavs <= h.uavs


def test_warm_start_survives_the_lp_cut():
    # The LP bound (16) tightens the cut above the combinatorial bound; HiGHS
    # must still hold the warm start (17 UAVs) as its incumbent afterwards. Without the sortie
    # racer: in periodic mode it would take the run, and the aggregated model would not be built.
    from pathlib import Path

    inst = read_instance(Path(__file__).parent.parent.parent / "instances" / "bench" / "grid-3x3-P20.json")
    r = solve_milp(inst, MilpParams(time_limit_s=8.0, sortie_racer=False))
    assert r.stats.lp_bound == 16 and r.verified and r.stats.warm_start_accepted
    assert "no solution" not in r.message
    assert r.uavs is not None and r.uavs <= 17


def test_threads_one_proves_an_optimum_that_branches():
    # Regression: the LP-bound run started HiGHS's scheduler before the threads option
    # was set, and every later MILP with --threads failed. This instance needs branching.
    inst = uniform_instance(2, 10, 5, 1, 1, 1)
    r = solve_milp(inst, MilpParams(formulation="paper", threads=1, force=True))
    assert r.status == "optimal" and r.uavs == 4 and r.stats.nodes > 0
    r2 = solve_milp(inst, MilpParams(formulation="paper", threads=2, force=True))
    assert r2.status == "optimal" and r2.uavs == 4


def test_heuristics_refuse_milp_parameters():
    from uavmilp import InputError

    with pytest.raises(InputError, match="milp"):
        solve(uniform_instance(1, 6, 4), "cle", MilpParams(time_limit_s=1))


@pytest.mark.parametrize("suffix", [".lp", ".mps"])
@pytest.mark.parametrize("formulation", FORMULATIONS)
def test_export_writes_the_model(tmp_path, suffix, formulation):
    path = tmp_path / f"model{suffix}"
    r = solve_milp(
        uniform_instance(1, 6, 4, 1, 1, 0), MilpParams(formulation=formulation, force=True, export=str(path))
    )
    assert r.status == "optimal"
    text = path.read_text()
    assert ("one_uav_covers_each_subarea" in text) if suffix == ".lp" else ("ROWS" in text and "COLUMNS" in text)


def test_export_builds_the_model_even_when_a_heuristic_meets_the_bound(tmp_path):
    path = tmp_path / "model.lp"
    r = solve_milp(uniform_instance(1, 6, 4, 1, 1, 0), MilpParams(export=str(path)))  # spares meets the bound
    assert r.status == "optimal" and "one_uav_covers_each_subarea" in path.read_text()


def test_two_sided_export_writes_both_models(tmp_path):
    path = tmp_path / "model.lp"
    r = solve_milp(uniform_instance(1, 6, 4, 1, 1, 0), MilpParams(resolution=0.5, export=str(path), force=True))
    assert r.verified and "conservative" in r.message
    assert path.exists() and (tmp_path / "model-relaxed.lp").exists()


@st.composite
def fractional_instances(draw):
    """Tiny instances whose energies are not on any simple grid."""
    n = draw(st.integers(1, 2))
    energy = st.floats(0.05, 2.5, allow_nan=False).map(lambda v: round(v, 3))
    move = [[0.0 if i == j else draw(energy) for j in range(n + 1)] for i in range(n + 1)]
    cover = (0.0, *(draw(st.floats(0.3, 2.0).map(lambda v: round(v, 3))) for _ in range(n)))
    return SlottedInstance(n, draw(st.integers(3, 7)), draw(st.floats(3.0, 7.0).map(lambda v: round(v, 3))),
                           cover, move, draw(st.integers(0, 2)), name="frac")  # fmt: skip


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(fractional_instances(), st.sampled_from([0.01, 0.1, 0.25, 0.5, 1.0, 3.0, 1e10]))
def test_no_resolution_gives_a_bound_above_the_optimum(inst, resolution):
    exact = min_fleet(inst, limit=6)
    r = solve_milp(inst, MilpParams(force=True, resolution=resolution))
    if exact is None:  # infeasible, or above the search's limit: only check the schedule
        assert r.uavs is None or r.verified
        return
    assert r.bound is None or r.bound <= exact
    if r.certified:
        assert r.uavs == exact
    if r.status == "optimal":
        assert r.uavs == exact


def test_when_the_exact_network_does_not_fit_the_sortie_model_runs_at_exact_energies(monkeypatch):
    # A memory limit just below the exact network's arcs: both modes run the sortie model
    # (no energy states to enumerate); where it refuses an instance, the energies are coarsened
    # to the finest step that fits and the relaxed and conservative models are solved.
    from uavmilp.milp.aggregated import BYTES_PER_ARC
    from uavmilp.milp.network import build_network, choose_resolution
    from uavmilp.milp.sortie import Sortie

    inst = SlottedInstance(
        2, 10, 7.3, (0.0, 1.1, 0.7), ((0.0, 1.3, 0.9), (1.3, 0.0, 0.45), (0.9, 0.45, 0.0)), 1, name="non-grid"
    )
    exact = solve_milp(inst, MilpParams(force=True))
    assert exact.status == "optimal"
    arcs = build_network(inst).arcs // 2
    limit_gb = arcs * BYTES_PER_ARC / 1e9
    r = solve_milp(inst, MilpParams(force=True, memory_limit_gb=limit_gb))
    assert r.stats.formulation == "sortie" and any("the sortie model ran instead" in n for n in r.stats.notes)
    assert r.verified and r.uavs >= exact.uavs and r.bound <= exact.uavs

    periodic = inst.with_changes(mode="periodic", name="non-grid-periodic")
    p_exact = solve_milp(periodic, MilpParams(force=True))
    p_arcs = build_network(periodic).arcs // 2
    p_limit = p_arcs * BYTES_PER_ARC / 1e9
    # Without the racer: with it, periodic mode hands the run to the sortie model before any build.
    p = solve_milp(periodic, MilpParams(force=True, memory_limit_gb=p_limit, sortie_racer=False))
    assert p.stats.formulation == "sortie" and any("the sortie model ran instead" in n for n in p.stats.notes)
    assert p.verified and p.uavs >= p_exact.uavs and p.bound <= p_exact.uavs

    monkeypatch.setattr(Sortie, "unsupported", lambda self, instance, params=None: "refused for this test")
    # Without the racer: with it, periodic mode hands the run to the sortie model before any build.
    p = solve_milp(periodic, MilpParams(force=True, memory_limit_gb=p_limit, sortie_racer=False))
    step = choose_resolution(periodic, p_arcs)
    assert step is not None and step in [0.7 / 2**k for k in range(7)]
    assert p.stats.resolution_auto and p.stats.resolution == pytest.approx(step)
    assert f"two-sided discretisation at step {step:.6g}" in p.message
    off = solve_milp(inst, MilpParams(force=True, memory_limit_gb=limit_gb, auto_resolution=False))
    assert off.termination == "too_large" and off.stats.resolution is None
    # The message says what the network needs: at least the arcs that did not fit, in GB too.
    need = int(re.search(r"needs at least about ([\d,]+) arcs", off.message).group(1).replace(",", ""))
    assert need > arcs and f"{need * BYTES_PER_ARC / 1e9:.3g} GB" in off.message


# -- no certificate from a gap tolerance (issue 16, item 1) ---------------------------------------------


@pytest.mark.parametrize("search", ["descent", "min-fleet"])
def test_a_gap_tolerance_never_certifies(search):
    """line-6-T36: the LP bound is 11, the warm start 12, a gap of 20 % lets HiGHS stop at once and say
    "Optimal". Only the rounded-up dual bound is a bound: 12 is not proven."""
    from uavmilp.generate import Energies, generate

    inst = generate("line", n=6, horizon=36, energies=Energies())
    r = solve_milp(inst, MilpParams(gap=0.2, search=search, time_limit_s=15.0, threads=1))
    assert r.bound is not None and r.bound <= 12
    if r.status == "optimal":  # only if the proof is real (it takes HiGHS minutes)
        assert r.bound == r.uavs and r.stats.dual_bound is not None and math.ceil(r.stats.dual_bound - 1e-6) >= 12
    else:
        assert r.status == "feasible" and not r.certified and r.bound == 11


@pytest.mark.slow
@pytest.mark.parametrize("formulation", FORMULATIONS)
@pytest.mark.parametrize("search", ["descent", "min-fleet"])
def test_the_issue_instance_with_a_gap_is_not_certified(search, formulation):
    """The instance the false certificate was found on (optimum 14)."""
    from uavmilp.generate import Energies, generate

    inst = generate("random", n=8, seed=3, horizon=40, energies=Energies())
    r = solve_milp(inst, MilpParams(gap=0.2, search=search, formulation=formulation, time_limit_s=60.0))
    assert r.bound is not None and r.bound <= 14
    assert not r.certified or r.uavs == 14


def test_a_coarse_resolution_never_gives_a_schedule_the_verifier_rejects():
    """--resolution 1e15 made every energy round to zero units in the conservative model."""
    r = solve_milp(read_instance(ROOT / "instances" / "bench" / "grid-2x2-T24.json"), MilpParams(resolution=1e15))
    assert r.status != "error" and (r.uavs is None or r.verified)


def test_threads_are_bounded():
    with pytest.raises(InputError, match="threads"):
        MilpParams(threads=1_000_000)
    from uavmilp.milp.solve import highs_options

    assert highs_options(MilpParams(threads=200)) == (("threads", min(200, available_cores())),)


def test_a_tolerance_passed_through_to_highs_proves_nothing():
    inst = uniform_instance(3, 12, 6, 1, 1, 1)
    options = (("mip_feasibility_tolerance", 1e-10),)
    r = solve_milp(inst, MilpParams(force=True, highs_options=options, time_limit_s=20.0))
    assert r.bound_source in ("combinatorial", None) and r.bound <= r.uavs
    with pytest.raises(InputError, match="no_such_option"):
        solve_milp(inst, MilpParams(force=True, highs_options=(("no_such_option", 1),)))
