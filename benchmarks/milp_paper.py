"""The paper MILP on uniform instances: size, timings, optimum, bound, heuristics.

    python benchmarks/milp_paper.py [--time-limit 120] [--quick | --three]

Prints two tables: the 4-subarea uniform instance (instances/small-uniform-4.json) and the growth with the horizon and
with N; and an ablation of the warm start and the symmetry breakers. Every
run uses the paper formulation warm-started by CLE and is forced to solve (no
shortcut through a heuristic that meets the bound), so the numbers measure
the model; the bound cut F >= the combinatorial bound is part of the model.
"""

from __future__ import annotations

import argparse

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


def three_subarea_cases():
    """3 subareas with distance-priced moves or mixed cover energies, T = 12 and 16."""
    from uavmilp.generate import generate

    out = []
    for horizon in (12, 16):
        line = generate("line", n=3, horizon=horizon)
        out += [line, generate("random", n=3, seed=1, horizon=horizon)]
        out.append(line.with_changes(cover_energy=(0.0, 1.0, 2.0, 3.0), name=f"line-3-mixed-T{horizon}"))
    return out


def search_row(inst, time_limit, search):
    params = MilpParams(formulation="paper", force=True, time_limit_s=time_limit, threads=1, search=search)
    r = solve_milp(inst, params)
    return {
        "instance": inst.name,
        "search": search,
        "status": str(r.status),
        "milp": r.uavs,
        "bound": r.bound,
        "seconds": round(r.time_s, 2),
        "descent": " ".join(f"{k}:{o}" for k, o in r.stats.descent),
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--time-limit", type=float, default=120.0)
    ap.add_argument("--quick", action="store_true", help="only the 4-subarea uniform instance")
    ap.add_argument("--three", action="store_true", help="only the 3-subarea descent vs min-fleet table")
    args = ap.parse_args()
    solve_milp(uniform_instance(1, 4, 4), MilpParams(force=True))  # warm up imports so the first row is fair
    if args.three:
        return three_subareas()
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
    rows = [search_row(i, 60.0, s) for i in three_subarea_cases() for s in ("descent", "min-fleet")]
    print("\n## 3 subareas, distance moves or mixed covers: feasibility descent vs minimising F (60 s, 1 thread)\n")
    print(pd.DataFrame(rows).to_markdown(index=False))


if __name__ == "__main__":
    main()
