"""The time-expanded state network behind the aggregated formulation.

A node is a UAV state at a slot boundary: (location, battery, charge slots
still owed). An arc is one action in one slot. Identical UAVs are not named:
a schedule is an integer flow, and the fleet is the flow out of the start
(horizon mode) or across the cut at slot 0 (periodic mode).

Battery arithmetic (:class:`EnergyModel`) comes in three kinds:

* ``exact``: the verifier's own float arithmetic, step by step from E, with
  the one tolerance of :mod:`uavmilp.energy` (a state is kept while its
  battery is at least -ε). The network accepts exactly the schedules the
  verifier accepts.
* ``conservative`` at resolution r: every consumption rounded up and E
  rounded down to integer multiples of r. Its schedules verify on the real
  instance; it proves nothing (no bound, no infeasibility).
* ``relaxed`` at resolution r: every consumption rounded down and E + ε
  rounded up. Every schedule the verifier accepts is a flow of it, so its
  optimum, LP and dual bounds are lower bounds for the real instance.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..energy import tolerance
from ..instance import SlottedInstance
from ..schedule import CHARGE, COVER, IDLE, MOVE, Schedule, UavState
from ..verify import battery_after_slots

Kind = Literal["exact", "conservative", "relaxed"]
State = tuple[int, float, int]  # location, battery (float, or grid units as a whole number), charge slots owed


class NetworkTooLarge(Exception):
    """The state network would exceed its arc budget; ``estimated_arcs`` is what it
    needs at least (the arcs so far, extrapolated over the slots still to build)."""

    def __init__(self, message: str, estimated_arcs: int) -> None:
        super().__init__(message)
        self.estimated_arcs = estimated_arcs


_SNAP = 1e-10  # a unit count within this fraction of a whole number is that number (0.3 / 0.1 = 2.9999999999999996)


class EnergyModel:
    """Battery arithmetic of a network (see the module docstring).

    ``full`` is the battery after a charge, ``cover`` and ``move`` the
    consumptions, ``floor`` the lowest battery a state may have; on a grid
    these are whole numbers of units of ``resolution``.
    """

    def __init__(self, instance: SlottedInstance, kind: Kind = "exact", resolution: float | None = None) -> None:
        self.kind: Kind = kind
        self.resolution = resolution
        e = instance.battery
        if kind == "exact":
            self.full = e
            self.cover = instance.cover.astype(float)
            self.move = instance.move.astype(float)
            self.floor = -tolerance(e)
            self._lists()
            return
        if resolution is None or not resolution > 0:
            raise ValueError("a conservative or relaxed network needs a resolution > 0")
        r = float(resolution)
        tol = tolerance(e)
        if kind == "conservative":
            # Snapping can undercount an action by at most _SNAP of its energy, 1e-10 E over a whole
            # charge: with E + eps/2 rounded down, a schedule of this network stays within eps.
            self.full = float(np.floor((e + 0.5 * tol) / r))
            self.cover = self._up(instance.cover / r)
            self.move = self._up(instance.move / r)
        else:
            # Snapping can overcount by at most _SNAP of an energy: the battery absorbs it.
            self.full = float(np.ceil((e + tol) * (1 + _SNAP) / r))
            self.cover = self._down(instance.cover / r)
            self.move = self._down(instance.move / r)
        self.floor = 0.0
        self._lists()

    @staticmethod
    def _up(units: np.ndarray) -> np.ndarray:
        # A positive energy costs at least one unit: snapping must not make it free at a coarse step.
        up = np.ceil(units - _SNAP * np.maximum(1.0, units))
        return np.where(units > 0, np.maximum(up, 1.0), up)

    @staticmethod
    def _down(units: np.ndarray) -> np.ndarray:
        return np.floor(units + _SNAP * np.maximum(1.0, units))

    def _lists(self) -> None:
        # Python floats for the enumeration loops (numpy scalars are slower there).
        self.cover_l: list[float] = [float(v) for v in self.cover]
        self.move_l: list[list[float]] = [[float(v) for v in row] for row in self.move]

    def real(self, b: float) -> float:
        """A state's battery in the instance's energy unit."""
        return b if self.resolution is None or self.kind == "exact" else b * float(self.resolution)


@dataclass(frozen=True)
class Network:
    """Arcs of the time-expanded network.

    ``arc_t[a]`` is the slot, ``arc_tail``/``arc_head`` node ids, ``arc_kind``,
    ``arc_src``, ``arc_dst`` the action. Node ``v`` is ``states[node_state[v]]``
    at boundary ``node_t[v]`` (the start of that slot). Periodic networks have
    boundaries 0..P-1 and arcs of slot P-1 end at boundary 0.
    """

    instance: SlottedInstance
    energy: EnergyModel
    states: tuple[State, ...]
    node_t: np.ndarray
    node_state: np.ndarray
    arc_t: np.ndarray
    arc_tail: np.ndarray
    arc_head: np.ndarray
    arc_kind: np.ndarray
    arc_src: np.ndarray
    arc_dst: np.ndarray
    start: int  # horizon: the node (0, E, 0) at boundary 0

    @property
    def periodic(self) -> bool:
        return self.instance.mode == "periodic"

    @property
    def kind(self) -> Kind:
        return self.energy.kind

    @property
    def resolution(self) -> float | None:
        return self.energy.resolution

    @property
    def arcs(self) -> int:
        return len(self.arc_t)

    @property
    def nodes(self) -> int:
        return len(self.node_t)


def _actions(
    inst: SlottedInstance, en: EnergyModel, s: State, cover_ok: bool, home_only: bool
) -> Iterator[tuple[int, int, int, State]]:
    """(kind, src, dst, next state) of every legal action from state s."""
    loc, bat, owed = s
    tc = inst.charge_slots
    if owed > 0:
        yield CHARGE, 0, 0, (0, en.full, owed - 1)
        return
    if loc == 0:
        yield IDLE, 0, 0, s
    elif cover_ok:
        after = bat - en.cover_l[loc]
        if after >= en.floor:
            yield COVER, loc, 0, (loc, after, 0)
    moves = en.move_l[loc]
    for j in range(inst.subareas + 1):
        if j == loc or (home_only and j != 0):
            continue
        after = bat - moves[j]
        if after < en.floor:
            continue
        if j != 0:
            yield MOVE, loc, j, (j, after, 0)
        else:
            # Home: full after the last charge slot. While charging the battery cannot matter
            # (no action uses energy, nothing leaves), so every charging UAV shares one state.
            yield MOVE, loc, 0, (0, en.full, tc)


Tick = Callable[[str], None]


def build_network(
    instance: SlottedInstance,
    kind: Kind = "exact",
    resolution: float | None = None,
    max_arcs: int = 20_000_000,
    tick: Tick | None = None,
) -> Network:
    """Enumerate the network.

    Parameters
    ----------
    instance
        The slotted instance.
    kind, resolution
        The battery arithmetic (see :class:`EnergyModel`).
    max_arcs
        Raise :class:`NetworkTooLarge` past this many arcs.
    tick
        Called now and then with a progress text; it may raise to abort
        (the solver's clock does).

    Raises
    ------
    NetworkTooLarge
        When the network would exceed ``max_arcs`` arcs.
    """
    en = EnergyModel(instance, kind, resolution)
    start_state: State = (0, en.full, 0)
    if instance.mode == "periodic":
        return _periodic(instance, en, start_state, max_arcs, tick)
    layers, arcs = _horizon_layers(instance, en, start_state, max_arcs, tick)
    kept = _prune(layers, arcs, tick)
    return _assemble(instance, en, layers, kept, periodic=False, tick=tick)


_Arc = tuple[int, int, int, int, int, int]  # t, tail-state-idx, kind, src, dst, head-state-idx


def _horizon_layers(
    instance: SlottedInstance, en: EnergyModel, start_state: State, max_arcs: int, tick: Tick | None
) -> tuple[list[dict[State, int]], list[_Arc]]:
    """Forward enumeration, slot by slot: the states of each layer (slots 0..T+1) and every arc."""
    t_end = instance.horizon
    layers: list[dict[State, int]] = [{start_state: 0}]
    arcs: list[_Arc] = []
    for t in range(t_end + 1):
        nxt: dict[State, int] = {}
        cover_ok = 1 <= t <= t_end - 1
        for count, (s, si) in enumerate(layers[t].items()):
            for kind_, a, b, s2 in _actions(instance, en, s, cover_ok, home_only=t == t_end):
                hi = nxt.setdefault(s2, len(nxt))
                arcs.append((t, si, kind_, a, b, hi))
            if tick is not None and count % 4096 == 4095:  # a layer can hold a million states: look at the clock
                tick(f"slot {t + 1} of {t_end + 1}: {len(arcs)} arcs")
            if len(arcs) > max_arcs:
                # Layers grow with t before they level off, so this extrapolation errs low.
                estimate = len(arcs) * (t_end + 1) // (t + 1)
                raise NetworkTooLarge(f"more than {max_arcs} arcs by slot {t} of {t_end}", estimate)
        layers.append(nxt)
        if tick is not None:
            tick(f"slot {t + 1} of {t_end + 1}: {len(arcs)} arcs")
    return layers, arcs


def _prune(layers: list[dict[State, int]], arcs: list[_Arc], tick: Tick | None) -> list[_Arc]:
    """Backward pruning: keep the arcs from which a UAV can still be at the station after slot T."""
    t_end = len(layers) - 2
    alive: list[set[int]] = [set() for _ in layers]
    alive[-1] = {i for s, i in layers[-1].items() if s[0] == 0}
    by_t: list[list[_Arc]] = [[] for _ in range(t_end + 1)]
    for arc in arcs:
        by_t[arc[0]].append(arc)
    kept: list[_Arc] = []
    for t in range(t_end, -1, -1):
        for arc in by_t[t]:
            if arc[5] in alive[t + 1]:
                alive[t].add(arc[1])
                kept.append(arc)
        if tick is not None:
            tick(f"pruning slot {t} of {t_end}")
    return kept


def _periodic(
    instance: SlottedInstance, en: EnergyModel, start_state: State, max_arcs: int, tick: Tick | None
) -> Network:
    # Time-invariant closure of states reachable from a full UAV at the station.
    index: dict[State, int] = {start_state: 0}
    trans: list[tuple[int, int, int, int, int]] = []
    queue = deque([start_state])
    period = instance.horizon
    while queue:
        s = queue.popleft()
        for kind, a, b, s2 in _actions(instance, en, s, cover_ok=True, home_only=False):
            if s2 not in index:
                index[s2] = len(index)
                queue.append(s2)
            trans.append((index[s], kind, a, b, index[s2]))
        if len(trans) * period > max_arcs:
            raise NetworkTooLarge(f"more than {max_arcs} arcs over the period", len(trans) * period)
        if tick is not None and len(index) % 4096 == 0:
            tick(f"{len(index)} states")
    # Every cycle passes through a recharge; drop states that never get back.
    back: dict[int, list[int]] = {}
    for si, _, _, _, hi in trans:
        back.setdefault(hi, []).append(si)
    good, queue2 = {0}, deque([0])
    while queue2:
        v = queue2.popleft()
        for u in back.get(v, []):
            if u not in good:
                good.add(u)
                queue2.append(u)
    trans = [tr for tr in trans if tr[0] in good and tr[4] in good]
    layers = [index for _ in range(period + 1)]
    arcs = [(t, si, k, a, b, hi) for t in range(period) for si, k, a, b, hi in trans]
    return _assemble(instance, en, layers, arcs, periodic=True, tick=tick)


def closure_transitions(
    instance: SlottedInstance, kind: Kind = "exact", resolution: float | None = None, cap: int = 10**7
) -> int:
    """Transitions among the states a UAV can reach from a full battery at the
    station, ignoring time (the periodic network's closure); stops counting at
    ``cap``. Times the slots, it bounds the arcs of the time-expanded network."""
    en = EnergyModel(instance, kind, resolution)
    start: State = (0, en.full, 0)
    seen, queue, count = {start}, deque([start]), 0
    while queue and count < cap:
        for _, _, _, s2 in _actions(instance, en, queue.popleft(), cover_ok=True, home_only=False):
            count += 1
            if s2 not in seen:
                seen.add(s2)
                queue.append(s2)
    return count


def choose_resolution(instance: SlottedInstance, max_arcs: float) -> float | None:
    """The finest energy step whose conservative and relaxed networks both fit in
    ``max_arcs`` arcs (estimated from their closures), or None.

    Steps are the least cover energy divided by powers of two, so that covering
    slots stay whole numbers of steps where cover energies are equal; a coarser
    step would make covering free in the relaxed network, which then proves
    nothing.
    """
    c = float(instance.cover[1:].min())
    steps = [c / 2**k for k in range(6, -1, -1)]
    cap = int(max_arcs // instance.slots) + 1
    for r in steps:
        if all(
            closure_transitions(instance, kind, r, cap) * instance.slots <= max_arcs
            for kind in ("relaxed", "conservative")
        ):
            return r
    return None


def _assemble(
    instance: SlottedInstance,
    en: EnergyModel,
    layers: list[dict[State, int]],
    arcs: list[tuple[int, int, int, int, int, int]],
    periodic: bool,
    tick: Tick | None = None,
) -> Network:
    """Number the nodes that arcs touch and store the arcs as arrays."""
    bounds = len(layers) - 1 if periodic else len(layers)
    inverse = [{i: s for s, i in layer.items()} for layer in layers]
    states: list[State] = []
    state_id: dict[State, int] = {}
    node_of: dict[tuple[int, int], int] = {}
    node_t: list[int] = []
    node_state: list[int] = []

    def node(t: int, layer_idx: int) -> int:
        t = t % bounds if periodic else t
        key = (t, layer_idx)
        v = node_of.get(key)
        if v is None:
            s = inverse[t][layer_idx]
            if s not in state_id:
                state_id[s] = len(states)
                states.append(s)
            v = node_of[key] = len(node_t)
            node_t.append(t)
            node_state.append(state_id[s])
        return v

    start = node(0, 0)
    cols = np.array(arcs, dtype=np.int64).reshape(-1, 6)
    tails = np.empty(len(cols), dtype=np.int64)
    heads = np.empty(len(cols), dtype=np.int64)
    for out, shift, col in ((tails, 0, 1), (heads, 1, 5)):  # tails first, then heads (the node numbering)
        for lo in range(0, len(cols), 65536):  # in chunks, so that the clock is looked at
            chunk = cols[lo : lo + 65536, [0, col]].tolist()
            out[lo : lo + len(chunk)] = [node(t + shift, i) for t, i in chunk]
            if tick is not None:
                tick(f"numbering the nodes of {len(cols)} arcs")
    return Network(
        instance=instance,
        energy=en,
        states=tuple(states),
        node_t=np.array(node_t, dtype=np.int64),
        node_state=np.array(node_state, dtype=np.int64),
        arc_t=cols[:, 0],
        arc_tail=tails,
        arc_head=heads,
        arc_kind=cols[:, 2],
        arc_src=cols[:, 3],
        arc_dst=cols[:, 4],
        start=start,
    )


def schedule_flow(net: Network, schedule: Schedule) -> np.ndarray | None:
    """The arc flow of a schedule, or None if some row leaves the network
    (it can at a coarse resolution, or past a fleet cap)."""
    lookup: dict[tuple[int, int, int, int], int] = {}
    for a in range(net.arcs):
        lookup[(int(net.arc_tail[a]), int(net.arc_kind[a]), int(net.arc_src[a]), int(net.arc_dst[a]))] = a
    node_at = {(int(net.node_t[v]), net.states[int(net.node_state[v])]): v for v in range(net.nodes)}
    starts = _row_start_states(net, schedule)
    if starts is None:
        return None
    flow = np.zeros(net.arcs)
    for m in range(schedule.rows):
        if not net.periodic and not (schedule.kind[m] == MOVE).any():
            continue  # a row that never leaves the station is not a UAV
        v = node_at.get((0, starts[m]))
        for t in range(schedule.slots):
            if v is None:
                return None
            arc = lookup.get((v, int(schedule.kind[m, t]), int(schedule.src[m, t]), int(schedule.dst[m, t])))
            if arc is None:
                return None
            flow[arc] += 1
            v = int(net.arc_head[arc])
    return flow


def _row_start_states(net: Network, schedule: Schedule) -> list[State] | None:
    """Each row's state at boundary 0 in the network's own arithmetic.

    Horizon rows start full at the station. A periodic row starts where its
    predecessor ended; batteries are replayed in the network's arithmetic
    from a charge completed somewhere in each successor cycle, so that a
    conservative or relaxed network sees its own battery levels.
    """
    en, inst = net.energy, net.instance
    if not net.periodic:
        return [(0, en.full, 0)] * schedule.rows
    succ, initial = schedule.successor, schedule.initial
    if succ is None or initial is None:
        return None
    tc = inst.charge_slots
    start_bat: list[float | None] = [None] * schedule.rows
    end_bat: list[float | None] = [None] * schedule.rows

    def replay(m: int, bat: float | None) -> float | None:
        """Battery after row m from ``bat`` (None: unknown until a refill)."""
        done = initial[m].charge_done
        owed = 0 if done is None else tc - done
        for t in range(schedule.slots):
            k, a, b = int(schedule.kind[m, t]), int(schedule.src[m, t]), int(schedule.dst[m, t])
            if k == COVER and bat is not None:
                bat = bat - en.cover_l[a]
            elif k == MOVE:
                bat = None if bat is None else bat - en.move_l[a][b]
                if b == 0:
                    if tc == 0:
                        bat = en.full
                    else:
                        owed = tc
            elif k == CHARGE and owed > 0:
                owed -= 1
                if owed == 0:
                    bat = en.full
        return bat

    for m in range(schedule.rows):  # rows whose end battery follows from a refill inside them
        end_bat[m] = replay(m, None)
    changed = True
    while changed:  # propagate around each successor cycle (each pass fills at least one value)
        changed = False
        for m in range(schedule.rows):
            if end_bat[m] is not None and start_bat[succ[m]] is None:
                start_bat[succ[m]] = end_bat[m]
                changed = True
            if start_bat[m] is not None and end_bat[m] is None:
                end_bat[m] = replay(m, start_bat[m])
                changed = True
    out: list[State] = []
    for m, s in enumerate(initial):
        owed = 0 if s.charge_done is None else tc - s.charge_done
        bat = start_bat[m] if start_bat[m] is not None and owed == 0 else en.full  # charging states hold E
        out.append((s.location, float(bat), owed))  # type: ignore[arg-type]
    return out


def decompose(net: Network, flow: np.ndarray) -> Schedule:
    """Split an integer arc flow into per-UAV rows (flow decomposition)."""
    inst = net.instance
    flow = np.rint(flow).astype(np.int64)
    out_arcs: dict[int, list[int]] = {}
    for a in np.nonzero(flow > 0)[0]:
        out_arcs.setdefault(int(net.arc_tail[a]), []).append(int(a))
    left = flow.copy()
    slots = inst.slots

    def walk(v: int) -> tuple[list[int], int]:
        path = []
        for _ in range(slots):
            arcs = out_arcs.get(v, [])
            while arcs and left[arcs[-1]] == 0:
                arcs.pop()
            a = arcs[-1]
            left[a] -= 1
            path.append(a)
            v = int(net.arc_head[a])
        return path, v

    rows: list[list[int]] = []
    starts: list[int] = []
    ends: list[int] = []
    if not net.periodic:
        total = int(sum(left[a] for a in out_arcs.get(net.start, [])))
        for _ in range(total):
            p, v = walk(net.start)
            rows.append(p)
            starts.append(net.start)
            ends.append(v)
    else:
        for v in sorted({int(net.arc_tail[a]) for a in np.nonzero(flow > 0)[0] if net.arc_t[a] == 0}):
            while any(left[a] > 0 for a in out_arcs.get(v, [])):
                p, end = walk(v)
                rows.append(p)
                starts.append(v)
                ends.append(end)
    kind = np.array([[net.arc_kind[a] for a in r] for r in rows], dtype=np.int8).reshape(len(rows), slots)
    src = np.array([[net.arc_src[a] for a in r] for r in rows], dtype=np.int32).reshape(len(rows), slots)
    dst = np.array([[net.arc_dst[a] for a in r] for r in rows], dtype=np.int32).reshape(len(rows), slots)
    if not net.periodic:
        return Schedule(kind, src, dst, inst.name).without_unused_rows()
    # Successor: a row ending at node v continues as a row starting at v.
    free: dict[int, list[int]] = {}
    for m, v in enumerate(starts):
        free.setdefault(v, []).append(m)
    successor = [free[v].pop() for v in ends]
    initial = []
    for v in starts:
        loc, bat, owed = net.states[int(net.node_state[v])]
        done = None if owed == 0 else inst.charge_slots - owed
        initial.append(UavState(int(loc), _battery_for_file(net, bat), done))
    schedule = Schedule(kind, src, dst, inst.name, "periodic", tuple(initial), tuple(successor))
    return _charging_batteries(inst, schedule).without_unused_rows()


def _charging_batteries(inst: SlottedInstance, schedule: Schedule) -> Schedule:
    """State a charging row's initial battery as what its predecessor left.

    The network keeps one state for a charging UAV (its battery cannot matter
    until the charge ends with E), but the schedule file states the battery a
    UAV really has, which continuity compares with what the predecessor left."""
    initial, succ = schedule.initial, schedule.successor
    assert initial is not None and succ is not None
    if all(s.charge_done is None for s in initial):
        return schedule
    left = battery_after_slots(inst, schedule)[:, -1]
    pred = {int(s): m for m, s in enumerate(succ)}
    stated = tuple(
        s if s.charge_done is None else UavState(s.location, float(left[pred[m]]), s.charge_done)
        for m, s in enumerate(initial)
    )
    return Schedule(schedule.kind, schedule.src, schedule.dst, schedule.instance, "periodic", stated, succ)


def _battery_for_file(net: Network, b: float) -> float:
    """A state's battery as a periodic schedule's initial battery: never more
    than E (a relaxed network's grid may exceed it by less than one step)."""
    return min(net.instance.battery, net.energy.real(b))
