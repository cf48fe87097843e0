"""Branch-and-price on the sortie formulation (docs/formulation.md, "Branch-and-price").

Run after the root column generation when the rounded-up root bound is below
the best verified fleet U. The tree answers "is there a schedule with at most
U - 1 UAVs?": the fleet branch F >= U is closed by the incumbent, so only the
F <= U - 1 side is searched, and a node is pruned as soon as its rounded-up
bound reaches U (its LP with F <= U - 1 would be infeasible).

Branching rows are flows of the time-expanded network: single moves (i -> j
in slot t, the station included: departures and flights home per subarea), by
default; departures per slot d_s and arrivals per slot a_s (aggregated) can
come first (``order``). Each is a sum over sorties of 0/1 coefficients given by the
sortie's actions, so its row's dual is a cost on one (slot, source,
destination) action: the pricing takes it as ``arc_cost``
(:meth:`Pricer.run`) and stays exact. Hence a node's LP value, once pricing
closes under the node's rows, bounds every schedule satisfying them.

Periodic mode: the arcs are the cycle's, (slot mod P, source, destination), and a sortie's
coefficient in a row is the number of times it takes an arc of the row's set (a sortie longer
than P may pass one twice); the duals are arc costs on the cycle, which the pricer looks up at
every unrolled slot mod P, so the node pricing stays exact (docs/formulation.md, "Branch-and-price
in periodic mode"). Node solutions are decoded into cyclic schedules and verified.

A node whose LP is fractional while every such flow is integral cannot be
split further by this scheme: its restricted master is solved as a MIP, and
if that gives no schedule at the node's bound the node stays open, the search
cannot claim optimality, and its bound is the least bound over open nodes.
"""

from __future__ import annotations

import heapq
import math
import os
import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ...instance import SlottedInstance
from ...progress import SEARCH_THREAD, Clock, Progress
from ...schedule import COVER, Schedule
from ...verify import verify
from ..highs import _highspy, ceil_bound, new_highs, set_options, solve_mip
from .decode import decode
from .flight import Flight, busy_slots, flights_of, period_of
from .master import Master, SavedBasis, reduced_cost, time_left
from .pricing import RC_TOL, OutOfTimeInPricing, Pricer
from .remote import NodeTask, RemoteWorker, WorkerSpec

Arc = tuple[int, int, int]  # (slot, src, dst); src == dst a cover, 0 the station
# A branching row's left-hand side: the actions counted once, and (action, coefficient) pairs.
Quantity = tuple[frozenset[Arc], frozenset[tuple[Arc, int]]]

_INT_TOL = 1e-6  # a flow within this of an integer is integral
_ART_IN_USE = 1e-9
_DUAL_SIMPLEX = 1  # HiGHS's simplex_strategy for the dual simplex
# The branching families, first to last. Single moves alone (which include the departures and the
# flights home per subarea) took 31 nodes on random-6-s1-T36 where departures, arrivals, then moves
# took 177 (docs/formulation.md); ("depart", "arrive", "move") is the aggregated-first order.
ORDER = ("move",)
# Periodic mode: departures per slot first. With the root rows (.cycle) they closed grid-3x3-P24 in
# 105 nodes, where single moves first left 5 open after 193 (docs/formulation.md).
PERIODIC_ORDER = ("depart", "move")
# Periodic mode, departures first: the most fractional flow alone closed grid-3x3-P24 in 23.5 s, five
# candidates in 67.4 s with about as many nodes (the trial LPs cost more than they save there).
PERIODIC_STRONG = 1
FAMILIES = ("depart", "arrive", "move")
# Strong branching: the flows tried per node (their children's restricted master LPs, no pricing).
# Five proved 10 of the 12 hardest exact-scale rows within 60 s, three 9, the most fractional flow
# alone 7 (docs/formulation.md, "Strong branching").
STRONG = 5
# Trial LPs to optimality by default: stopped after 30 dual simplex iterations they proved 5 of the
# 6 hardest T = 48 rows in the default two-core run, to optimality 6 (docs/formulation.md).
TRIAL_ITERATIONS: int | None = None
# Reduced-cost fixing: an action whose every sortie prices above the gap to U - 1 by more than this
# is fixed out of the node's subtree (a margin far above HiGHS's 1e-9 tolerances).
_FIX_TOL = 1e-5
_PRUNED = object()  # a worker process's node the incumbent pruned before it was sent
FIX = "fix"  # the BranchRow of actions fixed out by reduced cost (not a row of the master: column bounds)
# The dive rounds up every fractional sortie within this of its ceiling at once (and the nearest
# one alone when none is).
_DIVE_ROUND = 0.25
_NODE_MIP_SHARE = 0.25  # of the time left, for the restricted master MIP of a node with integral flows


def arcs_of(flight: Flight, period: int | None = None) -> tuple[Arc, ...]:
    """The (slot, src, dst) actions of a sortie (a cover of j is (t, j, j)), in order.

    ``period`` (periodic mode): slots taken mod P, so an action of the cycle may occur more than
    once in a sortie longer than P (the tuple is a multiset)."""
    return tuple(
        (_slot(flight.depart + k, period), a, a if kind == COVER else b)
        for k, (kind, a, b) in enumerate(flight.actions)
    )


def _slot(t: int, period: int | None) -> int:
    return t if period is None else t % period


@dataclass(frozen=True)
class BranchRow:
    """A branching constraint: the sorties using an action of ``arcs`` number ``<= rhs`` or ``>= rhs``
    (periodic mode: each counted as often as it takes one, every pass round the cycle).

    ``terms`` add (action, coefficient) pairs to the sum: a sortie then counts the coefficient
    for every use of the action (the mirror row of :mod:`.cycle`). Each is still a cost on one
    action in the pricing."""

    # "depart", "arrive", "move"; at the root, "cut", "rotation" or "stay", and in the root's split "gap"
    # and "mirror" (.cycle); FIX (<= 0)
    what: str
    arcs: frozenset[Arc]
    sense: str  # "<=" or ">="
    rhs: int
    terms: frozenset[tuple[Arc, int]] = frozenset()

    @property
    def key(self) -> Quantity:
        """The row's left-hand side: nodes bounding the same sum share one row of the master."""
        return self.arcs, self.terms


@dataclass(frozen=True)
class SearchOutcome:
    """What the branch-and-price search found.

    Attributes
    ----------
    schedule
        The best verified schedule (the incumbent it started from, or a better one).
    bound
        The proven lower bound: the incumbent's fleet when the tree closed, else the least
        bound over open nodes (never below the root's).
    nodes, open_nodes
        Nodes whose LP was solved; nodes left open (unexplored or not splittable).
    closed
        Every node was pruned, infeasible or integral: ``bound`` equals the incumbent's fleet.
    interrupted
        Stopped by KeyboardInterrupt.
    seconds, columns
        Wall-clock seconds of the search; sorties in its master at the end (the largest
        worker's).
    dropped
        Sorties column management dropped from the masters (some may have been priced again).
    fixed
        Actions reduced-cost fixing fixed out, summed over the nodes that fixed some.
    dive_lps, dive_fleet
        LPs the dive before the search solved (0: no dive), and the fleet of the verified
        schedule it found (None: none better than the incumbent it started from).
    failed
        Nodes left open because HiGHS ended their LP short of optimal twice with time left.
    open_share
        The share of the tree still open (:meth:`Search.open_share`): 0 when it closed, 1 while
        only the root (or its two children) is open.
    message
        What happened, one sentence.
    """

    schedule: Schedule
    bound: int
    nodes: int
    open_nodes: int
    closed: bool
    interrupted: bool
    seconds: float
    columns: int
    message: str
    dropped: int = 0
    fixed: int = 0
    dive_lps: int = 0
    dive_fleet: int | None = None
    failed: int = 0
    open_share: float = 0.0


class BranchMaster(Master):
    """The sortie master with branching rows after the busy rows.

    A row is kept for every flow branched on so far (``quantities``): a node sets the bounds of
    the rows it constrains and frees the others, so HiGHS keeps its basis from node to node (a
    bound change leaves it valid; the dual simplex goes on from it). Each row has two artificial
    columns (cost ``art_cost``, +1 and -1) that absorb a violation, so the restricted master is
    feasible under any rows; it is a relaxation of the node, and its value bounds the node.
    """

    def __init__(self, instance: SlottedInstance, threads: int | None, simplex_strategy: int) -> None:
        super().__init__(instance, threads, simplex_strategy)
        self.simplex_strategy = simplex_strategy
        # Node LPs take tens of milliseconds: run in place, without Python callbacks, they leave the
        # GIL to the other workers (400 nodes of grid-3x3-P36 on two workers: 31 s, 36 s with them).
        self.direct_runs = True
        self.quantities: list[Quantity] = []
        self.index: dict[Quantity, int] = {}
        # Per action, the quantities counting it, with its coefficient in each.
        self.arc_rows: dict[Arc, list[tuple[int, int]]] = {}
        self.coefficients: list[dict[Arc, int]] = []  # per quantity, each action's coefficient
        self.branch: tuple[BranchRow, ...] = ()
        self.flight_cols: list[int] = []
        self.flight_arcs: list[tuple[Arc, ...]] = []  # per flight, its actions (a multiset in periodic mode)
        # Reduced-cost fixing (FIX rows): the node's forbidden actions, flat over arc_cost's shape, and
        # the flights whose columns are held at 0 for them; each flight's actions as flat indices.
        n1 = instance.subareas + 1
        self.arc_shape = (busy_slots(instance), n1, n1)
        self.forbidden = np.zeros(math.prod(self.arc_shape), dtype=bool)
        self.flight_ids: list[np.ndarray] = []
        self.held = np.zeros(0, dtype=bool)
        self._ids: tuple[np.ndarray, np.ndarray] | None = None  # the ids concatenated, and the starts
        self._flat: dict[frozenset[Arc], np.ndarray] = {}
        self.art_cols: list[int] = []  # two per quantity, and two per cover row once relax_cover ran
        self.art_cost = 1.0
        self.cover_relaxed = False

    def column_of(self, f: Flight) -> tuple[np.ndarray, np.ndarray]:
        return self._column(f, arcs_of(f, self.period))

    def columns_of(self, new: list[Flight]) -> list[tuple[np.ndarray, np.ndarray]]:
        """The new flights' columns; their actions, computed once, are kept for the later rows."""
        arcs = [arcs_of(f, self.period) for f in new]
        self.flight_arcs.extend(arcs)  # Master.add appends the flights themselves in this order
        self.flight_ids.extend(np.ravel_multi_index(np.array(a).T, self.arc_shape) for a in arcs)
        self._ids = None
        return [self._column(f, a) for f, a in zip(new, arcs)]

    def _column(self, f: Flight, arcs: tuple[Arc, ...]) -> tuple[np.ndarray, np.ndarray]:
        rows, coef = super().column_of(f)
        if not self.quantities:
            return rows, coef
        uses: dict[int, int] = {}
        for a in arcs:
            for k, c in self.arc_rows.get(a, ()):
                uses[k] = uses.get(k, 0) + c
        ks = [k for k in sorted(uses) if uses[k]]
        extra = [self.rows + k for k in ks]
        times = [float(uses[k]) for k in ks]
        # Horizon mode: a sortie uses at most one arc of each branching set (coefficient 1); periodic
        # mode: as often as it passes the set's slots mod P (docs/formulation.md).
        return np.concatenate([rows, np.array(extra, dtype=np.int32)]).astype(np.int32), np.concatenate(
            [coef, np.array(times, dtype=float)]
        )

    def add(self, flights: list[Flight] | tuple[Flight, ...]) -> int:
        before = self.columns
        k = super().add(flights)
        if k:
            # New columns leave the basis primal feasible: the primal simplex goes on from it.
            set_options(self.h, [("simplex_strategy", self.simplex_strategy)])
        self.flight_cols.extend(range(before, before + k))
        self.held = np.concatenate([self.held, np.zeros(k, dtype=bool)])  # new columns are free
        return k

    def drop(self, cols: np.ndarray) -> np.ndarray:
        """Delete the flight columns ``cols`` (HiGHS indices, each nonbasic at 0 in the current
        basis, so the basis stays valid); their sorties may be priced again. Returns the mask of
        the columns kept, over the columns before."""
        cols = np.unique(np.asarray(cols, dtype=np.int32))
        keep = np.ones(self.columns, dtype=bool)
        keep[cols] = False
        if not len(cols):
            return keep
        self.h.deleteCols(len(cols), cols)
        new = np.cumsum(keep) - 1
        kept = keep[np.asarray(self.flight_cols, dtype=np.int64)]
        for f, k in zip(self.flights, kept):
            if not k:
                self.keys.discard((f.depart, f.actions))
        self.flights = [f for f, k in zip(self.flights, kept) if k]
        self.flight_arcs = [a for a, k in zip(self.flight_arcs, kept) if k]
        self.flight_ids = [a for a, k in zip(self.flight_ids, kept) if k]
        self.held = self.held[kept]
        self._ids = None
        self.flight_cols = [int(new[c]) for c in self.flight_cols if keep[c]]
        self.art_cols = [int(new[c]) for c in self.art_cols]
        self.columns = int(keep.sum())
        return keep

    def _new_quantity(self, q: Quantity) -> None:
        """A free row for the sum ``q`` (every column's coefficient) and its artificials."""
        h = self.h
        row = self.rows + len(self.quantities)
        coef = _coefficients(q)
        uses = [(self.flight_cols[i], _uses(a, coef)) for i, a in enumerate(self.flight_arcs)]
        cols = [c for c, m in uses if m]
        vals = [float(m) for _, m in uses if m]
        h.addRow(-math.inf, math.inf, len(cols), np.array(cols, dtype=np.int32), np.array(vals, dtype=float))
        for sign in (1.0, -1.0):
            h.addCol(self.art_cost, 0.0, math.inf, 1, np.array([row], np.int32), np.array([sign]))
            self.art_cols.append(self.columns)
            self.columns += 1
        self.index[q] = len(self.quantities)
        for a, c in coef.items():
            self.arc_rows.setdefault(a, []).append((len(self.quantities), c))
        self.quantities.append(q)
        self.coefficients.append(coef)

    def set_rows(self, rows: tuple[BranchRow, ...], art_cost: float) -> None:
        """The node's branching rows: their flows bounded, every other flow free; the columns of
        sorties taking an action fixed out (FIX rows) held at 0, every other column free."""
        self.hold(r for r in rows if r.what == FIX)
        rows = tuple(r for r in rows if r.what != FIX)
        for r in rows:
            if r.key not in self.index:
                self._new_quantity(r.key)
        self.branch = rows
        k = len(self.quantities)
        lower, upper = np.full(k, -math.inf), np.full(k, math.inf)
        for r in rows:
            i = self.index[r.key]
            if r.sense == "<=":
                upper[i] = min(upper[i], float(r.rhs))
            else:
                lower[i] = max(lower[i], float(r.rhs))
        if k:
            idx = np.arange(self.rows, self.rows + k, dtype=np.int32)
            self.h.changeRowsBounds(k, idx, lower, upper)
            # New row bounds leave the basis dual feasible, not primal: the dual simplex goes on from
            # it (0.71x the time of the primal throughout on line-6-T36, docs/formulation.md).
            set_options(self.h, [("simplex_strategy", _DUAL_SIMPLEX)])
        self.set_art_cost(art_cost)

    def hold(self, fixes: Iterable[BranchRow]) -> None:
        """Forbid the actions of ``fixes`` (and no others): the columns taking one are held at 0
        (upper bound 0), the pricing prices them at inf (:meth:`arc_cost`)."""
        forbidden = np.zeros_like(self.forbidden)
        for r in fixes:
            forbidden[self.flat(r.arcs)] = True
        if not forbidden.any() and not self.held.any():
            self.forbidden = forbidden
            return
        if self._ids is None:
            lengths = [len(a) for a in self.flight_ids]
            cat = np.concatenate(self.flight_ids) if lengths else np.zeros(0, dtype=np.int64)
            self._ids = cat, np.cumsum([0, *lengths[:-1]]).astype(np.int64)
        cat, starts = self._ids
        hit = np.logical_or.reduceat(forbidden[cat], starts) if len(cat) else np.zeros(0, dtype=bool)
        cols = np.asarray(self.flight_cols, dtype=np.int32)
        for change, upper in ((hit & ~self.held, 0.0), (~hit & self.held, math.inf)):
            idx = cols[change]
            if len(idx):
                self.h.changeColsBounds(len(idx), idx, np.zeros(len(idx)), np.full(len(idx), upper))
        self.forbidden, self.held = forbidden, hit

    def flat(self, arcs: frozenset[Arc]) -> np.ndarray:
        """The actions' flat indices into arc_cost's shape (kept per set: a node's FIX row is its
        parent's plus the actions it fixed, and every node's LP looks its own up)."""
        ids = self._flat.get(arcs)
        if ids is None:
            if len(self._flat) > 4096:
                self._flat.clear()
            ids = self._flat[arcs] = np.ravel_multi_index(np.array(sorted(arcs)).T, self.arc_shape)
        return ids

    def relax_cover(self) -> bool:
        """Give every cover row two artificial columns (+1 and -1, cost ``art_cost``), once; False
        if it has them already.

        The cover rows ask every subarea covered exactly once per slot, by the sorties this master
        holds. Under a node's rows and reduced-cost fixes that can be impossible though the node is
        not (a worker holds only the sorties it priced itself), and HiGHS finds the LP infeasible,
        which says nothing about the node. With these columns the LP is feasible under any rows and
        its value still bounds the node; the search prices them up as it does the branching rows'
        artificials (a 2-subarea periodic instance, two workers: docs/formulation.md)."""
        if self.cover_relaxed:
            return False
        self.cover_relaxed = True
        for sign in (1.0, -1.0):
            for row in range(self.n_cover):
                self.h.addCol(self.art_cost, 0.0, math.inf, 1, np.array([row], np.int32), np.array([sign]))
                self.art_cols.append(self.columns)
                self.columns += 1
        set_options(self.h, [("simplex_strategy", self.simplex_strategy)])  # new columns: primal feasible
        return True

    def lp_infeasible(self) -> bool:
        """HiGHS's last run found the restricted master infeasible."""
        return self.h.getModelStatus() == _highspy().HighsModelStatus.kInfeasible

    def set_art_cost(self, cost: float) -> None:
        if cost == self.art_cost:
            return
        self.art_cost = cost
        if self.art_cols:
            idx = np.array(self.art_cols, dtype=np.int32)
            self.h.changeColsCost(len(idx), idx, np.full(len(idx), cost))
            set_options(self.h, [("simplex_strategy", self.simplex_strategy)])  # new costs: primal feasible

    def branch_duals(self) -> np.ndarray:
        y = np.asarray(self.h.getSolution().row_dual, dtype=float)
        return y[self.rows : self.rows + len(self.quantities)]

    def arc_cost(self, y: np.ndarray) -> np.ndarray | None:
        """The pricing's extra cost per action: HiGHS's reduced cost c - A^T y takes -y_r for
        every sortie using an action of row r, once per use (a free row has y_r = 0). Periodic mode:
        (P, N+1, N+1), the cycle's slots (the pricer looks an unrolled slot s up at s mod P)."""
        if not self.quantities and not self.forbidden.any():
            return None
        cost = np.zeros(self.arc_shape)
        for coef, yr in zip(self.coefficients, y):
            if yr != 0.0:
                for (t, a, b), c in coef.items():
                    cost[t, a, b] -= c * yr
        cost.reshape(-1)[self.forbidden] = math.inf  # fixed out of the node: no sortie may take them
        return cost

    def mip_copy(self, lower: float, upper: float) -> Any:
        """A HiGHS instance of its own holding this master as it stands (the node's rows, the
        held columns at 0) as a MIP: the sorties integer, the artificials at 0 and the fleet in
        [``lower``, ``upper``]. The master itself is left as it is."""
        h = new_highs([("threads", 1)])
        h.passModel(self.h.getLp())
        cols = np.array(self.flight_cols, dtype=np.int32)
        h.changeColsIntegrality(len(cols), cols, np.ones(len(cols), dtype=np.uint8))
        if self.art_cols:
            idx = np.array(self.art_cols, dtype=np.int32)
            h.changeColsBounds(len(idx), idx, np.zeros(len(idx)), np.zeros(len(idx)))
        h.changeColBounds(0, lower, upper)
        return h

    def art_in_use(self) -> bool:
        if not self.art_cols:
            return False
        x = np.asarray(self.h.getSolution().col_value)
        return bool(x[self.art_cols].max() > _ART_IN_USE)


def _coefficients(q: Quantity) -> dict[Arc, int]:
    """Each action's coefficient in the sum ``q`` (actions whose terms cancel left out)."""
    arcs, terms = q
    coef = dict.fromkeys(arcs, 1)
    for a, c in terms:
        coef[a] = coef.get(a, 0) + c
    return {a: c for a, c in coef.items() if c}


def _uses(arcs: tuple[Arc, ...], coef: dict[Arc, int]) -> int:
    """A sortie's coefficient in a branching row: its actions' coefficients there, each as often as
    it takes the action."""
    return sum(coef.get(a, 0) for a in arcs)


def reduced_cost_at(
    inst: SlottedInstance, f: Flight, pi: np.ndarray, w: np.ndarray, arc_cost: np.ndarray | None
) -> float:
    """A sortie's reduced cost under branching-row duals (``arc_cost`` of :meth:`BranchMaster.arc_cost`;
    periodic mode: every slot mod P, an action counted as often as the sortie takes it)."""
    rc = reduced_cost(inst, f, pi, w)
    if arc_cost is not None:
        rc += float(sum(arc_cost[a] for a in arcs_of(f, period_of(inst))))
    return rc


@dataclass(order=True)
class _Node:
    bound: int
    neg_depth: int
    order: int
    rows: tuple[BranchRow, ...] = field(compare=False)
    # The parent's basis at its LP optimum: the child's LP differs by one row's bound, so the dual
    # simplex goes on from it (the basis last solved may be far off after a backtrack). It is the
    # basis of the owner's master (the worker that pushed the node).
    # A worker process's node holds the token of that basis in the process instead (.remote).
    start: SavedBasis | int | None = field(compare=False, default=None)
    owner: int = field(compare=False, default=0)


class _Worker:
    """One worker of the search: its own master LP (a HiGHS instance and its columns) and pricer,
    its open nodes, the node it is solving and the saved basis its master sits at. A worker in a
    process of its own has no master or pricer here, but the proxy of that process
    (:class:`.remote.RemoteWorker`)."""

    def __init__(self, index: int, master: Any, pricer: Any, remote: Any = None) -> None:
        self.index, self.master, self.pricer, self.remote = index, master, pricer, remote
        self.heap: list[_Node] = []
        self.current: _Node | None = None
        self.loaded: SavedBasis | None = None


class _NodeOpen(Exception):
    """The node's LP did not finish in time: it stays open at its inherited bound."""


class _NodeFailed(_NodeOpen):
    """HiGHS stopped the node's LP short of optimal with time left, twice (the second time from a
    cleared solver): the node stays open at its inherited bound and the search goes on."""


class Search:
    """One branch-and-price search (its state, so an interrupt can return what it has).

    ``rows`` are the root's, kept by every node: rows that, for every schedule, a schedule with
    the same fleet satisfies (the periodic rows of :mod:`.cycle`), so the tree's bound is the
    instance's."""

    def __init__(
        self,
        instance: SlottedInstance,
        pool: list[Flight],
        incumbent: Schedule,
        root_bound: int,
        deadline: float,
        progress: Progress,
        *,
        threads: int | None = 1,
        simplex_strategy: int = 4,
        columns_per_iteration: int = 200,
        per_key: int = 1,
        node_limit: int | None = None,
        order: tuple[str, ...] = ORDER,
        clock: Clock | None = None,
        strong: int = STRONG,
        trial_iterations: int | None = TRIAL_ITERATIONS,
        rows: tuple[BranchRow, ...] = (),
        workers: int = 1,
        parent_basis: bool = True,
        column_cap: float | None = None,
        column_keep: float = 3.0,
        fixing: bool = False,
        dive_share: float = 0.0,
        processes: bool = False,
        split: tuple[tuple[tuple[BranchRow, ...], int], ...] = (),
    ) -> None:
        self.order, self.strong, self.trial_iterations = order, strong, trial_iterations
        # The root's children, (their rows, their depth), in place of its first branching
        # (.cycle.mirror_split); none: the root branches as every node does.
        self.split = split
        self.clock = clock
        self.inst, self.progress, self.deadline = instance, progress, deadline
        self.incumbent = incumbent
        self.root_bound = root_bound
        self.columns_per_iteration, self.per_key, self.node_limit = columns_per_iteration, per_key, node_limit
        self.threads, self.simplex_strategy = threads, simplex_strategy
        self.parent_basis = parent_basis
        self.pool = pool
        self.column_cap, self.column_keep = column_cap, column_keep  # sorties per master row
        self.purged = 0  # sorties dropped by column management, over every worker
        self.fixing = fixing  # reduced-cost fixing of actions at every node (Search.fix)
        self.fixed = 0  # actions fixed out, summed over the nodes that fixed some
        self.dive_share = dive_share  # of the time left, for the dive before the search (Search.dive)
        self.dived = 0  # LPs the dive solved
        self.dive_done = False
        self.dive_fleet: int | None = None  # the fleet of the better schedule the dive found
        self.failed = 0  # nodes left open because HiGHS failed on their LP (_NodeFailed)
        self.errors: list[str] = []  # workers that ended on an unexpected error (Search._loop)
        # The most sorties a schedule with U - 1 UAVs can fly: each keeps a UAV busy 2 + Tc slots
        # or more (the move out, the move home, the charge) of the P (or T + 1) slots.
        self.most_sorties = (incumbent.fleet * busy_slots(instance)) // (2 + instance.charge_slots) + 1
        self.n_workers = max(1, int(workers))
        # Workers past the first in processes of their own (.remote), where the platform allows.
        self.processes = processes and os.name == "posix"
        self.workers = [self._worker(0)]  # the others are made when the search runs
        self._local = threading.local()  # which worker this thread is (the caller's: 0)
        self.cond = threading.Condition()  # guards the heaps, the counters and the incumbent
        self.stop = False  # a worker ran out of time or was interrupted: every worker ends
        self.interrupted = False
        # Nodes left open without a verdict, (bound, depth): nothing more splits them, or HiGHS failed on
        # their LP.
        self.stuck: list[tuple[int, int]] = []
        self.nodes = 0
        self.count = 0
        self.t0 = time.perf_counter()
        self.push(rows, root_bound, 0)  # from here on every unsettled node is in a heap or current

    def _worker(self, index: int) -> _Worker:
        master = BranchMaster(self.inst, self.threads, self.simplex_strategy)
        master.clock = self.clock
        master.add(flights_of(self.incumbent))
        master.add(self.pool)
        return _Worker(index, master, Pricer(self.inst))

    def _me(self) -> _Worker:
        return self.workers[getattr(self._local, "index", 0)]

    # The calling thread's worker: its master, pricer, heap, node being solved and basis.
    @property
    def master(self) -> BranchMaster:
        return self._me().master

    @property
    def pricer(self) -> Pricer:
        return self._me().pricer

    @property
    def heap(self) -> list[_Node]:
        return self._me().heap

    @property
    def current(self) -> _Node | None:
        return self._me().current

    @property
    def loaded(self) -> SavedBasis | None:
        return self._me().loaded

    @loaded.setter
    def loaded(self, basis: SavedBasis | None) -> None:
        self._me().loaded = basis

    @property
    def upper(self) -> int:
        return self.incumbent.fleet

    def left(self, deadline: float | None = None) -> float:
        """Seconds to ``deadline`` (the search's by default); -1 once the search has stopped."""
        return -1.0 if self.stop else time_left(self.deadline if deadline is None else deadline, self.clock)

    def bound(self) -> int:
        """The least bound over open nodes (those being solved included), or the incumbent."""
        with self.cond:
            cands = [n.bound for w in self.workers for n in w.heap] + [b for b, _ in self.stuck]
            cands += [w.current.bound for w in self.workers if w.current is not None]
            return min([self.upper, *cands])

    def _open_depths(self) -> list[int]:
        """The depth of every open node: being solved, or waiting or without a verdict below the
        incumbent (one the incumbent has reached is discarded when it is next looked at)."""
        with self.cond:
            depths = [-n.neg_depth for w in self.workers for n in w.heap if n.bound < self.upper]
            depths += [-w.current.neg_depth for w in self.workers if w.current is not None]
            return depths + [d for b, d in self.stuck if b < self.upper]

    def open_share(self) -> float:
        """The share of the tree still open: every open node weighs 2^-depth, the root 1 and each
        child half its parent, so a split keeps the weight and a pruned, infeasible or integral
        node takes its own away. A measure of what is settled, not of the time left: subtrees of
        one depth can differ in size by far."""
        return float(sum(2.0**-d for d in self._open_depths()))

    def open_count(self) -> int:
        return len(self._open_depths())

    def run(self) -> SearchOutcome:
        """Solve nodes until the tree closes, time runs out or the node limit is reached; with
        ``workers`` above one, that many threads, each with its own master LP, share the tree."""
        try:
            self.dive_first()
        except KeyboardInterrupt:
            self._halt(interrupted=True)
            return self.finish(True)
        more = range(len(self.workers), self.n_workers)
        # No process for a tree the dive closed: starting one costs more than the search then.
        remote = self.processes and any(n.bound < self.upper for w in self.workers for n in w.heap)
        self.workers += [self._remote(i) if remote else self._worker(i) for i in more]
        # Every worker in a thread of its own, the caller's too: each gets a HiGHS thread scheduler
        # of its own for its node LPs (uavmilp.milp.highs.run_here), and the caller catches Ctrl-C.
        # A worker process's thread is its proxy.
        threads = [
            threading.Thread(
                target=self._loop if w.remote is None else self._remote_loop,
                args=(w.index,),
                name=SEARCH_THREAD,
                daemon=True,
            )
            for w in self.workers
        ]
        try:
            for t in threads:
                t.start()
            for t in threads:
                while t.is_alive():
                    try:
                        t.join()
                    except KeyboardInterrupt:  # Ctrl-C reaches the calling thread: every worker ends
                        self._halt(interrupted=True)
        finally:
            for w in self.workers:
                if w.remote is not None:
                    w.remote.close()
        return self.finish(self.interrupted)

    def _remote(self, index: int) -> _Worker:
        """A worker in a process of its own (.remote), started now: it builds its master while
        the others search."""
        spec = WorkerSpec(
            self.inst,
            tuple(self.pool),
            self.incumbent,
            self.root_bound,
            self.threads,
            self.simplex_strategy,
            self.columns_per_iteration,
            self.per_key,
            self.order,
            self.strong,
            self.trial_iterations,
            self.parent_basis,
            self.column_cap,
            self.column_keep,
            self.fixing,
            self.split,
        )
        try:
            return _Worker(index, None, None, RemoteWorker(spec))
        except OSError:  # no process to be had: a thread worker
            return self._worker(index)

    def dive_first(self) -> None:
        """The dive before the search (:meth:`dive`), with ``dive_share`` of the time left, once:
        :meth:`run` calls it if nobody has."""
        if self.dive_done:
            return
        self.dive_done = True
        if self.dive_share <= 0 or self.root_bound >= self.upper:
            return
        left = self.left()
        seconds = self.dive_share * left if math.isfinite(left) else math.inf
        before, t = self.upper, time.perf_counter()
        self.dived = self.dive(seconds)
        self.dive_fleet = self.upper if self.upper < before else None
        found = f"a schedule with {self.upper} UAVs" if self.upper < before else "no better schedule"
        self.progress.say(f"dive: {found} after {self.dived} LPs, {time.perf_counter() - t:.1f} s")

    def _halt(self, interrupted: bool) -> None:
        with self.cond:
            self.stop = True
            self.interrupted = self.interrupted or interrupted
            self.cond.notify_all()

    def _loop(self, index: int) -> None:
        """One worker: its own nodes first, deepest first; when it has none, the shallowest of
        another worker's (whose basis it cannot use); it ends when no node is left anywhere and
        no worker is solving one that could add more."""
        self._local.index = index
        me = self.workers[index]
        try:
            while (node := self._next(me)) is not None:
                if node.bound >= self.upper:
                    me.current = None
                    continue  # the incumbent improved past it
                try:
                    self.solve_node(node)
                except _NodeFailed:
                    with self.cond:
                        self.stuck.append((node.bound, -node.neg_depth))
                        self.failed += 1
                        me.current = None
                        self.cond.notify_all()
                    continue
                except _NodeOpen:
                    with self.cond:
                        heapq.heappush(me.heap, node)
                        me.current = None
                    self._halt(interrupted=False)
                    return
                with self.cond:
                    me.current = None
                    self.cond.notify_all()
                self._report()
        except KeyboardInterrupt:
            self._halt(interrupted=True)  # the node being solved stays current: it counts as open
        except Exception as e:  # a worker's error ends the search instead of leaving it waiting
            # Its node stays current, so it counts as open: the bound stays one of the open tree.
            with self.cond:
                self.errors.append(f"{type(e).__name__}: {e}")
            self._halt(interrupted=False)

    def _report(self) -> None:
        self.progress.maybe(
            f"branch-and-price: {self.nodes} nodes, {self.open_count()} open "
            f"({self.open_share():.3g} of the tree), bound {self.bound()}, incumbent {self.upper}",
            every_s=2.0,
        )

    def _remote_loop(self, index: int) -> None:
        """The proxy of a worker process: it takes nodes as :meth:`_loop` does, has the process
        solve them, and files the outcome here. If the process does not start or fails, its node
        goes back to the heap and the worker goes on in this thread, as a thread worker."""
        me = self.workers[index]
        remote = me.remote
        assert remote is not None

        def give_up() -> bool:
            return self.stop or self.left() <= 0

        def done() -> bool:
            with self.cond:
                idle = all(w.current is None for w in self.workers) and not any(w.heap for w in self.workers)
            return give_up() or idle

        if remote.wait_ready(done):
            while (node := self._next(me)) is not None:
                try:
                    reply = self._remote_node(me, node, give_up)
                except Exception:  # the proxy's own failure: its node stays open for the other workers
                    reply = None
                if not self._file(me, node, reply):
                    break
                self._report()
            else:
                return  # the tree is done
        remote.close()
        if done():
            return
        # The process did not start or failed: this worker goes on in its thread, as a thread worker.
        local = self._worker(index)
        me.master, me.pricer, me.remote = local.master, local.pricer, None
        self._loop(index)

    def _remote_node(self, me: _Worker, node: _Node, give_up: Callable[[], bool]) -> Any:
        """Hand ``node`` to ``me``'s process; its reply, or None if it failed or the search stopped."""
        if node.bound >= self.upper:
            return _PRUNED
        with self.cond:
            self.nodes += 1
            keep = frozenset(n.start for n in me.heap if isinstance(n.start, int))
            incumbent = self.incumbent
        mine = self.parent_basis and node.owner == me.index
        token = node.start if mine and isinstance(node.start, int) else None
        remote = me.remote
        news = None if incumbent is remote.sent else incumbent  # the process has every earlier one
        remote.sent = incumbent
        task = NodeTask(node.rows, node.bound, -node.neg_depth, token, keep, self.left(), news)
        reply = remote.solve(task, give_up)
        if reply is not None and reply.schedule is not None:
            self.offer(reply.schedule)
        return reply

    def _file(self, me: _Worker, node: _Node, reply: Any) -> bool:
        """File a worker process's ``reply`` for ``node``; False when the proxy should end (the
        node then stays open in ``me``'s heap, without a basis if the process failed)."""
        with self.cond:
            me.current = None
            self.cond.notify_all()
            if reply is _PRUNED:
                return True
            if reply is None or reply.kind == "open":
                if reply is None:
                    node.start = None
                heapq.heappush(me.heap, node)
                if reply is not None:
                    self.stop = True  # out of time in the process: every worker ends, as in _loop
                return False
            self.fixed += reply.fixed
            self.purged += reply.purged
            self.stuck += reply.stuck
            if reply.kind == "failed":
                self.stuck.append((node.bound, -node.neg_depth))
                self.failed += 1
            for rows, bound, depth, token in reply.children:
                self.count += 1
                heapq.heappush(me.heap, _Node(bound, -depth, -self.count, rows, token, me.index))
            return True

    def _next(self, me: _Worker) -> _Node | None:
        with self.cond:
            while True:
                if self.left() <= 0 or (self.node_limit is not None and self.nodes >= self.node_limit):
                    return None
                if me.heap:
                    # Current before the pop: an interrupt in between counts the node twice, never zero times.
                    node = me.current = me.heap[0]
                    heapq.heappop(me.heap)
                    return node
                held = [(n, w) for w in self.workers for n in w.heap]
                if held:
                    node, holder = min(held, key=lambda nw: (nw[0].bound, -nw[0].neg_depth, nw[0].order))
                    me.current = node
                    holder.heap.remove(node)
                    heapq.heapify(holder.heap)
                    return node
                if all(w.current is None for w in self.workers):
                    return None  # the tree is done
                self.cond.wait(0.05)  # another worker's node may still add children

    def finish(self, interrupted: bool) -> SearchOutcome:
        """The outcome so far (the nodes being solved, if any, count as open)."""
        with self.cond:
            for w in self.workers:
                w.heap = [n for n in w.heap if n.bound < self.upper]
                heapq.heapify(w.heap)
            self.stuck = [(b, d) for b, d in self.stuck if b < self.upper]
            waiting = sum(len(w.heap) for w in self.workers)
        open_nodes, share = self.open_count(), self.open_share()
        closed = open_nodes == 0 and not interrupted
        bound = self.upper if closed else self.bound()
        if closed:
            msg = f"the branch-and-price tree closed after {self.nodes} nodes: no schedule with {self.upper - 1} UAVs"
        elif interrupted:
            msg = (
                f"branch-and-price interrupted after {self.nodes} nodes, {open_nodes} open "
                f"({share:.3g} of the tree), bound {bound}"
            )
        elif self.stuck and not waiting:
            msg = (
                f"branch-and-price: {len(self.stuck)} nodes with integral flows but no integer master "
                f"solution at their bound (or a failed LP) stay open after {self.nodes} nodes, bound {bound}"
            )
        else:
            msg = (
                f"branch-and-price stopped (time or node limit) after {self.nodes} nodes, "
                f"{open_nodes} open ({share:.3g} of the tree), bound {bound}"
            )
        if self.failed:
            msg += f" ({self.failed} node LPs failed in HiGHS and stay open)"
        if self.errors:
            msg += f" (a worker ended on an error, its node open: {self.errors[0]})"
        self.progress.say(msg)
        return SearchOutcome(
            schedule=self.incumbent,
            bound=bound,
            nodes=self.nodes,
            open_nodes=open_nodes,
            closed=closed,
            interrupted=interrupted,
            seconds=round(time.perf_counter() - self.t0, 4),
            columns=max(len(w.master.flights) for w in self.workers if w.master is not None),
            message=msg,
            dropped=self.purged,
            fixed=self.fixed,
            dive_lps=self.dived,
            dive_fleet=self.dive_fleet,
            failed=self.failed,
            open_share=0.0 if closed else share,
        )

    def push(self, rows: tuple[BranchRow, ...], bound: int, depth: int, start: SavedBasis | None = None) -> None:
        me = self._me()
        with self.cond:
            self.count += 1
            heapq.heappush(me.heap, _Node(bound, -depth, -self.count, rows, start, me.index))
            self.cond.notify_all()

    def node_lp(
        self, rows: tuple[BranchRow, ...], start: SavedBasis | None = None, deadline: float | None = None
    ) -> tuple[float, np.ndarray, bool, tuple[np.ndarray, np.ndarray, np.ndarray | None]]:
        """Column generation under ``rows`` until pricing closes, from the basis ``start`` if
        given: (LP value, column values, artificials in use, the optimal duals as the pricing
        takes them: cover duals, busy prices, action costs). Raises :class:`_NodeOpen` when time
        runs out first (the search's deadline, or an earlier ``deadline``)."""
        master, inst = self.master, self.inst
        deadline = self.deadline if deadline is None else min(deadline, self.deadline)
        art = float(self.upper)
        master.set_rows(rows, art)
        if start is not None and start is not self.loaded:
            master.restore_basis(start)
        self.loaded = None
        retried = False
        while True:
            left = self.left(deadline)
            if left <= 0:
                raise _NodeOpen
            lp = master.solve_lp(left)
            if lp is None:
                if self.left(deadline) <= 0:
                    raise _NodeOpen
                if master.lp_infeasible() and master.relax_cover():
                    continue  # infeasible over the sorties held, not over all: relaxed, solved again
                if retried:
                    raise _NodeFailed
                # HiGHS ended short of optimal with time left (a status kUnknown was seen on
                # random-9-s3-P36): once more from a cleared solver, without the basis it ended at.
                retried = True
                master.h.clearSolver()
                continue
            value, pi, w = lp
            y = master.branch_duals()
            cost = master.arc_cost(y)
            try:
                pr = self.pricer.run(pi, w, self.columns_per_iteration, deadline, self.per_key, arc_cost=cost)
            except OutOfTimeInPricing:
                raise _NodeOpen from None
            good = [f for f in pr.flights if reduced_cost_at(inst, f, pi, w, cost) < -RC_TOL]
            if pr.min_rc < -RC_TOL and master.add(good):
                continue
            in_use = master.art_in_use()
            if in_use and ceil_bound(value) is not None and (ceil_bound(value) or 0) < self.upper and art < 1e4:
                # The artificials are cheaper than the rows they relax: price them higher until the
                # node is feasible or its bound prunes it (an infeasible node's violation is > 0).
                art *= 10.0
                master.set_art_cost(art)
                continue
            x = np.asarray(master.h.getSolution().col_value, dtype=float)
            return value, x, in_use, (pi, w, cost)

    def solve_node(self, node: _Node) -> None:
        with self.cond:
            self.nodes += 1
        mine = self.parent_basis and node.owner == self._me().index
        start = node.start if mine and isinstance(node.start, SavedBasis) else None
        value, x, in_use, duals = self.node_lp(node.rows, start)
        b = ceil_bound(value)
        bound = max(node.bound, b if b is not None else node.bound)
        if bound >= self.upper:
            return  # pruned (with F <= U - 1 the node is infeasible)
        if in_use:
            with self.cond:
                self.stuck.append((bound, -node.neg_depth))  # artificials in use at cost 1e4 U: no verdict
            return
        node = _Node(bound, node.neg_depth, node.order, node.rows)
        xs = x[np.array(self.master.flight_cols, dtype=np.int64)] if self.master.flights else np.zeros(0)
        support = [(f, float(v)) for f, v in zip(self.master.flights, xs) if v > 1e-9]
        if all(abs(v - round(v)) <= _INT_TOL for _, v in support):
            chosen = [f for f, v in support for _ in range(round(v))]
            self.offer(decode(self.inst, chosen))
            if self.upper <= bound:
                return  # integral: the node's optimum is found
        self.purge()
        rows = self.fix(node.rows, value, duals) if self.fixing else node.rows
        basis = self.loaded = self.master.save_basis() if self.parent_basis else None
        if self.split and node.neg_depth == 0:
            for extra, depth in self.split:
                self.push((*rows, *extra), bound, depth, basis)
            return
        row = self.choose(support, rows)
        if row is None:
            self.node_mip(node)
            return
        lo, hi = row
        depth = -node.neg_depth + 1
        self.push((*rows, lo), bound, depth, basis)
        self.push((*rows, hi), bound, depth, basis)

    def fix(
        self, rows: tuple[BranchRow, ...], value: float, duals: tuple[np.ndarray, np.ndarray, np.ndarray | None]
    ) -> tuple[BranchRow, ...]:
        """Reduced-cost fixing: the node's rows for its children, with every action fixed out
        whose sorties all price above U - 1 - LP at the node's optimal duals.

        For every schedule satisfying the node's rows, F = LP + sum of reduced costs times
        sorties + the slacks' dual terms, each term >= 0 (docs/formulation.md). A schedule of the
        subtree with F <= U - 1 takes only sorties of reduced cost <= U - 1 - LP, so an action no
        such sortie takes is in none of them. One FIX row holds the node's fixed actions, its
        parent's too."""
        master = self.master
        out = self._fixable(value, duals)
        if out is None:
            return rows
        new = out & ~master.forbidden
        if not new.any():
            return rows
        union = np.nonzero(out | master.forbidden)[0]
        arcs = frozenset(zip(*(a.tolist() for a in np.unravel_index(union, master.arc_shape))))
        with self.cond:
            self.fixed += int(new.sum())
        return (*(r for r in rows if r.what != FIX), BranchRow(FIX, arcs, "<=", 0))

    def _fixable(self, value: float, duals: tuple[np.ndarray, np.ndarray, np.ndarray | None]) -> np.ndarray | None:
        """The actions (flat) every sortie through which prices above U - 1 - ``value`` at these
        duals, or None when time ran out. Where some sortie prices below 0 (duals not quite
        optimal), each of the at most ``self.most_sorties`` sorties of a schedule may take that
        much off the gap, so the threshold rises by as much."""
        pi, w, cost = duals
        try:
            lb = self.pricer.arc_bounds(pi, w, cost, self.deadline).reshape(-1)
        except OutOfTimeInPricing:
            return None
        finite = lb < math.inf
        least = float(lb[finite].min()) if finite.any() else 0.0
        slack = self.most_sorties * max(0.0, -least) + _FIX_TOL
        return (lb > self.upper - 1 - value + slack) & finite

    def purge(self) -> None:
        """Column management: past ``column_cap`` sorties per master row, drop those with the
        highest reduced costs at this node's optimum down to ``column_keep`` per row. A column
        basic here or in a basis saved for one of this worker's open nodes stays, and those
        bases are remapped. A dropped sortie may be priced again: the node LPs stay exact."""
        me = self._me()
        master = me.master
        if self.column_cap is None or len(master.flights) <= self.column_cap * master.rows:
            return
        basic = _highspy().HighsBasisStatus.kBasic
        with self.cond:  # another worker may take a node from this heap meanwhile
            cols = np.asarray(master.flight_cols, dtype=np.int64)
            protect = np.zeros(master.columns, dtype=bool)
            saved = {
                id(n.start): n.start.cols for n in me.heap if isinstance(n.start, SavedBasis)
            }  # siblings share one
            bases = [master.h.getBasis().col_status, *saved.values()]
            for status in bases:
                protect[: len(status)] |= np.fromiter((s == basic for s in status), dtype=bool, count=len(status))
            rc = np.asarray(master.h.getSolution().col_dual, dtype=float)[cols]
            free = ~protect[cols]
            excess = len(cols) - int(self.column_keep * master.rows)
            worst = np.argsort(np.where(free, -rc, np.inf), kind="stable")[: max(0, excess)]
            worst = worst[free[worst]]
            if not len(worst):
                return
            keep = master.drop(cols[worst])
            remapped: dict[int, SavedBasis] = {}  # children of one node share one basis object
            for n in me.heap:
                if isinstance(n.start, SavedBasis):
                    n.start = remapped.setdefault(id(n.start), n.start.without(keep))
            self.purged += len(worst)

    def choose(
        self, support: list[tuple[Flight, float]], rows: tuple[BranchRow, ...] = ()
    ) -> tuple[BranchRow, BranchRow] | None:
        """The flow to branch on: of the first family (in ``self.order``) with a fractional one,
        among its ``self.strong`` most fractional flows the one whose weaker child's restricted
        master LP is highest (strong branching; ``rows``: the node's)."""
        flow: dict[Arc, float] = {}
        period = period_of(self.inst)
        for f, v in support:
            for a in arcs_of(f, period):
                flow[a] = flow.get(a, 0.0) + v
        dep: dict[int, float] = {}
        arr: dict[int, float] = {}
        for (t, src, dst), v in flow.items():
            if src == 0:
                dep[t] = dep.get(t, 0.0) + v
            elif dst == 0:
                arr[t] = arr.get(t, 0.0) + v
        n = self.inst.subareas
        families: dict[str, list[tuple[frozenset[Arc], float]]] = {
            "depart": [(frozenset((t, 0, j) for j in range(1, n + 1)), dep[t]) for t in sorted(dep)],
            "arrive": [(frozenset((t, j, 0) for j in range(1, n + 1)), arr[t]) for t in sorted(arr)],
            "move": [(frozenset([a]), v) for a, v in sorted(flow.items()) if a[1] != a[2]],
        }
        for what in self.order:
            cands = self.most_fractional(families[what], max(1, self.strong))
            if cands:
                pairs = [
                    (BranchRow(what, q, "<=", math.floor(v)), BranchRow(what, q, ">=", math.ceil(v))) for q, v in cands
                ]
                return pairs[0] if len(pairs) == 1 else self.strongest(pairs, rows)
        return None

    @staticmethod
    def most_fractional(items: list[tuple[frozenset[Arc], float]], k: int = 1) -> list[tuple[frozenset[Arc], float]]:
        """The ``k`` flows farthest from an integer, most fractional first (ties: first listed)."""
        gaps = [min(v - math.floor(v), math.ceil(v) - v) for _, v in items]
        best = sorted((i for i, g in enumerate(gaps) if g > _INT_TOL), key=lambda i: -gaps[i])  # stable
        return [items[i] for i in best[:k]]

    def strongest(
        self, pairs: list[tuple[BranchRow, BranchRow]], rows: tuple[BranchRow, ...]
    ) -> tuple[BranchRow, BranchRow]:
        """The pair whose children's restricted master LPs (over the columns so far, no pricing)
        are highest, the weaker child first, then the stronger. These values only rank the
        pairs: with fewer columns than the node's LP they bound nothing."""
        master = self.master
        best, best_key = pairs[0], (-math.inf, -math.inf)
        self.loaded = None  # the trial LPs move the basis
        try:
            for pair in pairs:
                values = []
                for child in pair:
                    master.set_rows((*rows, child), master.art_cost)
                    left = self.left()
                    value = master.trial_lp(left, self.trial_iterations) if left > 0 else None
                    if value is None:
                        return best  # out of time: the best so far (the most fractional at first)
                    values.append(value)
                key = (min(values), max(values))
                if key > best_key:
                    best, best_key = pair, key
        finally:
            master.set_rows(rows, master.art_cost)
        return best

    def node_mip(self, node: _Node) -> None:
        """Every branching flow is integral: the node's restricted master as a MIP (F <= U - 1).
        A schedule at the node's bound closes the node; otherwise it stays open.

        The MIP runs on a copy of the master (:meth:`BranchMaster.mip_copy`): HiGHS may not stop
        within ``GRACE_S`` of its time limit, and an instance abandoned then must not be used
        again; a master abandoned so would refuse every later node LP."""
        h = self.master.mip_copy(float(node.bound), float(self.upper - 1))
        # At most a quarter of the time left: the node stays open if the MIP has not settled it.
        left = max(1e-3, self.left() * _NODE_MIP_SHARE)
        limit_s = left if math.isfinite(left) else None
        clock = Clock(limit_s) if self.clock is None else self.clock.limited(limit_s)
        mip = solve_mip(h, clock, None, self.progress)
        if mip.x is not None:
            cols = np.array(self.master.flight_cols, dtype=np.int64)
            x = np.rint(np.asarray(mip.x)[cols])
            chosen = [f for f, v in zip(self.master.flights, x) for _ in range(int(v))]
            self.offer(decode(self.inst, chosen))
        if clock.interrupted:
            raise KeyboardInterrupt  # the node stays open (it is the current one)
        if self.upper > node.bound:
            with self.cond:
                self.stuck.append((node.bound, -node.neg_depth))

    def dive(self, seconds: float, discrepancies: int = 3) -> int:
        """Primal heuristic before the search: a dive with pricing at the root (price-and-dive,
        docs/formulation.md, "Diving before the tree"). Round up the fractional sorties within
        ``_DIVE_ROUND`` of their ceiling (or the nearest one) by raising their columns' lower
        bounds, price the LP again, and go on until the LP is integral (a schedule, offered to the
        verifier). When its value rounds up to the incumbent's fleet, the last rounding is undone
        and its columns are held at 0 instead, at most ``discrepancies`` times. Nothing it does
        bounds anything: when it ends the column bounds are lifted, the sorties it priced are
        dropped and the root's basis is restored. Returns the LPs it solved."""
        deadline = time.perf_counter() + max(0.0, seconds)
        master, h = self.master, self.master.h
        # The root's rows, but for the shortest-stay row: a schedule needs only to be verified, and
        # that row's one rotation was harder to round into (docs/formulation.md, "The shortest stay first").
        rows = tuple(r for r in self.heap[0].rows if r.what != "stay")
        stack: list[np.ndarray] = []  # the HiGHS columns of each rounding, in order
        changed: set[int] = set()
        root: SavedBasis | None = None
        kept = len(master.flights)  # the root LP's sorties; the dive's own are dropped after it
        lps = 0
        try:
            while self.left(deadline) > 0:
                try:
                    value, x, in_use, _ = self.node_lp(rows, deadline=deadline)
                except _NodeOpen:
                    break
                lps += 1
                if root is None:
                    root, kept = master.save_basis(), len(master.flights)
                b = ceil_bound(value)
                if in_use or b is None or b >= self.upper:
                    # No schedule with fewer UAVs than the incumbent under these roundings.
                    if not stack or discrepancies <= 0:
                        break
                    discrepancies -= 1
                    last = stack.pop()
                    h.changeColsBounds(len(last), last, np.zeros(len(last)), np.zeros(len(last)))
                    continue
                cols = np.asarray(master.flight_cols, dtype=np.int64)
                xs = x[cols]
                frac = xs - np.floor(xs)
                open_ = (frac > _INT_TOL) & (frac < 1.0 - _INT_TOL)
                if not open_.any():
                    chosen = [f for f, v in zip(master.flights, xs) for _ in range(round(v))]
                    self.offer(decode(self.inst, chosen))
                    break
                up = np.flatnonzero(open_ & (frac >= 1.0 - _DIVE_ROUND))
                if not len(up):
                    up = np.array([int(np.argmax(np.where(open_, frac, -1.0)))])
                idx = cols[up].astype(np.int32)
                h.changeColsBounds(len(idx), idx, np.ceil(xs[up]), np.full(len(idx), math.inf))
                stack.append(idx)
                changed.update(idx.tolist())
        finally:
            if changed:  # free again: the root has no FIX row, so no column of it is held at 0
                idx = np.array(sorted(changed), dtype=np.int32)
                h.changeColsBounds(len(idx), idx, np.zeros(len(idx)), np.full(len(idx), math.inf))
            if root is not None:
                master.restore_basis(root)
                # The tree starts from the root's sorties alone, as without a dive (docs/formulation.md,
                # "Diving before the tree"). Each is nonbasic at 0 in the root's basis: dropping keeps it.
                master.drop(np.asarray(master.flight_cols[kept:], dtype=np.int32))
            self.loaded = None
        return lps

    def offer(self, schedule: Schedule) -> None:
        """A decoded integer solution: the incumbent if the verifier accepts it and it is better."""
        if schedule.fleet >= self.upper or not verify(self.inst, schedule).ok:
            return
        with self.cond:
            if schedule.fleet >= self.upper:
                return  # another worker's was as good
            self.incumbent = schedule
        self.progress.say(f"branch-and-price: a verified schedule with {schedule.fleet} UAVs")


__all__ = ["PERIODIC_ORDER", "PERIODIC_STRONG", "BranchMaster", "BranchRow", "Search", "SearchOutcome", "arcs_of"]
