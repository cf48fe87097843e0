"""The exact solver's steps: build, hand off, bound, search, decode.

:func:`run_milp` takes a slotted instance, typed parameters, an optional
verified warm start and a proven lower bound, and returns a
:class:`MilpOutcome`: plain numbers and a schedule (not yet verified: the
solve layer verifies every schedule and builds the Result). Every step reads
the run's clock, so the time limit covers the whole run and a Ctrl-C stops
it, and reports progress. A time limit, an interrupt, a model too large or a
solver failure is an outcome, never an exception.

What counts as a proof (docs/bounds.md):

* a bound is HiGHS's *dual* bound, or an LP value, rounded up, of a model
  whose every schedule the verifier accepts is a solution (exact or relaxed);
  never an objective reached at a gap tolerance;
* a fixed-fleet step asks "is there a schedule with at most k UAVs?"; its
  "infeasible" proves k + 1, and only from a run whose HiGHS tolerances are
  HiGHS's own (a user's tolerance option makes the run give no proof);
* a proof from the paper model is checked against the state network before
  it is taken (``BuiltModel.cross_check``).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..instance import SlottedInstance
from ..progress import SORTIE_THREAD, Clock, OutOfTime, Progress
from ..result import BoundSource, MilpStats, ProofStep, Termination
from ..schedule import Schedule
from ..verify import verify
from . import FORMULATIONS
from .formulation import BuildSpec, BuiltModel, Formulation, Kind, ModelTooLarge, NoCoverArc, OwnSearch
from .highs import MipRun, Option, ceil_bound, lp_bound, new_highs, set_options, set_start, solve_mip
from .highs import load as load_highs
from .highs import version as _highs_version
from .params import MilpParams, available_cores

COMBINATORIAL = BoundSource.COMBINATORIAL


@dataclass(frozen=True)
class WarmStart:
    """A verified schedule to start from, and the method that made it."""

    method: str
    schedule: Schedule


@dataclass(frozen=True)
class _Run:
    """What every step of one run reads: the instance, the formulation, the
    parameters, the HiGHS options, the verified warm start, the clock and the
    progress lines."""

    instance: SlottedInstance
    formulation: Formulation | OwnSearch
    params: MilpParams
    options: tuple[Option, ...]
    warm: WarmStart | None
    clock: Clock
    progress: Progress

    @property
    def trusted(self) -> bool:
        """HiGHS runs at its own tolerances: its infeasibility and bounds prove (docs/bounds.md)."""
        return not any("tolerance" in name for name, _ in self.params.highs_options)


@dataclass(frozen=True)
class MilpOutcome:
    """What the exact solver found.

    ``schedule`` is the model's decoded solution (``from_model``) or the warm
    start standing in; ``bound`` a proven lower bound for the real instance;
    ``infeasible`` a proof that no schedule exists within ``max_fleet``.
    """

    schedule: Schedule | None
    from_model: bool
    bound: int | None
    bound_source: BoundSource | None
    termination: Termination
    infeasible: str | None
    message: str
    stats: MilpStats | None


def highs_options(params: MilpParams) -> tuple[Option, ...]:
    """The HiGHS options of every run: the thread count, then the user's passthrough."""
    # More threads than cores only cost memory (each HiGHS worker keeps its own search state).
    cores = available_cores()
    return (("threads", min(params.threads or cores, cores)), *params.highs_options)


def run_milp(
    instance: SlottedInstance,
    params: MilpParams,
    warm: WarmStart | None,
    bound: int,
    cap: int | None,
    clock: Clock,
    progress: Progress,
) -> MilpOutcome:
    """Solve ``instance`` exactly within the clock's budget (see the module docstring)."""
    formulation = FORMULATIONS.get(params.formulation)
    if formulation is None:
        raise InputError("formulation", params.formulation, f"must be one of {', '.join(FORMULATIONS)}")
    why = formulation.unsupported(instance, params)
    if why is not None:
        raise InputError("formulation", params.formulation, why)
    stats = MilpStats(formulation=formulation.name, resolution=params.resolution)
    if warm is not None:
        stats = dataclasses.replace(stats, warm_start_method=warm.method, warm_start_uavs=warm.schedule.fleet)
    upper = [u for u in (None if warm is None else warm.schedule.fleet, cap) if u is not None]
    spec = BuildSpec(
        fleet_bound=bound,
        max_fleet=min(upper) if upper else None,
        kind="exact" if params.resolution is None else "conservative",
        resolution=params.resolution,
        memory_bytes=params.memory_limit_gb * 1e9,
        symmetry=params.symmetry,
    )
    run = _Run(instance, formulation, params, highs_options(params), warm, clock, progress)
    try:
        set_options(new_highs(), run.options)  # an unknown passthrough option is bad input, before any work
        if params.resolution is not None:
            return _two_sided(run, spec, params.resolution, stats)
        if isinstance(formulation, OwnSearch):
            return _own_search(run, formulation, spec, stats)
        sortie = _side_sortie(run, bound)
        if sortie is not None and instance.mode == "periodic":
            return _periodic_handoff(run, sortie, spec, stats)
        built = _build(run, spec, stats)
        if isinstance(built, MilpOutcome):
            if built.termination == Termination.TOO_LARGE and params.auto_resolution and formulation.energy_grid:
                return _too_large(run, spec, stats, built)
            return built
        model, stats = built
        return _solve_model(run, model, spec, stats)
    except KeyboardInterrupt:  # in a Python phase (HiGHS runs are stopped by highs.run itself)
        clock.interrupt()
        return _keep_warm(warm, bound, COMBINATORIAL, Termination.INTERRUPTED, "interrupted", stats)


def _too_large(run: _Run, spec: BuildSpec, stats: MilpStats, too_large: MilpOutcome) -> MilpOutcome:
    """The exact network does not fit: the sortie model at exact energies where it is registered
    (it has no energy states to enumerate), else a two-sided discretisation."""
    sortie = FORMULATIONS.get("sortie")
    if isinstance(sortie, OwnSearch) and sortie.unsupported(run.instance, run.params) is None:
        run.progress.say(f"{too_large.message}: solving the sortie model at exact energies instead")
        why = f"{too_large.message}; the sortie model ran instead, at exact energies"
        stats = dataclasses.replace(stats, formulation=sortie.name, notes=(*stats.notes, why))
        return _own_search(dataclasses.replace(run, formulation=sortie), sortie, spec, stats)
    return _coarsened(run, spec, stats, too_large)


def _own_search(
    run: _Run,
    formulation: OwnSearch,
    spec: BuildSpec,
    stats: MilpStats,
    workers: int | None = None,
) -> MilpOutcome:
    """A formulation that runs its own search (column generation): its bound and its schedule.
    ``workers``: threads for its branch-and-price (None: every core the run may use)."""
    left = run.clock.left()
    warm = None if run.warm is None else run.warm.schedule
    with run.progress.phase(formulation.name, "column generation over sorties at exact energies"):
        out = formulation.solve(
            run.instance,
            fleet_bound=spec.fleet_bound,
            warm=warm,
            time_limit_s=None if math.isinf(left) else left,
            progress=run.progress,
            clock=run.clock,
            workers=racers(run.params) if workers is None else workers,
        )
    if out.interrupted:
        run.clock.interrupt()
    bound, source, steps = _own_bound(run, out, spec.fleet_bound)
    what = f"{out.columns} sorties, {out.iterations} iterations, pricing {'closed' if out.closed else 'open'}"
    if out.nodes:
        tree = "closed" if out.tree_closed else f"open ({out.open_nodes} open nodes, {out.open_share:.3g} of the tree)"
        what += f"; branch-and-price: {out.nodes} nodes, tree {tree}"
    if out.dive_lps:
        found = "no better schedule" if out.dive_fleet is None else f"a schedule with {out.dive_fleet} UAVs"
        what += f"; the dive before the search: {out.dive_lps} LPs, {found}"
    stats = dataclasses.replace(
        stats,
        lp_bound=out.root_bound,
        # Until pricing closes, the root's bound is a Lagrangian bound on that LP, not the LP's value.
        lp_model=f"the {formulation.name} model"
        + ("" if out.closed or out.root_bound is None else "; a Lagrangian bound, as pricing did not close"),
        search="branch-and-price" if out.nodes else "column generation",
        search_s=round(out.pricing_s + out.master_s + out.mip_s + out.branch_s, 4),
        lp_s=round(out.pricing_s + out.master_s, 4),
        nodes=out.nodes or stats.nodes,
        descent=(*stats.descent, *steps),
        notes=(*stats.notes, what, out.message),
    )
    schedule = out.schedule
    if schedule is not None and warm is not None and schedule.fleet >= warm.fleet:
        schedule = None  # the warm start is as good: it stands
    best = schedule.fleet if schedule is not None else (None if warm is None else warm.fleet)
    if out.interrupted:
        term = Termination.INTERRUPTED
    elif best is not None and bound >= best:
        term = Termination.OPTIMAL if schedule is not None else Termination.BOUND_MET
    else:
        term = Termination.TIME_LIMIT if run.clock.expired() else Termination.COMPLETED
    if schedule is None:
        return _keep_warm(run.warm, bound, source, term, out.message, stats)
    return MilpOutcome(schedule, True, bound, source, term, None, "", stats)


def _own_bound(run: _Run, out: Any, bound: int) -> tuple[int, BoundSource, tuple[ProofStep, ...]]:
    """The bound of an own search's outcome ``out`` where it beats the combinatorial ``bound``,
    and the proof step of its closed tree."""
    if out.bound is None or out.bound <= bound or not run.trusted:
        return bound, BoundSource.COMBINATORIAL, ()
    # A tree closed without a node (the dive met the root bound) proves no more than the root LP.
    if out.tree_closed and out.nodes and out.search_fleet is not None and out.bound >= out.search_fleet:
        # The closed branch-and-price tree is a proof that one UAV fewer than its incumbent is not
        # enough, as a descent step is (uavmilp.milp.sortie.branch).
        step = ProofStep(
            out.search_fleet - 1, "infeasible", "branch-and-price", "sortie", out.nodes, out.branch_s or None
        )
        return out.bound, BoundSource.DESCENT, (step,)
    return out.bound, BoundSource.SORTIE_LP, ()


def _coarsened(run: _Run, spec: BuildSpec, stats: MilpStats, too_large: MilpOutcome) -> MilpOutcome:
    """The exact network does not fit: a two-sided discretisation at an automatic step."""
    r = _auto_resolution(run.instance, run.params, run.clock)
    if r is None:
        why = "; no energy step down to the least cover energy fits the memory limit and the time left either"
        return _keep_warm(
            run.warm, too_large.bound, too_large.bound_source, too_large.termination, too_large.message + why, stats
        )
    run.progress.say(f"{too_large.message}: solving at the energy resolution {r:.6g} instead")
    return _two_sided(run, spec, r, dataclasses.replace(stats, resolution_auto=True))


def _solve_model(run: _Run, model: BuiltModel, spec: BuildSpec, stats: MilpStats) -> MilpOutcome:
    """Export (if asked), then hand-off, bound and search."""
    export = run.params.export
    if export is not None and model.pyomo_model is not None:
        if spec.kind == "relaxed":  # two-sided: the conservative model gets the name asked for
            export = str(Path(export).with_name(f"{Path(export).stem}-relaxed{Path(export).suffix}"))
        with run.progress.phase("export", export):
            model.pyomo_model().write(export, io_options={"symbolic_solver_labels": True})
    return _solve_built(run, model, spec, spec.fleet_bound, stats)


def _keep_warm(
    warm: WarmStart | None,
    bound: int | None,
    source: BoundSource | None,
    termination: Termination,
    message: str,
    stats: MilpStats,
) -> MilpOutcome:
    """No model answer: the verified warm start (if any) stands with the proven bound
    (the solve layer says so in the message)."""
    schedule = None if warm is None else warm.schedule
    return MilpOutcome(schedule, False, bound, source if bound is not None else None, termination, None, message, stats)


def _build(run: _Run, spec: BuildSpec, stats: MilpStats) -> tuple[BuiltModel, MilpStats] | MilpOutcome:
    """The model, or the outcome that ends the run (proof, too large, out of time)."""
    t0 = time.perf_counter()
    warm = run.warm
    formulation = run.formulation
    assert isinstance(formulation, Formulation), "a formulation with its own search builds no model"
    try:
        with run.progress.phase("build", f"the {spec.kind} model"):
            model = formulation.build(run.instance, spec, run.progress, run.clock)
    except NoCoverArc as exc:
        if spec.kind == "exact":
            reason = f"{exc}: no schedule can cover it"
            return MilpOutcome(None, False, None, None, Termination.INFEASIBLE, reason, reason, stats)
        why = f"{exc} at resolution {spec.resolution}; try a finer one"
        return _keep_warm(warm, spec.fleet_bound, COMBINATORIAL, Termination.UNSUPPORTED, why, stats)
    except ModelTooLarge as exc:
        return _keep_warm(warm, spec.fleet_bound, COMBINATORIAL, Termination.TOO_LARGE, str(exc), stats)
    except OutOfTime as exc:
        term = Termination.INTERRUPTED if run.clock.interrupted else Termination.TIME_LIMIT
        why = f"{exc} while building the model"
        return _keep_warm(warm, spec.fleet_bound, COMBINATORIAL, term, why, stats)
    stats = dataclasses.replace(
        stats,
        build_s=round(time.perf_counter() - t0, 4),
        variables=model.matrix.columns,
        constraints=model.matrix.rows,
        network_states=model.network_states,
        network_arcs=model.network_arcs,
        network_s=model.network_s,
    )
    return model, stats


def _gives_bounds(run: _Run, model: BuiltModel) -> bool:
    return model.gives_bounds and run.trusted


def _solve_built(run: _Run, model: BuiltModel, spec: BuildSpec, bound: int, stats: MilpStats) -> MilpOutcome:
    """Hand-off, LP bound, the shortcut when the warm start meets it, search."""
    params, warm, clock, progress = run.params, run.warm, run.clock, run.progress
    t0 = time.perf_counter()
    h = load_highs(model.matrix, (*model.highs_options, *run.options), params.verbose)
    x0 = None if warm is None else model.start(warm.schedule)
    if x0 is not None:
        set_start(h, x0)
    stats = dataclasses.replace(
        stats,
        handoff_s=round(time.perf_counter() - t0, 4),
        warm_start_accepted=None if warm is None else x0 is not None,
    )
    source = BoundSource.COMBINATORIAL
    if _gives_bounds(run, model) and not clock.expired():
        t1 = time.perf_counter()
        relaxation = model.relaxation or model.matrix
        name = model.relaxation_name or f"the {run.formulation.name} model"
        with progress.phase("LP bound", f"solving the LP relaxation of {name}"):
            lp = ceil_bound(lp_bound(relaxation, clock, progress, (*model.highs_options, *run.options)))
        stats = dataclasses.replace(stats, lp_s=round(time.perf_counter() - t1, 4), lp_bound=lp, lp_model=name)
        if lp is not None and lp > bound:
            bound, source = lp, BoundSource.LP
            if model.matrix.fleet_cut_row is not None:
                h.changeRowBounds(model.matrix.fleet_cut_row, float(lp), _cap(spec))
                if x0 is not None:  # changing the model drops the MIP start: hand it over again
                    set_start(h, x0)
    if warm is not None and _gives_bounds(run, model) and bound >= warm.schedule.fleet and not params.force:
        msg = f"the {warm.method} schedule meets the {source} bound: optimal without branching"
        return MilpOutcome(warm.schedule, False, bound, source, Termination.BOUND_MET, None, msg, stats)
    if clock.expired():
        why = "interrupted before the search" if clock.interrupted else "the time limit is spent before the search"
        term = Termination.INTERRUPTED if clock.interrupted else Termination.TIME_LIMIT
        return _keep_warm(warm, bound, source, term, why, stats)

    def search(r: _Run) -> MilpOutcome:
        if r.params.threads != run.params.threads:  # the sortie racer took a core: one HiGHS thread fewer
            set_options(h, [("threads", racers(r.params))])
        return _search(r, h, model, spec, bound, source, stats)

    return _raced(run, search, spec, bound)


def _periodic_handoff(run: _Run, sortie: OwnSearch, spec: BuildSpec, stats: MilpStats) -> MilpOutcome:
    """Periodic mode, where the sortie model would race: its branch-and-price takes every core
    instead, one worker each, and the descent does not run, so its model is not built. On the 36
    periodic exact-scale rows with at most 9 subareas it proved every row the race proved, and one
    more (docs/choices.md)."""
    n = racers(run.params)
    run.progress.say(f"periodic mode: the sortie model's branch-and-price takes the {n} cores, one worker each")
    note = f"periodic mode: the sortie model's branch-and-price ran on {n} cores instead of racing the descent"
    stats = dataclasses.replace(stats, notes=(*stats.notes, note))
    out = _own_search(dataclasses.replace(run, formulation=sortie), sortie, spec, stats, n)
    if _proven(out) or run.clock.expired():
        return out
    return _after_handoff(run, spec, stats, out)


def _after_handoff(run: _Run, spec: BuildSpec, stats: MilpStats, out: MilpOutcome) -> MilpOutcome:
    """The sortie model's search ended open with time left (nodes without a verdict, such as a node
    whose LP HiGHS fails on): the descent on the aggregated model goes on from its bound and its
    schedule, without the racer, and the answer is the better of the two."""
    warm, bound = run.warm, max(spec.fleet_bound, out.bound or 0)
    better = out.schedule is not None and (warm is None or out.schedule.fleet < warm.schedule.fleet)
    if better and out.schedule is not None and verify(run.instance, out.schedule).ok:
        warm = WarmStart("sortie", out.schedule)
    fleets = [f for f in (spec.max_fleet, None if warm is None else warm.schedule.fleet) if f is not None]
    spec = dataclasses.replace(spec, fleet_bound=bound, max_fleet=min(fleets) if fleets else None)
    params = dataclasses.replace(run.params, sortie_racer=False)
    run.progress.say("the sortie model's tree stayed open: the descent goes on from its bound")
    after = dataclasses.replace(run, params=params, warm=warm)
    built = _build(after, spec, stats)
    if isinstance(built, MilpOutcome):
        return out
    model, built_stats = built
    main = _solve_model(after, model, spec, built_stats)
    return _combine(run, main, out, "the sortie model's branch-and-price ran first")


SIDE_GRACE_S = 5.0  # after the main search ends, how long the sortie racer may take to stop


def _side_sortie(run: _Run, bound: int) -> OwnSearch | None:
    """The sortie model, where it races beside this run's search (``MilpParams.sortie_racer``): a
    gap to close (a forced search at the bound only wants the model's own schedule), in horizon or
    periodic mode (its branch-and-price runs in both)."""
    if not run.params.sortie_racer or run.formulation.name != "aggregated":
        return None
    if run.warm is None or bound >= run.warm.schedule.fleet or not run.trusted or racers(run.params) < 2:
        return None
    sortie = FORMULATIONS.get("sortie")
    if not isinstance(sortie, OwnSearch) or sortie.unsupported(run.instance, run.params) is not None:
        return None
    return sortie


def _proven(out: MilpOutcome) -> bool:
    return out.schedule is not None and out.bound is not None and out.bound >= out.schedule.fleet


def _raced(run: _Run, search: Callable[[_Run], MilpOutcome], spec: BuildSpec, bound: int) -> MilpOutcome:
    """The search, with the sortie model's branch-and-price racing beside it where it applies.

    The sortie model runs in a thread of its own on its own clock (the same deadline), silent.
    Whichever side proves the fleet first cancels the other's clock (its steps end as at a time
    limit); a Ctrl-C ends the main search, which then stops the racer. The answer is the better
    verified schedule of the two and the larger proven bound (docs/bounds.md, "The portfolio").
    """
    sortie = _side_sortie(run, bound)
    if sortie is None:
        return search(run)
    left = run.clock.left()
    side_clock = Clock(None if math.isinf(left) else left)  # its own: a Ctrl-C goes to the main search
    main_clock = run.clock.limited(None)
    # The racer takes a core of its own: sharing one with the portfolio cost the proofs that need the
    # descent's full speed (benchmarks/exact_scale.py, docs/bounds.md).
    main_params = dataclasses.replace(run.params, threads=max(1, racers(run.params) - 1))
    side_run = dataclasses.replace(run, formulation=sortie, clock=side_clock, progress=Progress(None, side_clock))
    side_spec = dataclasses.replace(spec, fleet_bound=bound)
    # One worker: beside the descent, a second one shares the racer's core (no gain on the open
    # periodic rows of benchmarks/exact_scale.py, docs/formulation.md).
    side_workers = 1
    box: list[MilpOutcome] = []
    done = threading.Event()

    def work() -> None:
        try:
            out = _own_search(side_run, sortie, side_spec, MilpStats(formulation=sortie.name), side_workers)
            box.append(out)
            if _proven(out):
                main_clock.cancel()
        except BaseException:  # the racer's failure never ends the solve: the main search answers alone
            pass
        finally:
            done.set()

    run.progress.say("the sortie model's branch-and-price races beside the search")
    threading.Thread(target=work, name=SORTIE_THREAD, daemon=True).start()
    try:
        main = search(dataclasses.replace(run, clock=main_clock, params=main_params))
    except BaseException:
        side_clock.cancel()
        raise
    if not _proven(main) and not run.clock.expired():
        done.wait(run.clock.left())  # the main search ended early without a proof: the racer may still give one
    side_clock.cancel()
    if not _proven(main):
        done.wait(SIDE_GRACE_S)  # at the deadline too: its bound or schedule may still add to the answer
    # A proven main answer does not wait: the racer ends at its next look at its clock.
    return _combine(run, main, box[0] if box else None)


def _combine(
    run: _Run, main: MilpOutcome, side: MilpOutcome | None, how: str = "the sortie model raced beside"
) -> MilpOutcome:
    """The main search's outcome with the sortie model's (``how`` it ran, for the notes): the better
    verified schedule, the larger bound."""
    assert main.stats is not None
    if side is None or side.stats is None:
        note = "the sortie model raced beside and was stopped before it answered"
        return dataclasses.replace(main, stats=dataclasses.replace(main.stats, notes=(*main.stats.notes, note)))

    schedule, from_model = main.schedule, main.from_model
    if (
        side.schedule is not None
        and side.from_model
        and (schedule is None or side.schedule.fleet < schedule.fleet)
        and verify(run.instance, side.schedule).ok
    ):
        schedule, from_model = side.schedule, True
    bound, source = main.bound, main.bound_source
    if side.bound is not None and (bound is None or side.bound > bound):
        bound, source = side.bound, side.bound_source
    what = side.stats.notes[-2:] if side.stats.notes else ()
    first = "the sortie racer proved it first; " if _proven(side) and not _proven(main) else ""
    note = f"{first}{how}: " + "; ".join(what)
    stats = dataclasses.replace(
        main.stats, descent=(*main.stats.descent, *side.stats.descent), notes=(*main.stats.notes, note)
    )
    term = main.termination
    if run.clock.interrupted:
        term = Termination.INTERRUPTED
    elif schedule is not None and bound is not None and bound >= schedule.fleet:
        term = Termination.OPTIMAL if from_model else Termination.BOUND_MET
    message = main.message if _proven(main) or not _proven(side) else side.message or main.message
    return MilpOutcome(schedule, from_model, bound, source, term, main.infeasible, message, stats)


def _cap(spec: BuildSpec) -> float:
    return math.inf if spec.max_fleet is None else float(spec.max_fleet)


def _decode(run: _Run, model: BuiltModel, x: np.ndarray, notes: list[str]) -> Schedule | None:
    """The model's solution as a schedule, or None when HiGHS's feasibility tolerance let
    it overdraw a battery by more than the verifier's ε (the only thing the verifier may
    reject in a correct model's solution; any other violation is a bug the solve layer reports)."""
    schedule = model.decode(x)
    if not model.energy_in_rows:
        return schedule
    report = verify(run.instance, schedule)
    if not report.ok and set(report.by_rule()) == {"energy"}:
        notes.append("a solution of the model overdraws a battery within HiGHS's feasibility tolerance; dropped")
        return None
    return schedule


def _search(
    run: _Run, h: Any, model: BuiltModel, spec: BuildSpec, bound: int, source: BoundSource, stats: MilpStats
) -> MilpOutcome:
    """Branch and bound in HiGHS, then what its answer proves."""
    params, warm, clock, progress = run.params, run.warm, run.clock, run.progress
    if params.search == "descent" and model.search_cost is not None and model.matrix.fleet_cut_row is not None:
        return _descend(run, h, model, spec, bound, source, stats)
    with progress.phase("search", "HiGHS minimises the fleet"):
        mip = solve_mip(h, clock, params.gap, progress)
    stats = dataclasses.replace(
        stats,
        search="min-fleet",
        search_s=round(mip.seconds, 4),
        dual_bound=mip.dual_bound,
        nodes=mip.nodes,
        highs_status=mip.highs_status,
    )
    if not _gives_bounds(run, model):  # a conservative model (or loosened tolerances) proves nothing
        bound, source = spec.fleet_bound, BoundSource.COMBINATORIAL
    elif (dual := ceil_bound(mip.dual_bound)) is not None and dual > bound and not model.cross_check:
        bound, source = dual, BoundSource.MILP
    if mip.termination == Termination.INFEASIBLE:
        if model.proves_infeasible and run.trusted and not model.cross_check:
            reason = f"HiGHS proved that no schedule has at most {spec.max_fleet} UAVs"
            if spec.max_fleet is None:
                reason = "HiGHS proved the model infeasible"
            return MilpOutcome(None, False, None, None, Termination.INFEASIBLE, reason, reason, stats)
        why = "the model is infeasible, which proves nothing about the instance here"
        return _keep_warm(warm, bound, source, Termination.UNSUPPORTED, why, stats)
    notes: list[str] = []
    schedule = None if mip.x is None else _decode(run, model, mip.x, notes)
    stats = dataclasses.replace(stats, notes=stats.notes + tuple(notes))
    if schedule is None:
        why = f"HiGHS ended ({mip.highs_status}) without a schedule"
        return _keep_warm(warm, bound, source, mip.termination, why, stats)
    if warm is not None and schedule.fleet > warm.schedule.fleet:  # HiGHS kept a worse incumbent than the start
        return _keep_warm(warm, bound, source, mip.termination, "HiGHS found no better schedule", stats)
    return MilpOutcome(schedule, True, bound, source, mip.termination, None, "", stats)


ARCS_PER_SECOND = 5_000  # a policy: the largest network worth building per second of the time limit


def _auto_resolution(instance: SlottedInstance, params: MilpParams, clock: Clock) -> float | None:
    """The finest energy step whose networks fit the memory budget and the time left."""
    from .aggregated import BYTES_PER_ARC
    from .network import choose_resolution

    max_arcs = params.memory_limit_gb * 1e9 / BYTES_PER_ARC
    left = clock.left()
    if left != float("inf"):
        max_arcs = min(max_arcs, ARCS_PER_SECOND * left)
    return choose_resolution(instance, max_arcs)


def _one_side(run: _Run, spec: BuildSpec, stats: MilpStats) -> MilpOutcome:
    """One model of the two-sided discretisation, built and solved within the run's clock."""
    built = _build(run, spec, stats)
    if isinstance(built, MilpOutcome):
        return built
    model, stats = built
    return _solve_model(run, model, spec, stats)


def _side(spec: BuildSpec, kind: Kind, r: float, **changes: Any) -> BuildSpec:
    return dataclasses.replace(spec, kind=kind, resolution=r, **changes)


def _two_sided(run: _Run, spec: BuildSpec, r: float, stats: MilpStats) -> MilpOutcome:
    """Relaxed model for the bound, conservative model for the schedule, at step ``r``.

    The relaxed model (consumptions rounded down, E + ε up) holds every schedule the
    verifier accepts, so its optimum and bounds bound the real instance; the conservative
    one (consumptions up, E down) has only schedules that verify. Certified when they meet.
    """
    instance, params, warm, progress = run.instance, run.params, run.warm, run.progress
    stats = dataclasses.replace(stats, resolution=r)
    with progress.phase("relaxed model", f"energy step {r:.6g}"):
        low = _one_side(dataclasses.replace(run, clock=run.clock.sub(0.5)), _side(spec, "relaxed", r), stats)
    if low.infeasible is not None:
        return low  # a relaxation without a schedule proves the instance has none
    bound = max(spec.fleet_bound, low.bound or spec.fleet_bound)
    best = warm.schedule if warm is not None else None
    if low.from_model and low.schedule is not None and verify(instance, low.schedule).ok:
        best = low.schedule if best is None or low.schedule.fleet < best.fleet else best  # it verifies: use it
    stats = dataclasses.replace(low.stats or stats, relaxed_bound=low.bound)
    proves = f"proves {bound}" if bound > spec.fleet_bound else f"proves nothing above the bound {spec.fleet_bound}"
    if best is not None and bound >= best.fleet and not params.force:
        why = f"the relaxed model at step {r:.6g} {proves}, which a verified schedule meets"
        from_model = warm is None or best is not warm.schedule
        return MilpOutcome(best, from_model, bound, BoundSource.RELAXED, Termination.BOUND_MET, None, why, stats)
    if run.clock.expired():
        return _keep_warm(warm, bound, low.bound_source, low.termination, f"the relaxed model {proves}", stats)
    with progress.phase("conservative model", f"energy step {r:.6g}"):
        high = _one_side(run, _side(spec, "conservative", r, fleet_bound=bound), stats)
    own = high.schedule if high.from_model else None  # not the warm start standing in
    stats = dataclasses.replace(
        high.stats or stats, relaxed_bound=low.bound, conservative_uavs=None if own is None else own.fleet
    )
    if high.schedule is not None and (best is None or high.schedule.fleet < best.fleet):
        best = high.schedule
    found = "nothing" if stats.conservative_uavs is None else f"{stats.conservative_uavs} UAVs"
    why = f"two-sided discretisation at step {r:.6g}: the relaxed model {proves}, the conservative found {found}"
    if high.message:
        why += f" ({high.message})"
    source = BoundSource.RELAXED if low.bound is not None and low.bound > spec.fleet_bound else low.bound_source
    return MilpOutcome(best, True, bound, source, high.termination, None, why, stats)


def _capped(model: BuiltModel, k: int) -> tuple[np.ndarray, np.ndarray]:
    """The capped columns and their upper bounds under "at most k UAVs" (no column carries more)."""
    cols = model.capped_columns
    if cols is None or not len(cols):
        return np.zeros(0, dtype=np.int32), np.zeros(0)
    return cols.astype(np.int32), np.minimum(model.matrix.col_upper[cols], float(k))


def _fix_fleet(h: Any, model: BuiltModel, low: int, k: int) -> None:
    """At most k UAVs (the cut row low <= F <= k), and every capped column at most k."""
    cut = model.matrix.fleet_cut_row
    assert cut is not None
    h.changeRowBounds(cut, float(low), float(k))
    cols, upper = _capped(model, k)
    if len(cols):
        h.changeColsBounds(len(cols), cols, model.matrix.col_lower[cols], upper)


# Shares of the time left. Most proofs at the bound come within the first 60 s (benchmarks/exact_scale.py),
# so the bound gets most of it; a better schedule one above is usually found in seconds.
PROVE_SHARE = 0.8
PROBE_SHARE = 0.15
MAX_PROBES = 3  # probes far above the bound rarely pay: the minimising arm gets the time instead


def _descend(
    run: _Run, h: Any, model: BuiltModel, spec: BuildSpec, bound: int, source: BoundSource, stats: MilpStats
) -> MilpOutcome:
    """Feasibility descent (docs/bounds.md, "The search"): is there a schedule with at most k UAVs?

    1. k = bound with most of the time left: a schedule is optimal; a proof that none
       exists raises the bound by one, and the step repeats.
    2. If it stays open: short probes at k + 1, k + 2, ... below the incumbent, which
       usually find a better schedule in seconds.
    3. What is left: HiGHS minimises F between the bound and the incumbent, whose
       dual bound (root cuts, branching) can prove what the fixed-fleet runs could not.

    With more than one core, every question is asked of a portfolio of HiGHS runs
    at once (``_Descent``, docs/bounds.md "The portfolio"); the first answer wins.
    """
    d = _Descent(run, h, model, spec, bound, source)
    t0 = time.perf_counter()
    d.prove()
    if not d.closed():
        d.probe()
    if not d.closed() and not run.clock.expired():
        d.minimise()
    stats = dataclasses.replace(
        stats,
        search="descent",
        descent=tuple(d.steps),
        search_s=round(time.perf_counter() - t0, 4),
        notes=stats.notes + tuple(d.notes),
    )
    if d.last is not None:
        stats = dataclasses.replace(stats, nodes=d.last.nodes, highs_status=d.last.highs_status)
    return d.outcome(stats)


def racers(params: MilpParams) -> int:
    """How many HiGHS runs race on each question of the descent: the cores the run may use."""
    return max(1, min(params.threads or MAX_RACERS, available_cores(), MAX_RACERS))


MAX_RACERS = 8  # beyond a few seeds a portfolio gains little and every racer holds a copy of the model
RACER_BYTES_PER_NONZERO = 400  # a HiGHS copy of the model with its search state (a policy, generous)


def _scip_installed() -> bool:
    from .certify import scip_available

    return scip_available()


@functools.cache
def _scip_version() -> str:
    from .certify import _pyscipopt

    return f"SCIP {_pyscipopt().Model().version()}"


def _portfolio_size(run: _Run, model: BuiltModel) -> int:
    """One racer per core the run may use, as many as fit the memory limit (docs/bounds.md)."""
    m = model.matrix
    each = RACER_BYTES_PER_NONZERO * (m.a.nnz + m.columns + m.rows)
    return min(racers(run.params), max(1, int(run.params.memory_limit_gb * 1e9 // max(each, 1))))


class _Descent:
    """State of one feasibility descent: the bound, the incumbent, the steps (the proof log)."""

    def __init__(self, run: _Run, h: Any, model: BuiltModel, spec: BuildSpec, bound: int, source: BoundSource) -> None:
        self.run, self.model, self.spec = run, model, spec
        # The portfolio: h and copies of its model that differ in HiGHS's random seed, one per core. MIP run
        # times vary a lot with the seed, so racing seeds cuts the time to an answer (benchmarks/exact_scale.py).
        n = _portfolio_size(run, model)
        if n > 1:
            set_options(h, [("threads", 1)])  # one core per racer: the portfolio is the parallelism
        # One core runs SCIP on the fixed-fleet questions where it is installed: engines differ more than seeds.
        self.scip = n > 1 and run.params.scip and _scip_installed()
        self.hs = [h, *(self._copy(i) for i in range(1, n - (1 if self.scip else 0)))]
        self.bound, self.source = bound, source
        warm = run.warm
        # A verified fleet needs no second look, unless forced (then the model's own schedule is wanted).
        ends = [] if warm is None else [warm.schedule.fleet + (1 if run.params.force else 0)]
        if spec.max_fleet is not None:
            ends.append(spec.max_fleet + 1)
        self.upper: float = min(ends) if ends else math.inf  # a schedule with this fleet is known
        self.low = bound  # the least fleet the model has not ruled out (self.bound: for the real instance)
        self.found: Schedule | None = None
        self.steps: list[ProofStep] = []
        self.notes: list[str] = []
        self.last: Any = None
        self.infeasible_to: float | None = None  # fleets up to this one proven impossible
        self.engine = f"HiGHS {_highs_version()}"

    def closed(self) -> bool:
        return self.low >= self.upper

    def _copy(self, seed: int) -> Any:
        """A fresh HiGHS instance with the model (no MIP start: every step changes the objective or the
        bounds, which drops a start anyway)."""
        options = (*self.model.highs_options, *self.run.options, ("threads", 1), ("random_seed", seed))
        return load_highs(self.model.matrix, options)

    def _log(self, k: int, outcome: str, mip: MipRun | None = None, model: str | None = None) -> None:
        name = model or f"the {self.run.formulation.name} model"
        if mip is None:
            self.steps.append(ProofStep(k, outcome, self.engine, name))
            return
        seconds = round(mip.seconds, 3)
        engine = self.engine if mip.racer < len(self.hs) else _scip_version()
        self.steps.append(ProofStep(k, outcome, engine, name, mip.nodes, seconds, mip.racer, mip.racers))

    def _scip_racer(self, k: int, clock: Clock) -> Any:
        """SCIP on "at most k UAVs": the matrix with the bounds and the objective that ``at`` gives HiGHS."""
        from .scip import ScipRacer

        m = self.model.matrix
        assert m.fleet_cut_row is not None and self.model.search_cost is not None
        lower, upper = m.row_lower.copy(), m.row_upper.copy()
        lower[m.fleet_cut_row], upper[m.fleet_cut_row] = float(self.low), float(k)
        cols, capped = _capped(self.model, k)
        col_upper = m.col_upper.copy()
        col_upper[cols] = capped
        question = dataclasses.replace(
            m, cost=self.model.search_cost, row_lower=lower, row_upper=upper, col_upper=col_upper
        )
        return ScipRacer(question, self.run.params.memory_limit_gb, clock)

    def _mip(
        self, clock: Clock, gap: float | None, objective: str, options: list[Option], others: list[Any] | None = None
    ) -> MipRun:
        mip = solve_mip(self.hs, clock, gap, self.run.progress, objective, options=options, others=others or ())
        if mip.abandoned and not clock.interrupted:  # a run that would not stop ends on its own; never reuse it
            self.hs = [self._copy(i) if i in mip.abandoned else h for i, h in enumerate(self.hs)]
        return mip

    def _rule_out(self, below: int, source: BoundSource) -> None:
        """The model has no schedule with fewer than ``below`` UAVs."""
        if not _gives_bounds(self.run, self.model):
            return  # a conservative model (or loosened tolerances): nothing is ruled out for the instance
        if self.model.cross_check is not None and below > self.bound:
            below = self._checked(below)
        self.low = max(self.low, below)
        self.infeasible_to = max(below - 1, self.infeasible_to or below - 1)
        if below > self.bound:
            self.bound, self.source = below, source

    def _checked(self, below: int) -> int:
        """The paper model says fewer than ``below`` UAVs cannot do: the state network must agree."""
        check = self.model.cross_check
        assert check is not None
        k = below - 1
        t0 = time.perf_counter()
        verdict, schedule = check(k, self.run.clock.sub(0.5))
        seconds = round(time.perf_counter() - t0, 3)
        self.steps.append(ProofStep(k, f"network check: {verdict}", self.engine, "the state network", None, seconds))
        if verdict == "agrees":
            return below
        if schedule is not None and (self.found is None or schedule.fleet < self.found.fleet):
            self.found, self.upper = schedule, min(self.upper, schedule.fleet)
        what = "finds a schedule with" if verdict == "disagrees" else "could not decide in time whether"
        self.notes.append(
            f"the paper model's proof that {k} UAVs are not enough is not taken: the state network {what} "
            f"{k} UAVs{'' if verdict == 'disagrees' else ' suffice'}; the weaker bound {self.bound} stands"
        )
        return self.bound

    def at(self, k: int, clock: Clock) -> None:
        """Is there a schedule with at most k UAVs? (any one: moves as the objective)"""
        cost = self.model.search_cost
        assert cost is not None and self.model.matrix.fleet_cut_row is not None
        for h in self.hs:
            h.changeColsCost(len(cost), np.arange(len(cost), dtype=np.int32), cost)
            _fix_fleet(h, self.model, self.low, k)
        others = [self._scip_racer(k, clock)] if self.scip else []
        with self.run.progress.phase(f"at most {k} UAVs", f"is there a schedule with at most {k} UAVs?"):
            self.last = mip = self._mip(clock, None, "moves", [("mip_max_improving_sols", 1)], others)
        schedule = None if mip.x is None else _decode(self.run, self.model, mip.x, self.notes)
        self._log(k, "found" if schedule is not None else str(mip.termination), mip)
        if schedule is not None:
            self.found, self.upper = schedule, min(k, schedule.fleet)
        elif mip.termination == Termination.INFEASIBLE and self.run.trusted:
            self._rule_out(k + 1, BoundSource.DESCENT)

    def prove(self) -> None:
        while not self.closed() and not self.run.clock.expired():
            k = self.low
            self.at(k, self.run.clock.sub(PROVE_SHARE))
            if self.found is not None or self.low == k:  # found, or still open at k
                return

    def probe(self) -> None:
        k = self.low + 1
        while k < min(self.upper, self.low + 1 + MAX_PROBES) and not self.run.clock.expired():
            self.at(k, self.run.clock.sub(PROBE_SHARE))
            if self.found is not None and self.upper <= k:
                return
            k = max(k + 1, self.low)

    def minimise(self) -> None:
        """min F in [low, upper - 1], no fixed fleet: the proof arm."""
        m = self.model.matrix
        assert m.fleet_cut_row is not None
        top = self.upper - 1
        cols = np.arange(m.columns, dtype=np.int32)
        for h in self.hs:
            h.changeColsCost(m.columns, cols, m.cost)
            h.changeColsBounds(m.columns, cols, m.col_lower, m.col_upper)
            h.changeRowBounds(m.fleet_cut_row, float(self.low), float(top))
        with self.run.progress.phase("fewest UAVs", f"minimising the fleet between {self.low} and {top:g} UAVs"):
            every: list[Option] = [("mip_max_improving_sols", 2**31 - 1)]
            self.last = mip = self._mip(self.run.clock, self.run.params.gap, "fleet", every)
        self._log(self.low, f"min-fleet {mip.termination}", mip)
        schedule = None if mip.x is None else _decode(self.run, self.model, mip.x, self.notes)
        if schedule is not None:
            self.found = schedule
            self.upper = min(self.upper, schedule.fleet)
        if not self.run.trusted:
            return
        if mip.termination == Termination.INFEASIBLE and math.isinf(top):
            self.infeasible_to = math.inf  # no schedule with any fleet
        elif mip.termination == Termination.INFEASIBLE:
            self._rule_out(int(top) + 1, BoundSource.MILP)
        elif (dual := ceil_bound(mip.dual_bound)) is not None and dual > self.low:
            self._rule_out(dual, BoundSource.MILP)

    def outcome(self, stats: MilpStats) -> MilpOutcome:
        run, spec = self.run, self.spec
        if self.found is not None:
            last = self.last.termination if self.last else Termination.TIME_LIMIT
            term = Termination.OPTIMAL if self.closed() else last
            return MilpOutcome(self.found, True, self.bound, self.source, term, None, "", stats)
        cap = math.inf if spec.max_fleet is None else spec.max_fleet
        proven = (self.infeasible_to or 0) >= cap and self.model.proves_infeasible and self.model.cross_check is None
        if run.warm is None and proven:
            why = "HiGHS proved the model infeasible" if math.isinf(cap) else f"no schedule has at most {cap} UAVs"
            return MilpOutcome(None, False, None, None, Termination.INFEASIBLE, why, why, stats)
        if self.closed():
            return _keep_warm(run.warm, self.bound, self.source, Termination.BOUND_MET,
                              "every smaller fleet is proven impossible", stats)  # fmt: skip
        term = self.last.termination if self.last is not None else Termination.TIME_LIMIT
        why = f"open at {self.bound} UAVs when the search stopped"
        if run.warm is not None and run.warm.schedule.fleet <= self.bound:
            why = "the search found no schedule of its own in the time"
        return _keep_warm(run.warm, self.bound, self.source, term, why, stats)
