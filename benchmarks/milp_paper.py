"""The paper MILP on uniform instances: size, timings, optimum, bound, heuristics.

    python benchmarks/milp_paper.py [--time-limit 120] [--quick | --three | --four | --breakers N]

Prints two tables: the 4-subarea uniform instance (instances/small-uniform-4.json) and the growth with the horizon and
with N; and an ablation of the warm start and the symmetry breakers. Every
run uses the paper formulation warm-started by CLE and is forced to solve (no
shortcut through a heuristic that meets the bound), so the numbers measure
the model; the bound cut F >= the combinatorial bound is part of the model.

``--three`` / ``--four``: 3 or 4 subareas with distance-priced moves or mixed
cover energies, T = 12 and 16, feasibility descent against minimising F.
``--breakers N``: the descent on those N-subarea instances with and without
each symmetry breaker of the paper model (uavmilp.milp.paper.BREAKERS).
"""

from __future__ import annotations

import argparse
import sys

import pandas as pd

from uavmilp import MilpParams, solve, solve_milp, uniform_instance


def row(inst, time_limit, cle_start=True, **opts):
    params = MilpParams(formulation="paper", force=True, time_limit_s=time_limit, warm_start=False, **opts)
    r = solve_milp(inst, params, warm_start=solve(inst, "cle").schedule if cle_start else None)
    e = r.stats
    return {
        "N": inst.subareas,
        "horizon": inst.horizon,
        "vars": e.variables,
        "cons": e.constraints,
        "build_s": e.build_s,
        "handoff_s": e.handoff_s,
        "solve_s": e.search_s,
        "status": str(r.status),
        "milp": r.uavs,
        "bound": r.bound,
        "lp_bound": e.lp_bound,
        "cle": solve(inst, "cle").uavs,
        "sm": solve(inst, "sm").uavs,
        "warm": e.warm_start_uavs,
    }


def subarea_cases(n):
    """n subareas with distance-priced moves (a line, random points) or mixed cover energies
    (1, 2, ..., n on the line), T = 12 and 16."""
    from uavmilp.generate import generate

    out = []
    for horizon in (12, 16):
        line = generate("line", n=n, horizon=horizon)
        out += [line, generate("random", n=n, seed=1, horizon=horizon)]
        mixed = tuple(float(c) for c in range(n + 1))  # the station's entry is unused
        out.append(line.with_changes(cover_energy=mixed, name=f"line-{n}-mixed-T{horizon}"))
    return out


def three_subarea_cases():
    """3 subareas with distance-priced moves or mixed cover energies, T = 12 and 16."""
    return subarea_cases(3)


def search_row(inst, time_limit, search, symmetry=True):
    params = MilpParams(
        formulation="paper", force=True, time_limit_s=time_limit, threads=1, search=search, symmetry=symmetry
    )
    r = solve_milp(inst, params)
    return {
        "instance": inst.name,
        "search": search,
        "status": str(r.status),
        "milp": r.uavs,
        "bound": r.bound,
        "lp_bound": r.stats.lp_bound,
        "warm": r.stats.warm_start_uavs,
        "seconds": round(r.time_s, 2),
        "nodes": r.stats.nodes,
        "descent": " ".join(f"{k}:{o}" for k, o in r.stats.descent),
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--time-limit", type=float, default=120.0)
    ap.add_argument("--quick", action="store_true", help="only the 4-subarea uniform instance")
    ap.add_argument("--three", action="store_true", help="only the 3-subarea descent vs min-fleet table")
    ap.add_argument("--four", action="store_true", help="only the same table on 4 subareas")
    ap.add_argument(
        "--breakers", type=int, metavar="N", help="only the symmetry-breaker ablation on the N-subarea instances"
    )
    args = ap.parse_args()
    solve_milp(uniform_instance(1, 4, 4), MilpParams(force=True))  # warm up imports so the first row is fair
    if args.three:
        return three_subareas()
    if args.four:
        return subareas_table(4)
    if args.breakers is not None:
        return breaker_ablation(args.breakers)
    target = uniform_instance(4, 12, 10, 1, 1, 2)
    rows = [row(target, args.time_limit)]
    if not args.quick:
        rows += [row(uniform_instance(4, t, 10, 1, 1, 2), args.time_limit) for t in (16, 20, 24)]
        rows += [row(uniform_instance(n, 12, 10, 1, 1, 2), args.time_limit) for n in (2, 3)]
    print("## Paper formulation (uniform: battery 10 cover-slots, move 1, Tc 2)\n")
    print(pd.DataFrame(rows).to_markdown(index=False))
    if args.quick:
        return
    abl = []
    for label, opts in [
        ("warm start + symmetry", {}),
        ("no warm start", {"cle_start": False}),
        ("no symmetry breakers", {"symmetry": False}),
        ("neither", {"cle_start": False, "symmetry": False}),
    ]:
        for inst in (uniform_instance(3, 12, 10, 1, 1, 2), target):
            r = row(inst, args.time_limit, **opts)
            abl.append(
                {
                    "variant": label,
                    "N": r["N"],
                    "horizon": r["horizon"],
                    "vars": r["vars"],
                    "solve_s": r["solve_s"],
                    "status": r["status"],
                    "milp": r["milp"],
                    "bound": r["bound"],
                }
            )
    print("\n## What the warm start and the symmetry breakers change\n")
    print(pd.DataFrame(abl).to_markdown(index=False))
    three_subareas()


def three_subareas() -> None:
    subareas_table(3)


def subareas_table(n: int) -> None:
    rows = [search_row(i, 60.0, s) for i in subarea_cases(n) for s in ("descent", "min-fleet")]
    print(f"\n## {n} subareas, distance moves or mixed covers: feasibility descent vs minimising F (60 s, 1 thread)\n")
    print(pd.DataFrame(rows).to_markdown(index=False), flush=True)


# The symmetry breakers of the paper model (uavmilp.milp.paper.BREAKERS), with and without each.
BREAKER_VARIANTS = [
    ("none", None),
    ("ordered use", ("used_uavs_come_first",)),
    ("ordered use + first departures", ("used_uavs_come_first", "first_departures_in_index_order")),
    ("ordered use + lexicographic", ("used_uavs_come_first", "first_departures_in_lexicographic_order")),
    ("first departures alone", ("first_departures_in_index_order",)),
    ("lexicographic alone", ("first_departures_in_lexicographic_order",)),
]


def breaker_ablation(n: int) -> None:
    """The descent on the n-subarea instances under each set of symmetry breakers (60 s, 1 thread)."""
    from uavmilp.milp import FORMULATIONS
    from uavmilp.milp.paper import Paper

    default = FORMULATIONS["paper"]
    rows = []
    try:
        for inst in subarea_cases(n):
            for label, breakers in BREAKER_VARIANTS:
                FORMULATIONS["paper"] = Paper(breakers=breakers or ())
                r = search_row(inst, 60.0, "descent", symmetry=breakers is not None)
                rows.append({"breakers": label, **r})
                print(label, r, file=sys.stderr, flush=True)  # each row as it comes: the table takes long
    finally:
        FORMULATIONS["paper"] = default
    print(f"\n## {n} subareas: the symmetry breakers of the paper model, descent (60 s, 1 thread)\n")
    table = pd.DataFrame(rows).drop(columns=["search"])
    print(table.to_markdown(index=False))
    # "optimal" also counts the warm start meeting the network LP's bound; "own" counts the rows where
    # the model found a schedule at the bound itself, which is what the breakers can change.
    marked = table.assign(proven=table.status == "optimal", own=table.descent.str.contains("found"))
    summary = marked.groupby("breakers", sort=False).agg(
        proven=("proven", "sum"), own=("own", "sum"), seconds=("seconds", "sum"), nodes=("nodes", "sum")
    )
    print("\n" + summary.to_markdown(), flush=True)


if __name__ == "__main__":
    main()
