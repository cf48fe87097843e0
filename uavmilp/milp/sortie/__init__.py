"""The sortie formulation: column generation over sorties (docs/formulation.md, "The sortie formulation").

A UAV always leaves the station full, so its battery is a property of one
*sortie*, the flight from a departure to the next arrival at the station. The
master LP chooses sorties (columns) so that every (subarea, slot) is covered
exactly once and at most F UAVs are busy (away or charging) in any slot; the
pricing problem is a resource-constrained shortest path over (location, slot)
with the battery as the resource, solved exactly by labelling with dominance
at the instance's exact energies (the verifier's own float arithmetic and
tolerance ε = 1e-9·E, :mod:`uavmilp.energy`).

What it proves: the LP value when pricing finds no negative reduced cost
column, and at every iteration a Lagrangian (Farley-style) bound computed from
the duals, and the UAV-timeline bound (cover rows relaxed, station rows kept:
one UAV's best chain of sorties, priced exactly; at uniform and at
time-profile duals before the first iteration); all rounded up are lower
bounds on the fleet. When one meets the warm start's fleet the run stops. What it builds: an
integer solution of the restricted master (HiGHS MIP over the generated
columns), decoded to a :class:`~uavmilp.schedule.Schedule` by assigning
sorties to UAVs greedily by their station times. A restricted master gives
schedules, never bounds.

When the rounded-up bound stays below the best verified fleet and time is left, a
branch-and-price search (:mod:`.branch`, horizon and periodic mode) runs on: its closed tree proves the
incumbent optimal; an open one leaves the least bound over its open nodes.

Periodic mode: the same model on the cycle (cover and busy rows for slots
0..P-1, sorties departing in 0..P-1 and wrapping mod P), the LP and the
Lagrangian bounds as in horizon mode, the search on the cycle's arcs; the UAV-timeline
bound is horizon mode's only (docs/formulation.md, "Periodic mode"). Modules:
:mod:`.branch` (the branch-and-price search), :mod:`.flight` (the columns),
:mod:`.pricing`, :mod:`.master`, :mod:`.decode`, :mod:`.profile` (time-profile
duals for the timeline bound).
"""

from __future__ import annotations

import contextlib
import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...bounds import sortie_cover_cap
from ...errors import InputError
from ...instance import SlottedInstance
from ...limits import check_int
from ...progress import Clock, Progress
from ...schedule import Schedule
from ...verify import verify
from ..highs import ceil_bound, set_start, solve_mip
from .branch import FAMILIES, ORDER, PERIODIC_ORDER, PERIODIC_STRONG, STRONG, TRIAL_ITERATIONS, Search, SearchOutcome
from .cycle import periodic_root
from .decode import decode, decode_periodic
from .flight import Flight, busy_slots, cover_slots, flight_energy_left, flights_of
from .master import Master, chain_bound, chain_duals, dual_array, lagrangian_bound, reduced_cost, time_left
from .pricing import RC_TOL, Chain, OutOfTimeInPricing, Pricer, Pricing
from .profile import time_profile_duals

# Periodic mode: the root's restricted master MIP gets 5 % of the time left. At half of it, the
# exact-scale run proved 31 of the 36 periodic rows with at most 9 subareas, at 5 % 32, none lost
# and none slower by more than noise: the tree finds the better schedules there (docs/formulation.md).
PERIODIC_MIP_SHARE = 0.05
# Horizon mode: a quarter of the time left after the dive (docs/formulation.md, "Diving before the tree"):
# at half, grid-3x3-T48 stayed open; without it, too, as the dive found no better schedule there.
HORIZON_MIP_SHARE = 0.25
# Column management in the periodic search (sorties per master row): past 7 per row, down to 3.
# Without it a master grew from 2,489 sorties to 8,555 in 220 nodes of grid-3x3-P36 and its node LPs
# slowed with it: 200 nodes took 41.5 s without and 26.9 s with (docs/formulation.md, "Column
# management and direct LP runs").
COLUMN_CAP = 7.0
COLUMN_KEEP = 3.0
# The dive before the search (Search.dive): at most this share of the time left.
DIVE_SHARE = 0.25


@dataclass(frozen=True)
class ModeOptions:
    """The search options of one mode (:meth:`Sortie.mode_options`)."""

    order: tuple[str, ...]
    strong: int
    mip_share: float
    parent_basis: bool
    column_cap: float | None
    fixing: bool
    dive_share: float


@dataclass(frozen=True)
class SortieOutcome:
    """What the column generation found.

    Attributes
    ----------
    schedule
        The restricted master's integer solution decoded (not yet verified), or None.
    lp_value
        The master LP value when pricing closed (proved that no column prices out), else None.
    lagrangian_bound
        The best Lagrangian bound found (valid at every iteration), or None.
    bound
        The best proven integer bound: ceil of ``lp_value`` and ``lagrangian_bound``
        (1e-6 tolerance); None without either, or when it is below 1.
    columns, iterations
        Sorties in the master at the end; column generation iterations.
    pricing_s, master_s, mip_s
        Seconds in pricing, in the master LP, in the restricted master MIP.
    closed
        Pricing proved that the LP is optimal over all sorties.
    interrupted
        The run was stopped by KeyboardInterrupt.
    message
        What happened, one sentence.
    labels
        Labels kept by the last complete pricing run (a size measure).
    mip_fleet
        The restricted master MIP's objective, or None.
    chain_bound
        The best UAV-timeline Lagrangian bound (cover duals only, :func:`chain_bound`); it is
        part of ``lagrangian_bound``, which is at least as large.
    chain_s
        Seconds in timeline pricing (included in ``pricing_s``).
    nodes, open_nodes
        Branch-and-price nodes solved, and left open (0 and 0 when no search ran).
    open_share
        The share of the tree left open, each open node weighing 2^-depth
        (:meth:`~uavmilp.milp.sortie.branch.Search.open_share`; 0 when it closed or no search ran).
    tree_closed
        The branch-and-price tree closed: ``bound`` is the best fleet, proven by the search.
    branch_s
        Seconds in the branch-and-price search.
    search_fleet
        The question the closed tree answered no to is ``search_fleet - 1`` UAVs (None: no search).
    root_bound
        The column generation's own bound (``bound`` before the search).
    dive_lps, dive_fleet
        LPs of the dive before the search (0: none), and the fleet of the better verified
        schedule it found (None: none).
    """

    schedule: Schedule | None
    lp_value: float | None
    lagrangian_bound: float | None
    bound: int | None
    columns: int
    iterations: int
    pricing_s: float
    master_s: float
    mip_s: float
    closed: bool
    message: str
    interrupted: bool = False
    labels: int = 0
    mip_fleet: int | None = None
    chain_bound: float | None = None
    chain_s: float = 0.0
    nodes: int = 0
    open_nodes: int = 0
    open_share: float = 0.0
    tree_closed: bool = False
    branch_s: float = 0.0
    search_fleet: int | None = None
    root_bound: int | None = None
    dive_lps: int = 0
    dive_fleet: int | None = None


class Sortie:
    """Column generation over sorties (exact energies, no energy grid).

    Parameters
    ----------
    columns_per_iteration, per_key
        At most this many priced-out sorties per pricing run, at most ``per_key`` per
        (arrival slot, last subarea).
    farley_every
        A Dinkelbach step for the busy-price bound every this many iterations (0: never).
    mip_share, mip
        The share of the time limit kept for the restricted master MIP; whether to run it.
    smoothing, uniform_center
        Wentges' α; whether to start the centre at the capacity argument's duals.
    central, simplex_strategy, threads
        The master LP: HiGHS's IPM without crossover, the simplex strategy, HiGHS threads
        (None: HiGHS's default for the LPs, and the run's workers for the restricted master MIP).
    chain_every
        The UAV-timeline bound every this many iterations (and before the first one at
        uniform duals); 0 turns the timeline bound off.
    stop_at_upper
        End the run when the proven bound meets the warm start's fleet (it is optimal).
    chain_center
        Take the timeline duals as the smoothing centre when their bound is the best.
    time_profile
        Before the first iteration, the timeline bound at the time-profile duals too
        (:func:`time_profile_duals`).
    branch, node_limit, branch_order, periodic_order
        Branch-and-price (:mod:`.branch`) after the root when its bound is below the best
        verified fleet; at most ``node_limit`` nodes (None: no limit); the branching families
        in order (``"depart"``, ``"arrive"``, ``"move"``), in horizon mode (default: single moves
        only) and in periodic mode (default: departures per slot, then single moves).
    cycle_cuts, fix_rotation, shortest_stay, mirror
        Periodic mode: the search's root keeps the cycle cuts and the rotation rows of
        :mod:`.cycle` (at least ceil(P / D_j) moves into each subarea per cycle; a move into one
        subarea j* in slot 0; with ``fix_rotation``, the next move into j* within the most slots
        its shortest stay can last, where that is less than D_j*). With ``mirror`` too, where
        the move energies are symmetric, the root splits by the shortest gap between moves into
        j* instead of that last row, and each child keeps one of every schedule and its reversal
        in time (:func:`.cycle.mirror_split`).
    strong_branching, periodic_strong_branching
        The most fractional flows tried per node, in horizon and in periodic mode; the one whose
        weaker child's restricted master LP is highest is branched on (1: the most fractional
        flow, no trial LPs).
    trial_iterations
        The dual simplex iterations each of those trial LPs may take (None: to optimality); its
        value after them ranks the flow and is never a bound.
    branch_mip_share, periodic_branch_mip_share
        With ``branch``, the root's restricted master MIP gets at most this share of the time
        left (the search needs the rest), in horizon and in periodic mode.
    parent_basis, periodic_parent_basis
        Each node's LP starts from its parent's saved basis (else from the basis HiGHS last
        solved), in horizon and in periodic mode.
    column_cap, periodic_column_cap, column_keep
        Column management in the search, in sorties per row of the master (cover and busy
        rows): past ``column_cap`` (horizon mode) or ``periodic_column_cap`` times that many
        sorties in a worker's master, the ones with the highest reduced costs at the node's
        optimum are dropped down to ``column_keep`` times as many (None: never; by default on
        in periodic mode only). Pricing brings back any that is needed, so every node's LP
        bound stays exact.
    fixing, periodic_fixing
        Reduced-cost fixing at every node of the search, in horizon and in periodic mode: an
        action every sortie through which prices above U - 1 - LP at the node's optimal duals is
        in no schedule of the node's subtree with fewer UAVs than the incumbent, and is fixed
        out of it (:meth:`~uavmilp.milp.sortie.branch.Search.fix`).
    dive_share, periodic_dive_share
        Before the search, a dive with pricing at its root (a primal heuristic:
        :meth:`~uavmilp.milp.sortie.branch.Search.dive`) gets at most this share of the time
        left, in horizon and in periodic mode (0: no dive).
    worker_processes
        With more than one worker, the search's workers past the first run in processes of
        their own (:mod:`.remote`; POSIX only, threads elsewhere), so that their Python code
        does not take turns on the GIL.
    """

    name = "sortie"
    summary = "column generation over sorties: exact-energy LP bound, restricted-master MIP schedules"
    energy_grid = False

    def __init__(
        self,
        columns_per_iteration: int = 200,
        farley_every: int = 5,
        mip_share: float = 0.2,
        smoothing: float = 0.5,
        uniform_center: bool = True,
        central: bool = False,
        per_key: int = 1,
        mip: bool = True,
        simplex_strategy: int = 4,
        threads: int | None = None,
        chain_every: int = 1,
        stop_at_upper: bool = True,
        chain_center: bool = True,
        time_profile: bool = True,
        branch: bool = True,
        node_limit: int | None = None,
        branch_mip_share: float = HORIZON_MIP_SHARE,
        periodic_branch_mip_share: float = PERIODIC_MIP_SHARE,
        parent_basis: bool = False,
        periodic_parent_basis: bool = True,
        branch_order: tuple[str, ...] = ORDER,
        strong_branching: int = STRONG,
        trial_iterations: int | None = TRIAL_ITERATIONS,
        periodic_order: tuple[str, ...] = PERIODIC_ORDER,
        periodic_strong_branching: int = PERIODIC_STRONG,
        cycle_cuts: bool = True,
        fix_rotation: bool = True,
        shortest_stay: bool = True,
        mirror: bool = True,
        column_cap: float | None = None,
        periodic_column_cap: float | None = COLUMN_CAP,
        column_keep: float = COLUMN_KEEP,
        fixing: bool = True,
        periodic_fixing: bool = True,
        dive_share: float = DIVE_SHARE,
        periodic_dive_share: float = DIVE_SHARE,
        worker_processes: bool = True,
    ) -> None:
        self.columns_per_iteration = columns_per_iteration
        self.worker_processes = worker_processes
        self.farley_every = farley_every
        self.mip_share = mip_share
        self.smoothing = smoothing
        self.uniform_center = uniform_center
        self.central = central
        self.per_key = per_key
        self.mip = mip
        self.simplex_strategy = simplex_strategy
        self.threads = threads
        self.chain_every = chain_every
        self.stop_at_upper = stop_at_upper
        self.chain_center = chain_center
        self.time_profile = time_profile
        self.branch = branch
        self.node_limit = node_limit
        shares = (
            ("branch_mip_share", branch_mip_share),
            ("periodic_branch_mip_share", periodic_branch_mip_share),
            ("dive_share", dive_share),
            ("periodic_dive_share", periodic_dive_share),
        )
        for name, share in shares:
            if not 0.0 <= share <= 1.0:
                raise InputError(name, share, "must be a share of the time left, from 0 to 1")
        self.branch_mip_share = branch_mip_share
        self.periodic_branch_mip_share = periodic_branch_mip_share
        self.parent_basis, self.periodic_parent_basis = parent_basis, periodic_parent_basis
        for field, order in (("branch_order", branch_order), ("periodic_order", periodic_order)):
            for what in order:
                if what not in FAMILIES:
                    raise InputError(field, what, f"must be one of {', '.join(FAMILIES)}")
            if not order:
                raise InputError(field, order, "must name at least one family")
        self.branch_order = tuple(branch_order)
        self.periodic_order = tuple(periodic_order)
        self.cycle_cuts = cycle_cuts
        self.fix_rotation = fix_rotation
        self.shortest_stay = shortest_stay
        self.mirror = mirror
        check_int("strong_branching", strong_branching, minimum=1)
        self.strong_branching = strong_branching
        check_int("periodic_strong_branching", periodic_strong_branching, minimum=1)
        self.periodic_strong_branching = periodic_strong_branching
        if trial_iterations is not None:
            check_int("trial_iterations", trial_iterations, minimum=1)
        self.trial_iterations = trial_iterations
        if not (isinstance(column_keep, (int, float)) and column_keep > 0):
            raise InputError("column_keep", column_keep, "must be a positive number of sorties per row")
        for name, cap in (("column_cap", column_cap), ("periodic_column_cap", periodic_column_cap)):
            if cap is not None and not (isinstance(cap, (int, float)) and cap > column_keep):
                raise InputError(name, cap, f"must exceed column_keep ({column_keep}), or be None")
        self.column_cap, self.periodic_column_cap, self.column_keep = column_cap, periodic_column_cap, column_keep
        self.fixing, self.periodic_fixing = fixing, periodic_fixing
        self.dive_share, self.periodic_dive_share = dive_share, periodic_dive_share

    def mode_options(self, instance: SlottedInstance) -> ModeOptions:
        """The search options of the instance's mode (each has a horizon and a periodic value)."""
        if instance.mode == "periodic":
            return ModeOptions(
                self.periodic_order,
                self.periodic_strong_branching,
                self.periodic_branch_mip_share,
                self.periodic_parent_basis,
                self.periodic_column_cap,
                self.periodic_fixing,
                self.periodic_dive_share,
            )
        return ModeOptions(
            self.branch_order,
            self.strong_branching,
            self.branch_mip_share,
            self.parent_basis,
            self.column_cap,
            self.fixing,
            self.dive_share,
        )

    def unsupported(self, instance: SlottedInstance, params: Any = None) -> str | None:
        """Why the formulation cannot take this instance (or these MilpParams), or None."""
        if params is not None and params.resolution is not None:
            return "--resolution applies to the aggregated formulation only (the sortie model has exact energies)"
        return None

    def solve(
        self,
        instance: SlottedInstance,
        *,
        fleet_bound: int,
        warm: Schedule | None,
        time_limit_s: float | None,
        progress: Progress,
        clock: Clock | None = None,
        workers: int = 1,
    ) -> SortieOutcome:
        """Generate columns until pricing closes or time runs out, then solve the restricted master as a MIP.

        Parameters
        ----------
        instance
            A slotted instance, horizon or periodic mode.
        fleet_bound
            A proven lower bound on the fleet (the combinatorial bound); the
            MIP starts from it and the Lagrangian bound uses it.
        warm
            A verified schedule: its sorties seed the master (feasible from the
            start) and it is the MIP's start. None: artificial columns.
        time_limit_s
            Seconds for the whole call, or None.
        progress
            Progress lines.
        clock
            The run's clock, or None: HiGHS's runs derive theirs from it, so its interrupt (Ctrl-C)
            or :meth:`~uavmilp.progress.Clock.cancel` ends the column generation and the search
            with what they have (``time_limit_s`` still bounds the call).
        workers
            Threads for the branch-and-price search, each with its own master LP, sharing one
            tree (:class:`~uavmilp.milp.sortie.branch.Search`); the root runs on one.
        """
        check_int("workers", workers, minimum=1)
        run = _Run(self, instance, fleet_bound, warm, time_limit_s, progress, clock, workers)
        return run.go()


class _Run:
    """One column generation run (its state, so an interrupt can return what it has)."""

    def __init__(
        self,
        form: Sortie,
        instance: SlottedInstance,
        fleet_bound: int,
        warm: Schedule | None,
        time_limit_s: float | None,
        progress: Progress,
        clock: Clock | None = None,
        workers: int = 1,
    ) -> None:
        self.form, self.inst, self.fleet_bound, self.warm, self.progress = form, instance, fleet_bound, warm, progress
        self.clock = clock
        self.workers = workers
        self.t0 = time.perf_counter()
        self.deadline = math.inf if time_limit_s is None else self.t0 + float(time_limit_s)
        self.cg_deadline = math.inf if time_limit_s is None else self.t0 + float(time_limit_s) * (1.0 - form.mip_share)
        self.upper = math.inf if warm is None else float(warm.fleet)
        self.lp_value: float | None = None
        self.lagr: float | None = None
        self.closed = False
        self.met = False
        self.iterations = 0
        self.pricing_s = self.master_s = self.mip_s = 0.0
        self.labels = 0
        self.chain_lagr: float | None = None  # the best UAV-timeline Lagrangian bound (part of lagr)
        self.chain_s = 0.0
        self.master: Master | None = None
        self.schedule: Schedule | None = None
        self.mip_fleet: int | None = None
        self.message = ""
        self.warm_flights: list[Flight] = [] if warm is None else flights_of(warm)
        self.search: SearchOutcome | None = None
        self.searching: Search | None = None

    def left(self, deadline: float | None = None) -> float:
        return time_left(self.deadline if deadline is None else deadline, self.clock)

    @property
    def branches(self) -> bool:
        """Branch-and-price after the root (horizon mode: arcs of the time axis; periodic: of the cycle)."""
        return self.form.branch

    def go(self) -> SortieOutcome:
        try:
            self.generate()
            if self.met:
                pass  # the warm start is optimal
            elif self.left() <= 0:
                self.message = self.message or "time limit"
            else:
                if self.form.mip and not self.mip_after_dive():
                    self.integer()
                if self.branches and self.left() > 0:
                    self.branch_and_price()
        except KeyboardInterrupt:
            if self.searching is not None:
                if self.schedule is not None:
                    self.searching.offer(self.schedule)  # a MIP schedule the search has not seen yet
                self.search = self.searching.finish(interrupted=True)
                self.schedule = self.search.schedule
            return self.outcome(f"interrupted after {self.iterations} iterations", interrupted=True)
        if self.search is not None and self.search.interrupted:
            return self.outcome(self.message, interrupted=True)
        return self.outcome(self.message)

    def mip_after_dive(self) -> bool:
        """The search starts from the warm schedule, so the restricted master MIP waits for its
        dive (:meth:`branch_and_price`); otherwise the MIP runs first, and may give the search its
        incumbent."""
        return self.branches and self.warm is not None and (self.bound() or self.fleet_bound) < self.warm.fleet

    def branch_and_price(self) -> None:
        """The search of :mod:`.branch` from the best verified schedule, when the bound is below it."""
        best = self.warm
        better = self.schedule is not None and (best is None or self.schedule.fleet < best.fleet)
        if better and self.schedule is not None and verify(self.inst, self.schedule).ok:
            best = self.schedule
        root = self.bound() or self.fleet_bound
        if best is None or root >= best.fleet:
            return
        pool = [] if self.master is None else list(self.master.flights)
        mode = self.form.mode_options(self.inst)
        self.progress.say(f"branch-and-price from bound {root} to incumbent {best.fleet}")
        form = self.form
        # Periodic mode: the root's rows, and its children by the shortest gap between moves into
        # j* where time reversal is a symmetry (.cycle); none in horizon mode.
        rows, split = periodic_root(self.inst, form.cycle_cuts, form.fix_rotation, form.shortest_stay, form.mirror)
        self.searching = Search(
            self.inst,
            pool,
            best,
            root,
            self.deadline,
            self.progress,
            threads=self.form.threads,
            simplex_strategy=self.form.simplex_strategy,
            columns_per_iteration=self.form.columns_per_iteration,
            per_key=self.form.per_key,
            node_limit=self.form.node_limit,
            order=mode.order,
            clock=self.clock,
            strong=mode.strong,
            trial_iterations=self.form.trial_iterations,
            rows=rows,
            split=split,
            workers=self.workers,
            processes=self.form.worker_processes,
            parent_basis=mode.parent_basis,
            column_cap=mode.column_cap,
            column_keep=self.form.column_keep,
            fixing=mode.fixing,
            dive_share=mode.dive_share,
        )
        search = self.searching
        search.dive_first()
        if self.form.mip and self.mip_after_dive() and search.dive_fleet is None and self.left() > 0:
            # The dive found nothing better than the warm schedule: the restricted master MIP over the
            # root's sorties, from it (docs/formulation.md, "Diving before the tree").
            self.integer()
            if self.schedule is not None:
                search.offer(self.schedule)  # the verifier's call: the incumbent only if it is better
        self.search = search.run()
        self.searching = None
        self.schedule = self.search.schedule
        self.message = (self.message + "; " if self.message else "") + self.search.message

    def generate(self) -> None:
        inst, form, progress = self.inst, self.form, self.progress
        self.master = master = Master(inst, form.threads, form.simplex_strategy)
        master.clock = self.clock
        if self.warm_flights:
            master.add(self.warm_flights)
        else:
            master.add_artificial(float(master.n_cover + 1))
        pricer = Pricer(inst)
        progress.say(f"master with {master.rows} rows, {len(master.flights)} seed sorties")
        alpha = form.smoothing
        center: tuple[np.ndarray, np.ndarray] | None = None  # the duals of the best Lagrangian bound so far
        center_value = -math.inf
        if form.uniform_center:
            try:
                center, center_value = self.uniform_center(pricer)
            except OutOfTimeInPricing:
                self.message = "time limit during pricing"
                return
        # The timeline bound is a horizon argument (one UAV's chain of sorties from slot 0 to T);
        # periodic mode's root proves with the LP and the Lagrangian bound only (docs/formulation.md).
        timeline = bool(form.chain_every) and inst.mode == "horizon"
        if timeline:
            # Every cover worth 1: the timeline bound is N (T-1) / (most covers of one UAV's timeline),
            # at least the capacity argument of the combinatorial bound (docs/formulation.md).
            pi1 = np.zeros((inst.subareas + 1, inst.horizon + 1))
            pi1[1:, 1 : inst.horizon] = 1.0
            try:
                center, center_value = self.timeline(pricer, pi1, None, center, center_value)
            except OutOfTimeInPricing:
                self.message = "time limit during pricing"
                return
            if form.time_profile and not (form.stop_at_upper and (self.bound() or 0) >= self.upper):
                # Duals by slot from the one-dimensional profile LP (uavmilp.milp.sortie.profile).
                left = self.left(self.cg_deadline)
                t = time.perf_counter()
                pi_t = time_profile_duals(inst, left if math.isfinite(left) else None)
                self.pricing_s += time.perf_counter() - t
                if pi_t is not None:
                    # For the bound only: as the smoothing centre these duals doubled the column
                    # generation's time to the LP on the exact-scale families (docs/formulation.md).
                    try:
                        self.chain_at(pricer, pi_t, None)
                    except OutOfTimeInPricing:
                        self.message = "time limit during pricing"
                        return
        if self.bound_met():
            return
        while True:
            if self.left(self.cg_deadline) <= 0:
                self.message = "time limit during column generation"
                return
            t = time.perf_counter()
            lp = master.solve_lp(self.left(self.cg_deadline), central=form.central)
            self.master_s += time.perf_counter() - t
            if lp is None:
                status = master.h.modelStatusToString(master.h.getModelStatus())
                self.message = f"the master LP did not finish ({status})"
                return
            value, pi, w = lp
            self.iterations += 1
            # Wentges smoothing: price at a convex combination of the best-bound duals and the
            # master's; when that finds nothing that prices out at the master's duals (a mispricing),
            # move towards the master's duals until, at weight 0, pricing is exact for them.
            step = 0
            while True:
                a_k = 0.0 if center is None else max(0.0, 1.0 - (step + 1) * (1.0 - alpha))
                if a_k > 0 and center is not None:
                    p_sep, w_sep = a_k * center[0] + (1 - a_k) * pi, a_k * center[1] + (1 - a_k) * w
                else:
                    p_sep, w_sep = pi, w
                t = time.perf_counter()
                try:
                    pr = pricer.run(p_sep, w_sep, form.columns_per_iteration, self.cg_deadline, form.per_key)
                except OutOfTimeInPricing:
                    self.pricing_s += time.perf_counter() - t
                    self.message = "time limit during pricing"
                    return
                self.pricing_s += time.perf_counter() - t
                self.labels = pr.labels
                bound_here = self.note_bound(p_sep, w_sep, pr.min_rc)
                if bound_here > center_value:
                    center, center_value = (p_sep, w_sep), bound_here
                good = [f for f in pr.flights if reduced_cost(inst, f, pi, w) < -RC_TOL]
                added = master.add(good)
                if added or a_k == 0.0:
                    break
                step += 1
            if a_k == 0.0 and (pr.min_rc >= -RC_TOL or added == 0):
                if form.central:  # the value at a vertex, by the simplex method from the interior point
                    final = master.solve_lp(self.left(self.cg_deadline))
                    if final is None:
                        self.message = "pricing closed, but the final simplex solve did not finish"
                        return
                    value = final[0]
                if timeline:
                    # At the optimal duals the timeline bound equals the LP value (docs/formulation.md).
                    with contextlib.suppress(OutOfTimeInPricing):
                        self.chain_at(pricer, pi, None)
                if master.artificial_in_use():
                    self.message = "pricing closed with artificial columns in use: the instance may be infeasible"
                else:
                    self.closed = True
                    self.lp_value = value
                    self.message = "pricing closed: the LP is optimal over all sorties"
                progress.say(f"LP {value:.6f} closed after {self.iterations} iterations")
                return
            if form.farley_every and self.iterations % form.farley_every == 0:
                self.farley(pricer, p_sep, w_sep, pr, pi, w)
            if timeline and self.iterations % form.chain_every == 0:
                try:
                    center, center_value = self.timeline(pricer, p_sep, (pi, w), center, center_value)
                except OutOfTimeInPricing:
                    self.message = "time limit during pricing"
                    return
            if self.bound_met():
                return
            progress.maybe(
                f"iteration {self.iterations}: LP {value:.4f}, least reduced cost {pr.min_rc:.3g}, "
                f"bound {self.lagr if self.lagr is not None else float('nan'):.4f} (centre {center_value:.4f}), "
                f"{len(master.flights)} columns, "
                f"{pr.labels} labels",
                every_s=2.0,
            )

    def uniform_center(self, pricer: Pricer) -> tuple[tuple[np.ndarray, np.ndarray] | None, float]:
        """The duals of the capacity argument of docs/bounds.md: every slot's busy UAV priced
        1 / (T+1) (periodic: 1 / P), every cover priced so that a full sortie breaks even; and their bound."""
        inst = self.inst
        cap = sortie_cover_cap(inst)
        if cap < 1:
            return None, -math.inf
        busy, slots = busy_slots(inst), cover_slots(inst)
        w = np.full(busy, 1.0 / busy)
        pi = dual_array(inst)
        pi[1:, slots.start : slots.stop] = (cap + inst.charge_slots + 2) / (cap * busy)
        t = time.perf_counter()
        pr = pricer.run(pi, w, 1, self.cg_deadline)
        self.pricing_s += time.perf_counter() - t
        ratios = [rc / len(f.covers) for f, rc in zip(pr.flights, pr.rcs) if f.covers]
        theta = min(ratios) if ratios else 0.0
        value = self.note_bound(pi, w, pr.min_rc)
        if theta < 0:
            pi[1:, slots.start : slots.stop] += (
                theta  # the least cover price at which no sortie prices out, if the best is exact
            )
            value = max(value, self.dinkelbach(pricer, pi, w))
        return (pi, w), value

    def bound_met(self) -> bool:
        """The proven bound meets the warm start's fleet: that schedule is optimal, and neither more
        columns nor the restricted master MIP can improve on it."""
        bound = self.bound()
        if not self.form.stop_at_upper or bound is None or not bound >= self.upper:
            return False
        self.met = True
        self.message = f"the bound {bound} meets the warm start's fleet after {self.iterations} iterations"
        self.progress.say(f"{self.message}")
        return True

    def chain_at(
        self, pricer: Pricer, pi: np.ndarray, duals: tuple[np.ndarray, np.ndarray] | None
    ) -> tuple[Chain, float]:
        """The UAV-timeline Lagrangian bound at cover duals ``pi`` (recorded); the chain's sorties
        that price out at the master's ``duals`` join the master."""
        t = time.perf_counter()
        try:
            ch = pricer.chain(pi, self.cg_deadline)
        finally:
            spent = time.perf_counter() - t
            self.chain_s += spent
            self.pricing_s += spent
        value = chain_bound(self.inst, pi, ch.value, float(self.fleet_bound), self.upper)
        if math.isfinite(value):
            if self.chain_lagr is None or value > self.chain_lagr:
                self.chain_lagr = value
            if self.lagr is None or value > self.lagr:
                self.lagr = value
        if duals is not None and self.master is not None:
            self.master.add([f for f in ch.flights if reduced_cost(self.inst, f, duals[0], duals[1]) < -RC_TOL])
        return ch, value

    def timeline(
        self,
        pricer: Pricer,
        pi: np.ndarray,
        duals: tuple[np.ndarray, np.ndarray] | None,
        center: tuple[np.ndarray, np.ndarray] | None,
        center_value: float,
    ) -> tuple[tuple[np.ndarray, np.ndarray] | None, float]:
        """One timeline step: the bound at ``pi`` (:meth:`chain_at`), and the smoothing centre,
        moved to the dual feasible point it gives (in-out stabilisation) when its bound is the best.

        Raises :class:`OutOfTimeInPricing` when the deadline passes."""
        ch, value = self.chain_at(pricer, pi, duals)
        feasible = chain_duals(pi, ch.ready)
        if self.form.chain_center and feasible is not None and value > center_value:
            return feasible, value
        return center, center_value

    def dinkelbach(self, pricer: Pricer, pi: np.ndarray, w: np.ndarray) -> float:
        t = time.perf_counter()
        pr = pricer.run(pi, w, 1, self.cg_deadline)
        self.pricing_s += time.perf_counter() - t
        return self.note_bound(pi, w, pr.min_rc)

    def note_bound(self, pi: np.ndarray, w: np.ndarray, rho: float) -> float:
        """Record the Lagrangian bound for these duals and a valid rho; returns it."""
        if not math.isfinite(rho):
            return -math.inf
        value = lagrangian_bound(self.inst, pi, w, rho, float(self.fleet_bound), self.upper)
        if math.isfinite(value) and (self.lagr is None or value > self.lagr):
            self.lagr = value
        return value

    def farley(
        self, pricer: Pricer, pi: np.ndarray, w: np.ndarray, pr: Pricing, pi_out: np.ndarray, w_out: np.ndarray
    ) -> None:
        """One Dinkelbach step for min rc_s / |covers(s)|: price at theta = the best ratio found.

        g(theta) = min_s rc_s - theta |covers(s)| (pricing with every cover dual
        raised by theta); then rho = theta + min(g, 0) <= rc_s / |covers(s)| for every
        covering sortie."""
        ratios = [rc / len(f.covers) for f, rc in zip(pr.flights, pr.rcs) if f.covers]
        if not ratios:
            return
        theta = min(ratios)
        shifted = pi.copy()
        slots = cover_slots(self.inst)
        shifted[1:, slots.start : slots.stop] += theta
        t = time.perf_counter()
        try:
            g = pricer.run(shifted, w, self.form.columns_per_iteration, self.cg_deadline)
        except OutOfTimeInPricing:
            self.pricing_s += time.perf_counter() - t
            return
        self.pricing_s += time.perf_counter() - t
        self.note_bound(pi, w, theta + min(g.min_rc, 0.0))
        assert self.master is not None
        self.master.add([f for f in g.flights if reduced_cost(self.inst, f, pi_out, w_out) < -RC_TOL])

    def integer(self) -> None:
        """The restricted master as a MIP (columns integral), started from the warm schedule."""
        master = self.master
        if master is None or not master.flights:
            return
        h = master.h
        cols = master.columns
        h.changeColsIntegrality(cols, np.arange(cols, dtype=np.int32), np.ones(cols, dtype=np.uint8))
        if master.artificial:
            art = np.array(master.artificial, dtype=np.int32)
            h.changeColsBounds(len(art), art, np.zeros(len(art)), np.zeros(len(art)))
        low = max(self.fleet_bound, self.bound() or 0)
        h.changeColBounds(0, float(low), math.inf)
        if self.warm is not None and self.warm_flights:
            x = np.zeros(cols)
            index = {(f.depart, f.actions): k + 1 + len(master.artificial) for k, f in enumerate(master.flights)}
            for f in self.warm_flights:
                x[index[(f.depart, f.actions)]] += 1
            x[0] = max(float(self.warm.fleet), float(low))
            set_start(h, x)
        t = time.perf_counter()
        with self.progress.phase("sortie MIP", f"restricted master over {len(master.flights)} sorties"):
            # HiGHS's time_limit counts the master's earlier runs too: set it from the run time so far.
            left = max(1e-3, self.left())
            if self.branches and math.isfinite(left):
                left *= self.form.mode_options(self.inst).mip_share
            clock = Clock(left) if self.clock is None else self.clock.limited(left)
            # The MIP takes the cores the run was given, no more: as the racer beside the descent it
            # has one, and HiGHS's default would start a worker on the descent's core too.
            threads = self.workers if self.form.threads is None else self.form.threads
            limits = [("time_limit", h.getRunTime() + left), ("threads", threads)]
            mip = solve_mip(h, clock, None, self.progress, options=limits)
        self.mip_s += time.perf_counter() - t
        if mip.x is None:
            self.message += f"; the restricted master MIP found no solution ({mip.highs_status})"
            return
        x = np.rint(mip.x)
        chosen: list[Flight] = []
        offset = 1 + len(master.artificial)
        for k, f in enumerate(master.flights):
            chosen.extend([f] * int(x[offset + k]))
        self.schedule = decode(self.inst, chosen)
        self.mip_fleet = round(mip.objective) if mip.objective is not None else None
        self.message += f"; restricted master MIP: {self.schedule.fleet} UAVs ({mip.highs_status})"
        if clock.interrupted:
            raise KeyboardInterrupt  # the schedule so far is kept: outcome() reports it

    def bound(self, root: bool = False) -> int | None:
        """The proven bound (``root``: the column generation's, without the search's)."""
        cands = [ceil_bound(v) for v in (self.lp_value, self.lagr) if v is not None]
        got = [c for c in cands if c is not None]
        if self.search is not None and not root:
            got.append(self.search.bound)
        best = max(got) if got else None
        return best if best is not None and best >= 1 else None  # a bound below one UAV says nothing

    def outcome(self, message: str, interrupted: bool = False) -> SortieOutcome:
        return SortieOutcome(
            schedule=self.schedule,
            lp_value=self.lp_value,
            lagrangian_bound=self.lagr,
            bound=self.bound(),
            columns=0 if self.master is None else len(self.master.flights),
            iterations=self.iterations,
            pricing_s=round(self.pricing_s, 4),
            master_s=round(self.master_s, 4),
            mip_s=round(self.mip_s, 4),
            closed=self.closed,
            message=message,
            interrupted=interrupted,
            labels=self.labels,
            mip_fleet=self.mip_fleet,
            chain_bound=self.chain_lagr,
            chain_s=round(self.chain_s, 4),
            nodes=0 if self.search is None else self.search.nodes,
            open_nodes=0 if self.search is None else self.search.open_nodes,
            open_share=0.0 if self.search is None else self.search.open_share,
            tree_closed=self.search is not None and self.search.closed,
            branch_s=0.0 if self.search is None else self.search.seconds,
            search_fleet=None if self.search is None else self.search.schedule.fleet,
            root_bound=self.bound(root=True),
            dive_lps=0 if self.search is None else self.search.dive_lps,
            dive_fleet=None if self.search is None else self.search.dive_fleet,
        )


__all__ = [
    "Chain",
    "Flight",
    "Master",
    "ModeOptions",
    "Pricer",
    "Pricing",
    "Search",
    "SearchOutcome",
    "Sortie",
    "SortieOutcome",
    "chain_bound",
    "chain_duals",
    "decode",
    "decode_periodic",
    "flight_energy_left",
    "flights_of",
    "lagrangian_bound",
    "reduced_cost",
    "time_profile_duals",
]
