"""Fuzz: the verifier against the independent reference verifier.

Valid schedules from every method (sm, cle, spares, cycles-opt, milp) on tiny
instances, in horizon and periodic mode, are mutated (swap two actions, drop a
charge, retarget a cover, shorten or extend a row, add or drop a row, permute
the rows, break an initial state or a successor, put in an action the instance
does not have ...). Both verifiers must give the same verdict: both reject the
input, or both accept or both reject the schedule, with the same fleet when they
accept it.
"""

from __future__ import annotations

import copy
import random
from functools import cache
from typing import Any

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from uavmilp import InputError, MilpParams, SlottedInstance, schedule_from_dict, solve, uniform_instance, verify
from uavmilp.verify import RULES

from .reference_verifier import BadInput, reference_verify

METHODS = ("sm", "cle", "spares", "cycles-opt", "milp")
_MOVES = [[0, 1, 2], [1, 0, 1], [2, 0, 0]]
_FRACTIONAL = [[0, 0.7, 1.3], [0.6, 0, 0.4], [1.2, 0.5, 0]]


def _instances() -> list[SlottedInstance]:
    return [
        uniform_instance(1, 6, 4, 1, 1, 1, name="h1"),
        uniform_instance(2, 6, 5, 1, 1, 0, name="h2"),
        uniform_instance(1, 8, 5, 1, 1, 2, name="h4"),
        SlottedInstance(2, 7, 6.0, (0, 1, 2), _MOVES, 1, name="h3"),
        uniform_instance(1, 4, 4, 1, 1, 0, mode="periodic", name="p1"),
        uniform_instance(2, 6, 5, 1, 1, 1, mode="periodic", name="p2"),
        uniform_instance(1, 6, 5, 1, 1, 2, mode="periodic", name="p4"),
        SlottedInstance(2, 6, 6.0, (0, 1, 2), _MOVES, 0, mode="periodic", name="p3"),
        # Within ε of a threshold (the audit's instance: a 1-UAV sortie ends at -5e-9 >= -ε)
        # and with fractional energies.
        uniform_instance(1, 11, 11.999999995, 1, 1, 2, name="h5"),
        uniform_instance(1, 6, 5.999999995, 1, 1, 0, mode="periodic", name="p5"),
        SlottedInstance(2, 7, 5.2, (0, 0.7, 1.1), _FRACTIONAL, 1, name="h6"),
        SlottedInstance(2, 6, 5.2, (0, 0.7, 1.1), _FRACTIONAL, 1, mode="periodic", name="p6"),
    ]


@cache
def pool() -> tuple[tuple[SlottedInstance, str, dict[str, Any]], ...]:
    """(instance, method, schedule mapping) of every method's valid schedule."""
    out = []
    for inst in _instances():
        for method in METHODS:
            r = solve(inst, method, MilpParams(force=True) if method == "milp" else None)
            if r.schedule is None:
                continue
            assert r.verified, (inst.name, method, r.message)
            out.append((inst, method, r.schedule.to_dict()))
    return tuple(out)


def _actions(n: int) -> list[str]:
    return (
        ["idle", "charge"]
        + [f"cover:{j}" for j in range(1, n + 1)]
        + [f"move:{i}>{j}" for i in range(n + 1) for j in range(n + 1) if i != j]
    )


def _renumber(d: dict[str, Any], order: list[int]) -> None:
    """Keep rows ``order`` (new row i is old row order[i]); successors follow."""
    d["actions"] = [d["actions"][m] for m in order]
    if d.get("mode") == "periodic":
        index = {m: i for i, m in enumerate(order)}
        succ = d["successor"]
        d["initial"] = [d["initial"][m] for m in order]
        new = []
        for m in order:
            s = succ[m]
            while s not in index:  # a dropped row: its predecessor skips it
                s = succ[s]
            new.append(index[s])
        d["successor"] = new


def mutate(d: dict[str, Any], inst: SlottedInstance, rng: random.Random) -> str:
    """Apply one random mutation in place; return its name."""
    rows, n, eps = d["actions"], inst.subareas, 1e-9 * inst.battery
    periodic = d.get("mode") == "periodic"
    m = rng.randrange(len(rows))
    row = rows[m]
    t1, t2 = rng.randrange(len(row)), rng.randrange(len(row))
    ops = ["swap", "drop_charge", "retarget", "shorten", "extend", "action", "add_row", "drop_row", "permute"]
    ops += ["initial", "successor", "self_successor"] * 2 if periodic else []
    ops += ["bad_action", "truncate", "mode"] if rng.random() < 0.15 else []
    op = rng.choice(ops)
    if op == "swap":
        row[t1], row[t2] = row[t2], row[t1]
    elif op == "drop_charge":
        spots = [(r, t) for r, acts in enumerate(rows) for t, a in enumerate(acts) if a == "charge"]
        if spots:
            r, t = rng.choice(spots)
            rows[r][t] = "idle"
    elif op == "retarget":
        spots = [(r, t) for r, acts in enumerate(rows) for t, a in enumerate(acts) if a.startswith("cover")]
        if spots:
            r, t = rng.choice(spots)
            rows[r][t] = f"cover:{rng.randint(1, n)}"
    elif op == "shorten":
        del row[t1]
        row.append(rng.choice(["idle", row[-1]]))
    elif op == "extend":
        row.insert(t1, row[t1])
        row.pop()
    elif op == "action":
        row[t1] = rng.choice(_actions(n))
    elif op == "bad_action":
        row[t1] = rng.choice([f"cover:{n + 1}", f"move:0>{n + 1}", "move:1>1", f"move:{n + 1}>0"])
    elif op == "truncate":
        for r in rows:
            r.pop()
    elif op == "mode":
        d["mode"] = "horizon" if periodic else "periodic"
        if not periodic:
            d["initial"] = [{"location": 0, "battery": inst.battery, "charge_done": None} for _ in rows]
            d["successor"] = list(range(len(rows)))
    elif op == "add_row":
        new = list(row) if rng.random() < 0.5 else ["idle"] * len(row)
        rows.append(new)
        if periodic:
            d["initial"].append(dict(d["initial"][m]))
            d["successor"].append(len(rows) - 1)
            if rng.random() < 0.5:  # splice it into m's cycle instead of its own
                d["successor"][-1], d["successor"][m] = d["successor"][m], len(rows) - 1
    elif op == "drop_row":
        if len(rows) > 1:
            _renumber(d, [r for r in range(len(rows)) if r != m])
    elif op == "permute":
        order = list(range(len(rows)))
        rng.shuffle(order)
        _renumber(d, order)
    elif op == "initial":
        s = d["initial"][m]
        field = rng.choice(["location", "battery", "battery", "charge_done"])
        if field == "location":
            s["location"] = rng.randint(0, n + 1 if rng.random() < 0.2 else n)
        elif field == "battery":
            s["battery"] = max(
                0.0,
                rng.choice(
                    [
                        s["battery"] + 0.5 * eps,
                        s["battery"] - 0.5 * eps,
                        s["battery"] + 1.5 * eps,
                        s["battery"] - 1,
                        s["battery"] + 1,
                        inst.battery,
                        inst.battery + 0.5 * eps,
                        inst.battery + 2 * eps,
                    ]
                ),
            )
        else:
            s["charge_done"] = rng.choice([None, 0, inst.charge_slots - 1, inst.charge_slots])
    elif op == "successor":
        succ = d["successor"]
        a = rng.randrange(len(succ))
        succ[m], succ[a] = succ[a], succ[m]
    elif op == "self_successor":
        succ = d["successor"]
        p = succ.index(m)  # m's predecessor now continues as m's successor: m runs alone
        succ[p], succ[m] = succ[m], m
    return op


def verdicts(inst: SlottedInstance, d: dict[str, Any]) -> tuple[Any, Any, Any]:
    """(the verifier's verdict, the reference's, the verifier's Report or None)."""
    try:
        rep = verify(inst, schedule_from_dict(copy.deepcopy(d)))
        mine: Any = (rep.ok, rep.fleet if rep.ok else None)
    except InputError:
        rep, mine = None, "input"
    try:
        ok, fleet = reference_verify(inst, copy.deepcopy(d))
        ref: Any = (ok, fleet if ok else None)
    except BadInput:
        ref = "input"
    return mine, ref, rep


def test_pool_has_every_method_in_both_modes():
    seen = {(inst.mode, method) for inst, method, _ in pool()}
    assert seen == {(mode, method) for mode in ("horizon", "periodic") for method in METHODS}
    for inst, method, d in pool():
        assert verdicts(inst, d)[:2] == ((True, verify(inst, schedule_from_dict(d)).fleet),) * 2, (inst.name, method)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_verifiers_agree_on_mutants(data):
    inst, method, base = data.draw(st.sampled_from(pool()), label="base")
    rng = data.draw(st.randoms(use_true_random=False), label="rng")
    d = copy.deepcopy(base)
    ops = [mutate(d, inst, rng) for _ in range(data.draw(st.integers(1, 3), label="mutations"))]
    mine, ref, _ = verdicts(inst, d)
    assert mine == ref, (inst.name, method, ops, d)


def test_mutants_reach_every_rule_and_every_outcome():
    """A seeded sweep: the mutants are not vacuous. Some stay valid, some are
    input errors, and every rule of the verifier is broken by some mutant."""
    rng = random.Random(20261215)
    outcomes = {"valid": 0, "invalid": 0, "input": 0}
    rules: set[str] = set()
    for _ in range(600):
        inst, method, base = rng.choice(pool())
        d = copy.deepcopy(base)
        ops = [mutate(d, inst, rng) for _ in range(rng.randint(1, 2))]
        mine, ref, rep = verdicts(inst, d)
        assert mine == ref, (inst.name, method, ops, d)
        outcomes["input" if rep is None else "valid" if rep.ok else "invalid"] += 1
        if rep is not None:
            rules.update(v.rule for v in rep.violations)
    assert rules == set(RULES)
    assert min(outcomes.values()) >= 30, outcomes
