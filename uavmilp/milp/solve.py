"""The exact solver's steps: build, hand off, bound, search, decode.

:func:`run_milp` takes a slotted instance, typed parameters, an optional
verified warm start and a proven lower bound, and returns a
:class:`MilpOutcome`: plain numbers and a schedule (not yet verified: the
solve layer verifies every schedule and builds the Result). Every step reads
the run's clock, so the time limit covers the whole run, and reports progress.
A time limit, a model too large or a solver failure is an outcome, never an
exception.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..instance import SlottedInstance
from ..progress import Clock, OutOfTime, Progress
from ..result import BoundSource, MilpStats, Termination
from ..schedule import Schedule
from ..verify import verify
from . import FORMULATIONS
from .formulation import BuildSpec, BuiltModel, Formulation, ModelTooLarge, NoCoverArc
from .highs import ceil_bound, lp_bound, set_start, solve_mip
from .highs import load as load_highs
from .params import MilpParams

COMBINATORIAL = BoundSource.COMBINATORIAL


@dataclass(frozen=True)
class _Run:
    """What every step of one run reads: the instance, the formulation, the
    parameters, the verified warm start, the clock and the progress lines."""

    instance: SlottedInstance
    formulation: Formulation
    params: MilpParams
    warm: WarmStart | None
    clock: Clock
    progress: Progress


@dataclass(frozen=True)
class WarmStart:
    """A verified schedule to start from, and the method that made it."""

    method: str
    schedule: Schedule


@dataclass(frozen=True)
class MilpOutcome:
    """What the exact solver found.

    ``schedule`` is the model's decoded solution or the warm start (see
    ``from_model``); ``bound`` a proven lower bound for the real instance;
    ``infeasible`` a proof that no schedule exists within ``max_fleet``.
    """

    schedule: Schedule | None
    from_model: bool
    bound: int | None
    bound_source: BoundSource | None
    termination: Termination
    infeasible: str | None
    message: str
    stats: MilpStats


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
    run = _Run(instance, formulation, params, warm, clock, progress)
    if params.resolution is not None:
        return _two_sided(run, spec, params.resolution, stats)
    built = _build(run, spec, stats)
    if isinstance(built, MilpOutcome):
        if built.termination == Termination.TOO_LARGE and params.auto_resolution and formulation.energy_grid:
            return _coarsened(run, spec, stats, built)
        return built
    model, stats = built
    return _solve_model(run, model, spec, stats)


def _coarsened(run: _Run, spec: BuildSpec, stats: MilpStats, too_large: MilpOutcome) -> MilpOutcome:
    """The exact network does not fit: a two-sided discretisation at an automatic step."""
    r = _auto_resolution(run.instance, run.params, run.clock)
    reason = too_large.message.split("; the verified")[0]  # _keep_warm says again what stands
    if r is None:
        why = "; no energy step down to the least cover energy fits the memory limit and the time left either"
        return _keep_warm(run.warm, too_large.bound, too_large.bound_source, too_large.termination, reason + why, stats)
    run.progress.say(f"{reason}: solving at the energy resolution {r:.6g} instead")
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
    """No model answer: the verified warm start (if any) stands with the proven bound."""
    if warm is not None:
        message += f"; the verified {warm.method} schedule stands"
    schedule = None if warm is None else warm.schedule
    return MilpOutcome(schedule, False, bound, source if bound is not None else None, termination, None, message, stats)


def _build(run: _Run, spec: BuildSpec, stats: MilpStats) -> tuple[BuiltModel, MilpStats] | MilpOutcome:
    """The model, or the outcome that ends the run (proof, too large, out of time)."""
    t0 = time.perf_counter()
    warm = run.warm
    try:
        with run.progress.phase("build", f"{spec.kind} model"):
            model = run.formulation.build(run.instance, spec, run.progress, run.clock)
    except NoCoverArc as exc:
        if spec.kind == "exact":
            reason = f"{exc}: no schedule can cover it"
            return MilpOutcome(None, False, None, None, Termination.INFEASIBLE, reason, reason, stats)
        why = f"{exc} at resolution {spec.resolution}; try a finer one"
        return _keep_warm(warm, spec.fleet_bound, COMBINATORIAL, Termination.UNSUPPORTED, why, stats)
    except ModelTooLarge as exc:
        return _keep_warm(warm, spec.fleet_bound, COMBINATORIAL, Termination.TOO_LARGE, str(exc), stats)
    except OutOfTime as exc:
        why = f"{exc} while building the model"
        return _keep_warm(warm, spec.fleet_bound, COMBINATORIAL, Termination.TIME_LIMIT, why, stats)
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


def _solve_built(run: _Run, model: BuiltModel, spec: BuildSpec, bound: int, stats: MilpStats) -> MilpOutcome:
    """Hand-off, LP bound, the shortcut when the warm start meets it, search."""
    params, warm, clock, progress = run.params, run.warm, run.clock, run.progress
    t0 = time.perf_counter()
    h = load_highs(model.matrix, params.threads, params.verbose)
    for name, value in model.highs_options:
        h.setOptionValue(name, value)
    x0 = None if warm is None else model.start(warm.schedule)
    if x0 is not None:
        set_start(h, x0)
    stats = dataclasses.replace(
        stats,
        handoff_s=round(time.perf_counter() - t0, 4),
        warm_start_accepted=None if warm is None else x0 is not None,
    )
    source = BoundSource.COMBINATORIAL
    if model.gives_bounds and not clock.expired():
        t1 = time.perf_counter()
        with progress.phase("LP bound"):
            lp = ceil_bound(lp_bound(model.matrix, clock.left(), params.threads, progress))
        stats = dataclasses.replace(stats, lp_s=round(time.perf_counter() - t1, 4), lp_bound=lp)
        if lp is not None and lp > bound:
            bound, source = lp, BoundSource.LP
            if model.matrix.fleet_cut_row is not None:
                h.changeRowBounds(model.matrix.fleet_cut_row, float(lp), float("inf"))
                if x0 is not None:  # changing the model drops the MIP start: hand it over again
                    set_start(h, x0)
    if warm is not None and model.gives_bounds and bound >= warm.schedule.fleet and not params.force:
        msg = f"the {warm.method} schedule meets the {source} bound: optimal without branching"
        return MilpOutcome(warm.schedule, False, bound, source, Termination.BOUND_MET, None, msg, stats)
    if clock.expired():
        why = "the time limit is spent before the search"
        return _keep_warm(warm, bound, source, Termination.TIME_LIMIT, why, stats)
    return _search(run, h, model, spec, bound, source, stats)


def _search(
    run: _Run, h: Any, model: BuiltModel, spec: BuildSpec, bound: int, source: BoundSource, stats: MilpStats
) -> MilpOutcome:
    """Branch and bound in HiGHS, then what its answer proves."""
    params, warm, clock, progress = run.params, run.warm, run.clock, run.progress
    if params.search == "descent" and model.search_cost is not None and model.matrix.fleet_cut_row is not None:
        return _descend(run, h, model, spec, bound, source, stats)
    t0 = time.perf_counter()
    with progress.phase("search"):
        mip = solve_mip(h, clock.left(), params.gap, progress)
    stats = dataclasses.replace(
        stats,
        search="min-fleet",
        search_s=round(time.perf_counter() - t0, 4),
        dual_bound=mip.dual_bound,
        nodes=mip.nodes,
        highs_status=mip.highs_status,
    )
    if not model.gives_bounds:  # a conservative model proves nothing about the instance
        bound, source = spec.fleet_bound, BoundSource.COMBINATORIAL
    else:
        dual = ceil_bound(mip.dual_bound)
        if mip.termination == Termination.OPTIMAL and mip.objective is not None:
            dual = ceil_bound(mip.objective)
        if dual is not None and dual >= bound:
            bound, source = dual, BoundSource.MILP
    if mip.termination == Termination.INFEASIBLE:
        if model.proves_infeasible:
            reason = f"HiGHS proved that no schedule has at most {spec.max_fleet} UAVs"
            if spec.max_fleet is None:
                reason = "HiGHS proved the model infeasible"
            return MilpOutcome(None, False, None, None, Termination.INFEASIBLE, reason, reason, stats)
        why = f"the model at resolution {spec.resolution} is infeasible; that proves nothing"
        return _keep_warm(warm, bound, source, Termination.UNSUPPORTED, why, stats)
    if mip.x is None:
        why = f"HiGHS ended with {mip.highs_status} and no solution"
        return _keep_warm(warm, bound, source, mip.termination, why, stats)
    schedule = model.decode(mip.x)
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


def _two_sided(run: _Run, spec: BuildSpec, r: float, stats: MilpStats) -> MilpOutcome:
    """Relaxed model for the bound, conservative model for the schedule, at step ``r``.

    The relaxed model (consumptions rounded down, E + ε up) holds every schedule the
    verifier accepts, so its optimum and bounds bound the real instance; the conservative
    one (consumptions up, E down) has only schedules that verify. Certified when they meet.
    """
    instance, params, warm, progress = run.instance, run.params, run.warm, run.progress
    stats = dataclasses.replace(stats, resolution=r)
    with progress.phase("relaxed model", f"energy step {r:.6g}"):
        half = dataclasses.replace(run, clock=run.clock.sub(0.5))
        low = _one_side(half, dataclasses.replace(spec, kind="relaxed", resolution=r), stats)
    if low.infeasible is not None:
        return low  # a relaxation without a schedule proves the instance has none
    bound = max(spec.fleet_bound, low.bound or spec.fleet_bound)
    best = warm.schedule if warm is not None else None
    if low.from_model and low.schedule is not None and verify(instance, low.schedule).ok:
        best = low.schedule if best is None or low.schedule.fleet < best.fleet else best  # it verifies: use it
    stats = dataclasses.replace(low.stats, relaxed_bound=low.bound)
    proves = f"proves {bound}" if bound > spec.fleet_bound else f"proves nothing above the bound {spec.fleet_bound}"
    if best is not None and bound >= best.fleet and not params.force:
        why = f"the relaxed model at step {r:.6g} {proves}, which a verified schedule meets"
        from_model = warm is None or best is not warm.schedule
        return MilpOutcome(best, from_model, bound, BoundSource.RELAXED, Termination.BOUND_MET, None, why, stats)
    with progress.phase("conservative model", f"energy step {r:.6g}"):
        high = _one_side(run, dataclasses.replace(spec, kind="conservative", resolution=r, fleet_bound=bound), stats)
    own = high.schedule if high.from_model else None  # not the warm start standing in
    stats = dataclasses.replace(
        high.stats, relaxed_bound=low.bound, conservative_uavs=None if own is None else own.fleet
    )
    if high.schedule is not None and (best is None or high.schedule.fleet < best.fleet):
        best = high.schedule
    found = "nothing" if stats.conservative_uavs is None else f"{stats.conservative_uavs} UAVs"
    why = f"two-sided discretisation at step {r:.6g}: the relaxed model {proves}, the conservative found {found}"
    if high.message:
        why += f" ({high.message})"
    source = BoundSource.RELAXED if low.bound is not None and low.bound > spec.fleet_bound else low.bound_source
    return MilpOutcome(best, True, bound, source, high.termination, None, why, stats)


def _fix_fleet(h: Any, model: BuiltModel, k: int) -> None:
    """Fleet exactly k (the cut row), and every capped column at most k."""
    cut = model.matrix.fleet_cut_row
    assert cut is not None
    h.changeRowBounds(cut, float(k), float(k))
    cols = model.capped_columns
    if cols is not None and len(cols):
        upper = np.minimum(model.matrix.col_upper[cols], float(k))
        h.changeColsBounds(len(cols), cols.astype(np.int32), model.matrix.col_lower[cols], upper)


# Shares of the time left. Most proofs at the bound come within the first 60 s (benchmarks/exact_scale.py),
# so the bound gets most of it; a better schedule one above is usually found in seconds.
PROVE_SHARE = 0.8
PROBE_SHARE = 0.15


def _descend(
    run: _Run, h: Any, model: BuiltModel, spec: BuildSpec, bound: int, source: BoundSource, stats: MilpStats
) -> MilpOutcome:
    """Feasibility descent (docs/bounds.md, "The search"): is there a schedule with F = k?

    1. k = bound with most of the time left: a schedule is optimal; a proof that none
       exists raises the bound by one, and the step repeats.
    2. If it stays open: short probes at k + 1, k + 2, ... below the incumbent, which
       usually find a better schedule in seconds.
    3. What is left: HiGHS minimises F between the bound and the incumbent, whose
       dual bound (root cuts, branching) can prove what the fixed-fleet runs could not.
    """
    d = _Descent(run, h, model, spec, bound, source)
    t0 = time.perf_counter()
    d.prove()
    if not d.closed():
        d.probe()
    if not d.closed() and not run.clock.expired():
        d.minimise()
    stats = dataclasses.replace(
        stats, search="descent", descent=tuple(d.steps), search_s=round(time.perf_counter() - t0, 4)
    )
    if d.last is not None:
        stats = dataclasses.replace(stats, nodes=d.last.nodes, highs_status=d.last.highs_status)
    return d.outcome(stats)


class _Descent:
    """State of one feasibility descent: the bound, the incumbent, the steps."""

    def __init__(self, run: _Run, h: Any, model: BuiltModel, spec: BuildSpec, bound: int, source: BoundSource) -> None:
        self.run, self.h, self.model, self.spec = run, h, model, spec
        self.bound, self.source = bound, source
        warm = run.warm
        # A verified fleet needs no second look, unless forced (then the model's own schedule is wanted).
        ends = [] if warm is None else [warm.schedule.fleet + (1 if run.params.force else 0)]
        if spec.max_fleet is not None:
            ends.append(spec.max_fleet + 1)
        self.upper: float = min(ends) if ends else math.inf  # a schedule with this fleet is known
        self.low = bound  # the least fleet the model has not ruled out (self.bound: for the real instance)
        self.found: Schedule | None = None
        self.steps: list[tuple[int, str]] = []
        self.last: Any = None
        self.infeasible_to: float | None = None  # fleets up to this one proven impossible

    def closed(self) -> bool:
        return self.low >= self.upper

    def _rule_out(self, below: int, source: BoundSource) -> None:
        """The model has no schedule with fewer than ``below`` UAVs."""
        self.low = max(self.low, below)
        self.infeasible_to = max(below - 1, self.infeasible_to or below - 1)
        if self.model.gives_bounds and below > self.bound:  # only a relaxation of the instance proves
            self.bound, self.source = below, source

    def at(self, k: int, seconds: float) -> None:
        """Is there a schedule with exactly k UAVs (F <= k, since extra UAVs may idle)?"""
        cost = self.model.search_cost
        assert cost is not None and self.model.matrix.fleet_cut_row is not None
        self.h.changeColsCost(len(cost), np.arange(len(cost), dtype=np.int32), cost)
        self.h.setOptionValue("mip_max_improving_sols", 1)  # any schedule answers the question
        _fix_fleet(self.h, self.model, k)
        with self.run.progress.phase(f"fleet {k}", f"is there a schedule with {k} UAVs?"):
            self.last = mip = solve_mip(self.h, seconds, None, self.run.progress, objective="moves")
        self.steps.append((k, "found" if mip.x is not None else str(mip.termination)))
        if mip.x is not None:
            self.found, self.upper = self.model.decode(mip.x), k
        elif mip.termination == Termination.INFEASIBLE:
            self._rule_out(k + 1, BoundSource.DESCENT)

    def prove(self) -> None:
        while not self.closed() and not self.run.clock.expired():
            k = self.low
            self.at(k, self.run.clock.left() * PROVE_SHARE)
            if self.found is not None or self.low == k:  # found, or still open at k
                return

    def probe(self) -> None:
        k = self.low + 1
        while k < self.upper and not self.run.clock.expired():
            self.at(k, self.run.clock.left() * PROBE_SHARE)
            if self.found is not None and self.upper == k:
                return
            k = max(k + 1, self.low)

    def minimise(self) -> None:
        """min F in [bound, upper - 1], no fixed fleet: the proof arm."""
        m, h = self.model.matrix, self.h
        h.changeColsCost(m.columns, np.arange(m.columns, dtype=np.int32), m.cost)
        h.setOptionValue("mip_max_improving_sols", 2**31 - 1)
        cols = np.arange(m.columns, dtype=np.int32)
        h.changeColsBounds(m.columns, cols, m.col_lower, m.col_upper)
        assert m.fleet_cut_row is not None
        top = self.upper - 1
        h.changeRowBounds(m.fleet_cut_row, float(self.low), float(top))
        with self.run.progress.phase("fleet", f"minimising between {self.low} and {top:g} UAVs"):
            self.last = mip = solve_mip(h, self.run.clock.left(), self.run.params.gap, self.run.progress)
        self.steps.append((self.low, f"min-fleet {mip.termination}"))
        if mip.x is not None:
            self.found = self.model.decode(mip.x)
            self.upper = min(self.upper, self.found.fleet)
        if mip.termination == Termination.INFEASIBLE and math.isinf(top):
            self.infeasible_to = math.inf  # no schedule with any fleet
        elif mip.termination == Termination.INFEASIBLE:
            self._rule_out(int(top) + 1, BoundSource.MILP)
        elif (dual := ceil_bound(mip.dual_bound)) is not None and dual > self.low:
            self._rule_out(dual, BoundSource.MILP)

    def outcome(self, stats: MilpStats) -> MilpOutcome:
        run, spec = self.run, self.spec
        if self.found is not None:
            term = (
                Termination.OPTIMAL
                if self.closed()
                else (self.last.termination if self.last else Termination.TIME_LIMIT)
            )
            return MilpOutcome(self.found, True, self.bound, self.source, term, None, "", stats)
        cap = math.inf if spec.max_fleet is None else spec.max_fleet
        if run.warm is None and (self.infeasible_to or 0) >= cap and self.model.proves_infeasible:
            why = "HiGHS proved the model infeasible" if math.isinf(cap) else f"no schedule has at most {cap} UAVs"
            return MilpOutcome(None, False, None, None, Termination.INFEASIBLE, why, why, stats)
        if self.closed():
            return _keep_warm(run.warm, self.bound, self.source, Termination.BOUND_MET,
                              "every smaller fleet is proven impossible", stats)  # fmt: skip
        term = self.last.termination if self.last is not None else Termination.TIME_LIMIT
        return _keep_warm(
            run.warm, self.bound, self.source, term, f"open at {self.bound} UAVs when the search stopped", stats
        )
