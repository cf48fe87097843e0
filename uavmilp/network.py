"""The time-expanded state network behind the aggregated formulation.

A node is a UAV state at a slot boundary: (location, battery level, charge
slots still owed). An arc is one action in one slot. Identical UAVs are not
named: a schedule is an integer flow, and the fleet is the flow out of the
start (horizon mode) or across the cut at slot 0 (periodic mode).

Battery levels are the exact set reachable from E by subtracting action
energies (kept to 1e-9), or, with ``resolution``, integer multiples of it:
every consumption rounded up and E rounded down, which is conservative.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from .instance import SlottedInstance
from .schedule import CHARGE, COVER, IDLE, MOVE, Schedule

State = tuple[int, float, int]  # location, battery, charge slots owed
MAX_ARCS = 3_000_000


class NetworkTooLarge(Exception):
    """The state network would exceed ``MAX_ARCS`` arcs (use a resolution)."""


@dataclass(frozen=True)
class Network:
    """Arcs of the time-expanded network.

    ``arc_t[a]`` is the slot, ``arc_tail``/``arc_head`` node ids, ``arc_kind``,
    ``arc_src``, ``arc_dst`` the action. Node ``v`` is ``states[node_state[v]]``
    at boundary ``node_t[v]`` (the start of that slot). Periodic networks have
    boundaries 0..P-1 and arcs of slot P-1 end at boundary 0.
    """

    instance: SlottedInstance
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
    resolution: float | None

    @property
    def periodic(self) -> bool:
        return self.instance.mode == "periodic"


class _Energy:
    """Battery arithmetic: exact (rounded to 1e-9) or on a grid of ``resolution``."""

    def __init__(self, instance: SlottedInstance, resolution: float | None) -> None:
        self.resolution = resolution
        if resolution is None:
            self.full = instance.battery
            self.cover = instance.cover
            self.move = instance.move
        else:
            self.full = math.floor(instance.battery / resolution + 1e-9) * resolution
            self.cover = np.ceil(instance.cover / resolution - 1e-9) * resolution
            self.move = np.ceil(instance.move / resolution - 1e-9) * resolution
        self.tol = 1e-9 * instance.battery

    def key(self, b: float) -> float:
        if self.resolution is None:
            return round(b, 9)
        return round(round(b / self.resolution) * self.resolution, 9)


def _actions(inst: SlottedInstance, en: _Energy, s: State, cover_ok: bool, home_only: bool):
    """(kind, src, dst, next state) of every legal action from state s."""
    loc, bat, owed = s
    tc = inst.charge_slots
    if owed > 0:
        left = owed - 1
        yield CHARGE, 0, 0, (0, en.full if left == 0 else bat, left)
        return
    if loc == 0:
        yield IDLE, 0, 0, s
    elif cover_ok and bat - en.cover[loc] >= -en.tol:
        yield COVER, loc, 0, (loc, en.key(max(0.0, bat - en.cover[loc])), 0)
    for j in range(inst.subareas + 1):
        if j == loc or (home_only and j != 0):
            continue
        after = bat - en.move[loc, j]
        if after < -en.tol:
            continue
        after = en.key(max(0.0, after))
        if j != 0:
            yield MOVE, loc, j, (j, after, 0)
        elif tc == 0:
            yield MOVE, loc, 0, (0, en.full, 0)
        else:
            yield MOVE, loc, 0, (0, after, tc)


def build_network(instance: SlottedInstance, resolution: float | None = None, max_arcs: int | None = None) -> Network:
    """Enumerate the network; raises NetworkTooLarge past ``max_arcs`` arcs
    (default ``MAX_ARCS``)."""
    max_arcs = MAX_ARCS if max_arcs is None else max_arcs
    en = _Energy(instance, resolution)
    start_state: State = (0, en.full, 0)
    if instance.mode == "periodic":
        return _periodic(instance, en, start_state, max_arcs)
    t_end = instance.horizon
    layers: list[dict[State, int]] = [{start_state: 0}]
    arcs: list[tuple[int, int, int, int, int, int]] = []  # t, tail-state-idx, kind, src, dst, head-state-idx
    for t in range(t_end + 1):
        nxt: dict[State, int] = {}
        cover_ok = 1 <= t <= t_end - 1
        for s, si in layers[t].items():
            for kind, a, b, s2 in _actions(instance, en, s, cover_ok, home_only=t == t_end):
                hi = nxt.setdefault(s2, len(nxt))
                arcs.append((t, si, kind, a, b, hi))
            if len(arcs) > max_arcs:
                raise NetworkTooLarge(f"more than {max_arcs} arcs by slot {t}")
        layers.append(nxt)
    # Backward pruning: keep what can still be at the station after slot T.
    alive: list[set[int]] = [set() for _ in layers]
    alive[-1] = {i for s, i in layers[-1].items() if s[0] == 0}
    by_t: list[list[tuple[int, int, int, int, int, int]]] = [[] for _ in range(t_end + 1)]
    for arc in arcs:
        by_t[arc[0]].append(arc)
    kept: list[tuple[int, int, int, int, int, int]] = []
    for t in range(t_end, -1, -1):
        for arc in by_t[t]:
            if arc[5] in alive[t + 1]:
                alive[t].add(arc[1])
                kept.append(arc)
    return _assemble(instance, layers, kept, resolution, periodic=False)


def _periodic(instance: SlottedInstance, en: _Energy, start_state: State, max_arcs: int) -> Network:
    # Time-invariant closure of states reachable from a full UAV at the station.
    index: dict[State, int] = {start_state: 0}
    trans: list[tuple[int, int, int, int, int]] = []
    queue = deque([start_state])
    while queue:
        s = queue.popleft()
        for kind, a, b, s2 in _actions(instance, en, s, cover_ok=True, home_only=False):
            if s2 not in index:
                index[s2] = len(index)
                queue.append(s2)
            trans.append((index[s], kind, a, b, index[s2]))
        if len(trans) * instance.horizon > max_arcs:
            raise NetworkTooLarge(f"more than {max_arcs} arcs over the period")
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
    period = instance.horizon
    layers = [index for _ in range(period + 1)]

    arcs = [(t, si, k, a, b, hi) for t in range(period) for si, k, a, b, hi in trans]
    return _assemble(instance, layers, arcs, en.resolution, periodic=True)


def _assemble(instance, layers, arcs, resolution, periodic: bool) -> Network:
    """Number the nodes that arcs touch and store the arcs as arrays."""
    bounds = len(layers) - 1 if periodic else len(layers)
    inverse = [_inv(layer) for layer in layers]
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
    tails = np.array([node(int(t), int(si)) for t, si in cols[:, :2]], dtype=np.int64)
    heads = np.array([node(int(t) + 1, int(hi)) for t, hi in cols[:, [0, 5]]], dtype=np.int64)
    return Network(
        instance=instance,
        states=tuple(states),
        node_t=np.array(node_t),
        node_state=np.array(node_state),
        arc_t=cols[:, 0],
        arc_tail=tails,
        arc_head=heads,
        arc_kind=cols[:, 2],
        arc_src=cols[:, 3],
        arc_dst=cols[:, 4],
        start=start,
        resolution=resolution,
    )


def _inv(layer: dict[State, int]) -> dict[int, State]:
    return {i: s for s, i in layer.items()}


def decompose(net: Network, flow: np.ndarray) -> Schedule:
    """Split an integer arc flow into per-UAV rows (flow decomposition)."""
    from .schedule import UavState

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
        initial.append(UavState(int(loc), float(bat), done))
    return Schedule(kind, src, dst, inst.name, "periodic", tuple(initial), tuple(successor))
