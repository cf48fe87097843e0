"""Branch-and-price on the sortie model: with and without the search, against the aggregated model.

    python benchmarks/sortie_bnp.py [--time-limit 60] [--names line-6-T36,random-6-s1-T36] [--periodic]
        [--strong 1,3,5]

For each slotted instance of ``benchmarks/exact_scale.py`` named (default: line-4..6 and
random-6-s1..s3 at T = 36), the sortie model first runs without branching (``Sortie(branch=False)``,
the root column generation and its restricted master MIP). Rows where that is already optimal
(its rounded-up bound meets its best schedule) need no search and are listed as skipped. On the others three runs, each
within ``--time-limit`` seconds on one HiGHS thread, from the best verified heuristic schedule
(``spares``, ``cle``):

* ``root``: the sortie model without branching (the run above);
* ``b&p``: the sortie model with branch-and-price (``Sortie()``, the default: single moves);
* ``d,a,m``: the same, branching on departures per slot, then arrivals per slot, then moves;
* ``aggregated``: the default MILP run (``uavmilp.solve(inst, "milp")``, aggregated formulation).

Each reports its status (optimal when its bound meets its verified schedule), the interval
[bound, fleet], nodes (sortie: branch-and-price nodes; aggregated: HiGHS's), and wall-clock
seconds; ``ratio`` is the b&p seconds over the aggregated seconds. Every schedule is verified.

``--periodic``: the periodic rows of ``benchmarks/exact_scale.py`` with at most 9 subareas (P = 24
and 36; ``--names`` picks among them), and two runs per row only, the sortie model without and
with its branch-and-price (``root``, ``b&p``); ``ratio`` is then the b&p seconds over the root's.
The aggregated model's periodic rows are measured by ``exact_scale.py --periodic`` itself.

``--strong 1,3,5``: instead, the sortie model with its branch-and-price once per value of
``Sortie(strong_branching=K)``, in periodic mode ``periodic_strong_branching=K`` (1: the most
fractional flow alone; docs/formulation.md, "Strong branching"), on the rows where the root
leaves a gap: status, interval, nodes and seconds per K.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import pandas as pd

from uavmilp import solve, verify
from uavmilp.bounds import combinatorial_bound
from uavmilp.instance import SlottedInstance
from uavmilp.milp.params import MilpParams
from uavmilp.milp.sortie import Sortie
from uavmilp.progress import silent
from uavmilp.solving import Interrupted

ROOT = Path(__file__).resolve().parent.parent
DEFAULT = ",".join(
    [f"line-{n}-T{h}" for h in (36, 48) for n in (4, 5, 6)]
    + [f"random-6-s{s}-T{h}" for h in (36, 48) for s in (1, 2, 3)]
)
AGGREGATED_FIRST = ("depart", "arrive", "move")


def sortie_run(
    inst: SlottedInstance, warm, branch: bool, time_limit_s: float, order=None, strong: int | None = None
) -> dict:
    t0 = time.perf_counter()
    periodic = inst.mode == "periodic"
    kw: dict = {} if order is None else {"periodic_order" if periodic else "branch_order": order}
    if strong is not None:
        kw["periodic_strong_branching" if periodic else "strong_branching"] = strong
    out = Sortie(branch=branch, threads=1, **kw).solve(
        inst, fleet_bound=combinatorial_bound(inst) or 1, warm=warm, time_limit_s=time_limit_s, progress=silent()
    )
    seconds = time.perf_counter() - t0
    sched = out.schedule if out.schedule is not None and out.schedule.fleet < warm.fleet else warm
    assert verify(inst, sched).ok, "a schedule the verifier rejects"
    bound = out.bound or 0
    return {
        "status": "optimal" if bound >= sched.fleet else "feasible",
        "interval": f"[{bound}, {sched.fleet}]",
        "nodes": out.nodes,
        "open": out.open_nodes,
        "s": round(seconds, 2),
        "bound": bound,
    }


def aggregated_run(inst: SlottedInstance, time_limit_s: float) -> dict:
    t0 = time.perf_counter()
    try:
        r = solve(inst, "milp", MilpParams(time_limit_s=time_limit_s, threads=1))
    except Interrupted as stop:  # reported as such (a Ctrl-C, or an interrupt the run saw)
        r = stop.result
        print(f"{inst.name}: the aggregated run was interrupted: {r.message}", file=sys.stderr)
    seconds = time.perf_counter() - t0
    assert r.schedule is None or r.verified
    return {
        "status": str(r.status),
        "interval": f"[{r.bound}, {r.uavs}]",
        # HiGHS's branch-and-bound nodes over the steps of the feasibility descent.
        "nodes": sum(step.nodes or 0 for step in getattr(r.stats, "descent", ())),
        "s": round(seconds, 2),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--time-limit", type=float, default=60.0)
    ap.add_argument("--names", default=None)
    ap.add_argument("--periodic", action="store_true", help="the periodic rows (N <= 9), root and b&p only")
    ap.add_argument(
        "--strong", default=None, help="candidates for strong branching, e.g. 1,3,5: b&p once per value, nothing else"
    )
    args = ap.parse_args(argv)
    strongs = None if args.strong is None else [int(k) for k in args.strong.split(",")]
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from exact_scale import instances
    from sortie import best_heuristic  # benchmarks/sortie.py: the best verified of spares and cle

    names = None if args.names is None and args.periodic else set((args.names or DEFAULT).split(","))
    rows, skipped = [], []
    for inst in instances(periodic=args.periodic, names=names):
        if args.periodic and inst.subareas > 9:
            continue
        warm = best_heuristic(inst)
        if warm is None:
            skipped.append(f"{inst.name} (no heuristic schedule)")
            continue
        root = sortie_run(inst, warm, False, args.time_limit)
        if root["status"] == "optimal":
            skipped.append(f"{inst.name} (the root alone is optimal: {root['interval']}, heuristic {warm.fleet})")
            continue
        if strongs is not None:
            ablation: dict = {"instance": inst.name, "heuristic": warm.fleet, "root interval": root["interval"]}
            for k in strongs:
                got = sortie_run(inst, warm, True, args.time_limit, strong=k)
                ablation[f"K={k}"] = f"{got['status']} {got['interval']}, {got['nodes']} nodes, {got['s']} s"
            rows.append(ablation)
            print(pd.DataFrame(rows[-1:]).to_string(index=False), flush=True)
            continue
        bnp = sortie_run(inst, warm, True, args.time_limit)
        row = {
            "instance": inst.name,
            "heuristic": warm.fleet,
            "root": root["status"],
            "root interval": root["interval"],
            "root s": root["s"],
            "b&p": bnp["status"],
            "b&p interval": bnp["interval"],
            "b&p nodes": bnp["nodes"],
            "b&p open": bnp["open"],
            "b&p s": bnp["s"],
        }
        if args.periodic:
            row["ratio b&p/root"] = round(bnp["s"] / root["s"], 2) if root["s"] else None
        else:
            first = sortie_run(inst, warm, True, args.time_limit, AGGREGATED_FIRST)
            agg = aggregated_run(inst, args.time_limit)
            row |= {
                "d,a,m": first["status"],
                "d,a,m interval": first["interval"],
                "d,a,m nodes": first["nodes"],
                "d,a,m s": first["s"],
                "aggregated": agg["status"],
                "agg interval": agg["interval"],
                "agg nodes": agg["nodes"],
                "agg s": agg["s"],
                "ratio b&p/agg": round(bnp["s"] / agg["s"], 2) if agg["s"] else None,
            }
        rows.append(row)
        print(pd.DataFrame(rows[-1:]).to_string(index=False), flush=True)
    print()
    print(f"time limit {args.time_limit:g} s per run, one HiGHS thread")
    print(pd.DataFrame(rows).to_markdown(index=False) if rows else "no row with a root bound below the schedule")
    for s in skipped:
        print(f"skipped: {s}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
