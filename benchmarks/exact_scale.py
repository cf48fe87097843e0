"""Exact solving at research scale: uavmilp's MILP against a plain time-expanded model.

    python benchmarks/exact_scale.py [--time-limit 60] [--big-time-limit 600] [--plain-big-time-limit S]
        [--jobs 2] [--only line] [--names line-6-T36,...] [--threads 1,2,2x] [--no-plain] [--periodic]
        [--formulation sortie]

Instances are `uavmilp generate` families with their default (integer) energies:
line n = 4..8, grid 3x3 and 4x4, random n = 6..10 with seeds 1..3, each at
T = 36 and 48 (``--periodic``: the same families in periodic mode, P = 24 and 36).
Instances with at most 9 subareas get ``--time-limit``, larger ones
``--big-time-limit`` (the targets are 60 s and 10 min).

Two methods per instance, one after the other in the same process, both with
HiGHS on one thread:

* ``uavmilp``: ``uavmilp.solve(inst, "milp", MilpParams(time_limit_s=...,
  threads=1))``, the default path (warm start, bounds, feasibility descent).
  ``--threads 1,2`` runs it once per core count, one after the other on the
  same instance (columns ``t1``, ``t2``): with 2 the descent races HiGHS and
  SCIP (two HiGHS seeds without pyscipopt) on every fixed-fleet question, and
  the sortie model's branch-and-price beside the whole search; ``2x`` is two
  cores without that racer (``MilpParams(sortie_racer=False)``). Give such a
  run the whole machine (``--jobs 1``).
* ``plain`` (unless ``--no-plain``; horizon mode only): the reference model written below, straight into highspy: every
  integer battery level 0..E at every subarea and slot boundary, the station
  states "ready" and "owing k charge slots", no reachability pruning, no warm
  start, no cut, objective min F. Its solution is decoded and verified.

Each instance runs in a process of its own, so that no row inherits anything
from the rows before it (a HiGHS run that was abandoned winding down, memory);
each process first solves a tiny instance, so that one-time costs (imports)
stay out of the times.

The table gives each method's status, fleet, bound and seconds, and the
summary checks the targets: proven within the limit, and the median time to
proof of uavmilp against the plain model on the instances both prove.
"""

from __future__ import annotations

import argparse
import math
import multiprocessing
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor

import highspy
import numpy as np
import pandas as pd
import scipy.sparse as sp

from uavmilp import MilpParams, SlottedInstance, solve, verify
from uavmilp.generate import generate
from uavmilp.milp.highs import new_highs
from uavmilp.schedule import CHARGE, COVER, IDLE, MOVE, Schedule


def instances(only: str | None = None, periodic: bool = False, names: set[str] | None = None) -> list[SlottedInstance]:
    out = []
    mode = "periodic" if periodic else "horizon"
    for horizon in (24, 36) if periodic else (36, 48):
        out += [generate("line", n=n, horizon=horizon, mode=mode) for n in range(4, 9)]
        out += [generate("grid", rows=r, cols=r, horizon=horizon, mode=mode) for r in (3, 4)]
        out += [generate("random", n=n, seed=s, horizon=horizon, mode=mode) for n in range(6, 11) for s in (1, 2, 3)]
    return [i for i in out if (only is None or i.name.startswith(only)) and (names is None or i.name in names)]


# --------------------------------------------------------------------------- the plain reference model


def plain_model(inst: SlottedInstance) -> tuple[dict, np.ndarray]:
    """Every battery level at every location and boundary (integer energies).

    Per boundary the states are: 0 = at the station, ready (battery E);
    1..Tc = at the station owing that many charge slots; then (i, b) for every
    subarea i and battery b = 0..E. Arcs of slot t run from boundary t to t+1;
    slot 0 has only the ready station's arcs, coverage happens in 1..T-1, slot
    T only flies home. Returns the matrices and the arc table (t, kind, src, dst).
    """
    n, t_end, tc = inst.subareas, inst.horizon, inst.charge_slots
    e = int(inst.battery)
    cover = inst.cover.astype(int)
    move = inst.move.astype(int)
    per = 1 + tc + n * (e + 1)

    def at(i: int, b: int) -> int:
        return 1 + tc + (i - 1) * (e + 1) + b

    home = tc  # arriving home: owe Tc charge slots (ready at once when Tc = 0)
    # (tail, head, kind, src, dst, when): when 0 = every slot, 1 = cover slots, 2 = slots 0..T-1
    generic = [(0, 0, IDLE, 0, 0, 0)]
    generic += [(0, at(j, e - move[0, j]), MOVE, 0, j, 2) for j in range(1, n + 1) if e >= move[0, j]]
    generic += [(k, k - 1, CHARGE, 0, 0, 0) for k in range(1, tc + 1)]
    for i in range(1, n + 1):
        for b in range(e + 1):
            if b >= cover[i]:
                generic.append((at(i, b), at(i, b - cover[i]), COVER, i, 0, 1))
            for j in range(1, n + 1):
                if j != i and b >= move[i, j]:
                    generic.append((at(i, b), at(j, b - move[i, j]), MOVE, i, j, 2))
            if b >= move[i, 0]:
                generic.append((at(i, b), home, MOVE, i, 0, 0))
    g = np.array(generic, dtype=np.int64)
    slots = np.arange(t_end + 1)
    ok = np.ones((t_end + 1, len(g)), dtype=bool)
    ok[:, g[:, 5] == 1] = ((slots >= 1) & (slots <= t_end - 1))[:, None]
    ok[:, g[:, 5] == 2] = (slots <= t_end - 1)[:, None]
    ok[0, g[:, 0] != 0] = False  # every UAV starts at the station, ready
    t, which = np.nonzero(ok)
    arcs = g[which]
    tail, head = t * per + arcs[:, 0], (t + 1) * per + arcs[:, 1]
    nodes = (t_end + 2) * per
    n_arcs = len(t)
    # conservation at every node that receives flow, but the sinks after slot T; dead sources carry none
    has_in = np.bincount(head, minlength=nodes) > 0
    has_out = np.bincount(tail, minlength=nodes) > 0
    sink = np.zeros(nodes, dtype=bool)
    sink[(t_end + 1) * per :] = True
    keep = (has_in & ~sink) | (has_out & ~has_in)
    keep[0] = False
    row = np.full(nodes, -1)
    row[keep] = np.arange(int(keep.sum()))
    fleet_row = int(keep.sum())
    ids = np.arange(n_arcs)
    rows = [row[head][row[head] >= 0], row[tail][row[tail] >= 0], np.full(int((tail == 0).sum()) + 1, fleet_row)]
    cols = [ids[row[head] >= 0], ids[row[tail] >= 0], np.append(ids[tail == 0], n_arcs)]
    vals = [np.ones(len(rows[0])), -np.ones(len(rows[1])), np.append(-np.ones(int((tail == 0).sum())), 1.0)]
    cov = np.nonzero(arcs[:, 2] == COVER)[0]
    pair = (arcs[cov, 3] - 1) * (t_end + 1) + t[cov]
    wanted = np.array([(j - 1) * (t_end + 1) + s for j in range(1, n + 1) for s in range(1, t_end)])
    cover_row = {int(p): fleet_row + 1 + k for k, p in enumerate(wanted)}
    rows.append(np.array([cover_row.get(int(p), -1) for p in pair]))
    cols.append(cov)
    vals.append(np.ones(len(cov)))
    good = rows[-1] >= 0
    rows[-1], cols[-1], vals[-1] = rows[-1][good], cols[-1][good], vals[-1][good]
    n_rows = fleet_row + 1 + len(wanted)
    a = sp.csc_array((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n_rows, n_arcs + 1))
    lo = np.zeros(n_rows)
    lo[fleet_row + 1 :] = 1.0
    cost = np.zeros(n_arcs + 1)
    cost[-1] = 1.0
    model = {"a": a, "lo": lo, "hi": lo.copy(), "cost": cost}
    return model, np.column_stack([t, arcs[:, 2], arcs[:, 3], arcs[:, 4], tail, head])


def solve_plain(inst: SlottedInstance, time_limit: float) -> dict:
    t0 = time.perf_counter()
    model, arcs = plain_model(inst)
    h = new_highs([("threads", 1)])  # quiet; each HiGHS run has its own threads
    h.setOptionValue("time_limit", max(0.1, time_limit - (time.perf_counter() - t0)))
    a, ncol = model["a"], model["a"].shape[1]
    h.passModel(
        ncol, a.shape[0], int(a.nnz), int(highspy.MatrixFormat.kColwise), int(highspy.ObjSense.kMinimize), 0.0,
        model["cost"], np.zeros(ncol), np.full(ncol, highspy.kHighsInf), model["lo"], model["hi"],
        a.indptr.astype(np.int32), a.indices.astype(np.int32), a.data, np.ones(ncol, dtype=np.int32),
    )  # fmt: skip
    h.run()
    info = h.getInfo()
    out = {"plain_s": round(time.perf_counter() - t0, 2), "plain_cols": ncol}
    has_x = info.primal_solution_status == highspy.SolutionStatus.kSolutionStatusFeasible
    dual = info.mip_dual_bound
    out["plain_bound"] = math.ceil(dual - 1e-6) if math.isfinite(dual) else None
    out["plain_uavs"] = None
    if has_x:
        schedule = _decode(inst, arcs, np.asarray(h.getSolution().col_value))
        assert verify(inst, schedule).ok, "the plain model's schedule must verify"
        out["plain_uavs"] = schedule.fleet
    proven = has_x and out["plain_bound"] is not None and out["plain_bound"] >= out["plain_uavs"]
    out["plain"] = "optimal" if proven else ("feasible" if has_x else "no_solution")
    return out


def _decode(inst: SlottedInstance, arcs: np.ndarray, x: np.ndarray) -> Schedule:
    """Integer flow -> one row per UAV, by walking paths from the start node."""
    flow = np.rint(x[:-1]).astype(np.int64)
    out: dict[int, list[int]] = {}
    for k in np.nonzero(flow > 0)[0]:
        out.setdefault(int(arcs[k, 4]), []).append(int(k))
    rows = []
    for _ in range(int(sum(flow[k] for k in out.get(0, [])))):
        v, path = 0, []
        for _slot in range(inst.slots):
            while flow[out[v][-1]] == 0:
                out[v].pop()
            k = out[v][-1]
            flow[k] -= 1
            path.append(k)
            v = int(arcs[k, 5])
        rows.append(path)
    take = np.array(rows, dtype=np.int64).reshape(len(rows), inst.slots)
    return Schedule(arcs[take, 1], arcs[take, 2], arcs[take, 3], inst.name).without_unused_rows()


# --------------------------------------------------------------------------- one instance, both methods


def run_one(
    inst: SlottedInstance,
    time_limit: float,
    plain_limit: float,
    threads: tuple[str, ...],
    plain: bool,
    formulation: str = "aggregated",
) -> dict:
    row = {
        "instance": inst.name,
        "N": inst.subareas,
        "T": inst.horizon,
        "limit_s": time_limit,
        "plain_limit_s": plain_limit,
        "spares": solve(inst, "spares").uavs,
    }
    for n in threads:
        tag = "" if len(threads) == 1 else f"_t{n}"
        t0 = time.perf_counter()
        # "2x": two cores without the sortie racer (the portfolio of HiGHS and SCIP alone)
        cores, racer = int(n.rstrip("x")), not n.endswith("x")
        params = MilpParams(time_limit_s=time_limit, threads=cores, sortie_racer=racer, formulation=formulation)
        r = solve(inst, "milp", params)
        steps = getattr(r.stats, "descent", ())
        row |= {
            f"uavmilp{tag}": str(r.status),
            f"uavs{tag}": r.uavs,
            f"bound{tag}": r.bound,
            f"uavmilp{tag}_s": round(time.perf_counter() - t0, 2),
            f"descent{tag}": " ".join(f"{s.fleet}:{s.outcome}" for s in steps),
        }
    if plain:
        row.update(solve_plain(inst, plain_limit))
    return row


def warm_up() -> None:
    """A tiny solve in a fresh worker: its imports are not any row's time."""
    solve(generate("line", n=3, horizon=12), "milp", MilpParams(time_limit_s=10.0, threads=1))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--time-limit", type=float, default=60.0, help="seconds per method, N <= 9 (default 60)")
    ap.add_argument("--big-time-limit", type=float, default=600.0, help="seconds per method, N > 9 (default 600)")
    ap.add_argument(
        "--plain-big-time-limit",
        type=float,
        default=None,
        help="seconds for the plain model, N > 9 (default: --big-time-limit); it only ever enters the "
        "median ratio where it proves, so a shorter budget saves hours without flattering uavmilp",
    )
    ap.add_argument("--jobs", type=int, default=1, help="instances solved side by side")
    ap.add_argument("--only", default=None, help="only instances whose name starts with this")
    ap.add_argument("--names", default=None, help="only these instances (comma-separated names)")
    ap.add_argument(
        "--threads",
        default="1",
        help="core counts for uavmilp, comma-separated (default 1); N x (as 2x): N cores without the sortie racer",
    )
    ap.add_argument("--no-plain", action="store_true", help="skip the plain reference model")
    ap.add_argument("--periodic", action="store_true", help="the families in periodic mode, P = 24 and 36")
    ap.add_argument(
        "--formulation",
        default="aggregated",
        help="uavmilp's formulation (default aggregated, the CLI's); sortie: its branch-and-price alone, "
        "one worker per core",
    )
    args = ap.parse_args()
    names = None if args.names is None else set(args.names.split(","))
    todo = instances(args.only, args.periodic, names)
    threads = tuple(t.strip() for t in args.threads.split(","))
    for t in threads:
        if not t.rstrip("x").isdigit():
            ap.error(f"--threads: {t!r} is not a core count (N, or Nx for N cores without the sortie racer)")
    plain = not (args.no_plain or args.periodic)
    plain_big = args.big_time_limit if args.plain_big_time_limit is None else args.plain_big_time_limit
    limits = [args.time_limit if i.subareas <= 9 else args.big_time_limit for i in todo]
    plain_limits = [args.time_limit if i.subareas <= 9 else plain_big for i in todo]
    tags = [""] if len(threads) == 1 else [f"_t{n}" for n in threads]
    # forkserver: a worker ends with os._exit, never under a HiGHS run still winding down (a normal
    # interpreter exit there aborts in HiGHS's C++ teardown)
    ctx = multiprocessing.get_context("forkserver")
    with ProcessPoolExecutor(args.jobs, ctx, warm_up, max_tasks_per_child=1) as pool:
        rows = []
        many = len(todo)
        forms = [args.formulation] * many
        for row in pool.map(run_one, todo, limits, plain_limits, [threads] * many, [plain] * many, forms):
            rows.append(row)
            said = "; ".join(
                f"uavmilp{t} {row['uavmilp' + t]} {row['uavs' + t]} [{row['bound' + t]}] {row['uavmilp' + t + '_s']} s"
                for t in tags
            )
            if plain:
                said += f"; plain {row['plain']} {row['plain_uavs']} [{row['plain_bound']}] {row['plain_s']} s"
            print(f"{row['instance']}: {said}", file=sys.stderr, flush=True)
    df = pd.DataFrame(rows)
    print(df.drop(columns=["limit_s", "plain_limit_s"]).to_markdown(index=False))
    small, big = df[df["N"] <= 9], df[df["N"] > 9]
    print()
    for t in tags:
        who = f"uavmilp{t}"
        also = f" (plain model: {int((small['plain'] == 'optimal').sum())})" if plain else ""
        print(f"- {who}, N <= 9: {int((small[who] == 'optimal').sum())} of {len(small)} proven optimal "
              f"within {args.time_limit:g} s{also}")  # fmt: skip
        also = f" (plain model, {plain_big:g} s: {int((big['plain'] == 'optimal').sum())})" if plain else ""
        print(f"- {who}, N > 9: {int((big[who] == 'optimal').sum())} of {len(big)} proven optimal "
              f"within {args.big_time_limit:g} s{also}")  # fmt: skip
        if plain:
            both = df[(df[who] == "optimal") & (df["plain"] == "optimal")]
            ratio = statistics.median(both[who + "_s"] / both["plain_s"]) if len(both) else float("nan")
            print(f"- median time to proof, {who} / plain, on the {len(both)} instances both prove: {ratio:.2f}")
        open_rows = df[df[who] != "optimal"]
        if len(open_rows):
            print(f"- {who} open: " + ", ".join(
                f"{r['instance']} [{r['bound' + t]}, {r['uavs' + t]}]" for _, r in open_rows.iterrows()
            ))  # fmt: skip
    if len(tags) == 2:
        a, b = tags
        both = df[(df["uavmilp" + a] == "optimal") & (df["uavmilp" + b] == "optimal")]
        if len(both):
            ratio = statistics.median(both[f"uavmilp{b}_s"] / both[f"uavmilp{a}_s"])
            print(f"- median time to proof, uavmilp{b} / uavmilp{a}, on the {len(both)} instances both prove: "
                  f"{ratio:.2f}")  # fmt: skip


if __name__ == "__main__":
    main()
